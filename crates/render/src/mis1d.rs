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

use crate::quadrature;
use crate::special::{erf, erfcx, inverse_normal_cdf, normal_tail, LN_SQRT_2PI};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::special::normal_tail;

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
