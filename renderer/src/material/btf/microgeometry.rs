//! Procedural micro-geometry: periodic height fields with albedo and a gloss lobe, in texel
//! units (one texel is one unit of length), for the project's own "measured" BTFs. Leather
//! (cellular grain with creases), woven cloth (plain weave of round threads), lacquered wood
//! (growth rings, pores, a glossy coat), structured plastic (stippled grain), and a flat
//! Lambertian for tests.

use glam::DVec3;

use crate::sampling::mix64;

/// Height-field cells per texel.
pub const CELLS_PER_TEXEL: usize = 4;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MaterialKind {
    Leather,
    Cloth,
    Wood,
    Plastic,
    /// A flat Lambertian of albedo (0.6, 0.5, 0.4): the test case with a closed form.
    Flat,
}

impl MaterialKind {
    /// The four interior materials (not the flat test case).
    pub const INTERIOR: [MaterialKind; 4] =
        [MaterialKind::Leather, MaterialKind::Cloth, MaterialKind::Wood, MaterialKind::Plastic];
    pub const ALL: [MaterialKind; 5] =
        [MaterialKind::Leather, MaterialKind::Cloth, MaterialKind::Wood, MaterialKind::Plastic, MaterialKind::Flat];
    pub const FLAT_ALBEDO: DVec3 = DVec3::new(0.6, 0.5, 0.4);

    pub fn name(self) -> &'static str {
        match self {
            MaterialKind::Leather => "leather",
            MaterialKind::Cloth => "cloth",
            MaterialKind::Wood => "wood",
            MaterialKind::Plastic => "plastic",
            MaterialKind::Flat => "flat",
        }
    }

    pub fn parse(s: &str) -> Option<MaterialKind> {
        MaterialKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Code stored in BTF files (0 = unknown source).
    pub fn code(self) -> u32 {
        self as u32 + 1
    }

    pub fn from_code(c: u32) -> Option<MaterialKind> {
        MaterialKind::ALL.get((c as usize).checked_sub(1)?).copied()
    }
}

/// Uniform in `[0, 1)` from lattice coordinates and a seed.
#[inline]
fn hash(ix: i64, iy: i64, seed: u64) -> f64 {
    let h =
        mix64((ix as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (iy as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f) ^ seed);
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Lattice counts along a period of `len` texels for cells of about `cell` texels.
fn cells(len: f64, cell: f64) -> i64 {
    ((len / cell).round() as i64).max(1)
}

/// Periodic value noise in `[0, 1]` over a `w x h` domain, cells of about `cell` texels.
fn value_noise(x: f64, y: f64, w: f64, h: f64, cell: f64, seed: u64) -> f64 {
    let (nx, ny) = (cells(w, cell), cells(h, cell));
    let (gx, gy) = (x / w * nx as f64, y / h * ny as f64);
    let (ix, iy) = (gx.floor(), gy.floor());
    let (fx, fy) = (smoothstep(0.0, 1.0, gx - ix), smoothstep(0.0, 1.0, gy - iy));
    let (ix, iy) = (ix as i64, iy as i64);
    let c = |dx: i64, dy: i64| hash((ix + dx).rem_euclid(nx), (iy + dy).rem_euclid(ny), seed);
    let top = c(0, 0) + (c(1, 0) - c(0, 0)) * fx;
    let bottom = c(0, 1) + (c(1, 1) - c(0, 1)) * fx;
    top + (bottom - top) * fy
}

/// Periodic cellular noise (Worley 1996): distances to the nearest and second-nearest
/// feature point, in cell units.
fn worley(x: f64, y: f64, w: f64, h: f64, cell: f64, seed: u64) -> (f64, f64) {
    let (nx, ny) = (cells(w, cell), cells(h, cell));
    let (gx, gy) = (x / w * nx as f64, y / h * ny as f64);
    let (ix, iy) = (gx.floor() as i64, gy.floor() as i64);
    let (mut f1, mut f2) = (f64::INFINITY, f64::INFINITY);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (cx, cy) = (ix + dx, iy + dy);
            let (wx, wy) = (cx.rem_euclid(nx), cy.rem_euclid(ny));
            let px = cx as f64 + 0.15 + 0.7 * hash(wx, wy, seed);
            let py = cy as f64 + 0.15 + 0.7 * hash(wx, wy, seed ^ 0x55);
            let d = ((px - gx).powi(2) + (py - gy).powi(2)).sqrt();
            if d < f1 {
                f2 = f1;
                f1 = d;
            } else if d < f2 {
                f2 = d;
            }
        }
    }
    (f1, f2)
}

/// Height (texel units) and albedo of `kind` at `(x, y)` of a `w x h`-texel tile.
fn sample(kind: MaterialKind, x: f64, y: f64, w: f64, h: f64) -> (f64, DVec3) {
    match kind {
        MaterialKind::Flat => (0.0, MaterialKind::FLAT_ALBEDO),
        MaterialKind::Leather => {
            let (f1, f2) = worley(x, y, w, h, 2.5, 11);
            let ridge = smoothstep(0.0, 0.35, f2 - f1);
            let fine = value_noise(x, y, w, h, 0.7, 12);
            let height = 0.35 * ridge + 0.05 * fine;
            let shade = (0.55 + 0.45 * ridge) * (0.9 + 0.2 * value_noise(x, y, w, h, 1.3, 13));
            (height, DVec3::new(0.32, 0.17, 0.09) * shade)
        }
        MaterialKind::Cloth => {
            // Plain weave: an even number of threads per period, `p` texels apart.
            let count_x = 2 * cells(w, 4.0);
            let count_y = 2 * cells(h, 4.0);
            let (px, py) = (w / count_x as f64, h / count_y as f64);
            let (gx, gy) = (x / px, y / py);
            let (i, j) = (gx.floor(), gy.floor());
            let (xf, yf) = (gx - i, gy - j);
            let sigma = if (i as i64 + j as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
            let profile = |t: f64| (1.0 - (2.0 * t - 1.0).powi(2)).max(0.0).sqrt();
            let warp = 0.15 + 0.1 * sigma * (std::f64::consts::PI * (yf - 0.5)).cos() + 0.22 * profile(xf);
            let weft = 0.15 - 0.1 * sigma * (std::f64::consts::PI * (xf - 0.5)).cos() + 0.22 * profile(yf);
            let fibre = 0.85 + 0.3 * value_noise(x, y, w, h, 0.3, 21);
            if warp >= weft {
                (warp, DVec3::new(0.20, 0.22, 0.32) * fibre)
            } else {
                (weft, DVec3::new(0.55, 0.50, 0.42) * fibre)
            }
        }
        MaterialKind::Wood => {
            let rings = cells(h, 3.0) as f64;
            let r = (y / h * rings + 0.35 * value_noise(x, y, w, h, 4.0, 31)).rem_euclid(1.0);
            let late = smoothstep(0.55, 0.9, r);
            let pore = smoothstep(0.78, 0.95, value_noise(x, y, w, h, 0.6, 32));
            let height = 0.015 * value_noise(x, y, w, h, 0.5, 33) - 0.06 * pore;
            let light = DVec3::new(0.55, 0.33, 0.16);
            let dark = DVec3::new(0.28, 0.14, 0.06);
            (height, (light + (dark - light) * late) * (1.0 - 0.4 * pore))
        }
        MaterialKind::Plastic => {
            let n = value_noise(x, y, w, h, 0.8, 41);
            let height = 0.12 * (1.0 - (2.0 * n - 1.0).abs()) + 0.06 * value_noise(x, y, w, h, 0.35, 42);
            (height, DVec3::new(0.09, 0.09, 0.10) * (0.9 + 0.2 * value_noise(x, y, w, h, 2.0, 43)))
        }
    }
}

/// The gloss lobe of `kind`: strength and Blinn-Phong exponent.
fn gloss(kind: MaterialKind) -> (f64, f64) {
    match kind {
        MaterialKind::Flat => (0.0, 1.0),
        MaterialKind::Leather => (0.05, 18.0),
        MaterialKind::Cloth => (0.03, 6.0),
        MaterialKind::Wood => (0.12, 45.0),
        MaterialKind::Plastic => (0.07, 30.0),
    }
}

/// A micro-geometry tile of `width x height` texels, sampled on a grid of
/// [`CELLS_PER_TEXEL`] cells per texel and interpolated bilinearly (periodic).
#[derive(Clone, Debug)]
pub struct MicroGeometry {
    pub kind: MaterialKind,
    pub width: usize,
    pub height: usize,
    gw: usize,
    gh: usize,
    heights: Vec<f64>,
    albedo: Vec<DVec3>,
    normals: Vec<DVec3>,
    pub ks: f64,
    pub shininess: f64,
    pub h_min: f64,
    pub h_max: f64,
    /// The reference plane images are rectified to: the mean height.
    pub h_ref: f64,
}

/// A point on the micro-surface with its shading data.
#[derive(Clone, Copy, Debug)]
pub struct MicroHit {
    pub p: DVec3,
    pub n: DVec3,
    pub albedo: DVec3,
}

impl MicroGeometry {
    pub fn new(kind: MaterialKind, width: usize, height: usize) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let (gw, gh) = (width * CELLS_PER_TEXEL, height * CELLS_PER_TEXEL);
        let s = 1.0 / CELLS_PER_TEXEL as f64;
        let mut heights = Vec::with_capacity(gw * gh);
        let mut albedo = Vec::with_capacity(gw * gh);
        for gy in 0..gh {
            for gx in 0..gw {
                let (h, a) = sample(kind, gx as f64 * s, gy as f64 * s, width as f64, height as f64);
                heights.push(h);
                albedo.push(a);
            }
        }
        let at = |x: usize, y: usize| heights[(y % gh) * gw + x % gw];
        let mut normals = Vec::with_capacity(gw * gh);
        for gy in 0..gh {
            for gx in 0..gw {
                let dx = (at(gx + 1, gy) - at(gx + gw - 1, gy)) / (2.0 * s);
                let dy = (at(gx, gy + 1) - at(gx, gy + gh - 1)) / (2.0 * s);
                normals.push(DVec3::new(-dx, -dy, 1.0).normalize());
            }
        }
        let h_min = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let h_max = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let h_ref = heights.iter().sum::<f64>() / heights.len() as f64;
        let (ks, shininess) = gloss(kind);
        Self { kind, width, height, gw, gh, heights, albedo, normals, ks, shininess, h_min, h_max, h_ref }
    }

    /// Grid corner index and bilinear weights of `(x, y)` (periodic).
    #[inline]
    fn cell(&self, x: f64, y: f64) -> ([usize; 4], f64, f64) {
        let (gx, gy) = (x * CELLS_PER_TEXEL as f64, y * CELLS_PER_TEXEL as f64);
        let (fx, fy) = (gx - gx.floor(), gy - gy.floor());
        let ix = (gx.floor() as i64).rem_euclid(self.gw as i64) as usize;
        let iy = (gy.floor() as i64).rem_euclid(self.gh as i64) as usize;
        let (jx, jy) = ((ix + 1) % self.gw, (iy + 1) % self.gh);
        ([iy * self.gw + ix, iy * self.gw + jx, jy * self.gw + ix, jy * self.gw + jx], fx, fy)
    }

    #[inline]
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let (c, fx, fy) = self.cell(x, y);
        let h = &self.heights;
        let top = h[c[0]] + (h[c[1]] - h[c[0]]) * fx;
        let bottom = h[c[2]] + (h[c[3]] - h[c[2]]) * fx;
        top + (bottom - top) * fy
    }

    fn shading_at(&self, p: DVec3) -> MicroHit {
        let (c, fx, fy) = self.cell(p.x, p.y);
        let w = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
        let n: DVec3 = (0..4).map(|k| self.normals[c[k]] * w[k]).sum();
        let albedo: DVec3 = (0..4).map(|k| self.albedo[c[k]] * w[k]).sum();
        MicroHit { p, n: n.normalize_or(DVec3::Z), albedo }
    }

    /// The first point where the ray from `o` along unit `d` meets the height field: ray
    /// marching at half a cell, then bisection. `None` if the ray leaves the height slab.
    pub fn march(&self, o: DVec3, d: DVec3) -> Option<MicroHit> {
        let slab = (self.h_max - self.h_min).max(1e-6);
        let dxy = (d.x * d.x + d.y * d.y).sqrt();
        let dt_xy = if dxy > 1e-12 { 0.5 / CELLS_PER_TEXEL as f64 / dxy } else { f64::INFINITY };
        let dt = dt_xy.min(slab / (4.0 * d.z.abs().max(1e-12)));
        let above = |t: f64| {
            let p = o + d * t;
            p.z - self.height_at(p.x, p.y)
        };
        let (mut t0, mut f0) = (0.0, above(0.0));
        for _ in 0..100_000 {
            let t1 = t0 + dt;
            let p = o + d * t1;
            if (d.z > 0.0 && p.z > self.h_max) || (d.z <= 0.0 && p.z < self.h_min - slab) {
                return None;
            }
            let f1 = p.z - self.height_at(p.x, p.y);
            if f1 <= 0.0 && f0 > 0.0 {
                let (mut a, mut b) = (t0, t1);
                for _ in 0..24 {
                    let m = 0.5 * (a + b);
                    if above(m) > 0.0 { a = m } else { b = m }
                }
                return Some(self.shading_at(o + d * b));
            }
            (t0, f0) = (t1, f1);
        }
        None
    }

    /// Light reflected at `h` towards `wo` from unit irradiance arriving from `wi`, in
    /// reflectance-factor units (a white Lambertian facing the light reads 1): Lambert plus
    /// a normalised Blinn-Phong lobe, zero where the micro-surface shadows itself.
    pub fn direct(&self, h: &MicroHit, wi: DVec3, wo: DVec3) -> DVec3 {
        let cos_i = h.n.dot(wi);
        if cos_i <= 0.0 || h.n.dot(wo) <= 0.0 || wi.z <= 0.0 {
            return DVec3::ZERO;
        }
        if self.march(h.p + h.n * 1e-5 + wi * 1e-5, wi).is_some() {
            return DVec3::ZERO;
        }
        let mut c = h.albedo * cos_i;
        if self.ks > 0.0 {
            let half = (wi + wo).normalize_or_zero();
            let s = self.shininess;
            c += DVec3::splat(self.ks * (s + 8.0) / 8.0 * h.n.dot(half).max(0.0).powf(s) * cos_i);
        }
        c
    }
}
