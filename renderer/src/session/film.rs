//! The session's film: the accumulator the session thread owns (per-pixel sums in double
//! precision, passes added strictly in pass order so the bits do not depend on which worker
//! finished first), and the [`FilmView`] the UI reads.
//!
//! The view sits behind a mutex that each side holds only for a copy: the session writes a
//! finished tile's 256 display pixels, the UI copies the whole view. Neither waits on the
//! other's work.

use std::collections::BTreeMap;
use std::sync::{Condvar, Mutex};

use glam::{DVec3, Vec3};

use crate::film::{Film, to_film};
use crate::interleave::{FilterPixel, PREVIEW_BLOCK, affected, filter_image, filter_pixel};
use crate::pixel_aux::PixelAux;
use crate::render::{TileRect, preview_grid, preview_points, tile_rect};

use super::job::{JobKind, SessionSettings, TileResult};

/// What the UI sees: display pixels (linear RGB: the mean of the samples so far, a preview
/// where no pass is in yet, the previous image where not even that), per-pixel auxiliary data.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmView {
    pub width: u32,
    pub height: u32,
    pub generation: u64,
    /// Whether a tile of this generation is on show yet (a preview or a pass).
    pub shown: bool,
    pub pixels: Vec<Vec3>,
    pub aux: Vec<PixelAux>,
    /// Samples per pixel that every pixel has.
    pub samples_per_pixel: u32,
    pub converged: bool,
    /// The preview of this generation has landed whole: filtered and upscaled, it is the frame
    /// shown while the view moves (where no pass is in yet).
    pub preview_done: bool,
}

impl FilmView {
    fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            generation: 0,
            shown: false,
            pixels: vec![Vec3::ZERO; n],
            aux: vec![PixelAux::BACKGROUND; n],
            samples_per_pixel: 0,
            converged: false,
            preview_done: false,
        }
    }

    pub fn to_film(&self) -> Film {
        Film { width: self.width, height: self.height, pixels: self.pixels.clone() }
    }
}

/// The view shared between the session thread and its readers.
pub(crate) struct SharedFilm {
    view: Mutex<FilmView>,
    changed: Condvar,
}

impl SharedFilm {
    pub fn new(width: u32, height: u32) -> Self {
        Self { view: Mutex::new(FilmView::new(width, height)), changed: Condvar::new() }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, FilmView> {
        self.view.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn snapshot_spp(&self) -> u32 {
        self.lock().samples_per_pixel
    }

    pub fn snapshot(&self) -> FilmView {
        self.lock().clone()
    }

    /// Waits until `done(view)` holds or `timeout` passes; returns the view either way.
    pub fn wait_for(&self, timeout: std::time::Duration, done: impl Fn(&FilmView) -> bool) -> (FilmView, bool) {
        let guard = self.lock();
        let (g, _) = self.changed.wait_timeout_while(guard, timeout, |v| !done(v)).unwrap_or_else(|e| e.into_inner());
        let ok = done(&g);
        (g.clone(), ok)
    }

    fn notify(&self) {
        self.changed.notify_all();
    }
}

struct TileAcc {
    rect: TileRect,
    sum: Vec<DVec3>,
    /// With interleaving: sums of the environment light, of the texture factor and of the
    /// samples on the pixel centre's surface.
    light: Vec<DVec3>,
    albedo: Vec<DVec3>,
    cover: Vec<f64>,
    passes_done: u32,
    /// Passes that arrived before an earlier one (values, light, albedo, cover): added when
    /// their turn comes.
    pending: BTreeMap<u32, ([Vec<Vec3>; 3], Vec<f32>)>,
}

/// The accumulation of one generation.
pub(crate) struct Accumulator {
    settings: SessionSettings,
    generation: u64,
    tiles: Vec<TileAcc>,
    tiles_converged: u32,
    /// How many tiles have each count of passes (for the view's samples per pixel).
    passes_hist: Vec<u32>,
    pub passes_completed: u64,
    /// With interleaving: every pixel's means, for the discontinuity buffer, which runs here
    /// on the whole film (see [`crate::interleave`]); empty otherwise.
    filter: Vec<FilterPixel>,
    preview: Option<PreviewGrid>,
}

/// The preview's points as they land ([`crate::render::preview_grid`]), filtered and upscaled
/// to the film when the last tile's are in.
struct PreviewGrid {
    stride: u32,
    px: Vec<FilterPixel>,
    aux: Vec<PixelAux>,
    /// Which tiles' points are in, and how many.
    landed: Vec<bool>,
    tiles: usize,
}

impl Accumulator {
    pub fn new(settings: SessionSettings, generation: u64) -> Self {
        let interleaved = settings.interleave > 1;
        let tiles = (0..settings.tiles())
            .map(|t| {
                let rect = tile_rect(t, settings.width, settings.height);
                let split = vec![DVec3::ZERO; if interleaved { rect.pixels() } else { 0 }];
                TileAcc {
                    rect,
                    sum: vec![DVec3::ZERO; rect.pixels()],
                    light: split.clone(),
                    albedo: split,
                    cover: vec![0.0; if interleaved { rect.pixels() } else { 0 }],
                    passes_done: 0,
                    pending: BTreeMap::new(),
                }
            })
            .collect::<Vec<_>>();
        let mut passes_hist = vec![0; settings.passes() as usize + 1];
        passes_hist[0] = tiles.len() as u32;
        let n = if interleaved { settings.width as usize * settings.height as usize } else { 0 };
        let filter = vec![FilterPixel::default(); n];
        Self {
            settings,
            generation,
            tiles,
            tiles_converged: 0,
            passes_hist,
            passes_completed: 0,
            filter,
            preview: None,
        }
    }

    pub fn converged(&self) -> bool {
        self.tiles_converged as usize == self.tiles.len()
    }

    /// Whether every tile's preview has landed.
    pub fn preview_done(&self) -> bool {
        self.preview.as_ref().is_some_and(|p| p.tiles == p.landed.len())
    }

    /// Whether pixel `(x, y)` still shows no pass of this generation.
    fn unpassed(&self, x: u32, y: u32) -> bool {
        let tiles_x = self.settings.width.div_ceil(crate::render::TILE);
        let t = (y / crate::render::TILE) * tiles_x + x / crate::render::TILE;
        self.tiles.get(t as usize).is_some_and(|t| t.passes_done == 0)
    }

    /// A preview tile: its points go on show at once, each filling its block; once every
    /// tile's are in, the grid is filtered (the interleaved light, as passes are) and
    /// upscaled bilinearly to the film, wherever no pass has landed yet.
    fn add_preview(&mut self, r: &TileResult, stride: u32, shared: &SharedFilm) {
        let (s, st) = (self.settings, stride.max(1));
        let rect = s.rect(r.job.kind, r.job.tile);
        let jobs = s.jobs(r.job.kind) as usize;
        let (gw, gh) = preview_grid(s.width, s.height, st);
        let (xs, ys) = preview_points(rect, st);
        let n = xs.len() * ys.len();
        if [r.values.len(), r.light.len(), r.albedo.len(), r.cover.len(), r.aux.len()].iter().any(|&l| l != n) {
            return;
        }
        let mut p = self.preview.take().unwrap_or_else(|| PreviewGrid {
            stride: st,
            px: vec![FilterPixel::default(); (gw * gh) as usize],
            aux: vec![PixelAux::BACKGROUND; (gw * gh) as usize],
            landed: vec![false; jobs],
            tiles: 0,
        });
        if p.stride != st || p.landed.get(r.job.tile as usize) != Some(&false) {
            self.preview = Some(p);
            return;
        }
        let mut v = shared.lock();
        let mut k = 0;
        for gy in ys {
            for gx in xs.clone() {
                let i = (gy * gw + gx) as usize;
                let d = |c: Vec3| c.as_dvec3();
                p.px[i] = FilterPixel::from_sums(d(r.values[k]), d(r.light[k]), d(r.albedo[k]), r.cover[k] as f64, 1);
                p.aux[i] = r.aux[k];
                for y in gy * st..((gy + 1) * st).min(s.height) {
                    for x in gx * st..((gx + 1) * st).min(s.width) {
                        if self.unpassed(x, y) {
                            v.pixels[(y * s.width + x) as usize] = r.values[k];
                        }
                    }
                }
                k += 1;
            }
        }
        p.landed[r.job.tile as usize] = true;
        p.tiles += 1;
        if p.tiles == jobs {
            let g = filter_image(gw, gh, PREVIEW_BLOCK, &p.px, &p.aux);
            let at = |x: u32, y: u32| g[(y * gw + x) as usize];
            // Grid point (gx, gy) sits at the centre of its block: ((gx + 0.5) st, (gy + 0.5) st).
            let coord = |px: u32, n: u32| {
                let u = ((px as f32 + 0.5) / st as f32 - 0.5).clamp(0.0, (n - 1) as f32);
                let i = (u as u32).min(n - 1);
                (i, (i + 1).min(n - 1), u - i as f32)
            };
            for y in 0..s.height {
                let (y0, y1, fy) = coord(y, gh);
                for x in 0..s.width {
                    if !self.unpassed(x, y) {
                        continue;
                    }
                    let (x0, x1, fx) = coord(x, gw);
                    let top = at(x0, y0).lerp(at(x1, y0), fx);
                    let bottom = at(x0, y1).lerp(at(x1, y1), fx);
                    v.pixels[(y * s.width + x) as usize] = top.lerp(bottom, fy);
                }
            }
            v.preview_done = true;
        }
        v.shown = true;
        drop(v);
        self.preview = Some(p);
    }

    /// Starts a generation on the shared view: resized if need be, otherwise the old pixels
    /// stay on show until new ones come.
    pub fn begin(&self, shared: &SharedFilm) {
        let mut v = shared.lock();
        if v.width != self.settings.width || v.height != self.settings.height {
            *v = FilmView::new(self.settings.width, self.settings.height);
        }
        v.generation = self.generation;
        v.shown = false;
        v.samples_per_pixel = 0;
        v.converged = false;
        v.preview_done = false;
        drop(v);
        shared.notify();
    }

    /// Adds a result of this generation (the caller has checked that it fits: see
    /// `GenContext::accepts`), and shows what changed.
    pub fn add(&mut self, r: TileResult, shared: &SharedFilm) {
        let s = self.settings;
        if let JobKind::Preview { stride } = r.job.kind {
            self.add_preview(&r, stride, shared);
            return shared.notify();
        }
        let Some(t) = self.tiles.get_mut(r.job.tile as usize) else { return };
        let rect = t.rect;
        match r.job.kind {
            JobKind::Preview { .. } => {}
            JobKind::Pass { pass } => {
                let split_len = if s.interleave > 1 { rect.pixels() } else { 0 };
                if pass < t.passes_done
                    || r.values.len() != rect.pixels()
                    || r.light.len() != split_len
                    || r.albedo.len() != split_len
                    || r.cover.len() != split_len
                {
                    return;
                }
                if !r.aux.is_empty() && r.aux.len() == rect.pixels() {
                    let mut v = shared.lock();
                    for (k, a) in r.aux.iter().enumerate() {
                        let (x, y) = (rect.x0 + k as u32 % rect.w, rect.y0 + k as u32 / rect.w);
                        v.aux[(y * s.width + x) as usize] = *a;
                    }
                }
                t.pending.insert(pass, ([r.values, r.light, r.albedo], r.cover));
                let before = t.passes_done;
                while let Some((parts, cover)) = t.pending.remove(&t.passes_done) {
                    for (sums, values) in [&mut t.sum, &mut t.light, &mut t.albedo].into_iter().zip(parts) {
                        for (acc, v) in sums.iter_mut().zip(values) {
                            *acc += v.as_dvec3();
                        }
                    }
                    for (acc, c) in t.cover.iter_mut().zip(cover) {
                        *acc += c as f64;
                    }
                    t.passes_done += 1;
                }
                if t.passes_done == before {
                    return;
                }
                let samples = s.pass_samples(t.passes_done).0.min(s.samples_per_pixel);
                let inv = 1.0 / samples.max(1) as f64;
                let after = t.passes_done;
                self.passes_hist[before as usize] -= 1;
                self.passes_hist[after as usize] += 1;
                self.passes_completed += (after - before) as u64;
                if after == s.passes() {
                    self.tiles_converged += 1;
                }
                let t = &self.tiles[r.job.tile as usize];
                let min_passes = self.passes_hist.iter().position(|&n| n > 0).unwrap_or(0) as u32;
                let mut guard = shared.lock();
                let v = &mut *guard;
                if self.filter.is_empty() {
                    for (k, acc) in t.sum.iter().enumerate() {
                        let (x, y) = (rect.x0 + k as u32 % rect.w, rect.y0 + k as u32 / rect.w);
                        v.pixels[(y * s.width + x) as usize] = to_film(*acc * inv);
                    }
                } else {
                    for (k, acc) in t.sum.iter().enumerate() {
                        let (x, y) = (rect.x0 + k as u32 % rect.w, rect.y0 + k as u32 / rect.w);
                        self.filter[(y * s.width + x) as usize] =
                            FilterPixel::from_sums(*acc, t.light[k], t.albedo[k], t.cover[k], samples);
                    }
                    // The tile's neighbours within half a block see its new light too.
                    let a = affected(rect, s.interleave, s.width, s.height);
                    for y in a.y0..a.y0 + a.h {
                        for x in a.x0..a.x0 + a.w {
                            let i = (y * s.width + x) as usize;
                            if self.filter[i].samples > 0 {
                                v.pixels[i] = filter_pixel(s.width, s.height, s.interleave, &self.filter, &v.aux, x, y);
                            }
                        }
                    }
                }
                v.samples_per_pixel = s.pass_samples(min_passes).0.min(s.samples_per_pixel);
                v.shown = true;
                v.converged = self.tiles_converged as usize == self.tiles.len();
            }
        }
        shared.notify();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::job::Job;

    fn result(tile: u32, pass: u32, v: f32, n: usize) -> TileResult {
        let job = Job { generation: 1, tile, kind: JobKind::Pass { pass } };
        TileResult {
            job,
            values: vec![Vec3::splat(v); n],
            aux: Vec::new(),
            light: Vec::new(),
            albedo: Vec::new(),
            cover: Vec::new(),
            samples: n as u64,
        }
    }

    #[test]
    fn passes_add_in_pass_order_whatever_order_they_arrive_in() {
        let s = SessionSettings { samples_per_pass: 1, ..SessionSettings::new(20, 3, 3) };
        let vals = [0.1f32, 1e8, -1e8];
        let run = |order: &[u32]| {
            let shared = SharedFilm::new(20, 3);
            let mut acc = Accumulator::new(s, 1);
            acc.begin(&shared);
            for tile in 0..2 {
                let n = tile_rect(tile, 20, 3).pixels();
                for &p in order {
                    acc.add(result(tile, p, vals[p as usize], n), &shared);
                }
            }
            assert!(acc.converged());
            shared.snapshot()
        };
        let a = run(&[0, 1, 2]);
        assert_eq!(a, run(&[2, 0, 1]));
        assert_eq!(a, run(&[1, 2, 0]));
        assert!(a.converged && a.samples_per_pixel == 3);
    }

    #[test]
    fn samples_per_pixel_is_the_least_over_tiles() {
        let s = SessionSettings { samples_per_pass: 2, ..SessionSettings::new(32, 16, 5) };
        let shared = SharedFilm::new(32, 16);
        let mut acc = Accumulator::new(s, 1);
        acc.begin(&shared);
        acc.add(result(0, 0, 1.0, 256), &shared);
        assert_eq!(shared.snapshot().samples_per_pixel, 0);
        acc.add(result(1, 0, 1.0, 256), &shared);
        assert_eq!(shared.snapshot().samples_per_pixel, 2);
        for p in 1..3 {
            acc.add(result(0, p, 1.0, 256), &shared);
            acc.add(result(1, p, 1.0, 256), &shared);
        }
        let v = shared.snapshot();
        assert!(v.converged && v.samples_per_pixel == 5);
    }
}
