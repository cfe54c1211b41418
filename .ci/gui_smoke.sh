#!/usr/bin/env bash
# End-to-end check of the workbench window: start the release binary under Xvfb on an IGES
# model, wait for frames, screenshot the screen and assert that the viewport shows more than
# one colour (neither blank nor the background alone).
# Needs: xvfb-run, xauth, ImageMagick (import, /usr/bin/convert, identify); .ci/run installs them.
# The test suite runs it (workbench/tests/window.rs) where they are installed.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ -z "${GUI_SMOKE_INNER:-}" ]; then
  unset WAYLAND_DISPLAY
  export GUI_SMOKE_INNER=1
  exec xvfb-run -a -s "-screen 0 1280x800x24" "$0" "$@"
fi

model="${1:-data/models/iges/bladex_root.iges}"
bin="${FREEFORM_BIN:-target/release/freeform}"
out="${GUI_SMOKE_OUT:-$(mktemp -d /tmp/freeform-gui-smoke.XXXXXX)}"
mkdir -p "$out"
# A fresh home: no settings from earlier runs.
export HOME="$out/home" XDG_CONFIG_HOME="$out/home/.config" XDG_DATA_HOME="$out/home/.local/share"
mkdir -p "$HOME"
"$bin" gui "$model" >"$out/app.log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true' EXIT

# The viewport lies between the scene panel (left) and the side panel (right): sample its
# middle, where the framed model is.
crop=400x440+420+180
sd=""; colours=""
for i in $(seq 1 60); do
  sleep 1
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "gui smoke: the workbench exited early:" >&2
    cat "$out/app.log" >&2
    exit 1
  fi
  # The app logs the model once it is open; frames of the default scene do not count.
  grep -q "freeform: $model" "$out/app.log" || continue
  import -window root "$out/shot.png"
  /usr/bin/convert "$out/shot.png" -crop "$crop" +repage "$out/viewport.png"
  sd=$(identify -format '%[fx:standard_deviation]' "$out/viewport.png")
  colours=$(identify -format '%k' "$out/viewport.png")
  if awk -v s="$sd" 'BEGIN { exit !(s > 0.03) }' && [ "$colours" -gt 16 ]; then
    echo "gui smoke: ok after ${i} s: viewport standard deviation $sd, $colours colours ($out/shot.png)"
    exit 0
  fi
done
echo "gui smoke: the model did not open, or the viewport stayed blank or background only (standard deviation ${sd:-none}, ${colours:-no} colours; $out/shot.png)" >&2
cat "$out/app.log" >&2
exit 1
