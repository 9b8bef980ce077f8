//! The pinhole camera: right-handed, +y up, looking down -z in its own frame; +x is to the right
//! of the image and row 0 is at the top, so images are not mirrored.

use glam::{Vec2, Vec3};

use crate::error::{Error, Result};

/// Where the camera is and what it looks at, in the scene file's own coordinates.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Centre of projection.
    pub eye: [f32; 3],
    /// A point on the optical axis.
    pub target: [f32; 3],
    /// Up direction; need not be orthogonal to the view direction.
    pub up: [f32; 3],
    /// Vertical field of view in degrees, in (0, 180).
    #[serde(rename = "fov_y")]
    pub fov_y_degrees: f32,
}

impl CameraSpec {
    /// A camera on the +z side of the box `[min, max]` that frames all of it.
    #[must_use]
    pub fn framing(min: Vec3, max: Vec3) -> Self {
        let fov_y_degrees = 40.0f32;
        let center = 0.5 * (min + max);
        let radius = 0.5 * (max - min).length();
        let distance = radius / (0.5 * fov_y_degrees.to_radians()).sin();
        Self {
            eye: (center + Vec3::Z * distance).to_array(),
            target: center.to_array(),
            up: Vec3::Y.to_array(),
            fov_y_degrees,
        }
    }

    /// Checks that the camera can form an image: finite values, eye away from the target, up
    /// not along the view direction, field of view in (0, 180) degrees.
    pub fn validate(&self) -> Result<()> {
        let values = self.eye.iter().chain(&self.target).chain(&self.up).chain(std::iter::once(&self.fov_y_degrees));
        if values.clone().any(|value| !value.is_finite()) {
            return Err(Error::Setting("camera values must be finite numbers".into()));
        }
        if !(self.fov_y_degrees > 0.0 && self.fov_y_degrees < 180.0) {
            return Err(Error::Setting(format!(
                "vertical field of view must be in (0, 180) degrees, got {}",
                self.fov_y_degrees
            )));
        }
        let view = Vec3::from(self.target) - Vec3::from(self.eye);
        if !(view.length() > 0.0) {
            return Err(Error::Setting("camera eye and target are the same point".into()));
        }
        let up = Vec3::from(self.up);
        if !(view.normalize().cross(up.normalize_or_zero()).length() > 1e-6) {
            return Err(Error::Setting("camera up vector is zero or parallel to the view direction".into()));
        }
        Ok(())
    }
}

/// A pinhole camera in scene space, ready to generate rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    eye: Vec3,
    /// Image-plane axes at unit distance, scaled by the half extents of the view.
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    width: u32,
    height: u32,
}

impl Camera {
    /// A camera at `eye` looking at `target` with the given vertical field of view and image size.
    #[must_use]
    pub fn new(eye: Vec3, target: Vec3, up: Vec3, fov_y_degrees: f32, width: u32, height: u32) -> Self {
        let forward = (target - eye).normalize();
        let right = forward.cross(up).normalize();
        let true_up = right.cross(forward);
        let half_height = (0.5 * fov_y_degrees.to_radians()).tan();
        let half_width = half_height * width as f32 / height as f32;
        Self { eye, right: right * half_width, up: true_up * half_height, forward, width, height }
    }

    /// Image width in pixels.
    #[must_use]
    pub const fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    #[must_use]
    pub const fn height(&self) -> u32 {
        self.height
    }

    /// The centre of projection.
    #[must_use]
    pub const fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The unit direction through image position (`x`, `y`) + `jitter`, jitter in [0, 1)^2
    /// (a box filter: uniform over the pixel).
    #[must_use]
    pub fn direction(&self, x: u32, y: u32, jitter: Vec2) -> Vec3 {
        let ndc_x = 2.0 * (x as f32 + jitter.x) / self.width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * (y as f32 + jitter.y) / self.height as f32;
        (self.forward + self.right * ndc_x + self.up * ndc_y).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_is_not_mirrored() {
        let camera = Camera::new(Vec3::Z * 5.0, Vec3::ZERO, Vec3::Y, 40.0, 200, 100);
        let top_left = camera.direction(0, 0, Vec2::ZERO);
        assert!(top_left.x < 0.0 && top_left.y > 0.0 && top_left.z < 0.0);
        let centre = camera.direction(100, 50, Vec2::ZERO);
        assert!((centre - -Vec3::Z).length() < 1e-6);
        let bottom = camera.direction(100, 100, Vec2::ZERO);
        assert!((bottom.y.atan2(-bottom.z).to_degrees() + 20.0).abs() < 1e-3, "half the fov below the axis");
    }

    #[test]
    fn bad_cameras_are_rejected_with_reasons() {
        let good =
            CameraSpec { eye: [0.0, 1.0, 3.4], target: [0.0, 1.0, 0.0], up: [0.0, 1.0, 0.0], fov_y_degrees: 40.0 };
        assert!(good.validate().is_ok());
        assert!(CameraSpec { fov_y_degrees: 180.0, ..good }.validate().is_err());
        assert!(CameraSpec { target: good.eye, ..good }.validate().is_err());
        assert!(CameraSpec { up: [0.0, 0.0, 1.0], ..good }.validate().is_err());
        assert!(CameraSpec { eye: [f32::NAN, 0.0, 0.0], ..good }.validate().is_err());
    }
}
