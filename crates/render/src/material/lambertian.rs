//! Ideal diffuse reflection, importance sampled by the cosine.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::BsdfSample;
use crate::frame::Frame;
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::Rgb;

/// f = albedo / pi on the hemisphere of the normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambertian {
    /// Diffuse reflectance (MTL `Kd`), each channel in [0, 1].
    pub albedo: Rgb,
}

impl Lambertian {
    /// f(wo, wi) without the cosine.
    #[must_use]
    pub fn eval(&self, wo: Vec3, wi: Vec3, normal: Vec3) -> Rgb {
        if wo.dot(normal) > 0.0 && wi.dot(normal) > 0.0 {
            self.albedo * FRAC_1_PI
        } else {
            Rgb::ZERO
        }
    }

    /// Density of [`Lambertian::sample`]: cos theta_i / pi.
    #[must_use]
    pub fn pdf(&self, _wo: Vec3, wi: Vec3, normal: Vec3) -> f32 {
        cosine_hemisphere_pdf(wi.dot(normal))
    }

    /// Cosine-weighted direction; the weight f cos / pdf is the albedo itself.
    #[must_use]
    pub fn sample(&self, normal: Vec3, u: Vec2) -> Option<BsdfSample> {
        let local = sample_cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(local.z);
        (pdf > 0.0).then(|| BsdfSample {
            wi: Frame::from_normal(normal).world_from_local(local),
            weight: self.albedo,
            pdf,
            delta: false,
        })
    }
}
