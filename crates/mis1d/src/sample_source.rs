//! Where the uniform numbers of a laboratory sample come from: the renderer's [`Sampler`], its
//! replicas and a seed, so that the laboratory's stratified and Sobol samples are exactly the
//! renderer's.
//!
//! Sample `i` of estimator `k` is the renderer's `PixelSample::new(sampler, K, seed, k, i)` (the
//! estimator's position plays the pixel, so estimators are randomised independently of each
//! other, and sample `i` belongs to replica `i mod K`). Its draw from f takes dimension 2 and
//! its draw from g dimension 3 of group 0: separate dimensions of the same point, each
//! stratified on its own (16 strata per set of 16 for the stratified sampler, a (0, 1)-sequence
//! for Sobol points), where dimensions 0 and 1 are stratified as a pair and so each on its own
//! only in 4 strata per set. The estimators are sums of a function of x1 and a function of
//! x2, so only those one-dimensional projections matter.
//!
//! Precision: the renderer's numbers are f32, and Sobol points carry 23 bits. That is not
//! enough here. Their mean is 2^-24 below 1/2, which biases g-sampling [1.9, 2.0] by about
//! 1.2e-8 of I, while the Sobol error of the mean of 2^16 points is about 3e-9 of I; and the
//! normal quantile of a 23-bit number reaches no further than 5.2σ (Φ⁻¹(2⁻²³)). So the
//! laboratory keeps the top 23 bits of the renderer's number (the cell of width 2^-23 it lies
//! in, which keeps its stratum) and draws the 30 bits below them independently, from a hash of
//! (seed, estimator, sample, dimension). A nested uniform (Owen) scramble randomises exactly
//! those digits independently and uniformly, so a Sobol point becomes the same scrambled point
//! carried to 53 bits; a stratified sample gets a finer jitter in its stratum (its f32 jitter
//! is rounded, which can move it by one cell of 2^-23 from where exact arithmetic would put
//! it). Independent samples are `SampleStream::next_f64`, 53 bits.

use pathlab_render::film::ErrorEstimate;
use pathlab_render::sampler::{mix64, PixelSample, SampleStream, Sampler};

use crate::error::Mis1dError;

/// The group of the renderer's layout that a laboratory sample takes its numbers from.
const GROUP: u32 = 0;
/// The dimension of [`GROUP`] that places the draw from f.
const DIMENSION_F: usize = 2;
/// The dimension of [`GROUP`] that places the draw from g.
const DIMENSION_G: usize = 3;
/// Bits of a renderer's number that are kept: every sampler resolves at least 2^-23.
const KEPT_BITS: u32 = 23;
/// Bits of an f64 in [0, 1) drawn below them.
const DRAWN_BITS: u32 = 53 - KEPT_BITS;

/// The sampler, its replicas and the seed of a laboratory run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleSource {
    /// How the numbers of an estimator's samples are placed.
    pub sampler: Sampler,
    /// Independently randomised replicas (ignored by the independent sampler).
    pub replicas: u32,
    /// Seed of every randomisation.
    pub seed: u64,
}

impl SampleSource {
    /// Independent samples under `seed`.
    #[must_use]
    pub const fn independent(seed: u64) -> Self {
        Self { sampler: Sampler::Independent, replicas: 1, seed }
    }

    /// Checks the replicas: at least one.
    ///
    /// # Errors
    /// No replicas.
    pub const fn check_replicas(&self) -> Result<(), Mis1dError> {
        if self.replicas == 0 {
            Err(Mis1dError::ZeroReplicas)
        } else {
            Ok(())
        }
    }

    /// Checks a run of `samples` samples: at least one, and, where the error comes from the
    /// replicas, a multiple of them (the renderer's rule for spp).
    ///
    /// # Errors
    /// No samples, no replicas, or replicas of unequal size.
    pub fn check(&self, samples: u64) -> Result<(), Mis1dError> {
        if samples == 0 {
            return Err(Mis1dError::ZeroSamples);
        }
        self.check_replicas()?;
        match self.error_estimate() {
            ErrorEstimate::Replicas(replicas) if !samples.is_multiple_of(u64::from(replicas)) => {
                Err(Mis1dError::SamplesNotMultipleOfReplicas { samples, replicas, sampler: self.sampler.name() })
            }
            _ => Ok(()),
        }
    }

    /// What the error of a run's mean is estimated from (the renderer's rule).
    #[must_use]
    pub const fn error_estimate(&self) -> ErrorEstimate {
        self.sampler.error_estimate(self.replicas)
    }

    /// The renderer's numbers of sample `sample` of `estimator_index` under a stratified or
    /// Sobol sampler (the independent sampler's are `SampleStream::new(seed, k, i)` itself).
    #[inline]
    pub(crate) fn correlated_numbers(&self, estimator_index: u64, sample: u64) -> CorrelatedNumbers {
        let point = PixelSample::new(self.sampler, self.replicas, self.seed, estimator_index, sample);
        let key = mix64(
            mix64(self.seed ^ 0x6A09_E667_F3BC_C909)
                ^ estimator_index.wrapping_mul(0xD1B5_4A32_D192_ED03)
                ^ mix64(sample.wrapping_add(0x8CB9_2BA7_2F3D_8DD7)),
        );
        CorrelatedNumbers { numbers: point.group(GROUP), key }
    }
}

/// The two uniform numbers of one laboratory sample, each in [0, 1) with 53 bits.
pub(crate) trait SampleNumbers {
    /// The number that places the draw from f.
    fn for_f(&mut self) -> f64;
    /// The number that places the draw from g.
    fn for_g(&mut self) -> f64;
}

/// Independent numbers, drawn in turn: the first draw of a sample takes dimension 0.
impl SampleNumbers for SampleStream {
    #[inline]
    fn for_f(&mut self) -> f64 {
        self.next_f64()
    }

    #[inline]
    fn for_g(&mut self) -> f64 {
        self.next_f64()
    }
}

/// The renderer's numbers of group 0 of a stratified or Sobol sample, with the key of the bits
/// drawn below theirs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CorrelatedNumbers {
    /// The renderer's four numbers.
    numbers: [f32; 4],
    /// Keys the independent low bits.
    key: u64,
}

impl SampleNumbers for CorrelatedNumbers {
    #[inline]
    fn for_f(&mut self) -> f64 {
        refine(self.numbers[DIMENSION_F], self.key, DIMENSION_F as u64)
    }

    #[inline]
    fn for_g(&mut self) -> f64 {
        refine(self.numbers[DIMENSION_G], self.key, DIMENSION_G as u64)
    }
}

/// `value`'s cell of width 2^-23 with 30 independent bits below it: a uniform f64 in [0, 1).
#[inline]
fn refine(value: f32, key: u64, dimension: u64) -> f64 {
    // Exact: value * 2^23 only moves the exponent, and the floor is below 2^23.
    let cell = (f64::from(value) * f64::from(1u32 << KEPT_BITS)) as u64;
    let low = mix64(key ^ dimension.wrapping_mul(0x9E37_79B9_7F4A_7C15)) >> (64 - DRAWN_BITS);
    ((cell << DRAWN_BITS) | low) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refined_numbers_keep_the_cell_and_fill_the_bits_below() {
        // What it catches: a refinement that moves a number out of its stratum, or that keeps
        // the renderer's 23-bit grid (every value a multiple of 2^-23).
        let mut off_grid = 0;
        for (index, value) in
            [0.0f32, 0.5, 0.25 + 2f32.powi(-23), 1.0 - 2f32.powi(-23), 1.0 - 2f32.powi(-24)].into_iter().enumerate()
        {
            for sample in 0..64u64 {
                let refined = refine(value, mix64(sample), index as u64);
                let cell = (f64::from(value) * 8_388_608.0).floor();
                assert!((0.0..1.0).contains(&refined), "{value}: {refined}");
                assert_eq!((refined * 8_388_608.0).floor(), cell, "{value}: {refined}");
                off_grid += usize::from(refined * 8_388_608.0 != cell);
            }
        }
        assert!(off_grid >= 5 * 63);
        // Independent samples are the renderer's 53-bit stream, unchanged.
        let mut numbers = SampleStream::new(7, 3, 11);
        let mut stream = SampleStream::new(7, 3, 11);
        assert_eq!(numbers.for_f().to_bits(), stream.next_f64().to_bits());
        assert_eq!(numbers.for_g().to_bits(), stream.next_f64().to_bits());
        // The correlated samplers keep the renderer's cell.
        for sampler in [Sampler::Stratified, Sampler::Sobol] {
            let source = SampleSource { sampler, replicas: 4, seed: 7 };
            let renderer = PixelSample::new(sampler, 4, 7, 3, 11).group(GROUP);
            let mut numbers = source.correlated_numbers(3, 11);
            let cell = |value: f32| (f64::from(value) * 8_388_608.0).floor();
            assert_eq!((numbers.for_f() * 8_388_608.0).floor(), cell(renderer[DIMENSION_F]));
            assert_eq!((numbers.for_g() * 8_388_608.0).floor(), cell(renderer[DIMENSION_G]));
        }
    }
}
