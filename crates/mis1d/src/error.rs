//! Why a laboratory run cannot start: every parameter is checked before anything is sampled, so
//! bad input is an error naming the parameter, never a NaN in a report.

/// Why a laboratory run cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Mis1dError {
    /// A parameter is infinite or not a number.
    #[error("{name} must be a finite number, got {value}")]
    NonFinite {
        /// The parameter's name on the command line.
        name: &'static str,
        /// The value it was given.
        value: f64,
    },
    /// The normal density needs a positive standard deviation.
    #[error("sigma must be positive, got {0}")]
    NonPositiveSigma(f64),
    /// The uniform density needs a < b.
    #[error("the interval needs a < b, got a = {a}, b = {b}")]
    EmptyInterval {
        /// Left end.
        a: f64,
        /// Right end.
        b: f64,
    },
    /// b - a is larger than the largest f64.
    #[error("the interval width b - a overflows f64 (a = {a}, b = {b})")]
    WidthOverflow {
        /// Left end.
        a: f64,
        /// Right end.
        b: f64,
    },
    /// The interval reaches so far out that (x / σ)² overflows.
    #[error("|a|/sigma and |b|/sigma must be at most 1e150, got {0:e}")]
    TooFarOut(f64),
    /// The interval is too narrow for (b - a) / σ to be a normal f64.
    #[error("(b - a)/sigma must be at least 1e-280, got {0:e}")]
    TooNarrow(f64),
    /// No samples requested.
    #[error("the number of samples must be at least 1")]
    ZeroSamples,
    /// No replicas requested.
    #[error("replicas must be at least 1, got 0")]
    ZeroReplicas,
    /// The replicas of a stratified or Sobol run must be of equal size.
    #[error(
        "samples {samples} is not a multiple of replicas {replicas}: sampler={sampler} estimates the error from equal replicas (sample i in replica i mod {replicas})"
    )]
    SamplesNotMultipleOfReplicas {
        /// Samples per estimator.
        samples: u64,
        /// Replicas asked for.
        replicas: u32,
        /// The sampler's name.
        sampler: &'static str,
    },
    /// The power heuristic's exponent is infinite or not a number.
    #[error("beta must be a finite number, got {0}")]
    InvalidBeta(f32),
    /// The cutoff heuristic's threshold is outside [0, 1], where the weights would not sum to one.
    #[error("cutoff alpha must lie in [0, 1], got {0}")]
    InvalidCutoffAlpha(f32),
}
