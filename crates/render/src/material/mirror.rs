//! Ideal specular reflection: a Dirac delta around the mirror direction.

use glam::Vec3;

use super::{reflect, BsdfSample};
use crate::Rgb;

/// Reflects all light into the mirror direction, scaled by `reflectance` (MTL `illum 3` or `5`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Specular reflectance (MTL `Ks`), each channel in [0, 1].
    pub reflectance: Rgb,
}

impl Mirror {
    /// The only direction a mirror reflects from; f cos / pdf is the reflectance.
    #[must_use]
    pub fn sample(&self, wo: Vec3, normal: Vec3) -> BsdfSample {
        BsdfSample { wi: reflect(wo, normal), weight: self.reflectance, pdf: 1.0, delta: true }
    }
}
