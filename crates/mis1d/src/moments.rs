//! The exact mean and variance of one sample of each estimator: a closed form for f-sampling,
//! global adaptive Gauss–Kronrod quadrature over [a, b] for the others, with breakpoints where the
//! integrands have their features (the density's peak, the jumps of the maximum and cutoff
//! weights).

use crate::estimator::Estimator;
use crate::problem::Mis1dProblem;
use crate::quadrature;

/// Relative tolerance of the adaptive quadrature behind the exact moments. The MIS weights are
/// f32, as in the renderer, so the MIS integrands carry ~1e-7 relative steps that no tolerance
/// below that can resolve; the cap on intervals then ends the refinement.
const QUADRATURE_TOLERANCE: f64 = 1e-11;
/// Most intervals the adaptive quadrature may split one integral into.
const QUADRATURE_MAX_INTERVALS: usize = 2000;
/// ln f beyond which the density is below every f64 relative to its largest value on [a, b]:
/// the geometric grid of quadrature breakpoints stops there.
const NEGLIGIBLE_LOG_DENSITY: f64 = 800.0;

/// The exact first two moments of one sample of an estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactMoments {
    /// E F / I: 1 for an unbiased estimator (up to the f32 rounding of the MIS weights).
    pub relative_mean: f64,
    /// Var F / I², representable even where I² underflows.
    pub relative_variance: f64,
    /// Var F (0 where it is below the smallest f64).
    pub variance: f64,
}

impl Mis1dProblem {
    /// The exact mean and variance of one sample of `estimator`.
    #[must_use]
    pub fn exact_moments(&self, estimator: Estimator) -> ExactMoments {
        match estimator {
            // F = g(x) 1[x in [a, b]]: E F² = I / (b - a), so Var = I (1 - D) / (b - a).
            Estimator::SampleF => ExactMoments {
                relative_mean: 1.0,
                relative_variance: self.outside_mass * self.inverse_mass,
                variance: self.outside_mass * (self.log_exact - self.log_width).exp(),
            },
            _ => self.quadrature_moments(estimator),
        }
    }

    /// Exact moments by adaptive quadrature over [a, b], where every integrand lives.
    ///
    /// With independent draws Var F = Var T_f + Var T_g. In units of I, with means over ŝ on
    /// [a, b] (so that mean(r) = 1):
    /// - μ_f = mean(w_f r), and Var T_f / I² = A / D with
    ///   A = mean(r (w_f - D μ_f)²) + D (1 - D) μ_f², the (T - E T)² form including the mass
    ///   outside [a, b], so that nothing cancels when T_f is nearly constant;
    /// - μ_g = mean(w_g r) = 1 - c + e with c = mean(1 - w_g), e = mean(w_g (r - 1)), and
    ///   Var T_g / I² = mean((w_g (r - 1) - (1 - w_g) + c - e)²), which stays accurate when
    ///   r - 1 is 1e-10 (narrow intervals) because r - 1 comes from expm1.
    pub(crate) fn quadrature_moments(&self, estimator: Estimator) -> ExactMoments {
        let breakpoints = self.breakpoints(estimator);
        let (low, high) = self.offset_range;
        let mean = |integrand: &dyn Fn(f64) -> f64| {
            quadrature::integrate(integrand, &breakpoints, QUADRATURE_TOLERANCE, QUADRATURE_MAX_INTERVALS).value
                / (high - low)
        };
        let point = |offset: f64| {
            let (relative, relative_minus_one) = self.relative_density(offset);
            let (weight_f, weight_g) = estimator.weights(self.log_pdf_ratio(offset));
            (relative, relative_minus_one, weight_f, weight_g)
        };
        let mass = self.mass();

        let mean_f = mean(&|offset| {
            let (relative, _, weight_f, _) = point(offset);
            weight_f * relative
        });
        let missing_g = mean(&|offset| 1.0 - point(offset).3);
        let excess_g = mean(&|offset| {
            let (_, relative_minus_one, _, weight_g) = point(offset);
            weight_g * relative_minus_one
        });
        let spread_f = mean(&|offset| {
            let (relative, _, weight_f, _) = point(offset);
            let deviation = weight_f - mass * mean_f;
            relative * deviation * deviation
        });
        let variance_g = mean(&|offset| {
            let (_, relative_minus_one, _, weight_g) = point(offset);
            let deviation = weight_g * relative_minus_one - (1.0 - weight_g) + (missing_g - excess_g);
            deviation * deviation
        });
        let spread_f = spread_f + mass * self.outside_mass * mean_f * mean_f;
        ExactMoments {
            relative_mean: mean_f + (1.0 - missing_g) + excess_g,
            relative_variance: spread_f * self.inverse_mass + variance_g,
            // Var T_f = (I / (b - a)) A: no 1/D, which may overflow where I² underflows.
            variance: spread_f * (self.log_exact - self.log_width).exp() + variance_g * (2.0 * self.log_exact).exp(),
        }
    }

    /// Where the quadrature splits [a, b]: a geometric grid in ŝ around the density's maximum
    /// (so that a peak of width 1e-8 in an interval of width 6, or a decay length 1/30 in an
    /// interval of width 1e12, is seen by the first rule), and the points where f / g equals
    /// 1, α or 1/α, where the maximum and cutoff weights jump.
    fn breakpoints(&self, estimator: Estimator) -> Vec<f64> {
        let (low, high) = self.offset_range;
        let mut points = vec![low, high];
        let near = self.reference_std.abs();
        let mut distance = 0.125 / (1.0 + near);
        for _ in 0..400 {
            points.extend([distance, -distance]);
            if distance * (2.0 * near + distance) * 0.5 > NEGLIGIBLE_LOG_DENSITY || distance > high - low {
                break;
            }
            distance *= 2.0;
        }
        if let Estimator::Mis(weighting) = estimator {
            let alpha = f64::from(weighting.cutoff_alpha);
            let mut levels = vec![0.0];
            if alpha > 0.0 {
                levels.extend([alpha.ln(), -alpha.ln()]);
            }
            for level in levels {
                points.extend(self.offsets_where_log_pdf_ratio_is(level));
            }
        }
        points.retain(|point| (low..=high).contains(point));
        points.sort_by(f64::total_cmp);
        points.dedup();
        points
    }

    /// The offsets ŝ where ln(f/g) = `level`: δ(ŝ) = c with c = level - ρ(0), i.e.
    /// x̂² = p̂² - 2c, each root taken in the form that does not cancel.
    fn offsets_where_log_pdf_ratio_is(&self, level: f64) -> Vec<f64> {
        let c = level - self.log_pdf_ratio(0.0);
        let p = self.reference_std;
        let square = p * p - 2.0 * c;
        if square.is_nan() || square < 0.0 {
            return Vec::new();
        }
        let root = square.sqrt();
        let near_root = if root + p.abs() > 0.0 { -2.0 * c / (root + p.abs()) } else { 0.0 };
        let far_root = -(root + p.abs());
        // Offsets point away from 0 for p > 0 and towards it for p < 0: mirror.
        if p < 0.0 {
            vec![-near_root, -far_root]
        } else {
            vec![near_root, far_root]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::special::normal_tail;
    use crate::test_cases::{excesses, problem, relative_error, MIXED, NARROW_INTERVAL, NARROW_NORMAL, SEED};
    use pathlab_render::heuristic::{Heuristic, MisWeighting};

    #[test]
    fn quadrature_moments_match_closed_forms() {
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED, (1.0, 30.0, 31.0)] {
            let problem = problem(case);
            // f-sampling: Var / I² = (1 - D) / D; the quadrature path knows nothing of it.
            let by_quadrature = problem.quadrature_moments(Estimator::SampleF);
            let closed = problem.exact_moments(Estimator::SampleF);
            // 1e-30 absolute: (1 - D μ_f)² with μ_f = 1 ± ε where the variance is 0.
            let tolerance = 1e-9 * closed.relative_variance + 1e-30;
            assert!(
                (by_quadrature.relative_variance - closed.relative_variance).abs() <= tolerance,
                "{case:?}: {} vs {}",
                by_quadrature.relative_variance,
                closed.relative_variance
            );
            assert!((by_quadrature.relative_mean - 1.0).abs() < 1e-10);
        }
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED] {
            // g-sampling: E F² = ∫ f² / (b - a), and f² = N(0, σ/√2) / (2σ√π), so
            // Var / I² = (Φ(√2 b̂) - Φ(√2 â)) / (2σ√π (b - a) I²) - 1 (fine where it does not cancel).
            let problem = problem(case);
            let (sigma, a, b) = case;
            let square_mass =
                normal_tail(-b * 2f64.sqrt() / sigma).mul_add(-1.0, normal_tail(-a * 2f64.sqrt() / sigma)).abs();
            let exact = problem.exact();
            let closed = square_mass / (2.0 * sigma * std::f64::consts::PI.sqrt() * (b - a) * exact * exact) - 1.0;
            let by_quadrature = problem.exact_moments(Estimator::SampleG).relative_variance;
            assert!(relative_error(by_quadrature, closed) < 1e-9, "{case:?}: {by_quadrature} vs {closed}");
        }
    }

    #[test]
    fn narrow_intervals_keep_their_tiny_variance() {
        // f varies linearly to first order over a narrow interval: r - 1 ≈ -m̂ t for t uniform on
        // [-ĥ, ĥ], so Var / I² = (m̂ ĥ)²/3 (next term relatively (ĥ/m̂)²/15). Here the variance is
        // 1e-20 of I², far below the 1e-16 at which E F² - I² would have cancelled to noise.
        let (a, b) = (30.0, 30.000_000_000_030_003);
        let problem = problem((1.0, a, b));
        let (midpoint, half_width) = (0.5 * (a + b), 0.5 * (b - a));
        let linear = (midpoint * half_width).powi(2) / 3.0;
        let relative = problem.exact_moments(Estimator::SampleG).relative_variance;
        assert!(relative_error(relative, linear) < 1e-8, "{relative:e} vs {linear:e}");
        // Symmetric about the peak the linear term vanishes: Var(x̂²/2) = ĥ⁴/45.
        let centred = self::problem((1e8, -3.0, 3.0));
        let relative = centred.exact_moments(Estimator::SampleG).relative_variance;
        let quartic = (3e-8f64).powi(4) / 45.0;
        assert!(relative_error(relative, quartic) < 1e-8, "{relative:e} vs {quartic:e}");
        // And the samples see it too, because they are accumulated as r - 1.
        let run =
            problem.run(Estimator::SampleG, 100_000, &crate::SampleSource::independent(SEED)).expect("samples > 0");
        assert!(relative_error(run.relative_variance, linear) < 0.02, "{:e}", run.relative_variance);
    }

    #[test]
    fn sample_variance_matches_exact_variance() {
        // z-test on the variance: the sample variance s² of n samples has standard error
        // sqrt((μ₄ - σ⁴) / n), μ₄ the fourth central moment (estimated from the same samples).
        // The exact variance must lie within 5 of those. Fixed seed: the test cannot flake.
        let count = 200_000;
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED] {
            let problem = problem(case);
            for estimator in Estimator::all(2.0, 0.1) {
                let samples = excesses(&problem, estimator, count);
                let n = count as f64;
                let mean = samples.iter().sum::<f64>() / n;
                let variance = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
                let fourth = samples.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
                let standard_error = ((fourth - variance * variance).max(0.0) / n).sqrt();
                let exact = problem.exact_moments(estimator).relative_variance;
                assert!(
                    (variance - exact).abs() <= 5.0 * standard_error,
                    "{case:?} {}: s² = {variance:e}, exact {exact:e}, se {standard_error:e}",
                    estimator.name()
                );
            }
        }
    }

    #[test]
    fn every_mis_estimator_is_unbiased_by_its_exact_moments() {
        // E F / I from the quadrature: the weights sum to one, so 1 up to their f32 rounding.
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED, (1.0, 30.0, 31.0), (1e-8, 0.0, 1e12)] {
            let problem = problem(case);
            for estimator in Estimator::all(2.0, 0.1) {
                let mean = problem.exact_moments(estimator).relative_mean;
                assert!((mean - 1.0).abs() < 1e-6, "{case:?} {}: {mean}", estimator.name());
            }
        }
        // A biased weighting shows: the cutoff heuristic with alpha > 1 gives both strategies 0
        // where their pdfs are close, and the quadrature must see the missing mass.
        let biased = Estimator::Mis(MisWeighting { heuristic: Heuristic::Cutoff, beta: 2.0, cutoff_alpha: 5.0 });
        assert!(problem(MIXED).exact_moments(biased).relative_mean < 0.999);
    }

    #[test]
    fn balance_heuristic_obeys_veachs_bound() {
        // Veach 1997, theorem 9.2: with one sample per strategy, the balance heuristic's variance
        // exceeds that of any other weighting (pure f and pure g included) by at most
        // (1/min nᵢ - 1/Σ nᵢ) I² = I²/2.
        let balance = Estimator::all(2.0, 0.1)[3];
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED, (1.0, 30.0, 31.0), (1e-8, -3.0, 3.0)] {
            let problem = problem(case);
            let relative = |estimator| problem.exact_moments(estimator).relative_variance;
            let best = relative(Estimator::SampleF).min(relative(Estimator::SampleG));
            assert!(relative(balance) <= best + 0.5, "{case:?}: {} vs {best}", relative(balance));
        }
        // On the first slide g is far better than f, and the power and maximum heuristics
        // follow it to within a percent.
        let problem = problem(NARROW_INTERVAL);
        let sample_g = problem.exact_moments(Estimator::SampleG).relative_variance;
        for estimator in [Estimator::all(2.0, 0.1)[4], Estimator::all(2.0, 0.1)[5]] {
            let relative = problem.exact_moments(estimator).relative_variance;
            assert!(relative_error(relative, sample_g) < 0.01, "{}: {relative} vs {sample_g}", estimator.name());
        }
    }
}
