//! Environment lighting: an HDR lat-long map ([`EnvMap`]) and its progressive directional
//! light samples ([`samples::LightSamples`], paper section 4.1).

pub mod samples;

use glam::{DVec3, Vec3};

/// A lat-long (equirectangular) radiance map, y up: row 0 is the zenith, column 0 looks
/// along -z, and azimuth grows towards +x. `rotation` turns the map about the up axis.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "crate::codec::EnvMapData")]
pub struct EnvMap {
    pub width: u32,
    pub height: u32,
    /// Linear RGB radiance, row by row from the top.
    pub texels: Vec<Vec3>,
    /// Radians about +y.
    pub rotation: f64,
    pub intensity: f32,
}

/// Rec. 709 luminance.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

impl EnvMap {
    /// A map from texels; `None` if the size does not match or a value is not finite.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Option<Self> {
        (width > 0
            && height > 0
            && texels.len() == width as usize * height as usize
            && texels.iter().all(|t| t.is_finite()))
        .then_some(Self { width, height, texels, rotation: 0.0, intensity: 1.0 })
    }

    /// The direction through the centre of map position `(s, t)` in `[0, 1]^2`.
    pub fn direction(&self, s: f64, t: f64) -> DVec3 {
        let phi = s * std::f64::consts::TAU + self.rotation;
        let theta = t * std::f64::consts::PI;
        DVec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
    }

    /// The map position `(s, t)` in `[0, 1)^2` of direction `d` (need not be unit).
    pub fn position(&self, d: DVec3) -> (f64, f64) {
        let d = d.normalize_or(DVec3::Y);
        let phi = d.x.atan2(-d.z) - self.rotation;
        let s = (phi / std::f64::consts::TAU).rem_euclid(1.0);
        let t = d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        (s, t.min(1.0 - 1e-12))
    }

    /// Radiance arriving from direction `d` (nearest texel: the samples and the map agree).
    pub fn radiance(&self, d: DVec3) -> Vec3 {
        let (s, t) = self.position(d);
        let x = ((s * self.width as f64) as u32).min(self.width - 1);
        let y = ((t * self.height as f64) as u32).min(self.height - 1);
        self.texels[(y * self.width + x) as usize] * self.intensity
    }

    /// Radiance from direction `d`, bilinearly filtered between texel centres (wrapping in
    /// azimuth): what a camera sees of the map, without the texel blocks.
    pub fn radiance_filtered(&self, d: DVec3) -> Vec3 {
        let (s, t) = self.position(d);
        let (w, h) = (self.width as f64, self.height as f64);
        let (x, y) = (s * w - 0.5, (t * h - 0.5).clamp(0.0, h - 1.0));
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let texel = |xi: f64, yi: f64| {
            let xi = (xi.rem_euclid(w)) as u32;
            let yi = (yi.min(h - 1.0)) as u32;
            self.texels[(yi * self.width + xi) as usize]
        };
        let top = texel(x0, y0).lerp(texel(x0 + 1.0, y0), fx);
        let bottom = texel(x0, y0 + 1.0).lerp(texel(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy) * self.intensity
    }

    /// Solid angle of a texel in row `y`.
    pub fn texel_solid_angle(&self, y: u32) -> f64 {
        let (h, w) = (self.height as f64, self.width as f64);
        let (t0, t1) = (y as f64 / h * std::f64::consts::PI, (y + 1) as f64 / h * std::f64::consts::PI);
        std::f64::consts::TAU / w * (t0.cos() - t1.cos())
    }

    /// `integral of L over the sphere`, texel by texel (exact for the piecewise-constant map).
    pub fn integral(&self) -> DVec3 {
        let mut sum = DVec3::ZERO;
        for y in 0..self.height {
            let row = &self.texels[(y * self.width) as usize..((y + 1) * self.width) as usize];
            let r: DVec3 = row.iter().map(|t| t.as_dvec3()).sum();
            sum += r * self.texel_solid_angle(y);
        }
        sum * self.intensity as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_positions_invert_each_other() {
        let mut m = EnvMap::new(8, 4, vec![Vec3::ONE; 32]).expect("map");
        for rot in [0.0, 1.3] {
            m.rotation = rot;
            for &(s, t) in &[(0.1, 0.2), (0.6, 0.5), (0.95, 0.9)] {
                let (s2, t2) = m.position(m.direction(s, t));
                assert!((s - s2).abs() < 1e-12 && (t - t2).abs() < 1e-12, "{s},{t} -> {s2},{t2}");
            }
        }
        assert!((m.direction(0.3, 0.0) - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn filtered_lookup_matches_texel_centres_and_interpolates_between() {
        let t: Vec<Vec3> = (0..32).map(|i| Vec3::splat(i as f32)).collect();
        let m = EnvMap::new(8, 4, t).expect("map");
        // At a texel centre the filtered and the nearest lookups agree.
        let c = m.direction(2.5 / 8.0, 1.5 / 4.0);
        assert!((m.radiance_filtered(c) - m.radiance(c)).length() < 1e-4);
        // Half-way between texels 2 and 3 of row 1: their mean.
        let mid = m.direction(3.0 / 8.0, 1.5 / 4.0);
        assert!((m.radiance_filtered(mid).x - 10.5).abs() < 1e-3);
        // Across the azimuth seam: between texel 7 and texel 0 of the same row.
        let seam = m.direction(0.0, 1.5 / 4.0);
        assert!((m.radiance_filtered(seam).x - 11.5).abs() < 1e-3);
    }

    #[test]
    fn a_constant_map_integrates_to_4_pi() {
        let m = EnvMap::new(64, 32, vec![Vec3::splat(2.0); 64 * 32]).expect("map");
        assert!((m.integral() - DVec3::splat(8.0 * std::f64::consts::PI)).length() < 1e-9);
    }
}
