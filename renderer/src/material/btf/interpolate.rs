//! Interpolation of the 81 sampled directions (paper section 5.2). For one direction a
//! scheme gives its *taps*: up to four sample indices with weights. A BTF look-up takes the
//! taps of the incident and of the outgoing direction and sums the products of their weights
//! over the stored pairs.
//!
//! - [`Scheme::Nearest`]: the nearest sample direction (1 x 1 = 1 decompression).
//! - [`Scheme::Quadrilinear`]: the paper's scheme: linear in azimuth on each of the two
//!   nearest theta rings, then linear in theta; for both directions 4 x 4 = 16 decompressions.
//! - [`Scheme::Barycentric`]: barycentric weights in the Delaunay triangulation (spade) of the
//!   directions projected to the disk by `r = theta` (azimuthal equidistant); 3 x 3 = 9.
//!
//! Beyond the 75-degree ring: stored values are cosine weighted, `f cos theta_i`, so an
//! incident direction fades linearly to the implicit zero ring at 90 degrees; an outgoing
//! direction takes the value at 75 degrees. The pole has one sample; azimuth wraps.

use std::sync::LazyLock;

use glam::{DVec2, DVec3};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::directions::{
    DIRECTIONS, RING_COUNT, RING_START, RING_STEP, THETA_MAX, angles, fast_acos, fast_atan2_positive, to_angles,
    vectors,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Scheme {
    Nearest,
    Quadrilinear,
    Barycentric,
}

impl Scheme {
    pub const ALL: [Scheme; 3] = [Scheme::Nearest, Scheme::Quadrilinear, Scheme::Barycentric];

    pub fn name(self) -> &'static str {
        match self {
            Scheme::Nearest => "nearest",
            Scheme::Quadrilinear => "quadrilinear",
            Scheme::Barycentric => "barycentric",
        }
    }

    pub fn parse(s: &str) -> Option<Scheme> {
        Scheme::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// Whether a direction is the light's (cosine weighted: zero at 90 degrees) or the view's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Incident,
    Outgoing,
}

/// Up to four sample directions and their weights; `len` of them are used.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Taps {
    pub index: [u8; 4],
    pub weight: [f32; 4],
    pub len: u8,
}

impl Taps {
    /// All weight on sample `index`.
    pub fn single(index: usize) -> Taps {
        Taps { index: [index as u8, 0, 0, 0], weight: [1.0, 0.0, 0.0, 0.0], len: 1 }
    }

    fn push(&mut self, index: usize, weight: f64) {
        if weight != 0.0 && (self.len as usize) < 4 {
            self.index[self.len as usize] = index as u8;
            self.weight[self.len as usize] = weight as f32;
            self.len += 1;
        }
    }

    pub fn iter(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        (0..self.len as usize).map(|k| (self.index[k] as usize, self.weight[k]))
    }

    /// The weight of sample `index` (summed over repeats).
    pub fn weight_of(&self, index: usize) -> f32 {
        self.iter().filter(|t| t.0 == index).map(|t| t.1).sum()
    }
}

/// Clamps theta to the stored rings; the factor is the incident fade towards 90 degrees.
#[inline]
fn clamp_theta(theta: f64, role: Role) -> (f64, f64) {
    let theta = theta.max(0.0);
    if theta <= THETA_MAX {
        (theta, 1.0)
    } else if role == Role::Incident {
        (THETA_MAX, ((std::f64::consts::FRAC_PI_2 - theta) / RING_STEP).max(0.0))
    } else {
        (THETA_MAX, 1.0)
    }
}

/// The two samples of `ring` bracketing azimuth `phi` (in `[0, 2 pi)`), and the weight of
/// the second; the pole ring's single sample twice. Selects, no branches.
#[inline(always)]
fn ring_pair(ring: usize, phi: f64) -> (usize, usize, f64) {
    let n = RING_COUNT[ring];
    // The pole's scale is zero: its one sample twice, the second with weight zero.
    let y = phi.max(0.0) * RING_SCALE[ring];
    let j = y as usize;
    let f = y - j as f64;
    let j = if j >= n { j - n } else { j };
    let k = if j + 1 >= n { 0 } else { j + 1 };
    (RING_START[ring] + j, RING_START[ring] + k, f)
}

/// Azimuth samples per radian on each ring (zero at the pole, which has one).
const RING_SCALE: [f64; 6] = {
    let mut s = [0.0; 6];
    let mut r = 1;
    while r < 6 {
        s[r] = RING_COUNT[r] as f64 / std::f64::consts::TAU;
        r += 1;
    }
    s
};

/// The paper's scheme for one direction: linear in phi on the rings below and above theta,
/// then linear in theta. Always four taps, without branches (some may weigh zero).
#[inline(always)]
pub fn quadrilinear(theta: f64, phi: f64, role: Role) -> Taps {
    let theta = theta.max(0.0);
    // Beyond 75 degrees an incident direction fades linearly to the implicit zero ring at
    // 90 (the factor is exactly 1 up to 75); an outgoing one keeps the 75-degree values.
    let fade = if role == Role::Incident {
        ((std::f64::consts::FRAC_PI_2 - theta) * (1.0 / RING_STEP)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let x = theta.min(THETA_MAX) * (1.0 / RING_STEP);
    let r0 = (x as usize).min(4);
    let t = (x - r0 as f64).min(1.0);
    let (a, b, f) = ring_pair(r0, phi);
    let (c, d, g) = ring_pair(r0 + 1, phi);
    let (lo, hi) = ((1.0 - t) * fade, t * fade);
    Taps {
        index: [a as u8, b as u8, c as u8, d as u8],
        weight: [((1.0 - f) * lo) as f32, (f * lo) as f32, ((1.0 - g) * hi) as f32, (g * hi) as f32],
        len: 4,
    }
}

/// A direction as the schemes need it: its angles and the unit vector of its azimuth.
#[derive(Clone, Copy, Debug)]
pub struct Dir {
    pub theta: f64,
    pub phi: f64,
    pub cos_phi: f64,
    pub sin_phi: f64,
    /// The unit vector.
    pub v: DVec3,
}

impl Dir {
    pub fn from_angles(theta: f64, phi: f64) -> Dir {
        let (sin_phi, cos_phi) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        Dir { theta, phi, cos_phi, sin_phi, v: DVec3::new(st * cos_phi, st * sin_phi, ct) }
    }

    /// From a local vector (z along the normal; need not be unit), without trigonometry.
    #[inline]
    pub fn from_vector(d: DVec3) -> Dir {
        let v = d.normalize_or(DVec3::Z);
        let (theta, phi) = to_angles(v);
        let r = (v.x * v.x + v.y * v.y).sqrt();
        let (cos_phi, sin_phi) = if r > 0.0 { (v.x / r, v.y / r) } else { (1.0, 0.0) };
        Dir { theta, phi, cos_phi, sin_phi, v }
    }
}

/// `sin` and `cos` of the last ring's 75 degrees.
const SIN_MAX: f64 = 0.965_925_826_289_068_3;
const COS_MAX: f64 = 0.258_819_045_102_520_74;

/// The nearest sample by angle (among the quadrilinear neighbours, which bracket the
/// direction); an incident direction nearer the 90-degree ring than the 75-degree one has none.
pub fn nearest(dir: &Dir, role: Role) -> Taps {
    nearest_dir(dir.v, role)
}

/// [`nearest`] for a unit local direction.
#[inline(always)]
fn nearest_dir(d: DVec3, role: Role) -> Taps {
    let (theta, phi) = to_angles(d);
    let mut taps = Taps::default();
    if role == Role::Incident && theta > THETA_MAX + RING_STEP * 0.5 {
        return taps;
    }
    // Beyond the last ring: the direction at 75 degrees with the same azimuth.
    let d = if theta > THETA_MAX {
        let r = (d.x * d.x + d.y * d.y).sqrt().max(f64::MIN_POSITIVE);
        DVec3::new(d.x / r * SIN_MAX, d.y / r * SIN_MAX, COS_MAX)
    } else {
        d
    };
    let q = quadrilinear(theta.min(THETA_MAX), phi, Role::Outgoing);
    let v = &INTERPOLATOR.vectors;
    let (mut best, mut cos) = (q.index[0] as usize, -2.0);
    for &i in &q.index {
        let c = v[i as usize].dot(d);
        (best, cos) = if c > cos { (i as usize, c) } else { (best, cos) };
    }
    taps.push(best, 1.0);
    taps
}

/// The taps of `scheme` for a direction.
#[inline]
pub fn taps_of(scheme: Scheme, dir: &Dir, role: Role) -> Taps {
    match scheme {
        Scheme::Nearest => nearest(dir, role),
        Scheme::Quadrilinear => quadrilinear(dir.theta, dir.phi, role),
        Scheme::Barycentric => INTERPOLATOR.barycentric(dir.theta, (dir.cos_phi, dir.sin_phi), role),
    }
}

/// The taps of `scheme` for direction `(theta, phi)` (radians, phi in `[0, 2 pi)`).
pub fn taps(scheme: Scheme, theta: f64, phi: f64, role: Role) -> Taps {
    taps_of(scheme, &Dir::from_angles(theta, phi), role)
}

/// The taps for a unit local direction (z along the normal). Inlined, so that the taps
/// stay in registers; the other schemes are calls.
#[inline(always)]
pub fn taps_dir(scheme: Scheme, d: DVec3, role: Role) -> Taps {
    match scheme {
        Scheme::Quadrilinear => {
            // The angles are all it needs.
            let (theta, phi) = to_angles(d);
            quadrilinear(theta, phi, role)
        }
        Scheme::Nearest => nearest_dir(d, role),
        Scheme::Barycentric => barycentric_dir(d, role),
    }
}

/// The barycentric taps of a unit local direction: the projection needs theta and the
/// azimuth's cosine and sine, not the azimuth itself.
#[inline(never)]
fn barycentric_dir(d: DVec3, role: Role) -> Taps {
    let r = (d.x * d.x + d.y * d.y).sqrt();
    let azimuth = if r > 0.0 { (d.x / r, d.y / r) } else { (1.0, 0.0) };
    INTERPOLATOR.barycentric(fast_acos(d.z), azimuth, role)
}

#[derive(Clone, Copy, Debug)]
struct Vertex {
    p: Point2<f64>,
    index: usize,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

/// Cells per side of the grid over the projected disk that lists the triangles per cell.
const GRID: usize = 24;

/// The precomputed tables: sample vectors, the triangulation of the projected directions and
/// a grid over it so a point finds its triangle among one to four candidates.
pub struct Interpolator {
    pub vectors: [DVec3; DIRECTIONS],
    /// Projected sample positions and triangles (direction indices, counter-clockwise).
    pub points: [DVec2; DIRECTIONS],
    pub triangles: Vec<[usize; 3]>,
    /// Per triangle, the affine map to its 2nd and 3rd barycentric coordinates:
    /// `l1 = a0 + a1 x + a2 y`, `l2 = b0 + b1 x + b2 y`.
    maps: Vec<[f64; 6]>,
    /// The triangles of grid cell `c`: `cell_triangles[cell_start[c]..cell_start[c + 1]]`.
    cell_start: Vec<u16>,
    cell_triangles: Vec<u8>,
}

pub static INTERPOLATOR: LazyLock<Interpolator> = LazyLock::new(Interpolator::new);

/// A direction's position on the projected disk.
#[inline]
pub fn project(theta: f64, phi: f64) -> DVec2 {
    let (s, c) = phi.sin_cos();
    DVec2::new(theta * c, theta * s)
}

fn cell_of(p: DVec2) -> (usize, usize) {
    let f = |x: f64| (((x + THETA_MAX) / (2.0 * THETA_MAX) * GRID as f64).floor().max(0.0) as usize).min(GRID - 1);
    (f(p.x), f(p.y))
}

impl Interpolator {
    fn new() -> Self {
        let points: [DVec2; DIRECTIONS] = std::array::from_fn(|i| {
            let (_, t, p) = angles(i);
            project(t, p)
        });
        let mut dt: DelaunayTriangulation<Vertex> = DelaunayTriangulation::new();
        for (index, p) in points.iter().enumerate() {
            // 81 distinct finite points: insertion cannot fail.
            let _ = dt.insert(Vertex { p: Point2::new(p.x, p.y), index });
        }
        let triangles: Vec<[usize; 3]> = dt.inner_faces().map(|f| f.vertices().map(|v| v.data().index)).collect();
        let mut cells = vec![Vec::new(); GRID * GRID];
        for (k, t) in triangles.iter().enumerate() {
            let lo = t.iter().fold(DVec2::INFINITY, |a, &i| a.min(points[i])) - 1e-9;
            let hi = t.iter().fold(DVec2::NEG_INFINITY, |a, &i| a.max(points[i])) + 1e-9;
            let (x0, y0) = cell_of(lo);
            let (x1, y1) = cell_of(hi);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    cells[y * GRID + x].push(k as u16);
                }
            }
        }
        let maps = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i]);
                let d = (b - a).perp_dot(c - a);
                // l1 = (p - a) x (c - a) / d, l2 = (b - a) x (p - a) / d, expanded in p.
                let (e, f) = (c - a, b - a);
                [(-a.perp_dot(e)) / d, e.y / d, -e.x / d, (f.perp_dot(-a)) / d, -f.y / d, f.x / d]
            })
            .collect();
        let mut cell_start = vec![0u16];
        let mut cell_triangles = Vec::new();
        for c in &cells {
            cell_triangles.extend(c.iter().map(|&k| k as u8));
            cell_start.push(cell_triangles.len() as u16);
        }
        Self { vectors: vectors(), points, triangles, maps, cell_start, cell_triangles }
    }

    /// Barycentric coordinates of `p` in triangle `k`.
    #[inline]
    fn bary(&self, k: usize, p: DVec2) -> [f64; 3] {
        let m = &self.maps[k];
        let l1 = m[0] + m[1] * p.x + m[2] * p.y;
        let l2 = m[3] + m[4] * p.x + m[5] * p.y;
        [1.0 - l1 - l2, l1, l2]
    }

    /// Barycentric interpolation in the triangle holding the projected direction; outside
    /// the hull (the 75-degree ring's polygon) the direction moves radially onto it.
    pub fn barycentric(&self, theta: f64, (cos_phi, sin_phi): (f64, f64), role: Role) -> Taps {
        let (theta, fade) = clamp_theta(theta, role);
        let p = DVec2::new(theta * cos_phi, theta * sin_phi);
        let (cx, cy) = cell_of(p);
        let mut best: Option<(usize, [f64; 3])> = None;
        let c = cy * GRID + cx;
        let range = self.cell_start[c] as usize..self.cell_start[c + 1] as usize;
        for &k in &self.cell_triangles[range] {
            let l = self.bary(k as usize, p);
            let m = l[0].min(l[1]).min(l[2]);
            if best.as_ref().is_none_or(|b| m > b.1[0].min(b.1[1]).min(b.1[2])) {
                best = Some((k as usize, l));
            }
            if m >= 0.0 {
                break;
            }
        }
        let mut taps = Taps::default();
        match best {
            Some((k, l)) if l.iter().all(|&x| x >= -1e-12) => {
                for (j, &i) in self.triangles[k].iter().enumerate() {
                    taps.push(i, l[j].max(0.0) * fade);
                }
            }
            _ => {
                // Outside the hull: the chord between the bracketing 75-degree samples,
                // crossed by the ray from the pole at azimuth phi.
                let (a, b, _) = ring_pair(5, fast_atan2_positive(sin_phi, cos_phi));
                let (pa, pb) = (self.points[a], self.points[b]);
                let dir = DVec2::new(cos_phi, sin_phi);
                let e = pb - pa;
                let s = (dir.perp_dot(pa) / e.perp_dot(dir)).clamp(0.0, 1.0);
                taps.push(a, (1.0 - s) * fade);
                taps.push(b, s * fade);
            }
        }
        taps
    }
}

#[cfg(test)]
mod tests {
    use super::super::directions::to_vector;
    use super::*;

    #[test]
    fn every_scheme_puts_all_weight_on_a_sample_direction() {
        for scheme in Scheme::ALL {
            for i in 0..DIRECTIONS {
                let (_, t, p) = angles(i);
                for role in [Role::Incident, Role::Outgoing] {
                    let taps = taps(scheme, t, p, role);
                    assert!((taps.weight_of(i) - 1.0).abs() < 1e-6, "{scheme:?} at sample {i}: {taps:?}");
                    // Through a vector too (fast atan2): still all of it, to 1e-6.
                    let v = taps_dir(scheme, to_vector(t, p), role);
                    assert!((v.weight_of(i) - 1.0).abs() < 1e-6, "{scheme:?} at vector {i}: {v:?}");
                }
            }
        }
    }

    #[test]
    fn weights_sum_to_one_up_to_75_degrees_and_fade_to_zero_at_90() {
        for scheme in [Scheme::Quadrilinear, Scheme::Barycentric] {
            for k in 0..500 {
                let t = (k as f64 * 0.1847).rem_euclid(std::f64::consts::FRAC_PI_2);
                let p = (k as f64 * 2.3999).rem_euclid(std::f64::consts::TAU);
                let s: f32 = taps(scheme, t, p, Role::Incident).iter().map(|x| x.1).sum();
                let want = if t <= THETA_MAX { 1.0 } else { (std::f64::consts::FRAC_PI_2 - t) / RING_STEP };
                assert!((s as f64 - want).abs() < 1e-5, "{scheme:?} at ({t}, {p}): {s} vs {want}");
                let s: f32 = taps(scheme, t, p, Role::Outgoing).iter().map(|x| x.1).sum();
                assert!((s - 1.0).abs() < 1e-5);
            }
            let grazing = taps(scheme, std::f64::consts::FRAC_PI_2, 0.3, Role::Incident);
            assert!(grazing.iter().all(|t| t.1 == 0.0), "{grazing:?}");
        }
    }

    #[test]
    fn the_last_ring_constants_are_its_sine_and_cosine() {
        let (s, c) = THETA_MAX.sin_cos();
        assert!((s - SIN_MAX).abs() < 1e-15 && (c - COS_MAX).abs() < 1e-15);
    }

    #[test]
    fn the_triangulation_covers_the_hull_once() {
        let it = &*INTERPOLATOR;
        // Euler for a triangulated convex polygon: 2 n - h - 2 triangles for h hull points.
        assert_eq!(it.triangles.len(), 2 * DIRECTIONS - 24 - 2);
        let area: f64 = (0..it.triangles.len())
            .map(|k| {
                let [a, b, c] = it.triangles[k].map(|i| it.points[i]);
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum();
        let polygon = 0.5 * 24.0 * THETA_MAX * THETA_MAX * (std::f64::consts::TAU / 24.0).sin();
        assert!((area - polygon).abs() < 1e-9, "{area} vs {polygon}");
    }
}
