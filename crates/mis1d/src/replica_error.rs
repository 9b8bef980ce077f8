//! The error of a run's mean measured from K independently randomised replicas (the randomised
//! quasi-Monte Carlo estimate of Owen, "Monte Carlo theory, methods and examples", 2013, ch. 17),
//! for stratified and Sobol samples, whose sample variance over N overstates the error of
//! their mean.
//!
//! Sample i belongs to replica i mod K (the renderer's interleaving), so after every multiple of
//! K samples the K replica means m_k are independent and identically distributed, and their mean
//! is the run's estimate. Everything is in units of I, as the samples F / I - 1 are.

use crate::running_moments::RunningMoments;

/// The error of a run's estimate from its replicas, relative to I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplicaError {
    /// K, the replicas (at least 2).
    pub replicas: u32,
    /// The standard error of the estimate from the replicas' spread,
    /// sqrt(Σ (m_k - m̄)² / (K (K - 1))) / I: what the error would be estimated to be without
    /// knowing I, from K - 1 degrees of freedom.
    pub relative_std_error: f64,
    /// The root mean square error of the estimate measured against the exact I,
    /// sqrt(Σ (m_k - I)² / K²) / I, from K degrees of freedom: an unbiased estimate of the
    /// mean square error, which needs the exact value and so only a laboratory has.
    pub relative_rmse: f64,
}

/// The running mean of each replica.
#[derive(Clone, Debug)]
pub(crate) struct ReplicaMeans {
    replicas: Vec<RunningMoments>,
}

impl ReplicaMeans {
    /// `replicas` empty replicas.
    pub(crate) fn new(replicas: u32) -> Self {
        Self { replicas: vec![RunningMoments::default(); replicas as usize] }
    }

    /// Adds sample `sample` (an excess F / I - 1) to its replica, `sample mod K`.
    #[inline]
    pub(crate) fn push(&mut self, sample: u64, excess: f64) {
        let replica = (sample % self.replicas.len() as u64) as usize;
        self.replicas[replica].push(excess);
    }

    /// The error from the replicas so far; `None` with fewer than two replicas or while they
    /// are of unequal size (the mean of the replica means is then not the run's estimate).
    pub(crate) fn error(&self) -> Option<ReplicaError> {
        let count = self.replicas.first()?.count;
        if self.replicas.len() < 2 || count == 0 || self.replicas.iter().any(|replica| replica.count != count) {
            return None;
        }
        let replicas = self.replicas.len() as f64;
        let mean = self.replicas.iter().map(|replica| replica.mean).sum::<f64>() / replicas;
        let spread = self.replicas.iter().map(|replica| (replica.mean - mean).powi(2)).sum::<f64>();
        let distance = self.replicas.iter().map(|replica| replica.mean.powi(2)).sum::<f64>();
        Some(ReplicaError {
            replicas: self.replicas.len() as u32,
            relative_std_error: (spread / (replicas * (replicas - 1.0))).sqrt(),
            relative_rmse: distance.sqrt() / replicas,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replica_error_is_the_spread_and_the_distance_of_the_replica_means() {
        // What it catches: a wrong divisor (K² against K (K - 1)), samples put in the wrong
        // replica, or an estimate given while the replicas are of unequal size.
        let mut means = ReplicaMeans::new(3);
        // Replica means 1, 2, 6 (excesses), two samples each.
        for (sample, excess) in [0.0, 1.0, 5.0, 2.0, 3.0, 7.0].into_iter().enumerate() {
            means.push(sample as u64, excess);
            if sample == 4 {
                assert_eq!(means.error(), None, "replicas of 2, 2 and 1 samples");
            }
        }
        let error = means.error().expect("three equal replicas");
        // Mean 3; spread 4 + 1 + 9 = 14 over 3 x 2; distance from 0: 1 + 4 + 36 = 41.
        assert_eq!(error.replicas, 3);
        assert!((error.relative_std_error - (14.0f64 / 6.0).sqrt()).abs() < 1e-15);
        assert!((error.relative_rmse - 41.0f64.sqrt() / 3.0).abs() < 1e-15);
        assert_eq!(ReplicaMeans::new(1).error(), None);
    }
}
