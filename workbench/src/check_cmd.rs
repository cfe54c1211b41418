//! `freeform check MODEL`: the continuity report across patch edges (G0 gap, G1 normal
//! angle, G2 curvature difference; [`renderer::continuity`]), worst edges first, for scripts
//! and CI: the exit status fails when an edge exceeds a tolerance.

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use renderer::continuity::{Report, SharedEdge, Tolerances, check};

#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    /// A model or scene file (IGES, STEP, .ffmodel, Bézier patches, scene .toml).
    pub model: PathBuf,
    #[command(flatten)]
    pub model_args: crate::ModelArgs,
    /// The largest gap allowed, in model units (default: 1e-5 of the diagonal of the
    /// patches' bounds as trimmed).
    #[arg(long)]
    pub g0: Option<f64>,
    /// The largest normal angle allowed: degrees, `0.1` or `0.1deg` (default 0.1 degrees).
    #[arg(long, default_value = "0.1deg")]
    pub g1: String,
    /// The largest difference of the normal curvatures across an edge, 1 / model units
    /// (default: reported, not checked).
    #[arg(long)]
    pub g2: Option<f64>,
    /// Edges closer than this lie on each other (default: 10 times the G0 tolerance); a
    /// wider gap is an opening, not a seam.
    #[arg(long)]
    pub near: Option<f64>,
    /// Rows of the worst-edges table.
    #[arg(long, default_value_t = 20)]
    pub worst: usize,
}

fn degrees(s: &str) -> anyhow::Result<f64> {
    let t = s.trim().trim_end_matches("deg").trim_end_matches('°').trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => bail!("--g1 `{s}`: expected an angle in degrees such as 0.1 or 0.1deg"),
    }
}

fn positive(v: Option<f64>, what: &str) -> anyhow::Result<Option<f64>> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => bail!("{what} must be a positive number, found {x}"),
        v => Ok(v),
    }
}

/// The report as text: a summary line, then the worst `rows` edges.
pub fn format_report(r: &Report, tol: &Tolerances, rows: usize, part_of: impl Fn(u32) -> String) -> String {
    let mut s = String::new();
    let failing = r.failing(tol);
    let g2 = tol.g2.map_or("not checked".to_string(), |t| format!("{t:.3e}"));
    s += &format!(
        "{} shared edges among {} patch edges (lying within {:.3e}; left out: {} collapsed, {} of slivers); tolerances G0 {:.3e}, G1 {} deg, G2 {g2}: {failing} exceed\n",
        r.edges.len(),
        r.edges_considered,
        r.near,
        r.collapsed,
        r.slivers,
        tol.g0,
        tol.g1,
    );
    let worst = |f: fn(&SharedEdge) -> f64| r.edges.iter().map(f).fold(0.0, f64::max);
    s += &format!(
        "worst G0 {:.3e}, worst G1 {:.4} deg, worst G2 {:.3e}\n",
        worst(|e| e.g0),
        worst(|e| e.g1),
        worst(|e| e.g2)
    );
    s += "| # | patch (edge) | patch (edge) | G0 gap | G1 deg | G2 | at | fails |\n|---:|---|---|---:|---:|---:|---|---|\n";
    for (k, e) in r.edges.iter().take(rows).enumerate() {
        let f = e.fails(tol);
        let fails: Vec<&str> = ["G0", "G1", "G2"].iter().zip(f).filter(|(_, x)| *x).map(|(n, _)| *n).collect();
        s += &format!(
            "| {} | {} {} ({}) | {} {} ({}) | {:.3e} | {:.4} | {:.3e} | {:.4}, {:.4}, {:.4} | {} |\n",
            k + 1,
            e.a.patch,
            part_of(e.a.patch),
            e.a.name(),
            e.b.patch,
            part_of(e.b.patch),
            e.b.name(),
            e.g0,
            e.g1,
            e.g2,
            e.at.x,
            e.at.y,
            e.at.z,
            if fails.is_empty() { "-".to_string() } else { fails.join(" ") }
        );
    }
    s
}

pub fn run(a: &CheckArgs) -> anyhow::Result<()> {
    let scene = crate::load_scene_with(Some(&a.model), &a.model_args)?;
    let ts = crate::trace_scene(&scene, &a.model_args)?;
    let diagonal = renderer::continuity::patch_box(&ts).diagonal();
    let g0 = positive(a.g0, "--g0")?.unwrap_or(1e-5 * diagonal);
    let tol = Tolerances { g0, g1: degrees(&a.g1)?, g2: positive(a.g2, "--g2")? };
    let near = positive(a.near, "--near")?.unwrap_or(10.0 * g0);
    let t0 = std::time::Instant::now();
    let mut report = check(&scene.geometry, &ts.trims, near);
    eprintln!("note: {} patch edges checked in {:.2} s", report.edges_considered, t0.elapsed().as_secs_f64());
    report.sort_worst_first(&tol);
    let part_of = |patch: u32| {
        scene
            .parts
            .iter()
            .find(|p| p.patches.iter().any(|r| r.contains(&patch)))
            .map_or(String::new(), |p| format!("[{}]", p.name))
    };
    print!("{}", format_report(&report, &tol, a.worst, part_of));
    let failing = report.failing(&tol);
    if failing > 0 {
        bail!("{failing} of {} shared edges exceed the tolerances", report.edges.len());
    }
    Ok(())
}
