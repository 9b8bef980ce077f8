//! The isotropic GGX (Trowbridge-Reitz) microfacet rough mirror (Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces"), without a Fresnel term, optionally
//! summed with a diffuse lobe.
//!
//! f(wo, wi) = Kd / pi + Ks D(h) G1(wo) G1(wi) / (4 cos theta_o cos theta_i), h = (wo + wi) / |wo + wi|,
//! with D the GGX distribution (Walter et al. 2007, eq. 33) and Smith's separable
//! shadowing-masking G1(wo) G1(wi) (eq. 23, G1 from eq. 34; Mitsuba 3's `roughconductor` does the
//! same). Both are written without tangents so that they stay finite at the pole and at grazing
//! angles: with s_v = sqrt(cos^2 theta_v + alpha^2 sin^2 theta_v),
//!
//! D(m) = alpha^2 / (pi (sin^2 theta_m + alpha^2 cos^2 theta_m)^2),   G1(v) / cos theta_v = 2 / (cos theta_v + s_v),
//!
//! so the specular term is Ks D(h) / ((cos theta_o + s_o) (cos theta_i + s_i)).
//!
//! Two samplers of the microfacet normal m, each followed by reflection of wo about m (a draw
//! that lands under the surface is a zero sample):
//! - [`GgxSampling::Ndf`]: m with density D(m) cos theta_m (Walter et al. 2007, eqs. 35-36), so
//!   p(wi) = D(h) cos theta_h / (4 |wo . h|) (eq. 14 for the Jacobian of reflection);
//! - [`GgxSampling::Vndf`]: the normals visible from wo, density G1(wo) max(0, wo . m) D(m) / cos theta_o
//!   (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4)), so
//!   p(wi) = G1(wo) D(h) / (4 cos theta_o) = D(h) / (2 (cos theta_o + s_o)).
//!
//! Written here rather than taken from a crate: no maintained Rust crate offers a microfacet BRDF
//! that answers pathlab's eval / pdf / sample contract.

use std::f32::consts::{FRAC_1_PI, PI};

use glam::{Vec2, Vec3};

use super::BsdfSample;
use crate::frame::Frame;
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::{luminance, Rgb};

/// The smallest roughness alpha: below it D's peak 1 / (pi alpha^2) and the angular width of
/// the lobe approach what f32 directions resolve (about 1e-7 rad).
pub const MIN_ALPHA: f32 = 1e-4;

/// How the GGX lobe is importance sampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum GgxSampling {
    /// The normal distribution D(m) cos theta_m (Walter et al. 2007).
    Ndf,
    /// The distribution of normals visible from wo (Heitz 2018); lower variance at grazing views.
    #[default]
    Vndf,
}

impl GgxSampling {
    /// Every sampler, in menu order.
    pub const ALL: [Self; 2] = [Self::Ndf, Self::Vndf];

    /// The command-line name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ndf => "ndf",
            Self::Vndf => "vndf",
        }
    }
}

/// Diffuse plus GGX rough-mirror reflection, and the sampler that draws its lobe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    /// Diffuse reflectance (MTL `Kd`).
    pub diffuse: Rgb,
    /// Reflectance of the microfacets (MTL `Ks`); Kd + Ks is at most 1 in each channel.
    pub specular: Rgb,
    /// Roughness alpha = r^2 for MTL `Pr r`, in [`MIN_ALPHA`, 1].
    pub alpha: f32,
    /// Probability of sampling the GGX lobe rather than the diffuse one.
    pub glossy_probability: f32,
    /// Which distribution the lobe's normals are drawn from.
    pub sampling: GgxSampling,
}

/// Cosine and s = sqrt(cos^2 + alpha^2 sin^2) of a local direction: G1(v) / cos theta_v = 2 / (cos + s).
#[inline]
fn masking_terms(local: Vec3, alpha_squared: f32) -> f32 {
    let cos_theta = local.z;
    let sin_squared = (local.x * local.x + local.y * local.y).max(0.0);
    cos_theta + (cos_theta * cos_theta + alpha_squared * sin_squared).sqrt()
}

impl Ggx {
    /// A GGX material with roughness `alpha` (clamped into [`MIN_ALPHA`, 1]) whose lobe choice
    /// follows the luminance of the two albedos.
    #[must_use]
    pub fn new(diffuse: Rgb, specular: Rgb, alpha: f32, sampling: GgxSampling) -> Self {
        let diffuse_weight = luminance(diffuse);
        let glossy_weight = luminance(specular);
        let total = diffuse_weight + glossy_weight;
        let glossy_probability = if total > 0.0 { glossy_weight / total } else { 0.0 };
        Self { diffuse, specular, alpha: alpha.clamp(MIN_ALPHA, 1.0), glossy_probability, sampling }
    }

    /// The GGX normal distribution D(m) of a local unit normal (Walter et al. 2007, eq. 33).
    #[must_use]
    pub fn distribution(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let alpha_squared = self.alpha * self.alpha;
        let denominator = (m.x * m.x + m.y * m.y) + alpha_squared * m.z * m.z;
        alpha_squared * FRAC_1_PI / (denominator * denominator)
    }

    /// Smith's masking G1(v) of a local unit direction (Walter et al. 2007, eq. 34).
    #[must_use]
    pub fn masking(&self, v: Vec3) -> f32 {
        if v.z <= 0.0 {
            return 0.0;
        }
        2.0 * v.z / masking_terms(v, self.alpha * self.alpha)
    }

    /// The specular lobe alone, in the local frame of the normal: f without Kd, and the density
    /// of the chosen sampler; both 0 unless wo and wi lie above the surface.
    fn lobe(&self, wo: Vec3, wi: Vec3) -> (f32, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (0.0, 0.0);
        }
        let sum = wo + wi;
        let length_squared = sum.length_squared();
        // Both above the surface: the sum has z > 0 unless rounding made it vanish.
        if !(length_squared > 0.0) || !length_squared.is_finite() {
            return (0.0, 0.0);
        }
        let half = sum / length_squared.sqrt();
        let density = self.distribution(half);
        let alpha_squared = self.alpha * self.alpha;
        let terms_o = masking_terms(wo, alpha_squared);
        let terms_i = masking_terms(wi, alpha_squared);
        let value = density / (terms_o * terms_i);
        let pdf = match self.sampling {
            // For unit wo and wi, wo . h = (1 + wo . wi) / |wo + wi| = |wo + wi| / 2 exactly; the
            // dot product itself rounds to zero or below when wi is nearly -wo.
            GgxSampling::Ndf => density * half.z / (2.0 * length_squared.sqrt()),
            GgxSampling::Vndf => density / (2.0 * terms_o),
        };
        (value, pdf)
    }

    /// f(wo, wi) without the cosine.
    #[must_use]
    pub fn eval(&self, wo: Vec3, wi: Vec3, normal: Vec3) -> Rgb {
        let frame = Frame::from_normal(normal);
        let (wo, wi) = (frame.local_from_world(wo), frame.local_from_world(wi));
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let (specular, _) = self.lobe(wo, wi);
        self.diffuse * FRAC_1_PI + self.specular * specular
    }

    /// Density of [`Ggx::sample`] in solid angle: the lobe mixture.
    #[must_use]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, normal: Vec3) -> f32 {
        let frame = Frame::from_normal(normal);
        let (wo, wi) = (frame.local_from_world(wo), frame.local_from_world(wi));
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let glossy = if self.glossy_probability > 0.0 { self.glossy_probability * self.lobe(wo, wi).1 } else { 0.0 };
        glossy + (1.0 - self.glossy_probability) * cosine_hemisphere_pdf(wi.z)
    }

    /// Draws a microfacet normal for the local `wo` (z > 0) with the chosen sampler.
    #[must_use]
    pub fn sample_normal(&self, wo: Vec3, u: Vec2) -> Vec3 {
        match self.sampling {
            GgxSampling::Ndf => {
                // tan^2 theta_m = alpha^2 u / (1 - u) (Walter et al. 2007, eq. 35), written as
                // cos^2 and sin^2 so that u -> 1 gives the horizon, not inf / inf.
                let alpha_squared = self.alpha * self.alpha;
                let rest = 1.0 - u.x;
                let denominator = rest + alpha_squared * u.x;
                let cos_squared = rest / denominator;
                let sin_theta = (alpha_squared * u.x / denominator).max(0.0).sqrt();
                let (sin_phi, cos_phi) = (2.0 * PI * u.y).sin_cos();
                Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_squared.max(0.0).sqrt())
            }
            GgxSampling::Vndf => {
                // Heitz 2018, listing 1: stretch wo to the hemisphere configuration, sample the
                // projected area of the visible half of the unit hemisphere, unstretch.
                let stretched = Vec3::new(self.alpha * wo.x, self.alpha * wo.y, wo.z).normalize();
                let length_squared = stretched.x * stretched.x + stretched.y * stretched.y;
                let tangent = if length_squared > 0.0 {
                    Vec3::new(-stretched.y, stretched.x, 0.0) / length_squared.sqrt()
                } else {
                    Vec3::X
                };
                let bitangent = stretched.cross(tangent);
                let radius = u.x.sqrt();
                let (sin_phi, cos_phi) = (2.0 * PI * u.y).sin_cos();
                let t1 = radius * cos_phi;
                let blend = 0.5 * (1.0 + stretched.z);
                let t2 = (1.0 - blend) * (1.0 - t1 * t1).max(0.0).sqrt() + blend * radius * sin_phi;
                let normal_stretched =
                    t1 * tangent + t2 * bitangent + (1.0 - t1 * t1 - t2 * t2).max(0.0).sqrt() * stretched;
                Vec3::new(self.alpha * normal_stretched.x, self.alpha * normal_stretched.y, normal_stretched.z.max(0.0))
                    .normalize()
            }
        }
    }

    /// Picks a lobe with `lobe_choice`, draws `wi` from it with `u`; `None` when the reflection
    /// about a sampled normal falls below the surface (a zero sample, never a NaN).
    #[must_use]
    pub fn sample(&self, wo: Vec3, normal: Vec3, lobe_choice: f32, u: Vec2) -> Option<BsdfSample> {
        let frame = Frame::from_normal(normal);
        let wo_local = frame.local_from_world(wo);
        if wo_local.z <= 0.0 {
            return None;
        }
        let wi_local = if lobe_choice < self.glossy_probability {
            let m = self.sample_normal(wo_local, u);
            if !m.is_finite() || m == Vec3::ZERO {
                return None;
            }
            2.0 * wo_local.dot(m) * m - wo_local
        } else {
            sample_cosine_hemisphere(u)
        };
        if !(wi_local.z > 0.0) {
            return None;
        }
        let wi = frame.world_from_local(wi_local).normalize();
        let pdf = self.pdf(wo, wi, normal);
        if !(pdf > 0.0) || !pdf.is_finite() {
            return None;
        }
        let weight = self.eval(wo, wi, normal) * (wi.dot(normal).max(0.0) / pdf);
        Some(BsdfSample { wi, weight, pdf, delta: false })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The local unit direction at polar angle `theta` and azimuth `phi`.
    fn direction(theta: f32, phi: f32) -> Vec3 {
        Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
    }

    /// Walter et al. 2007, eq. 33, in its tangent form.
    fn walter_distribution(alpha: f64, theta: f64) -> f64 {
        let alpha2 = alpha * alpha;
        alpha2 / (std::f64::consts::PI * theta.cos().powi(4) * (alpha2 + theta.tan().powi(2)).powi(2))
    }

    /// Walter et al. 2007, eq. 34, in its tangent form.
    fn walter_masking(alpha: f64, theta: f64) -> f64 {
        2.0 / (1.0 + (1.0 + alpha * alpha * theta.tan().powi(2)).sqrt())
    }

    fn assert_close(what: &str, value: f32, expected: f64) {
        assert!((f64::from(value) / expected - 1.0).abs() < 2e-4, "{what}: {value} against {expected}");
    }

    #[test]
    fn distribution_and_masking_match_walters_tangent_forms() {
        for alpha in [0.05f32, 0.3, 1.0] {
            let ggx = Ggx::new(Rgb::ZERO, Rgb::ONE, alpha, GgxSampling::Ndf);
            for theta in [0.0f32, 0.02, 0.3, 0.8, 1.3] {
                let m = direction(theta, 0.7 + theta);
                let (alpha64, theta64) = (f64::from(alpha), f64::from(theta));
                assert_close(
                    &format!("D at {alpha}, {theta}"),
                    ggx.distribution(m),
                    walter_distribution(alpha64, theta64),
                );
                assert_close(&format!("G1 at {alpha}, {theta}"), ggx.masking(m), walter_masking(alpha64, theta64));
            }
            assert_eq!(ggx.distribution(direction(1.8, 0.0)), 0.0);
            assert_eq!(ggx.masking(direction(1.8, 0.0)), 0.0);
            assert_eq!(ggx.masking(Vec3::X), 0.0);
        }
    }

    #[test]
    fn eval_and_pdf_are_the_microfacet_formulas() {
        // Kd = 0.25, Ks = 0.5: the GGX lobe is picked with probability 2/3 (luminance share).
        let (alpha, theta_o, theta_i) = (0.4f32, 0.5f32, 1.0f32);
        let (wo, wi) = (direction(theta_o, 0.3), direction(theta_i, 2.5));
        let half = (wo + wi).normalize();
        let theta_h = f64::from(half.z).acos();
        let alpha64 = f64::from(alpha);
        let density = walter_distribution(alpha64, theta_h);
        let (cos_o, cos_i) = (f64::from(theta_o).cos(), f64::from(theta_i).cos());
        let (masking_o, masking_i) =
            (walter_masking(alpha64, f64::from(theta_o)), walter_masking(alpha64, f64::from(theta_i)));
        let specular = density * masking_o * masking_i / (4.0 * cos_o * cos_i);
        let ndf_pdf = density * theta_h.cos() / (4.0 * f64::from(wo.dot(half)));
        let vndf_pdf = masking_o * density / (4.0 * cos_o);
        let diffuse_pdf = cos_i / std::f64::consts::PI;
        for (sampling, lobe_pdf) in [(GgxSampling::Ndf, ndf_pdf), (GgxSampling::Vndf, vndf_pdf)] {
            let ggx = Ggx::new(Rgb::splat(0.25), Rgb::splat(0.5), alpha, sampling);
            assert!((ggx.glossy_probability - 2.0 / 3.0).abs() < 1e-6);
            let value = ggx.eval(wo, wi, Vec3::Z);
            assert_close("f", value.x, 0.25 / std::f64::consts::PI + 0.5 * specular);
            assert_close(&format!("{sampling:?} pdf"), ggx.pdf(wo, wi, Vec3::Z), (2.0 * lobe_pdf + diffuse_pdf) / 3.0);
            let glossy_only = Ggx::new(Rgb::ZERO, Rgb::ONE, alpha, sampling);
            assert_close(&format!("{sampling:?} lobe pdf"), glossy_only.pdf(wo, wi, Vec3::Z), lobe_pdf);
            let diffuse_only = Ggx::new(Rgb::ONE, Rgb::ZERO, alpha, sampling);
            assert_close("diffuse pdf", diffuse_only.pdf(wo, wi, Vec3::Z), diffuse_pdf);
            let below = direction(1.8, 2.5);
            assert_eq!((ggx.eval(wo, below, Vec3::Z), ggx.pdf(wo, below, Vec3::Z)), (Rgb::ZERO, 0.0));
            assert_eq!((ggx.eval(below, wi, Vec3::Z), ggx.pdf(below, wi, Vec3::Z)), (Rgb::ZERO, 0.0));
            assert!(ggx.sample(below, Vec3::Z, 0.1, Vec2::splat(0.5)).is_none());
        }
    }

    #[test]
    fn the_ndf_sampler_inverts_walters_cdf() {
        // tan^2 theta_m = alpha^2 u / (1 - u) and phi = 2 pi v (Walter et al. 2007, eqs. 35-36).
        let alpha = 0.3f32;
        let ggx = Ggx::new(Rgb::ZERO, Rgb::ONE, alpha, GgxSampling::Ndf);
        for (u, v) in [(0.1f32, 0.05f32), (0.5, 0.3), (0.9, 0.6), (0.99, 0.85)] {
            let m = ggx.sample_normal(direction(0.4, 0.0), Vec2::new(u, v));
            assert!((m.length() - 1.0).abs() < 1e-6);
            let tan_squared = f64::from(m.x * m.x + m.y * m.y) / f64::from(m.z * m.z);
            let expected = f64::from(alpha * alpha * u / (1.0 - u));
            assert!((tan_squared / expected - 1.0).abs() < 1e-4, "{tan_squared} against {expected}");
            let phi = f64::from(m.y).atan2(f64::from(m.x)).rem_euclid(std::f64::consts::TAU);
            assert!((phi - std::f64::consts::TAU * f64::from(v)).abs() < 1e-5, "{phi}");
        }
    }

    #[test]
    fn one_over_the_pdf_of_samples_averages_to_the_hemisphere() {
        // E[1 / p(wi)] over the samples that land above the surface is the solid angle where p
        // is positive, the whole hemisphere: a midpoint grid of the square as the quadrature
        // (its error here is below 3e-4).
        for sampling in GgxSampling::ALL {
            for (alpha, theta_o) in [(1.0f32, 0.0f32), (1.0, 0.7), (0.6, 0.3)] {
                let ggx = Ggx::new(Rgb::ZERO, Rgb::ONE, alpha, sampling);
                let wo = direction(theta_o, 0.4);
                let mut total = 0.0;
                let cells = 128;
                for i in 0..cells {
                    for j in 0..cells {
                        let u = Vec2::new((i as f32 + 0.5) / cells as f32, (j as f32 + 0.5) / cells as f32);
                        if let Some(sample) = ggx.sample(wo, Vec3::Z, 0.0, u) {
                            total += 1.0 / f64::from(sample.pdf);
                            let expected = ggx.eval(wo, sample.wi, Vec3::Z) * (sample.wi.z / sample.pdf);
                            assert!((sample.weight - expected).length() < 1e-4 * expected.length());
                        }
                    }
                }
                let estimate = total / f64::from(cells * cells);
                let hemisphere = std::f64::consts::TAU;
                assert!(
                    (estimate / hemisphere - 1.0).abs() < 2e-3,
                    "{sampling:?}, alpha {alpha}, theta_o {theta_o}: {estimate} against {hemisphere}"
                );
            }
        }
    }

    #[test]
    fn nearly_opposite_grazing_directions_give_no_nan() {
        // wo + wi = (0, 0, 2e-23), whose squared length underflows f32 to zero: the half vector
        // cannot be normalised, and f and the pdf must still be finite.
        let (wo, wi) = (Vec3::new(1.0, 0.0, 1e-23), Vec3::new(-1.0, 0.0, 1e-23));
        for sampling in GgxSampling::ALL {
            let ggx = Ggx::new(Rgb::splat(0.5), Rgb::splat(0.5), 0.3, sampling);
            let value = ggx.eval(wo, wi, Vec3::Z);
            assert!(value.is_finite() && value.min_element() >= 0.5 * FRAC_1_PI, "{sampling:?}: {value}");
            assert!(ggx.pdf(wo, wi, Vec3::Z).is_finite(), "{sampling:?}");
        }
    }

    #[test]
    fn visible_normals_have_the_moments_of_heitzs_density() {
        // Heitz 2018, eq. 1: D_wo(m) = G1(wo) max(0, wo . m) D(m) / cos theta_o. Its moments by
        // a midpoint rule in (theta, phi) against the mean over a grid of the sampler's square
        // (they agree within 3e-5; a wrong warp is off by 0.1).
        let moments = |m: glam::DVec3| [m.x, m.z, m.x * m.x, m.y * m.y, m.z * m.z];
        for (alpha, theta_o) in [(0.3f32, 1.2f32), (1.0, 1.4), (0.6, 0.7)] {
            let ggx = Ggx::new(Rgb::ZERO, Rgb::ONE, alpha, GgxSampling::Vndf);
            let wo = direction(theta_o, 0.0);
            let cells = 128;
            let mut sampled = [0.0; 5];
            for i in 0..cells {
                for j in 0..cells {
                    let u = Vec2::new((i as f32 + 0.5) / cells as f32, (j as f32 + 0.5) / cells as f32);
                    let m = ggx.sample_normal(wo, u).as_dvec3();
                    for (sum, value) in sampled.iter_mut().zip(moments(m)) {
                        *sum += value / f64::from(cells * cells);
                    }
                }
            }
            let (alpha64, theta64) = (f64::from(alpha), f64::from(theta_o));
            let wo64 = wo.as_dvec3();
            let scale = walter_masking(alpha64, theta64) / theta64.cos();
            let (theta_steps, phi_steps) = (400, 800);
            let (d_theta, d_phi) =
                (std::f64::consts::FRAC_PI_2 / f64::from(theta_steps), std::f64::consts::TAU / f64::from(phi_steps));
            let (mut mass, mut exact) = (0.0, [0.0; 5]);
            for a in 0..theta_steps {
                let theta = (f64::from(a) + 0.5) * d_theta;
                let density = walter_distribution(alpha64, theta);
                for b in 0..phi_steps {
                    let phi = (f64::from(b) + 0.5) * d_phi;
                    let m = glam::DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                    let weight = scale * wo64.dot(m).max(0.0) * density * theta.sin() * d_theta * d_phi;
                    mass += weight;
                    for (sum, value) in exact.iter_mut().zip(moments(m)) {
                        *sum += weight * value;
                    }
                }
            }
            assert!((mass - 1.0).abs() < 1e-3, "alpha {alpha}, theta_o {theta_o}: D_wo integrates to {mass}");
            for (index, (sampled, exact)) in sampled.iter().zip(exact).enumerate() {
                assert!(
                    (sampled - exact).abs() < 5e-4,
                    "alpha {alpha}, theta_o {theta_o}, moment {index}: {sampled} against {exact}"
                );
            }
        }
    }
}
