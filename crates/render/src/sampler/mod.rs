//! Where a camera path's random numbers come from: the [`Sampler`] a user chooses, and the
//! numbers of one sample of one pixel ([`PixelSample`]) in the named layout of [`dimensions`].
//!
//! Every sampler is counter-based: sample `s` of pixel `p` is a pure function of (seed, p, s),
//! so a film is a function of scene, settings, seed and sample count, never of the thread count
//! or the split into passes.
//!
//! Stratified and low-discrepancy samples of one pixel are correlated, so the spread of a
//! pixel's samples no longer measures the error of its mean (it overstates it). Those samplers
//! therefore draw the samples of a pixel as `K` independently randomised replicas: sample `s`
//! belongs to replica `s mod K` as that replica's sample `s div K`. Interleaving keeps every
//! prefix of `n K` samples `n` samples of each replica, so a progressive render is valid after
//! every round of `K`, and each replica's prefix is a prefix of its own sequence (for Sobol
//! points, a power-of-two prefix is well stratified). The replica means are independent and
//! identically distributed, so their spread estimates the error of the pixel mean without bias
//! (the randomised quasi-Monte Carlo estimate of Owen, "Monte Carlo theory, methods and
//! examples", 2013, ch. 17): [`crate::film`] keeps the replica sums.

pub mod dimensions;
mod independent;
mod sobol;
mod stratified;

pub use dimensions::{CameraSample, VertexSample};
pub use independent::{mix64, SampleStream};

use glam::Vec2;

use crate::film::ErrorEstimate;

/// How the numbers of the samples of one pixel are placed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Sampler {
    /// Independent uniform numbers, a hash of (seed, pixel, sample, dimension).
    #[default]
    Independent,
    /// Jittered strata in sets of 16 samples: 4 x 4 strata for each pair of dimensions, 16 for
    /// each single one, with an independent random permutation per dimension (pbrt-v4's
    /// `StratifiedSampler`).
    Stratified,
    /// Owen-scrambled Sobol points (Burley 2020), padded in independently shuffled groups of
    /// four dimensions, with an independent scramble per pixel.
    Sobol,
}

impl Sampler {
    /// Every sampler, in menu order.
    pub const ALL: [Self; 3] = [Self::Independent, Self::Stratified, Self::Sobol];

    /// The command-line name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Independent => "independent",
            Self::Stratified => "stratified",
            Self::Sobol => "sobol",
        }
    }

    /// True when the samples of a pixel are independent, so that their sample variance
    /// measures the error of the pixel mean and replicas are not needed.
    #[must_use]
    pub const fn samples_are_independent(self) -> bool {
        matches!(self, Self::Independent)
    }

    /// Samples per replica that the sampler stratifies, where there is such a limit: a Sobol
    /// replica's scrambled sequence has 2^16 points, past which its samples are independent.
    #[must_use]
    pub const fn stratified_samples_per_replica(self) -> Option<u64> {
        match self {
            Self::Sobol => Some(sobol::SEQUENCE_LENGTH),
            Self::Independent | Self::Stratified => None,
        }
    }

    /// What the film's error of the mean comes from with `replicas` replicas per pixel.
    #[must_use]
    pub const fn error_estimate(self, replicas: u32) -> ErrorEstimate {
        if self.samples_are_independent() {
            ErrorEstimate::SampleVariance
        } else if replicas >= 2 {
            ErrorEstimate::Replicas(replicas)
        } else {
            ErrorEstimate::NotEstimated
        }
    }
}

/// The numbers of sample `sample_index` of one pixel: a [`CameraSample`], then a
/// [`VertexSample`] for each path vertex.
#[derive(Clone, Copy, Debug)]
pub struct PixelSample {
    source: Source,
}

/// The sampler behind a [`PixelSample`], with the keys of its sample.
#[derive(Clone, Copy, Debug)]
enum Source {
    Independent(independent::IndependentPoint),
    Stratified(stratified::StratifiedPoint),
    Sobol(sobol::SobolPoint),
}

impl PixelSample {
    /// Sample `sample_index` of pixel `pixel_index` under `seed`, by `sampler` with `replicas`
    /// replicas (ignored by the independent sampler, whose samples need none).
    #[must_use]
    pub fn new(sampler: Sampler, replicas: u32, seed: u64, pixel_index: u64, sample_index: u64) -> Self {
        let replicas = u64::from(replicas.max(1));
        let (replica, index) = (sample_index % replicas, sample_index / replicas);
        let source = match sampler {
            Sampler::Independent => {
                Source::Independent(independent::IndependentPoint::new(seed, pixel_index, sample_index))
            }
            Sampler::Stratified => {
                Source::Stratified(stratified::StratifiedPoint::new(seed, pixel_index, replica, index))
            }
            Sampler::Sobol => Source::Sobol(sobol::SobolPoint::new(seed, pixel_index, replica, index)),
        };
        Self { source }
    }

    /// The four numbers of group `group` of the layout in [`dimensions`]: its first two are
    /// stratified as a pair, the other two each on its own (public for users that lay out
    /// their own dimensions, such as the 1D MIS laboratory).
    #[inline]
    #[must_use]
    pub fn group(&self, group: u32) -> [f32; 4] {
        match &self.source {
            Source::Independent(point) => point.group(group),
            Source::Stratified(point) => point.group(group),
            Source::Sobol(point) => point.group(group),
        }
    }

    /// The numbers of the camera ray.
    #[inline]
    #[must_use]
    pub fn camera(&self) -> CameraSample {
        let [x, y, _, _] = self.group(dimensions::CAMERA_GROUP);
        CameraSample { pixel_jitter: Vec2::new(x, y) }
    }

    /// The samples of `count` camera paths and their camera numbers: for each index i, what
    /// `PixelSample::new(sampler, replicas, seed, pixel, sample)` and its [`Self::camera`] return
    /// for `(pixel, sample) = path(i)`, into `drawn` (resized to `count`). The independent
    /// sampler's are drawn sixteen at a time in lanes (`independent::camera_numbers`).
    pub(crate) fn cameras(
        sampler: Sampler,
        replicas: u32,
        seed: u64,
        count: usize,
        path: impl Fn(usize) -> (u64, u64),
        drawn: &mut Vec<(Self, CameraSample)>,
    ) {
        drawn.clear();
        if sampler != Sampler::Independent {
            drawn.extend((0..count).map(|index| {
                let (pixel, sample) = path(index);
                let pixel_sample = Self::new(sampler, replicas, seed, pixel, sample);
                (pixel_sample, pixel_sample.camera())
            }));
            return;
        }
        let lanes = independent::CAMERA_LANES;
        for first in (0..count).step_by(lanes) {
            let used = lanes.min(count - first);
            let (mut pixels, mut samples) = ([0; independent::CAMERA_LANES], [0; independent::CAMERA_LANES]);
            for lane in 0..used {
                (pixels[lane], samples[lane]) = path(first + lane);
            }
            let (mut keys, mut jitter) = ([0; independent::CAMERA_LANES], [[0.0; independent::CAMERA_LANES]; 2]);
            independent::camera_numbers(seed, &pixels, &samples, &mut keys, &mut jitter);
            drawn.extend((0..used).map(|lane| {
                let source = Source::Independent(independent::IndependentPoint::from_key(keys[lane]));
                (Self { source }, CameraSample { pixel_jitter: Vec2::new(jitter[0][lane], jitter[1][lane]) })
            }));
        }
    }

    /// The numbers of `count` vertices: for each index i, what `sample.vertex(depth)` returns for
    /// `(sample, depth) = vertex(i)`, into `numbers` (resized to `count`). The independent
    /// sampler's are drawn sixteen at a time in lanes (`independent::vertex_numbers`).
    pub(crate) fn vertices<'a>(
        count: usize,
        vertex: impl Fn(usize) -> (&'a Self, u32),
        numbers: &mut Vec<VertexSample>,
    ) {
        numbers.clear();
        numbers.resize(count, VertexSample::default());
        for (first, chunk) in
            (0..).step_by(independent::VERTEX_LANES).zip(numbers.chunks_mut(independent::VERTEX_LANES))
        {
            let mut keys = [0; independent::VERTEX_LANES];
            // Unused lanes draw for depth 1, which has numbers like any other.
            let mut depths = [1; independent::VERTEX_LANES];
            let mut all_independent = true;
            for lane in 0..chunk.len() {
                let (sample, depth) = vertex(first + lane);
                match &sample.source {
                    Source::Independent(point) => (keys[lane], depths[lane]) = (point.key(), depth),
                    _ => all_independent = false,
                }
            }
            if all_independent {
                let mut drawn = [VertexSample::default(); independent::VERTEX_LANES];
                independent::vertex_numbers(&keys, &depths, &mut drawn);
                chunk.copy_from_slice(&drawn[..chunk.len()]);
            } else {
                for (lane, numbers) in chunk.iter_mut().enumerate() {
                    let (sample, depth) = vertex(first + lane);
                    *numbers = sample.vertex(depth);
                }
            }
        }
    }

    /// The numbers of the vertex that path segment `depth` (1 for the camera ray's hit) ends at.
    #[inline]
    #[must_use]
    pub fn vertex(&self, depth: u32) -> VertexSample {
        let [light_x, light_y, light_pick, _] = self.group(dimensions::light_group(depth));
        let [bsdf_x, bsdf_y, bsdf_lobe, roulette] = self.group(dimensions::bsdf_group(depth));
        VertexSample {
            light_pick,
            light_point: Vec2::new(light_x, light_y),
            bsdf_lobe,
            bsdf_direction: Vec2::new(bsdf_x, bsdf_y),
            roulette,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cameras_in_lanes_are_what_new_and_camera_return() {
        // Every sampler, counts across the lanes' chunk boundaries, pixels and sample indices
        // up to the largest, mixed in one call as in a batch of paths.
        for sampler in Sampler::ALL {
            for count in [0, 1, 15, 16, 17, 40] {
                let path = |index: usize| {
                    let index = index as u64;
                    let pixel = if index == 7 { u64::MAX } else { index * 7 % 13 };
                    (pixel, if index == 9 { u64::MAX } else { index / 3 })
                };
                let stale = CameraSample { pixel_jitter: Vec2::splat(0.5) };
                let mut drawn = vec![(PixelSample::new(sampler, 2, 0, 0, 0), stale); 3];
                PixelSample::cameras(sampler, 2, 9, count, path, &mut drawn);
                assert_eq!(drawn.len(), count);
                for (index, (pixel_sample, camera)) in drawn.iter().enumerate() {
                    let (pixel, sample) = path(index);
                    let expected = PixelSample::new(sampler, 2, 9, pixel, sample);
                    let jitter = |camera: &CameraSample| camera.pixel_jitter.to_array().map(f32::to_bits);
                    assert_eq!(jitter(camera), jitter(&expected.camera()), "{sampler:?}, path {index} of {count}");
                    for depth in [1, 2, 9] {
                        let numbers = |sample: &PixelSample| {
                            let vertex = sample.vertex(depth);
                            [vertex.light_pick, vertex.bsdf_direction.x, vertex.roulette].map(f32::to_bits)
                        };
                        assert_eq!(
                            numbers(pixel_sample),
                            numbers(&expected),
                            "{sampler:?}, path {index}, depth {depth}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn vertices_in_lanes_are_what_vertex_returns() {
        // Every sampler, counts across the lanes' chunk boundaries, depths from 1 to deep ones,
        // samples of many pixels mixed in one call, as in a batch of paths.
        for sampler in Sampler::ALL {
            for count in [0, 1, 15, 16, 17, 40] {
                let vertices: Vec<(PixelSample, u32)> = (0..count as u64)
                    .map(|index| {
                        let sample = PixelSample::new(sampler, 2, 9, index * 7 % 13, index / 3);
                        (sample, 1 + (index * 5 % 11) as u32 + if index == 39 { 60 } else { 0 })
                    })
                    .collect();
                let mut numbers = vec![VertexSample::default(); 3];
                PixelSample::vertices(count, |index| (&vertices[index].0, vertices[index].1), &mut numbers);
                assert_eq!(numbers.len(), count);
                for (drawn, (sample, depth)) in numbers.iter().zip(&vertices) {
                    let expected = sample.vertex(*depth);
                    let bits = |vertex: &VertexSample| {
                        [
                            vertex.light_pick,
                            vertex.light_point.x,
                            vertex.light_point.y,
                            vertex.bsdf_lobe,
                            vertex.bsdf_direction.x,
                            vertex.bsdf_direction.y,
                            vertex.roulette,
                        ]
                        .map(f32::to_bits)
                    };
                    assert_eq!(bits(drawn), bits(&expected), "{sampler:?}, {count} vertices, depth {depth}");
                }
            }
        }
    }
}
