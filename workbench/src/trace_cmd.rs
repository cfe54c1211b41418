//! `freeform trace`: exact ray queries, one ray per line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use rayon::prelude::*;
use renderer::glam::DVec3;
use renderer::math::Ray;
use renderer::stats::Event;
use renderer::trace_scene::{Hit, HitKind, TraceScene};
use renderer::trim::TrimState;

use crate::load_scene_with;

#[derive(Args, Debug, Clone)]
pub struct TraceArgs {
    /// Scene file (.toml), Bézier patch text file or OBJ mesh.
    pub scene: PathBuf,
    #[command(flatten)]
    pub model: crate::ModelArgs,
    /// Rays, one `ox oy oz dx dy dz` per line; `-` reads standard input.
    #[arg(long)]
    pub rays: PathBuf,
    /// Where to write the answers (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Report every hit along each ray, not only the closest.
    #[arg(long, conflicts_with = "any")]
    pub all: bool,
    /// Ask only whether anything is hit (the shadow-ray query, which stops at the first hit it
    /// finds): one `hit` or `miss` per line.
    #[arg(long, conflicts_with = "details")]
    pub any: bool,
    /// Append the Newton steps, whether the fallback ran and the trim state (`untrimmed`,
    /// `kept`; with `--all` also the `trimmed` hits the trims cut away) to each hit.
    #[arg(long)]
    pub details: bool,
    /// Print to standard error the rays, hits, the seconds spent tracing alone (no reading or
    /// formatting of text), Mrays/s, and per-stage counts per ray from a second, counted run.
    #[arg(long)]
    pub stats: bool,
    /// Threads to trace on (default: all).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Trace the rays this many times and report the fastest run with `--stats` (this
    /// machine's speed drifts; a profiler sees the tracing, not the text).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Trace with the slow reference intersector the benches measure errors against
    /// (subdivision only, to 1e-13 of the patch size, no Newton fast path).
    #[arg(long)]
    pub reference: bool,
}

/// Parses ray lines; errors name the file and line.
pub fn parse_rays(text: &str, file: &Path) -> anyhow::Result<Vec<Ray>> {
    let mut rays = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let at = || format!("{}:{}", file.display(), i + 1);
        let nums: Vec<f64> = body
            .split_whitespace()
            .map(|f| f.parse::<f64>().with_context(|| format!("{}: `{f}` is not a number", at())))
            .collect::<Result<_, _>>()?;
        if nums.len() != 6 {
            bail!("{}: expected 6 numbers `ox oy oz dx dy dz`, found {}", at(), nums.len());
        }
        if nums.iter().any(|x| !x.is_finite()) {
            bail!("{}: NaN or infinite value", at());
        }
        let (o, d) = (DVec3::new(nums[0], nums[1], nums[2]), DVec3::new(nums[3], nums[4], nums[5]));
        if d.length_squared() == 0.0 || !d.length_squared().is_normal() {
            bail!("{}: the direction has zero length", at());
        }
        rays.push(Ray::new(o, d));
    }
    Ok(rays)
}

fn write_hit(out: &mut String, h: &Hit, details: Option<TrimState>) {
    let p = h.point;
    let _ = write!(out, "{} {} {} {} ", h.t, p.x, p.y, p.z);
    match h.kind {
        HitKind::Patch { patch, u, v, steps, fallback } => {
            let _ = write!(out, "{patch} {u} {v}");
            if let Some(state) = details {
                let _ = write!(out, " {steps} {} {}", if fallback { "fallback" } else { "newton" }, state.label());
            }
        }
        HitKind::Triangle { index, b1, b2 } => {
            let _ = write!(out, "tri:{index} {b1} {b2}");
        }
    }
}

/// The hits of every ray (the query alone: no text).
pub fn query(ts: &TraceScene, rays: &[Ray], all: bool, details: bool) -> Vec<Vec<(Hit, TrimState)>> {
    let eps = ts.self_epsilon();
    rays.par_iter()
        .map(|r| {
            // Hits closer than the scene's self-intersection distance are the origin's own surface.
            let ray = r.with_range(eps / r.dir.length(), f64::INFINITY);
            match (all, details) {
                (true, true) => ts.intersect_all_classified(&ray),
                (true, false) => ts.intersect_all(&ray).into_iter().map(|h| (h, TrimState::Kept)).collect(),
                (false, false) => ts.intersect(&ray).into_iter().map(|h| (h, TrimState::Kept)).collect(),
                (false, true) => ts.intersect(&ray).into_iter().map(|h| (h, ts.trim_state(&h))).collect(),
            }
        })
        .collect()
}

/// Answers every ray: one line each.
pub fn answer(ts: &TraceScene, rays: &[Ray], all: bool, details: bool) -> String {
    format_answers(&query(ts, rays, all, details), details)
}

fn format_answers(answers: &[Vec<(Hit, TrimState)>], details: bool) -> String {
    let lines: Vec<String> = answers
        .par_iter()
        .map(|hits| {
            let mut s = String::new();
            if hits.is_empty() {
                s.push_str("miss");
            }
            for (k, (h, state)) in hits.iter().enumerate() {
                if k > 0 {
                    s.push_str(" ; ");
                }
                write_hit(&mut s, h, details.then_some(*state));
            }
            s.push('\n');
            s
        })
        .collect();
    lines.concat()
}

/// What `--stats` reports of the timed run.
struct Timed<'a> {
    rays: usize,
    hits: usize,
    fallback_hits: Option<usize>,
    seconds: f64,
    query: &'a str,
    threads: usize,
    repeat: u32,
}

/// `--stats`: the timed run's figures, then the counts of `recount`, a second run of the same
/// queries.
fn print_stats(ts: &TraceScene, t: &Timed, recount: impl FnOnce()) {
    let n = t.rays.max(1) as f64;
    let b = &ts.stats;
    eprintln!(
        "stats: scene: {} patches in {} sub-patches, {} triangles, {} BVH nodes, {:.2} MB; split {:.3} s, BVH {:.3} s when built",
        b.patches,
        b.subpatches,
        b.triangles,
        b.nodes,
        b.memory_bytes as f64 / 1e6,
        b.split_seconds,
        b.bvh_seconds
    );
    eprintln!(
        "stats: {} rays, {} hit, {} query on {} thread{}: {:.6} s tracing alone{}, {:.3} Mrays/s",
        t.rays,
        t.hits,
        t.query,
        t.threads,
        if t.threads == 1 { "" } else { "s" },
        t.seconds,
        if t.repeat > 1 { format!(" (fastest of {} runs)", t.repeat) } else { String::new() },
        t.rays as f64 / t.seconds.max(f64::MIN_POSITIVE) / 1e6
    );
    renderer::stats::start();
    recount();
    let counts = renderer::stats::finish();
    eprintln!("stats: per ray (a second, counted run):");
    for (e, c) in Event::ALL.iter().zip(counts) {
        eprintln!("stats:   {:<30} {:>10.4}", e.label(), c as f64 / n);
    }
    if let Some(f) = t.fallback_hits {
        eprintln!("stats:   {:<30} {:>10.4}", "hits by the fallback", f as f64 / n);
    }
}

/// Whether each ray hits anything (`--any`).
pub fn occluded(ts: &TraceScene, rays: &[Ray]) -> Vec<bool> {
    let eps = ts.self_epsilon();
    rays.par_iter().map(|r| ts.occluded(&r.with_range(eps / r.dir.length(), f64::INFINITY))).collect()
}

/// Runs `f` `repeat` times: its last answer and its fastest time.
fn fastest<T>(repeat: u32, mut f: impl FnMut() -> T) -> (T, f64) {
    let mut seconds = f64::INFINITY;
    let mut answer = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        answer = Some(f());
        seconds = seconds.min(t0.elapsed().as_secs_f64());
    }
    (answer.expect("run at least once"), seconds)
}

pub fn run(a: &TraceArgs) -> anyhow::Result<()> {
    let scene = load_scene_with(Some(&a.scene), &a.model)?;
    scene.validate().with_context(|| format!("{}", a.scene.display()))?;
    let text = if a.rays.as_os_str() == "-" {
        std::io::read_to_string(std::io::stdin()).context("cannot read rays from standard input")?
    } else {
        std::fs::read_to_string(&a.rays).with_context(|| format!("cannot read {}", a.rays.display()))?
    };
    let rays = parse_rays(&text, &a.rays)?;
    let mut ts = crate::trace_scene(&scene, &a.model)?;
    if a.reference {
        ts.settings.intersect = renderer::intersect::IntersectSettings::reference();
    }
    for w in &ts.trims.warnings {
        eprintln!("warning: {w}");
    }
    if !ts.trims.is_empty() {
        let st = ts.trims.stats;
        eprintln!(
            "trims: {} surfaces, {} loops, {} segments; {} trimmed patches ({} culled), {} of {} sub-patches culled, {} bounds shrunk",
            st.surfaces,
            st.loops,
            st.segments,
            st.trimmed_patches,
            st.culled_patches,
            st.culled_subpatches,
            st.trimmed_subpatches,
            st.shrunk_subpatches
        );
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads.unwrap_or(0)).build()?;
    let threads = pool.current_num_threads();
    let timed = |rays_hit: usize, fallback_hits, seconds, query| Timed {
        rays: rays.len(),
        hits: rays_hit,
        fallback_hits,
        seconds,
        query,
        threads,
        repeat: a.repeat,
    };
    let out = if a.any {
        let (answers, seconds) = pool.install(|| fastest(a.repeat, || occluded(&ts, &rays)));
        if a.stats {
            let t = timed(answers.iter().filter(|h| **h).count(), None, seconds, "any-hit");
            pool.install(|| print_stats(&ts, &t, || drop(occluded(&ts, &rays))));
        }
        answers.iter().map(|&h| if h { "hit\n" } else { "miss\n" }).collect::<String>()
    } else {
        let (answers, seconds) = pool.install(|| fastest(a.repeat, || query(&ts, &rays, a.all, a.details)));
        if a.stats {
            let hits = answers.iter().filter(|h| !h.is_empty()).count();
            let fallback = answers
                .iter()
                .flatten()
                .filter(|(h, _)| matches!(h.kind, HitKind::Patch { fallback: true, .. }))
                .count();
            let t = timed(hits, Some(fallback), seconds, if a.all { "all-hits" } else { "closest-hit" });
            pool.install(|| print_stats(&ts, &t, || drop(query(&ts, &rays, a.all, a.details))));
        }
        format_answers(&answers, a.details)
    };
    match &a.out {
        Some(p) => std::fs::write(p, out).with_context(|| format!("cannot write {}", p.display()))?,
        None => crate::print_out(&out)?,
    }
    Ok(())
}
