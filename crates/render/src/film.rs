//! Progressive accumulation with measured noise: per pixel and channel, the running mean and
//! Welford's sum of squared deviations in f64 (Welford 1962; Knuth, TAOCP vol. 2, 4.2.2).
//!
//! From these the film reports the variance of each pixel's mean, s^2 / n with
//! s^2 = M2 / (n - 1), and the image's estimated RMSE, sqrt(mean over pixels and channels of
//! s^2 / n): the error the renderer itself measures, not a guess.

use crate::{luminance, Rgb};

/// The statistics of one pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Finite samples accumulated.
    pub count: u32,
    /// Running mean per channel.
    pub mean: [f64; 3],
    /// Sum of squared deviations from the mean per channel.
    pub m2: [f64; 3],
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
        self.count += 1;
        let count = f64::from(self.count);
        for channel in 0..3 {
            let sample = f64::from(value[channel]);
            let delta = sample - self.mean[channel];
            self.mean[channel] += delta / count;
            self.m2[channel] += delta * (sample - self.mean[channel]);
        }
        self.light_luminance_mean += (f64::from(luminance(light_part)) - self.light_luminance_mean) / count;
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
        }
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

    /// Mutable pixels and the bookkeeping of a pass of `samples` per pixel, for the renderer.
    pub(crate) fn begin_pass(&mut self, samples: u32) -> &mut [PixelStats] {
        self.samples_per_pixel += samples;
        &mut self.pixels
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

    /// The variance of each pixel's mean, RGB per pixel.
    #[must_use]
    pub fn variance_of_mean_image(&self) -> Vec<[f32; 3]> {
        self.pixels.iter().map(|pixel| pixel.variance_of_mean().map(|value| value as f32)).collect()
    }

    /// sqrt(mean over pixels and channels of the variance of the mean): the RMSE the film
    /// expects its mean image to have against the true image.
    #[must_use]
    pub fn estimated_rmse(&self) -> f64 {
        if self.pixels.is_empty() {
            return 0.0;
        }
        let total: f64 = self.pixels.iter().map(|pixel| pixel.variance_of_mean().iter().sum::<f64>()).sum();
        (total / (3.0 * self.pixels.len() as f64)).sqrt()
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.pixels.fill(PixelStats::default());
        self.samples_per_pixel = 0;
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
}
