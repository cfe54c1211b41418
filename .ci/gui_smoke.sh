#!/usr/bin/env bash
# End-to-end check of the workbench window under Xvfb, driven by xdotool: start the release
# binary on the default scene, open an IGES model through the built-in file browser (File >
# Open; there is no desktop portal or zenity, so rfd shows no dialog), check that the viewport
# shows it (more than one colour), pick a surface with a click on the model, take a screenshot
# through File > Screenshot (the browser proposes ~/Pictures/freeform-001.png; Enter takes it)
# and check the file. Each step waits for the workbench's log line (stderr, `freeform: ...`),
# with a timeout.
# Needs: xvfb-run, xauth, ImageMagick (import, /usr/bin/convert, identify), xdotool; .ci/run
# installs them. The test suite runs it (workbench/tests/window.rs) where they are installed.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ -z "${GUI_SMOKE_INNER:-}" ]; then
  unset WAYLAND_DISPLAY
  export GUI_SMOKE_INNER=1
  exec xvfb-run -a -s "-screen 0 1280x800x24" "$0" "$@"
fi

model="$(realpath "${1:-data/models/iges/bladex_root.iges}")"
bin="${FREEFORM_BIN:-target/release/freeform}"
out="${GUI_SMOKE_OUT:-$(mktemp -d /tmp/freeform-gui-smoke.XXXXXX)}"
mkdir -p "$out"
# A fresh home: no settings from earlier runs; screenshots go to its Pictures folder.
export HOME="$out/home" XDG_CONFIG_HOME="$out/home/.config" XDG_DATA_HOME="$out/home/.local/share"
mkdir -p "$HOME/Pictures"
log="$out/app.log"
"$bin" gui >"$log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true' EXIT

fail() {
  echo "gui smoke: $* ($out)" >&2
  cat "$log" >&2
  exit 1
}

# Lines of the log containing $1 (fixed string).
count() { grep -cF -- "$1" "$log" || true; }

# Waits until the log has more than $2 lines containing $1, for at most $3 seconds.
wait_log() {
  local what="$1" before="$2" seconds="$3"
  for _ in $(seq 1 $((seconds * 10))); do
    [ "$(count "$what")" -gt "$before" ] && return 0
    kill -0 "$pid" 2>/dev/null || fail "the workbench exited early"
    sleep 0.1
  done
  fail "no log line '$what' after $seconds s"
}

# The window (no window manager: at 0,0 with no title bar); its title is set by the first frame.
wid=$(timeout 30 xdotool search --sync --name "default scene - Freeform Workbench" | head -n 1) \
  || fail "no workbench window after 30 s"
# With no window manager nothing gives the window the keyboard: xdotool's keys need it.
xdotool windowfocus --sync "$wid"

# Menu entries, in window pixels (egui's default style at one pixel per point).
file_menu="24 12"; open_item="40 40"; screenshot_item="55 186"
menu() {
  xdotool mousemove $file_menu click 1
  sleep 0.5
  xdotool mousemove $2 click 1
  wait_log "file browser ($1)" 0 10
}

# 1. File > Open in the built-in browser: type the model's path, Enter.
menu Open "$open_item"
xdotool type --delay 5 "$model"
xdotool key Return
wait_log "freeform: $model:" 0 120
echo "gui smoke: opened $model through the built-in browser"

# 2. The viewport shows it: sample its middle, between the scene panel and the side panel.
crop=400x440+420+180
sd=""; colours=""; shown=""
for i in $(seq 1 60); do
  import -window root "$out/shot.png"
  /usr/bin/convert "$out/shot.png" -crop "$crop" +repage "$out/viewport.png"
  sd=$(identify -format '%[fx:standard_deviation]' "$out/viewport.png")
  colours=$(identify -format '%k' "$out/viewport.png")
  if awk -v s="$sd" 'BEGIN { exit !(s > 0.03) }' && [ "$colours" -gt 16 ]; then
    shown=1
    echo "gui smoke: the viewport shows the model after ${i} s: standard deviation $sd, $colours colours ($out/shot.png)"
    break
  fi
  sleep 1
done
[ -n "$shown" ] || fail "the viewport stayed blank or background only (standard deviation ${sd:-none}, ${colours:-no} colours)"

# 3. Pick a surface: click the viewport's middle (then near it, should that be a gap).
picked=""
for xy in "620 420" "600 400" "640 440" "620 380" "580 420" "660 420"; do
  n=$(count "freeform: picked"); m=$(count "freeform: nothing there")
  xdotool mousemove $xy click 1
  for _ in $(seq 1 50); do
    [ "$(count "freeform: picked")" -gt "$n" ] && { picked=1; break; }
    [ "$(count "freeform: nothing there")" -gt "$m" ] && break
    sleep 0.1
  done
  [ -n "$picked" ] && break
done
[ -n "$picked" ] || fail "no surface picked by a click on the viewport"
echo "gui smoke: $(grep -F "freeform: picked" "$log" | tail -n 1 | sed 's/^freeform: //')"

# 4. File > Screenshot: the browser proposes the next numbered file in ~/Pictures; Enter.
shot="$HOME/Pictures/freeform-001.png"
menu Screenshot "$screenshot_item"
xdotool key Return
wait_log "freeform: wrote $shot" 0 180
[ -s "$shot" ] || fail "$shot was not written"
size=$(identify -format '%wx%h' "$shot") || fail "$shot is no image"
echo "gui smoke: ok: $(grep -F "freeform: wrote $shot" "$log" | sed 's/^freeform: //') ($size)"
