//! Multiple importance sampling weights for two strategies, one sample each
//! (Veach and Guibas 1995; Veach 1997, section 9.2).
//!
//! Every weight is written as a function of the ratio r = p_other / p_this so that no pdf is ever
//! raised to a power or summed where it could overflow: the power heuristic is
//! 1 / (1 + r^beta), which is 0 when r is infinite and 1 when r is 0. The weights of the two
//! strategies for the same sample always sum to one, which is what keeps the combination unbiased.

/// Which weighting function combines the two strategies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Heuristic {
    /// Each strategy that can produce the sample gets an equal share (1/2 when both can).
    Constant,
    /// p_this / (p_this + p_other): Veach's provably good default.
    Balance,
    /// p_this^beta / (p_this^beta + p_other^beta); beta = 2 is Veach's recommendation.
    #[default]
    Power,
    /// All weight to the strategy with the larger pdf.
    Maximum,
    /// Balance over the strategies whose pdf is at least alpha times the largest.
    Cutoff,
}

impl Heuristic {
    /// Every heuristic, in the order menus list them.
    pub const ALL: [Self; 5] = [Self::Constant, Self::Balance, Self::Power, Self::Maximum, Self::Cutoff];

    /// The lower-case name used on the command line and in reports.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Balance => "balance",
            Self::Power => "power",
            Self::Maximum => "maximum",
            Self::Cutoff => "cutoff",
        }
    }
}

/// A heuristic with its parameters: everything needed to compute a weight.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MisWeighting {
    /// The weighting function.
    pub heuristic: Heuristic,
    /// Exponent of the power heuristic.
    pub beta: f32,
    /// Threshold of the cutoff heuristic, relative to the larger pdf.
    pub cutoff_alpha: f32,
}

impl Default for MisWeighting {
    fn default() -> Self {
        Self { heuristic: Heuristic::Power, beta: 2.0, cutoff_alpha: 0.1 }
    }
}

impl MisWeighting {
    /// The weight of a sample drawn by the strategy with density `pdf_this`, when the other
    /// strategy would have drawn it with density `pdf_other` (both in the same measure).
    ///
    /// Returns a value in [0, 1]; a sample this strategy cannot produce (`pdf_this` = 0 or not a
    /// number) gets 0, and a sample only this strategy can produce gets 1.
    #[must_use]
    pub fn weight(&self, pdf_this: f32, pdf_other: f32) -> f32 {
        // `!(x > 0)` also catches NaN.
        if !(pdf_this > 0.0) {
            return 0.0;
        }
        if !(pdf_other > 0.0) {
            return 1.0;
        }
        let ratio = pdf_other / pdf_this;
        match self.heuristic {
            Heuristic::Constant => 0.5,
            Heuristic::Balance => 1.0 / (1.0 + ratio),
            Heuristic::Power => power_heuristic(ratio, self.beta),
            Heuristic::Maximum => maximum_heuristic(ratio),
            Heuristic::Cutoff => cutoff_heuristic(ratio, self.cutoff_alpha),
        }
    }
}

/// 1 / (1 + r^beta), finite for every r in [0, inf].
#[inline]
#[must_use]
pub fn power_heuristic(ratio: f32, beta: f32) -> f32 {
    // beta = 2 is the common case; a multiply is exact where powf is merely close.
    let powered = if beta == 2.0 { ratio * ratio } else { ratio.powf(beta) };
    if powered.is_infinite() {
        0.0
    } else {
        1.0 / (1.0 + powered)
    }
}

/// 1 when this strategy's pdf is the larger, 0 when it is the smaller, 1/2 on a tie so that the
/// two weights still sum to one.
#[inline]
#[must_use]
pub fn maximum_heuristic(ratio: f32) -> f32 {
    if ratio < 1.0 {
        1.0
    } else if ratio > 1.0 {
        0.0
    } else {
        0.5
    }
}

/// Veach's cutoff heuristic for two strategies (eq. 9.11): strategies below alpha times the
/// largest pdf get nothing, the rest share by the balance heuristic.
#[inline]
#[must_use]
pub fn cutoff_heuristic(ratio: f32, alpha: f32) -> f32 {
    // This pdf is below alpha * max exactly when p_this < alpha p_other, i.e. 1 < alpha r.
    if alpha * ratio > 1.0 {
        0.0
    } else if ratio < alpha {
        1.0
    } else {
        1.0 / (1.0 + ratio)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_weights_sum_to_one_everywhere() {
        let pdfs = [1e-30, 1e-8, 0.01, 0.3, 1.0, 7.0, 1e6, 1e30, f32::MAX, f32::INFINITY];
        for heuristic in Heuristic::ALL {
            for beta in [1.0, 2.0, 3.5] {
                let weighting = MisWeighting { heuristic, beta, cutoff_alpha: 0.1 };
                for &first in &pdfs {
                    for &second in &pdfs {
                        if first.is_infinite() && second.is_infinite() {
                            continue;
                        }
                        let sum = weighting.weight(first, second) + weighting.weight(second, first);
                        assert!((sum - 1.0).abs() < 1e-5, "{heuristic:?} {first} {second}: {sum}");
                    }
                }
            }
        }
    }

    #[test]
    fn weights_match_their_textbook_forms() {
        let power = MisWeighting { heuristic: Heuristic::Power, beta: 2.0, cutoff_alpha: 0.1 };
        assert!((power.weight(3.0, 1.0) - 0.9).abs() < 1e-6);
        let balance = MisWeighting { heuristic: Heuristic::Balance, ..power };
        assert!((balance.weight(3.0, 1.0) - 0.75).abs() < 1e-6);
        let cutoff = MisWeighting { heuristic: Heuristic::Cutoff, ..power };
        assert_eq!(cutoff.weight(1.0, 20.0), 0.0);
        assert_eq!(cutoff.weight(20.0, 1.0), 1.0);
        assert!((cutoff.weight(1.0, 3.0) - 0.25).abs() < 1e-6);
        let constant = MisWeighting { heuristic: Heuristic::Constant, ..power };
        assert_eq!(constant.weight(1e-20, 1e20), 0.5);
        assert_eq!(constant.weight(1.0, 0.0), 1.0, "the only strategy that can sample gets 1");
        assert_eq!(power.weight(0.0, 1.0), 0.0);
        assert_eq!(power.weight(f32::NAN, 1.0), 0.0);
        assert_eq!(power.weight(1.0, f32::NAN), 1.0);
    }
}
