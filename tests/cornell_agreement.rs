//! All strategy combinations agree on the Cornell box within their own error bars, and a render
//! does not depend on the thread count or on how its samples are split into passes.
//!
//! Agreement: the image is cut into 4x4 blocks; for every configuration, block and channel,
//! z = (mean - reference mean) / sqrt(var + var_reference), variances from the films themselves,
//! against MIS with the power heuristic. Family-wise level 1e-3 with the Sidak correction over
//! all those tests; fixed seeds.

mod common;

use pathlab_render::film::Film;
use pathlab_render::heuristic::{Heuristic, MisWeighting};
use pathlab_render::render::RenderJob;
use pathlab_render::scene_file::{load_scene, LoadedScene};
use pathlab_render::settings::RenderSettings;
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick};

const SIZE: u32 = 32;
const BLOCKS: u32 = 4;

fn cornell_box() -> LoadedScene {
    load_scene(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/cornell-box.toml"))
        .expect("bundled scene loads")
}

fn block_statistics(film: &Film) -> Vec<(f64, f64)> {
    let size = SIZE / BLOCKS;
    let mut statistics = Vec::new();
    for block_y in 0..BLOCKS {
        for block_x in 0..BLOCKS {
            for channel in 0..3 {
                let pixels = (0..size * size).map(|k| (block_x * size + k % size, block_y * size + k / size));
                statistics.push(common::region_mean(film, pixels, channel));
            }
        }
    }
    statistics
}

#[test]
fn every_strategy_combination_agrees_on_the_cornell_box() {
    let loaded = cornell_box();
    let render = |settings: RenderSettings, spp: u32| {
        common::render(&loaded.scene, &loaded.camera, (SIZE, SIZE), settings, spp, 5)
    };
    let reference_settings = RenderSettings::default();
    let reference = block_statistics(&render(reference_settings, 256));

    let mut configurations = Vec::new();
    for direct in DirectStrategy::ALL {
        for indirect in IndirectStrategy::ALL {
            let heuristics: &[Heuristic] =
                if direct == DirectStrategy::Mis { &Heuristic::ALL } else { &[Heuristic::Power] };
            for &heuristic in heuristics {
                for light_pick in LightPick::ALL {
                    if light_pick == LightPick::Area && !direct.samples_lights() {
                        continue;
                    }
                    configurations.push(RenderSettings {
                        direct,
                        indirect,
                        mis: MisWeighting { heuristic, ..MisWeighting::default() },
                        light_pick,
                        ..RenderSettings::default()
                    });
                }
            }
        }
    }
    let threshold = common::sidak_z(1e-3, configurations.len() * reference.len());
    let mut sum_of_squares = 0.0;
    for settings in &configurations {
        // BRDF-only direct light finds the small light rarely: give it more samples.
        let spp = if settings.direct == DirectStrategy::Brdf { 256 } else { 64 };
        let film = render(*settings, spp);
        assert_eq!(film.nonfinite_count(), 0, "{}", settings.label());
        for (index, ((mean, variance), (reference_mean, reference_variance))) in
            block_statistics(&film).into_iter().zip(&reference).enumerate()
        {
            let z = (mean - reference_mean) / (variance + reference_variance).sqrt();
            assert!(
                z.abs() < threshold,
                "{}: block {index}: {mean} against {reference_mean}, z {z:.2}",
                settings.label()
            );
            sum_of_squares += z * z;
        }
    }
    // The reference is shared, so the z's are correlated; the sum still has mean n (n tests).
    let n = (configurations.len() * reference.len()) as f64;
    assert!(sum_of_squares < 2.0 * n, "sum of z^2 = {sum_of_squares:.0} over {n} tests");
}

#[test]
fn renders_are_identical_across_thread_counts_and_pass_splits() {
    let loaded = cornell_box();
    let camera = loaded.scene.camera(&loaded.camera, 24, 20).expect("camera");
    let job = RenderJob { scene: &loaded.scene, camera, settings: RenderSettings::default(), seed: 9 };
    let render_with = |threads: usize, passes: &[u32]| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        let mut film = Film::new(24, 20);
        for &samples in passes {
            pool.install(|| job.render_pass(&mut film, samples));
        }
        film
    };
    let one_thread = render_with(1, &[16]);
    let two_threads = render_with(2, &[16]);
    let progressive = render_with(2, &[1, 3, 4, 8]);
    assert!(one_thread == two_threads, "thread count changed the film");
    assert!(one_thread == progressive, "a progressive render differs from a one-shot render");
    let other_seed = {
        let job = RenderJob { seed: 10, ..job };
        let mut film = Film::new(24, 20);
        job.render_pass(&mut film, 16);
        film
    };
    assert!(one_thread != other_seed, "the seed must matter");
}

#[test]
fn a_cancelled_pass_clears_the_film_and_an_uncancelled_one_matches_render_pass() {
    use std::sync::atomic::AtomicBool;
    let loaded = cornell_box();
    let camera = loaded.scene.camera(&loaded.camera, 24, 20).expect("camera");
    let job = RenderJob { scene: &loaded.scene, camera, settings: RenderSettings::default(), seed: 9 };
    let mut plain = Film::new(24, 20);
    job.render_pass(&mut plain, 4);
    let mut cancellable = Film::new(24, 20);
    let stats = job.render_pass_cancellable(&mut cancellable, 4, &AtomicBool::new(false));
    assert!(stats.is_some_and(|stats| stats.samples == 4 * 24 * 20 && stats.rays > 0));
    assert!(plain == cancellable, "an uncancelled pass differs from render_pass");
    assert!(job.render_pass_cancellable(&mut cancellable, 4, &AtomicBool::new(true)).is_none());
    assert_eq!(cancellable.samples_per_pixel(), 0);
    assert!(cancellable == Film::new(24, 20), "a cancelled pass leaves samples behind");
}

#[test]
fn settings_change_the_estimator_not_the_expectation_at_depth_one() {
    // Max depth 1 shows emitters only: every strategy gives the same, noise-free light.
    let loaded = cornell_box();
    let films: Vec<Film> = DirectStrategy::ALL
        .iter()
        .map(|&direct| {
            let settings = RenderSettings { direct, max_depth: 1, ..RenderSettings::default() };
            common::render(&loaded.scene, &loaded.camera, (SIZE, SIZE), settings, 4, 1)
        })
        .collect();
    let light_pixels = films[0].pixels().iter().filter(|pixel| pixel.mean()[0] > 1.0).count();
    assert!(light_pixels > 0, "the light is in view");
    for film in &films[1..] {
        assert_eq!(film.mean_image(), films[0].mean_image());
    }
}
