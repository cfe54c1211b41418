//! Interleaved sampling and the discontinuity buffer (paper section 4.2, after Keller &
//! Heidrich 2001, "Interleaved Sampling", and Wald, Kollig, Benthin, Keller & Slusallek 2002,
//! "Interactive Global Illumination using Fast Ray Tracing").
//!
//! In every `B x B` block of pixels (B = 3 or 5) the pixel at block position
//! `j = (x mod B) + B (y mod B)` lights its first surface with part `j` of a light-sample set
//! `B^2` times as large as one pixel's ([`LightPick`]), a set of the block's own and a fresh
//! one for every sample index, so accumulation keeps converging. (One set for the whole image,
//! as in Keller & Heidrich's tiling, measured lower error at 4 to 64 samples here but errors
//! correlated over the image that left 1.5 times the unfiltered error at 256.) Each part is a
//! stratified (0, 2)-net of its own and carries `B^2` times its power, so every pixel alone is
//! a consistent estimate; a `B x B` window centred anywhere holds each part once.
//!
//! The filter then averages the first surface's environment light (never the shaded colour:
//! the texture is divided out, see [`Split`]) over the window's pixels whose surface agrees
//! with the centre's: the same material, a normal within [`NORMAL_COS`] and a depth within
//! [`DEPTH_TOLERANCE`] of it. Everything else in the pixel (reflections, refractions, point
//! and directional lights, the background) is kept as traced. With several jittered samples
//! per pixel, a pixel on a silhouette has some samples on another surface: only the samples
//! whose first hit agrees with the pixel centre's count towards its light, and the filter
//! averages light per such sample (irradiance, not coverage times irradiance), so silhouettes
//! get no halo.
//!
//! Where the filter runs: on the film, not in the tiles. A tile is traced anywhere (a local
//! thread or a worker process) and returns, per pixel, its radiance sum plus the sums of the
//! environment light and of the texture factor and the count of samples on the centre's
//! surface; the session's accumulator holds these for the
//! whole image beside the pass-0 auxiliary data (depth, normal, material of the pixel centre).
//! When a tile's pass lands, the display pixels of the tile and of a half-block apron around it
//! are recomputed from the current means of their neighbours, whichever tile those belong to.
//! So tiles need no apron of their own, no pixel is traced twice, tile size need not be a
//! multiple of the block (the pattern is anchored to image coordinates), and the bits do not
//! depend on which worker traced what.
//!
//! Progressive refinement: as a pixel's samples accumulate, its neighbours' weight falls as
//! `(FADE / (FADE + n - 1))^2` for `n` samples (1 for the first), so the filter's blur
//! (a bias) fades faster than the noise it removes (which falls as `1 / n`), and the image
//! converges to the unfiltered many-sample reference; the centre always counts fully, and at
//! weight 0 the pixel is exactly its own unfiltered mean.

use glam::{DVec3, Vec3};

use crate::film::to_film;
use crate::pixel_aux::PixelAux;
use crate::render::{FrameSetup, TileRect, light_key, pixel_ray, sample_ray, trace_aux};
use crate::scene::Scene;
use crate::shade::{LightPick, Split, radiance_split};
use crate::trace_scene::TraceScene;

/// Neighbours whose unit normals are further apart than this cosine (about 25 degrees) are
/// not filtered with the centre.
pub const NORMAL_COS: f32 = 0.9;
/// Neighbours whose depth differs from the centre's by more than this fraction of it are
/// not filtered with it (a grazing ground plane changes by about 1% per pixel at 5 degrees).
pub const DEPTH_TOLERANCE: f32 = 0.05;
/// Samples per pixel at which the neighbours' weight has fallen to a quarter.
pub const FADE: f32 = 16.0;

/// The block sizes the settings accept: 0 (off), 3 and 5.
pub fn valid_block(b: u32) -> bool {
    matches!(b, 0 | 3 | 5)
}

/// The light samples camera sample `i` of pixel `(x, y)` is lit by: its own set without
/// interleaving (`block` 0 or 1), its part of its block's set with it.
pub fn light_pick(x: u32, y: u32, i: u32, block: u32) -> LightPick {
    if block > 1 { block_pick(x, y, i, block) } else { LightPick::alone(light_key(x, y, i)) }
}

/// The light samples sample `i` of pixel `(x, y)` uses in blocks of `block x block`.
#[inline]
pub fn block_pick(x: u32, y: u32, i: u32, block: u32) -> LightPick {
    let b = block.max(1);
    LightPick::new(light_key(x / b, y / b, i) ^ 0x1ea5, b * b, x % b + b * (y % b))
}

/// The most camera rays one sample of a pixel on a discontinuity may take.
pub const MAX_EDGE_RAYS: u32 = 16;

/// Sums over a tile's pixels, row by row, of samples `start..start + count`: radiance; over
/// the samples whose first surface agrees with the pixel centre's (see [`agrees`]), the
/// environment light without texture and the texture factor; and how many those are. Also
/// the tile's pixel-centre data and the camera rays traced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TileSums {
    pub color: Vec<Vec3>,
    pub light: Vec<Vec3>,
    pub albedo: Vec<Vec3>,
    pub cover: Vec<f32>,
    pub aux: Vec<PixelAux>,
    pub rays: u64,
}

impl TileSums {
    fn with_capacity(n: usize) -> Self {
        Self {
            color: Vec::with_capacity(n),
            light: Vec::with_capacity(n),
            albedo: Vec::with_capacity(n),
            cover: Vec::with_capacity(n),
            aux: Vec::with_capacity(n),
            rays: 0,
        }
    }
}

/// Whether pixel `(x, y)` of a `w x h` array of pixel-centre data lies on a discontinuity:
/// a pixel of its 3 x 3 neighbourhood shows another surface (see [`agrees`]) or background
/// where it shows a surface, or the other way round.
pub fn on_discontinuity(aux: &[PixelAux], w: u32, h: u32, x: u32, y: u32) -> bool {
    let a = aux[(y * w + x) as usize];
    let (x0, y0, x1, y1) = (x.saturating_sub(1), y.saturating_sub(1), (x + 1).min(w - 1), (y + 1).min(h - 1));
    (y0..=y1).any(|yy| {
        (x0..=x1).any(|xx| {
            let b = &aux[(yy * w + xx) as usize];
            a.material != b.material || (a.material != u32::MAX && !agrees(&a, b))
        })
    })
}

/// Traces samples `start..start + count` of a tile's pixels with interleaved light samples.
/// With `edge_rays > 1` (at most [`MAX_EDGE_RAYS`]), a pixel on a discontinuity
/// ([`on_discontinuity`]) takes that many camera rays per sample, points `edge_rays * i ..
/// edge_rays * (i + 1)` of its stratified sequence ([`crate::render::pixel_ray`]), all lit by
/// sample `i`'s light samples and averaged: the filter removes the light's noise inside
/// surfaces, and the extra rays the sampling noise of edges, which no light filter can (an
/// adaptive supersampling in the spirit of Mitchell 1987, "Generating Antialiased Images at
/// Low Sampling Densities", driven by the discontinuity buffer's own test). Every pixel stays
/// an unbiased estimate of the same box-filtered value, so accumulation converges as before.
#[allow(clippy::too_many_arguments)]
pub fn trace_tile_interleaved(
    ts: &TraceScene,
    scene: &Scene,
    f: &FrameSetup,
    r: TileRect,
    start: u32,
    count: u32,
    block: u32,
    edge_rays: u32,
) -> TileSums {
    let n = r.pixels();
    let edge_rays = edge_rays.clamp(1, MAX_EDGE_RAYS);
    // The pixel centres of the tile and of a one-pixel apron around it.
    let apron = affected(r, 3, f.width, f.height);
    let around = trace_aux(ts, scene, f, apron);
    let mut out = TileSums::with_capacity(n);
    for y in r.y0..r.y0 + r.h {
        for x in r.x0..r.x0 + r.w {
            let (ax, ay) = (x - apron.x0, y - apron.y0);
            let centre = around[(ay * apron.w + ax) as usize];
            let rays = if edge_rays > 1 && on_discontinuity(&around, apron.w, apron.h, ax, ay) { edge_rays } else { 1 };
            let (mut c, mut l, mut a, mut m) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 0u32);
            let mut split = Split::default();
            for i in start..start + count {
                let pick = block_pick(x, y, i, block);
                for k in 0..rays {
                    let ray = if rays == 1 { sample_ray(f, x, y, i) } else { pixel_ray(f, x, y, i * rays + k) };
                    c += radiance_split(ts, scene, &f.lights, &ray, pick, &mut split);
                    if centre.material != u32::MAX && agrees(&centre, &split.hit) {
                        l += split.light;
                        a += split.albedo;
                        m += 1;
                    }
                }
            }
            let inv = 1.0 / rays as f64;
            out.color.push(to_film(c * inv));
            out.light.push(to_film(l * inv));
            out.albedo.push(to_film(a * inv));
            out.cover.push((m as f64 * inv) as f32);
            out.aux.push(centre);
            out.rays += (count * rays) as u64;
        }
    }
    out
}

/// The interactive preview's budget per grid point: one environment light sample, interleaved
/// over blocks of [`PREVIEW_BLOCK`] x [`PREVIEW_BLOCK`] points and filtered on the grid as the
/// passes are on the film, and paths of at most [`PREVIEW_DEPTH`] surfaces (the first, its
/// reflection, and one more: a pane of glass and the paint behind it). The whole image takes
/// up to [`crate::shade::MAX_DEPTH`] and every light sample.
pub const PREVIEW_BLOCK: u32 = 3;
pub const PREVIEW_LIGHTS: u32 = 1;
pub const PREVIEW_DEPTH: u32 = 3;

/// A tile's points of the preview grid of `stride` ([`crate::render::preview_points`]), row by
/// row, traced with the preview's budget: radiance, the first surface's light and texture
/// factor and its pixel-centre data, for the filter on the grid. The same light pattern every
/// generation, so a moving view does not flicker.
pub fn trace_preview(ts: &TraceScene, scene: &Scene, f: &FrameSetup, r: TileRect, stride: u32) -> TileSums {
    let s = stride.max(1);
    let (xs, ys) = crate::render::preview_points(r, s);
    let n = xs.len() * ys.len();
    let mut out = TileSums { rays: n as u64, ..TileSums::with_capacity(n) };
    let half = s as f64 * 0.5;
    let mut split = Split::default();
    for gy in ys {
        for gx in xs.clone() {
            let pick =
                LightPick { lights: PREVIEW_LIGHTS, depth: PREVIEW_DEPTH, ..block_pick(gx, gy, 0, PREVIEW_BLOCK) };
            let ray = f.primary((gx * s) as f64 + half, (gy * s) as f64 + half);
            let c = radiance_split(ts, scene, &f.lights, &ray, pick, &mut split);
            let on = split.hit.material != u32::MAX;
            out.color.push(to_film(c));
            out.light.push(to_film(split.light));
            out.albedo.push(to_film(split.albedo));
            out.cover.push(if on { 1.0 } else { 0.0 });
            out.aux.push(split.hit);
        }
    }
    out
}

/// A pixel's means so far, as the filter reads them: over all samples, the radiance
/// (`color`), and the light and texture factor of the samples on the centre's surface
/// (counted as zero elsewhere), whose share of the samples is `cover`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterPixel {
    pub color: Vec3,
    pub light: Vec3,
    pub albedo: Vec3,
    pub cover: f32,
    /// Samples the means are over; 0: nothing traced yet.
    pub samples: u32,
}

impl FilterPixel {
    /// The means of `samples` samples from their sums.
    pub fn from_sums(color: DVec3, light: DVec3, albedo: DVec3, cover: f64, samples: u32) -> Self {
        let inv = 1.0 / samples.max(1) as f64;
        Self {
            color: to_film(color * inv),
            light: to_film(light * inv),
            albedo: to_film(albedo * inv),
            cover: (cover * inv) as f32,
            samples,
        }
    }
}

/// The weight of a neighbour's light when the centre has `samples` samples.
#[inline]
pub fn neighbour_weight(samples: u32) -> f32 {
    let w = FADE / (FADE + samples.saturating_sub(1) as f32);
    w * w
}

/// Whether `b` (a neighbour's centre, or a sample's first hit) shows the same smooth
/// surface as the pixel centre `a`.
#[inline]
pub fn agrees(a: &PixelAux, b: &PixelAux) -> bool {
    a.material == b.material
        && (b.depth - a.depth).abs() <= DEPTH_TOLERANCE * a.depth
        && a.normal.dot(b.normal) >= NORMAL_COS
}

/// The filtered colour of pixel `(x, y)` of a `width`-wide image whose pixels and auxiliary
/// data are `px` and `aux`, with blocks of `block x block`: the pixel's own light replaced by
/// the mean irradiance per covered sample over the agreeing window, each pixel weighted by
/// its cover (so the mean is over the samples that fell on the surface, and a pixel half on
/// the background neither darkens its neighbours nor is brightened by them).
pub fn filter_pixel(width: u32, height: u32, block: u32, px: &[FilterPixel], aux: &[PixelAux], x: u32, y: u32) -> Vec3 {
    let i = (y * width + x) as usize;
    let (p, a) = (px[i], aux[i]);
    if p.samples == 0 || p.cover <= 0.0 || a.material == u32::MAX || block < 2 {
        return p.color;
    }
    let w = neighbour_weight(p.samples);
    let r = (block / 2) as i64;
    let (mut sum, mut wsum) = (p.light, p.cover);
    for dy in -r..=r {
        let yy = y as i64 + dy;
        if yy < 0 || yy >= height as i64 {
            continue;
        }
        for dx in -r..=r {
            let xx = x as i64 + dx;
            if (dx == 0 && dy == 0) || xx < 0 || xx >= width as i64 {
                continue;
            }
            let j = (yy as u32 * width + xx as u32) as usize;
            if px[j].samples > 0 && px[j].cover > 0.0 && agrees(&a, &aux[j]) {
                sum += px[j].light * w;
                wsum += px[j].cover * w;
            }
        }
    }
    let out = p.color + p.albedo * (sum / wsum - p.light / p.cover);
    if out.is_finite() { out.max(Vec3::ZERO) } else { p.color }
}

/// The pixels whose filtered colour changes when tile `r` changes: the tile and a
/// half-block apron around it, clipped to the image.
pub fn affected(r: TileRect, block: u32, width: u32, height: u32) -> TileRect {
    let a = block / 2;
    let (x0, y0) = (r.x0.saturating_sub(a), r.y0.saturating_sub(a));
    let (x1, y1) = ((r.x0 + r.w + a).min(width), (r.y0 + r.h + a).min(height));
    TileRect { x0, y0, w: x1 - x0, h: y1 - y0 }
}

/// The whole image filtered (for stills and tests): every pixel with samples, row by row.
pub fn filter_image(width: u32, height: u32, block: u32, px: &[FilterPixel], aux: &[PixelAux]) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(px.len());
    for y in 0..height {
        for x in 0..width {
            out.push(filter_pixel(width, height, block, px, aux, x, y));
        }
    }
    out
}
