//! The `import` group: IGES conversion time, patches and measured error against the
//! tolerance (1e-2 to 1e-5 of the model's diagonal), the trade-off `--tolerance` offers; peak
//! memory of a whole `freeform import` process for the largest file; the time to open the
//! converted model from the cache; and STEP load time and memory beside IGES (each OCC model
//! in both forms, and the shared STEP files).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use import::LoadOptions;

use super::report::{Report, Row, Series, plot};

const TOLERANCES: [f64; 4] = [1e-2, 1e-3, 1e-4, 1e-5];

/// The models measured: the repo's largest files, and the shared propeller when present.
fn models() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut v: Vec<PathBuf> = [
        "data/models/iges/impeller.igs",
        "data/models/occ/carbody.igs",
        "data/models/iges/beetle_front_hood.igs",
        "data/models/iges/bearing.iges",
        "data/models/occ/knob.igs",
    ]
    .iter()
    .map(|f| root.join(f))
    .collect();
    let shared = root.join("../shared/data/models/iges/bladex_propeller_and_shaft.iges");
    if shared.exists() {
        v.push(shared);
    }
    v
}

/// Peak memory of `freeform import FILE --tolerance T --no-cache` in its own process (MB).
fn peak_memory(file: &Path, tol: f64) -> Option<f64> {
    let exe = std::env::current_exe().ok()?;
    let out = Command::new(exe)
        .args(["import", &file.to_string_lossy(), "--no-cache", &format!("--tolerance={tol}")])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("| peak memory"))?;
    line.split('|').nth(2)?.trim().trim_end_matches(" MB").parse().ok()
}

pub fn run(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let mut md = String::from(
        "| model | tolerance (of diagonal) | patches | trim segments | max error / tolerance | RMS error (of diagonal) | convert s | peak MB (process) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut series = Vec::new();
    let models = models();
    let models = if quick { &models[..1] } else { &models[..] };
    for (k, file) in models.iter().enumerate() {
        let name = file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let mut points = Vec::new();
        for tol in TOLERANCES {
            let start = Instant::now();
            let l = import::load_with(
                file,
                &LoadOptions { tolerance: tol, conversion: import::iges::Conversion::Bicubic, ..Default::default() },
            )
            .with_context(|| format!("bench model {}", file.display()))?;
            let seconds = start.elapsed().as_secs_f64();
            let r = l.report.context("an IGES report")?;
            let peak = if k == 0 && !quick { peak_memory(file, tol) } else { None };
            md.push_str(&format!(
                "| {name} | {tol:.0e} | {} | {} | {:.3} | {:.2e} | {seconds:.3} | {} |\n",
                r.patches,
                r.trim_segments,
                r.max_error / r.tolerance.max(1e-300),
                r.rms_error / r.diagonal.max(1e-300),
                peak.map_or_else(String::new, |m| format!("{m:.1}"))
            ));
            points.push((r.patches as f64, r.max_error / r.diagonal.max(1e-300)));
            rep.rows.push(Row {
                group: "import".into(),
                scene: name.clone(),
                method: "convert".into(),
                setting: format!("tolerance {tol:.0e}"),
                build_s: Some(seconds),
                memory_bytes: peak.map(|m| (m * 1024.0 * 1024.0) as usize),
                primitives: Some(r.patches),
                max_error: Some(r.max_error / r.diagonal.max(1e-300)),
                rms_error: Some(r.rms_error / r.diagonal.max(1e-300)),
                ..Row::default()
            });
        }
        series.push(Series { label: name, points });
    }
    // Opening from the cache: the first load converts and writes it, the second reads it.
    let dir = std::env::temp_dir().join(format!("freeform-bench-cache-{}", std::process::id()));
    let opts = LoadOptions { cache_dir: Some(dir.clone()), ..LoadOptions::default() };
    let mut cache_md =
        String::from("| model | convert and write s | read from cache s | speed-up |\n|---|---:|---:|---:|\n");
    for file in models {
        let name = file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let t0 = Instant::now();
        import::load_with(file, &opts)?;
        let write = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let l = import::load_with(file, &opts)?;
        let read = t1.elapsed().as_secs_f64();
        anyhow::ensure!(
            l.warnings.iter().any(|w| w.contains("read from the model cache")),
            "{name}: the cache was not used"
        );
        cache_md.push_str(&format!("| {name} | {write:.3} | {read:.4} | {:.0}x |\n", write / read.max(1e-9)));
        rep.rows.push(Row {
            group: "import".into(),
            scene: name,
            method: "cache read".into(),
            setting: "tolerance 1e-4".into(),
            build_s: Some(read),
            ..Row::default()
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    let step_md = step_beside_iges(rep, quick)?;
    let big_md = if quick { String::new() } else { big_scene(rep, out)? };
    plot(
        &out.join("import_error_vs_patches.png"),
        "IGES conversion: max error against patches (tolerance 1e-2 .. 1e-5)",
        "bicubic patches",
        "max error / diagonal",
        &series,
    )?;
    rep.section(
        "Import (IGES to bicubic Bézier patches)",
        &format!(
            "Each model converted at each tolerance (relative to its bounding-box diagonal); the error is measured \
             (every output patch sampled on a 9 x 9 grid against its source surface), never estimated. Peak memory \
             is that of a whole `freeform import --no-cache` process. Plot: `import_error_vs_patches.png`.\n\n{md}\n\
             Opening a converted model from the cache (default tolerance 1e-4):\n\n{cache_md}\n{step_md}\n{big_md}"
        ),
    );
    Ok(())
}

/// The STEP files measured beside their IGES form (OCC models: `NAME.igs` and `NAME.stp.gz`),
/// then the STEP files that have no IGES form.
fn step_files() -> (Vec<(PathBuf, PathBuf)>, Vec<PathBuf>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let pairs = ["bottle", "bracket", "carbody", "holeplate", "knob"]
        .iter()
        .map(|n| (root.join(format!("occ/{n}.igs")), root.join(format!("occ/{n}.stp.gz"))))
        .collect();
    let alone = ["splinecage.stp", "linkrods.step.gz", "Ventilator.stp.gz", "race_car_nose.stp.gz"]
        .iter()
        .map(|n| root.join("step").join(n))
        .collect();
    (pairs, alone)
}

/// Exact conversion (no cache) of each file: load seconds in this process and the peak memory
/// of a whole `freeform import --no-cache` process; the rows and the table.
fn step_beside_iges(rep: &mut Report, quick: bool) -> anyhow::Result<String> {
    let mut md = String::from(
        "STEP beside IGES: each OCC model in both forms (the STEP form written by OpenCASCADE from the IGES), \
         then the shared STEP files; exact conversion, no cache. Load: parse, faces, trims and conversion in this \
         process (best of 3); peak: a whole `freeform import --no-cache` process.\n\n\
         | model | format | faces | patches | trim segments | load s | peak MB (process) |\n|---|---|---:|---:|---:|---:|---:|\n",
    );
    let (pairs, alone) = step_files();
    let mut files: Vec<PathBuf> = pairs.into_iter().flat_map(|(i, s)| [i, s]).collect();
    files.extend(alone);
    if quick {
        files.truncate(2);
    }
    for file in files {
        let name = file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let step = import::FileKind::of(&file) == import::FileKind::Step;
        let mut best = f64::INFINITY;
        let mut report = None;
        for _ in 0..if quick { 1 } else { 3 } {
            let t0 = Instant::now();
            let l = import::load_with(&file, &LoadOptions::default())
                .with_context(|| format!("bench model {}", file.display()))?;
            best = best.min(t0.elapsed().as_secs_f64());
            report = l.report;
        }
        let r = report.context("a conversion report")?;
        let peak = if quick { None } else { peak_memory(&file, 1e-4) };
        let faces = if step { r.faces } else { r.nurbs_surfaces };
        md.push_str(&format!(
            "| {name} | {} | {faces} | {} | {} | {best:.3} | {} |\n",
            if step { "STEP" } else { "IGES" },
            r.patches,
            r.trim_segments,
            peak.map_or_else(String::new, |m| format!("{m:.1}"))
        ));
        rep.rows.push(Row {
            group: "import".into(),
            scene: name,
            method: if step { "load STEP".into() } else { "load IGES".into() },
            setting: "exact".into(),
            build_s: Some(best),
            memory_bytes: peak.map(|m| (m * 1024.0 * 1024.0) as usize),
            primitives: Some(r.patches),
            max_error: Some(r.max_error / r.diagonal.max(1e-300)),
            rms_error: Some(r.rms_error / r.diagonal.max(1e-300)),
            ..Row::default()
        });
    }
    Ok(md)
}

/// Impellers placed by the scene file [`big_scene`] writes (75 x 4,690 = 351,750 patches).
const IMPELLERS: usize = 75;

/// A scene of 75 impellers (over 350k patches, the paper's car had 320k) opened twice by
/// `freeform render` in its own process with a fresh cache folder: the first run converts,
/// splits, builds the BVH and writes the build; the second reads it. Each run's load and build
/// seconds and peak memory, as the process reports them, and its wall time.
fn big_scene(rep: &mut Report, out: &Path) -> anyhow::Result<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let impeller = root.join("data/models/iges/impeller.igs");
    let scene = out.join("impellers.toml");
    let mut text = String::new();
    for i in 0..IMPELLERS {
        let (x, y) = ((i % 9) as f64 * 150.0, (i / 9) as f64 * 150.0);
        text += &format!("[[object]]\nfile = \"{}\"\ntranslate = [{x}, {y}, 0]\n", impeller.display());
    }
    std::fs::write(&scene, text).with_context(|| format!("cannot write {}", scene.display()))?;
    let cache = std::env::temp_dir().join(format!("freeform-bench-build-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    let exe = std::env::current_exe()?;
    let image = out.join("impellers.png");
    let mut md = format!(
        "A scene of {IMPELLERS} impellers opened by `freeform render` (64 x 48, 1 spp) in its own process, twice \
         with one fresh cache folder: the first run builds and writes the split and BVH, the second reads them.\n\n\
         | run | patches | sub-patches | load s | build s | wall s (whole process) | peak MB |\n\
         |---|---:|---:|---:|---:|---:|---:|\n"
    );
    for run in ["first (build, write)", "again (from the cache)"] {
        let t0 = Instant::now();
        let o = Command::new(&exe)
            .env("FREEFORM_CACHE_DIR", &cache)
            .args(["render", &scene.to_string_lossy(), "--width", "64", "--height", "48", "--spp", "1"])
            .arg("--out")
            .arg(&image)
            .output()?;
        let wall = t0.elapsed().as_secs_f64();
        let err = String::from_utf8_lossy(&o.stderr);
        anyhow::ensure!(o.status.success(), "render of {}: {err}", scene.display());
        let field = |name: &str, unit: &str| -> Option<f64> {
            let at = err.find(&format!("{name} "))? + name.len() + 1;
            err[at..].split(unit).next()?.trim().parse().ok()
        };
        let (load, build, peak) = (field("load", " s"), field("build", " s"), field("peak memory", " MB"));
        let before = |tag: &str| err.split(tag).next().and_then(|s| s.rsplit(' ').next()).unwrap_or("?").to_owned();
        let (patches, subs) = (before(" patches ->"), before(" sub-patches"));
        let show = |x: Option<f64>, d: usize| x.map_or_else(|| "?".into(), |v| format!("{v:.d$}"));
        md += &format!(
            "| {run} | {patches} | {subs} | {} | {} | {wall:.2} | {} |\n",
            show(load, 3),
            show(build, 3),
            show(peak, 0)
        );
        rep.rows.push(Row {
            group: "import".into(),
            scene: format!("{IMPELLERS} impellers"),
            method: "open scene".into(),
            setting: run.into(),
            build_s: Some(wall),
            memory_bytes: peak.map(|m| (m * 1024.0 * 1024.0) as usize),
            primitives: patches.parse().ok(),
            ..Row::default()
        });
    }
    let _ = std::fs::remove_dir_all(&cache);
    Ok(md)
}
