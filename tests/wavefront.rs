//! The fast integrator (the wavefront) against the reference (`trace_path`): for every combination
//! of direct strategy, heuristic, light pick, continuation sampler and roulette, on the bundled
//! scenes and the stiff suite, every sample of every pixel carries the same radiance, the same
//! light-sampling part and the same number of rays, bit for bit; and its films, like the
//! reference's, do not depend on the thread count or the split into passes.
//!
//! Bit-identity per sample is stronger than agreement of expected values within error bars (a
//! z-test of two identical estimators cannot fail, so none is run here): it holds because the
//! wavefront draws the same numbers, takes the same decisions and adds the same terms in the
//! same order. A fast path whose arithmetic differs (fused multiply-adds, SIMD reductions) would
//! instead be held to the z-tests of `tests/cornell_agreement.rs`.

mod common;

use std::path::Path;

use pathlab_render::heuristic::{Heuristic, MisWeighting};
use pathlab_render::integrator::PathSample;
use pathlab_render::integrator_choice::Integrator;
use pathlab_render::material::GgxSampling;
use pathlab_render::render::RenderJob;
use pathlab_render::sampler::Sampler;
use pathlab_render::scene_file::{load_scene, LoadedScene};
use pathlab_render::settings::{RenderSettings, Roulette};
use pathlab_render::shading::ShadingNormals;
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

const WIDTH: u32 = 6;
const HEIGHT: u32 = 5;

/// Every sample of every pixel of a small film, in the order the film adds them.
fn all_samples(job: &RenderJob<'_>, first_sample: u32, samples: u32) -> Vec<(u32, u32, u32, PathSample)> {
    let mut all = Vec::new();
    for y in 0..job.camera.height() {
        job.trace_row(y, first_sample, samples, |x, sample_index, path| all.push((x, y, sample_index, *path)));
    }
    all
}

/// The bits of a path's results, so that -0 and 0 (and any NaN) count as different.
fn bits(path: &PathSample) -> ([u32; 3], [u32; 3], u32) {
    (path.radiance.to_array().map(f32::to_bits), path.light_radiance.to_array().map(f32::to_bits), path.rays)
}

/// Asserts that the fast integrator gives exactly the reference's samples under `settings`;
/// returns the rays traced.
fn assert_identical(loaded: &LoadedScene, settings: RenderSettings, seed: u64, what: &str) -> u64 {
    let camera = loaded.scene.camera(&loaded.camera, WIDTH, HEIGHT).expect("camera");
    let job = |integrator| RenderJob {
        scene: &loaded.scene,
        camera,
        settings: RenderSettings { integrator, ..settings },
        seed,
    };
    // Three samples from index 2: the row's batches start mid-pixel and sample indices are
    // offset, as in a progressive render's later passes.
    let reference = all_samples(&job(Integrator::Reference), 2, 3);
    let fast = all_samples(&job(Integrator::Fast), 2, 3);
    assert_eq!(reference.len(), fast.len(), "{what}: number of samples");
    for (expected, found) in reference.iter().zip(&fast) {
        assert_eq!(expected.0..=expected.2, found.0..=found.2, "{what}: order of the samples");
        assert_eq!(
            bits(&expected.3),
            bits(&found.3),
            "{what}, pixel ({}, {}) sample {}: reference {:?}, fast {:?} ({})",
            expected.0,
            expected.1,
            expected.2,
            expected.3,
            found.3,
            settings.label()
        );
    }
    reference.iter().map(|sample| u64::from(sample.3.rays)).sum()
}

/// Every direct strategy with every continuation sampler and, under MIS, every heuristic; each
/// with every light pick where lights are sampled and every roulette mode.
fn every_combination(base: RenderSettings) -> Vec<RenderSettings> {
    let roulettes = [
        Roulette { mode: RouletteMode::Off, ..base.roulette },
        Roulette { mode: RouletteMode::Fixed, start_depth: 2, survival_probability: 0.6 },
        Roulette { mode: RouletteMode::Throughput, start_depth: 1, ..base.roulette },
    ];
    let mut all = Vec::new();
    for direct in DirectStrategy::ALL {
        for indirect in IndirectStrategy::ALL {
            let heuristics: &[Heuristic] =
                if direct == DirectStrategy::Mis { &Heuristic::ALL } else { &[Heuristic::Power] };
            let picks: &[LightPick] = if direct.samples_lights() { &LightPick::ALL } else { &[LightPick::Power] };
            for &heuristic in heuristics {
                for &light_pick in picks {
                    for roulette in roulettes {
                        all.push(RenderSettings {
                            direct,
                            indirect,
                            mis: MisWeighting { heuristic, ..base.mis },
                            light_pick,
                            roulette,
                            ..base
                        });
                    }
                }
            }
        }
    }
    all
}

fn load(relative: &str) -> LoadedScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    load_scene(&path).unwrap_or_else(|error| panic!("{relative}: {error}"))
}

#[test]
fn every_combination_gives_the_reference_samples_bit_for_bit_on_the_bundled_scenes() {
    for scene in ["cornell-box", "cornell-box-ggx", "veach-mis", "veach-mis-ggx", "smooth-vase", "sun-sky"] {
        let loaded = load(&format!("assets/scenes/{scene}.toml"));
        let base = RenderSettings { max_depth: 6, ..RenderSettings::default() };
        let mut rays = 0;
        let combinations = every_combination(base);
        for settings in &combinations {
            rays += assert_identical(&loaded, *settings, 11, scene);
        }
        // The paths must be real ones: several bounces and shadow rays per sample on average.
        let samples = (combinations.len() as u32 * WIDTH * HEIGHT * 3) as u64;
        assert!(rays > 2 * samples, "{scene}: {rays} rays over {samples} samples");
    }
}

#[test]
fn samplers_normals_ggx_sampling_and_unlimited_depth_give_the_reference_samples() {
    for scene in ["cornell-box", "cornell-box-ggx", "smooth-vase", "sun-sky"] {
        let loaded = load(&format!("assets/scenes/{scene}.toml"));
        for sampler in Sampler::ALL {
            for normals in ShadingNormals::ALL {
                for ggx_sampling in GgxSampling::ALL {
                    for max_depth in [0, 1, 3] {
                        let settings = RenderSettings {
                            sampler,
                            replicas: 3,
                            normals,
                            ggx_sampling,
                            max_depth,
                            ..RenderSettings::default()
                        };
                        assert_identical(&loaded, settings, 3, scene);
                    }
                }
            }
        }
    }
}

#[test]
fn every_combination_gives_the_reference_samples_on_the_stiff_suite() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/stiff");
    let mut scenes: Vec<_> = std::fs::read_dir(&folder)
        .expect("assets/stiff")
        .map(|entry| entry.expect("entry").path())
        .filter(|path| path.extension().is_some_and(|extension| extension == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10, "the stiff suite's scenes: {scenes:?}");
    for path in scenes {
        let loaded = load_scene(&path).unwrap_or_else(|error| panic!("{}: {error}", path.display()));
        let base = RenderSettings { max_depth: common::file_max_depth(&loaded), ..RenderSettings::default() };
        for settings in every_combination(base) {
            assert_identical(&loaded, settings, 17, &path.display().to_string());
        }
    }
}

#[test]
fn fast_films_are_identical_across_thread_counts_and_pass_splits_and_equal_the_reference() {
    let loaded = common::bundled_scene("cornell-box.toml");
    let size = (24, 20);
    let camera = loaded.scene.camera(&loaded.camera, size.0, size.1).expect("camera");
    for sampler in Sampler::ALL {
        let settings =
            RenderSettings { max_depth: 8, sampler, integrator: Integrator::Fast, ..RenderSettings::default() };
        let job = RenderJob { scene: &loaded.scene, camera, settings, seed: 9 };
        let one_thread = common::render_in_passes(&job, size, 1, &[16]);
        let two_threads = common::render_in_passes(&job, size, 2, &[16]);
        let progressive = common::render_in_passes(&job, size, 2, &[4, 8, 4]);
        assert!(one_thread == two_threads, "{sampler:?}: thread count changed the fast film");
        assert!(one_thread == progressive, "{sampler:?}: a progressive fast render differs from a one-shot one");
        let reference = RenderJob { settings: RenderSettings { integrator: Integrator::Reference, ..settings }, ..job };
        assert!(
            one_thread == common::render_in_passes(&reference, size, 2, &[16]),
            "{sampler:?}: the fast film differs from the reference film"
        );
    }
}
