//! The wavefront path tracer: the paths of a batch advance together, one stage at a time over the
//! whole batch (closest hit, shading, shadow rays), instead of one path from camera to end
//! (Laine, Karras and Aila 2013, "Megakernels Considered Harmful"; pbrt-v4's
//! `WavefrontPathIntegrator`).
//!
//! It computes what [`trace_path`](crate::integrator::trace_path) computes, bit for bit: each
//! path draws the same numbers, makes the same decisions in the same order and adds the same
//! terms to its radiance in the same order (the emission a vertex finds, then its light sample
//! once the shadow ray is answered, then the next vertex's emission), so the two films are
//! identical and the reference stays the one to read (`tests/wavefront.rs` checks every
//! combination of strategy, heuristic, light pick, continuation and roulette).
//!
//! What the stages change is the order of work: each stage runs one kind of code over up to
//! [`BATCH`] paths, and finished paths leave the list of active ones after every bounce
//! (compaction), so later stages touch only live paths. The camera stage draws its paths'
//! numbers sixteen at a time in lanes (`PixelSample::cameras`); the closest-hit stage only
//! traverses; the shading stage first draws every vertex's numbers and its light sample (sixteen
//! at a time in lanes, `PixelSample::vertices` and `light_samples.rs`), then shades, drawing the
//! continuations of flat-shaded diffuse vertices sixteen at a time in lanes
//! (`diffuse_continuation.rs`); the shadow stage computes its segments sixteen at a time in
//! lanes (`shadow_query.rs`) and hands them to the occlusion test in those lanes; in a small
//! scene, on a CPU with AVX-512, both test packets of sixteen rays at once (`ray_packet.rs`).
//! The batch's storage is allocated once per thread and reused. In small flat-shaded Lambertian
//! scenes lit by triangles, the fast integrator keeps its paths in lanes instead
//! (`lane_paths.rs`).

use std::cell::RefCell;
use std::ops::Range;

use glam::Vec3;

use crate::diffuse_continuation::{DiffuseContinuations, DiffuseVertex};
use crate::integrator::{emission_weight, Origin, PathSample};
use crate::light::LightSample;
use crate::light_samples::LightSamples;
use crate::material::{BsdfSample, Material};
use crate::offset::offset_ray_origin;
use crate::ray_packet::{RayLanes, PACKET_LANES};
use crate::render::RenderJob;
use crate::sampler::{CameraSample, PixelSample, VertexSample};
use crate::scene::{Scene, SurfaceHit};
use crate::settings::RenderSettings;
use crate::shading::ShadingFrame;
use crate::shadow_query::ShadowQueries;
use crate::strategy::{DirectStrategy, IndirectStrategy, RouletteMode};
use crate::{max_channel, Rgb};

/// Paths traced together: enough that a stage's loop runs long, few enough that the batch's
/// state stays in the core's L2 cache.
pub(crate) const BATCH: usize = 256;

/// The entry of `Batch::light_sample_of` for a vertex that samples no light.
const NO_LIGHT_SAMPLE: u32 = u32::MAX;

/// One camera path in flight.
#[derive(Clone, Copy, Debug)]
struct PathState {
    /// Where the path's numbers come from.
    pixel_sample: PixelSample,
    /// Start of the ray to trace next.
    ray_origin: Vec3,
    /// Unit direction of the ray to trace next.
    ray_direction: Vec3,
    /// How the ray to trace next was generated.
    came_from: Origin,
    /// The product of BRDF weights (and roulette's 1 / survival) so far.
    throughput: Rgb,
    /// The estimate so far, and the part light sampling added.
    sample: PathSample,
    /// Path segments traced so far, the one being traced included.
    depth: u32,
}

/// A shadow ray waiting for its occlusion test, with what its path gains if it is unblocked; its
/// query waits at the same index of the shading stage's [`ShadowQueries`].
#[derive(Clone, Copy, Debug)]
struct ShadowRay {
    /// The path's slot in the batch.
    path: u32,
    /// Radiance the light sample contributes, MIS weight and throughput included.
    contribution: Rgb,
}

/// A path that goes on from a flat-shaded Lambertian vertex, waiting for its continuation to be
/// drawn in lanes, with what it needs once drawn.
#[derive(Clone, Copy, Debug)]
struct DiffuseBounce {
    /// The path's slot in the batch.
    path: u32,
    /// The hit point (for the next emission's MIS weight).
    point: Vec3,
    /// The BRDF's albedo: the weight of a cosine-weighted draw.
    albedo: Rgb,
    /// Whether light sampling ran at the vertex (for the next emission's MIS weight).
    lights_sampled: bool,
    /// The vertex's number for Russian roulette.
    roulette: f32,
}

/// What was drawn for a vertex before the shading loop: its numbers, and its light sample where
/// it samples the lights and the sample exists.
struct VertexDraws<'a> {
    /// The vertex's numbers.
    numbers: &'a VertexSample,
    /// Its light sample.
    light: Option<&'a LightSample>,
}

/// What shading a vertex did to its path.
#[derive(Clone, Copy, Debug)]
enum Shaded {
    /// The path ends here.
    Ends,
    /// The path goes on, with its next ray set.
    Continues,
    /// The path goes on from a diffuse vertex whose continuation is still to be drawn.
    Diffuse,
}

/// What the shading stage queues, for the shadow stage and for its own lanes.
#[derive(Debug, Default)]
struct ShadingQueues {
    /// Shadow rays of the current bounce.
    shadow_rays: Vec<ShadowRay>,
    /// Their occlusion queries, in the same order.
    shadow_queries: ShadowQueries,
    /// The current bounce's paths that wait for a diffuse continuation.
    diffuse_bounces: Vec<DiffuseBounce>,
    /// Their vertices, in the same order, and the continuations drawn there.
    diffuse_continuations: DiffuseContinuations,
}

impl ShadingQueues {
    /// Empty queues for a batch of `capacity` paths.
    fn with_capacity(capacity: usize) -> Self {
        Self {
            shadow_rays: Vec::with_capacity(capacity),
            shadow_queries: ShadowQueries::with_capacity(capacity),
            diffuse_bounces: Vec::with_capacity(capacity),
            diffuse_continuations: DiffuseContinuations::with_capacity(capacity),
        }
    }

    /// Empties every queue.
    fn clear(&mut self) {
        self.shadow_rays.clear();
        self.shadow_queries.clear();
        self.diffuse_bounces.clear();
        self.diffuse_continuations.clear();
    }
}

/// The storage of one batch, reused from batch to batch.
#[derive(Debug, Default)]
struct Batch {
    /// Every path of the batch, finished or not, in pixel then sample order.
    paths: Vec<PathState>,
    /// The slots of the paths still being traced.
    active: Vec<u32>,
    /// Each path's sample and camera numbers, drawn before the paths start.
    camera_samples: Vec<(PixelSample, CameraSample)>,
    /// The closest hit of each active path's ray, in the order of `active`.
    hits: Vec<Option<SurfaceHit>>,
    /// The numbers of each active path's vertex, in the order of `active` (drawn for every
    /// active path, whether or not it has a vertex to shade).
    vertex_samples: Vec<VertexSample>,
    /// Where each active path's vertex samples the lights, the index of its sample in
    /// `light_samples`; [`NO_LIGHT_SAMPLE`] elsewhere.
    light_sample_of: Vec<u32>,
    /// The light samples of the current bounce, drawn in lanes before the shading loop.
    light_samples: LightSamples,
    /// What the shading stage queues: the current bounce's shadow rays, and the diffuse
    /// continuations it draws in lanes.
    queues: ShadingQueues,
    /// The rays of the closest-hit stage's current packet, in lanes.
    rays: RayLanes,
}

thread_local! {
    /// One batch per thread, so that tracing allocates nothing after a thread's first batch.
    static BATCH_STORAGE: RefCell<Batch> = RefCell::new(Batch::with_capacity(BATCH));
}

/// Traces samples `first_sample..first_sample + samples` of every pixel of row `y`, in pixel
/// then sample order, handing each finished path to `accumulate(x, sample_index, path)` in that
/// order.
pub(crate) fn trace_row(
    job: &RenderJob<'_>,
    y: u32,
    first_sample: u32,
    samples: u32,
    mut accumulate: impl FnMut(u32, u32, &PathSample),
) {
    let scene = job.scene;
    // What the scene cannot use is left out once per row, as `trace_path` does per path.
    let settings = &job.settings.fit_to(scene.summary()).settings;
    let path_count = u64::from(job.camera.width()) * u64::from(samples);
    BATCH_STORAGE.with_borrow_mut(|batch| {
        let mut first_path = 0u64;
        while first_path < path_count {
            let end = (first_path + BATCH as u64).min(path_count);
            batch.generate(job, settings, y, first_sample..first_sample + samples, first_path..end);
            while !batch.active.is_empty() {
                batch.find_hits(scene);
                batch.shade(scene, settings);
                batch.trace_shadow_rays(scene);
            }
            for (offset, path) in batch.paths.iter().enumerate() {
                let index = first_path + offset as u64;
                let x = (index / u64::from(samples)) as u32;
                accumulate(x, first_sample + (index % u64::from(samples)) as u32, &path.sample);
            }
            first_path = end;
        }
    });
}

impl Batch {
    /// Empty storage for `capacity` paths.
    fn with_capacity(capacity: usize) -> Self {
        Self {
            paths: Vec::with_capacity(capacity),
            active: Vec::with_capacity(capacity),
            camera_samples: Vec::with_capacity(capacity),
            hits: Vec::with_capacity(capacity),
            vertex_samples: Vec::with_capacity(capacity),
            light_sample_of: Vec::with_capacity(capacity),
            light_samples: LightSamples::with_capacity(capacity),
            queues: ShadingQueues::with_capacity(capacity),
            rays: RayLanes::default(),
        }
    }

    /// Starts the camera paths `paths` of row `y`, under the fitted `settings`: path j of the
    /// row is sample `sample_range.start + j % samples` of pixel `j / samples`.
    fn generate(
        &mut self,
        job: &RenderJob<'_>,
        settings: &RenderSettings,
        y: u32,
        sample_range: Range<u32>,
        paths: Range<u64>,
    ) {
        self.paths.clear();
        self.active.clear();
        let camera = &job.camera;
        let samples = u64::from(sample_range.end - sample_range.start);
        let row_start = u64::from(y) * u64::from(camera.width());
        let pixel_and_sample = |index: u64| (index / samples, u64::from(sample_range.start) + index % samples);
        let path = |offset: usize| {
            let (x, sample_index) = pixel_and_sample(paths.start + offset as u64);
            (row_start + x, sample_index)
        };
        let count = (paths.end - paths.start) as usize;
        PixelSample::cameras(settings.sampler, settings.replicas, job.seed, count, path, &mut self.camera_samples);
        for (index, &(pixel_sample, camera_sample)) in paths.zip(&self.camera_samples) {
            let x = pixel_and_sample(index).0 as u32;
            let ray_direction = camera.direction(x, y, camera_sample.pixel_jitter);
            self.active.push(self.paths.len() as u32);
            self.paths.push(PathState {
                pixel_sample,
                ray_origin: camera.eye(),
                ray_direction,
                came_from: Origin::Unweighted,
                throughput: Rgb::ONE,
                sample: PathSample::default(),
                depth: 1,
            });
        }
    }

    /// The closest-hit stage: traces every active path's ray.
    fn find_hits(&mut self, scene: &Scene) {
        self.hits.clear();
        for slots in self.active.chunks(PACKET_LANES) {
            for (lane, &slot) in slots.iter().enumerate() {
                let path = &mut self.paths[slot as usize];
                path.sample.rays += 1;
                self.rays.set(lane, path.ray_origin, path.ray_direction, f32::INFINITY);
            }
            scene.intersect_lanes(&self.rays, slots.len(), &mut self.hits);
        }
    }

    /// The shading stage: at every active path's hit, counts the emission found, samples a
    /// light (queueing the shadow ray), draws the continuation (in lanes at diffuse vertices)
    /// and plays roulette; paths that end leave the active list.
    fn shade(&mut self, scene: &Scene, settings: &RenderSettings) {
        self.sample_lights(scene, settings);
        self.queues.clear();
        let mut still_active = 0;
        for position in 0..self.active.len() {
            let slot = self.active[position];
            let path = &mut self.paths[slot as usize];
            let shaded = match &self.hits[position] {
                None => {
                    escape(scene, settings, path);
                    Shaded::Ends
                }
                Some(hit) => {
                    let light = match self.light_sample_of[position] {
                        NO_LIGHT_SAMPLE => None,
                        index => self.light_samples.sample(index as usize),
                    };
                    let drawn = VertexDraws { numbers: &self.vertex_samples[position], light: light.as_ref() };
                    shade_vertex(scene, settings, slot, path, hit, &drawn, &mut self.queues)
                }
            };
            match shaded {
                // A diffuse vertex's path rejoins the list below, once its continuation is drawn.
                Shaded::Ends | Shaded::Diffuse => {}
                Shaded::Continues => {
                    self.active[still_active] = slot;
                    still_active += 1;
                }
            }
        }
        self.active.truncate(still_active);
        let queues = &mut self.queues;
        queues.diffuse_continuations.draw();
        for (index, bounce) in queues.diffuse_bounces.iter().enumerate() {
            // No continuation: the draw is grazing, as where `Lambertian::sample` gives none.
            let Some(continuation) = queues.diffuse_continuations.continuation(index) else { continue };
            let sample = BsdfSample { wi: continuation.wi, weight: bounce.albedo, pdf: continuation.pdf, delta: false };
            let path = &mut self.paths[bounce.path as usize];
            if go_on(settings, path, &sample, bounce.point, bounce.lights_sampled, bounce.roulette, || {
                continuation.origin
            }) {
                self.active.push(bounce.path);
            }
        }
    }

    /// The first part of the shading stage: draws the numbers of every active path's vertex
    /// (sixteen at a time in lanes, `PixelSample::vertices`) and, where the vertex samples the
    /// lights, queues its light sample; then draws the light samples in lanes
    /// (`light_samples.rs`). The conditions are `trace_path`'s: a vertex below the depth limit,
    /// whose material is not black, samples the lights unless it is a mirror.
    fn sample_lights(&mut self, scene: &Scene, settings: &RenderSettings) {
        // Every active path's numbers, also of those that shade no vertex (a ray that escaped, the
        // depth limit), so that the lanes take the active list as it is.
        let (paths, active) = (&self.paths, &self.active);
        let vertex = |position: usize| {
            let path = &paths[active[position] as usize];
            (&path.pixel_sample, path.depth)
        };
        PixelSample::vertices(active.len(), vertex, &mut self.vertex_samples);
        self.light_sample_of.clear();
        self.light_sample_of.resize(self.active.len(), NO_LIGHT_SAMPLE);
        self.light_samples.clear();
        let samples_lights = settings.direct.samples_lights();
        let mut queued = 0;
        for (position, &slot) in self.active.iter().enumerate() {
            let Some(hit) = &self.hits[position] else { continue };
            let path = &self.paths[slot as usize];
            if settings.max_depth != 0 && path.depth >= settings.max_depth {
                continue;
            }
            let numbers = &self.vertex_samples[position];
            let material = &scene.surface_of(hit.triangle).material;
            if samples_lights && !material.is_delta() && !material.is_black() {
                self.light_samples.push(hit.point, numbers.light_pick, numbers.light_point);
                self.light_sample_of[position] = queued;
                queued += 1;
            }
        }
        self.light_samples.draw(scene.lights(), settings.light_pick);
    }

    /// The shadow stage: adds each queued light sample whose shadow ray is unblocked. The
    /// queries go to the occlusion test sixteen at a time in the lanes they were computed in.
    fn trace_shadow_rays(&mut self, scene: &Scene) {
        let (shadow_rays, shadow_queries) = (&self.queues.shadow_rays, &mut self.queues.shadow_queries);
        shadow_queries.compute();
        for (indices, rays, nonempty) in shadow_queries.ray_lanes() {
            // An empty segment is not tested: nothing can block it.
            let occluded = scene.occluded_lanes(rays, nonempty);
            for (lane, shadow_ray) in shadow_rays[indices].iter().enumerate() {
                if (occluded >> lane) & 1 == 0 {
                    let sample = &mut self.paths[shadow_ray.path as usize].sample;
                    sample.radiance += shadow_ray.contribution;
                    sample.light_radiance += shadow_ray.contribution;
                }
            }
        }
    }
}

/// A path whose ray left the scene: it sees the environment, if there is one.
fn escape(scene: &Scene, settings: &RenderSettings, path: &mut PathState) {
    let lights = scene.lights();
    let escaped = lights.escaped(path.ray_direction);
    if escaped != Rgb::ZERO {
        let weight = emission_weight(settings, path.came_from, |_| {
            lights.environment_pdf(settings.light_pick, path.ray_direction)
        });
        path.sample.radiance += path.throughput * escaped * weight;
    }
}

/// One vertex of `trace_path`'s loop at `hit`, with its numbers and light sample `drawn`
/// beforehand, the light sample's shadow ray queued instead of traced, and the continuation of a
/// flat-shaded Lambertian vertex queued for the lanes.
fn shade_vertex(
    scene: &Scene,
    settings: &RenderSettings,
    slot: u32,
    path: &mut PathState,
    hit: &SurfaceHit,
    drawn: &VertexDraws<'_>,
    queues: &mut ShadingQueues,
) -> Shaded {
    let lights = scene.lights();
    let wo = -path.ray_direction;
    let emitted = lights.emitted(hit.triangle, wo);
    if emitted != Rgb::ZERO {
        let weight = emission_weight(settings, path.came_from, |point| {
            lights.pdf(settings.light_pick, point, hit.triangle, hit.point)
        });
        path.sample.radiance += path.throughput * emitted * weight;
    }
    if settings.max_depth != 0 && path.depth >= settings.max_depth {
        return Shaded::Ends;
    }
    let material = &scene.surface_of(hit.triangle).material.with_ggx_sampling(settings.ggx_sampling);
    if material.is_black() {
        return Shaded::Ends;
    }
    let frame = ShadingFrame::new(hit, wo, settings.normals);
    let lights_sampled = settings.direct.samples_lights() && !material.is_delta();
    let u = drawn.numbers;

    if lights_sampled {
        if let Some(light) = drawn.light {
            let (brdf, cos_surface) = frame.scattering(material, wo, light.wi);
            if cos_surface > 0.0 && brdf != Rgb::ZERO {
                path.sample.rays += 1;
                let weight = match settings.direct {
                    DirectStrategy::Mis => {
                        let pdf_continuation = frame.pdf(settings.indirect, material, wo, light.wi);
                        settings.mis.weight(light.pdf, pdf_continuation)
                    }
                    _ => 1.0,
                };
                let contribution = path.throughput * brdf * light.radiance * (cos_surface * weight / light.pdf);
                queues.shadow_queries.push(hit, light);
                queues.shadow_rays.push(ShadowRay { path: slot, contribution });
            }
        }
    }

    // Sampling the BRDF of a flat-shaded Lambertian vertex is `Lambertian::sample` about the
    // geometric normal, which the lanes compute.
    if let (false, IndirectStrategy::Brdf, Material::Lambertian(lambertian)) =
        (frame.smooth, settings.indirect, material)
    {
        queues.diffuse_continuations.push(&DiffuseVertex {
            normal: frame.geometric,
            u: u.bsdf_direction,
            point: hit.point,
            point_error: hit.point_error,
            surface_normal: hit.normal,
        });
        let (albedo, roulette) = (lambertian.albedo, u.roulette);
        queues.diffuse_bounces.push(DiffuseBounce { path: slot, point: hit.point, albedo, lights_sampled, roulette });
        return Shaded::Diffuse;
    }
    let Some(sample) = frame.sample(settings.indirect, material, wo, u.bsdf_lobe, u.bsdf_direction) else {
        return Shaded::Ends;
    };
    let origin = || offset_ray_origin(hit.point, hit.point_error, hit.normal, sample.wi);
    if go_on(settings, path, &sample, hit.point, lights_sampled, u.roulette, origin) {
        Shaded::Continues
    } else {
        Shaded::Ends
    }
}

/// The end of `trace_path`'s loop for a continuation `sample` drawn at `point`: the throughput
/// takes its weight, roulette is played with the number `roulette_u`, and the path's next ray
/// starts at `origin()`; true when the path goes on.
fn go_on(
    settings: &RenderSettings,
    path: &mut PathState,
    sample: &BsdfSample,
    point: Vec3,
    lights_sampled: bool,
    roulette_u: f32,
    origin: impl FnOnce() -> Vec3,
) -> bool {
    path.throughput *= sample.weight;
    if !(max_channel(path.throughput) > 0.0) {
        return false;
    }
    path.depth += 1;
    let roulette = &settings.roulette;
    if roulette.mode != RouletteMode::Off && path.depth > roulette.start_depth {
        let survival = match roulette.mode {
            RouletteMode::Fixed => roulette.survival_probability,
            _ => max_channel(path.throughput).min(0.95),
        };
        if roulette_u >= survival {
            return false;
        }
        path.throughput /= survival;
    }
    path.came_from =
        if sample.delta { Origin::Unweighted } else { Origin::Sampled { point, pdf: sample.pdf, lights_sampled } };
    path.ray_origin = origin();
    path.ray_direction = sample.wi;
    true
}
