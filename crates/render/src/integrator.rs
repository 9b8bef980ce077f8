//! The path tracer: one camera path per call, with next-event estimation, BRDF sampling or both
//! combined by multiple importance sampling (Veach 1997, ch. 9; pbrt-v4's `PathIntegrator`).
//!
//! At each vertex the direct-light strategy decides who may count emission:
//! - `light`: the shadow-ray sample counts it; emission found by the continuation ray from a
//!   vertex that sampled the lights is dropped (it was already counted);
//! - `brdf`: only the continuation ray counts it;
//! - `mis`: both count it, weighted by the heuristic, with the continuation sampler's own pdf as
//!   the partner of the light pdf.
//!
//! Emission is found two ways: a ray that hits an emitting triangle, and a ray that leaves the
//! scene and sees the environment (at every depth, the camera ray included). Both are weighed
//! by the same rule (`emission_weight`), each with the light pdf of what it found.
//!
//! Vertices with a delta BRDF (mirrors) never sample lights: their emission is counted in full
//! by the next hit, which is why "no light is counted twice" holds for every combination.
//!
//! Every BRDF value, cosine, sampled direction and pdf of a vertex comes from its
//! [`ShadingFrame`], so that smooth (vertex-normal) surfaces use the same integrand and the same
//! densities in every strategy and MIS still weighs matching pdfs.

use glam::Vec3;

use crate::offset::offset_ray_origin;
use crate::sampler::PixelSample;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::shading::ShadingFrame;
use crate::strategy::{DirectStrategy, RouletteMode};
use crate::{max_channel, Rgb};

/// The outcome of one camera path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSample {
    /// The radiance estimate carried by the path.
    pub radiance: Rgb,
    /// The part of `radiance` that light sampling (next-event estimation) contributed, after
    /// its MIS weight: its share of the total shows which strategy carries which region.
    pub light_radiance: Rgb,
    /// Rays traced, closest-hit and shadow together.
    pub rays: u32,
}

/// How the ray being traced was generated, which decides the MIS weight of emission it finds.
// `repr(C)` gives the tag a word of its own and the fields their natural offsets. With Rust's
// layout the shading stage built the value on the stack and copied it out with loads that
// straddled its own stores, which the CPU cannot forward: a stall on every vertex (a sampling
// profile put 16 % of the stage's own time on that one load).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub(crate) enum Origin {
    /// Camera ray or a mirror bounce: the emission is counted with weight 1.
    Unweighted,
    /// A sampled continuation from `point`, drawn with solid-angle density `pdf`;
    /// `lights_sampled` tells whether that vertex also sampled the lights.
    Sampled { point: Vec3, pdf: f32, lights_sampled: bool },
}

/// Traces the path that starts at `origin` along the unit `direction`, drawing the numbers of
/// each vertex from `pixel_sample`.
#[must_use]
pub fn trace_path(
    scene: &Scene,
    settings: &RenderSettings,
    origin: Vec3,
    direction: Vec3,
    pixel_sample: &PixelSample,
) -> PathSample {
    // What the scene cannot use is left out: with no light (neither an emitter nor a sky), or no
    // surface that light sampling can serve, the direct strategy is BRDF sampling and no shadow
    // ray is traced.
    let settings = &settings.fit_to(scene.summary()).settings;
    let lights = scene.lights();
    let sample_lights = settings.direct.samples_lights();
    let mut radiance = Rgb::ZERO;
    let mut light_radiance = Rgb::ZERO;
    let mut throughput = Rgb::ONE;
    let mut ray_origin = origin;
    let mut ray_direction = direction;
    let mut came_from = Origin::Unweighted;
    let mut rays = 0u32;
    // Path segments traced so far, the current one included (Mitsuba 3's depth).
    let mut depth = 1u32;
    loop {
        rays += 1;
        let Some(hit) = scene.intersect(ray_origin, ray_direction) else {
            // The ray leaves the scene: it sees the environment, if there is one.
            let escaped = lights.escaped(ray_direction);
            if escaped != Rgb::ZERO {
                let weight = emission_weight(settings, came_from, |_| {
                    lights.environment_pdf(settings.light_pick, ray_direction)
                });
                radiance += throughput * escaped * weight;
            }
            break;
        };
        let wo = -ray_direction;

        let emitted = lights.emitted(hit.triangle, wo);
        if emitted != Rgb::ZERO {
            let weight = emission_weight(settings, came_from, |point| {
                lights.pdf(settings.light_pick, point, hit.triangle, hit.point)
            });
            radiance += throughput * emitted * weight;
        }
        if settings.max_depth != 0 && depth >= settings.max_depth {
            break;
        }

        let material = &scene.surface_of(hit.triangle).material.with_ggx_sampling(settings.ggx_sampling);
        if material.is_black() {
            break;
        }
        // Two-sided reflection: shade about the normals on the side the ray came from.
        let frame = ShadingFrame::new(&hit, wo, settings.normals);
        let lights_sampled = sample_lights && !material.is_delta();
        // Each decision of this vertex has its own numbers, whichever decisions are taken.
        let u = pixel_sample.vertex(depth);

        if lights_sampled {
            if let Some(light) = lights.sample(settings.light_pick, hit.point, u.light_pick, u.light_point) {
                let (brdf, cos_surface) = frame.scattering(material, wo, light.wi);
                if cos_surface > 0.0 && brdf != Rgb::ZERO {
                    rays += 1;
                    if scene.sees(&hit, &light) {
                        let weight = match settings.direct {
                            DirectStrategy::Mis => {
                                let pdf_continuation = frame.pdf(settings.indirect, material, wo, light.wi);
                                settings.mis.weight(light.pdf, pdf_continuation)
                            }
                            _ => 1.0,
                        };
                        let contribution = throughput * brdf * light.radiance * (cos_surface * weight / light.pdf);
                        radiance += contribution;
                        light_radiance += contribution;
                    }
                }
            }
        }

        let Some(sample) = frame.sample(settings.indirect, material, wo, u.bsdf_lobe, u.bsdf_direction) else {
            break;
        };
        throughput *= sample.weight;
        if !(max_channel(throughput) > 0.0) {
            break;
        }
        depth += 1;
        let roulette = &settings.roulette;
        if roulette.mode != RouletteMode::Off && depth > roulette.start_depth {
            let survival = match roulette.mode {
                RouletteMode::Fixed => roulette.survival_probability,
                _ => max_channel(throughput).min(0.95),
            };
            if u.roulette >= survival {
                break;
            }
            throughput /= survival;
        }
        came_from = if sample.delta {
            Origin::Unweighted
        } else {
            Origin::Sampled { point: hit.point, pdf: sample.pdf, lights_sampled }
        };
        ray_origin = offset_ray_origin(hit.point, hit.point_error, hit.normal, sample.wi);
        ray_direction = sample.wi;
    }
    PathSample { radiance, light_radiance, rays }
}

/// The weight of emission found by a ray that came from `came_from`: 1 where only this ray can
/// count it, 0 where light sampling already did, the heuristic's share under MIS with
/// `pdf_light(vertex)`, the light-sampling density of what was found as seen from the vertex.
pub(crate) fn emission_weight(
    settings: &RenderSettings,
    came_from: Origin,
    pdf_light: impl FnOnce(Vec3) -> f32,
) -> f32 {
    match came_from {
        Origin::Unweighted | Origin::Sampled { lights_sampled: false, .. } => 1.0,
        Origin::Sampled { point, pdf, lights_sampled: true } => match settings.direct {
            DirectStrategy::Light => 0.0,
            DirectStrategy::Brdf => 1.0,
            DirectStrategy::Mis => settings.mis.weight(pdf, pdf_light(point)),
        },
    }
}
