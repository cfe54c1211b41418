//! The UBO2003 / ATRIUM hemispherical sampling (Bonn; paper section 5.2): 81 directions on
//! theta rings 0, 15, 30, 45, 60, 75 degrees with 1, 6, 12, 18, 20, 24 equally spaced
//! azimuths, used for both light and view. `data/btf/ubo2003_81_directions.csv` is the same
//! table (a test checks it line by line).

use glam::DVec3;

/// Number of sampled directions, and of (incident, outgoing) pairs.
pub const DIRECTIONS: usize = 81;
pub const PAIRS: usize = DIRECTIONS * DIRECTIONS;
/// Ring elevations in degrees from the normal, and azimuths per ring.
pub const RING_THETA_DEG: [f64; 6] = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0];
pub const RING_COUNT: [usize; 6] = [1, 6, 12, 18, 20, 24];
/// The index of each ring's first direction.
pub const RING_START: [usize; 6] = [0, 1, 7, 19, 37, 57];
/// Theta ring spacing, radians.
pub const RING_STEP: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// The last stored ring (75 degrees), radians.
pub const THETA_MAX: f64 = 5.0 * RING_STEP;

/// Direction `index` as (ring, theta, phi), angles in radians.
pub fn angles(index: usize) -> (usize, f64, f64) {
    let ring = RING_START.iter().rposition(|&s| s <= index).unwrap_or(0);
    let k = index - RING_START[ring];
    let phi = std::f64::consts::TAU * k as f64 / RING_COUNT[ring] as f64;
    (ring, RING_THETA_DEG[ring].to_radians(), phi)
}

/// The unit vector of `(theta, phi)` in the local frame (z along the normal).
#[inline]
pub fn to_vector(theta: f64, phi: f64) -> DVec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * cp, st * sp, ct)
}

/// All 81 directions as unit vectors, in table order.
pub fn vectors() -> [DVec3; DIRECTIONS] {
    std::array::from_fn(|i| {
        let (_, t, p) = angles(i);
        to_vector(t, p)
    })
}

/// `atan(x)` for `0 <= x <= 1` (Abramowitz and Stegun 4.4.49, |error| <= 2e-8).
#[inline(always)]
fn atan_unit(x: f64) -> f64 {
    const A: [f64; 8] = [
        0.9999993329,
        -0.3332985605,
        0.1994653599,
        -0.1390853351,
        0.0964200441,
        -0.0559098861,
        0.0218612288,
        -0.0040540580,
    ];
    // Estrin's scheme in x^2: a shorter dependency chain than Horner's.
    let y = x * x;
    let (y2, y4) = (y * y, y * y * y * y);
    let p03 = (A[0] + A[1] * y) + (A[2] + A[3] * y) * y2;
    let p47 = (A[4] + A[5] * y) + (A[6] + A[7] * y) * y2;
    x * (p03 + p47 * y4)
}

/// `atan2(y, x)` in `[0, 2 pi)` without the library call: octant reduction and
/// [`atan_unit`], written as selects rather than branches (random directions would
/// mispredict them).
#[inline(always)]
pub fn fast_atan2_positive(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let a = atan_unit(if hi > 0.0 { lo / hi } else { 0.0 });
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 && a > 0.0 { TAU - a } else { a }
}

/// `acos z` for a unit direction's `z`: Abramowitz and Stegun 4.4.46,
/// `acos x = sqrt(1 - x) p(x)` for `0 <= x <= 1`, |error| <= 2e-8, and `pi - acos |z|`
/// below the horizon.
#[inline(always)]
pub fn fast_acos(z: f64) -> f64 {
    const A: [f64; 8] = [
        1.5707963050,
        -0.2145988016,
        0.0889789874,
        -0.0501743046,
        0.0308918810,
        -0.0170881256,
        0.0066700901,
        -0.0012624911,
    ];
    let x = z.abs().min(1.0);
    let (x2, x4) = (x * x, x * x * x * x);
    let p03 = (A[0] + A[1] * x) + (A[2] + A[3] * x) * x2;
    let p47 = (A[4] + A[5] * x) + (A[6] + A[7] * x) * x2;
    let a = (1.0 - x).sqrt() * (p03 + p47 * x4);
    if z < 0.0 { std::f64::consts::PI - a } else { a }
}

/// `(theta, phi)` of a unit local direction, phi in `[0, 2 pi)`. Theta from `acos z`, a
/// shorter chain than `atan2(r, z)`: the BTF look-up waits on it.
#[inline(always)]
pub fn to_angles(d: DVec3) -> (f64, f64) {
    (fast_acos(d.z), fast_atan2_positive(d.y, d.x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_matches_the_ubo2003_csv() {
        let csv = include_str!("../../../../data/btf/ubo2003_81_directions.csv");
        let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#') && !l.starts_with("index")).collect();
        assert_eq!(rows.len(), DIRECTIONS);
        for (i, row) in rows.iter().enumerate() {
            let f: Vec<f64> = row.split(',').map(|x| x.trim().parse().expect("a number")).collect();
            let (ring, t, p) = angles(i);
            assert_eq!((f[0] as usize, f[1] as usize), (i, ring), "row {i}");
            assert!((f[2] - t.to_degrees()).abs() < 1e-9 && (f[3] - p.to_degrees()).abs() < 1e-9, "row {i}");
        }
    }

    #[test]
    fn fast_atan2_agrees_with_the_library() {
        let mut worst = 0.0f64;
        for k in 0..20_000 {
            let a = k as f64 * 0.000314159 * 1.0001;
            for r in [1e-3, 1.0, 7.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                let want = y.atan2(x).rem_euclid(std::f64::consts::TAU);
                let d = (fast_atan2_positive(y, x) - want).abs();
                worst = worst.max(d.min(std::f64::consts::TAU - d));
            }
        }
        assert!(worst < 5e-8, "worst error {worst}");
        assert_eq!(fast_atan2_positive(0.0, 0.0), 0.0);
        assert_eq!(fast_atan2_positive(0.0, 1.0), 0.0);
        assert!((fast_atan2_positive(0.0, -1.0) - std::f64::consts::PI).abs() < 1e-15);
        for k in 0..=2000 {
            let z = -1.0 + k as f64 * 1e-3;
            assert!((fast_acos(z) - z.acos()).abs() < 5e-8, "acos {z}");
        }
    }
}
