//! Rendering passes over a film, in parallel and deterministic.
//!
//! Sample `s` of pixel `p` always draws its numbers from `PixelSample::new(sampler, replicas, seed,
//! p, s)`, and each pixel adds its samples to its own statistics in sample order. Threads only decide which pixels
//! run where, so the film after N samples is bit-identical for any thread count and any split of
//! N into passes.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::camera::Camera;
use crate::film::{Film, PixelStats, ReplicaSum};
use crate::integrator::{trace_path, PathSample};
use crate::integrator_choice::Integrator;
use crate::lane_paths;
use crate::sampler::PixelSample;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::wavefront;

/// What a render needs besides its film: scene, camera, estimator and seed.
#[derive(Clone, Copy)]
pub struct RenderJob<'scene> {
    /// The scene.
    pub scene: &'scene Scene,
    /// The camera, in scene space.
    pub camera: Camera,
    /// The estimator.
    pub settings: RenderSettings,
    /// Seed of the counter-based sampler.
    pub seed: u64,
}

/// Work done by one pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassStats {
    /// Camera paths traced.
    pub samples: u64,
    /// Rays traced, closest-hit and shadow.
    pub rays: u64,
}

impl RenderJob<'_> {
    /// Sample `sample_index` of pixel (`x`, `y`), traced by `trace_path` whatever the integrator
    /// setting (the fast integrator traces whole rows: [`trace_row`](Self::trace_row)).
    #[must_use]
    pub fn sample_pixel(&self, x: u32, y: u32, sample_index: u32) -> PathSample {
        let pixel_index = u64::from(y) * u64::from(self.camera.width()) + u64::from(x);
        let settings = &self.settings;
        let pixel_sample =
            PixelSample::new(settings.sampler, settings.replicas, self.seed, pixel_index, u64::from(sample_index));
        let direction = self.camera.direction(x, y, pixel_sample.camera().pixel_jitter);
        trace_path(self.scene, settings, self.camera.eye(), direction, &pixel_sample)
    }

    /// Samples `first_sample..first_sample + samples` of every pixel of row `y`, traced by the
    /// settings' integrator and handed to `accumulate(x, sample_index, path)` in pixel then
    /// sample order (the order in which the film adds them). The fast integrator traces the row
    /// with paths in lanes where they serve the scene (`lane_paths.rs`), else as a wavefront.
    pub fn trace_row(
        &self,
        y: u32,
        first_sample: u32,
        samples: u32,
        mut accumulate: impl FnMut(u32, u32, &PathSample),
    ) {
        match self.settings.integrator {
            Integrator::Reference => {
                for x in 0..self.camera.width() {
                    for sample_index in first_sample..first_sample + samples {
                        accumulate(x, sample_index, &self.sample_pixel(x, y, sample_index));
                    }
                }
            }
            Integrator::Fast => {
                let fitted = self.settings.fit_to(self.scene.summary()).settings;
                if lane_paths::serves(self.scene, &fitted) {
                    lane_paths::trace_row(self, &fitted, y, first_sample, samples, accumulate);
                } else {
                    wavefront::trace_row(self, y, first_sample, samples, accumulate);
                }
            }
        }
    }

    /// Adds `samples` samples to every pixel of `film`, continuing its sample indices.
    /// Runs on the current rayon pool.
    pub fn render_pass(&self, film: &mut Film, samples: u32) -> PassStats {
        let never = AtomicBool::new(false);
        self.render_pass_cancellable(film, samples, &never).unwrap_or_default()
    }

    /// [`render_pass`](Self::render_pass) that gives up as soon as `cancel` is set, checked
    /// before each row: a viewer can then restart within a row's time instead of a pass's.
    /// A cancelled pass returns `None` and clears `film`, because a half-finished pass would
    /// leave pixels with different sample counts (and the next pass's indices wrong).
    pub fn render_pass_cancellable(&self, film: &mut Film, samples: u32, cancel: &AtomicBool) -> Option<PassStats> {
        self.render_pass_until(film, samples, || cancel.load(Ordering::Relaxed))
    }

    /// [`render_pass_cancellable`](Self::render_pass_cancellable) with the question "stop now?"
    /// as a function, asked before each row: tests use it to cancel at a chosen row.
    pub fn render_pass_until(
        &self,
        film: &mut Film,
        samples: u32,
        should_stop: impl Fn() -> bool + Sync,
    ) -> Option<PassStats> {
        assert_eq!(
            (film.width(), film.height()),
            (self.camera.width(), self.camera.height()),
            "film and camera sizes differ"
        );
        let first_sample = film.samples_per_pixel();
        let width = film.width() as usize;
        let pixel_count = film.pixels().len() as u64;
        let error_estimate = self.settings.sampler.error_estimate(self.settings.replicas);
        let target = film.begin_pass(samples, error_estimate);
        let replicas = target.replicas;
        // Row `y` of the film: its pixels and, with replicas, their replica sums.
        let render_row = |y: usize, row: &mut [PixelStats], replica_row: &mut [ReplicaSum]| {
            if should_stop() {
                return None;
            }
            let mut rays = 0u64;
            self.trace_row(y as u32, first_sample, samples, |x, sample_index, path| {
                let x = x as usize;
                rays += u64::from(path.rays);
                row[x].add(path.radiance, path.light_radiance);
                if replicas > 0 {
                    replica_row[x * replicas + sample_index as usize % replicas]
                        .add(path.radiance, path.light_radiance);
                }
            });
            Some(rays)
        };
        let rows = target.pixels.par_chunks_mut(width).enumerate();
        let rays = if replicas == 0 {
            rows.map(|(y, row)| render_row(y, row, &mut [])).sum::<Option<u64>>()
        } else {
            rows.zip(target.replica_sums.par_chunks_mut(width * replicas))
                .map(|((y, row), replica_row)| render_row(y, row, replica_row))
                .sum::<Option<u64>>()
        };
        match rays {
            Some(rays) => Some(PassStats { samples: u64::from(samples) * pixel_count, rays }),
            None => {
                film.clear();
                None
            }
        }
    }
}
