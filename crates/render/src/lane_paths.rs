//! Camera paths in the lanes of a packet, each from the camera to its end: the fast integrator's
//! layout for small diffuse scenes (the layout of Mitsuba 3's vectorised variants, and of the
//! streams of Wald et al. 2014, "Embree: a kernel framework for efficient CPU ray tracing").
//!
//! The wavefront (`wavefront.rs`) keeps each path as a record and, at every stage, copies what a
//! lane kernel needs into lanes and its results back out. Here the paths' state stays in lanes
//! from stage to stage: each hit's triangle is gathered into the lanes that the emission, the
//! light sample, its shadow segment and the continuation are then computed in, each stage one
//! loop over the lanes, and their results stay there for the next bounce. A lane whose path ends
//! takes the row's next camera path at once, so the closest-hit packets stay full; four sets of
//! sixteen paths are in flight, so that their shadow rays can be gathered into full packets too
//! (a set's own lanes that wait for a shadow ray leave its packet part empty). Finished paths wait in a ring until those started
//! before them are done, and reach the film in `trace_row`'s order. `docs/performance.md`
//! ("Paths in lanes from the camera to their end") has each step's gain.
//!
//! It computes what [`trace_path`](crate::integrator::trace_path) computes, bit for bit: each
//! lane runs the same functions on the same numbers in the same order (the lane kernels are
//! `light_samples.rs`, `shadow_query.rs` and `diffuse_continuation.rs`, each tested bit for bit
//! against the scalar code), and adds the same terms to its radiance in the same order.
//! `tests/wavefront.rs` holds it to that on every combination of settings it serves.
//!
//! It serves ([`serves`]) scenes of at most [`PACKET_SCENE_TRIANGLES`] triangles whose surfaces
//! are all Lambertian and shaded flat, lit by emitting triangles only, with continuations drawn
//! by BRDF sampling: the Cornell box and scenes like it. The wavefront serves everything else.

use std::cell::RefCell;

use glam::{Vec2, Vec3};
use multiversion::multiversion;

use crate::camera::Camera;
use crate::diffuse_continuation::{draw_continuations, ContinuationLanes, VertexLanes};
use crate::heuristic::MisWeighting;
use crate::integrator::PathSample;
use crate::lane_groups::{set_vector, vector_in};
use crate::light_samples::{draw_light_samples, PointLanes, SampleLanes};
use crate::material::{Lambertian, Material, MaterialKind};
use crate::offset::interpolate_with_error;
use crate::ray_packet::{lane_bits, RayLanes, PACKET_LANES, PACKET_SCENE_TRIANGLES};
use crate::render::RenderJob;
use crate::sampler::{CameraSample, PixelSample, Sampler, VertexSample};
use crate::sampling::solid_angle_from_area_pdf;
use crate::scene::Scene;
use crate::settings::{RenderSettings, Roulette};
use crate::shading::ShadingNormals;
use crate::shadow_query::{segment_queries, SegmentLanes, SegmentQueries};
use crate::strategy::{DirectStrategy, IndirectStrategy, RouletteMode};
use crate::{max_channel, Rgb};

/// Paths traced together: one packet's rays.
const LANES: usize = PACKET_LANES;

/// Finished paths that can wait for paths started before them (a power of two). A lane takes no
/// new path while the oldest unfinished one is this many paths behind.
const RING: usize = 1024;

/// Camera paths whose numbers are drawn together (sixteen at a time in lanes).
const CAMERA_CHUNK: usize = 256;

/// Sets of sixteen paths in flight per thread: the shadow rays of all of them are gathered into
/// full packets (with one set, its own made the occlusion packets 15 % of a Cornell box render
/// instead of 11 %; two and eight sets measured no faster than four).
const SETS: usize = 4;

/// True when the lanes serve `scene` under `settings` (fitted to the scene): a scene small
/// enough for the packets (its triangle records are built for each row), every surface
/// Lambertian and shaded flat, no environment, continuations by BRDF sampling.
#[must_use]
pub(crate) fn serves(scene: &Scene, settings: &RenderSettings) -> bool {
    let summary = scene.summary();
    summary.triangles <= PACKET_SCENE_TRIANGLES
        && summary.material_kinds.iter().all(|&kind| kind == MaterialKind::Lambertian)
        && scene.lights().environment().is_none()
        && (!summary.has_vertex_normals || settings.normals == ShadingNormals::Geometric)
        && settings.indirect == IndirectStrategy::Brdf
}

/// Traces samples `first_sample..first_sample + samples` of every pixel of row `y` under the
/// job's settings fitted to its scene (`settings`, which the caller has fitted to choose the
/// lanes), handing each finished path to `accumulate(x, sample_index, path)` in pixel then
/// sample order; the scene must be one the lanes [`serves`].
pub(crate) fn trace_row(
    job: &RenderJob<'_>,
    settings: &RenderSettings,
    y: u32,
    first_sample: u32,
    samples: u32,
    mut accumulate: impl FnMut(u32, u32, &PathSample),
) {
    debug_assert!(serves(job.scene, settings), "a scene the lanes do not serve");
    STORAGE.with_borrow_mut(|storage| {
        let row = Row { y, first_sample, samples, paths: u64::from(job.camera.width()) * u64::from(samples) };
        storage.trace_row(job, settings, &row, &mut accumulate);
    });
}

thread_local! {
    /// Each thread's lanes and buffers, so that tracing allocates nothing after its first row.
    static STORAGE: RefCell<Storage> = RefCell::new(Storage::new());
}

/// The row being traced.
struct Row {
    /// Its index.
    y: u32,
    /// The first sample index of each pixel.
    first_sample: u32,
    /// Samples per pixel.
    samples: u32,
    /// Its camera paths: path j is sample `first_sample + j % samples` of pixel `j / samples`.
    paths: u64,
}

/// How far the row has come.
#[derive(Clone, Copy, Debug, Default)]
struct Progress {
    /// The next path to start.
    next: u64,
    /// Its pixel's column and its sample's index in the pass (`next` counted in both).
    next_pixel: u32,
    /// See `next_pixel`.
    next_sample: u32,
    /// Paths handed to the film (all finished, in order).
    handed_on: u64,
    /// The pixel's column and sample of the next path to hand on.
    handed_on_pixel: u32,
    /// See `handed_on_pixel`.
    handed_on_sample: u32,
    /// The first path whose camera numbers `Storage::cameras` holds.
    cameras_from: u64,
}

/// Where each lane's path is, coordinate by coordinate.
#[derive(Clone, Copy, Debug)]
struct Paths {
    /// Lanes holding a path.
    live: [bool; LANES],
    /// Lanes whose path ends after this bounce.
    ends: [bool; LANES],
    /// Each lane's path index in the row.
    index: [u64; LANES],
    /// Where its numbers come from.
    pixel_sample: [PixelSample; LANES],
    /// The product of BRDF weights (and roulette's 1 / survival) so far.
    throughput: [[f32; LANES]; 3],
    /// The estimate so far.
    radiance: [[f32; LANES]; 3],
    /// The part of it light sampling added.
    light_radiance: [[f32; LANES]; 3],
    /// Rays traced so far.
    rays: [u32; LANES],
    /// Path segments traced so far, the one being traced included.
    depth: [u32; LANES],
    /// Lanes whose ray is a continuation drawn at a vertex that also sampled the lights: only
    /// their emission is weighed (`emission_weight`).
    came_weighted: [bool; LANES],
    /// That vertex's point.
    came_point: [[f32; LANES]; 3],
    /// The continuation's density there.
    came_pdf: [f32; LANES],
}

/// The vertex each lane's ray found, when it is shaded.
#[derive(Clone, Copy, Debug, Default)]
struct Vertices {
    /// Lanes whose ray hit a triangle.
    found: [bool; LANES],
    /// The triangle each hit (0 where none).
    triangle: [u32; LANES],
    /// The barycentric coordinates of each hit.
    barycentric: [[f32; LANES]; 3],
    /// The vertices of the triangle each hit (of the scene's first where none).
    triangle_vertices: [[[f32; LANES]; 3]; 3],
    /// Whether it emits.
    emits: [bool; LANES],
    /// The radiance it emits, its emitting side's normal, whether light sampling picks it and
    /// with what density in area (`TriangleRecord`).
    emitter_radiance: [[f32; LANES]; 3],
    /// See `emitter_radiance`.
    emitter_normal: [[f32; LANES]; 3],
    /// See `emitter_radiance`.
    picked: [bool; LANES],
    /// See `emitter_radiance`.
    pdf_area: [f32; LANES],
    /// Lanes with a vertex that samples a light and draws a continuation.
    shaded: [bool; LANES],
    /// The BRDF's albedo.
    albedo: [[f32; LANES]; 3],
    /// The normal on the side of `wo`, the numbers of the continuation, the hit point, its
    /// rounding-error bound and the triangle's normal: the continuation's inputs.
    continuation_input: VertexLanes,
    /// The continuations drawn.
    continuation: ContinuationLanes,
}

/// The light samples of the lanes' vertices and their shadow rays.
#[derive(Clone, Copy, Debug, Default)]
struct Shadows {
    /// The shading points and their numbers.
    points: PointLanes,
    /// The samples drawn.
    samples: SampleLanes,
    /// Lanes whose sample contributes if its shadow ray is unblocked.
    waiting: [bool; LANES],
    /// What each contributes then: MIS weight and throughput included.
    contribution: [[f32; LANES]; 3],
    /// The segments from the vertices to the lights' points.
    segments: SegmentLanes,
    /// Their shadow rays.
    queries: SegmentQueries,
}

/// Sixteen paths in lanes: their rays, their state, their vertices and light samples.
#[derive(Clone, Debug)]
struct LaneSet {
    /// The rays being traced.
    rays: RayLanes,
    /// The paths.
    paths: Paths,
    /// Their vertices.
    vertices: Vertices,
    /// Their light samples.
    shadows: Shadows,
    /// The lanes that take a new camera path.
    starts: Starts,
    /// The numbers of each lane's vertex.
    numbers: Vec<VertexSample>,
    /// The bits of the lanes whose shadow ray is blocked.
    occluded: u32,
}

/// The lanes of a set that take a new camera path, and where in the pixel it starts.
#[derive(Clone, Copy, Debug, Default)]
struct Starts {
    /// Lanes that take a new path.
    starting: [bool; LANES],
    /// Its pixel's column.
    x: [u32; LANES],
    /// Its position in the pixel (`CameraSample::pixel_jitter`).
    jitter: [[f32; LANES]; 2],
}

/// Each thread's lanes and the buffers of its row.
struct Storage {
    /// The paths in flight, [`SETS`] packets of them.
    sets: Vec<LaneSet>,
    /// What the lanes read of each triangle, in scene order.
    triangles: Vec<TriangleRecord>,
    /// Camera numbers of the row's paths from `Progress::cameras_from` on.
    cameras: Vec<(PixelSample, CameraSample)>,
    /// Finished paths waiting for their turn, path j at `j % finished.len()` (a power of two).
    finished: Vec<Option<PathSample>>,
}

impl Storage {
    /// Empty lanes and buffers.
    fn new() -> Self {
        Self::with_ring(RING)
    }

    /// Empty lanes and buffers, with a ring of `ring` finished paths (a power of two).
    fn with_ring(ring: usize) -> Self {
        debug_assert!(ring.is_power_of_two(), "a ring of {ring} paths");
        let unused = PixelSample::new(Sampler::Independent, 1, 0, 0, 0);
        let set = LaneSet {
            rays: RayLanes::default(),
            paths: Paths {
                live: [false; LANES],
                ends: [false; LANES],
                index: [0; LANES],
                pixel_sample: [unused; LANES],
                throughput: [[0.0; LANES]; 3],
                radiance: [[0.0; LANES]; 3],
                light_radiance: [[0.0; LANES]; 3],
                rays: [0; LANES],
                depth: [1; LANES],
                came_weighted: [false; LANES],
                came_point: [[0.0; LANES]; 3],
                came_pdf: [0.0; LANES],
            },
            vertices: Vertices::default(),
            shadows: Shadows::default(),
            starts: Starts::default(),
            numbers: Vec::with_capacity(LANES),
            occluded: 0,
        };
        Self {
            sets: vec![set; SETS],
            triangles: Vec::with_capacity(PACKET_SCENE_TRIANGLES),
            cameras: Vec::with_capacity(CAMERA_CHUNK),
            finished: vec![None; ring],
        }
    }

    /// Traces every path of `row` under the fitted `settings`.
    fn trace_row(
        &mut self,
        job: &RenderJob<'_>,
        settings: &RenderSettings,
        row: &Row,
        accumulate: &mut impl FnMut(u32, u32, &PathSample),
    ) {
        let scene = job.scene;
        triangle_records(scene, settings, &mut self.triangles);
        let mut progress = Progress::default();
        self.cameras.clear();
        let samples_lights = settings.direct.samples_lights();
        loop {
            for set in 0..SETS {
                self.start_paths(set, job, settings, row, &mut progress);
            }
            if self.sets.iter().all(|set| lane_bits(&set.paths.live) == 0) {
                break;
            }
            for set in &mut self.sets {
                set.find_hits(scene, settings, &self.triangles);
                let (paths, numbers) = (&set.paths, &mut set.numbers);
                PixelSample::vertices(LANES, |lane| (&paths.pixel_sample[lane], paths.depth[lane]), numbers);
                if samples_lights {
                    set.sample_lights(scene, settings);
                }
            }
            if samples_lights {
                trace_shadow_rays(scene, &mut self.sets);
            }
            for set in 0..SETS {
                if samples_lights {
                    self.sets[set].add_light_samples();
                }
                self.sets[set].continue_paths(settings);
                self.finish_paths(set, row, &mut progress, accumulate);
            }
        }
        debug_assert_eq!(progress.handed_on, row.paths, "every path reaches the film");
    }

    /// Gives each free lane of set `set` the row's next camera path, while the ring has room
    /// for it.
    fn start_paths(
        &mut self,
        set: usize,
        job: &RenderJob<'_>,
        settings: &RenderSettings,
        row: &Row,
        progress: &mut Progress,
    ) {
        self.sets[set].starts.starting = [false; LANES];
        self.take_paths(set, job, settings, row, progress);
        let set = &mut self.sets[set];
        start_camera_paths(&job.camera, row.y, &set.starts, &mut set.rays, &mut set.paths);
    }

    /// Gives each free lane of set `set` the next path and its numbers, while the ring has room
    /// for it; its camera ray is computed after.
    fn take_paths(
        &mut self,
        set: usize,
        job: &RenderJob<'_>,
        settings: &RenderSettings,
        row: &Row,
        progress: &mut Progress,
    ) {
        let camera = &job.camera;
        let samples = u64::from(row.samples);
        let mut free = !lane_bits(&self.sets[set].paths.live) & (u32::MAX >> (32 - LANES));
        while free != 0 {
            let lane = free.trailing_zeros() as usize;
            free &= free - 1;
            if progress.next == row.paths || progress.next == progress.handed_on + self.finished.len() as u64 {
                return;
            }
            if progress.next == progress.cameras_from + self.cameras.len() as u64 {
                // The next chunk's numbers, as the wavefront's camera stage draws them.
                let first = progress.next;
                let count = (row.paths - first).min(CAMERA_CHUNK as u64) as usize;
                let row_start = u64::from(row.y) * u64::from(camera.width());
                let path = |offset: usize| {
                    let index = first + offset as u64;
                    (row_start + index / samples, u64::from(row.first_sample) + index % samples)
                };
                PixelSample::cameras(settings.sampler, settings.replicas, job.seed, count, path, &mut self.cameras);
                progress.cameras_from = first;
            }
            let (pixel_sample, camera_sample) = self.cameras[(progress.next - progress.cameras_from) as usize];
            let set = &mut self.sets[set];
            set.starts.x[lane] = progress.next_pixel;
            set.starts.jitter[0][lane] = camera_sample.pixel_jitter.x;
            set.starts.jitter[1][lane] = camera_sample.pixel_jitter.y;
            set.starts.starting[lane] = true;
            let paths = &mut set.paths;
            paths.live[lane] = true;
            paths.index[lane] = progress.next;
            paths.pixel_sample[lane] = pixel_sample;
            paths.rays[lane] = 0;
            paths.depth[lane] = 1;
            paths.came_weighted[lane] = false;
            progress.next += 1;
            progress.next_sample += 1;
            if progress.next_sample == row.samples {
                (progress.next_pixel, progress.next_sample) = (progress.next_pixel + 1, 0);
            }
        }
    }

    /// Puts each ended path of set `set` in the ring, frees its lane, and hands the film every
    /// finished path whose predecessors are all finished.
    fn finish_paths(
        &mut self,
        set: usize,
        row: &Row,
        progress: &mut Progress,
        accumulate: &mut impl FnMut(u32, u32, &PathSample),
    ) {
        let set = &mut self.sets[set];
        let paths = &mut set.paths;
        let mut ended = lane_bits(&paths.live) & lane_bits(&paths.ends);
        while ended != 0 {
            let lane = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            let sample = PathSample {
                radiance: vector_in(&paths.radiance, lane),
                light_radiance: vector_in(&paths.light_radiance, lane),
                rays: paths.rays[lane],
            };
            let slot = paths.index[lane] as usize & (self.finished.len() - 1);
            self.finished[slot] = Some(sample);
            paths.live[lane] = false;
            // A free lane's ray finds nothing, cheaply, until the lane takes a path.
            set.rays.t_max[lane] = 0.0;
        }
        let last_slot = self.finished.len() - 1;
        while let Some(sample) = self.finished[progress.handed_on as usize & last_slot].take() {
            accumulate(progress.handed_on_pixel, row.first_sample + progress.handed_on_sample, &sample);
            progress.handed_on += 1;
            progress.handed_on_sample += 1;
            if progress.handed_on_sample == row.samples {
                (progress.handed_on_pixel, progress.handed_on_sample) = (progress.handed_on_pixel + 1, 0);
            }
        }
    }
}

impl LaneSet {
    /// The closest hit of every live lane's ray, and what `trace_path` does there before it
    /// draws the vertex's numbers (in lanes): the emission found, the depth limit, a black
    /// surface.
    fn find_hits(&mut self, scene: &Scene, settings: &RenderSettings, triangles: &[TriangleRecord]) {
        let (rays, paths, vertices) = (&self.rays, &mut self.paths, &mut self.vertices);
        for lane in 0..LANES {
            paths.rays[lane] += u32::from(paths.live[lane]);
        }
        let mut lane = 0;
        scene.closest_hits_lanes(rays, LANES, |hit| {
            vertices.found[lane] = hit.is_some();
            let (triangle, barycentric) = hit.map_or((0, Vec3::ZERO), |hit| (hit.triangle, hit.hit.barycentric));
            vertices.triangle[lane] = triangle;
            set_vector(&mut vertices.barycentric, lane, barycentric);
            lane += 1;
        });
        // Each hit's triangle, written into the lanes the next stage computes in.
        for lane in 0..LANES {
            let record = &triangles[vertices.triangle[lane] as usize];
            for (lanes, &vertex) in vertices.triangle_vertices.iter_mut().zip(&record.vertices) {
                set_vector(lanes, lane, vertex);
            }
            set_vector(&mut vertices.continuation_input.surface[2], lane, record.normal);
            set_vector(&mut vertices.albedo, lane, record.albedo);
            vertices.emits[lane] = record.emits;
            set_vector(&mut vertices.emitter_radiance, lane, record.radiance);
            set_vector(&mut vertices.emitter_normal, lane, record.emitter_normal);
            vertices.picked[lane] = record.picked;
            vertices.pdf_area[lane] = record.pdf_area;
        }
        arrive(settings, rays, paths, vertices);
    }

    /// Draws a light sample at every shaded vertex (in lanes), weighs it, and computes its
    /// shadow ray.
    fn sample_lights(&mut self, scene: &Scene, settings: &RenderSettings) {
        let shadows = &mut self.shadows;
        shadows.waiting = [false; LANES];
        let vertices = &self.vertices;
        let [point, point_error, surface_normal] = &vertices.continuation_input.surface;
        shadows.points.reference = *point;
        for (lane, numbers) in self.numbers.iter().enumerate() {
            shadows.points.pick_u[lane] = numbers.light_pick;
            shadows.points.point_u[0][lane] = numbers.light_point.x;
            shadows.points.point_u[1][lane] = numbers.light_point.y;
        }
        let lights = scene.lights();
        let Some(distribution) = lights.distribution(settings.light_pick) else { return };
        debug_assert!(!lights.emitters().is_empty(), "a sky the lanes do not serve");
        draw_light_samples(distribution, lights.emitters(), &shadows.points, &mut shadows.samples);
        shadows.segments.from = [*point, *point_error, *surface_normal];
        shadows.segments.to = [shadows.samples.point, shadows.samples.point_error, shadows.samples.normal];
        weigh_light_samples(settings.direct, &settings.mis, &self.rays, &mut self.paths, vertices, shadows);
        segment_queries(&shadows.segments, &mut shadows.queries);
    }

    /// The lanes whose shadow ray is to be traced: those that wait for one, where the segment
    /// is not empty (nothing blocks an empty one).
    fn shadow_rays(&self) -> u32 {
        lane_bits(&self.shadows.waiting) & lane_bits(&self.shadows.queries.nonempty)
    }

    /// Adds each light sample whose shadow ray is unblocked.
    fn add_light_samples(&mut self) {
        let added = lane_bits(&self.shadows.waiting) & !self.occluded;
        add_light_samples(added, &self.shadows.contribution, &mut self.paths);
    }

    /// Draws every shaded vertex's continuation (in lanes) and plays roulette; the path goes on
    /// along it or ends.
    fn continue_paths(&mut self, settings: &RenderSettings) {
        let vertices = &mut self.vertices;
        for (lane, numbers) in self.numbers.iter().enumerate() {
            vertices.continuation_input.u[0][lane] = numbers.bsdf_direction.x;
            vertices.continuation_input.u[1][lane] = numbers.bsdf_direction.y;
        }
        draw_continuations(&vertices.continuation_input, &mut vertices.continuation);
        let roulette_u = std::array::from_fn(|lane| self.numbers[lane].roulette);
        let lights_sampled = settings.direct.samples_lights();
        go_on(&settings.roulette, lights_sampled, &roulette_u, &mut self.rays, &mut self.paths, vertices);
    }
}

/// Adds each lane's light sample `contribution` to its radiance and its light-sampling part
/// where its bit in `added` is set; a select in every lane, not a branch.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn add_light_samples(added: u32, contribution: &[[f32; LANES]; 3], paths: &mut Paths) {
    for lanes in [&mut paths.radiance, &mut paths.light_radiance] {
        for (sums, terms) in lanes.iter_mut().zip(contribution) {
            for lane in 0..LANES {
                let sum = sums[lane] + terms[lane];
                sums[lane] = if (added >> lane) & 1 != 0 { sum } else { sums[lane] };
            }
        }
    }
}

/// The camera ray and the empty estimate of each lane of `starts` that takes a new path, in
/// row `y`: `Camera::direction` in every lane, and a select.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn start_camera_paths(camera: &Camera, y: u32, starts: &Starts, rays: &mut RayLanes, paths: &mut Paths) {
    let eye = camera.eye();
    for lane in 0..LANES {
        let jitter = Vec2::new(starts.jitter[0][lane], starts.jitter[1][lane]);
        let direction = camera.direction(starts.x[lane], y, jitter);
        let starting = starts.starting[lane];
        let choose = |new: f32, old: f32| if starting { new } else { old };
        for axis in 0..3 {
            rays.origin[axis][lane] = choose(eye[axis], rays.origin[axis][lane]);
            rays.direction[axis][lane] = choose(direction[axis], rays.direction[axis][lane]);
            paths.throughput[axis][lane] = choose(1.0, paths.throughput[axis][lane]);
            paths.radiance[axis][lane] = choose(0.0, paths.radiance[axis][lane]);
            paths.light_radiance[axis][lane] = choose(0.0, paths.light_radiance[axis][lane]);
        }
        rays.t_max[lane] = choose(f32::INFINITY, rays.t_max[lane]);
    }
}

/// Traces the shadow rays of every set, gathered sixteen to a packet, and marks each set's
/// blocked lanes.
fn trace_shadow_rays(scene: &Scene, sets: &mut [LaneSet]) {
    let mut packet = RayLanes::default();
    let mut owners = [(0usize, 0usize); LANES];
    let mut count = 0;
    let mut occluded = [0u32; SETS];
    let trace = |packet: &RayLanes, owners: &[(usize, usize)], occluded: &mut [u32; SETS]| {
        let blocked = scene.occluded_lanes(packet, u32::MAX >> (32 - owners.len()));
        for (bit, &(set, lane)) in owners.iter().enumerate() {
            occluded[set] |= ((blocked >> bit) & 1) << lane;
        }
    };
    for (index, set) in sets.iter().enumerate() {
        let rays = &set.shadows.queries.rays;
        let mut used = set.shadow_rays();
        while used != 0 {
            let lane = used.trailing_zeros() as usize;
            used &= used - 1;
            for axis in 0..3 {
                packet.origin[axis][count] = rays.origin[axis][lane];
                packet.direction[axis][count] = rays.direction[axis][lane];
            }
            packet.t_max[count] = rays.t_max[lane];
            owners[count] = (index, lane);
            count += 1;
            if count == LANES {
                trace(&packet, &owners, &mut occluded);
                count = 0;
            }
        }
    }
    if count > 0 {
        trace(&packet, &owners[..count], &mut occluded);
    }
    for (set, occluded) in sets.iter_mut().zip(occluded) {
        set.occluded = occluded;
    }
}

/// What the lanes read of a triangle: its geometry, its albedo, and as an emitter its radiance,
/// normal and light-sampling density in area.
#[derive(Clone, Copy, Debug, Default)]
struct TriangleRecord {
    /// Its vertices.
    vertices: [Vec3; 3],
    /// Its unit geometric normal.
    normal: Vec3,
    /// Its Lambertian albedo.
    albedo: Rgb,
    /// Whether it emits.
    emits: bool,
    /// The radiance it emits (zero where it does not).
    radiance: Rgb,
    /// The emitter's normal, the side that emits.
    emitter_normal: Vec3,
    /// Whether light sampling can pick it: `Lights::pdf` is zero where not.
    picked: bool,
    /// The density in area with which light sampling picks a point on it,
    /// `Lights::pdf`'s probability over area.
    pdf_area: f32,
}

/// The triangles of `scene` as the lanes read them, under the light pick of `settings`.
fn triangle_records(scene: &Scene, settings: &RenderSettings, records: &mut Vec<TriangleRecord>) {
    records.clear();
    records.extend(scene.triangles().iter().map(|triangle| {
        let albedo = match scene.surfaces()[triangle.surface as usize].material {
            Material::Lambertian(lambertian) => lambertian.albedo,
            // Not served (`serves`): a path that met it would end there.
            _ => Rgb::ZERO,
        };
        TriangleRecord { vertices: triangle.vertices, normal: triangle.normal, albedo, ..TriangleRecord::default() }
    }));
    let lights = scene.lights();
    let distribution = lights.distribution(settings.light_pick);
    for (index, emitter) in lights.emitters().iter().enumerate() {
        let record = &mut records[emitter.triangle as usize];
        record.emits = true;
        record.radiance = emitter.radiance;
        record.emitter_normal = emitter.normal;
        if let Some(distribution) = distribution {
            record.picked = true;
            record.pdf_area = distribution.probability(index) / emitter.area;
        }
    }
}

/// `trace_path`'s loop at each live lane's hit, up to the vertex's numbers, in lanes: the ray
/// that escapes sees nothing (there is no environment), the emission found is counted with its
/// MIS weight (`Lights::emitted`, `Lights::pdf` and `emission_weight`, operation for operation),
/// and the path ends at the depth limit or on a black surface; otherwise the vertex is stored for
/// its light sample and continuation.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn arrive(settings: &RenderSettings, rays: &RayLanes, paths: &mut Paths, vertices: &mut Vertices) {
    let mut emitted = [[0.0; LANES]; 3];
    let mut emits = [false; LANES];
    let mut pdf_light = [0.0; LANES];
    for lane in 0..LANES {
        let wo = -vector_in(&rays.direction, lane);
        let barycentric = vector_in(&vertices.barycentric, lane);
        let [first, second, third] = &vertices.triangle_vertices;
        let triangle = [vector_in(first, lane), vector_in(second, lane), vector_in(third, lane)];
        let (point, point_error) = interpolate_with_error(&triangle, barycentric);
        let emitter_normal = vector_in(&vertices.emitter_normal, lane);
        let radiance =
            if emitter_normal.dot(wo) > 0.0 { vector_in(&vertices.emitter_radiance, lane) } else { Rgb::ZERO };
        set_vector(&mut emitted, lane, radiance);
        emits[lane] = vertices.found[lane] & vertices.emits[lane] & radiance.cmpne(Rgb::ZERO).any();
        let to_light = point - vector_in(&paths.came_point, lane);
        let distance_squared = to_light.length_squared();
        let cos_light = -to_light.dot(emitter_normal) / distance_squared.sqrt();
        let pdf = solid_angle_from_area_pdf(vertices.pdf_area[lane], distance_squared, cos_light);
        pdf_light[lane] = if vertices.picked[lane] & (cos_light > 0.0) { pdf } else { 0.0 };
        let input = &mut vertices.continuation_input;
        let [point_lanes, point_error_lanes, normal_lanes] = &mut input.surface;
        let normal = vector_in(normal_lanes, lane);
        let geometric = if normal.dot(wo) < 0.0 { -normal } else { normal };
        set_vector(&mut input.normal, lane, geometric);
        set_vector(point_lanes, lane, point);
        set_vector(point_error_lanes, lane, point_error);
    }
    let weight = match settings.direct {
        DirectStrategy::Light => [0.0; LANES],
        DirectStrategy::Brdf => [1.0; LANES],
        DirectStrategy::Mis => settings.mis.weight_lanes(&paths.came_pdf, &pdf_light),
    };
    for lane in 0..LANES {
        let weight = if paths.came_weighted[lane] { weight[lane] } else { 1.0 };
        let term = vector_in(&paths.throughput, lane) * vector_in(&emitted, lane) * weight;
        let radiance = vector_in(&paths.radiance, lane);
        set_vector(&mut paths.radiance, lane, if emits[lane] { radiance + term } else { radiance });
        let depth_limit = settings.max_depth != 0 && paths.depth[lane] >= settings.max_depth;
        // `Material::is_black` of a Lambertian.
        let black = vector_in(&vertices.albedo, lane) == Rgb::ZERO;
        let live = paths.live[lane];
        let shaded = live & vertices.found[lane] & !depth_limit & !black;
        vertices.shaded[lane] = shaded;
        paths.ends[lane] = live & !shaded;
    }
}

/// `trace_path`'s light sample at each shaded vertex, once drawn: the BRDF and cosine toward it,
/// its MIS weight and what it contributes; a lane whose sample contributes nothing waits for no
/// shadow ray. Every lane computes, and the conditions select (a plain loop over the lanes that
/// LLVM compiles to AVX-512 or AVX2 passes); what a lane that waits for nothing computes is never
/// read.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn weigh_light_samples(
    direct: DirectStrategy,
    mis: &MisWeighting,
    rays: &RayLanes,
    paths: &mut Paths,
    vertices: &Vertices,
    shadows: &mut Shadows,
) {
    let samples = &shadows.samples;
    let mut brdf = [[0.0; LANES]; 3];
    let mut cos_surface = [0.0; LANES];
    let mut pdf_continuation = [0.0; LANES];
    for lane in 0..LANES {
        let wo = -vector_in(&rays.direction, lane);
        let wi = vector_in(&samples.wi, lane);
        let geometric = vector_in(&vertices.continuation_input.normal, lane);
        // `ShadingFrame::scattering` of a flat vertex: f about the geometric normal, and its
        // cosine; and `ShadingFrame::pdf` of BRDF sampling there.
        let lambertian = Lambertian { albedo: vector_in(&vertices.albedo, lane) };
        let value = lambertian.eval(wo, wi, geometric);
        set_vector(&mut brdf, lane, value);
        cos_surface[lane] = wi.dot(geometric);
        pdf_continuation[lane] = lambertian.pdf(wo, wi, geometric);
        // `LightSamples::sample` gives a sample where its density is positive.
        let contributes = vertices.shaded[lane]
            & (samples.pdf[lane] > 0.0)
            & (cos_surface[lane] > 0.0)
            & value.cmpne(Rgb::ZERO).any();
        paths.rays[lane] += u32::from(contributes);
        shadows.waiting[lane] = contributes;
    }
    let weight = match direct {
        DirectStrategy::Mis => mis.weight_lanes(&samples.pdf, &pdf_continuation),
        _ => [1.0; LANES],
    };
    for lane in 0..LANES {
        let (radiance, pdf_light) = (vector_in(&samples.radiance, lane), samples.pdf[lane]);
        let contribution = vector_in(&paths.throughput, lane)
            * vector_in(&brdf, lane)
            * radiance
            * (cos_surface[lane] * weight[lane] / pdf_light);
        set_vector(&mut shadows.contribution, lane, contribution);
    }
}

/// The end of `trace_path`'s loop at each shaded vertex, its continuation drawn: the
/// throughput takes the albedo (a cosine-weighted draw's weight), roulette is played with the
/// numbers `roulette_u`, and the path's next ray is the continuation, or the path ends. Every
/// lane computes, and the conditions select.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn go_on(
    roulette: &Roulette,
    lights_sampled: bool,
    roulette_u: &[f32; LANES],
    rays: &mut RayLanes,
    paths: &mut Paths,
    vertices: &Vertices,
) {
    let continuation = &vertices.continuation;
    for (lane, &roulette_u) in roulette_u.iter().enumerate() {
        // No continuation where the draw is grazing, as where `Lambertian::sample` gives none.
        let pdf = continuation.pdf[lane];
        let throughput = vector_in(&paths.throughput, lane) * vector_in(&vertices.albedo, lane);
        let depth = paths.depth[lane] + 1;
        let rouletted = roulette.mode != RouletteMode::Off && depth > roulette.start_depth;
        let survival = match roulette.mode {
            RouletteMode::Fixed => roulette.survival_probability,
            _ => max_channel(throughput).min(0.95),
        };
        let survives = !rouletted | !(roulette_u >= survival);
        let goes_on = vertices.shaded[lane] & (pdf > 0.0) & (max_channel(throughput) > 0.0) & survives;
        let throughput = if rouletted { throughput / survival } else { throughput };
        if goes_on {
            set_vector(&mut paths.throughput, lane, throughput);
            paths.depth[lane] = depth;
            paths.came_weighted[lane] = lights_sampled;
            paths.came_pdf[lane] = pdf;
            for axis in 0..3 {
                paths.came_point[axis][lane] = vertices.continuation_input.surface[0][axis][lane];
                rays.origin[axis][lane] = continuation.origin[axis][lane];
                rays.direction[axis][lane] = continuation.wi[axis][lane];
            }
        }
        paths.ends[lane] |= vertices.shaded[lane] & !goes_on;
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scene_file::load_scene;

    fn bundled(name: &str) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes").join(name);
        load_scene(&path).unwrap_or_else(|error| panic!("{name}: {error}")).scene
    }

    /// With a ring smaller than the lanes, lanes wait for the oldest path again and again; every
    /// sample still reaches the film in order, and is `trace_path`'s bit for bit (unlimited depth
    /// without roulette, so that some paths outlive many others).
    #[test]
    fn a_full_ring_keeps_the_order_and_the_samples() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/cornell-box.toml");
        let loaded = load_scene(&path).expect("the Cornell box");
        let camera = loaded.scene.camera(&loaded.camera, 7, 3).expect("camera");
        let roulette = Roulette { mode: RouletteMode::Off, ..Roulette::default() };
        let settings = RenderSettings { max_depth: 0, roulette, ..RenderSettings::default() };
        let job = RenderJob { scene: &loaded.scene, camera, settings, seed: 5 };
        let fitted = settings.fit_to(loaded.scene.summary()).settings;
        assert!(serves(&loaded.scene, &fitted));
        // Four rings: smaller than one set, than the four sets, and as large as them.
        for ring in [4, 16, 32, 64] {
            let mut storage = Storage::with_ring(ring);
            for y in 0..3 {
                let (first_sample, samples) = (3, 5);
                let row = Row { y, first_sample, samples, paths: 7 * u64::from(samples) };
                let mut handed_on = Vec::new();
                storage.trace_row(&job, &fitted, &row, &mut |x, sample_index, path: &PathSample| {
                    handed_on.push((x, sample_index, *path));
                });
                let expected: Vec<_> = (0..7)
                    .flat_map(|x| (first_sample..first_sample + samples).map(move |index| (x, index)))
                    .map(|(x, index)| (x, index, job.sample_pixel(x, y, index)))
                    .collect();
                assert_eq!(handed_on.len(), expected.len(), "ring {ring}, row {y}");
                for (found, wanted) in handed_on.iter().zip(&expected) {
                    assert_eq!((found.0, found.1), (wanted.0, wanted.1), "ring {ring}, row {y}: the order");
                    let bits = |path: &PathSample| {
                        (
                            path.radiance.to_array().map(f32::to_bits),
                            path.light_radiance.to_array().map(f32::to_bits),
                            path.rays,
                        )
                    };
                    assert_eq!(
                        bits(&found.2),
                        bits(&wanted.2),
                        "ring {ring}, row {y}, pixel {} sample {}",
                        found.0,
                        found.1
                    );
                }
            }
        }
    }

    /// The lanes serve the Cornell box under the default settings (so `tests/wavefront.rs`, which
    /// holds the fast integrator to the reference there, holds the lanes to it), and leave to the
    /// wavefront what they do not compute: other materials, a sky, other continuation samplers.
    #[test]
    fn the_lanes_serve_flat_lambertian_scenes_lit_by_triangles_only() {
        let settings = |scene: &Scene, settings: RenderSettings| settings.fit_to(scene.summary()).settings;
        let cornell = bundled("cornell-box.toml");
        assert!(serves(&cornell, &settings(&cornell, RenderSettings::default())));
        for indirect in [IndirectStrategy::Cosine, IndirectStrategy::Uniform] {
            let other = settings(&cornell, RenderSettings { indirect, ..RenderSettings::default() });
            assert!(!serves(&cornell, &other), "{indirect:?}");
        }
        for (name, why) in
            [("veach-mis.toml", "Phong surfaces"), ("cornell-box-ggx.toml", "a GGX floor"), ("sun-sky.toml", "a sky")]
        {
            let scene = bundled(name);
            assert!(!serves(&scene, &settings(&scene, RenderSettings::default())), "{name}: {why}");
        }
    }
}
