//! The one-dimensional MIS laboratory of the lecture: I = ∫ f(x) g(x) dx with f the normal
//! density N(0, σ) and g the uniform density on [a, b], estimated by sampling f, by sampling g,
//! and by one sample of each combined with every MIS heuristic (Veach 1997, section 9.2).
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

use std::time::Instant;

use crate::heuristic::{Heuristic, MisWeighting};
use crate::sampler::SampleStream;

use special::{erf, erfcx, inverse_normal_cdf, normal_tail, LN_SQRT_2PI};

/// Largest |a| / σ or |b| / σ accepted: its square must stay finite.
const MAX_STANDARDISED: f64 = 1e150;
/// Smallest (b - a) / σ accepted: below it the width is not a normal f64 any more.
const MIN_STANDARDISED_WIDTH: f64 = 1e-280;
/// An interval is "narrow" when ln f varies by at most this much over it (|m̂| ĥ + ĥ²/2); there
/// the mean of f is computed around the midpoint, elsewhere from the tail functions, whose
/// difference then loses at most about one digit.
const NARROW_SPREAD: f64 = 0.5;
/// Relative tolerance of the adaptive quadrature behind the exact moments. The MIS weights are
/// f32, as in the renderer, so the MIS integrands carry ~1e-7 relative steps that no tolerance
/// below that can resolve; the cap on intervals then ends the refinement.
const QUADRATURE_TOLERANCE: f64 = 1e-11;
/// Most intervals the adaptive quadrature may split one integral into.
const QUADRATURE_MAX_INTERVALS: usize = 2000;
/// ln f beyond which the density is below every f64 relative to its largest value on [a, b]:
/// the geometric grid of quadrature breakpoints stops there.
const NEGLIGIBLE_LOG_DENSITY: f64 = 800.0;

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
    /// The power heuristic's exponent is infinite or not a number.
    #[error("beta must be a finite number, got {0}")]
    InvalidBeta(f32),
    /// The cutoff heuristic's threshold is outside [0, 1], where the weights would not sum to one.
    #[error("cutoff alpha must lie in [0, 1], got {0}")]
    InvalidCutoffAlpha(f32),
}

/// One of the estimators of I that the laboratory compares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// x ~ N(0, σ), F = f g / f = g(x).
    SampleF,
    /// x ~ U[a, b], F = f g / g = f(x).
    SampleG,
    /// One draw from each, F = w_f(x1) g(x1) + w_g(x2) f(x2).
    Mis(MisWeighting),
}

impl Estimator {
    /// The seven estimators in report order: f, g, then MIS with every heuristic in
    /// `Heuristic::ALL` order.
    #[must_use]
    pub fn all(beta: f32, cutoff_alpha: f32) -> [Self; 7] {
        let mis = |heuristic| Self::Mis(MisWeighting { heuristic, beta, cutoff_alpha });
        let [constant, balance, power, maximum, cutoff] = Heuristic::ALL;
        [Self::SampleF, Self::SampleG, mis(constant), mis(balance), mis(power), mis(maximum), mis(cutoff)]
    }

    /// The name used in reports: `f`, `g` or `mis-<heuristic>`.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::SampleF => "f",
            Self::SampleG => "g",
            Self::Mis(weighting) => match weighting.heuristic {
                Heuristic::Constant => "mis-constant",
                Heuristic::Balance => "mis-balance",
                Heuristic::Power => "mis-power",
                Heuristic::Maximum => "mis-maximum",
                Heuristic::Cutoff => "mis-cutoff",
            },
        }
    }

    /// The `pixel_index` of this estimator's random streams: its position in [`Estimator::all`].
    #[must_use]
    pub fn stream_index(&self) -> u64 {
        match self {
            Self::SampleF => 0,
            Self::SampleG => 1,
            Self::Mis(weighting) => {
                let position = Heuristic::ALL.iter().position(|&h| h == weighting.heuristic).unwrap_or(0);
                2 + position as u64
            }
        }
    }

    /// (w_f, w_g) at a point where ln(f / g) = `log_pdf_ratio`.
    fn weights(&self, log_pdf_ratio: f64) -> (f64, f64) {
        match self {
            Self::SampleF => (1.0, 0.0),
            Self::SampleG => (0.0, 1.0),
            Self::Mis(weighting) => {
                // Both densities are positive on all of [a, b], so a ratio that underflows f32
                // is raised to its smallest normal value: 0 would read as "the other strategy
                // cannot produce this sample" and give the constant heuristic 1 instead of 1/2.
                // An overflow stays infinite, which every heuristic maps to its limit (0, or 1/2
                // for constant); capping it at f32::MAX instead would leave the balance
                // heuristic a weight of 3e-39 where the true one is 1e-196 and, divided by
                // D = 1e-198, a variance of 1e120 (Veach's bound in the tests catches that).
                let to_f32 = |ratio: f64| ratio.max(f64::from(f32::MIN_POSITIVE)) as f32;
                let f_over_g = to_f32(log_pdf_ratio.exp());
                let g_over_f = to_f32((-log_pdf_ratio).exp());
                (f64::from(weighting.weight(1.0, g_over_f)), f64::from(weighting.weight(1.0, f_over_g)))
            }
        }
    }
}

/// The integral ∫ N(0, σ)(x) U[a, b](x) dx with everything precomputed that sampling and the
/// exact moments need.
#[derive(Clone, Copy, Debug)]
pub struct Mis1dProblem {
    sigma: f64,
    a: f64,
    b: f64,
    /// ln(b - a).
    log_width: f64,
    /// p: the point of [a, b] nearest to 0.
    reference: f64,
    /// p / σ.
    reference_std: f64,
    /// ŝ at a and at b.
    offset_range: (f64, f64),
    /// ln I.
    log_exact: f64,
    /// ln D, D = I (b - a) the normal probability of [a, b].
    log_mass: f64,
    /// 1 / D, the f estimator's value F / I on a hit.
    inverse_mass: f64,
    /// 1 - D, computed as the sum of the two tails so that it is accurate when D is near 1.
    outside_mass: f64,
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
    fn relative_density(&self, offset: f64) -> (f64, f64) {
        let log_ratio = self.log_relative_density_at_reference + self.log_density_offset(offset);
        (log_ratio.exp(), log_ratio.exp_m1())
    }

    /// ln(f(x) / g(x)) at offset ŝ: ln f(x) + ln(b - a) = ln D + ln r(ŝ).
    fn log_pdf_ratio(&self, offset: f64) -> f64 {
        self.log_mass + self.log_relative_density_at_reference + self.log_density_offset(offset)
    }

    /// A draw from f: its offset ŝ when it lands in [a, b], `None` otherwise. Normal samples come
    /// from inverting one 53-bit uniform, so they reach at most 8.21σ from 0 (Φ⁻¹(2⁻⁵³)).
    fn draw_f(&self, stream: &mut SampleStream) -> Option<f64> {
        let x = self.sigma * inverse_normal_cdf(stream.next_f64());
        (self.a..=self.b).contains(&x).then(|| (x - self.reference) / self.sigma)
    }

    /// A draw from g as an offset ŝ.
    fn draw_g(&self, stream: &mut SampleStream) -> f64 {
        let (low, high) = self.offset_range;
        (low + (high - low) * stream.next_f64()).min(high)
    }

    /// One sample of `estimator` in units of I, minus 1: F / I - 1. Accumulating the excess
    /// rather than F / I keeps full resolution when F / I - 1 is 1e-16 (g-sampling a narrow
    /// interval), where F / I itself would round to 1.
    fn sample_excess(&self, estimator: Estimator, stream: &mut SampleStream) -> f64 {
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
            Estimator::SampleF => f_term(self.draw_f(stream)) - 1.0,
            Estimator::SampleG => self.relative_density(self.draw_g(stream)).1,
            Estimator::Mis(_) => {
                let first = f_term(self.draw_f(stream));
                first + g_excess(self.draw_g(stream))
            }
        }
    }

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
    fn quadrature_moments(&self, estimator: Estimator) -> ExactMoments {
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

    /// Runs `estimator` for `samples` samples with streams `SampleStream::new(seed, index, i)`.
    ///
    /// # Errors
    /// `samples == 0`.
    pub fn run(&self, estimator: Estimator, samples: u64, seed: u64) -> Result<EstimatorRun, Mis1dError> {
        if samples == 0 {
            return Err(Mis1dError::ZeroSamples);
        }
        let index = estimator.stream_index();
        warm_up(self, estimator, seed);
        let start = Instant::now();
        let mut moments = RunningMoments::default();
        for sample in 0..samples {
            let mut stream = SampleStream::new(seed, index, sample);
            moments.push(self.sample_excess(estimator, &mut stream));
        }
        let seconds = start.elapsed().as_secs_f64();
        let exact = self.exact();
        let exact_moments = self.exact_moments(estimator);
        let relative_variance = moments.variance();
        Ok(EstimatorRun {
            name: estimator.name(),
            samples,
            estimate: (1.0 + moments.mean) * exact,
            relative_error: moments.mean.abs(),
            std_error: (relative_variance / samples as f64).sqrt() * exact,
            variance: relative_variance * exact * exact,
            relative_variance,
            exact_variance: exact_moments.variance,
            exact_relative_variance: exact_moments.relative_variance,
            seconds_per_sample: seconds / samples as f64,
        })
    }

    /// One progressive run of `estimator`, reporting the running estimate at each of the
    /// increasing sample counts in `checkpoints` (the run for N is the first N samples of the
    /// run for a larger N, as in a progressive render).
    ///
    /// # Errors
    /// An empty list or a checkpoint of 0 samples.
    pub fn convergence(
        &self,
        estimator: Estimator,
        checkpoints: &[u64],
        seed: u64,
    ) -> Result<Vec<ConvergencePoint>, Mis1dError> {
        if checkpoints.is_empty() || checkpoints.contains(&0) {
            return Err(Mis1dError::ZeroSamples);
        }
        let exact = self.exact();
        let expected_relative_variance = self.exact_moments(estimator).relative_variance;
        let index = estimator.stream_index();
        let mut moments = RunningMoments::default();
        let mut points = Vec::with_capacity(checkpoints.len());
        warm_up(self, estimator, seed);
        let start = Instant::now();
        for &checkpoint in checkpoints {
            for sample in moments.count..checkpoint {
                let mut stream = SampleStream::new(seed, index, sample);
                moments.push(self.sample_excess(estimator, &mut stream));
            }
            let seconds = start.elapsed().as_secs_f64();
            let samples = moments.count as f64;
            points.push(ConvergencePoint {
                samples: moments.count,
                estimate: (1.0 + moments.mean) * exact,
                std_error: (moments.variance() / samples).sqrt() * exact,
                relative_error: moments.mean.abs(),
                expected_relative_error: (expected_relative_variance / samples).sqrt(),
                seconds,
            });
        }
        Ok(points)
    }
}

/// The interval in units of σ, with the quantities the exact value is computed from.
#[derive(Clone, Copy, Debug)]
struct StandardisedInterval {
    /// a / σ.
    a: f64,
    /// b / σ.
    b: f64,
    /// (b - a) / σ, from the unrounded width.
    width: f64,
    /// (a + b) / (2σ).
    midpoint: f64,
    /// p / σ, the point of the interval nearest to 0.
    reference: f64,
}

impl StandardisedInterval {
    /// Whether ln f varies by at most `NARROW_SPREAD` over the interval (|m̂| ĥ + ĥ²/2).
    fn is_narrow(&self) -> bool {
        let half_width = 0.5 * self.width;
        self.midpoint.abs() * half_width + 0.5 * half_width * half_width <= NARROW_SPREAD
    }

    /// (ln D, ln f(p) - ln I) from I = f(m) K, K the mean of exp(ln f - ln f(m)) over the
    /// interval: accurate however narrow the interval, as long as it is narrow.
    fn logs_around_midpoint(&self) -> (f64, f64) {
        let half_width = 0.5 * self.width;
        let log_mean = narrow_mean_minus_one(self.midpoint, half_width).ln_1p();
        // D = f(m) K (b - a) = φ(m̂) K (b - a) / σ.
        let log_mass = -0.5 * self.midpoint * self.midpoint - LN_SQRT_2PI + self.width.ln() + log_mean;
        // ln f(p) - ln f(m) = d (2 p̂ + d) / 2 with d = m̂ - p̂, taken exactly per case.
        let mid_offset = if self.a >= 0.0 {
            half_width
        } else if self.b <= 0.0 {
            -half_width
        } else {
            self.midpoint
        };
        (log_mass, 0.5 * mid_offset * (2.0 * self.reference + mid_offset) - log_mean)
    }

    /// (ln D, ln f(p) - ln I) from the normal tail functions: accurate for intervals that are not
    /// narrow, where the difference of the two tails loses at most a digit.
    fn logs_from_tails(&self) -> (f64, f64) {
        use std::f64::consts::{LN_2, SQRT_2};
        if self.a < 0.0 && self.b > 0.0 {
            // D = (erf(b̂/√2) + erf(-â/√2)) / 2: a sum of two positive terms, no cancellation.
            let log_mass = (0.5 * (erf(self.b / SQRT_2) + erf(-self.a / SQRT_2))).ln();
            // ln f(0) - ln I = ln((b - a) / σ) - ln √(2π) - ln D.
            return (log_mass, self.width.ln() - LN_SQRT_2PI - log_mass);
        }
        // Both ends on one side; with u = |p̂| < v = u + w and Q(x) = erfcx(x/√2) e^{-x²/2} / 2:
        // D = Q(u) (1 - e^Δ), Δ = -(v² - u²)/2 + ln erfcx(v/√2) - ln erfcx(u/√2), where
        // (v² - u²)/2 = w (u + v) / 2 is taken without cancellation.
        let near = self.reference.abs();
        let far = near + self.width;
        let log_scaled_near = erfcx(near / SQRT_2).ln();
        let log_scaled_far = erfcx(far / SQRT_2).ln();
        let delta = -0.5 * self.width * (near + far) + log_scaled_far - log_scaled_near;
        let log_fraction = (-delta.exp_m1()).ln();
        let log_mass = log_scaled_near - 0.5 * near * near - LN_2 + log_fraction;
        // ln f(p) - ln I: the e^{-u²/2} of f(p) and of Q(u) cancel analytically.
        (log_mass, self.width.ln() - LN_SQRT_2PI + LN_2 - log_scaled_near - log_fraction)
    }
}

/// Draws and discards one sample so that one-time set-up (the error function's Taylor centres,
/// cold caches) is not charged to the timed samples.
fn warm_up(problem: &Mis1dProblem, estimator: Estimator, seed: u64) {
    let mut stream = SampleStream::new(seed, estimator.stream_index(), u64::MAX);
    std::hint::black_box(problem.sample_excess(estimator, &mut stream));
}

/// K - 1, where K = f(m)⁻¹ × mean of f over [a, b] = mean over t in [-ĥ, ĥ] of
/// exp(-(m̂ t + t²/2)), by the 15-point Kronrod rule (exact to degree 22; |exponent| ≤ 1/2 here,
/// so the error is below 1e-20). Symmetric nodes are paired,
/// e^{-c₂}(e^{-c₁} + e^{c₁}) - 2 = 4 e^{-c₂} sinh²(c₁/2) + 2 expm1(-c₂), so that K - 1 keeps
/// its relative accuracy when it is 1e-20.
fn narrow_mean_minus_one(midpoint_std: f64, half_width: f64) -> f64 {
    let mut sum = 0.0;
    for (node, weight) in quadrature::KRONROD_NODES.iter().zip(quadrature::KRONROD_WEIGHTS).take(7) {
        let offset = half_width * node;
        let odd = midpoint_std * offset;
        let even = 0.5 * offset * offset;
        let sinh_half = (0.5 * odd).sinh();
        sum += weight * 2.0 * (2.0 * (-even).exp() * sinh_half * sinh_half + (-even).exp_m1());
    }
    // The centre node contributes expm1(0) = 0; the rule's weights sum to 2 over [-1, 1].
    0.5 * sum
}

/// Welford's running mean and sum of squared deviations (Welford 1962).
#[derive(Clone, Copy, Debug, Default)]
struct RunningMoments {
    count: u64,
    mean: f64,
    squared_deviations: f64,
}

impl RunningMoments {
    fn push(&mut self, value: f64) {
        self.count += 1;
        let delta = value - self.mean;
        self.mean += delta / self.count as f64;
        self.squared_deviations += delta * (value - self.mean);
    }

    /// The unbiased sample variance; not a number for a single sample.
    fn variance(&self) -> f64 {
        if self.count < 2 {
            f64::NAN
        } else {
            self.squared_deviations / (self.count - 1) as f64
        }
    }
}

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
    /// sqrt(variance / N), from the sample variance.
    pub std_error: f64,
    /// The sample variance of one sample (not a number for N = 1).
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

/// The running estimate of a progressive run after a number of samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergencePoint {
    /// Samples so far.
    pub samples: u64,
    /// The running mean.
    pub estimate: f64,
    /// Its standard error from the sample variance.
    pub std_error: f64,
    /// |estimate - I| / I.
    pub relative_error: f64,
    /// sqrt(Var F / N) / I from the exact variance: the RMS relative error to expect.
    pub expected_relative_error: f64,
    /// Wall-clock seconds since the run started.
    pub seconds: f64,
}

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
    /// Seed of every random stream.
    pub seed: u64,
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
        if self.samples == 0 {
            return Err(Mis1dError::ZeroSamples);
        }
        if !self.beta.is_finite() {
            return Err(Mis1dError::InvalidBeta(self.beta));
        }
        if !(0.0..=1.0).contains(&self.cutoff_alpha) {
            return Err(Mis1dError::InvalidCutoffAlpha(self.cutoff_alpha));
        }
        let problem = Mis1dProblem::new(self.sigma, self.a, self.b)?;
        Ok((problem, Estimator::all(self.beta, self.cutoff_alpha)))
    }
}

/// The laboratory's result: the exact value and one run per estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct Mis1dReport {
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
    let runs = estimators
        .iter()
        .map(|&estimator| problem.run(estimator, config.samples, config.seed))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Mis1dReport { exact: problem.exact(), log_exact: problem.log_exact(), estimators: runs })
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

/// Error functions and the normal distribution in f64, accurate in both tails.
///
/// erfcx(x) = e^{x²} erfc(x) is the workhorse: its Maclaurin series for erf below 1/2, Taylor
/// series around centres every 1/4 up to 6 (coefficients from the ODE y' = 2xy - 2/√π, centre
/// values from the continued fraction run to convergence once), and the continued fraction
/// (Abramowitz and Stegun 7.1.14) beyond 6.
pub mod special {
    use std::f64::consts::{FRAC_2_SQRT_PI, LN_2, SQRT_2};
    use std::sync::OnceLock;

    /// ln √(2π), the normal density's normalisation.
    pub const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;
    /// 1/√π.
    const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_3;
    /// √(π/2): Φ(x) / φ(x) = √(π/2) erfcx(-x/√2).
    const SQRT_FRAC_PI_2: f64 = 1.253_314_137_315_500_3;
    /// Below this the Maclaurin series of erf converges fast and 1 - erf loses under a bit.
    const SERIES_LIMIT: f64 = 0.5;
    /// From here the continued fraction converges in under 40 terms.
    const CONTINUED_FRACTION_START: f64 = 6.0;
    /// Terms of the continued fraction from `CONTINUED_FRACTION_START` on.
    const CONTINUED_FRACTION_TERMS: u32 = 40;
    /// Terms for the Taylor centres: the error after n terms is about exp(-2x√(2n)), below
    /// e^{-60} at x = 1/2.
    const CENTRE_TERMS: u32 = 2_000;
    /// First Taylor centre.
    const FIRST_CENTRE: f64 = 0.5;
    /// Distance between Taylor centres, so that |x - centre| ≤ 1/8.
    const CENTRE_SPACING: f64 = 0.25;
    /// Centres 0.5, 0.75, ..., 6.0.
    const CENTRES: usize = 23;

    /// erf(x) = 2/√π Σ (-1)ⁿ x^{2n+1} / (n! (2n+1)) for |x| ≤ 1/2 (A&S 7.1.5).
    fn erf_series(x: f64) -> f64 {
        let square = x * x;
        let mut power = x;
        let mut sum = x;
        for n in 1..60 {
            power *= -square / f64::from(n);
            let term = power / f64::from(2 * n + 1);
            sum += term;
            if term.abs() <= 1e-17 * sum.abs() {
                break;
            }
        }
        FRAC_2_SQRT_PI * sum
    }

    /// erfcx(x) = (1/√π) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...)))) (A&S 7.1.14), evaluated
    /// from the bottom up over `terms` partial numerators n/2.
    fn erfcx_continued_fraction(x: f64, terms: u32) -> f64 {
        let mut tail = 0.0;
        for n in (1..=terms).rev() {
            tail = 0.5 * f64::from(n) / (x + tail);
        }
        FRAC_1_SQRT_PI / (x + tail)
    }

    /// erfcx at the Taylor centres, computed once.
    fn centre_values() -> &'static [f64; CENTRES] {
        static VALUES: OnceLock<[f64; CENTRES]> = OnceLock::new();
        VALUES.get_or_init(|| {
            std::array::from_fn(|k| erfcx_continued_fraction(FIRST_CENTRE + CENTRE_SPACING * k as f64, CENTRE_TERMS))
        })
    }

    /// erfcx(x0 + h) = Σ c_k h^k with c_1 = 2 x0 c_0 - 2/√π and
    /// (k+1) c_{k+1} = 2 x0 c_k + 2 c_{k-1}, from y' = 2 x y - 2/√π.
    fn erfcx_taylor(centre: f64, value: f64, step: f64) -> f64 {
        let mut previous = value;
        let mut current = 2.0 * centre * value - FRAC_2_SQRT_PI;
        let mut power = step;
        let mut sum = value + current * step;
        let mut small_terms = 0;
        for k in 1..60 {
            let next = (2.0 * centre * current + 2.0 * previous) / f64::from(k + 1);
            power *= step;
            let term = next * power;
            sum += term;
            // Two small terms in a row: a single one may be a coefficient crossing zero.
            small_terms = if term.abs() <= 1e-17 * sum.abs() { small_terms + 1 } else { 0 };
            if small_terms == 2 {
                break;
            }
            previous = current;
            current = next;
        }
        sum
    }

    /// erfcx(x) for x ≥ 0.
    fn erfcx_nonnegative(x: f64) -> f64 {
        if x < SERIES_LIMIT {
            (x * x).exp() * (1.0 - erf_series(x))
        } else if x < CONTINUED_FRACTION_START {
            let index = (((x - FIRST_CENTRE) / CENTRE_SPACING).round() as usize).min(CENTRES - 1);
            let centre = FIRST_CENTRE + CENTRE_SPACING * index as f64;
            erfcx_taylor(centre, centre_values()[index], x - centre)
        } else {
            erfcx_continued_fraction(x, CONTINUED_FRACTION_TERMS)
        }
    }

    /// The scaled complementary error function e^{x²} erfc(x), about 1/(x√π) for large x.
    #[must_use]
    pub fn erfcx(x: f64) -> f64 {
        if x.is_nan() {
            x
        } else if x >= 0.0 {
            erfcx_nonnegative(x)
        } else {
            2.0 / exp_negative_square(x) - erfcx_nonnegative(-x)
        }
    }

    /// e^{-x²} without the error ε x² of rounding x² first: x = h + l with h a multiple of 1/16
    /// (so h² is exact), x² = h² + l (x + h).
    fn exp_negative_square(x: f64) -> f64 {
        let head = (x * 16.0).round() / 16.0;
        (-head * head).exp() * (-(x - head) * (x + head)).exp()
    }

    /// The complementary error function erfc(x) = 1 - erf(x), relatively accurate for x > 0.
    #[must_use]
    pub fn erfc(x: f64) -> f64 {
        if x.is_nan() {
            x
        } else if x >= 0.0 {
            let scaled = erfcx_nonnegative(x);
            // Beyond 27, e^{-x²} underflows: erfc is 0 to f64.
            if x > 27.3 {
                0.0
            } else {
                scaled * exp_negative_square(x)
            }
        } else {
            2.0 - erfc(-x)
        }
    }

    /// The error function erf(x).
    #[must_use]
    pub fn erf(x: f64) -> f64 {
        if x.abs() < SERIES_LIMIT {
            erf_series(x)
        } else if x.is_nan() {
            x
        } else {
            (1.0 - erfc(x.abs())).copysign(x)
        }
    }

    /// Q(x) = 1 - Φ(x), the standard normal upper tail.
    #[must_use]
    pub fn normal_tail(x: f64) -> f64 {
        0.5 * erfc(x / SQRT_2)
    }

    /// Φ(x), the standard normal distribution function.
    #[must_use]
    pub fn normal_cdf(x: f64) -> f64 {
        normal_tail(-x)
    }

    /// ln Q(x), finite far beyond where Q underflows.
    #[must_use]
    pub fn log_normal_tail(x: f64) -> f64 {
        if x >= 0.0 {
            erfcx_nonnegative(x / SQRT_2).ln() - 0.5 * x * x - LN_2
        } else {
            (-normal_tail(-x)).ln_1p()
        }
    }

    /// Acklam's rational approximation of Φ⁻¹(p) for p in (0, 1/2] (relative error 1.15e-9).
    fn acklam_lower(p: f64) -> f64 {
        const A: [f64; 6] = [
            -3.969_683_028_665_376e1,
            2.209_460_984_245_205e2,
            -2.759_285_104_469_687e2,
            1.383_577_518_672_69e2,
            -3.066_479_806_614_716e1,
            2.506_628_277_459_239,
        ];
        const B: [f64; 5] = [
            -5.447_609_879_822_406e1,
            1.615_858_368_580_409e2,
            -1.556_989_798_598_866e2,
            6.680_131_188_771_972e1,
            -1.328_068_155_288_572e1,
        ];
        const C: [f64; 6] = [
            -7.784_894_002_430_293e-3,
            -3.223_964_580_411_365e-1,
            -2.400_758_277_161_838,
            -2.549_732_539_343_734,
            4.374_664_141_464_968,
            2.938_163_982_698_783,
        ];
        const D: [f64; 4] =
            [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
        const LOW: f64 = 0.024_25;
        if p < LOW {
            let q = (-2.0 * p.ln()).sqrt();
            (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
                / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
        } else {
            let q = p - 0.5;
            let r = q * q;
            (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
                / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
        }
    }

    /// Φ⁻¹(p) for p in (0, 1/2]: Acklam's approximation and one Halley step on Φ(x) = p,
    /// x ← x - u / (1 + x u / 2) with u = (Φ(x) - p) / φ(x), taken in log space as
    /// u = (Φ/φ)(x) (1 - p/Φ(x)) so that it neither overflows nor underflows down to p = 1e-308.
    fn lower_quantile(p: f64) -> f64 {
        let x = acklam_lower(p);
        // Φ(x) = erfcx(-x/√2) e^{-x²/2} / 2 for x ≤ 0.
        let scaled = erfcx_nonnegative(-x / SQRT_2);
        let log_cdf = scaled.ln() - 0.5 * x * x - LN_2;
        let step = SQRT_FRAC_PI_2 * scaled * -(p.ln() - log_cdf).exp_m1();
        x - step / (1.0 + 0.5 * x * step)
    }

    /// Φ⁻¹(p), the standard normal quantile, to about an ulp; ±∞ at 0 and 1, NaN outside [0, 1].
    #[must_use]
    pub fn inverse_normal_cdf(p: f64) -> f64 {
        if p == 0.0 {
            f64::NEG_INFINITY
        } else if p == 1.0 {
            f64::INFINITY
        } else if !(p > 0.0 && p < 1.0) {
            f64::NAN
        } else if p <= 0.5 {
            lower_quantile(p)
        } else {
            // 1 - p is exact for p in [1/2, 1) (Sterbenz), so the upper half loses nothing.
            -lower_quantile(1.0 - p)
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// |computed / reference - 1|.
        fn relative_error(computed: f64, reference: f64) -> f64 {
            (computed / reference - 1.0).abs()
        }

        #[test]
        fn error_functions_match_high_precision_references() {
            // (x, erfc(x)) from mpmath at 50 digits: both sides of every branch boundary
            // (0.5, the Taylor centres, 6) and the far tail.
            let erfc_references = [
                (-2.5, 1.999_593_047_982_555),
                (-0.2, 1.222_702_589_210_478_4),
                (0.1, 8.875_370_839_817_15e-1),
                (0.45, 5.245_182_802_130_763e-1),
                (0.55, 4.366_766_336_748_91e-1),
                (1.0, 1.572_992_070_502_851_3e-1),
                (1.3, 6.599_205_505_934_755e-2),
                (2.0, 4.677_734_981_047_266e-3),
                (3.7, 1.671_510_579_091_459_9e-7),
                (5.5, 7.357_847_917_974_398e-15),
                (6.5, 3.842_148_327_120_647_5e-20),
                (10.0, 2.088_487_583_762_545e-45),
                (20.0, 5.395_865_611_607_901e-176),
                (26.0, 5.663_192_408_856_143e-296),
            ];
            for (x, reference) in erfc_references {
                let computed = erfc(x);
                assert!(relative_error(computed, reference) < 2e-15, "erfc({x}) = {computed:e}, not {reference:e}");
                let erf_reference = 1.0 - reference;
                if x.abs() < 2.0 {
                    assert!(relative_error(erf(x), erf_reference) < 2e-15, "erf({x}) = {:e}", erf(x));
                }
            }
            // (x, erfcx(x)) from mpmath, including far beyond where erfc underflows.
            let erfcx_references = [
                (0.3, 7.345_993_345_676_551e-1),
                (0.7, 5.259_303_373_494_41e-1),
                (4.2, 1.308_084_923_111_420_5e-1),
                (5.99, 9.292_741_316_316_341e-2),
                (6.01, 9.262_620_532_848_413e-2),
                (30.0, 1.879_588_886_141_675e-2),
                (1000.0, 5.641_893_014_533_876e-4),
                (1e8, 5.641_895_835_477_562e-9),
            ];
            for (x, reference) in erfcx_references {
                let computed = erfcx(x);
                assert!(relative_error(computed, reference) < 2e-15, "erfcx({x}) = {computed:e}, not {reference:e}");
            }
            assert_eq!(erfc(27.5), 0.0, "erfc(27.5) ~ 1e-330 underflows");
            assert!(erf(f64::NAN).is_nan() && erfc(f64::NAN).is_nan() && erfcx(f64::NAN).is_nan());
        }

        #[test]
        fn log_tail_is_finite_where_the_tail_underflows() {
            // ln Q(40) from the asymptotic series Q(x) = φ(x)/x (1 - 1/x² + 3/x⁴ - 15/x⁶ + ...).
            let x: f64 = 40.0;
            let series = 1.0 - 1.0 / x.powi(2) + 3.0 / x.powi(4) - 15.0 / x.powi(6) + 105.0 / x.powi(8);
            let reference = -0.5 * x * x - LN_SQRT_2PI - x.ln() + series.ln();
            assert!((log_normal_tail(x) - reference).abs() < 1e-12, "{}", log_normal_tail(x));
            assert!((log_normal_tail(-3.0) - (-normal_tail(3.0)).ln_1p()).abs() < 1e-17);
            assert!((normal_cdf(1.0) - (1.0 - 0.5 * 3.173_105_078_629_141e-1)).abs() < 1e-16);
        }

        #[test]
        fn inverse_normal_cdf_matches_references_and_inverts_the_cdf() {
            // (p, Φ⁻¹(p)) from mpmath (root of ln Φ(x) = ln p at 50 digits).
            let references = [
                (1e-300, -3.704_709_629_936_12e1),
                (1e-100, -2.127_345_356_096_532_6e1),
                (1e-20, -9.262_340_089_798_407),
                (1.110_223_024_625_156_5e-16, -8.209_536_151_601_387),
                (1e-5, -4.264_890_793_922_825),
                (0.02, -2.053_748_910_631_823),
                (0.3, -5.244_005_127_080_408e-1),
                (0.9, 1.281_551_565_544_600_6),
                (1.0 - 1.110_223_024_625_156_5e-16, 8.209_536_151_601_387),
            ];
            for (p, reference) in references {
                let computed = inverse_normal_cdf(p);
                assert!(relative_error(computed, reference) < 1e-15, "Φ⁻¹({p:e}) = {computed}, not {reference}");
            }
            assert_eq!(inverse_normal_cdf(0.5), 0.0);
            assert_eq!(inverse_normal_cdf(0.0), f64::NEG_INFINITY);
            assert!(inverse_normal_cdf(-0.1).is_nan() && inverse_normal_cdf(1.5).is_nan());
            // Round trip in the lower tail, where Φ is relatively accurate: Φ(Φ⁻¹(p)) = p with
            // the conditioning |x| φ(x) / Φ(x) ≈ x² of the round trip.
            for exponent in 1..=300 {
                let p = 10f64.powi(-exponent);
                let x = inverse_normal_cdf(p);
                let tolerance = 4.0 * f64::EPSILON * (1.0 + x * x);
                assert!(relative_error(normal_cdf(x), p) < tolerance, "p = {p:e}: Φ({x}) = {:e}", normal_cdf(x));
            }
        }
    }
}

/// Gauss–Kronrod quadrature (Piessens et al. 1983, QUADPACK's qk15) with global adaptive
/// bisection of the interval of largest error estimate.
mod quadrature {
    use std::collections::BinaryHeap;

    /// Abscissae of the 15-point Kronrod rule on [-1, 1], positive half, descending; the odd
    /// entries (and 0) are the 7-point Gauss nodes.
    pub(super) const KRONROD_NODES: [f64; 8] = [
        0.991_455_371_120_812_6,
        0.949_107_912_342_758_5,
        0.864_864_423_359_769_1,
        0.741_531_185_599_394_3,
        0.586_087_235_467_691_1,
        0.405_845_151_377_397_2,
        0.207_784_955_007_898_5,
        0.0,
    ];
    /// Weights of the 15-point Kronrod rule, matching `KRONROD_NODES`.
    pub(super) const KRONROD_WEIGHTS: [f64; 8] = [
        0.022_935_322_010_529_224,
        0.063_092_092_629_978_54,
        0.104_790_010_322_250_17,
        0.140_653_259_715_525_92,
        0.169_004_726_639_267_9,
        0.190_350_578_064_785_4,
        0.204_432_940_075_298_9,
        0.209_482_141_084_727_82,
    ];
    /// Weights of the 7-point Gauss rule at `KRONROD_NODES[1, 3, 5, 7]`.
    const GAUSS_WEIGHTS: [f64; 4] =
        [0.129_484_966_168_869_7, 0.279_705_391_489_276_7, 0.381_830_050_505_118_9, 0.417_959_183_673_469_4];

    /// An integral's value and error estimate.
    #[derive(Clone, Copy, Debug)]
    pub(super) struct Integral {
        pub value: f64,
        pub error: f64,
    }

    /// One subinterval waiting in the queue, largest error first.
    #[derive(Clone, Copy, Debug)]
    struct Piece {
        low: f64,
        high: f64,
        integral: Integral,
    }

    impl PartialEq for Piece {
        fn eq(&self, other: &Self) -> bool {
            self.integral.error.total_cmp(&other.integral.error).is_eq()
        }
    }
    impl Eq for Piece {}
    impl PartialOrd for Piece {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Piece {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            self.integral.error.total_cmp(&other.integral.error)
        }
    }

    /// The 15-point Kronrod estimate over [low, high] and its distance to the embedded 7-point
    /// Gauss estimate.
    pub(super) fn gauss_kronrod_15(integrand: &dyn Fn(f64) -> f64, low: f64, high: f64) -> Integral {
        let centre = 0.5 * (low + high);
        let half = 0.5 * (high - low);
        let at_centre = integrand(centre);
        let mut kronrod = at_centre * KRONROD_WEIGHTS[7];
        let mut gauss = at_centre * GAUSS_WEIGHTS[3];
        for j in 0..7 {
            let offset = half * KRONROD_NODES[j];
            let pair = integrand(centre - offset) + integrand(centre + offset);
            kronrod += KRONROD_WEIGHTS[j] * pair;
            if j % 2 == 1 {
                gauss += GAUSS_WEIGHTS[j / 2] * pair;
            }
        }
        Integral { value: kronrod * half, error: ((kronrod - gauss) * half).abs() }
    }

    /// ∫ integrand over [first, last] of `breakpoints` (sorted), split at every breakpoint and
    /// then bisected where the error is largest until the summed error estimate is at most
    /// `relative_tolerance` times the value or `max_intervals` pieces exist.
    pub(super) fn integrate(
        integrand: &dyn Fn(f64) -> f64,
        breakpoints: &[f64],
        relative_tolerance: f64,
        max_intervals: usize,
    ) -> Integral {
        let mut queue = BinaryHeap::new();
        let mut value = 0.0;
        let mut error = 0.0;
        for pair in breakpoints.windows(2) {
            if pair[1] > pair[0] {
                let integral = gauss_kronrod_15(integrand, pair[0], pair[1]);
                value += integral.value;
                error += integral.error;
                queue.push(Piece { low: pair[0], high: pair[1], integral });
            }
        }
        while queue.len() < max_intervals && error > relative_tolerance * value.abs() {
            let Some(worst) = queue.pop() else { break };
            let middle = 0.5 * (worst.low + worst.high);
            if !(middle > worst.low && middle < worst.high) {
                queue.push(worst);
                break;
            }
            let left = gauss_kronrod_15(integrand, worst.low, middle);
            let right = gauss_kronrod_15(integrand, middle, worst.high);
            value += left.value + right.value - worst.integral.value;
            error += left.error + right.error - worst.integral.error;
            queue.push(Piece { low: worst.low, high: middle, integral: left });
            queue.push(Piece { low: middle, high: worst.high, integral: right });
        }
        // Re-add from the pieces: the running sums drift by rounding.
        let mut pieces = queue.into_vec();
        pieces.sort_by(|left, right| left.low.total_cmp(&right.low));
        Integral {
            value: pieces.iter().map(|piece| piece.integral.value).sum(),
            error: pieces.iter().map(|piece| piece.integral.error).sum(),
        }
    }
    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn the_rules_integrate_polynomials_of_their_degree_exactly() {
            // Kronrod 15 is exact to degree 22, the embedded Gauss 7 to degree 13: a wrong digit
            // in any node or weight breaks one of these.
            for degree in 0..=22 {
                let monomial = |x: f64| x.powi(degree);
                let exact = if degree % 2 == 0 { 2.0 / f64::from(degree + 1) } else { 0.0 };
                let integral = gauss_kronrod_15(&monomial, -1.0, 1.0);
                assert!((integral.value - exact).abs() < 1e-15, "Kronrod, x^{degree}: {}", integral.value);
                if degree <= 13 {
                    assert!(integral.error < 1e-15, "Gauss, x^{degree}: off by {}", integral.error);
                } else if degree % 2 == 0 {
                    assert!(integral.error > 1e-6, "Gauss cannot be exact for x^{degree}");
                }
            }
        }

        #[test]
        fn adaptive_integration_resolves_a_narrow_peak_and_a_jump() {
            // ∫ exp(-(x/w)²) over [-1, 3] = w √π for a peak 1e-6 wide. The first rule on [0, 3]
            // has no node within 0.006 of 0 and would see nothing, which is why the laboratory
            // puts breakpoints at the peak's own scale, as here.
            let width = 1e-6;
            let peak = |x: f64| (-(x / width) * (x / width)).exp();
            let integral = integrate(&peak, &[-1.0, -1e-5, 0.0, 1e-5, 3.0], 1e-12, 2000);
            let exact = width * std::f64::consts::PI.sqrt();
            assert!((integral.value / exact - 1.0).abs() < 1e-11, "{:e} vs {exact:e}", integral.value);
            // A unit step at 0.3 that no breakpoint marks: bisection must close in on it.
            let step = |x: f64| if x < 0.3 { 0.0 } else { 1.0 };
            let integral = integrate(&step, &[0.0, 1.0], 1e-10, 2000);
            assert!((integral.value - 0.7).abs() < 1e-9, "{}", integral.value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::special::normal_tail;
    use super::*;

    /// The lecture's slides: a narrow interval in a wide normal, and a narrow normal in a wide
    /// interval.
    const NARROW_INTERVAL: (f64, f64, f64) = (1.0, 1.9, 2.0);
    const NARROW_NORMAL: (f64, f64, f64) = (0.05, -3.0, 3.0);
    /// A case where neither strategy dominates everywhere.
    const MIXED: (f64, f64, f64) = (1.0, -0.5, 3.0);
    const SEED: u64 = 20_240_611;

    fn problem((sigma, a, b): (f64, f64, f64)) -> Mis1dProblem {
        Mis1dProblem::new(sigma, a, b).expect("valid parameters")
    }

    fn relative_error(computed: f64, reference: f64) -> f64 {
        (computed / reference - 1.0).abs()
    }

    /// The samples F / I - 1 of one estimator, as `run` draws them.
    fn excesses(problem: &Mis1dProblem, estimator: Estimator, count: u64) -> Vec<f64> {
        (0..count)
            .map(|sample| {
                let mut stream = SampleStream::new(SEED, estimator.stream_index(), sample);
                problem.sample_excess(estimator, &mut stream)
            })
            .collect()
    }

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

    #[test]
    fn narrow_and_wide_formulas_agree_near_the_threshold() {
        // Both formulas are valid on either side of NARROW_SPREAD; where one takes over from the
        // other they must agree to rounding, or the exact value would jump there.
        for (midpoint, half_width) in [(0.0, 0.99), (0.3, 0.7), (2.0, 0.22), (-5.0, 0.099), (30.0, 0.0166)] {
            let interval = StandardisedInterval {
                a: midpoint - half_width,
                b: midpoint + half_width,
                width: 2.0 * half_width,
                midpoint,
                reference: if midpoint - half_width >= 0.0 {
                    midpoint - half_width
                } else if midpoint + half_width <= 0.0 {
                    midpoint + half_width
                } else {
                    0.0
                },
            };
            let (narrow_mass, narrow_ratio) = interval.logs_around_midpoint();
            let (wide_mass, wide_ratio) = interval.logs_from_tails();
            assert!((narrow_mass - wide_mass).abs() < 1e-13, "m {midpoint}: ln D {narrow_mass} vs {wide_mass}");
            assert!((narrow_ratio - wide_ratio).abs() < 1e-13, "m {midpoint}: {narrow_ratio} vs {wide_ratio}");
        }
    }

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
        let run = problem.run(Estimator::SampleG, 100_000, SEED).expect("samples > 0");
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
    fn estimates_agree_with_the_exact_value() {
        // z-test on the mean with the exact standard error sqrt(Var / n): within 4 of them.
        let count = 200_000;
        for case in [NARROW_INTERVAL, NARROW_NORMAL, MIXED] {
            let problem = problem(case);
            for estimator in Estimator::all(2.0, 0.1) {
                let run = problem.run(estimator, count, SEED).expect("samples > 0");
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
                let run = problem.run(estimator, 1000, SEED).expect("samples > 0");
                for value in [run.estimate, run.std_error, run.variance, run.relative_variance, run.relative_error] {
                    assert!(value.is_finite() && value >= 0.0, "{case:?} {}: {run:?}", run.name);
                }
            }
        }
    }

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
        assert_eq!(valid.run(Estimator::SampleG, 0, SEED).err(), Some(E::ZeroSamples));
        assert_eq!(valid.convergence(Estimator::SampleG, &[], SEED).err(), Some(E::ZeroSamples));
        let config = Mis1dConfig { sigma: 1.0, a: 1.9, b: 2.0, samples: 10, seed: 1, beta: 2.0, cutoff_alpha: 0.1 };
        assert!(config.validate().is_ok());
        assert_eq!(run_lab(&Mis1dConfig { samples: 0, ..config }).err(), Some(E::ZeroSamples));
        assert!(matches!(run_lab(&Mis1dConfig { beta: f32::NAN, ..config }), Err(E::InvalidBeta(_))));
        assert_eq!(run_lab(&Mis1dConfig { cutoff_alpha: 1.5, ..config }).err(), Some(E::InvalidCutoffAlpha(1.5)));
        assert!(E::TooFarOut(1e200).to_string().contains("1e150"));
    }

    #[test]
    fn a_progressive_run_passes_through_the_fixed_length_runs() {
        let problem = problem(MIXED);
        let estimator = Estimator::all(2.0, 0.1)[4];
        let points = problem.convergence(estimator, &checkpoints_up_to(1000), SEED).expect("valid checkpoints");
        assert_eq!(points.iter().map(|point| point.samples).collect::<Vec<_>>(), [10, 30, 100, 300, 1000]);
        for point in [points[1], points[4]] {
            let run = problem.run(estimator, point.samples, SEED).expect("samples > 0");
            assert_eq!(run.estimate.to_bits(), point.estimate.to_bits());
            assert_eq!(run.relative_error.to_bits(), point.relative_error.to_bits());
        }
        assert_eq!(checkpoints_up_to(5), [5]);
        assert_eq!(checkpoints_up_to(1_000_000).len(), 11);
    }

    #[test]
    fn report_lists_every_estimator_once_in_order() {
        let config = Mis1dConfig { sigma: 1.0, a: 1.9, b: 2.0, samples: 100, seed: 1, beta: 2.0, cutoff_alpha: 0.1 };
        let report = run_lab(&config).expect("valid config");
        let names: Vec<_> = report.estimators.iter().map(|run| run.name).collect();
        assert_eq!(names, ["f", "g", "mis-constant", "mis-balance", "mis-power", "mis-maximum", "mis-cutoff"]);
        let indices: Vec<_> = Estimator::all(2.0, 0.1).iter().map(Estimator::stream_index).collect();
        assert_eq!(indices, [0, 1, 2, 3, 4, 5, 6]);
        assert!(relative_error(report.exact, 5.966_427_867_822_593e-2) < 1e-14);
    }
}
