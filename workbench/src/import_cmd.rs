//! `freeform import`: convert an IGES file and print the conversion report, as the paper
//! reports its C-Class import (surfaces, 2D curves, contours -> patches, trim segments), with
//! the measured error, the preprocess the renderer then does (culling), time and memory.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use renderer::trace_scene::{GeometrySettings, TraceScene};

use crate::ModelArgs;

#[derive(Args, Debug, Clone)]
pub struct ImportArgs {
    /// The IGES (.igs, .iges) or STEP (.stp, .step) file.
    pub file: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Also write the converted model to this file (the model cache's format, .ffmodel).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The report as a table: what came in, what went out, how accurate, how long, how big.
pub fn report_table(r: &import::iges::Report, ts: &TraceScene, load_seconds: f64, cached: bool) -> String {
    let mut s = String::new();
    let trims = &ts.trims.stats;
    let row = |s: &mut String, k: &str, v: String| {
        let _ = writeln!(s, "| {k} | {v} |");
    };
    let _ = writeln!(s, "| | |\n|---|---:|");
    if r.format == "STEP" {
        row(&mut s, "format", format!("STEP ({})", r.schema));
    }
    row(&mut s, "entities", r.entities.to_string());
    if r.format == "STEP" {
        row(&mut s, "faces", r.faces.to_string());
        row(&mut s, "surfaces by type", r.surface_summary());
        row(&mut s, "parts (placed instances)", r.parts.to_string());
        row(&mut s, "colours", r.colours.to_string());
        row(&mut s, "unit", r.units.clone());
    }
    row(&mut s, "input surfaces (NURBS and analytic)", r.nurbs_surfaces.to_string());
    row(&mut s, "trimmed surfaces", r.trimmed_surfaces.to_string());
    row(&mut s, "input 2D trim curves", r.trim_curves.to_string());
    row(&mut s, "contours (loops)", r.loops.to_string());
    row(&mut s, "Bézier pieces (exact / approximated)", format!("{} / {}", r.exact_pieces, r.approximated_pieces));
    row(
        &mut s,
        "degree-reduced pieces (guaranteed bound)",
        format!("{} ({:.3e} {})", r.reduced_pieces, r.max_reduction_bound, r.units),
    );
    row(&mut s, "output patches", r.patches.to_string());
    row(&mut s, "patches by degree (u x v)", r.kinds_summary());
    row(&mut s, "output trim segments", r.trim_segments.to_string());
    row(&mut s, "patches culled by their trims", trims.culled_patches.to_string());
    row(&mut s, "sub-patches (culled)", format!("{} ({})", ts.stats.subpatches, trims.culled_subpatches));
    row(&mut s, "failed / blanked surfaces", format!("{} / {}", r.failed, r.blanked));
    row(&mut s, "skipped entity types", r.skipped_summary());
    row(
        &mut s,
        "tolerance",
        format!(
            "{:.3e} {} ({:.0e} of the diagonal {:.4})",
            r.tolerance,
            r.units,
            r.tolerance / r.diagonal.max(1e-300),
            r.diagonal
        ),
    );
    row(&mut s, "measured max / RMS surface error", format!("{:.3e} / {:.3e} {}", r.max_error, r.rms_error, r.units));
    row(&mut s, "max trim-curve error (of its domain)", format!("{:.1e}", r.max_trim_error));
    let conversion = if cached {
        format!("{load_seconds:.3} s from the cache (conversion took {:.3} s)", r.seconds)
    } else {
        format!("{load_seconds:.3} s",)
    };
    row(&mut s, "load", conversion);
    row(&mut s, "preprocess (split + BVH)", format!("{:.3} s", ts.stats.split_seconds + ts.stats.bvh_seconds));
    row(&mut s, "renderer memory", format!("{:.2} MB", ts.stats.memory_bytes as f64 / 1e6));
    row(&mut s, "peak memory (process)", peak_memory_mb().map_or_else(|| "n/a".into(), |m| format!("{m:.1} MB")));
    s
}

/// The process's peak resident memory (`VmHWM` in /proc/self/status; Linux only).
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

pub fn run(a: &ImportArgs) -> anyhow::Result<()> {
    if !import::FileKind::of(&a.file).is_exchange() {
        bail!("{}: `freeform import` reads IGES (.igs, .iges) and STEP (.stp, .step) files", a.file.display());
    }
    let start = Instant::now();
    let opts = a.model.options();
    let loaded = import::load_with(&a.file, &opts).with_context(|| format!("cannot import {}", a.file.display()))?;
    let load_seconds = start.elapsed().as_secs_f64();
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let Some(report) = &loaded.report else { bail!("{}: no conversion report", a.file.display()) };
    let cached = loaded.warnings.iter().any(|w| w.contains("read from the model cache"));
    let ts = TraceScene::try_build(&loaded.scene, &GeometrySettings::default())?;
    crate::print_out(&format!("{}\n\n{}\n", a.file.display(), report_table(report, &ts, load_seconds, cached)))?;
    if let Some(out) = &a.out {
        let bytes = std::fs::read(&a.file).with_context(|| format!("cannot read {}", a.file.display()))?;
        let key = import::cache::CacheKey::new(&bytes, opts.tolerance, opts.conversion);
        let kept: Vec<String> = loaded.warnings.iter().filter(|w| !w.contains("model cache")).cloned().collect();
        import::cache::write(out, &key, &loaded.scene, report, &kept)
            .with_context(|| format!("cannot write {}", out.display()))?;
        crate::print_out(&format!("wrote {}\n", out.display()))?;
    }
    Ok(())
}
