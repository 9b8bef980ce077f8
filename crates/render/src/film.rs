//! Progressive accumulation with measured noise: per pixel and channel, the running mean and
//! Welford's sum of squared deviations in f64 (Welford 1962; Knuth, TAOCP vol. 2, 4.2.2), with
//! the third and fourth central sums M3, M4 beside it (Pebay 2008, eq. 2.1 and 2.2, one sample
//! at a time).
//!
//! From these the film reports the variance of each pixel's mean, s^2 / n with
//! s^2 = M2 / (n - 1), and the image's estimated RMSE, sqrt(E) with E = mean over the K pixel
//! channels of s^2 / n: the error the renderer itself measures, not a guess.
//!
//! E is unbiased for the mean squared error T = mean of e^2 of this very image (e = pixel mean
//! minus the exact value), but one render's E scatters around T. How far: for one channel of n
//! independent samples, d = e^2 - s^2 / n has mean 0 and, for any distribution, variance
//! exactly 2 sigma^4 / (n (n - 1)) (the fourth-moment terms of Var(e^2), Var(s^2) and their
//! covariance cancel). sigma^4 is estimated without bias from s^4 and m4 = M4 / n, solving
//! E\[s^4\] = sigma^4 (1 - (n - 3) / (n (n - 1))) + mu4 / n and
//! E\[m4\] = mu4 (n - 1)(n^2 - 3n + 3) / n^3 + sigma^4 3 (2n - 3)(n - 1) / n^3 for sigma^4.
//! Pixels are independent; the channels of a pixel are not, so the variance of a pixel's
//! sum over its channels is bounded by (sum of the channels' standard deviations)^2, exact for
//! grey pixels and conservative for coloured ones. Then T - E is about normal (a sum over
//! many pixels) with that variance summed over pixels, divided by K^2, and the 95 % interval for
//! the RMSE of this image is [sqrt(max(0, E - 1.96 sd)), sqrt(E + 1.96 sd)]. Where a few pixels
//! carry most of the variance the sum is far from normal and the interval is wide: a wide
//! interval says the estimate is dominated by a few pixels. Each pixel's d is skewed, so the
//! normal approximation needs many pixels: in a white furnace at 8 spp the interval held the true
//! RMSE in 92.2 % of renders of 144 pixels and 94.1 % of renders of 576 (tests/error_interval.rs).
//!
//! Those formulas need independent samples. Stratified and low-discrepancy samples of a pixel
//! are correlated, and their sample variance overstates the error of the mean, often by far;
//! such a render draws its samples as K independently randomised replicas (sample s in replica
//! s mod K, see [`crate::sampler`]), the film keeps each replica's sum per pixel, and the error
//! comes from the K replica means instead ([`ErrorEstimate::Replicas`]): they are K independent,
//! identically distributed estimates whose average is the pixel mean, so the formulas above
//! hold with the replica means as the samples and n = K. The variance of the mean is then
//! estimated from K - 1 degrees of freedom: per pixel a rough figure, over the image an
//! average of many. With one replica nothing measures the error, and the film says so
//! ([`ErrorEstimate::NotEstimated`]) instead of giving a wrong figure.

use crate::{luminance, Rgb};

/// Where a film's error of the mean comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ErrorEstimate {
    /// Each pixel's sample variance over its sample count, for independent samples.
    #[default]
    SampleVariance,
    /// The spread of this many independently randomised replicas' means (at least 2).
    Replicas(u32),
    /// Correlated samples in a single randomisation: the error is not estimated.
    NotEstimated,
}

impl ErrorEstimate {
    /// What the estimate is, in words for a report or a panel: "sample variance",
    /// "4 replicas", "not estimated".
    #[must_use]
    pub fn describe(self) -> String {
        match self {
            Self::SampleVariance => "sample variance".into(),
            Self::Replicas(replicas) => format!("{replicas} replicas"),
            Self::NotEstimated => "not estimated".into(),
        }
    }

    /// Replica sums kept per pixel.
    const fn replica_count(self) -> usize {
        match self {
            Self::Replicas(replicas) => replicas as usize,
            _ => 0,
        }
    }
}

/// The sum of one replica's finite samples in one pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReplicaSum {
    /// Finite samples added.
    pub count: u32,
    /// Their sum per channel.
    pub sum: [f64; 3],
}

impl ReplicaSum {
    /// Adds one sample, unless a channel of it or of its light-sampled part `light_part` is NaN
    /// or infinite (the samples [`PixelStats::add`] drops).
    #[inline]
    pub fn add(&mut self, value: Rgb, light_part: Rgb) {
        if value.is_finite() && light_part.is_finite() {
            self.count += 1;
            for channel in 0..3 {
                self.sum[channel] += f64::from(value[channel]);
            }
        }
    }
}

/// The two-sided 95 % point of the standard normal, for [`Film::estimated_rmse_interval`].
pub const RMSE_INTERVAL_Z: f64 = 1.959_963_984_540_054;

/// The statistics of one pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Finite samples accumulated.
    pub count: u32,
    /// Running mean per channel.
    pub mean: [f64; 3],
    /// Sum of squared deviations from the mean per channel.
    pub m2: [f64; 3],
    /// Sum of cubed deviations from the mean per channel.
    pub m3: [f64; 3],
    /// Sum of fourth powers of the deviations from the mean per channel.
    pub m4: [f64; 3],
    /// Samples rejected because a channel was NaN or infinite.
    pub nonfinite: u32,
    /// Running mean of the luminance that light sampling contributed.
    pub light_luminance_mean: f64,
}

impl PixelStats {
    /// Adds one sample; a sample with a NaN or infinite channel is counted and dropped.
    /// `light_part` is the share of `value` that light sampling contributed.
    #[inline]
    pub fn add(&mut self, value: Rgb, light_part: Rgb) {
        if !value.is_finite() || !light_part.is_finite() {
            self.nonfinite += 1;
            return;
        }
        self.add_finite(value.to_array().map(f64::from), f64::from(luminance(light_part)));
    }

    /// Adds one finite sample `values` whose light-sampled luminance is `light_luminance`.
    #[inline]
    fn add_finite(&mut self, values: [f64; 3], light_luminance: f64) {
        self.count += 1;
        let count = f64::from(self.count);
        for (channel, sample) in values.into_iter().enumerate() {
            let delta = sample - self.mean[channel];
            let delta_n = delta / count;
            let term = delta * delta_n * (count - 1.0);
            // Pebay 2008, eq. 2.2 (with the old M2 and M3), then eq. 2.1 for M3.
            self.m4[channel] += term * delta_n * delta_n * (count * count - 3.0 * count + 3.0)
                + 6.0 * delta_n * delta_n * self.m2[channel]
                - 4.0 * delta_n * self.m3[channel];
            self.m3[channel] += term * delta_n * (count - 2.0) - 3.0 * delta_n * self.m2[channel];
            self.mean[channel] += delta_n;
            self.m2[channel] += delta * (sample - self.mean[channel]);
        }
        self.light_luminance_mean += (light_luminance - self.light_luminance_mean) / count;
    }

    /// Fraction of the pixel's luminance that light sampling carried (0 where the pixel is black):
    /// Veach's picture of which strategy wins where.
    #[must_use]
    pub fn light_share(&self) -> f64 {
        let total = 0.2126 * self.mean[0] + 0.7152 * self.mean[1] + 0.0722 * self.mean[2];
        if total > 0.0 {
            (self.light_luminance_mean / total).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The mean per channel.
    #[must_use]
    pub fn mean(&self) -> [f64; 3] {
        self.mean
    }

    /// Variance per channel of d = e^2 - s^2 / n, the gap between this pixel's squared error
    /// and its estimate (module docs): 2 sigma^4 / (n (n - 1)) with sigma^4 estimated without
    /// bias from M2 and M4, at least 0; 0 with fewer than four samples.
    #[must_use]
    pub fn variance_of_error_estimate(&self) -> [f64; 3] {
        if self.count < 4 {
            return [0.0; 3];
        }
        let n = f64::from(self.count);
        std::array::from_fn(|channel| {
            let s2 = self.m2[channel] / (n - 1.0);
            let m4 = self.m4[channel] / n;
            // Eliminate mu4 from the two expectations (module docs) and solve for sigma^4.
            let (s4_sigma, s4_mu) = (1.0 - (n - 3.0) / (n * (n - 1.0)), 1.0 / n);
            let (m4_sigma, m4_mu) =
                (3.0 * (2.0 * n - 3.0) * (n - 1.0) / n.powi(3), (n - 1.0) * (n * n - 3.0 * n + 3.0) / n.powi(3));
            let ratio = s4_mu / m4_mu;
            let sigma4 = ((s2 * s2 - ratio * m4) / (s4_sigma - ratio * m4_sigma)).max(0.0);
            2.0 * sigma4 / (n * (n - 1.0))
        })
    }

    /// Variance of the mean per channel, s^2 / n; 0 with fewer than two samples.
    #[must_use]
    pub fn variance_of_mean(&self) -> [f64; 3] {
        if self.count < 2 {
            return [0.0; 3];
        }
        let count = f64::from(self.count);
        self.m2.map(|m2| m2 / ((count - 1.0) * count))
    }
}

/// An image of pixel statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    width: u32,
    height: u32,
    pixels: Vec<PixelStats>,
    samples_per_pixel: u32,
    /// Where the error comes from, set by the first pass.
    error_estimate: ErrorEstimate,
    /// Per pixel, the sums of its replicas ([`ErrorEstimate::Replicas`] only), pixel-major.
    replica_sums: Vec<ReplicaSum>,
}

/// The parts of a film a pass writes, for the renderer.
pub(crate) struct PassTarget<'film> {
    /// Every pixel, row-major.
    pub pixels: &'film mut [PixelStats],
    /// The replica sums, `replicas` per pixel in pixel order; empty without replicas.
    pub replica_sums: &'film mut [ReplicaSum],
    /// Replica sums per pixel, 0 without replicas.
    pub replicas: usize,
}

impl Film {
    /// An empty film of `width` x `height` pixels.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![PixelStats::default(); width as usize * height as usize],
            samples_per_pixel: 0,
            error_estimate: ErrorEstimate::default(),
            replica_sums: Vec::new(),
        }
    }

    /// Where this film's error of the mean comes from (the sample variance until a pass says
    /// otherwise).
    #[must_use]
    pub const fn error_estimate(&self) -> ErrorEstimate {
        self.error_estimate
    }

    /// Width in pixels.
    #[must_use]
    pub const fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub const fn height(&self) -> u32 {
        self.height
    }

    /// Samples taken per pixel so far, finite or not: the next pass starts at this sample index.
    #[must_use]
    pub const fn samples_per_pixel(&self) -> u32 {
        self.samples_per_pixel
    }

    /// The statistics of every pixel, row-major from the top-left.
    #[must_use]
    pub fn pixels(&self) -> &[PixelStats] {
        &self.pixels
    }

    /// What a pass of `samples` per pixel writes, whose error comes from `error_estimate`, for
    /// the renderer. The first pass of a film sets its estimate; a later pass must keep it.
    pub(crate) fn begin_pass(&mut self, samples: u32, error_estimate: ErrorEstimate) -> PassTarget<'_> {
        if self.samples_per_pixel == 0 {
            self.error_estimate = error_estimate;
            self.replica_sums = vec![ReplicaSum::default(); self.pixels.len() * error_estimate.replica_count()];
        }
        assert_eq!(self.error_estimate, error_estimate, "a pass must continue the film's sampler and replicas");
        self.samples_per_pixel += samples;
        PassTarget {
            pixels: &mut self.pixels,
            replica_sums: &mut self.replica_sums,
            replicas: self.error_estimate.replica_count(),
        }
    }

    /// The replica means of pixel `index` as the samples of a [`PixelStats`], whose variance
    /// of the mean and of the error estimate are then the replica-based ones (module docs);
    /// `None` unless every replica has the same number of samples.
    fn replica_stats(&self, index: usize) -> Option<PixelStats> {
        let replicas = self.error_estimate.replica_count();
        let sums = &self.replica_sums[index * replicas..(index + 1) * replicas];
        let count = sums.first()?.count;
        if count == 0 || sums.iter().any(|replica| replica.count != count) {
            return None;
        }
        let mut stats = PixelStats::default();
        for replica in sums {
            stats.add_finite(replica.sum.map(|sum| sum / f64::from(count)), 0.0);
        }
        Some(stats)
    }

    /// The statistics whose variance of the mean is pixel `index`'s error: its own samples'
    /// for independent samples, its replica means' with replicas; `None` where the error is
    /// not estimated (one replica, or replicas of unequal size: a sample count that is not a
    /// multiple of the replicas, or a NaN dropped).
    fn error_stats(&self, index: usize) -> Option<PixelStats> {
        match self.error_estimate {
            ErrorEstimate::SampleVariance => Some(self.pixels[index]),
            ErrorEstimate::Replicas(_) => self.replica_stats(index),
            ErrorEstimate::NotEstimated => None,
        }
    }

    /// The variance of pixel `index`'s mean per channel, from [`Self::error_estimate`]; `None`
    /// where it is not estimated.
    #[must_use]
    pub fn pixel_variance_of_mean(&self, index: usize) -> Option<[f64; 3]> {
        self.error_stats(index).map(|stats| stats.variance_of_mean())
    }

    /// The statistics at (`x`, `y`).
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> &PixelStats {
        &self.pixels[(y * self.width + x) as usize]
    }

    /// Samples dropped because they were NaN or infinite, over the whole film.
    #[must_use]
    pub fn nonfinite_count(&self) -> u64 {
        self.pixels.iter().map(|pixel| u64::from(pixel.nonfinite)).sum()
    }

    /// The mean image, RGB per pixel.
    #[must_use]
    pub fn mean_image(&self) -> Vec<[f32; 3]> {
        self.pixels.iter().map(|pixel| pixel.mean.map(|value| value as f32)).collect()
    }

    /// The variance of each pixel's mean, RGB per pixel, from [`Self::error_estimate`]; `None`
    /// where the error is not estimated.
    #[must_use]
    pub fn variance_of_mean_image(&self) -> Option<Vec<[f32; 3]>> {
        (0..self.pixels.len())
            .map(|index| self.pixel_variance_of_mean(index).map(|variance| variance.map(|value| value as f32)))
            .collect()
    }

    /// sqrt(mean over pixels and channels of the variance of the mean): the RMSE the film
    /// expects its mean image to have against the true image, from [`Self::error_estimate`];
    /// `None` where the error is not estimated.
    #[must_use]
    pub fn estimated_rmse(&self) -> Option<f64> {
        if self.pixels.is_empty() {
            return Some(0.0);
        }
        let mut total = 0.0;
        for index in 0..self.pixels.len() {
            total += self.pixel_variance_of_mean(index)?.iter().sum::<f64>();
        }
        Some((total / (3.0 * self.pixels.len() as f64)).sqrt())
    }

    /// A 95 % interval for the RMSE of this image against the exact one (module docs), or
    /// `None` before four samples (or four replicas) per pixel and where the error is not
    /// estimated.
    #[must_use]
    pub fn estimated_rmse_interval(&self) -> Option<(f64, f64)> {
        self.estimated_rmse_and_interval().1
    }

    /// [`Self::estimated_rmse`] and [`Self::estimated_rmse_interval`] from one sweep of the
    /// pixels, for a caller that wants both (the viewer measures them after every pass).
    #[must_use]
    pub fn estimated_rmse_and_interval(&self) -> (Option<f64>, Option<(f64, f64)>) {
        if self.pixels.is_empty() {
            return (Some(0.0), None);
        }
        let channels = 3.0 * self.pixels.len() as f64;
        // The first sum is `estimated_rmse`'s, term for term; the second needs four samples in
        // every pixel.
        let (mut total, mut variance, mut four_samples) = (0.0, 0.0, true);
        for index in 0..self.pixels.len() {
            let Some(stats) = self.error_stats(index) else { return (None, None) };
            total += stats.variance_of_mean().iter().sum::<f64>();
            four_samples &= stats.count >= 4;
            if four_samples {
                variance +=
                    stats.variance_of_error_estimate().iter().map(|variance| variance.sqrt()).sum::<f64>().powi(2);
            }
        }
        let mse = total / channels;
        let half_width = RMSE_INTERVAL_Z * variance.sqrt() / channels;
        let interval = four_samples.then(|| ((mse - half_width).max(0.0).sqrt(), (mse + half_width).sqrt()));
        (Some(mse.sqrt()), interval)
    }

    /// Forgets every sample (and the sampler's error estimate with them).
    pub fn clear(&mut self) {
        self.pixels.fill(PixelStats::default());
        self.samples_per_pixel = 0;
        self.error_estimate = ErrorEstimate::default();
        self.replica_sums = Vec::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_the_two_pass_formula() {
        let values = [1.0f32, 4.0, 2.5, 1e6, -3.0, 7.25];
        let mut pixel = PixelStats::default();
        for value in values {
            pixel.add(Rgb::splat(value), Rgb::ZERO);
        }
        let count = values.len() as f64;
        let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / count;
        let variance = values.iter().map(|&v| (f64::from(v) - mean).powi(2)).sum::<f64>() / (count - 1.0);
        assert!((pixel.mean()[0] - mean).abs() < 1e-9 * mean.abs());
        assert!((pixel.variance_of_mean()[1] - variance / count).abs() < 1e-9 * variance);
    }

    #[test]
    fn higher_moments_match_the_two_pass_formulas() {
        let values = [1.0f32, 4.0, 2.5, 1e3, -3.0, 7.25, 0.5, 0.0, 12.0];
        let mut pixel = PixelStats::default();
        for value in values {
            pixel.add(Rgb::new(value, 2.0 * value, -value), Rgb::ZERO);
        }
        let count = values.len() as f64;
        let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / count;
        let central = |power: i32| values.iter().map(|&v| (f64::from(v) - mean).powi(power)).sum::<f64>();
        for (channel, scale) in [(0, 1.0f64), (1, 2.0), (2, -1.0)] {
            assert!((pixel.m3[channel] - scale.powi(3) * central(3)).abs() < 1e-9 * central(3).abs() * 8.0);
            assert!((pixel.m4[channel] - scale.powi(4) * central(4)).abs() < 1e-9 * central(4) * 16.0);
        }
    }

    #[test]
    fn the_error_estimates_variance_is_unbiased_for_normal_samples() {
        // For normal samples sigma^4 is known: the mean over many pixels of the estimated
        // Var(d) must match 2 sigma^4 / (n (n - 1)) within its standard error (z < 4).
        let (n, pixels, sigma) = (8u32, 20_000u32, 0.5f64);
        let mut stream = crate::sampler::SampleStream::new(7, 0, 0);
        let mut total = 0.0;
        let mut total_squared = 0.0;
        for _ in 0..pixels {
            let mut pixel = PixelStats::default();
            for _ in 0..n {
                // Box-Muller from the counter-based sampler.
                let u = stream.next_2d();
                let radius = (-2.0 * (1.0 - f64::from(u.x)).ln()).sqrt();
                let normal = radius * (std::f64::consts::TAU * f64::from(u.y)).cos();
                pixel.add(Rgb::splat((sigma * normal) as f32), Rgb::ZERO);
            }
            let estimate = pixel.variance_of_error_estimate()[0];
            total += estimate;
            total_squared += estimate * estimate;
        }
        let mean = total / f64::from(pixels);
        let standard_error = ((total_squared / f64::from(pixels) - mean * mean) / f64::from(pixels)).sqrt();
        let exact = 2.0 * sigma.powi(4) / (f64::from(n) * f64::from(n - 1));
        assert!(
            (mean - exact).abs() < 4.0 * standard_error,
            "{mean} against {exact} (standard error {standard_error})"
        );
    }

    #[test]
    fn nonfinite_samples_are_counted_and_kept_out() {
        let mut pixel = PixelStats::default();
        pixel.add(Rgb::ONE, Rgb::ZERO);
        pixel.add(Rgb::new(f32::NAN, 0.0, 0.0), Rgb::ZERO);
        pixel.add(Rgb::new(0.0, f32::INFINITY, 0.0), Rgb::ZERO);
        pixel.add(Rgb::splat(3.0), Rgb::ZERO);
        assert_eq!(pixel.count, 2);
        assert_eq!(pixel.nonfinite, 2);
        assert_eq!(pixel.mean(), [2.0; 3]);
    }

    /// A pixel of the grey samples `values`.
    fn grey_pixel(values: &[f32]) -> PixelStats {
        let mut pixel = PixelStats::default();
        for &value in values {
            pixel.add(Rgb::splat(value), Rgb::ZERO);
        }
        pixel
    }

    /// An independent unbiased estimate of sigma^4: the U-statistic of
    /// (x_i - x_j)^2 / 2 times (x_k - x_l)^2 / 2 over ordered quadruples of distinct indices,
    /// two independent factors of mean sigma^2 each. Symmetric, shift-invariant and of degree
    /// four, it is a combination of M2^2 and M4 and unbiased for every distribution, so it is
    /// the film's estimate exactly.
    fn sigma4_u_statistic(values: &[f64]) -> f64 {
        let n = values.len();
        let (mut total, mut count) = (0.0, 0.0);
        for i in 0..n {
            for j in (0..n).filter(|&j| j != i) {
                for k in (0..n).filter(|&k| k != i && k != j) {
                    for l in (0..n).filter(|&l| l != i && l != j && l != k) {
                        total += (values[i] - values[j]).powi(2) * (values[k] - values[l]).powi(2) / 4.0;
                        count += 1.0;
                    }
                }
            }
        }
        total / count
    }

    #[test]
    fn the_error_estimates_variance_is_the_u_statistic_of_sigma4() {
        for values in [
            &[0.0, 1.0, 2.0, 3.0, 10.0][..],
            &[-1.5, 4.0, 0.25, 0.25, 7.0, 2.0, -3.0],
            &[1.0, 1.0, 1.0, 5.0],
            &[0.0, 1.0, 3.0, 7.0],
        ] {
            let samples: Vec<f32> = values.iter().map(|&value| value as f32).collect();
            let pixel = grey_pixel(&samples);
            let n = values.len() as f64;
            let expected = 2.0 * sigma4_u_statistic(values) / (n * (n - 1.0));
            for variance in pixel.variance_of_error_estimate() {
                assert!((variance - expected).abs() <= 1e-12 * expected, "{values:?}: {variance} against {expected}");
            }
        }
        // Below four samples sigma^4 cannot be estimated without bias.
        for values in [&[][..], &[2.0], &[0.0, 2.0], &[0.0, 1.0, 5.0]] {
            assert_eq!(grey_pixel(values).variance_of_error_estimate(), [0.0; 3], "{values:?}");
        }
    }

    #[test]
    fn variance_of_the_mean_needs_two_samples() {
        assert_eq!(grey_pixel(&[3.0]).variance_of_mean(), [0.0; 3]);
        // Samples 0 and 2: s^2 = 2, s^2 / n = 1.
        assert_eq!(grey_pixel(&[0.0, 2.0]).variance_of_mean(), [1.0; 3]);
    }

    #[test]
    fn describe_names_each_estimate() {
        assert_eq!(ErrorEstimate::SampleVariance.describe(), "sample variance");
        assert_eq!(ErrorEstimate::Replicas(4).describe(), "4 replicas");
        assert_eq!(ErrorEstimate::NotEstimated.describe(), "not estimated");
    }

    #[test]
    fn replica_sums_add_finite_samples_only() {
        let mut sum = ReplicaSum::default();
        sum.add(Rgb::new(1.0, 2.0, 3.0), Rgb::ZERO);
        sum.add(Rgb::new(0.5, 0.25, 4.0), Rgb::ONE);
        sum.add(Rgb::new(f32::NAN, 1.0, 1.0), Rgb::ZERO);
        sum.add(Rgb::ONE, Rgb::new(0.0, f32::INFINITY, 0.0));
        assert_eq!(sum, ReplicaSum { count: 2, sum: [1.5, 2.25, 7.0] });
    }

    #[test]
    fn light_share_is_the_light_sampled_fraction_of_luminance() {
        let mut pixel = PixelStats::default();
        pixel.add(Rgb::new(1.0, 2.0, 3.0), Rgb::new(0.25, 0.5, 0.75));
        pixel.add(Rgb::new(3.0, 2.0, 1.0), Rgb::ZERO);
        // Mean (2, 2, 2), of luminance 2; the light-sampled luminance is half that of the first
        // sample's light part (0.25, 0.5, 0.75).
        let expected = 0.5 * (0.2126 * 0.25 + 0.7152 * 0.5 + 0.0722 * 0.75) / 2.0;
        assert!((pixel.light_share() - expected).abs() < 1e-7, "{} against {expected}", pixel.light_share());
        let mut red = PixelStats::default();
        red.add(Rgb::new(2.0, 0.0, 0.0), Rgb::new(1.0, 0.0, 0.0));
        assert!((red.light_share() - 0.5).abs() < 1e-7, "{}", red.light_share());
        let mut over = PixelStats::default();
        over.add(Rgb::ONE, Rgb::splat(3.0));
        assert_eq!(over.light_share(), 1.0);
        assert_eq!(grey_pixel(&[0.0, 0.0]).light_share(), 0.0);
    }

    #[test]
    fn a_film_indexes_counts_and_clears_its_pixels() {
        let mut film = Film::new(3, 2);
        assert_eq!((film.width(), film.height(), film.pixels().len()), (3, 2, 6));
        let target = film.begin_pass(2, ErrorEstimate::SampleVariance);
        assert_eq!((target.replicas, target.replica_sums.len()), (0, 0));
        // Pixel (x, y) = (2, 1) is the last, row-major.
        target.pixels[5].add(Rgb::new(1.0, 2.0, 3.0), Rgb::ZERO);
        target.pixels[5].add(Rgb::new(f32::NAN, 2.0, 3.0), Rgb::ZERO);
        target.pixels[1].add(Rgb::new(f32::INFINITY, 0.0, 0.0), Rgb::ZERO);
        target.pixels[1].add(Rgb::ONE, Rgb::ZERO);
        film.begin_pass(3, ErrorEstimate::SampleVariance);
        assert_eq!(film.samples_per_pixel(), 5);
        assert_eq!(film.pixel(2, 1).mean(), [1.0, 2.0, 3.0]);
        assert_eq!(film.pixel(1, 0).count, 1);
        assert_eq!(film.pixel(0, 1).count, 0);
        assert_eq!(film.nonfinite_count(), 2);
        let image = film.mean_image();
        assert_eq!((image[5], image[1], image[0]), ([1.0, 2.0, 3.0], [1.0; 3], [0.0; 3]));
        film.clear();
        assert_eq!(film, Film::new(3, 2));
        assert_eq!(film.error_estimate(), ErrorEstimate::SampleVariance);
    }

    #[test]
    #[should_panic(expected = "a pass must continue")]
    fn a_pass_must_keep_the_films_estimate() {
        let mut film = Film::new(1, 1);
        film.begin_pass(1, ErrorEstimate::Replicas(2));
        film.begin_pass(1, ErrorEstimate::SampleVariance);
    }

    #[test]
    fn the_estimated_rmse_is_the_root_mean_variance_of_the_means() {
        let mut film = Film::new(2, 1);
        assert_eq!(film.estimated_rmse(), Some(0.0));
        let target = film.begin_pass(2, ErrorEstimate::SampleVariance);
        // Pixel 0: grey samples 0 and 2, variance of the mean 1 per channel. Pixel 1: blue
        // samples 1 and 5, variance of the mean 4 in blue only.
        target.pixels[0].add(Rgb::ZERO, Rgb::ZERO);
        target.pixels[0].add(Rgb::splat(2.0), Rgb::ZERO);
        target.pixels[1].add(Rgb::new(1.0, 1.0, 1.0), Rgb::ZERO);
        target.pixels[1].add(Rgb::new(1.0, 1.0, 5.0), Rgb::ZERO);
        assert_eq!(film.variance_of_mean_image(), Some(vec![[1.0; 3], [0.0, 0.0, 4.0]]));
        assert_eq!(film.pixel_variance_of_mean(1), Some([0.0, 0.0, 4.0]));
        let rmse = film.estimated_rmse().expect("sample variance estimates the error");
        assert!((rmse - (7.0f64 / 6.0).sqrt()).abs() < 1e-15, "{rmse}");
        assert_eq!(Film::new(0, 0).estimated_rmse(), Some(0.0));
        assert_eq!(Film::new(0, 0).estimated_rmse_interval(), None);
    }

    #[test]
    fn replicas_estimate_the_error_from_their_means() {
        let mut film = Film::new(3, 1);
        let target = film.begin_pass(6, ErrorEstimate::Replicas(3));
        assert_eq!((target.replicas, target.replica_sums.len()), (3, 9));
        // Pixel 0: replica means 1, 2 and 6 (two samples each), whose s^2 / K is 7 / 3 (and 28 / 3
        // at twice the value). Pixel 1: means 0, 3 and 3, s^2 / K = 1. Pixel 2 lost a sample of
        // one replica and has no estimate.
        for (replica, (mean, other)) in [(1.0f32, 0.0f32), (2.0, 3.0), (6.0, 3.0)].into_iter().enumerate() {
            for offset in [-0.5, 0.5] {
                target.replica_sums[replica].add(Rgb::new(mean + offset, 2.0 * mean, 0.0), Rgb::ZERO);
                target.replica_sums[3 + replica].add(Rgb::splat(other + offset), Rgb::ZERO);
                target.replica_sums[6 + replica].add(Rgb::splat(mean + offset), Rgb::ZERO);
            }
        }
        target.replica_sums[7].count -= 1;
        assert_eq!(film.error_estimate(), ErrorEstimate::Replicas(3));
        for (pixel, expected) in [(0, [7.0 / 3.0, 28.0 / 3.0, 0.0]), (1, [1.0; 3])] {
            let variance = film.pixel_variance_of_mean(pixel).expect("equal replicas");
            for channel in 0..3 {
                assert!((variance[channel] - expected[channel]).abs() < 1e-12, "pixel {pixel}: {variance:?}");
            }
        }
        assert_eq!(film.pixel_variance_of_mean(2), None);
        assert_eq!(film.estimated_rmse(), None);
        assert_eq!(film.variance_of_mean_image(), None);

        let mut empty = Film::new(1, 1);
        empty.begin_pass(2, ErrorEstimate::Replicas(2));
        assert_eq!(empty.pixel_variance_of_mean(0), None, "replicas without samples estimate nothing");

        let mut single = Film::new(1, 1);
        let target = single.begin_pass(2, ErrorEstimate::NotEstimated);
        target.pixels[0].add(Rgb::ZERO, Rgb::ZERO);
        target.pixels[0].add(Rgb::ONE, Rgb::ZERO);
        assert_eq!((single.estimated_rmse(), single.estimated_rmse_interval()), (None, None));
    }

    #[test]
    fn the_rmse_interval_is_normal_around_the_estimate() {
        // 16 pixels of five coloured samples each, every pixel a different scale of the same
        // values: per channel Var(d) = 2 sigma^4 / (n (n - 1)) from the U-statistic, summed
        // over a pixel's channels as (sum of standard deviations)^2.
        let values = [0.0, 1.0, 2.0, 3.0, 10.0];
        let channel_scales = [1.0, 2.0, 0.5];
        let mut film = Film::new(4, 4);
        let target = film.begin_pass(5, ErrorEstimate::SampleVariance);
        let (mut mse, mut variance) = (0.0, 0.0);
        let n = values.len() as f64;
        // The values' sample variance: squared deviations from 3.2 sum to 62.8.
        let sample_variance = 62.8 / 4.0;
        for (index, pixel) in target.pixels.iter_mut().enumerate() {
            let scale = 1.0 + index as f64 / 4.0;
            for value in values {
                let sample = channel_scales.map(|channel_scale| (scale * channel_scale * value) as f32);
                pixel.add(Rgb::from_array(sample), Rgb::ZERO);
            }
            let mut deviations = 0.0;
            for channel_scale in channel_scales {
                let scaled: Vec<f64> = values.iter().map(|&value| scale * channel_scale * value).collect();
                mse += (scale * channel_scale).powi(2) * sample_variance / n;
                deviations += (2.0 * sigma4_u_statistic(&scaled) / (n * (n - 1.0))).sqrt();
            }
            variance += deviations * deviations;
        }
        let channels = 48.0;
        mse /= channels;
        let half_width = RMSE_INTERVAL_Z * variance.sqrt() / channels;
        assert!(mse > half_width, "the test wants an interval that does not reach 0");
        let rmse = film.estimated_rmse().expect("estimated");
        assert!((rmse * rmse - mse).abs() < 1e-9 * mse, "{rmse} against {}", mse.sqrt());
        let (low, high) = film.estimated_rmse_interval().expect("four samples and more");
        assert!((low - (mse - half_width).sqrt()).abs() < 1e-9, "{low}");
        assert!((high - (mse + half_width).sqrt()).abs() < 1e-9, "{high}");

        let mut few = Film::new(1, 1);
        let target = few.begin_pass(3, ErrorEstimate::SampleVariance);
        for value in [0.0, 1.0, 5.0] {
            target.pixels[0].add(Rgb::splat(value), Rgb::ZERO);
        }
        assert_eq!(few.estimated_rmse_interval(), None, "three samples give no interval");
        let target = few.begin_pass(1, ErrorEstimate::SampleVariance);
        target.pixels[0].add(Rgb::splat(2.0), Rgb::ZERO);
        assert!(few.estimated_rmse_interval().is_some(), "four samples give an interval");
    }

    #[test]
    fn the_combined_sweep_gives_estimated_rmse_bit_for_bit() {
        // Pixels of 1 to 6 samples at every pass (sample variance), and replicas whose counts are
        // equal or not: the combined sweep's RMSE is `estimated_rmse`'s, its `None`s included.
        // (Its interval is `estimated_rmse_interval` itself, tested above.)
        let mut stream = crate::sampler::SampleStream::new(5, 0, 0);
        let (mut estimated, mut not_estimated) = (0, 0);
        for error_estimate in [ErrorEstimate::SampleVariance, ErrorEstimate::Replicas(2), ErrorEstimate::NotEstimated] {
            let mut film = Film::new(3, 2);
            for _ in 0..6 {
                let replicas = error_estimate.replica_count();
                let target = film.begin_pass(1, error_estimate);
                for (index, pixel) in target.pixels.iter_mut().enumerate() {
                    let sample = Rgb::new(stream.next_1d(), 3.0 * stream.next_1d(), 0.25);
                    pixel.add(sample, Rgb::ZERO);
                    if replicas > 0 {
                        target.replica_sums[index * replicas + pixel.count as usize % replicas].add(sample, Rgb::ZERO);
                    }
                }
                let (rmse, _) = film.estimated_rmse_and_interval();
                assert_eq!(rmse.map(f64::to_bits), film.estimated_rmse().map(f64::to_bits), "{error_estimate:?}");
                estimated += usize::from(rmse.is_some());
                not_estimated += usize::from(rmse.is_none());
            }
        }
        assert!(estimated >= 6 && not_estimated >= 6, "{estimated} estimated, {not_estimated} not");
        assert_eq!(Film::new(0, 0).estimated_rmse_and_interval(), (Some(0.0), None));
    }
}
