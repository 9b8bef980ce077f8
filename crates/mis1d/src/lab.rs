//! A laboratory run: the parameters of one problem and its sampler, checked together, and the
//! report of all seven estimators on it, in [`Estimator::all`] order.

use pathlab_render::film::ErrorEstimate;
use pathlab_render::sampler::Sampler;

use crate::error::Mis1dError;
use crate::estimator::Estimator;
use crate::problem::Mis1dProblem;
use crate::run::EstimatorRun;
use crate::sample_source::SampleSource;

/// Everything one laboratory run needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mis1dConfig {
    /// Standard deviation of f.
    pub sigma: f64,
    /// Left end of g's interval.
    pub a: f64,
    /// Right end of g's interval.
    pub b: f64,
    /// Samples per estimator.
    pub samples: u64,
    /// Seed of every randomisation.
    pub seed: u64,
    /// How the numbers of each estimator's samples are placed.
    pub sampler: Sampler,
    /// Independently randomised replicas of the stratified and Sobol samplers (ignored by the
    /// independent one).
    pub replicas: u32,
    /// Exponent of the power heuristic.
    pub beta: f32,
    /// Threshold of the cutoff heuristic.
    pub cutoff_alpha: f32,
}

impl Mis1dConfig {
    /// The problem and the seven estimators, after checking every parameter.
    ///
    /// # Errors
    /// Any invalid parameter (see [`Mis1dError`]).
    pub fn validate(&self) -> Result<(Mis1dProblem, [Estimator; 7]), Mis1dError> {
        self.source().check(self.samples)?;
        if !self.beta.is_finite() {
            return Err(Mis1dError::InvalidBeta(self.beta));
        }
        if !(0.0..=1.0).contains(&self.cutoff_alpha) {
            return Err(Mis1dError::InvalidCutoffAlpha(self.cutoff_alpha));
        }
        let problem = Mis1dProblem::new(self.sigma, self.a, self.b)?;
        Ok((problem, Estimator::all(self.beta, self.cutoff_alpha)))
    }

    /// The sampler, replicas and seed of every estimator's samples.
    #[must_use]
    pub const fn source(&self) -> SampleSource {
        SampleSource { sampler: self.sampler, replicas: self.replicas, seed: self.seed }
    }
}

/// The laboratory's result: the exact value and one run per estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct Mis1dReport {
    /// The sampler of every estimator.
    pub sampler: Sampler,
    /// Where each estimator's standard error comes from.
    pub error_estimate: ErrorEstimate,
    /// I.
    pub exact: f64,
    /// ln I.
    pub log_exact: f64,
    /// One run per estimator, in [`Estimator::all`] order.
    pub estimators: Vec<EstimatorRun>,
}

/// Runs all seven estimators on one problem.
///
/// # Errors
/// Any invalid parameter (see [`Mis1dError`]).
pub fn run_lab(config: &Mis1dConfig) -> Result<Mis1dReport, Mis1dError> {
    let (problem, estimators) = config.validate()?;
    let source = config.source();
    let runs = estimators
        .iter()
        .map(|&estimator| problem.run(estimator, config.samples, &source))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Mis1dReport {
        sampler: config.sampler,
        error_estimate: source.error_estimate(),
        exact: problem.exact(),
        log_exact: problem.log_exact(),
        estimators: runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_cases::{problem, relative_error, NARROW_INTERVAL, SEED};

    #[test]
    fn invalid_parameters_are_rejected() {
        use Mis1dError as E;
        assert_eq!(Mis1dProblem::new(0.0, 0.0, 1.0).err(), Some(E::NonPositiveSigma(0.0)));
        assert_eq!(Mis1dProblem::new(-1.0, 0.0, 1.0).err(), Some(E::NonPositiveSigma(-1.0)));
        assert!(matches!(Mis1dProblem::new(1.0, f64::NAN, 1.0), Err(E::NonFinite { name: "a", .. })));
        assert!(matches!(Mis1dProblem::new(1.0, 0.0, f64::INFINITY), Err(E::NonFinite { name: "b", .. })));
        assert!(matches!(Mis1dProblem::new(f64::INFINITY, 0.0, 1.0), Err(E::NonFinite { name: "sigma", .. })));
        assert_eq!(Mis1dProblem::new(1.0, 2.0, 2.0).err(), Some(E::EmptyInterval { a: 2.0, b: 2.0 }));
        assert_eq!(Mis1dProblem::new(1.0, 3.0, 2.0).err(), Some(E::EmptyInterval { a: 3.0, b: 2.0 }));
        assert!(matches!(Mis1dProblem::new(1.0, -f64::MAX, f64::MAX), Err(E::WidthOverflow { .. })));
        assert!(matches!(Mis1dProblem::new(1e-200, 1.0, 2.0), Err(E::TooFarOut(_))));
        assert!(matches!(Mis1dProblem::new(1.0, 0.0, 1e-300), Err(E::TooNarrow(_))));
        let valid = problem(NARROW_INTERVAL);
        let independent = SampleSource::independent(SEED);
        assert_eq!(valid.run(Estimator::SampleG, 0, &independent).err(), Some(E::ZeroSamples));
        assert_eq!(valid.convergence(Estimator::SampleG, &[], &independent).err(), Some(E::ZeroSamples));
        let config = Mis1dConfig {
            sigma: 1.0,
            a: 1.9,
            b: 2.0,
            samples: 10,
            seed: 1,
            beta: 2.0,
            cutoff_alpha: 0.1,
            sampler: Sampler::Independent,
            replicas: 4,
        };
        assert!(config.validate().is_ok());
        assert_eq!(run_lab(&Mis1dConfig { samples: 0, ..config }).err(), Some(E::ZeroSamples));
        assert!(matches!(run_lab(&Mis1dConfig { beta: f32::NAN, ..config }), Err(E::InvalidBeta(_))));
        assert_eq!(run_lab(&Mis1dConfig { cutoff_alpha: 1.5, ..config }).err(), Some(E::InvalidCutoffAlpha(1.5)));
        assert!(E::TooFarOut(1e200).to_string().contains("1e150"));
        // Replicas: at least one, and a divisor of the samples where they carry the error; the
        // independent sampler takes none, so any count goes with it.
        for sampler in [Sampler::Stratified, Sampler::Sobol] {
            let correlated = Mis1dConfig { sampler, replicas: 4, ..config };
            let error = run_lab(&correlated).expect_err("10 samples in 4 replicas");
            assert_eq!(error, E::SamplesNotMultipleOfReplicas { samples: 10, replicas: 4, sampler: sampler.name() });
            let message = error.to_string();
            assert!(message.contains("samples 10") && message.contains("replicas 4"), "{message}");
            assert!(run_lab(&Mis1dConfig { replicas: 5, ..correlated }).is_ok());
            assert!(run_lab(&Mis1dConfig { replicas: 1, ..correlated }).is_ok(), "one replica: not estimated");
            assert_eq!(run_lab(&Mis1dConfig { replicas: 0, ..correlated }).err(), Some(E::ZeroReplicas));
            assert_eq!(
                valid.convergence(Estimator::SampleG, &[10], &SampleSource { sampler, replicas: 0, seed: 1 }).err(),
                Some(E::ZeroReplicas)
            );
        }
        assert!(run_lab(&Mis1dConfig { replicas: 3, ..config }).is_ok());
    }

    #[test]
    fn report_lists_every_estimator_once_in_order() {
        let config = Mis1dConfig {
            sigma: 1.0,
            a: 1.9,
            b: 2.0,
            samples: 100,
            seed: 1,
            beta: 2.0,
            cutoff_alpha: 0.1,
            sampler: Sampler::Independent,
            replicas: 4,
        };
        let report = run_lab(&config).expect("valid config");
        let names: Vec<_> = report.estimators.iter().map(|run| run.name).collect();
        assert_eq!(names, ["f", "g", "mis-constant", "mis-balance", "mis-power", "mis-maximum", "mis-cutoff"]);
        let indices: Vec<_> = Estimator::all(2.0, 0.1).iter().map(Estimator::stream_index).collect();
        assert_eq!(indices, [0, 1, 2, 3, 4, 5, 6]);
        assert!(relative_error(report.exact, 5.966_427_867_822_593e-2) < 1e-14);
    }
}
