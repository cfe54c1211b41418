//! The brute-force reference for trim classification: each loop's exact curves sampled very
//! densely into a closed polyline, and the winding number of that polyline around the point.
//! A point is kept when an odd number of loops wind around it (orientation does not matter).
//! Slow (linear in the samples of the loops near the point); for tests and the bench only.

use glam::DVec2;

use crate::trim::TrimSurface;

/// One segment's samples (its end included) with their box.
#[derive(Clone, Debug)]
struct Chunk {
    pts: Vec<DVec2>,
    lo: DVec2,
    hi: DVec2,
}

/// Loops as closed polylines, cut into one chunk per segment.
#[derive(Clone, Debug)]
pub struct Reference {
    loops: Vec<(Vec<Chunk>, DVec2, DVec2)>,
}

/// The winding number of the closed polyline `poly` around `q` (Sunday's crossing form), and
/// the distance from `q` to it.
pub fn winding(poly: &[DVec2], q: DVec2) -> (i32, f64) {
    let n = poly.len();
    let mut closed = poly.to_vec();
    if n > 0 {
        closed.push(poly[0]);
    }
    open_winding(&closed, q)
}

/// The signed crossings of the open polyline `pts` with the ray from `q` towards `+x`, and
/// the distance from `q` to it.
fn open_winding(pts: &[DVec2], q: DVec2) -> (i32, f64) {
    let mut w = 0;
    let mut d2 = f64::INFINITY;
    for e in pts.windows(2) {
        let (a, b) = (e[0], e[1]);
        let ab = b - a;
        let l2 = ab.length_squared();
        let t = if l2 > 0.0 { ((q - a).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        d2 = d2.min((a + ab * t - q).length_squared());
        let side = ab.perp_dot(q - a);
        if a.y <= q.y {
            if b.y > q.y && side > 0.0 {
                w += 1;
            }
        } else if b.y <= q.y && side < 0.0 {
            w -= 1;
        }
    }
    (w, d2.sqrt())
}

fn chunk(pts: Vec<DVec2>) -> Chunk {
    let lo = pts.iter().fold(DVec2::splat(f64::INFINITY), |a, p| a.min(*p));
    let hi = pts.iter().fold(DVec2::splat(f64::NEG_INFINITY), |a, p| a.max(*p));
    Chunk { pts, lo, hi }
}

impl Reference {
    /// `samples` points per curved segment (a line is exact with its two ends).
    pub fn new(surface: &TrimSurface, samples: usize) -> Self {
        let n = samples.max(1);
        let loops = surface
            .loops
            .iter()
            .filter(|l| !l.segments.is_empty())
            .map(|l| {
                let mut chunks = Vec::with_capacity(l.segments.len() + 1);
                let m = l.segments.len();
                for (k, s) in l.segments.iter().enumerate() {
                    let steps = if s.degree() == 1 { 1 } else { n };
                    let pts: Vec<DVec2> = (0..=steps).map(|i| s.eval(i as f64 / steps as f64)).collect();
                    chunks.push(chunk(pts));
                    // A gap to the next segment is bridged by a straight edge.
                    let next = l.segments[(k + 1) % m].start();
                    if next != s.end() {
                        chunks.push(chunk(vec![s.end(), next]));
                    }
                }
                let lo = chunks.iter().fold(DVec2::splat(f64::INFINITY), |a, c| a.min(c.lo));
                let hi = chunks.iter().fold(DVec2::splat(f64::NEG_INFINITY), |a, c| a.max(c.hi));
                (chunks, lo, hi)
            })
            .collect();
        Self { loops }
    }

    /// Whether `q` is kept (`None` within `min_dist` of a loop, where sampling cannot
    /// decide), and the distance to the nearest loop (exact up to the sampling's sag when it
    /// is below `max(min_dist, 1e-6)`, otherwise a lower bound).
    pub fn classify(&self, q: DVec2, min_dist: f64) -> (Option<bool>, f64) {
        let cutoff = min_dist.max(1e-6);
        let gap = |lo: DVec2, hi: DVec2| (lo - q).max(q - hi).max(DVec2::ZERO).length();
        let below = |p: DVec2| (p.y <= q.y) as i32;
        let mut odd = false;
        let mut dist = f64::INFINITY;
        for (chunks, lo, hi) in &self.loops {
            let g = gap(*lo, *hi);
            if g > cutoff {
                dist = dist.min(g);
                continue; // outside the loop's box: it winds zero times
            }
            let mut w = 0;
            for c in chunks {
                let g = gap(c.lo, c.hi);
                if g > cutoff && (c.hi.x < q.x || c.lo.y > q.y || c.hi.y < q.y || c.lo.x > q.x) {
                    dist = dist.min(g);
                    // Wholly left of, above, below or right of the point: only a chunk to the
                    // right crosses the ray, and then its crossings telescope.
                    if c.lo.x > q.x {
                        w += below(c.pts[0]) - below(c.pts[c.pts.len() - 1]);
                    }
                    continue;
                }
                let (cw, d) = open_winding(&c.pts, q);
                w += cw;
                dist = dist.min(d);
            }
            if w != 0 {
                odd = !odd;
            }
        }
        (if dist < min_dist { None } else { Some(odd) }, dist)
    }
}

/// Whether `q` is kept, by the reference; `None` within `min_dist` of a loop.
pub fn reference_contains(surface: &TrimSurface, q: DVec2, min_dist: f64, samples: usize) -> Option<bool> {
    Reference::new(surface, samples).classify(q, min_dist).0
}
