//! The per-surface 2D acceleration structure: a uniform grid over the trim's monotone pieces,
//! each cell listing the pieces that touch it and storing the in/out state of its centre.
//! A query walks from the cell's centre to the point along an L-shaped path (horizontal, then
//! vertical) and flips the state at each exact crossing with the cell's few pieces, so its
//! cost depends on the pieces near the point, not on the trim's size (in the spirit of the
//! per-patch 2D kd-tree of Benthin et al. / the paper's section 2.2, flattened to a grid).
//!
//! The in/out rule is even-odd (crossing parity), so nesting is right whatever the file's loop
//! orientation. Crossings use half-open intervals (a piece counts on `[lo, hi)`), so a path
//! through a piece's endpoint or along a tangent is counted exactly once or not at all, and
//! points within `on_curve` of a curve are kept (closed trim regions: two surfaces sharing a
//! trim edge leave no crack there).

use glam::DVec2;

use crate::trim::TrimSurface;
use crate::trim::piece::{Piece, split_monotone};
use crate::trim::repair::repair;

/// How finely the grid is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimGridSettings {
    /// Target cells per monotone piece (the grid has about this many times more cells).
    pub cells_per_piece: f64,
    pub max_cells_per_side: u32,
    /// Points this close to a curve, relative to the trim's size, are kept.
    pub on_curve: f64,
}

impl Default for TrimGridSettings {
    fn default() -> Self {
        Self { cells_per_piece: 4.0, max_cells_per_side: 1024, on_curve: 1e-10 }
    }
}

/// A rectangle's relation to the trimmed region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RectState {
    Inside,
    Outside,
    /// A curve passes through (or near) it.
    Mixed,
}

#[derive(Clone, Debug)]
pub struct TrimGrid {
    origin: DVec2,
    cell: DVec2,
    inv_cell: DVec2,
    nx: u32,
    ny: u32,
    pub pieces: Vec<Piece>,
    cell_start: Vec<u32>,
    items: Vec<u32>,
    /// Whether each cell's centre is inside the trim.
    center_in: Vec<bool>,
    on_tol: f64,
    /// The surface had no usable loop: everything is kept.
    untrimmed: bool,
    pub loops: usize,
    pub segments: usize,
    /// Warnings from repairing the loops.
    pub warnings: Vec<String>,
}

impl TrimGrid {
    pub fn build(surface: &TrimSurface, s: &TrimGridSettings) -> TrimGrid {
        let (fixed, mut warnings) = repair(surface);
        let mut pieces = Vec::new();
        for l in &fixed.loops {
            for seg in &l.segments {
                split_monotone(seg, &mut pieces);
            }
        }
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in &pieces {
            lo = lo.min(p.lo);
            hi = hi.max(p.hi);
        }
        if !(hi - lo).is_finite() && !pieces.is_empty() {
            // Points so far apart that their distance overflows: no grid can hold them.
            warnings.push(
                "the trim's points span more than the floating-point range: the surface is kept untrimmed".into(),
            );
            pieces.clear();
        }
        let untrimmed = pieces.is_empty();
        if untrimmed {
            if !surface.loops.is_empty() {
                warnings.push("the trim has no usable loop: the surface is kept untrimmed".into());
            }
            lo = DVec2::ZERO;
            hi = DVec2::ONE;
        }
        let size = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        let on_tol = s.on_curve * size;
        // A margin so that every piece lies strictly inside the grid, at least a few units in
        // the last place of the coordinates (a loop within rounding of one point has no extent
        // of its own).
        let ulps = 4.0 * f64::EPSILON * lo.abs().max(hi.abs()).max_element();
        let margin = (1e-6 * size + 2.0 * on_tol).max(ulps);
        let (lo, hi) = (lo - margin, hi + margin);
        let ext = hi - lo;
        let cells = (pieces.len() as f64 * s.cells_per_piece).max(1.0);
        let aspect = ext.x / ext.y;
        let max = s.max_cells_per_side.max(1) as f64;
        let nx = ((cells * aspect).sqrt().ceil().clamp(1.0, max) as u32).max(1);
        let ny = ((cells / aspect).sqrt().ceil().clamp(1.0, max) as u32).max(1);
        let cell = DVec2::new(ext.x / nx as f64, ext.y / ny as f64);
        let inv_cell = DVec2::new(nx as f64 / ext.x, ny as f64 / ext.y);
        let mut g = TrimGrid {
            origin: lo,
            cell,
            inv_cell,
            nx,
            ny,
            pieces,
            cell_start: Vec::new(),
            items: Vec::new(),
            center_in: Vec::new(),
            on_tol,
            untrimmed,
            loops: fixed.loops.len(),
            segments: fixed.segment_count(),
            warnings,
        };
        g.fill_cells();
        g.fill_centers();
        g
    }

    /// The cell range `[i0, i1] x [j0, j1]` overlapping `[lo, hi]` (clamped to the grid).
    #[inline]
    fn cell_range(&self, lo: DVec2, hi: DVec2) -> (u32, u32, u32, u32) {
        let a = ((lo - self.origin) * self.inv_cell).floor();
        let b = ((hi - self.origin) * self.inv_cell).floor();
        let cx = |x: f64| x.clamp(0.0, (self.nx - 1) as f64) as u32;
        let cy = |y: f64| y.clamp(0.0, (self.ny - 1) as f64) as u32;
        (cx(a.x), cx(b.x), cy(a.y), cy(b.y))
    }

    fn fill_cells(&mut self) {
        let n = (self.nx * self.ny) as usize;
        let mut count = vec![0u32; n + 1];
        let t = self.on_tol;
        for p in &self.pieces {
            let (i0, i1, j0, j1) = self.cell_range(p.lo - t, p.hi + t);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    count[(j * self.nx + i) as usize + 1] += 1;
                }
            }
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[n] as usize];
        for (pi, p) in self.pieces.iter().enumerate() {
            let (i0, i1, j0, j1) = self.cell_range(p.lo - t, p.hi + t);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = (j * self.nx + i) as usize;
                    items[fill[c] as usize] = pi as u32;
                    fill[c] += 1;
                }
            }
        }
        self.cell_start = count;
        self.items = items;
    }

    /// Each row's centre line crosses the pieces at sorted `x`; a cell centre is inside when an
    /// odd number of crossings lie to its left.
    fn fill_centers(&mut self) {
        let mut center_in = vec![false; (self.nx * self.ny) as usize];
        let mut xs = Vec::new();
        for j in 0..self.ny {
            let y = self.origin.y + (j as f64 + 0.5) * self.cell.y;
            xs.clear();
            for p in &self.pieces {
                if p.lo.y <= y && y < p.hi.y {
                    xs.push(p.x_at_y(y));
                }
            }
            xs.sort_by(f64::total_cmp);
            let mut k = 0;
            for i in 0..self.nx {
                let x = self.origin.x + (i as f64 + 0.5) * self.cell.x;
                while k < xs.len() && xs[k] < x {
                    k += 1;
                }
                center_in[(j * self.nx + i) as usize] = k % 2 == 1;
            }
        }
        self.center_in = center_in;
    }

    #[inline(always)]
    fn cell_center(&self, i: u32, j: u32) -> DVec2 {
        self.origin + (DVec2::new(i as f64, j as f64) + 0.5) * self.cell
    }

    /// Whether `q` is kept by the trim: inside an odd number of loops, or on a curve.
    #[inline]
    pub fn contains(&self, q: DVec2) -> bool {
        if self.untrimmed {
            return true;
        }
        let f = (q - self.origin) * self.inv_cell;
        if !(f.x >= 0.0 && f.y >= 0.0 && f.x < self.nx as f64 && f.y < self.ny as f64) {
            return false; // outside every loop (and NaN)
        }
        let (i, j) = (f.x as u32, f.y as u32);
        let cell = (j * self.nx + i) as usize;
        let c = self.cell_center(i, j);
        let (hx0, hx1) = if q.x < c.x { (q.x, c.x) } else { (c.x, q.x) };
        let (vy0, vy1) = if q.y < c.y { (q.y, c.y) } else { (c.y, q.y) };
        let t = self.on_tol;
        let items = &self.items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize];
        // The path's corner must not lie on a curve: it does when the point shares its `x`
        // with a vertical line (a domain edge, an iso-line); then go vertically first.
        let vertical_first = items.iter().any(|&pi| {
            let p = &self.pieces[pi as usize];
            p.lo.x == p.hi.x && p.lo.x == q.x
        });
        let mut inside = self.center_in[cell];
        for &pi in items {
            let p = &self.pieces[pi as usize];
            // Whether the point is on the curve: only where it is inside the piece's box.
            let mut y_known = None;
            if q.x >= p.lo.x - t && q.x <= p.hi.x + t && q.y >= p.lo.y - t && q.y <= p.hi.y + t {
                if p.hi.x - p.lo.x >= p.hi.y - p.lo.y {
                    // Flatter than steep: the vertical distance measures it.
                    let qx = q.x.clamp(p.lo.x, p.hi.x);
                    let (a, b) = p.y_bounds(qx);
                    if q.y >= a - t && q.y <= b + t {
                        let y = p.y_at_x(qx);
                        if (y - q.y).abs() <= t {
                            return true;
                        }
                        y_known = Some(y);
                    }
                } else {
                    let qy = q.y.clamp(p.lo.y, p.hi.y);
                    let (a, b) = p.x_bounds(qy);
                    if q.x >= a - t && q.x <= b + t {
                        let x = p.x_at_y(qy);
                        if (x - q.x).abs() <= t {
                            return true;
                        }
                    }
                }
            }
            let flips = if vertical_first {
                v_cross(p, c.x, vy0, vy1, None) ^ h_cross(p, q.y, hx0, hx1)
            } else {
                h_cross(p, c.y, hx0, hx1) ^ v_cross(p, q.x, vy0, vy1, y_known)
            };
            inside ^= flips;
        }
        inside
    }

    /// How the rectangle `[lo, hi]` relates to the trim; conservative: `Mixed` whenever a
    /// piece's box comes near it.
    pub fn rect_state(&self, lo: DVec2, hi: DVec2) -> RectState {
        if self.untrimmed {
            return RectState::Inside;
        }
        let glo = self.origin;
        let ghi = self.origin + self.cell * DVec2::new(self.nx as f64, self.ny as f64);
        if hi.x < glo.x || hi.y < glo.y || lo.x >= ghi.x || lo.y >= ghi.y {
            return RectState::Outside;
        }
        let t = 2.0 * self.on_tol;
        let (i0, i1, j0, j1) = self.cell_range(lo, hi);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let cell = (j * self.nx + i) as usize;
                for &pi in &self.items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize] {
                    let p = &self.pieces[pi as usize];
                    if p.lo.x <= hi.x + t
                        && p.hi.x >= lo.x - t
                        && p.lo.y <= hi.y + t
                        && p.hi.y >= lo.y - t
                        && p.meets_rect(lo - t, hi + t, 12)
                    {
                        return RectState::Mixed;
                    }
                }
            }
        }
        // No curve comes near the rectangle: one point decides for all of it. A rectangle
        // reaching beyond the grid meets the outside there.
        let inside = self.contains((lo + hi) * 0.5);
        let within = lo.x >= glo.x && lo.y >= glo.y && hi.x < ghi.x && hi.y < ghi.y;
        match (inside, within) {
            (false, _) => RectState::Outside,
            (true, true) => RectState::Inside,
            (true, false) => RectState::Mixed,
        }
    }

    pub fn cells(&self) -> (u32, u32) {
        (self.nx, self.ny)
    }

    /// The grid's lower corner and cell size in `(s, t)` (for the trimming-loop view).
    pub fn cell_layout(&self) -> (DVec2, DVec2) {
        (self.origin, self.cell)
    }

    /// Cell `(i, j)`'s number of listed pieces and whether its centre is inside the trim.
    pub fn cell_info(&self, i: u32, j: u32) -> Option<(usize, bool)> {
        (i < self.nx && j < self.ny).then(|| {
            let c = (j * self.nx + i) as usize;
            ((self.cell_start[c + 1] - self.cell_start[c]) as usize, self.center_in[c])
        })
    }

    /// Average pieces listed per cell.
    pub fn avg_items_per_cell(&self) -> f64 {
        self.items.len() as f64 / (self.nx * self.ny) as f64
    }

    pub fn memory_bytes(&self) -> usize {
        self.pieces.len() * std::mem::size_of::<Piece>()
            + (self.cell_start.len() + self.items.len()) * 4
            + self.center_in.len()
    }

    /// The on-curve tolerance in `(s, t)` units.
    pub fn on_curve_tolerance(&self) -> f64 {
        self.on_tol
    }
}

/// Whether piece `p` crosses the horizontal segment at height `y`, `x` in `[x0, x1)`
/// (half-open in `y` too: a piece counts on `[lo.y, hi.y)`).
#[inline(always)]
fn h_cross(p: &Piece, y: f64, x0: f64, x1: f64) -> bool {
    if !(p.lo.y <= y && y < p.hi.y && p.hi.x >= x0 && p.lo.x < x1) {
        return false;
    }
    let (a, b) = p.x_bounds(y);
    let (a, b) = (a.max(p.lo.x), b.min(p.hi.x));
    if a >= x0 && b < x1 {
        true
    } else if b < x0 || a >= x1 {
        false
    } else {
        p.crossing_in(1, y, x0, x1)
    }
}

/// Whether piece `p` crosses the vertical segment at `x`, `y` in `[y0, y1)`; `known`: the
/// crossing's `y` if already solved.
#[inline(always)]
fn v_cross(p: &Piece, x: f64, y0: f64, y1: f64, known: Option<f64>) -> bool {
    if !(p.lo.x <= x && x < p.hi.x && p.hi.y >= y0 && p.lo.y < y1) {
        return false;
    }
    let (a, b) = p.y_bounds(x);
    let (a, b) = (a.max(p.lo.y), b.min(p.hi.y));
    if a >= y0 && b < y1 {
        true
    } else if b < y0 || a >= y1 {
        false
    } else if let Some(y) = known {
        y >= y0 && y < y1
    } else {
        p.crossing_in(0, x, y0, y1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::reference::Reference;
    use crate::trim::{TrimLoop, TrimSegment};

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn square_with_hole_and_island() {
        let surf = TrimSurface {
            loops: vec![
                TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)),
                TrimLoop::circle(v(0.5, 0.5), 0.3).reversed(),
                TrimLoop::circle(v(0.5, 0.5), 0.1),
            ],
        };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        assert!(g.warnings.is_empty(), "{:?}", g.warnings);
        assert!(g.contains(v(0.05, 0.05)));
        assert!(!g.contains(v(0.5, 0.7)));
        assert!(g.contains(v(0.5, 0.5)));
        assert!(!g.contains(v(1.5, 0.5)));
        assert!(!g.contains(v(f64::NAN, 0.5)));
        let reference = Reference::new(&surf, 2000);
        let mut seed = 7;
        for _ in 0..20_000 {
            let q = v(lcg(&mut seed) * 1.2 - 0.1, lcg(&mut seed) * 1.2 - 0.1);
            if let (Some(r), _) = reference.classify(q, 1e-6) {
                assert_eq!(g.contains(q), r, "at {q}");
            }
        }
    }

    #[test]
    fn on_curve_points_and_endpoints_are_kept() {
        let surf = TrimSurface { loops: vec![TrimLoop::circle(v(0.5, 0.5), 0.25)] };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        for l in &surf.loops {
            for s in &l.segments {
                for k in 0..=16 {
                    let p = s.eval(k as f64 / 16.0);
                    assert!(g.contains(p), "on-curve point {p} must be kept");
                }
            }
        }
        // 1e-9 off the rightmost point (an arc endpoint and an x-extremum).
        assert!(g.contains(v(0.75 - 1e-9, 0.5)));
        assert!(!g.contains(v(0.75 + 1e-9, 0.5)));
        assert!(!g.contains(v(0.5, 0.75 + 1e-9)));
    }

    #[test]
    fn rect_states() {
        let surf = TrimSurface {
            loops: vec![TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)), TrimLoop::rect(v(0.4, 0.4), v(0.6, 0.6))],
        };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        assert_eq!(g.rect_state(v(0.45, 0.45), v(0.55, 0.55)), RectState::Outside);
        assert_eq!(g.rect_state(v(0.1, 0.1), v(0.3, 0.3)), RectState::Inside);
        assert_eq!(g.rect_state(v(0.3, 0.3), v(0.5, 0.5)), RectState::Mixed);
        assert_eq!(g.rect_state(v(2.0, 2.0), v(3.0, 3.0)), RectState::Outside);
        assert_eq!(g.rect_state(v(-1.0, -1.0), v(2.0, 2.0)), RectState::Mixed);
    }

    #[test]
    fn empty_or_degenerate_trim_keeps_everything_with_a_warning() {
        let a = v(0.2, 0.2);
        let surf = TrimSurface { loops: vec![TrimLoop { segments: vec![TrimSegment::line(a, a)] }] };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        assert!(g.contains(v(5.0, 5.0)));
        assert!(!g.warnings.is_empty());
    }

    #[test]
    fn a_loop_within_rounding_of_one_point_keeps_nothing_and_never_panics() {
        // Four segments a few units in the last place long, at 43 (a Ventilator face's
        // projected edges): the grid once had no extent, 0 cells and an index out of bounds.
        let (a, e) = (v(43.234751738617746, 10.392615279400886), 8.0 * f64::EPSILON);
        let pts = [a, a + v(43.0 * e, 0.0), a + v(43.0 * e, 10.0 * e), a + v(0.0, 10.0 * e)];
        let surf = TrimSurface { loops: vec![TrimLoop::polygon(&pts)] };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        assert!(!g.contains(v(43.0, 10.0)) && !g.contains(v(44.0, 10.39)));
    }

    #[test]
    fn points_whose_distance_overflows_keep_everything_with_a_warning() {
        // Finite points 2e308 apart: their distance is infinite.
        let surf = TrimSurface { loops: vec![TrimLoop::polygon(&[v(-1e308, 0.0), v(1e308, 0.0), v(0.0, 1.0)])] };
        let g = TrimGrid::build(&surf, &TrimGridSettings::default());
        assert!(g.contains(v(0.0, 0.5)) && !g.warnings.is_empty(), "{:?}", g.warnings);
    }
}
