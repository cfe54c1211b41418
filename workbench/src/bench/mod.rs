//! `freeform bench`: speed against error, per group, into DIR/report.md, DIR/results.csv and
//! PNG plots. Each group runs alone with `--only GROUP` in a few minutes at most.

pub mod btf;
pub mod cad;
pub mod geometry;
pub mod import;
pub mod lighting;
pub mod measure;
pub mod rays;
pub mod report;
pub mod scenes;
pub mod session;
pub mod trimming;

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Run one group only: geometry, cad, rays, session, trimming, import, btf or lighting.
    #[arg(long)]
    pub only: Option<String>,
    /// Fewer settings and rays: a smoke run in seconds (numbers are noisier).
    #[arg(long)]
    pub quick: bool,
}

pub const GROUPS: &[&str] = &["geometry", "cad", "rays", "session", "trimming", "import", "btf", "lighting"];

pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    if let Some(g) = &a.only
        && !GROUPS.contains(&g.as_str())
    {
        bail!("unknown bench group `{g}`; the groups are: {}", GROUPS.join(", "));
    }
    std::fs::create_dir_all(&a.out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", a.out.display()))?;
    let mut rep = report::Report::default();
    rep.section(
        "Machine",
        &format!(
            "{} threads available; release build; all errors are distances in scene units against a \
             reference intersector (subdivision only, tolerance 1e-13 of the patch size).",
            rayon::current_num_threads()
        ),
    );
    let wants = |g: &str| a.only.as_deref().is_none_or(|o| o == g);
    if wants("geometry") {
        geometry::run(&mut rep, &a.out, a.quick)?;
    }
    if wants("cad") {
        cad::run(&mut rep, a.quick)?;
    }
    if wants("rays") {
        rays::run(&mut rep, &a.out, a.quick)?;
    }
    if wants("session") {
        session::run(&mut rep, &a.out, a.quick)?;
    }
    if wants("trimming") {
        trimming::run(&mut rep, a.quick)?;
    }
    if wants("import") {
        import::run(&mut rep, &a.out, a.quick)?;
    }
    if wants("lighting") {
        lighting::run(&mut rep, &a.out, a.quick)?;
    }
    if wants("btf") {
        btf::run(&mut rep, &a.out, a.quick)?;
    }
    rep.write(&a.out)?;
    eprintln!("wrote {}", a.out.join("report.md").display());
    Ok(())
}
