//! `pathlab bench-rays` and `pathlab bench-load`: ray throughput of the renderer's acceleration
//! structure on deterministic rays (for comparison with Embree on the very same rays,
//! `bench/compare_embree.py`), and the time to load a mesh, phase by phase.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use glam::Vec3;
use pathlab_render::bvh::{Bvh, BvhBuildParams};
use pathlab_render::frame::Frame;
use pathlab_render::obj::load_obj;
use pathlab_render::offset::offset_ray_origin;
use pathlab_render::sampler::SampleStream;
use pathlab_render::sampling::sample_cosine_hemisphere;
use pathlab_render::scene::Scene;
use rayon::prelude::*;

use crate::args::{thread_pool, SceneArgs};

/// Which rays to trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RayKind {
    /// Coherent primary rays, one per pixel of an image of about --count pixels, in scanline order.
    Camera,
    /// Incoherent rays: cosine-distributed from the first hits of camera rays, origins offset by
    /// the hit point's rounding-error bound.
    Diffuse,
}

/// obvhs's build presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BuildPreset {
    /// `BvhBuildParams::fastest_build`.
    Fastest,
    /// `BvhBuildParams::very_fast_build`.
    VeryFast,
    /// `BvhBuildParams::fast_build`.
    Fast,
    /// `BvhBuildParams::medium_build`.
    Medium,
    /// `BvhBuildParams::slow_build`.
    Slow,
}

impl BuildPreset {
    fn params(self) -> BvhBuildParams {
        match self {
            Self::Fastest => BvhBuildParams::fastest_build(),
            Self::VeryFast => BvhBuildParams::very_fast_build(),
            Self::Fast => BvhBuildParams::fast_build(),
            Self::Medium => BvhBuildParams::medium_build(),
            Self::Slow => BvhBuildParams::slow_build(),
        }
    }
}

/// Arguments of `pathlab bench-rays`.
#[derive(Args, Debug)]
pub struct BenchRaysArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Which rays.
    #[arg(long, value_enum, default_value_t = RayKind::Camera)]
    kind: RayKind,
    /// Number of rays.
    #[arg(long, default_value_t = 1 << 20)]
    count: usize,
    /// Thread counts to time, comma separated; 0 uses every core.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Timed runs per query and thread count; the median is reported.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Seed of the pixel jitter and the diffuse directions.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Time obvhs's BVH built with these parameters [default: the renderer's, `Bvh::build`].
    #[arg(long, value_enum)]
    build: Option<BuildPreset>,
    /// Write the scene-space triangles, the rays and pathlab's answers to this file
    /// (format in `bench/compare_embree.py`).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

/// One ray of the benchmark, in scene space, with a unit direction.
#[derive(Clone, Copy, Debug)]
struct BenchRay {
    origin: Vec3,
    direction: Vec3,
    t_max: f32,
}

/// Runs `pathlab bench-rays`.
pub fn run(args: &BenchRaysArgs) -> Result<()> {
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let (loaded, camera_spec, width, height) = args.scene.load()?;
    let scene = &loaded.scene;
    let vertices: Vec<[Vec3; 3]> = scene.triangles().iter().map(|triangle| triangle.vertices).collect();
    let start = Instant::now();
    let bvh = match args.build {
        Some(preset) => Bvh::build_with_params(&vertices, preset.params()),
        None => Bvh::build(&vertices),
    };
    let build_seconds = start.elapsed().as_secs_f64();

    // An image of about `count` pixels with the scene's aspect ratio.
    let aspect = width as f64 / height as f64;
    let rows = ((args.count as f64 / aspect).sqrt().round() as u32).max(1);
    let columns = (args.count as u32).div_ceil(rows).max(1);
    let camera = scene.camera(&camera_spec, columns, rows)?;
    let rays = match args.kind {
        RayKind::Camera => camera_rays(&camera, args.seed, 0, args.count),
        RayKind::Diffuse => diffuse_rays(scene, &camera, args.seed, args.count)?,
    };

    // Untimed reference pass: the answers (also the warm-up).
    let closest: Vec<Option<(u32, f32)>> = rays
        .par_iter()
        .map(|ray| bvh.closest_hit(ray.origin, ray.direction, ray.t_max).map(|hit| (hit.triangle, hit.hit.t)))
        .collect();
    let occluded: Vec<bool> = rays.par_iter().map(|ray| bvh.occluded(ray.origin, ray.direction, ray.t_max)).collect();
    let hits = closest.iter().filter(|hit| hit.is_some()).count();
    let occluded_count = occluded.iter().filter(|&&occluded| occluded).count();

    let mut timings = Vec::new();
    for &threads in &args.threads {
        let pool = thread_pool(threads)?;
        let closest_rate = median_rate(args.runs, rays.len(), || {
            pool.install(|| {
                rays.par_chunks(256)
                    .map(|chunk| {
                        chunk
                            .iter()
                            .filter(|ray| bvh.closest_hit(ray.origin, ray.direction, ray.t_max).is_some())
                            .count()
                    })
                    .sum::<usize>()
            })
        });
        let occluded_rate = median_rate(args.runs, rays.len(), || {
            pool.install(|| {
                rays.par_chunks(256)
                    .map(|chunk| chunk.iter().filter(|ray| bvh.occluded(ray.origin, ray.direction, ray.t_max)).count())
                    .sum::<usize>()
            })
        });
        timings.push((pool.current_num_threads(), closest_rate, occluded_rate));
    }

    if let Some(path) = &args.dump {
        write_dump(path, scene, &rays, &closest, &occluded)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }

    let kind = match args.kind {
        RayKind::Camera => "camera",
        RayKind::Diffuse => "diffuse",
    };
    let build = args.build.map_or("default".to_string(), |preset| format!("{preset:?}"));
    if args.json {
        let results: Vec<_> = timings
            .iter()
            .map(|(threads, closest_rate, occluded_rate)| {
                serde_json::json!({
                    "threads": threads,
                    "closest_rays_per_second": closest_rate,
                    "occluded_rays_per_second": occluded_rate,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "scene": loaded.path, "kind": kind, "rays": rays.len(), "runs": args.runs.max(1),
                "triangles": vertices.len(), "build": build, "build_seconds": build_seconds,
                "scene_scale": scene.transform().scale,
                "hits": hits, "occluded": occluded_count, "results": results,
            })
        );
    } else {
        println!(
            "{}: {} triangles, build {} {:.3} s; {} {kind} rays ({} hit, {} occluded); median of {} runs:",
            loaded.path.display(),
            vertices.len(),
            build,
            build_seconds,
            rays.len(),
            hits,
            occluded_count,
            args.runs.max(1)
        );
        for (threads, closest_rate, occluded_rate) in &timings {
            println!(
                "  {threads} threads: closest hit {:.3} M rays/s, occlusion {:.3} M rays/s",
                closest_rate / 1e6,
                occluded_rate / 1e6
            );
        }
    }
    Ok(())
}

/// Rays per second of `trace` (which traces all `rays` rays), median of `runs` runs.
fn median_rate(runs: usize, rays: usize, mut trace: impl FnMut() -> usize) -> f64 {
    let mut rates: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(trace());
            rays as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}

/// Primary rays through the pixels of `camera` in scanline order, jittered by sample `sample`.
fn camera_rays(camera: &pathlab_render::camera::Camera, seed: u64, sample: u64, count: usize) -> Vec<BenchRay> {
    let (width, height) = (camera.width(), camera.height());
    (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .take(count)
        .map(|(x, y)| {
            let pixel = u64::from(y) * u64::from(width) + u64::from(x);
            let jitter = SampleStream::new(seed, pixel, sample).next_2d();
            BenchRay { origin: camera.eye(), direction: camera.direction(x, y, jitter), t_max: f32::INFINITY }
        })
        .collect()
}

/// Cosine-distributed rays leaving the first hits of camera rays, on the side the camera ray
/// came from; as many rounds of camera rays as it takes to find `count` hits.
fn diffuse_rays(
    scene: &Scene,
    camera: &pathlab_render::camera::Camera,
    seed: u64,
    count: usize,
) -> Result<Vec<BenchRay>> {
    let mut rays = Vec::with_capacity(count);
    for round in 0..64u64 {
        let primary = camera_rays(camera, seed, 2 * round, count);
        let found: Vec<Option<BenchRay>> = primary
            .par_iter()
            .enumerate()
            .map(|(index, ray)| {
                let hit = scene.intersect(ray.origin, ray.direction)?;
                let normal = if hit.normal.dot(ray.direction) < 0.0 { hit.normal } else { -hit.normal };
                let u = SampleStream::new(seed, index as u64, 2 * round + 1).next_2d();
                let direction = Frame::from_normal(normal).world_from_local(sample_cosine_hemisphere(u)).normalize();
                // Where the hit point is exact (an axis-aligned wall) the offset is zero and the
                // origin lies on the surface: pathlab's t > 0 excludes that surface, Embree's
                // t >= tnear = 0 does not (embreex sets no tnear). Two more ulps of the largest
                // coordinate along the normal keep both on the same side.
                let offset = offset_ray_origin(hit.point, hit.point_error, normal, direction);
                let origin = offset + normal * (2.0 * f32::EPSILON * offset.abs().max_element());
                Some(BenchRay { origin, direction, t_max: f32::INFINITY })
            })
            .collect();
        rays.extend(found.into_iter().flatten().take(count - rays.len()));
        if rays.len() == count {
            return Ok(rays);
        }
    }
    bail!("camera rays hit the scene too rarely to make {count} diffuse rays")
}

/// The dump: little-endian, magic `PLRAYS01`, u64 triangle count T, u64 ray count R, f64 scene
/// scale; T x 9 f32 scene-space vertices; R x 7 f32 (origin, unit direction, t_max); R x i32
/// closest triangle (-1: miss); R x f32 its distance (infinity: miss); R x u8 occluded.
fn write_dump(
    path: &Path,
    scene: &Scene,
    rays: &[BenchRay],
    closest: &[Option<(u32, f32)>],
    occluded: &[bool],
) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    out.write_all(b"PLRAYS01")?;
    out.write_all(&(scene.triangles().len() as u64).to_le_bytes())?;
    out.write_all(&(rays.len() as u64).to_le_bytes())?;
    out.write_all(&scene.transform().scale.to_le_bytes())?;
    for triangle in scene.triangles() {
        for value in triangle.vertices.iter().flat_map(|vertex| vertex.to_array()) {
            out.write_all(&value.to_le_bytes())?;
        }
    }
    for ray in rays {
        for value in ray.origin.to_array().into_iter().chain(ray.direction.to_array()).chain([ray.t_max]) {
            out.write_all(&value.to_le_bytes())?;
        }
    }
    for hit in closest {
        out.write_all(&hit.map_or(-1, |(triangle, _)| triangle as i32).to_le_bytes())?;
    }
    for hit in closest {
        out.write_all(&hit.map_or(f32::INFINITY, |(_, t)| t).to_le_bytes())?;
    }
    for &blocked in occluded {
        out.write_all(&[u8::from(blocked)])?;
    }
    out.flush()?;
    Ok(())
}

/// Arguments of `pathlab bench-load`.
#[derive(Args, Debug)]
pub struct BenchLoadArgs {
    /// A bare OBJ file.
    mesh: PathBuf,
    /// Timed runs; the median of each phase is reported.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// obvhs build parameters for the separately timed build phase.
    #[arg(long, value_enum)]
    build: Option<BuildPreset>,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `pathlab bench-load`: parse (OBJ and MTL), scene assembly (materials, normalisation,
/// lights and the BVH), and the BVH build alone on the same triangles.
pub fn run_load(args: &BenchLoadArgs) -> Result<()> {
    let is_obj = args.mesh.extension().is_some_and(|extension| extension.eq_ignore_ascii_case("obj"));
    if !is_obj {
        anyhow::bail!(
            "{}: bench-load times a bare OBJ mesh (parse, scene, BVH build); for a scene file, pass the OBJ it names",
            args.mesh.display()
        );
    }
    let mut parse = Vec::new();
    let mut assemble = Vec::new();
    let mut build = Vec::new();
    let mut triangles = 0;
    for _ in 0..args.runs.max(1) {
        let start = Instant::now();
        let mesh = load_obj(&args.mesh).with_context(|| format!("cannot load {}", args.mesh.display()))?;
        parse.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        let scene = Scene::from_mesh(mesh)?;
        assemble.push(start.elapsed().as_secs_f64());
        let vertices: Vec<[Vec3; 3]> = scene.triangles().iter().map(|triangle| triangle.vertices).collect();
        triangles = vertices.len();
        let start = Instant::now();
        let bvh = match args.build {
            Some(preset) => Bvh::build_with_params(&vertices, preset.params()),
            None => Bvh::build(&vertices),
        };
        build.push(start.elapsed().as_secs_f64());
        drop(std::hint::black_box(bvh));
    }
    let median = |values: &mut Vec<f64>| {
        values.sort_by(f64::total_cmp);
        values[values.len() / 2]
    };
    let (parse, assemble, build) = (median(&mut parse), median(&mut assemble), median(&mut build));
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "mesh": args.mesh, "triangles": triangles, "runs": args.runs.max(1),
                "parse_seconds": parse, "scene_seconds": assemble, "build_seconds": build,
                "load_seconds": parse + assemble,
            })
        );
    } else {
        println!(
            "{}: {triangles} triangles, median of {} runs: parse {parse:.3} s, scene (normalise, lights, BVH) \
             {assemble:.3} s, of which BVH build alone {build:.3} s; load total {:.3} s",
            args.mesh.display(),
            args.runs.max(1),
            parse + assemble
        );
    }
    Ok(())
}
