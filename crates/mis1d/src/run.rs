//! One estimator's run on one problem: fixed-length runs with their measured and exact variance
//! and the error of their mean, and progressive runs that report the running estimate at
//! increasing sample counts, as a progressive render would. Sample i of estimator k takes its
//! numbers from the run's [`SampleSource`] (for independent samples `SampleStream::new(seed, k,
//! i)`), so every figure except the timings is a function of the parameters, the sampler, its
//! replicas and the seed.

use std::ops::Range;
use std::time::Instant;

use pathlab_render::film::ErrorEstimate;
use pathlab_render::sampler::{SampleStream, Sampler};

use crate::error::Mis1dError;
use crate::estimator::Estimator;
use crate::moments::ExactMoments;
use crate::problem::Mis1dProblem;
use crate::replica_error::{ReplicaError, ReplicaMeans};
use crate::running_moments::RunningMoments;
use crate::sample_source::SampleSource;

/// What one estimator measured over one run, next to its exact variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorRun {
    /// The estimator's name (`f`, `g`, `mis-<heuristic>`).
    pub name: &'static str,
    /// Number of samples N.
    pub samples: u64,
    /// The sample mean.
    pub estimate: f64,
    /// |estimate - I| / I, without the rounding of `estimate` itself.
    pub relative_error: f64,
    /// Where `std_error` comes from: the sample variance, the replicas, or nothing.
    pub error_estimate: ErrorEstimate,
    /// The estimated standard error of `estimate`: sqrt(variance / N) for independent samples
    /// (not a number for N = 1), the replicas' for stratified and Sobol samples, `None` where
    /// it is not estimated (one replica).
    pub std_error: Option<f64>,
    /// The error of the estimate from its replicas, relative to I (stratified and Sobol
    /// samples with at least two replicas).
    pub replica_error: Option<ReplicaError>,
    /// The sample variance of one sample (not a number for N = 1). Every sampler draws each
    /// sample from the same distribution, so this measures Var F under all of them; only for
    /// independent samples is variance / N also the variance of their mean.
    pub variance: f64,
    /// The sample variance divided by I².
    pub relative_variance: f64,
    /// The exact variance of one sample.
    pub exact_variance: f64,
    /// The exact variance of one sample divided by I².
    pub exact_relative_variance: f64,
    /// Wall-clock seconds per sample on this machine.
    pub seconds_per_sample: f64,
}

impl EstimatorRun {
    /// sqrt(exact variance / N) / I: the RMS relative error that N independent samples have, the
    /// yardstick for stratified and Sobol samples.
    #[must_use]
    pub fn independent_relative_rmse(&self) -> f64 {
        (self.exact_relative_variance / self.samples as f64).sqrt()
    }
}

/// The running estimate of a progressive run after a number of samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergencePoint {
    /// Samples so far.
    pub samples: u64,
    /// The running mean.
    pub estimate: f64,
    /// Its estimated standard error, as [`EstimatorRun::std_error`]; with replicas `None` also
    /// where `samples` is not a multiple of them.
    pub std_error: Option<f64>,
    /// |estimate - I| / I.
    pub relative_error: f64,
    /// sqrt(Var F / N) / I from the exact variance: the RMS relative error of N independent
    /// samples (what to expect of the independent sampler).
    pub independent_relative_rmse: f64,
    /// The error from the replicas so far, where `samples` is a multiple of them.
    pub replica_error: Option<ReplicaError>,
    /// Wall-clock seconds since the run started.
    pub seconds: f64,
}

/// The sums of a run so far: all samples' moments, and each replica's mean where the sampler
/// estimates its error from replicas.
struct RunSums {
    moments: RunningMoments,
    replicas: Option<ReplicaMeans>,
    error_estimate: ErrorEstimate,
}

impl RunSums {
    fn new(source: &SampleSource) -> Self {
        let error_estimate = source.error_estimate();
        let replicas = match error_estimate {
            ErrorEstimate::Replicas(replicas) => Some(ReplicaMeans::new(replicas)),
            ErrorEstimate::SampleVariance | ErrorEstimate::NotEstimated => None,
        };
        Self { moments: RunningMoments::default(), replicas, error_estimate }
    }

    #[inline]
    fn push(&mut self, sample: u64, excess: f64) {
        self.moments.push(excess);
        if let Some(replicas) = &mut self.replicas {
            replicas.push(sample, excess);
        }
    }

    fn replica_error(&self) -> Option<ReplicaError> {
        self.replicas.as_ref().and_then(ReplicaMeans::error)
    }

    /// The estimated standard error relative to I.
    fn relative_std_error(&self) -> Option<f64> {
        match self.error_estimate {
            ErrorEstimate::SampleVariance => Some((self.moments.variance() / self.moments.count as f64).sqrt()),
            ErrorEstimate::Replicas(_) => self.replica_error().map(|error| error.relative_std_error),
            ErrorEstimate::NotEstimated => None,
        }
    }
}

impl Mis1dProblem {
    /// Runs `estimator` for `samples` samples drawn from `source`.
    ///
    /// # Errors
    /// `samples == 0`, no replicas, or a sample count that the replicas do not divide.
    pub fn run(&self, estimator: Estimator, samples: u64, source: &SampleSource) -> Result<EstimatorRun, Mis1dError> {
        source.check(samples)?;
        self.run_with_moments(estimator, samples, source, &self.exact_moments(estimator))
    }

    /// [`Self::run`] with the estimator's exact moments given, so that repeated runs compute
    /// them (by adaptive quadrature) only once.
    ///
    /// # Errors
    /// As [`Self::run`].
    pub fn run_with_moments(
        &self,
        estimator: Estimator,
        samples: u64,
        source: &SampleSource,
        exact_moments: &ExactMoments,
    ) -> Result<EstimatorRun, Mis1dError> {
        source.check(samples)?;
        warm_up(self, estimator, source);
        let start = Instant::now();
        let mut sums = RunSums::new(source);
        self.accumulate(estimator, source, 0..samples, &mut sums);
        let seconds = start.elapsed().as_secs_f64();
        let exact = self.exact();
        let relative_variance = sums.moments.variance();
        Ok(EstimatorRun {
            name: estimator.name(),
            samples,
            estimate: (1.0 + sums.moments.mean) * exact,
            relative_error: sums.moments.mean.abs(),
            error_estimate: sums.error_estimate,
            std_error: sums.relative_std_error().map(|relative| relative * exact),
            replica_error: sums.replica_error(),
            variance: relative_variance * exact * exact,
            relative_variance,
            exact_variance: exact_moments.variance,
            exact_relative_variance: exact_moments.relative_variance,
            seconds_per_sample: seconds / samples as f64,
        })
    }

    /// One progressive run of `estimator`, reporting the running estimate at each of the
    /// increasing sample counts in `checkpoints` (the run for N is the first N samples of the
    /// run for a larger N, as in a progressive render). Every checkpoint gets an estimate, an
    /// unbiased one under every sampler; with replicas only those that are multiples of them
    /// get an error.
    ///
    /// # Errors
    /// An empty list, a checkpoint of 0 samples, or no replicas.
    pub fn convergence(
        &self,
        estimator: Estimator,
        checkpoints: &[u64],
        source: &SampleSource,
    ) -> Result<Vec<ConvergencePoint>, Mis1dError> {
        if checkpoints.is_empty() || checkpoints.contains(&0) {
            return Err(Mis1dError::ZeroSamples);
        }
        source.check_replicas()?;
        let exact = self.exact();
        let exact_relative_variance = self.exact_moments(estimator).relative_variance;
        let mut sums = RunSums::new(source);
        let mut points = Vec::with_capacity(checkpoints.len());
        warm_up(self, estimator, source);
        let start = Instant::now();
        for &checkpoint in checkpoints {
            self.accumulate(estimator, source, sums.moments.count..checkpoint, &mut sums);
            let seconds = start.elapsed().as_secs_f64();
            let samples = sums.moments.count as f64;
            points.push(ConvergencePoint {
                samples: sums.moments.count,
                estimate: (1.0 + sums.moments.mean) * exact,
                std_error: sums.relative_std_error().map(|relative| relative * exact),
                relative_error: sums.moments.mean.abs(),
                independent_relative_rmse: (exact_relative_variance / samples).sqrt(),
                replica_error: sums.replica_error(),
                seconds,
            });
        }
        Ok(points)
    }
}

impl Mis1dProblem {
    /// Adds samples `samples` of `estimator` to `sums`. The sampler is matched once for the
    /// whole range, not once a sample: a g-sample takes about 15 ns, and the timings are part
    /// of the report.
    fn accumulate(&self, estimator: Estimator, source: &SampleSource, samples: Range<u64>, sums: &mut RunSums) {
        let index = estimator.stream_index();
        match source.sampler {
            Sampler::Independent => {
                for sample in samples {
                    let mut stream = SampleStream::new(source.seed, index, sample);
                    sums.push(sample, self.sample_excess(estimator, &mut stream));
                }
            }
            Sampler::Stratified | Sampler::Sobol => {
                for sample in samples {
                    let mut numbers = source.correlated_numbers(index, sample);
                    sums.push(sample, self.sample_excess(estimator, &mut numbers));
                }
            }
        }
    }
}

/// Draws and discards a sample so that one-time set-up (the error function's Taylor centres,
/// cold caches) is not charged to the timed samples.
fn warm_up(problem: &Mis1dProblem, estimator: Estimator, source: &SampleSource) {
    let mut sums = RunSums::new(source);
    problem.accumulate(estimator, source, u64::MAX - 1..u64::MAX, &mut sums);
    std::hint::black_box(sums.moments.mean);
}

/// Sample counts 10, 30, 100, 300, ... below `max`, then `max` itself.
#[must_use]
pub fn checkpoints_up_to(max: u64) -> Vec<u64> {
    let mut points = Vec::new();
    let mut decade = 10u64;
    while decade < max {
        points.push(decade);
        if decade.saturating_mul(3) < max {
            points.push(decade * 3);
        }
        decade = decade.saturating_mul(10);
    }
    points.push(max.max(1));
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_cases::{problem, MIXED, NARROW_INTERVAL, NARROW_NORMAL, SEED};

    #[test]
    fn estimates_agree_with_the_exact_value() {
        // z-test on the mean with the exact standard error sqrt(Var / n): within 4 of them.
        let count = 200_000;
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED] {
            let problem = problem(case);
            for estimator in Estimator::all(2.0, 0.1) {
                let run = problem.run(estimator, count, &SampleSource::independent(SEED)).expect("samples > 0");
                let exact = problem.exact();
                let standard_error = (run.exact_variance / count as f64).sqrt();
                assert!(
                    (run.estimate - exact).abs() <= 4.0 * standard_error + 1e-15 * exact,
                    "{case:?} {}: {} vs {exact}, se {standard_error:e}",
                    run.name,
                    run.estimate
                );
                assert!(run.seconds_per_sample > 0.0);
            }
        }
    }

    #[test]
    fn extreme_parameters_stay_finite() {
        let mut cases = Vec::new();
        for sigma in [1e-8, 1.0, 1e8] {
            cases.extend([
                (sigma, 30.0 * sigma, 31.0 * sigma),
                (sigma, -31.0 * sigma, -30.0 * sigma),
                (sigma, 30.0 * sigma, 30.0 * sigma * (1.0 + 1e-12)),
                (sigma, 30.0 * sigma, 30.0 * sigma + 1e12),
                (sigma, -5e11, 5e11),
                (sigma, 0.0, 1e12),
                (sigma, -3.0, 3.0),
                (sigma, 1.9 * sigma, 2.0 * sigma),
            ]);
        }
        for case in cases {
            let problem = problem(case);
            assert!(problem.log_exact().is_finite() && problem.exact().is_finite(), "{case:?}");
            for estimator in Estimator::all(2.0, 0.1) {
                let moments = problem.exact_moments(estimator);
                assert!(
                    moments.variance.is_finite() && moments.variance >= 0.0,
                    "{case:?} {}: {moments:?}",
                    estimator.name()
                );
                assert!(moments.relative_variance.is_finite() && moments.relative_variance >= 0.0);
                assert!((moments.relative_mean - 1.0).abs() < 1e-6, "{case:?} {}: {moments:?}", estimator.name());
                let run = problem.run(estimator, 1000, &SampleSource::independent(SEED)).expect("samples > 0");
                for value in [
                    run.estimate,
                    run.std_error.unwrap_or(f64::NAN),
                    run.variance,
                    run.relative_variance,
                    run.relative_error,
                ] {
                    assert!(value.is_finite() && value >= 0.0, "{case:?} {}: {run:?}", run.name);
                }
            }
        }
    }

    #[test]
    fn a_progressive_run_passes_through_the_fixed_length_runs() {
        let problem = problem(MIXED);
        let estimator = Estimator::all(2.0, 0.1)[4];
        let points = problem
            .convergence(estimator, &checkpoints_up_to(1000), &SampleSource::independent(SEED))
            .expect("valid checkpoints");
        assert_eq!(points.iter().map(|point| point.samples).collect::<Vec<_>>(), [10, 30, 100, 300, 1000]);
        for point in [points[1], points[4]] {
            let run = problem.run(estimator, point.samples, &SampleSource::independent(SEED)).expect("samples > 0");
            assert_eq!(run.estimate.to_bits(), point.estimate.to_bits());
            assert_eq!(run.relative_error.to_bits(), point.relative_error.to_bits());
        }
        assert_eq!(checkpoints_up_to(5), [5]);
        assert_eq!(checkpoints_up_to(1_000_000).len(), 11);
    }
}
