//! The laboratory's problem: I = ∫ f(x) g(x) dx with f the normal density N(0, σ) and g the
//! uniform density on [a, b], with its exact value and its two sampling strategies.
//!
//! Everything is computed relative to the exact value, in log space where it could underflow:
//! I = (Φ(b/σ) - Φ(a/σ)) / (b - a) is about 1e-198 for a = 30σ, and I², which a variance needs,
//! is below the smallest f64. Samples are therefore accumulated as F / I - 1 (which also keeps
//! full resolution where F / I - 1 is 1e-10), and variances are reported both relative to I²
//! (always representable) and absolute (which may then round to 0, the correctly rounded value).
//!
//! Coordinates: positions are standardised (x̂ = x / σ) and measured from the point p of [a, b]
//! nearest to 0, where the normal density is largest: ŝ = (x - p) / σ. Then
//! ln f(x) - ln f(p) = -ŝ (2 p̂ + ŝ) / 2 holds without the cancellation of -x̂²/2 + p̂²/2, which is
//! what keeps an interval of width 1e-12 |a| at a = 30σ accurate.

use crate::error::Mis1dError;
use crate::estimator::Estimator;
use crate::exact_value::StandardisedInterval;
use crate::sample_source::SampleNumbers;
use crate::special::{inverse_normal_cdf, normal_tail};

/// Largest |a| / σ or |b| / σ accepted: its square must stay finite.
const MAX_STANDARDISED: f64 = 1e150;
/// Smallest (b - a) / σ accepted: below it the width is not a normal f64 any more.
const MIN_STANDARDISED_WIDTH: f64 = 1e-280;

/// The integral ∫ N(0, σ)(x) U\[a, b\](x) dx with everything precomputed that sampling and the
/// exact moments need.
#[derive(Clone, Copy, Debug)]
pub struct Mis1dProblem {
    sigma: f64,
    a: f64,
    b: f64,
    /// ln(b - a).
    pub(crate) log_width: f64,
    /// p: the point of [a, b] nearest to 0.
    reference: f64,
    /// p / σ.
    pub(crate) reference_std: f64,
    /// ŝ at a and at b.
    pub(crate) offset_range: (f64, f64),
    /// ln I.
    pub(crate) log_exact: f64,
    /// ln D, D = I (b - a) the normal probability of [a, b].
    log_mass: f64,
    /// 1 / D, the f estimator's value F / I on a hit.
    pub(crate) inverse_mass: f64,
    /// 1 - D, computed as the sum of the two tails so that it is accurate when D is near 1.
    pub(crate) outside_mass: f64,
    /// ln f(p) - ln I: r(ŝ) = f(x) / I = exp(this + δ(ŝ)).
    log_relative_density_at_reference: f64,
}

impl Mis1dProblem {
    /// Checks the parameters and computes the exact value.
    ///
    /// # Errors
    /// Non-finite input, σ ≤ 0, a ≥ b, and intervals so wide, far or narrow that f64 cannot
    /// represent them relative to σ.
    pub fn new(sigma: f64, a: f64, b: f64) -> Result<Self, Mis1dError> {
        for (name, value) in [("sigma", sigma), ("a", a), ("b", b)] {
            if !value.is_finite() {
                return Err(Mis1dError::NonFinite { name, value });
            }
        }
        if sigma <= 0.0 {
            return Err(Mis1dError::NonPositiveSigma(sigma));
        }
        if a >= b {
            return Err(Mis1dError::EmptyInterval { a, b });
        }
        let width = b - a;
        if !width.is_finite() {
            return Err(Mis1dError::WidthOverflow { a, b });
        }
        let (a_std, b_std) = (a / sigma, b / sigma);
        let farthest = a_std.abs().max(b_std.abs());
        // An overflow of a / sigma to infinity is rejected here too.
        if !farthest.is_finite() || farthest > MAX_STANDARDISED {
            return Err(Mis1dError::TooFarOut(farthest));
        }
        let width_std = width / sigma;
        if width_std < MIN_STANDARDISED_WIDTH {
            return Err(Mis1dError::TooNarrow(width_std));
        }
        let log_width = width.ln();
        let (reference, offset_range) = if a >= 0.0 {
            (a, (0.0, width_std))
        } else if b <= 0.0 {
            (b, (-width_std, 0.0))
        } else {
            (0.0, (a_std, b_std))
        };
        let interval = StandardisedInterval {
            a: a_std,
            b: b_std,
            width: width_std,
            midpoint: (0.5 * a + 0.5 * b) / sigma,
            reference: reference / sigma,
        };
        let (log_mass, log_relative_density_at_reference) =
            if interval.is_narrow() { interval.logs_around_midpoint() } else { interval.logs_from_tails() };

        Ok(Self {
            sigma,
            a,
            b,
            log_width,
            reference,
            reference_std: interval.reference,
            offset_range,
            log_exact: log_mass - log_width,
            log_mass,
            inverse_mass: (-log_mass).exp(),
            outside_mass: normal_tail(-a_std) + normal_tail(b_std),
            log_relative_density_at_reference,
        })
    }

    /// The standard deviation σ of f.
    #[must_use]
    pub const fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The interval [a, b] of g.
    #[must_use]
    pub const fn interval(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// The exact value I (0 when it is below the smallest f64; see [`Self::log_exact`]).
    #[must_use]
    pub fn exact(&self) -> f64 {
        self.log_exact.exp()
    }

    /// ln I, finite even where I underflows.
    #[must_use]
    pub const fn log_exact(&self) -> f64 {
        self.log_exact
    }

    /// D = Φ(b/σ) - Φ(a/σ), the probability that a sample of f lands in [a, b].
    #[must_use]
    pub fn mass(&self) -> f64 {
        self.log_mass.exp()
    }

    /// 1 - D, accurate also when D is within an ulp of 1.
    #[must_use]
    pub const fn outside_mass(&self) -> f64 {
        self.outside_mass
    }

    /// δ(ŝ) = ln f(p + σ ŝ) - ln f(p).
    fn log_density_offset(&self, offset: f64) -> f64 {
        -0.5 * offset * (2.0 * self.reference_std + offset)
    }

    /// r(ŝ) = f(x) / I and r - 1, each without cancellation.
    pub(crate) fn relative_density(&self, offset: f64) -> (f64, f64) {
        let log_ratio = self.log_relative_density_at_reference + self.log_density_offset(offset);
        (log_ratio.exp(), log_ratio.exp_m1())
    }

    /// ln(f(x) / g(x)) at offset ŝ: ln f(x) + ln(b - a) = ln D + ln r(ŝ).
    pub(crate) fn log_pdf_ratio(&self, offset: f64) -> f64 {
        self.log_mass + self.log_relative_density_at_reference + self.log_density_offset(offset)
    }

    /// A draw from f: its offset ŝ when it lands in [a, b], `None` otherwise. Normal samples come
    /// from inverting one 53-bit uniform, so they reach at most 8.21σ from 0 (Φ⁻¹(2⁻⁵³)).
    fn draw_f(&self, numbers: &mut impl SampleNumbers) -> Option<f64> {
        let x = self.sigma * inverse_normal_cdf(numbers.for_f());
        (self.a..=self.b).contains(&x).then(|| (x - self.reference) / self.sigma)
    }

    /// A draw from g as an offset ŝ.
    fn draw_g(&self, numbers: &mut impl SampleNumbers) -> f64 {
        let (low, high) = self.offset_range;
        (low + (high - low) * numbers.for_g()).min(high)
    }

    /// One sample of `estimator` in units of I, minus 1: F / I - 1. Accumulating the excess
    /// rather than F / I keeps full resolution when F / I - 1 is 1e-16 (g-sampling a narrow
    /// interval), where F / I itself would round to 1.
    pub(crate) fn sample_excess(&self, estimator: Estimator, numbers: &mut impl SampleNumbers) -> f64 {
        // The f strategy's contribution w_f g / I = w_f / D on a hit.
        let f_term = |offset: Option<f64>| match offset {
            Some(offset) => {
                let (weight_f, _) = estimator.weights(self.log_pdf_ratio(offset));
                // A zero weight must give 0 even when 1/D overflowed.
                if weight_f == 0.0 {
                    0.0
                } else {
                    weight_f * self.inverse_mass
                }
            }
            None => 0.0,
        };
        // The g strategy's contribution w_g f / I - 1 = w_g (r - 1) - (1 - w_g).
        let g_excess = |offset: f64| {
            let (_, weight_g) = estimator.weights(self.log_pdf_ratio(offset));
            weight_g * self.relative_density(offset).1 - (1.0 - weight_g)
        };
        match estimator {
            Estimator::SampleF => f_term(self.draw_f(numbers)) - 1.0,
            Estimator::SampleG => self.relative_density(self.draw_g(numbers)).1,
            Estimator::Mis(_) => {
                let first = f_term(self.draw_f(numbers));
                first + g_excess(self.draw_g(numbers))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::special::LN_SQRT_2PI;
    use crate::test_cases::{problem, relative_error, NARROW_INTERVAL, NARROW_NORMAL};

    #[test]
    fn exact_value_of_the_slide_cases_matches_independent_references() {
        // (Φ(2) - Φ(1.9)) / (2 - 1.9) with the f64 ends, from mpmath at 50 digits.
        let narrow_interval = problem(NARROW_INTERVAL);
        assert!(relative_error(narrow_interval.exact(), 5.966_427_867_822_593e-2) < 1e-14);
        // And by composite Simpson on φ itself, which shares no code with erfc.
        let panels = 2000;
        let (a, b) = (1.9f64, 2.0f64);
        let step = (b - a) / f64::from(panels);
        let density = |x: f64| (-0.5 * x * x - LN_SQRT_2PI).exp();
        let simpson: f64 = (0..panels)
            .map(|panel| {
                let left = a + step * f64::from(panel);
                step / 6.0 * (density(left) + 4.0 * density(left + 0.5 * step) + density(left + step))
            })
            .sum();
        assert!(relative_error(narrow_interval.exact(), simpson / (b - a)) < 1e-13);
        assert!((narrow_interval.mass() + narrow_interval.outside_mass() - 1.0).abs() < 1e-15);
        // ±60σ: D = 1 - 2Q(60) = 1 - 1e-784, so I = 1/6 to every digit.
        let narrow_normal = problem(NARROW_NORMAL);
        assert!(relative_error(narrow_normal.exact(), 1.0 / 6.0) < 1e-15);
        assert_eq!(narrow_normal.outside_mass(), 0.0);
    }

    #[test]
    fn exact_value_far_in_the_tails_matches_references() {
        // (sigma, a, b, ln I) from mpmath at 60 digits with the f64 inputs.
        let cases = [
            (1.0, 30.0, 31.0, -4.543_212_439_563_432_7e2),
            (1.0, -31.0, -30.0, -4.543_212_439_563_432_7e2),
            (1.0, 30.0, 30.000_000_000_030_003, -4.509_189_385_336_547_4e2),
            (1.0, 30.0, 1e12, -4.819_522_650_722_417_4e2),
            (1e-8, 3e-7, 3.000_000_000_003e-7, -4.324_982_577_897_023e2),
            (1e8, 3e9, 3.1e9, -4.727_419_247_002_956e2),
            (1.0, 1.9, 1.900_000_000_001, -2.723_938_533_205_622_7),
            (1.0, -1e12, 1e12, -2.832_416_829_648_849_4e1),
            (1e-8, -3.0, 3.0, -1.791_759_469_228_055),
        ];
        for (sigma, a, b, reference) in cases {
            let log_exact = problem((sigma, a, b)).log_exact();
            // 1e-12 absolute in ln I: the conditioning of I in a is (a/σ)² = 900 ulps.
            assert!((log_exact - reference).abs() < 1e-12, "sigma {sigma}, [{a}, {b}]: ln I = {log_exact}");
        }
        // Independently of mpmath: Q(30) - Q(31) by the asymptotic series
        // Q(x) = φ(x)/x (1 - 1/x² + 3/x⁴ - 15/x⁶ + 105/x⁸ - 945/x¹⁰), whose next term is 1e-17.
        let log_tail = |x: f64| {
            let series = [1.0, -1.0, 3.0, -15.0, 105.0, -945.0]
                .iter()
                .enumerate()
                .map(|(n, coefficient)| coefficient / x.powi(2 * n as i32))
                .sum::<f64>();
            -0.5 * x * x - LN_SQRT_2PI - x.ln() + series.ln()
        };
        let reference = log_tail(30.0) + (-(log_tail(31.0) - log_tail(30.0)).exp()).ln_1p();
        assert!((problem((1.0, 30.0, 31.0)).log_exact() - reference).abs() < 1e-12);
        assert!(relative_error(problem((1.0, 30.0, 31.0)).exact(), 4.906_713_927_147_917_6e-198) < 1e-12);
    }
}
