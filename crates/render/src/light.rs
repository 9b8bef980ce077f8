//! The scene's lights: every triangle whose material has emission, and the environment if there
//! is one, picked by area or by power.
//!
//! Sampling is luminaire sampling as in Zhao's CS295 lecture "Monte Carlo Path Tracing II" (UC
//! Irvine, 2017) and pbrt-v4 (section 12.2): pick an emitting triangle (with probability
//! A_e / A for `area`, proportional to emitted power for `power`), pick a point uniformly on it
//! (density 1 / A_e), and convert the area density to solid angle at the shading point with
//! d^2 / cos theta_light (Veach 1997, eq. 8.10). Emission is one-sided: a light seen from behind
//! contributes nothing.
//!
//! The environment is one more entry of the pick. By power, its weight is its power through the
//! scene's bounding sphere of radius r, pi r^2 times its luminance integrated over directions,
//! against pi A L for an area light (pbrt-v4's `Light::Phi`; the common pi is left out). By area,
//! where an infinitely far sky has no area to compare, the rule is: the sky is picked with
//! probability 1/2 when the scene also has area lights (which share the other half by area),
//! with probability 1 when it is the only light. Its sample is a direction, and the shadow ray
//! tests that nothing is hit along it ([`LightSample::is_distant`]).

use glam::{Vec2, Vec3};

use crate::distribution::Distribution1d;
use crate::environment::Environment;
use crate::offset::interpolate_with_error;
use crate::sampling::{sample_uniform_triangle, solid_angle_from_area_pdf};
use crate::strategy::LightPick;
use crate::{luminance, Rgb};

/// One emitting triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    /// The scene's index of the triangle.
    pub triangle: u32,
    /// Its vertices in scene space.
    pub vertices: [Vec3; 3],
    /// Unit counter-clockwise normal: the side that emits.
    pub normal: Vec3,
    /// Area in scene space.
    pub area: f32,
    /// Emitted radiance.
    pub radiance: Rgb,
}

/// A point drawn on a light as seen from a shading point (pbrt-v4's `LightLiSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// The point on the light.
    pub point: Vec3,
    /// Rounding-error bound of `point`, for offsetting the shadow ray's end.
    pub point_error: Vec3,
    /// The light's emitting normal there.
    pub normal: Vec3,
    /// Radiance arriving along `wi` if nothing is in between.
    pub radiance: Rgb,
    /// Unit direction from the shading point toward the light.
    pub wi: Vec3,
    /// Distance from the shading point to `point`; infinite for the environment
    /// ([`Self::is_distant`]).
    pub distance: f32,
    /// Density of `wi` in solid angle (pick probability included).
    pub pdf: f32,
}

impl LightSample {
    /// True for the environment: the light is infinitely far along `wi`, `point` only a point
    /// beyond the scene on the way there, and the shadow ray is tested to infinity. (Told by the
    /// distance rather than kept in a `bool`: a record of floats alone is copied in the pieces it
    /// was written in, which the CPU forwards, where the flag's byte, read back with its padding
    /// as one wider word, stalled the shading stage on every vertex: 14 to 18 % of the stage's
    /// own time in a sampling profile.)
    #[inline]
    #[must_use]
    pub fn is_distant(&self) -> bool {
        self.distance == f32::INFINITY
    }
}

/// All emitters of a scene, its environment, and the two distributions for picking one.
#[derive(Clone, Debug, Default)]
pub struct Lights {
    emitters: Vec<Emitter>,
    /// For each scene triangle, its index in `emitters`, or `u32::MAX`.
    emitter_of_triangle: Vec<u32>,
    environment: Option<Environment>,
    /// Radius of the scene's bounding sphere, the area over which the sky's power is counted.
    scene_radius: f32,
    /// Over the emitters, then the environment (if any) as the last entry.
    by_area: Option<Distribution1d>,
    /// See `by_area`.
    by_power: Option<Distribution1d>,
}

const NOT_AN_EMITTER: u32 = u32::MAX;

impl Lights {
    /// Collects the emitters among `triangle_count` scene triangles.
    #[must_use]
    pub fn new(emitters: Vec<Emitter>, triangle_count: usize) -> Self {
        let mut emitter_of_triangle = vec![NOT_AN_EMITTER; triangle_count];
        for (index, emitter) in emitters.iter().enumerate() {
            emitter_of_triangle[emitter.triangle as usize] = index as u32;
        }
        let mut lights =
            Self { emitters, emitter_of_triangle, environment: None, scene_radius: 0.0, by_area: None, by_power: None };
        lights.build_distributions();
        lights
    }

    /// These lights with `environment` as the sky (a black one is no light and is left out),
    /// for a scene whose bounding sphere has radius `scene_radius`.
    #[must_use]
    pub fn with_environment(mut self, environment: Option<Environment>, scene_radius: f32) -> Self {
        self.environment = environment.filter(|environment| !environment.is_black());
        self.scene_radius = scene_radius;
        self.build_distributions();
        self
    }

    fn build_distributions(&mut self) {
        let mut areas: Vec<f64> = self.emitters.iter().map(|emitter| f64::from(emitter.area)).collect();
        let mut powers: Vec<f64> = self
            .emitters
            .iter()
            .map(|emitter| f64::from(emitter.area) * f64::from(luminance(emitter.radiance)))
            .collect();
        if let Some(environment) = &self.environment {
            let total_area: f64 = areas.iter().sum();
            areas.push(if total_area > 0.0 { total_area } else { 1.0 });
            let radius = f64::from(self.scene_radius);
            powers.push(radius * radius * environment.luminance_integral());
        }
        self.by_area = Distribution1d::new(&areas);
        // A light whose luminance is zero (pure blue, say) still emits: fall back to area.
        self.by_power = Distribution1d::new(&powers).or_else(|| Distribution1d::new(&areas));
    }

    /// True when the scene has no light at all: no emitter and no environment.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.emitters.is_empty() && self.environment.is_none()
    }

    /// The environment light, if the scene has one that is not black.
    #[must_use]
    pub fn environment(&self) -> Option<&Environment> {
        self.environment.as_ref()
    }

    /// The emitters.
    #[must_use]
    pub fn emitters(&self) -> &[Emitter] {
        &self.emitters
    }

    /// Total emitting area.
    #[must_use]
    pub fn total_area(&self) -> f64 {
        self.emitters.iter().map(|emitter| f64::from(emitter.area)).sum()
    }

    /// The distribution that picks a light (the emitters, then the environment) under `pick`.
    pub(crate) fn distribution(&self, pick: LightPick) -> Option<&Distribution1d> {
        match pick {
            LightPick::Area => self.by_area.as_ref(),
            LightPick::Power => self.by_power.as_ref(),
        }
    }

    /// Draws a point on a light for shading point `reference`; `None` when there are no lights
    /// or the point faces away from `reference`.
    // Inlined into the reference integrator, which reads the sample as soon as it is made:
    // returned through memory, its fields were loaded back before their stores had left the
    // core. The sky's part, rarely taken, stays a call (`sample_environment`). The wavefront
    // draws the same samples in lanes (`light_samples.rs`).
    #[inline(always)]
    #[must_use]
    pub fn sample(&self, pick: LightPick, reference: Vec3, pick_u: f32, point_u: Vec2) -> Option<LightSample> {
        let (index, pick_probability) = self.distribution(pick)?.sample(pick_u);
        let Some(emitter) = self.emitters.get(index) else {
            return self.sample_environment(reference, pick_probability, point_u);
        };
        let (point, point_error) = interpolate_with_error(&emitter.vertices, sample_uniform_triangle(point_u));
        let to_light = point - reference;
        let distance_squared = to_light.length_squared();
        let distance = distance_squared.sqrt();
        if !(distance > 0.0) {
            return None;
        }
        let wi = to_light / distance;
        let cos_light = -wi.dot(emitter.normal);
        if cos_light <= 0.0 {
            return None;
        }
        let pdf = solid_angle_from_area_pdf(pick_probability / emitter.area, distance_squared, cos_light);
        (pdf > 0.0 && pdf.is_finite()).then_some(LightSample {
            point,
            point_error,
            normal: emitter.normal,
            radiance: emitter.radiance,
            wi,
            distance,
            pdf,
        })
    }

    /// [`Self::sample`] when it picked the environment, with probability `pick_probability`.
    #[inline(never)]
    pub(crate) fn sample_environment(
        &self,
        reference: Vec3,
        pick_probability: f32,
        point_u: Vec2,
    ) -> Option<LightSample> {
        let sky = self.environment.as_ref()?.sample(point_u)?;
        let pdf = pick_probability * sky.pdf;
        let distance = 2.0 * self.scene_radius.max(1.0) + reference.length();
        (pdf > 0.0 && pdf.is_finite()).then_some(LightSample {
            point: reference + sky.wi * distance,
            point_error: Vec3::ZERO,
            normal: -sky.wi,
            radiance: sky.radiance,
            wi: sky.wi,
            distance: f32::INFINITY,
            pdf,
        })
    }

    /// Density in solid angle with which [`Lights::sample`] would draw the unit direction
    /// `direction` toward the environment; 0 without one.
    #[must_use]
    pub fn environment_pdf(&self, pick: LightPick, direction: Vec3) -> f32 {
        let (Some(environment), Some(distribution)) = (&self.environment, self.distribution(pick)) else { return 0.0 };
        distribution.probability(self.emitters.len()) * environment.pdf(direction)
    }

    /// Radiance the environment sends along `-direction`, seen by a ray leaving the scene along
    /// unit `direction`; zero without one.
    #[must_use]
    pub fn escaped(&self, direction: Vec3) -> Rgb {
        self.environment.as_ref().map_or(Rgb::ZERO, |environment| environment.radiance(direction))
    }

    /// Density in solid angle with which [`Lights::sample`] would produce the point `point` on
    /// scene triangle `triangle` from `reference`; 0 when the triangle does not emit.
    #[must_use]
    pub fn pdf(&self, pick: LightPick, reference: Vec3, triangle: u32, point: Vec3) -> f32 {
        let Some(&index) = self.emitter_of_triangle.get(triangle as usize) else { return 0.0 };
        if index == NOT_AN_EMITTER {
            return 0.0;
        }
        let Some(distribution) = self.distribution(pick) else { return 0.0 };
        let emitter = &self.emitters[index as usize];
        let to_light = point - reference;
        let distance_squared = to_light.length_squared();
        let cos_light = -to_light.dot(emitter.normal) / distance_squared.sqrt();
        if !(cos_light > 0.0) {
            return 0.0;
        }
        solid_angle_from_area_pdf(distribution.probability(index as usize) / emitter.area, distance_squared, cos_light)
    }

    /// Emitted radiance of scene triangle `triangle` toward direction `wo` (leaving the light).
    #[must_use]
    pub fn emitted(&self, triangle: u32, wo: Vec3) -> Rgb {
        match self.emitter_of_triangle.get(triangle as usize) {
            Some(&index) if index != NOT_AN_EMITTER => {
                let emitter = &self.emitters[index as usize];
                if emitter.normal.dot(wo) > 0.0 {
                    emitter.radiance
                } else {
                    Rgb::ZERO
                }
            }
            _ => Rgb::ZERO,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::PI;

    use super::*;

    /// Triangle 1: area 0.5 in the plane z = 1, facing down, radiance 4 (power 2). Triangle 3:
    /// area 2 in the plane x = 2, facing -x, radiance 0.5 (power 1). Both face the origin.
    fn two_lights() -> Lights {
        let small = Emitter {
            triangle: 1,
            vertices: [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0), Vec3::new(1.0, 0.0, 1.0)],
            normal: Vec3::NEG_Z,
            area: 0.5,
            radiance: Rgb::splat(4.0),
        };
        let large = Emitter {
            triangle: 3,
            vertices: [Vec3::new(2.0, -1.0, -1.0), Vec3::new(2.0, 0.0, 1.0), Vec3::new(2.0, 1.0, -1.0)],
            normal: Vec3::NEG_X,
            area: 2.0,
            radiance: Rgb::splat(0.5),
        };
        Lights::new(vec![small, large], 5)
    }

    /// The solid angle of a triangle seen from the origin (Van Oosterom and Strackee 1983).
    fn solid_angle(vertices: [Vec3; 3]) -> f64 {
        let [a, b, c] = vertices.map(|vertex| vertex.as_dvec3());
        let numerator = a.dot(b.cross(c)).abs();
        let denominator = a.length() * b.length() * c.length()
            + a.dot(b) * c.length()
            + a.dot(c) * b.length()
            + b.dot(c) * a.length();
        2.0 * numerator.atan2(denominator)
    }

    /// `sample` from the origin on a stratified grid: 15 picks times 32 x 32 points.
    fn grid_samples(lights: &Lights, pick: LightPick) -> Vec<Option<LightSample>> {
        let mut samples = Vec::new();
        for k in 0..15 {
            for i in 0..32 {
                for j in 0..32 {
                    let point_u = Vec2::new((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
                    samples.push(lights.sample(pick, Vec3::ZERO, (k as f32 + 0.5) / 15.0, point_u));
                }
            }
        }
        samples
    }

    #[test]
    fn one_over_the_pdf_averages_to_the_lights_solid_angle() {
        // E[1 / p(wi)] over the samples is the solid angle that the lights cover from the origin
        // (both face it, neither hides the other), whatever the pick: a stratified grid as the
        // quadrature.
        let lights = two_lights();
        let exact: f64 = lights.emitters().iter().map(|emitter| solid_angle(emitter.vertices)).sum();
        for pick in [LightPick::Area, LightPick::Power] {
            let samples = grid_samples(&lights, pick);
            let estimate =
                samples.iter().flatten().map(|sample| 1.0 / f64::from(sample.pdf)).sum::<f64>() / samples.len() as f64;
            assert!((estimate / exact - 1.0).abs() < 5e-3, "{pick:?}: {estimate} against {exact}");
        }
    }

    #[test]
    fn lights_are_picked_by_area_or_by_power() {
        let lights = two_lights();
        // By area 0.5 : 2, by power 2 : 1; of 15 pick strata, 3 and 10 fall on the small light.
        for (pick, small_picks) in [(LightPick::Area, 3 * 1024), (LightPick::Power, 10 * 1024)] {
            let samples = grid_samples(&lights, pick);
            assert!(samples.iter().all(Option::is_some), "both lights face the origin");
            let on_small = samples.iter().flatten().filter(|sample| sample.normal == Vec3::NEG_Z).count();
            assert_eq!(on_small, small_picks, "{pick:?}");
        }
        assert_eq!(lights.total_area(), 2.5);
        assert!(!lights.is_empty());
        assert!(Lights::new(Vec::new(), 3).is_empty());
        assert!(Lights::new(Vec::new(), 3).sample(LightPick::Area, Vec3::ZERO, 0.5, Vec2::splat(0.5)).is_none());
    }

    #[test]
    fn a_light_sample_is_a_point_on_the_light_with_its_density() {
        let lights = two_lights();
        for pick in [LightPick::Area, LightPick::Power] {
            let pick_small = if pick == LightPick::Area { 0.2 } else { 2.0 / 3.0 };
            for sample in grid_samples(&lights, pick).into_iter().flatten() {
                let small = sample.normal == Vec3::NEG_Z;
                let (triangle, pick_probability, area, radiance) =
                    if small { (1, pick_small, 0.5, 4.0) } else { (3, 1.0 - pick_small, 2.0, 0.5) };
                let point = sample.point;
                // On the light's plane, inside the triangle.
                if small {
                    assert!(
                        (point.z - 1.0).abs() < 1e-6 && point.x >= 0.0 && point.y >= 0.0 && point.x + point.y <= 1.0
                    );
                } else {
                    assert!(
                        (point.x - 2.0).abs() < 1e-6
                            && point.z >= -1.0
                            && point.y.abs() <= (1.0 - point.z) / 2.0 + 1e-6
                    );
                }
                let distance = point.length();
                assert!((sample.distance - distance).abs() < 1e-6 * distance);
                assert!((sample.wi - point / distance).length() < 1e-6);
                assert_eq!((sample.radiance, sample.is_distant()), (Rgb::splat(radiance), false));
                assert!(sample.point_error.max_element() < 1e-5);
                // Area density pick / A_e, times d^2 / cos, and cos = (distance to the plane) / d.
                let plane_distance = if small { 1.0 } else { 2.0 };
                let expected = pick_probability / area * distance.powi(3) / plane_distance;
                assert!((sample.pdf / expected - 1.0).abs() < 1e-5, "{} against {expected}", sample.pdf);
                let pdf = lights.pdf(pick, Vec3::ZERO, triangle, point);
                assert!((pdf / sample.pdf - 1.0).abs() < 1e-5, "{pdf} against {}", sample.pdf);
            }
        }
    }

    #[test]
    fn lights_emit_on_their_front_side_only() {
        let lights = two_lights();
        // Above the small light: its back faces the point.
        let above = Vec3::new(0.25, 0.25, 2.0);
        for pick_u in [0.05, 0.15] {
            assert_eq!(lights.sample(LightPick::Area, above, pick_u, Vec2::splat(0.3)), None);
        }
        assert_eq!(lights.pdf(LightPick::Area, above, 1, Vec3::new(0.25, 0.25, 1.0)), 0.0);
        assert!(lights.pdf(LightPick::Area, Vec3::ZERO, 1, Vec3::new(0.25, 0.25, 1.0)) > 0.0);
        assert_eq!(lights.pdf(LightPick::Area, Vec3::ZERO, 0, Vec3::new(0.25, 0.25, 1.0)), 0.0, "not an emitter");
        assert_eq!(lights.pdf(LightPick::Area, Vec3::ZERO, 9, Vec3::new(0.25, 0.25, 1.0)), 0.0, "no such triangle");
        assert_eq!(lights.emitted(1, Vec3::NEG_Z), Rgb::splat(4.0));
        assert_eq!(lights.emitted(3, Vec3::new(-0.6, 0.0, 0.8)), Rgb::splat(0.5));
        assert_eq!(lights.emitted(1, Vec3::Z), Rgb::ZERO);
        assert_eq!(lights.emitted(1, Vec3::X), Rgb::ZERO, "grazing");
        assert_eq!(lights.emitted(0, Vec3::NEG_Z), Rgb::ZERO);
        assert_eq!(lights.emitted(9, Vec3::NEG_Z), Rgb::ZERO);
    }

    #[test]
    fn the_sky_is_half_of_the_area_pick_and_its_power_share_by_power() {
        let radius = 3.0;
        let lights = two_lights().with_environment(Some(Environment::constant(Rgb::ONE)), radius);
        assert!(lights.environment().is_some());
        assert_eq!(lights.escaped(Vec3::Y), Rgb::ONE);
        let sphere = 0.25 / PI;
        // Power: r^2 times 4 pi L against A L per light (pi left out of both).
        let sky_power = 9.0 * 4.0 * PI;
        for (pick, sky_probability) in [(LightPick::Area, 0.5), (LightPick::Power, sky_power / (sky_power + 3.0))] {
            let pdf = lights.environment_pdf(pick, Vec3::Y);
            assert!((pdf / (sky_probability * sphere) - 1.0).abs() < 1e-5, "{pick:?}: {pdf}");
        }
        // The area lights share the other half by area: 0.1 and 0.4.
        let small = lights.pdf(LightPick::Area, Vec3::ZERO, 1, Vec3::new(0.25, 0.25, 1.0));
        let expected = 0.1 / 0.5 * 1.125f32.powf(1.5);
        assert!((small / expected - 1.0).abs() < 1e-5, "{small} against {expected}");
        // The last pick stratum is the sky: a direction, tested to infinity.
        let reference = Vec3::new(0.0, 4.0, 0.0);
        let sample = lights.sample(LightPick::Area, reference, 0.9, Vec2::new(0.3, 0.7)).expect("the sky");
        assert!(sample.is_distant() && sample.distance == f32::INFINITY);
        assert!((sample.pdf / (0.5 * sphere) - 1.0).abs() < 1e-6);
        assert!((sample.point - (reference + sample.wi * 10.0)).length() < 1e-5, "{:?}", sample.point);
        assert_eq!((sample.normal, sample.radiance, sample.point_error), (-sample.wi, Rgb::ONE, Vec3::ZERO));
        assert!((sample.wi.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_sky_alone_is_always_picked_and_a_black_one_is_no_light() {
        let sky = Lights::new(Vec::new(), 2).with_environment(Some(Environment::constant(Rgb::splat(2.0))), 0.25);
        assert!(!sky.is_empty());
        for pick in [LightPick::Area, LightPick::Power] {
            assert!((sky.environment_pdf(pick, Vec3::X) - 0.25 / PI).abs() < 1e-7);
        }
        let reference = Vec3::new(3.0, 0.0, 4.0);
        let sample = sky.sample(LightPick::Power, reference, 0.5, Vec2::new(0.1, 0.2)).expect("the sky");
        // 2 max(r, 1) + |reference| = 7 beyond the reference.
        assert!((sample.point - (reference + sample.wi * 7.0)).length() < 1e-5, "{:?}", sample.point);
        assert_eq!(sample.radiance, Rgb::splat(2.0));

        let black = two_lights().with_environment(Some(Environment::constant(Rgb::ZERO)), 1.0);
        assert!(black.environment().is_none());
        assert_eq!(black.environment_pdf(LightPick::Area, Vec3::X), 0.0);
        assert_eq!(black.escaped(Vec3::X), Rgb::ZERO);
        assert!(Lights::new(Vec::new(), 1).with_environment(None, 1.0).is_empty());
        assert_eq!(two_lights().emitters().len(), 2);
    }

    #[test]
    fn no_light_sample_has_an_infinite_density() {
        // A light in the plane z = 0 seen from 1e-44 below it, off to the side: cos theta_light
        // is a subnormal and d^2 / cos overflows f32, which no estimator can divide by.
        let light = Emitter {
            triangle: 0,
            vertices: [Vec3::ZERO, Vec3::Y, Vec3::X],
            normal: Vec3::NEG_Z,
            area: 0.5,
            radiance: Rgb::ONE,
        };
        let lights = Lights::new(vec![light], 1);
        for (height, finite) in [(-1e-44, false), (-1e-30, true)] {
            let reference = Vec3::new(2.0, 2.0, height);
            for u in [Vec2::new(0.1, 0.2), Vec2::new(0.5, 0.5), Vec2::new(0.9, 0.7)] {
                let sample = lights.sample(LightPick::Area, reference, 0.5, u);
                assert_eq!(sample.is_some(), finite, "{height}: {sample:?}");
                assert!(sample.is_none_or(|sample| sample.pdf.is_finite()));
            }
        }
    }
}
