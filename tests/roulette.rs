//! Russian roulette against closed forms, beyond the grey furnace: coloured throughput, several
//! start depths (`--rr-depth`), fixed and throughput-driven survival, with and without a depth
//! limit; and the number of rays it lets through, which pins when roulette starts and which
//! survival probability it uses (an unbiased roulette with the wrong probability passes every
//! radiance test).
//!
//! Scene: a closed box whose faces all have Lambertian albedo a (per channel) and emission E.
//! - Radiance: E / (1 - a) per channel, or E (1 - a^D) / (1 - a) with depth limit D.
//! - Rays per path with BRDF-only direct light (no shadow rays) and roulette from start depth d:
//!   the first d segments always, then N more. Fixed survival p: P(N >= k) = p^k, so
//!   E N = p / (1 - p), Var N = p / (1 - p)^2. Throughput survival min(max channel, 0.95): the
//!   first roulette sees throughput a^d and survives with q = min(a_max^d, 0.95); dividing by q
//!   renormalises the largest channel to 1, so each later bounce survives with a_max, and
//!   N = B (1 + G), B ~ Bernoulli(q), P(G >= k) = a_max^k: E N = q / (1 - a_max),
//!   E N^2 = q (1 + a_max) / (1 - a_max)^2. With a_max^d > 0.95 the cap holds forever (the
//!   throughput only grows), and N is geometric with p = 0.95.
//!
//! Every test is a z-test (radiance: the film's own variance; ray counts: the closed-form
//! variance above) at family-wise level 1e-3 over all tests of this file (Sidak); fixed seeds.

mod common;

use glam::Vec3;
use pathlab_render::camera::CameraSpec;
use pathlab_render::film::Film;
use pathlab_render::obj::load_obj;
use pathlab_render::render::RenderJob;
use pathlab_render::scene::Scene;
use pathlab_render::settings::{RenderSettings, Roulette};
use pathlab_render::strategy::{DirectStrategy, RouletteMode};

const SIZE: u32 = 16;
const EMISSION: [f32; 3] = [0.2, 0.3, 0.4];
/// Radiance tests (3 channels each) and ray-count tests in this file, for the Sidak correction.
const RADIANCE_TESTS: usize = 3 * (3 * 3 + 2);
const RAY_TESTS: usize = 3 * 3 + 1;

fn threshold() -> f64 {
    common::sidak_z(1e-3, RADIANCE_TESTS + RAY_TESTS)
}

fn furnace(name: &str, albedo: [f32; 3]) -> (Scene, CameraSpec) {
    let [ar, ag, ab] = albedo;
    let [er, eg, eb] = EMISSION;
    let mtl = format!("newmtl furnace\nKd {ar} {ag} {ab}\nKe {er} {eg} {eb}\n");
    let obj = common::inward_box(Vec3::splat(-1.0), Vec3::splat(1.0), "furnace");
    let path = common::write_scene(name, &obj, &mtl);
    let scene = Scene::from_mesh(load_obj(&path).expect("furnace parses")).expect("furnace builds");
    let camera =
        CameraSpec { eye: [0.1, 0.2, 0.5], target: [0.3, -0.1, -1.0], up: [0.0, 1.0, 0.0], fov_y_degrees: 100.0 };
    (scene, camera)
}

fn roulettes() -> Vec<Roulette> {
    let mut all = Vec::new();
    for start_depth in [1, 2, 5] {
        for (mode, survival_probability) in
            [(RouletteMode::Fixed, 0.6), (RouletteMode::Fixed, 0.9), (RouletteMode::Throughput, 0.8)]
        {
            all.push(Roulette { mode, start_depth, survival_probability });
        }
    }
    all
}

fn assert_radiance(film: &Film, expected: [f64; 3], label: &str) {
    assert_eq!(film.nonfinite_count(), 0, "{label}");
    for (channel, expected) in expected.into_iter().enumerate() {
        let (mean, variance) = common::region_mean(film, common::all_pixels(SIZE, SIZE), channel);
        let z = (mean - expected) / variance.sqrt();
        assert!(z.abs() < threshold(), "{label}: channel {channel}: {mean} against {expected}, z {z:.2}");
    }
}

#[test]
fn coloured_furnace_with_every_roulette_gives_emission_over_one_minus_albedo() {
    let albedo = [0.8, 0.5, 0.2];
    let (scene, camera) = furnace("roulette-coloured", albedo);
    let expected = [0, 1, 2].map(|channel| f64::from(EMISSION[channel]) / (1.0 - f64::from(albedo[channel])));
    for roulette in roulettes() {
        let settings = RenderSettings { roulette, ..RenderSettings::default() };
        let film = common::render(&scene, &camera, (SIZE, SIZE), settings, 32, 31);
        assert_radiance(&film, expected, &format!("{roulette:?}"));
    }
    // Roulette and a depth limit together: the truncated series E (1 - a^D) / (1 - a).
    for (mode, start_depth) in [(RouletteMode::Fixed, 2), (RouletteMode::Throughput, 1)] {
        let max_depth = 4;
        let roulette = Roulette { mode, start_depth, survival_probability: 0.7 };
        let settings = RenderSettings { max_depth, roulette, ..RenderSettings::default() };
        let film = common::render(&scene, &camera, (SIZE, SIZE), settings, 32, 37);
        let expected = [0, 1, 2].map(|channel| {
            let a = f64::from(albedo[channel]);
            f64::from(EMISSION[channel]) * (1.0 - a.powi(max_depth as i32)) / (1.0 - a)
        });
        assert_radiance(&film, expected, &format!("{roulette:?} with max depth {max_depth}"));
    }
}

/// Total rays of a pass of `spp` samples per pixel with BRDF-only direct light.
fn rays(scene: &Scene, camera: &CameraSpec, roulette: Roulette, spp: u32) -> (u64, u64) {
    let settings = RenderSettings { direct: DirectStrategy::Brdf, roulette, ..RenderSettings::default() };
    let camera = scene.camera(camera, SIZE, SIZE).expect("camera");
    let job = RenderJob { scene, camera, settings, seed: 41 };
    let mut film = Film::new(SIZE, SIZE);
    let pass = job.render_pass(&mut film, spp);
    (pass.rays, pass.samples)
}

fn assert_ray_count(rays: u64, samples: u64, mean_per_path: f64, variance_per_path: f64, label: &str) {
    let count = samples as f64;
    let z = (rays as f64 - count * mean_per_path) / (count * variance_per_path).sqrt();
    assert!(
        z.abs() < threshold(),
        "{label}: {:.4} rays per path against {mean_per_path:.4}, z {z:.2}",
        rays as f64 / count
    );
}

#[test]
fn roulette_starts_at_its_depth_and_survives_with_its_probability() {
    let albedo = [0.8f32, 0.5, 0.2];
    let (scene, camera) = furnace("roulette-rays", albedo);
    let a_max = f64::from(albedo[0]);
    for roulette in roulettes() {
        let (rays, samples) = rays(&scene, &camera, roulette, 16);
        let d = f64::from(roulette.start_depth);
        let (mean, variance) = match roulette.mode {
            RouletteMode::Fixed => {
                let p = f64::from(roulette.survival_probability);
                (p / (1.0 - p), p / (1.0 - p).powi(2))
            }
            _ => {
                let q = a_max.powf(d).min(0.95);
                let mean = q / (1.0 - a_max);
                (mean, q * (1.0 + a_max) / (1.0 - a_max).powi(2) - mean * mean)
            }
        };
        assert_ray_count(rays, samples, d + mean, variance, &format!("{roulette:?}"));
    }
    // A throughput that never falls below 0.95: the cap is the survival probability throughout.
    let (scene, camera) = furnace("roulette-cap", [0.99, 0.5, 0.2]);
    let roulette = Roulette { mode: RouletteMode::Throughput, start_depth: 1, survival_probability: 0.8 };
    let (rays, samples) = rays(&scene, &camera, roulette, 16);
    assert_ray_count(rays, samples, 1.0 + 0.95 / 0.05, 0.95 / 0.05f64.powi(2), "survival capped at 0.95");
}

#[test]
fn a_path_whose_throughput_underflows_to_zero_ends() {
    // Without roulette, a depth limit of 400 in a furnace of albedo 1/2: the throughput halves
    // at each bounce and is zero in f32 after about 150 (2^-149 is the least subnormal), and a
    // path that can carry nothing more traces no more rays.
    let (scene, camera) = furnace("underflow", [0.5; 3]);
    let settings = RenderSettings {
        direct: DirectStrategy::Brdf,
        max_depth: 400,
        roulette: Roulette { mode: RouletteMode::Off, ..Roulette::default() },
        ..RenderSettings::default()
    };
    let camera = scene.camera(&camera, 4, 4).expect("camera");
    let job = RenderJob { scene: &scene, camera, settings, seed: 3 };
    let pass = job.render_pass(&mut Film::new(4, 4), 2);
    let rays_per_path = pass.rays as f64 / pass.samples as f64;
    assert!((140.0..=160.0).contains(&rays_per_path), "{rays_per_path} rays per path");
}
