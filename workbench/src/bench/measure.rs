//! Measuring: ray sets, throughput on a fixed number of threads, and hit accuracy against a
//! reference.

use std::time::Instant;

use rayon::prelude::*;
use renderer::camera::Camera;
use renderer::math::Ray;
use renderer::trace_scene::{Hit, HitKind, TraceScene};

/// The primary rays of a `w x h` image through pixel centres.
pub fn primary_rays(camera: &Camera, w: u32, h: u32) -> Vec<Ray> {
    let f = camera.frame(w, h);
    (0..h).flat_map(|y| (0..w).map(move |x| f.ray(x as f64 + 0.5, y as f64 + 0.5))).collect()
}

pub fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?)
}

/// Millions of rays per second for `query` over `rays` on `threads` threads, repeated until
/// at least `min_seconds` have passed. Returns the rate and how many rays hit.
pub fn throughput<R: Sync>(
    threads: usize,
    rays: &[R],
    min_seconds: f64,
    query: impl Fn(&R) -> bool + Sync,
) -> anyhow::Result<(f64, usize)> {
    let pool = pool(threads)?;
    let run = || pool.install(|| rays.par_chunks(256).map(|c| c.iter().filter(|r| query(r)).count()).sum::<usize>());
    let hits = run(); // warm-up
    let t0 = Instant::now();
    let mut n = 0usize;
    while n == 0 || t0.elapsed().as_secs_f64() < min_seconds {
        std::hint::black_box(run());
        n += 1;
    }
    Ok(((n * rays.len()) as f64 / t0.elapsed().as_secs_f64() / 1e6, hits))
}

/// Distances of hits from the reference's, and how the hits were found.
#[derive(Clone, Copy, Debug, Default)]
pub struct Accuracy {
    pub max_error: f64,
    pub rms_error: f64,
    pub mismatches: usize,
    pub rays: usize,
    pub avg_newton_steps: f64,
    pub fallback_share: f64,
}

pub fn accuracy(ts: &TraceScene, rays: &[Ray], reference: &[Option<Hit>]) -> Accuracy {
    let hits: Vec<Option<Hit>> = rays.par_iter().map(|r| ts.intersect(r)).collect();
    let mut a = Accuracy { rays: rays.len(), ..Default::default() };
    let (mut sum2, mut n, mut steps, mut patch_hits, mut fallback) = (0.0, 0usize, 0u64, 0usize, 0usize);
    for (h, r) in hits.iter().zip(reference) {
        match (h, r) {
            (Some(h), Some(r)) => {
                let e = (h.point - r.point).length();
                a.max_error = a.max_error.max(e);
                sum2 += e * e;
                n += 1;
                if let HitKind::Patch { steps: s, fallback: f, .. } = h.kind {
                    steps += s as u64;
                    patch_hits += 1;
                    fallback += f as usize;
                }
            }
            (None, None) => {}
            _ => a.mismatches += 1,
        }
    }
    a.rms_error = if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 };
    if patch_hits > 0 {
        a.avg_newton_steps = steps as f64 / patch_hits as f64;
        a.fallback_share = fallback as f64 / patch_hits as f64;
    }
    a
}
