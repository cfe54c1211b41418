//! The session's statistics: frames and rays per second, samples per pixel, tiles in flight
//! and each worker's share, published at most every 100 ms (and at once on events that
//! matter: convergence, a dropped worker) for readers of [`super::RenderSession::stats`].

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::WorkerStats;
use super::coordinator::{Coordinator, Kind};

impl Coordinator {
    pub(super) fn publish_stats(&mut self, force: bool) {
        let now = Instant::now();
        if !force && now - self.last_stats < Duration::from_millis(100) {
            return;
        }
        self.last_stats = now;
        let secs = self.converge_seconds.unwrap_or_else(|| self.gen_start.elapsed().as_secs_f64()).max(1e-6);
        let tiles = self.ctx.spec.settings.tiles().max(1) as f64;
        let view_spp = self.shared.film.snapshot_spp();
        let workers: Vec<WorkerStats> = self
            .slots
            .iter()
            .map(|s| {
                let busy = s.busy + s.busy_since.map(|t| now - t).unwrap_or_default();
                let mut w = s.stats.clone();
                w.in_flight = s.in_flight.len();
                w.samples_per_second = s.stats.samples as f64 / busy.as_secs_f64().max(1e-6);
                if let Kind::Remote(link) = &s.kind {
                    w.bytes_sent = link.bytes_sent.load(Ordering::Relaxed);
                }
                w
            })
            .collect();
        let st = super::SessionStats {
            generation: self.ctx.spec.generation,
            frames_per_second: self.acc.passes_completed as f64 / tiles / secs,
            rays_per_second: self.gen_samples as f64 / secs,
            samples_per_pixel: view_spp,
            tiles_in_flight: workers.iter().map(|w| w.in_flight).sum(),
            tiles_done: self.tiles_done,
            stale_tiles: self.stale_tiles,
            retraced_tiles: self.retraced_tiles,
            converged: self.acc.converged(),
            paused: self.shared.paused.load(Ordering::Acquire),
            converge_seconds: self.converge_seconds,
            preview_stride: self.queue.preview,
            preview_seconds: self.preview_seconds,
            workers,
        };
        *self.shared.stats.lock().unwrap_or_else(|e| e.into_inner()) = st;
    }
}
