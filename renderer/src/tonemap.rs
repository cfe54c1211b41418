//! Tone mapping of the linear film for display: the paper's simple logarithmic operator
//! (section 7.2), Reinhard et al.'s global operator (2002, "Photographic tone reproduction")
//! with automatic exposure from the film's log-average luminance, and Narkowicz's fit of the
//! ACES filmic curve (2015). The film itself, and EXR output, stay linear.

use glam::Vec3;

use crate::environment::luminance;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operator {
    /// Clamp after exposure.
    Linear,
    /// `L_d = log(1 + L) / log(1 + L_white)`, applied to luminance, colours scaled along.
    Logarithmic { white: f32 },
    /// `L_d = L (1 + L / L_white^2) / (1 + L)`.
    Reinhard { white: f32 },
    /// ACES filmic (Narkowicz 2015), per channel.
    Filmic,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneMap {
    pub operator: Operator,
    /// Exposure in stops (a factor `2^ev`).
    pub exposure_ev: f32,
    /// Scale the film so that its log-average luminance maps to middle grey (0.18) first.
    pub auto_exposure: bool,
}

impl Default for ToneMap {
    fn default() -> Self {
        Self { operator: Operator::Filmic, exposure_ev: 0.0, auto_exposure: false }
    }
}

/// The log-average luminance `exp(mean(log(delta + L)))` of finite pixels (Reinhard 2002).
pub fn log_average_luminance(pixels: &[Vec3]) -> f32 {
    let (sum, n) = pixels
        .iter()
        .map(|p| luminance(*p))
        .filter(|l| l.is_finite() && *l >= 0.0)
        .fold((0.0f64, 0usize), |(s, n), l| (s + (1e-4 + l as f64).ln(), n + 1));
    if n == 0 { 0.0 } else { (sum / n as f64).exp() as f32 }
}

fn aces(x: f32) -> f32 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

impl ToneMap {
    /// The factor applied before the operator.
    pub fn scale(&self, pixels: &[Vec3]) -> f32 {
        let auto = if self.auto_exposure {
            let avg = log_average_luminance(pixels);
            if avg > 0.0 { 0.18 / avg } else { 1.0 }
        } else {
            1.0
        };
        auto * self.exposure_ev.exp2()
    }

    /// Display values in `[0, 1]` (linear, before the sRGB transfer); NaN and negative
    /// input map to black, infinity to white.
    pub fn map(&self, c: Vec3, scale: f32) -> Vec3 {
        let c = Vec3::new(fix(c.x), fix(c.y), fix(c.z)) * scale;
        let out = match self.operator {
            Operator::Linear => c,
            Operator::Filmic => Vec3::new(aces(c.x), aces(c.y), aces(c.z)),
            Operator::Logarithmic { white } => along_luminance(c, |l| (1.0 + l).ln() / (1.0 + white.max(1e-6)).ln()),
            Operator::Reinhard { white } => {
                along_luminance(c, |l| l * (1.0 + l / (white * white).max(1e-12)) / (1.0 + l))
            }
        };
        out.clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// Maps a whole film to 8-bit sRGB, row by row (RGB interleaved).
    pub fn to_srgb8(&self, pixels: &[Vec3]) -> Vec<u8> {
        let s = self.scale(pixels);
        pixels
            .iter()
            .flat_map(|p| {
                let d = self.map(*p, s);
                [d.x, d.y, d.z].map(|v| (crate::film::linear_to_srgb(v) * 255.0 + 0.5) as u8)
            })
            .collect()
    }
}

fn fix(x: f32) -> f32 {
    if x.is_nan() || x < 0.0 { 0.0 } else { x.min(f32::MAX) }
}

fn along_luminance(c: Vec3, f: impl Fn(f32) -> f32) -> Vec3 {
    let l = luminance(c);
    if l <= 0.0 { Vec3::ZERO } else { c * (f(l) / l) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ops() -> [Operator; 4] {
        [Operator::Linear, Operator::Logarithmic { white: 100.0 }, Operator::Reinhard { white: 20.0 }, Operator::Filmic]
    }

    #[test]
    fn operators_are_monotonic_bounded_and_keep_black() {
        for op in ops() {
            let t = ToneMap { operator: op, ..ToneMap::default() };
            assert_eq!(t.map(Vec3::ZERO, 1.0), Vec3::ZERO);
            let mut last = -1.0;
            for k in 0..200 {
                let l = (k as f32 * 0.1).exp2() * 1e-3;
                let y = luminance(t.map(Vec3::splat(l), 1.0));
                assert!(y >= last - 1e-6 && y <= 1.0, "{op:?} at {l}: {y}");
                last = y;
            }
        }
    }

    #[test]
    fn nan_and_infinity_never_reach_the_display() {
        for op in ops() {
            let t = ToneMap { operator: op, auto_exposure: true, exposure_ev: 1.0 };
            let film = [Vec3::new(f32::NAN, 1.0, 0.5), Vec3::splat(f32::INFINITY), Vec3::new(-3.0, 0.2, 0.1)];
            for &p in &film {
                let d = t.map(p, t.scale(&film));
                assert!(d.is_finite() && d.min_element() >= 0.0 && d.max_element() <= 1.0, "{op:?}: {p} -> {d}");
            }
            assert!(t.to_srgb8(&film).len() == 9);
        }
    }

    #[test]
    fn auto_exposure_maps_the_log_average_to_middle_grey() {
        let film: Vec<Vec3> = (0..1000).map(|i| Vec3::splat(0.5 + (i % 10) as f32 * 3.0)).collect();
        let t = ToneMap { operator: Operator::Linear, exposure_ev: 0.0, auto_exposure: true };
        let s = t.scale(&film);
        assert!((log_average_luminance(&film) * s - 0.18).abs() < 1e-4);
        // One stop more exposure doubles the factor.
        let t2 = ToneMap { exposure_ev: 1.0, ..t };
        assert!((t2.scale(&film) / s - 2.0).abs() < 1e-5);
    }
}
