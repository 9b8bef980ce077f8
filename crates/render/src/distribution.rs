//! A discrete distribution over a finite set, sampled by inverting its cumulative sum.

/// Probabilities proportional to given non-negative weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution1d {
    /// Normalised probabilities.
    probabilities: Vec<f32>,
    /// cumulative[i] = sum of probabilities[..i], with cumulative[len] = 1.
    cumulative: Vec<f32>,
}

impl Distribution1d {
    /// A distribution proportional to `weights`, or `None` when they are empty, negative, not
    /// finite, or all zero.
    #[must_use]
    pub fn new(weights: &[f64]) -> Option<Self> {
        let total: f64 = weights.iter().sum();
        if weights.is_empty() || !(total > 0.0) || !total.is_finite() || weights.iter().any(|weight| *weight < 0.0) {
            return None;
        }
        let probabilities: Vec<f32> = weights.iter().map(|weight| (weight / total) as f32).collect();
        let mut cumulative = Vec::with_capacity(weights.len() + 1);
        let mut running = 0.0f64;
        cumulative.push(0.0);
        for weight in weights {
            running += weight / total;
            cumulative.push(running as f32);
        }
        if let Some(last) = cumulative.last_mut() {
            *last = 1.0;
        }
        Some(Self { probabilities, cumulative })
    }

    /// The index drawn by `u` in [0, 1) and its probability; never an index of probability 0.
    #[must_use]
    pub fn sample(&self, u: f32) -> (usize, f32) {
        // First i with cumulative[i + 1] > u; entries of zero width can never be chosen.
        let index = self.cumulative[1..].partition_point(|&bound| bound <= u).min(self.probabilities.len() - 1);
        (index, self.probabilities[index])
    }

    /// [`Distribution1d::sample`] in each of `LANES` lanes: the same indices and probabilities,
    /// by a binary search whose steps depend only on the number of entries, so that the lanes
    /// take them together with selects instead of each lane branching its own way.
    #[inline(always)]
    pub(crate) fn sample_lanes<const LANES: usize>(&self, u: &[f32; LANES]) -> ([u32; LANES], [f32; LANES]) {
        // The bounds searched are `cumulative[1..]`, non-decreasing, so "bound <= u" holds on a
        // prefix: every binary search for the end of that prefix finds the same place.
        let bounds = &self.cumulative[1..];
        // `base + half` never passes the last bound (as in `partition_point`); the `min` says so
        // to LLVM, which then loads without a bounds check, and the step is a multiply rather
        // than a branch taken at random.
        let last_bound = bounds.len() - 1;
        let mut base = [0u32; LANES];
        let mut size = bounds.len();
        while size > 1 {
            let half = size / 2;
            for lane in 0..LANES {
                let middle = (base[lane] as usize + half).min(last_bound);
                base[lane] += half as u32 * u32::from(bounds[middle] <= u[lane]);
            }
            size -= half;
        }
        let last = (self.probabilities.len() - 1) as u32;
        let mut probability = [0.0; LANES];
        for lane in 0..LANES {
            let beyond = u32::from(bounds[(base[lane] as usize).min(last_bound)] <= u[lane]);
            base[lane] = (base[lane] + beyond).min(last);
            probability[lane] = self.probabilities[(base[lane] as usize).min(last_bound)];
        }
        (base, probability)
    }

    /// [`Distribution1d::sample`] that also returns where `u` fell inside the chosen entry, as a
    /// fresh uniform number in [0, 1) (pbrt-v4's `PiecewiseConstant1D::Sample` offset).
    #[must_use]
    pub fn sample_remapped(&self, u: f32) -> (usize, f32, f32) {
        let (index, probability) = self.sample(u);
        let remapped = ((u - self.cumulative[index]) / probability).clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        (index, probability, remapped)
    }

    /// Bytes held.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        (self.probabilities.capacity() + self.cumulative.capacity()) * std::mem::size_of::<f32>()
    }

    /// The probability of `index`.
    #[must_use]
    pub fn probability(&self, index: usize) -> f32 {
        self.probabilities[index]
    }

    /// How many entries there are.
    #[must_use]
    pub fn len(&self) -> usize {
        self.probabilities.len()
    }

    /// True when there are no entries (never, for a constructed distribution).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.probabilities.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes pick what `sample` picks, for distributions of every size up to 40 entries
    /// (with entries of zero weight, which are never picked), at every cumulative bound and the
    /// floats beside it, and at random numbers.
    #[test]
    fn lanes_sample_what_sample_samples() {
        let mut stream = crate::sampler::SampleStream::new(3, 1, 4);
        for entries in 1..=40 {
            let weights: Vec<f64> = (0..entries)
                .map(|entry| if entry % 5 == 3 { 0.0 } else { f64::from(stream.next_1d()) + 0.01 })
                .collect();
            let Some(distribution) = Distribution1d::new(&weights) else { continue };
            let mut numbers: Vec<f32> = (0..64).map(|_| stream.next_1d()).collect();
            for &bound in &distribution.cumulative {
                numbers
                    .extend([bound, bound.next_down(), bound.next_up()].into_iter().filter(|u| (0.0..1.0).contains(u)));
            }
            numbers.extend([0.0, 1.0f32.next_down()]);
            for chunk in numbers.chunks(8) {
                let mut lanes = [chunk[0]; 8];
                lanes[..chunk.len()].copy_from_slice(chunk);
                let (indices, probabilities) = distribution.sample_lanes(&lanes);
                for lane in 0..8 {
                    let (index, probability) = distribution.sample(lanes[lane]);
                    assert_eq!(
                        (indices[lane] as usize, probabilities[lane].to_bits()),
                        (index, probability.to_bits()),
                        "{entries} entries, u = {}",
                        lanes[lane]
                    );
                }
            }
        }
    }

    #[test]
    fn sampling_follows_the_weights_and_skips_zero_entries() {
        let distribution = Distribution1d::new(&[1.0, 0.0, 3.0]).expect("valid");
        let mut counts = [0usize; 3];
        let n = 40_000;
        for i in 0..n {
            let (index, probability) = distribution.sample((i as f32 + 0.5) / n as f32);
            assert_eq!(probability, distribution.probability(index));
            counts[index] += 1;
        }
        assert_eq!(counts[1], 0);
        assert_eq!(counts[0], n / 4);
        assert!(Distribution1d::new(&[0.0, 0.0]).is_none());
        assert!(Distribution1d::new(&[]).is_none());
    }
}
