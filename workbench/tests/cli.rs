//! End-to-end tests of the `freeform` binary: render, trace against closed-form answers,
//! bench, and clear errors on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn freeform(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_freeform")).args(args).output().expect("run freeform")
}

/// `freeform` with its memory limit set (`FREEFORM_MEMORY_LIMIT`), whatever this machine has.
fn freeform_within(limit: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_freeform"))
        .env("FREEFORM_MEMORY_LIMIT", limit)
        .args(args)
        .output()
        .expect("run freeform")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("freeform-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The paraboloid z = x^2 + y^2 over [-1, 1]^2 as one bicubic patch in the Utah format.
fn write_paraboloid(dir: &Path) -> PathBuf {
    let xs = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let sq = [1.0, -1.0 / 3.0, -1.0 / 3.0, 1.0];
    let mut s = String::from("1\n");
    s.push_str(&(1..=16).map(|i| i.to_string()).collect::<Vec<_>>().join(","));
    s.push_str("\n16\n");
    for j in 0..4 {
        for i in 0..4 {
            s.push_str(&format!("{},{},{}\n", xs[i], xs[j], sq[i] + sq[j]));
        }
    }
    let p = dir.join("paraboloid.txt");
    std::fs::write(&p, s).expect("write model");
    p
}

#[test]
fn render_writes_png_and_exr_of_the_default_scene() {
    let d = scratch("render");
    for name in ["a.png", "a.exr"] {
        let out = d.join(name);
        let o = freeform(&[
            "render",
            "--width",
            "64",
            "--height",
            "48",
            "--spp",
            "1",
            "--out",
            out.to_str().unwrap_or_default(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let img = image::open(&out).map(|i| i.to_rgb32f());
        assert!(name.ends_with(".exr") || img.is_ok(), "{name} does not decode");
        assert!(std::fs::metadata(&out).map(|m| m.len() > 100).unwrap_or(false));
    }
}

#[test]
fn trace_answers_match_the_closed_form() {
    let d = scratch("trace");
    let model = write_paraboloid(&d);
    let rays = d.join("rays.txt");
    // Straight down onto (x, y): t = 5 - (x^2 + y^2); one ray misses beside the patch;
    // a slanted ray from below crosses twice.
    std::fs::write(
        &rays,
        "# ox oy oz dx dy dz\n0.5 0.25 5 0 0 -1\n-0.3 0.7 5 0 0 -2   # a longer direction halves t\n3 3 5 0 0 -1\n\n0 -0.9 0.5 0 1 0\n",
    )
    .expect("write rays");
    let o =
        freeform(&["trace", model.to_str().unwrap_or_default(), "--rays", rays.to_str().unwrap_or_default(), "--all"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    let nums = |s: &str| s.split_whitespace().map(|f| f.parse::<f64>().unwrap_or(f64::NAN)).collect::<Vec<_>>();
    let a = nums(lines[0]);
    assert!((a[0] - (5.0 - 0.3125)).abs() < 1e-9 && (a[3] - 0.3125).abs() < 1e-9 && a[4] == 0.0, "{}", lines[0]);
    assert!((a[5] - 0.75).abs() < 1e-9 && (a[6] - 0.625).abs() < 1e-9, "u, v: {}", lines[0]);
    let b = nums(lines[1]);
    assert!((b[0] - (5.0 - 0.58) / 2.0).abs() < 1e-9, "{}", lines[1]);
    assert_eq!(lines[2], "miss");
    // y^2 = 0.5 at z = 0.5: y = -sqrt(0.5) and +sqrt(0.5), t = y + 0.9.
    let hits: Vec<Vec<f64>> = lines[3].split(" ; ").map(nums).collect();
    assert_eq!(hits.len(), 2, "{}", lines[3]);
    let r = 0.5f64.sqrt();
    assert!((hits[0][0] - (0.9 - r)).abs() < 1e-9 && (hits[1][0] - (0.9 + r)).abs() < 1e-9, "{}", lines[3]);
}

#[test]
fn trace_stats_count_the_stages_of_the_same_queries() {
    let d = scratch("trace-stats");
    let model = write_paraboloid(&d);
    let rays = d.join("rays.txt");
    // Two hits straight down, one miss beside the patch.
    std::fs::write(&rays, "0.5 0.25 5 0 0 -1\n-0.3 0.7 5 0 0 -2\n3 3 5 0 0 -1\n").expect("write rays");
    let (m, r) = (model.to_str().unwrap_or_default(), rays.to_str().unwrap_or_default());
    let o = freeform(&["trace", m, "--rays", r, "--stats", "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("stats: 3 rays, 2 hit, closest-hit query on 1 thread:"), "{err}");
    assert!(err.contains("Mrays/s"), "{err}");
    let per_ray = |label: &str| -> f64 {
        let line = err.lines().find(|l| l.contains(label)).unwrap_or_else(|| panic!("no `{label}` in {err}"));
        line.split_whitespace().last().and_then(|x| x.parse().ok()).unwrap_or(f64::NAN)
    };
    // Each hit ray reaches at least one sub-patch and converges there; the miss may stop at the BVH.
    assert!(per_ray("sub-patch boxes hit") >= 2.0 / 3.0, "{err}");
    assert_eq!(per_ray("Newton starts"), per_ray("corner tests passed"), "{err}");
    assert!(per_ray("Newton failures") <= per_ray("Newton starts"), "{err}");
    assert!(per_ray("BVH nodes visited") >= 0.0 && per_ray("triangles tested") == 0.0, "{err}");
    // The answers are those of a plain trace.
    let plain = freeform(&["trace", m, "--rays", r]);
    assert_eq!(o.stdout, plain.stdout);
}

#[test]
fn trace_any_answers_whether_each_ray_hits_as_the_closest_hit_does() {
    let d = scratch("trace-any");
    let model = write_paraboloid(&d);
    let rays = d.join("rays.txt");
    // Two hits straight down, a miss beside the patch, a ray from below crossing twice, and one
    // pointing away from it: every ray's answer is the closest-hit query's hit or miss.
    std::fs::write(&rays, "0.5 0.25 5 0 0 -1\n-0.3 0.7 5 0 0 -2\n3 3 5 0 0 -1\n0 -0.9 0.5 0 1 0\n0.5 0.5 5 0 0 1\n")
        .expect("write rays");
    let (m, r) = (model.to_str().unwrap_or_default(), rays.to_str().unwrap_or_default());
    let o = freeform(&["trace", m, "--rays", r, "--any", "--stats", "--repeat", "3", "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("stats: 5 rays, 3 hit, any-hit query on 1 thread:"), "{err}");
    assert!(err.contains("(fastest of 3 runs)"), "{err}");
    let closest = freeform(&["trace", m, "--rays", r]);
    let want: Vec<&str> = std::str::from_utf8(&closest.stdout)
        .unwrap_or_default()
        .lines()
        .map(|l| if l == "miss" { "miss" } else { "hit" })
        .collect();
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().collect::<Vec<_>>(), want);
    assert_eq!(want, ["hit", "hit", "miss", "hit", "miss"]);
    // `--any` answers no more than whether: it refuses `--all` and `--details`.
    assert!(!freeform(&["trace", m, "--rays", r, "--any", "--all"]).status.success());
    assert!(!freeform(&["trace", m, "--rays", r, "--any", "--details"]).status.success());
    assert!(!freeform(&["trace", m, "--rays", r, "--repeat", "0"]).status.success());
}

#[test]
fn trace_rejects_bad_rays_naming_file_and_line() {
    let d = scratch("badrays");
    let model = write_paraboloid(&d);
    for (body, want) in [
        ("0 0 1 0 0 -1\n0 0 1 0 0 0\n", "rays.txt:2: the direction has zero length"),
        ("0 0 1 0 0\n", "rays.txt:1: expected 6 numbers"),
        ("0 0 x 0 0 -1\n", "rays.txt:1: `x` is not a number"),
        ("0 0 NaN 0 0 -1\n", "rays.txt:1: NaN"),
    ] {
        let rays = d.join("rays.txt");
        std::fs::write(&rays, body).expect("write rays");
        let o = freeform(&["trace", model.to_str().unwrap_or_default(), "--rays", rays.to_str().unwrap_or_default()]);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(want), "expected `{want}` in: {}", stderr(&o));
    }
}

#[test]
fn malformed_and_degenerate_models_give_clear_errors() {
    let d = scratch("badmodel");
    let truncated = d.join("truncated.txt");
    std::fs::write(&truncated, "2\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n").expect("write");
    let o = freeform(&[
        "render",
        truncated.to_str().unwrap_or_default(),
        "--out",
        d.join("x.png").to_str().unwrap_or_default(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("truncated.txt"), "{}", stderr(&o));
    let nan = d.join("nan.txt");
    let mut s = String::from("1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n16\n");
    for k in 0..16 {
        s.push_str(if k == 5 { "NaN,0,0\n" } else { "0,0,1\n" });
    }
    std::fs::write(&nan, s).expect("write");
    let o =
        freeform(&["render", nan.to_str().unwrap_or_default(), "--out", d.join("y.png").to_str().unwrap_or_default()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nan.txt"), "{}", stderr(&o));
    let empty = d.join("empty.toml");
    std::fs::write(&empty, "background = [0, 0, 0]\n").expect("write");
    let o = freeform(&[
        "render",
        empty.to_str().unwrap_or_default(),
        "--out",
        d.join("z.png").to_str().unwrap_or_default(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no geometry"), "{}", stderr(&o));
}

#[test]
fn bench_quick_writes_report_csv_and_plot() {
    let d = scratch("bench");
    let o = freeform(&["bench", "--quick", "--only", "geometry", "--out", d.to_str().unwrap_or_default()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("results.csv")).expect("results.csv");
    let header = csv.lines().next().unwrap_or_default();
    for col in
        ["scene", "method", "setting", "threads", "mrays_per_s", "build_s", "memory_bytes", "max_error", "rms_error"]
    {
        assert!(header.split(',').any(|c| c == col), "column {col} missing: {header}");
    }
    assert!(csv.lines().any(|l| l.contains(",tessellated,")) && csv.lines().any(|l| l.contains(",direct,")));
    let md = std::fs::read_to_string(d.join("report.md")).expect("report.md");
    assert!(md.contains("| teapot | direct |"), "{md}");
    assert!(image::open(d.join("geometry_speed_vs_error.png")).is_ok());
    let o = freeform(&["bench", "--only", "nonsense"]);
    assert!(!o.status.success() && stderr(&o).contains("unknown bench group"));
}

#[test]
fn import_reports_and_writes_a_model_that_traces_like_the_iges_file() {
    let d = scratch("import");
    let iges = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/bladex_root.iges");
    let model = d.join("root.ffmodel");
    let iges_s = iges.to_str().expect("utf-8 path");
    let o = freeform(&["import", iges_s, "--no-cache", "--tolerance", "1e-5", "--out", model.to_str().expect("path")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "| output patches | 79 |",
        "| patches by degree (u x v) | 3x3: 79 |",
        "| trimmed surfaces | 1 |",
        "(1e-5 of the diagonal",
    ] {
        assert!(out.contains(want), "{want} not in\n{out}");
    }
    // The same rays give the same answers from the IGES file and from the converted model.
    let rays = d.join("rays.txt");
    let lines: Vec<String> =
        (0..40).map(|k| format!("{} -50 {} 0 1 0", -5.0 + k as f64 * 0.5, -5.0 + k as f64 * 0.2)).collect();
    std::fs::write(&rays, lines.join("\n")).expect("rays");
    let trace = |scene: &str| {
        let o =
            freeform(&["trace", scene, "--no-cache", "--tolerance", "1e-5", "--rays", rays.to_str().expect("path")]);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let (a, b) = (trace(iges_s), trace(model.to_str().expect("path")));
    assert_eq!(a, b);
    let bad = freeform(&["import", iges_s, "--tolerance=-1"]);
    assert!(!bad.status.success() && stderr(&bad).contains("not a positive number"), "{}", stderr(&bad));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn closed_or_full_standard_output_ends_cleanly() {
    let d = scratch("pipes");
    let model = write_paraboloid(&d);
    let rays = d.join("rays.txt");
    let lines: String = (0..20_000).map(|k| format!("{} 0.1 3 0 0 -1\n", (k % 200) as f64 / 100.0 - 1.0)).collect();
    std::fs::write(&rays, lines).expect("write rays");
    let args = ["trace", model.to_str().expect("path"), "--rays", rays.to_str().expect("path")];
    // `freeform trace ... | head -n1`: the reader goes away after one line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_freeform"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run freeform");
    let mut out = child.stdout.take().expect("piped");
    let mut first = [0u8; 16];
    std::io::Read::read_exact(&mut out, &mut first).expect("the first bytes");
    drop(out);
    let o = child.wait_with_output().expect("freeform ends");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert!(matches!(o.status.code(), Some(0 | 141)), "{:?}: {}", o.status, stderr(&o));
    // `> /dev/full`: the write error is named, the status says it failed.
    if let Ok(full) = std::fs::File::create("/dev/full") {
        let o = Command::new(env!("CARGO_BIN_EXE_freeform")).args(args).stdout(full).output().expect("run freeform");
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("cannot write to standard output"), "{}", stderr(&o));
    }
}

#[test]
fn absurd_counts_in_bezier_files_are_errors_not_allocations() {
    let d = scratch("counts");
    for (name, text) in [
        ("newell.txt", "18446744073709551615\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n"),
        ("newell_verts.txt", "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n18446744073709551615\n0,0,0\n"),
        ("dec.txt", "18446744073709551615 1 18446744073709551615\n"),
        ("huge.txt", "1000000000\n"),
    ] {
        let f = d.join(name);
        std::fs::write(&f, text).expect("write model");
        let o = freeform(&[
            "render",
            f.to_str().expect("path"),
            "--width",
            "8",
            "--height",
            "8",
            "--out",
            d.join("x.png").to_str().expect("path"),
        ]);
        assert!(!o.status.success(), "{name}: accepted");
        let e = stderr(&o);
        assert!(!e.contains("panicked") && e.contains(name), "{name}: {e}");
    }
}

#[test]
fn render_refuses_what_it_cannot_do_before_starting() {
    let d = scratch("refuse");
    let out = d.join("x.png");
    let out = out.to_str().expect("path");
    let o = freeform(&["render", "--spp", "0", "--out", out]);
    assert!(!o.status.success() && stderr(&o).contains("--spp must be at least 1"), "{}", stderr(&o));
    // 107 GB, said before allocating.
    let o = freeform_within("64G", &["render", "--width", "32768", "--height", "32768", "--out", out]);
    let e = stderr(&o);
    assert!(!o.status.success() && e.contains("needs about 107.37 GB; FREEFORM_MEMORY_LIMIT allows 68.72 GB"), "{e}");
    // An unwritable output is an error, and nothing is left behind.
    let o = freeform(&["render", "--width", "16", "--height", "12", "--out", "/nonexistent-dir/x.png"]);
    assert!(!o.status.success() && stderr(&o).contains("cannot write /nonexistent-dir/x.png"), "{}", stderr(&o));
    let o = freeform(&["render", "--width", "16", "--height", "12", "--out", out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(&d).expect("dir").filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("x.png")], "only the image, no temporary file");
}

/// 100,000 teapots (3.2 million patches, about 118 million sub-patches, 68 GB to build) are
/// refused before the build allocates, from the estimate; under a smaller limit the scene file
/// itself stops at the object that takes it over, naming its line. The file is read once.
#[test]
fn scenes_too_big_for_memory_are_refused_before_they_are_built() {
    let d = scratch("big");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let teapot = root.join("data/models/teapot_newell_32patches_306verts.txt").display().to_string();
    let mut text = String::new();
    for i in 0..100_000 {
        let (x, y, z) = (i % 100 * 4, i / 100 % 100 * 4, i / 10_000 * 4);
        text += &format!("[[object]]\nfile = \"{teapot}\"\ntranslate = [{x}, {y}, {z}]\n");
    }
    let scene = d.join("teapots.toml");
    std::fs::write(&scene, text).expect("write scene");
    let scene = scene.to_str().expect("path");
    let out = d.join("x.png");
    let args = ["render", scene, "--width", "16", "--height", "12", "--out", out.to_str().expect("path")];
    let o = freeform_within("8G", &args);
    let e = stderr(&o);
    assert!(!o.status.success() && !e.contains("panicked"), "{e}");
    assert!(e.contains("building 3200000 patches and 0 triangles for tracing"), "{e}");
    assert!(e.contains("GB; FREEFORM_MEMORY_LIMIT allows 8.59 GB"), "{e}");
    let o = freeform_within("100M", &args);
    let e = stderr(&o);
    assert!(!o.status.success() && !e.contains("panicked"), "{e}");
    // Each teapot is 32 patches of 396 bytes: the 8,275th object crosses 100 MiB.
    assert!(e.contains("teapots.toml:24823: the scene up to this object (264800 patches, 0 triangles)"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_worker_that_never_says_hello_is_dropped_and_named() {
    let d = scratch("hello");
    let out = d.join("x.png");
    let o = freeform(&[
        "render",
        "--threads",
        "0",
        "--worker-cmd",
        "sleep 100000",
        "--worker-timeout",
        "1",
        "--width",
        "16",
        "--height",
        "12",
        "--out",
        out.to_str().expect("path"),
    ]);
    let e = stderr(&o);
    assert!(!o.status.success(), "{e}");
    assert!(e.contains("`sleep 100000` dropped: did not answer the hello within 1.0 s"), "{e}");
    assert!(e.contains("every worker was dropped"), "{e}");
}

/// Every number a scene may hold at the top of its allowed range (3e38, just below where the
/// renderer's f32 overflows) at once: lights, environment, ambient, background, Phong, glass
/// and car paint; rendered to EXR with extreme exposures, interleaved or not, every pixel is
/// finite.
#[test]
fn scenes_at_the_edges_of_every_allowed_range_render_finite_pixels() {
    let d = scratch("edges");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let teapot = root.join("data/models/teapot_newell_32patches_306verts.txt").display().to_string();
    let map = root.join("data/envmaps/studio_small_03_1k.hdr").display().to_string();
    let big = "3e38";
    let c = format!("[{big}, {big}, {big}]");
    let scene = format!(
        "background = {c}\nambient = {big}\n\
         [environment]\nfile = \"{map}\"\nintensity = {big}\nrotation = 1e300\n\
         [[light]]\ndirection = [0, 1, 0]\nintensity = {c}\n\
         [[light]]\nposition = [0, 5, 5]\nintensity = {c}\n\
         [[material]]\nname = \"phong\"\ndiffuse = {c}\nspecular = {c}\nshininess = {big}\n\
         [[material]]\nname = \"glass\"\nkind = \"glass\"\ntint = {c}\nior = {big}\n\
         [[material]]\nname = \"paint\"\nkind = \"car_paint\"\ndiffuse = {c}\nflake = {c}\nflake_shininess = {big}\n\
         [[object]]\nfile = \"{teapot}\"\nmaterial = \"phong\"\n\
         [[object]]\nfile = \"{teapot}\"\nmaterial = \"glass\"\ntranslate = [4, 0, 0]\n\
         [[object]]\nfile = \"{teapot}\"\nmaterial = \"paint\"\ntranslate = [-4, 0, 0]\n"
    );
    let file = d.join("edges.toml");
    std::fs::write(&file, scene).expect("write scene");
    // Interleaved sampling (the discontinuity buffer's sums and ratios) in one run.
    for (exposure, interleave) in [("-100", "0"), ("0", "3"), ("100", "5")] {
        let out = d.join(format!("edges{exposure}.exr"));
        let o = freeform(&[
            "render",
            file.to_str().unwrap_or_default(),
            "--width",
            "40",
            "--height",
            "30",
            "--spp",
            "2",
            &format!("--exposure={exposure}"),
            "--interleave",
            interleave,
            "--out",
            out.to_str().unwrap_or_default(),
        ]);
        assert!(o.status.success(), "exposure {exposure}: {}", stderr(&o));
        let image = exr::prelude::read_first_rgba_layer_from_file(
            &out,
            |size, _| vec![[0f32; 3]; size.width() * size.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * 40 + pos.x()] = [r, g, b],
        )
        .expect("decode the EXR");
        let pixels = &image.layer_data.channel_data.pixels;
        assert_eq!(pixels.len(), 40 * 30);
        let bad = pixels.iter().filter(|p| !p.iter().all(|c| c.is_finite() && *c >= 0.0)).count();
        assert_eq!(bad, 0, "exposure {exposure}: {bad} pixels not finite and non-negative");
        assert!(pixels.iter().any(|p| p[0] > 0.0), "exposure {exposure}: the image is black");
    }
}

#[test]
fn gui_on_a_file_that_cannot_be_read_exits_with_the_error() {
    // Refused before any window opens, so no display is needed.
    let o = freeform(&["gui", "/nonexistent/model.igs"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("/nonexistent/model.igs") && e.contains("No such file"), "{e}");
}
