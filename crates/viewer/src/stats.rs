//! The figures of the statistics panel, measured from a film and the time spent rendering it,
//! and the way they are written: one function per figure so that tests format them alike.

use pathlab_render::film::{ErrorEstimate, Film};

use crate::display::{relative_variance, PixelView};

/// What a film and its render time say about an estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfStats {
    /// Samples per pixel.
    pub spp: u32,
    /// Seconds spent in render passes of this film (publishing and waiting excluded).
    pub seconds: f64,
    /// Camera paths traced.
    pub samples: u64,
    /// Rays traced.
    pub rays: u64,
    /// sqrt(mean over pixels and channels of the variance of the mean), from the film's
    /// [`ErrorEstimate`]; `None` where it makes none.
    pub estimated_rmse: Option<f64>,
    /// Where the film's error comes from.
    pub error_estimate: ErrorEstimate,
    /// The film's 95 % interval for the RMSE of its image against the exact one (from four
    /// samples per pixel on).
    pub estimated_rmse_interval: Option<(f64, f64)>,
    /// Mean over pixels of the relative variance of the mean (pixels with positive mean).
    pub mean_relative_variance: f64,
    /// Samples that were NaN or infinite, dropped from the statistics.
    pub nonfinite: u64,
    /// RMSE of the mean image against the loaded reference, if any.
    pub true_rmse: Option<f64>,
}

impl HalfStats {
    /// Measures `film`, rendered in `seconds` with `samples` paths and `rays` rays.
    #[must_use]
    pub fn measure(film: &Film, seconds: f64, samples: u64, rays: u64, reference: Option<&[[f32; 3]]>) -> Self {
        let (estimated_rmse, estimated_rmse_interval) = film.estimated_rmse_and_interval();
        Self {
            spp: film.samples_per_pixel(),
            seconds,
            samples,
            rays,
            estimated_rmse,
            error_estimate: film.error_estimate(),
            estimated_rmse_interval,
            mean_relative_variance: mean_relative_variance(film),
            nonfinite: film.nonfinite_count(),
            true_rmse: reference.map(|reference| rmse_against(film, reference)),
        }
    }

    /// Camera paths per second of render time.
    #[must_use]
    pub fn samples_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.samples as f64 / self.seconds
        } else {
            0.0
        }
    }

    /// Rays per second of render time.
    #[must_use]
    pub fn rays_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.rays as f64 / self.seconds
        } else {
            0.0
        }
    }

    /// Efficiency 1 / (variance x time), with the variance the film's estimated mean squared
    /// error (the square of [`Self::estimated_rmse`]); 0 until both are known.
    #[must_use]
    pub fn efficiency(&self) -> f64 {
        let variance = self.estimated_rmse.map_or(0.0, |rmse| rmse * rmse);
        if variance > 0.0 && self.seconds > 0.0 {
            1.0 / (variance * self.seconds)
        } else {
            0.0
        }
    }
}

/// Mean over the pixels with a positive mean of the relative variance of the mean; 0 when none.
#[must_use]
pub fn mean_relative_variance(film: &Film) -> f64 {
    let (sum, count) = (0..film.pixels().len())
        .map(|index| relative_variance(&PixelView::of(film, index)))
        .filter(|value| value.is_finite())
        .fold((0.0, 0u64), |(sum, count), value| (sum + value, count + 1));
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// RMSE of the film's mean image against `reference`, over pixels and channels.
#[must_use]
pub fn rmse_against(film: &Film, reference: &[[f32; 3]]) -> f64 {
    if film.pixels().is_empty() || film.pixels().len() != reference.len() {
        return f64::NAN;
    }
    let total: f64 = film
        .pixels()
        .iter()
        .zip(reference)
        .map(|(pixel, truth)| {
            (0..3).map(|channel| (pixel.mean[channel] - f64::from(truth[channel])).powi(2)).sum::<f64>()
        })
        .sum();
    (total / (3.0 * film.pixels().len() as f64)).sqrt()
}

/// A figure in scientific notation with four significant digits, `1.234e-3`.
#[must_use]
pub fn format_scientific(value: f64) -> String {
    if value == 0.0 {
        "0".into()
    } else if value.is_finite() {
        format!("{value:.3e}")
    } else {
        "–".into()
    }
}

/// Render time, `12.34 s`.
#[must_use]
pub fn format_seconds(seconds: f64) -> String {
    if seconds < 100.0 {
        format!("{seconds:.2} s")
    } else {
        let minutes = (seconds / 60.0).floor();
        format!("{minutes:.0} min {:.0} s", seconds - 60.0 * minutes)
    }
}

/// A rate with an SI prefix and three significant digits, `1.23 M/s`, `171 k/s`: no wider
/// than a figure in scientific notation, so that the statistics' columns stay narrow.
#[must_use]
pub fn format_rate(per_second: f64) -> String {
    let (value, unit) = if per_second >= 1e6 {
        (per_second / 1e6, "M/s")
    } else if per_second >= 1e3 {
        (per_second / 1e3, "k/s")
    } else {
        (per_second, "/s")
    };
    let decimals = if value >= 100.0 {
        0
    } else if value >= 10.0 {
        1
    } else {
        2
    };
    format!("{value:.decimals$} {unit}")
}

/// A ratio, `2.31x`.
#[must_use]
pub fn format_ratio(ratio: f64) -> String {
    if ratio.is_finite() && ratio > 0.0 {
        format!("{ratio:.2}x")
    } else {
        "–".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats() {
        assert_eq!(format_scientific(0.001_234_56), "1.235e-3");
        assert_eq!(format_scientific(f64::NAN), "–");
        assert_eq!(format_seconds(2.71), "2.71 s");
        assert_eq!(format_seconds(125.0), "2 min 5 s");
        assert_eq!(format_rate(2_500_000.0), "2.50 M/s");
        assert_eq!(format_rate(12_345_678.0), "12.3 M/s");
        assert_eq!(format_rate(171_040.0), "171 k/s");
        assert_eq!(format_rate(532.4), "532 /s");
        assert_eq!(format_ratio(2.0), "2.00x");
    }

    #[test]
    fn efficiency_is_inverse_mse_time() {
        let stats = HalfStats { estimated_rmse: Some(0.1), seconds: 2.0, ..HalfStats::default() };
        assert!((stats.efficiency() - 50.0).abs() < 1e-9);
        assert_eq!(HalfStats::default().efficiency(), 0.0);
    }
}
