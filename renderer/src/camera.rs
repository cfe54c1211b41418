//! A pinhole camera, or a parallel (orthographic) one showing what the pinhole shows at its
//! target's distance.

use glam::DVec3;

use crate::math::{Aabb, Ray};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_y: f64,
    /// Parallel rays along the view; the image is as tall as the pinhole's at the target
    /// (`2 |target - eye| tan(fov_y / 2)`), so switching keeps the target's framing.
    #[serde(default)]
    pub orthographic: bool,
}

impl Camera {
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, fov_y: f64) -> Self {
        Self { eye, target, up, fov_y, orthographic: false }
    }

    /// A camera looking at the box from the direction `from` (need not be unit) so that the
    /// whole box is in view.
    pub fn framing(b: &Aabb, from: DVec3, up: DVec3, fov_y: f64) -> Self {
        Self::framing_in(b, from, up, fov_y, 1.0)
    }

    /// [`Camera::framing`] for an image `aspect` (width / height) wide: a portrait image fits
    /// the box in its narrower horizontal angle.
    pub fn framing_in(b: &Aabb, from: DVec3, up: DVec3, fov_y: f64, aspect: f64) -> Self {
        let c = b.center();
        let r = (b.diagonal() * 0.5).max(1e-9);
        let half_v = 0.5 * fov_y.to_radians();
        let half_h = (half_v.tan() * aspect.clamp(1e-3, 1e3)).atan();
        let dist = r / half_v.min(half_h).sin() * 1.02;
        Self { eye: c + from.normalize() * dist, target: c, up, fov_y, orthographic: false }
    }

    /// Precomputes the frame for an image of `width x height` pixels.
    pub fn frame(&self, width: u32, height: u32) -> CameraFrame {
        let w = (self.eye - self.target).normalize();
        let u = self.up.cross(w).normalize();
        let v = w.cross(u);
        let h = (0.5 * self.fov_y.to_radians()).tan();
        let aspect = width as f64 / height.max(1) as f64;
        CameraFrame {
            eye: self.eye,
            dx: u * (2.0 * h * aspect / width as f64),
            dy: -v * (2.0 * h / height as f64),
            corner: -w - u * (h * aspect) + v * h,
            parallel: self.orthographic.then(|| (w, (self.target - self.eye).length())),
        }
    }
}

/// A camera ready to make rays through pixel positions.
#[derive(Clone, Copy, Debug)]
pub struct CameraFrame {
    eye: DVec3,
    dx: DVec3,
    dy: DVec3,
    corner: DVec3,
    /// Orthographic: the backward view direction and the target's distance (the image
    /// plane's scale).
    parallel: Option<(DVec3, f64)>,
}

impl CameraFrame {
    /// The primary ray through image position `(x, y)` (pixels, y down, from the top left).
    #[inline]
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let d = self.corner + self.dx * x + self.dy * y;
        match self.parallel {
            None => Ray::new(self.eye, d.normalize()),
            // From the eye's plane, the pinhole's image at the target's distance.
            Some((w, dist)) => Ray::new(self.eye + (d + w) * dist, -w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthographic_rays_are_parallel_and_frame_the_target_as_the_pinhole_does() {
        let persp = Camera::look_at(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y, 40.0);
        let ortho = Camera { orthographic: true, ..persp };
        let (fp, fo) = (persp.frame(64, 48), ortho.frame(64, 48));
        for (x, y) in [(0.0, 0.0), (64.0, 48.0), (10.5, 30.25), (32.0, 24.0)] {
            let (rp, ro) = (fp.ray(x, y), fo.ray(x, y));
            assert!((ro.dir - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-15, "parallel");
            assert!(ro.origin.z == 10.0, "from the eye's plane");
            // Both rays meet the target's plane z = 0 at the same point.
            let (tp, to) = (-rp.origin.z / rp.dir.z, -ro.origin.z / ro.dir.z);
            assert!((rp.at(tp) - ro.at(to)).length() < 1e-12, "{x} {y}");
        }
    }
}
