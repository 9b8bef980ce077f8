//! Direct light from a square emitter above a diffuse plane against Lambert's closed form for
//! the irradiance from a polygon of uniform radiance L (Lambert 1760; Arvo 1995, eq. 1):
//! E(p) = L/2 sum_i Theta_i (n . Gamma_i), with Theta_i the angle subtended by edge i and Gamma_i
//! the unit normal of the plane through p and that edge. Outgoing radiance is albedo / pi E.
//!
//! With max depth 2 only direct light reaches the camera, so every `--direct` choice and every
//! heuristic must reproduce it. Per pixel, the expected value is the closed form averaged over the
//! pixel (a 6x6 midpoint rule; its error is far below the noise). Pixels are tested in 4x4
//! blocks, so that even BRDF sampling, which finds the small light rarely, has enough hits per
//! block for the normal approximation: z = (block mean - expected) / standard error from the
//! film's own variance. Assertions at family-wise level 1e-3 (Sidak over every block of every
//! configuration), plus a two-sided bound on the sum of z^2 of each configuration, which is
//! chi-square with one degree of freedom per block (family-wise level 1e-3 over the
//! configurations).

mod common;

use common::lambert;
use glam::Vec3;
use pathlab_render::camera::CameraSpec;
use pathlab_render::film::Film;
use pathlab_render::heuristic::{Heuristic, MisWeighting};
use pathlab_render::obj::load_obj;
use pathlab_render::render::RenderJob;
use pathlab_render::scene::Scene;
use pathlab_render::settings::{RenderSettings, Roulette};
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

const SIZE: (u32, u32) = (24, 16);

/// The lambert scene, written and loaded once: the tests of this file run in parallel and would
/// otherwise rewrite its files under each other.
fn lambert_scene() -> &'static (Scene, CameraSpec) {
    static SCENE: std::sync::OnceLock<(Scene, CameraSpec)> = std::sync::OnceLock::new();
    SCENE.get_or_init(lambert::scene)
}

#[test]
fn direct_light_matches_lamberts_polygon_formula_for_every_strategy_and_heuristic() {
    let (scene, camera_spec) = lambert_scene();
    let expected = lambert::exact_image(camera_spec, SIZE);
    assert!(expected.iter().all(Option::is_some), "every pixel sees the plane");
    let blocks: Vec<Vec<usize>> = (0..SIZE.1 / 4)
        .flat_map(|block_y| (0..SIZE.0 / 4).map(move |block_x| (block_x, block_y)))
        .map(|(block_x, block_y)| {
            (0..16).map(|k| ((block_y * 4 + k / 4) * SIZE.0 + block_x * 4 + k % 4) as usize).collect()
        })
        .collect();

    let mut configurations = vec![(DirectStrategy::Light, Heuristic::Power), (DirectStrategy::Brdf, Heuristic::Power)];
    configurations.extend(Heuristic::ALL.map(|heuristic| (DirectStrategy::Mis, heuristic)));
    let threshold = common::sidak_z(1e-3, configurations.len() * blocks.len() * 2);
    // The sums of z^2: family-wise level 1e-3 over the configurations (Sidak).
    let sum_alpha = pathlab_testkit::stats::sidak_alpha(1e-3, configurations.len() * 2);
    for (direct, heuristic) in configurations {
        for indirect in [IndirectStrategy::Brdf, IndirectStrategy::Uniform] {
            let settings = RenderSettings {
                direct,
                indirect,
                mis: MisWeighting { heuristic, ..MisWeighting::default() },
                light_pick: LightPick::Area,
                max_depth: 2,
                roulette: Roulette { mode: RouletteMode::Off, ..Roulette::default() },
                ..RenderSettings::default()
            };
            let film = common::render(scene, camera_spec, SIZE, settings, 1024, 11);
            assert_eq!(film.nonfinite_count(), 0);
            let mut sum_of_squares = 0.0;
            for block in &blocks {
                let count = block.len() as f64;
                let expected_mean = block.iter().map(|&index| expected[index].unwrap_or(0.0)).sum::<f64>() / count;
                let film_mean = block.iter().map(|&index| film.pixels()[index].mean()[0]).sum::<f64>() / count;
                let variance = block.iter().map(|&index| film.pixels()[index].variance_of_mean()[0]).sum::<f64>()
                    / (count * count);
                let z = (film_mean - expected_mean) / variance.sqrt();
                assert!(
                    z.abs() < threshold,
                    "{}: block at {}: {film_mean} against {expected_mean}, z {z:.2}",
                    settings.label(),
                    block[0]
                );
                sum_of_squares += z * z;
            }
            // Chi-square with one degree of freedom per block (disjoint blocks are independent),
            // two-sided: a bias shared by all blocks shows above, a variance the film
            // overestimates everywhere shows below.
            let (low, high) = common::chi_square_interval(sum_alpha, blocks.len() as f64);
            assert!(
                (low..=high).contains(&sum_of_squares),
                "{}: sum of z^2 = {sum_of_squares:.1} over {} blocks, outside [{low:.1}, {high:.1}]",
                settings.label(),
                blocks.len()
            );
        }
    }
}

#[test]
fn the_light_share_is_all_of_direct_light_under_light_sampling_and_none_under_brdf_sampling() {
    // The camera sees only the plane and depth 2 keeps direct light alone: light sampling
    // carries every bit of it, BRDF sampling none, MIS most of it on this small light, but not all.
    let (scene, camera_spec) = lambert_scene();
    let size = (8, 8);
    let share = |direct| {
        let settings = RenderSettings {
            direct,
            max_depth: 2,
            roulette: Roulette { mode: RouletteMode::Off, ..Roulette::default() },
            ..RenderSettings::default()
        };
        let film = common::render(scene, camera_spec, size, settings, 16, 3);
        film.pixels().iter().map(|pixel| pixel.light_share()).collect::<Vec<f64>>()
    };
    // Every pixel is lit by light sampling (a black pixel would have share 0).
    assert!(share(DirectStrategy::Light).iter().all(|share| (share - 1.0).abs() < 1e-5));
    assert!(share(DirectStrategy::Brdf).iter().all(|&share| share == 0.0));
    let mis = share(DirectStrategy::Mis);
    let mean = mis.iter().sum::<f64>() / mis.len() as f64;
    assert!(mean > 0.5 && mean < 1.0, "MIS light share {mean}");
}

/// Rays per path of a pass of `direct` at depth 2 over `scene` seen by `camera`.
fn rays_per_path(scene: &Scene, camera: &CameraSpec, direct: DirectStrategy) -> f64 {
    let size = (8, 8);
    let settings = RenderSettings {
        direct,
        max_depth: 2,
        roulette: Roulette { mode: RouletteMode::Off, ..Roulette::default() },
        ..RenderSettings::default()
    };
    let camera = scene.camera(camera, size.0, size.1).expect("valid camera");
    let job = RenderJob { scene, camera, settings, seed: 5 };
    let pass = job.render_pass(&mut Film::new(size.0, size.1), 8);
    pass.rays as f64 / pass.samples as f64
}

#[test]
fn a_path_traces_a_shadow_ray_only_where_light_sampling_can_contribute() {
    // On the Lambertian plane every point sees the front of the light: a path is the camera
    // ray, one shadow ray with light sampling or MIS, and the continuation (cosine sampling
    // always finds one), exactly.
    let (scene, camera) = lambert_scene();
    for (direct, rays) in [(DirectStrategy::Light, 3.0), (DirectStrategy::Mis, 3.0), (DirectStrategy::Brdf, 2.0)] {
        assert_eq!(rays_per_path(scene, camera, direct), rays, "{direct:?}");
    }
    // A Phong plane of exponent 10^6 without a diffuse lobe reflects nothing toward the light
    // (its mirror directions miss it by many lobe widths): no shadow ray, and at most one
    // continuation, which a lobe sample below the surface may not give.
    let obj = common::quad(lambert::light_corners(), "light")
        + &common::quad(
            [
                Vec3::new(-8.0, 0.0, -8.0),
                Vec3::new(-8.0, 0.0, 8.0),
                Vec3::new(8.0, 0.0, 8.0),
                Vec3::new(8.0, 0.0, -8.0),
            ],
            "glossy",
        );
    let mtl = "newmtl light\nKd 0 0 0\nKe 3 3 3\nnewmtl glossy\nKd 0 0 0\nKs 1 1 1\nNs 1000000\n";
    let path = common::write_scene("shadow-rays-glossy", &obj, mtl);
    let glossy = Scene::from_mesh(load_obj(&path).expect("parses")).expect("builds");
    let rays = rays_per_path(&glossy, camera, DirectStrategy::Light);
    assert!((1.0..=2.0).contains(&rays), "{rays} rays per path");
}
