//! pathlab's one-dimensional MIS laboratory: the example of the CS295 lecture "Monte Carlo Path
//! Tracing II" (Shuang Zhao, UC Irvine, 2017), I = ∫ f(x) g(x) dx with f the normal density
//! N(0, σ) and g the uniform density on [a, b], estimated by sampling f, by sampling g, and by one
//! sample of each combined with every MIS heuristic of the renderer (Veach 1997, section 9.2),
//! each measured variance next to the exact one.
//!
//! Each estimator can draw its samples with any of the renderer's samplers (independent,
//! stratified, Owen-scrambled Sobol), so stratification can be seen beside MIS; for the
//! correlated samplers the error of the mean comes from independently randomised replicas.
//!
//! The pieces, one concept a file: the [`problem`] with its exact value (`exact_value`), the
//! [`estimator`]s, their exact [`moments`] by [`quadrature`], the [`sample_source`] of their
//! uniform numbers, a [`run`] of one estimator (Welford sums in `running_moments`, the
//! [`replica_error`] of its mean), and the [`lab`] run of all seven; the [`error`] that a bad
//! parameter gives, and the [`special`] functions of the normal distribution that all of it is
//! computed with (the test statistics of `pathlab-testkit` use them too).

pub mod error;
pub mod estimator;
mod exact_value;
pub mod lab;
pub mod moments;
pub mod problem;
pub mod quadrature;
pub mod replica_error;
pub mod run;
mod running_moments;
pub mod sample_source;
pub mod special;

#[cfg(test)]
mod test_cases;

pub use error::Mis1dError;
pub use estimator::Estimator;
pub use lab::{run_lab, Mis1dConfig, Mis1dReport};
pub use moments::ExactMoments;
pub use problem::Mis1dProblem;
pub use replica_error::ReplicaError;
pub use run::{checkpoints_up_to, ConvergencePoint, EstimatorRun};
pub use sample_source::SampleSource;
