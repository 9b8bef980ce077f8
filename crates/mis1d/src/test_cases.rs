//! The problems, seed and helpers that the unit tests of every module share.

use pathlab_render::sampler::SampleStream;

use crate::estimator::Estimator;
use crate::problem::Mis1dProblem;

/// The two cases of the 1D example of Zhao's CS295 lecture (see the crate documentation): a narrow interval in
/// a wide normal, and a narrow normal in a wide interval.
pub(crate) const NARROW_INTERVAL: (f64, f64, f64) = (1.0, 1.9, 2.0);
pub(crate) const NARROW_NORMAL: (f64, f64, f64) = (0.05, -3.0, 3.0);
/// A case where neither strategy dominates everywhere.
pub(crate) const MIXED: (f64, f64, f64) = (1.0, -0.5, 3.0);
pub(crate) const SEED: u64 = 20_240_611;

pub(crate) fn problem((sigma, a, b): (f64, f64, f64)) -> Mis1dProblem {
    Mis1dProblem::new(sigma, a, b).expect("valid parameters")
}

pub(crate) fn relative_error(computed: f64, reference: f64) -> f64 {
    (computed / reference - 1.0).abs()
}

/// The samples F / I - 1 of one estimator, as `run` draws them.
pub(crate) fn excesses(problem: &Mis1dProblem, estimator: Estimator, count: u64) -> Vec<f64> {
    (0..count)
        .map(|sample| {
            let mut stream = SampleStream::new(SEED, estimator.stream_index(), sample);
            problem.sample_excess(estimator, &mut stream)
        })
        .collect()
}
