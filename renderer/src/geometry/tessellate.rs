//! Uniform tessellation of patches into triangles: the baseline that direct ray tracing is
//! measured against, not a step of the renderer.

use crate::geometry::patch::Patch;
use crate::geometry::triangle::Triangle;

/// `2 n^2` triangles on an `(n + 1) x (n + 1)` grid of surface points.
pub fn tessellate(p: &Patch, n: u32, out: &mut Vec<Triangle>) {
    let n = n.max(1) as usize;
    let mut grid = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            grid.push(p.eval(i as f64 / n as f64, j as f64 / n as f64));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = grid[j * (n + 1) + i];
            let b = grid[j * (n + 1) + i + 1];
            let c = grid[(j + 1) * (n + 1) + i];
            let d = grid[(j + 1) * (n + 1) + i + 1];
            out.push(Triangle { v: [a, b, d] });
            out.push(Triangle { v: [a, d, c] });
        }
    }
}
