//! A pinhole camera.

use glam::DVec3;

use crate::math::{Aabb, Ray};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_y: f64,
}

impl Camera {
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, fov_y: f64) -> Self {
        Self { eye, target, up, fov_y }
    }

    /// A camera looking at the box from the direction `from` (need not be unit) so that the
    /// whole box is in view.
    pub fn framing(b: &Aabb, from: DVec3, up: DVec3, fov_y: f64) -> Self {
        Self::framing_in(b, from, up, fov_y, 1.0)
    }

    /// This camera for an image `aspect` (width / height) wide: narrower than 4:3, the vertical
    /// field of view grows so that the horizontal one stays what it is at 4:3 (a scene's
    /// camera frames its subject for a landscape image; a portrait viewport would crop it).
    pub fn widened_for(self, aspect: f64) -> Camera {
        const LANDSCAPE: f64 = 4.0 / 3.0;
        if !(aspect > 0.0 && aspect < LANDSCAPE) {
            return self;
        }
        let half = (0.5 * self.fov_y.to_radians()).tan() * LANDSCAPE / aspect;
        Camera { fov_y: (2.0 * half.atan()).to_degrees().min(170.0), ..self }
    }

    /// [`Camera::framing`] for an image `aspect` (width / height) wide: a portrait image fits
    /// the box in its narrower horizontal angle.
    pub fn framing_in(b: &Aabb, from: DVec3, up: DVec3, fov_y: f64, aspect: f64) -> Self {
        let c = b.center();
        let r = (b.diagonal() * 0.5).max(1e-9);
        let half_v = 0.5 * fov_y.to_radians();
        let half_h = (half_v.tan() * aspect.clamp(1e-3, 1e3)).atan();
        let dist = r / half_v.min(half_h).sin() * 1.02;
        Self { eye: c + from.normalize() * dist, target: c, up, fov_y }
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
}

impl CameraFrame {
    /// The primary ray through image position `(x, y)` (pixels, y down, from the top left).
    #[inline]
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        Ray::new(self.eye, (self.corner + self.dx * x + self.dy * y).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_narrow_image_keeps_the_landscape_horizontal_angle() {
        let c = Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 40.0);
        assert_eq!(c.widened_for(16.0 / 9.0), c);
        assert_eq!(c.widened_for(4.0 / 3.0), c);
        let tall = c.widened_for(0.5);
        let horizontal = |cam: &Camera, aspect: f64| (0.5 * cam.fov_y.to_radians()).tan() * aspect;
        assert!((horizontal(&tall, 0.5) - horizontal(&c, 4.0 / 3.0)).abs() < 1e-12);
        assert!(tall.fov_y > c.fov_y && tall.eye == c.eye);
    }
}
