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
        ratio_weight(pdf_this, pdf_other, |ratio| match self.heuristic {
            Heuristic::Constant => 0.5,
            Heuristic::Balance => 1.0 / (1.0 + ratio),
            Heuristic::Power => power_heuristic(ratio, self.beta),
            Heuristic::Maximum => maximum_heuristic(ratio),
            Heuristic::Cutoff => cutoff_heuristic(ratio, self.cutoff_alpha),
        })
    }

    /// [`Self::weight`] of each lane's pair of densities: the heuristic is chosen once, outside
    /// the loop over the lanes, so that LLVM can compile the loop to vector passes with selects
    /// (the power heuristic of beta = 2, the default, needs no `powf`). Bit for bit the scalar
    /// weights.
    #[inline(always)]
    #[must_use]
    pub(crate) fn weight_lanes<const LANES: usize>(
        &self,
        pdf_this: &[f32; LANES],
        pdf_other: &[f32; LANES],
    ) -> [f32; LANES] {
        let each = |weight_of_ratio: fn(f32, &Self) -> f32| -> [f32; LANES] {
            let mut weights = [0.0; LANES];
            for (lane, weight) in weights.iter_mut().enumerate() {
                *weight = ratio_weight(pdf_this[lane], pdf_other[lane], |ratio| weight_of_ratio(ratio, self));
            }
            weights
        };
        match self.heuristic {
            Heuristic::Constant => each(|_, _| 0.5),
            Heuristic::Balance => each(|ratio, _| 1.0 / (1.0 + ratio)),
            Heuristic::Power if self.beta == 2.0 => each(|ratio, _| power_heuristic(ratio, 2.0)),
            Heuristic::Power => each(|ratio, weighting| power_heuristic(ratio, weighting.beta)),
            Heuristic::Maximum => each(|ratio, _| maximum_heuristic(ratio)),
            Heuristic::Cutoff => each(|ratio, weighting| cutoff_heuristic(ratio, weighting.cutoff_alpha)),
        }
    }
}

/// [`MisWeighting::weight`]'s rule around the heuristic `weight_of_ratio`: 0 where this strategy
/// cannot draw the sample, 1 where only it can, the heuristic of pdf_other / pdf_this otherwise.
#[inline(always)]
fn ratio_weight(pdf_this: f32, pdf_other: f32, weight_of_ratio: impl FnOnce(f32) -> f32) -> f32 {
    // `!(x > 0)` also catches NaN.
    if !(pdf_this > 0.0) {
        0.0
    } else if !(pdf_other > 0.0) {
        1.0
    } else {
        weight_of_ratio(pdf_other / pdf_this)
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

    /// The lanes' weights are the scalar ones bit for bit, for every heuristic and exponent, on
    /// densities from zero and NaN to infinity.
    #[test]
    fn lanes_weigh_as_the_scalar_weight() {
        let pdfs = [0.0, -1.0, f32::NAN, 1e-30, 1e-8, 0.01, 0.3, 1.0, 7.0, 1e6, 1e30, f32::MAX, f32::INFINITY];
        let pairs: Vec<(f32, f32)> = pdfs.iter().flat_map(|&a| pdfs.iter().map(move |&b| (a, b))).collect();
        for heuristic in Heuristic::ALL {
            for beta in [1.0, 2.0, 3.5] {
                let weighting = MisWeighting { heuristic, beta, cutoff_alpha: 0.1 };
                for chunk in pairs.chunks(16) {
                    let this: [f32; 16] = std::array::from_fn(|lane| chunk.get(lane).map_or(1.0, |pair| pair.0));
                    let other: [f32; 16] = std::array::from_fn(|lane| chunk.get(lane).map_or(1.0, |pair| pair.1));
                    let lanes = weighting.weight_lanes(&this, &other);
                    for lane in 0..16 {
                        assert_eq!(
                            lanes[lane].to_bits(),
                            weighting.weight(this[lane], other[lane]).to_bits(),
                            "{heuristic:?}, beta {beta}: {} against {}",
                            this[lane],
                            other[lane]
                        );
                    }
                }
            }
        }
    }
}
