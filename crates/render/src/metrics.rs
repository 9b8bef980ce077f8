//! Error of an image against a reference: RMSE, relative MSE, and the summaries a report of error
//! against run time needs (log-log slope, time to reach a target error).

/// Root mean squared error over pixels and channels.
#[must_use]
pub fn rmse(image: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    mean_over_channels(image, reference, |value, truth| (value - truth).powi(2)).sqrt()
}

/// Relative MSE (Rousselle, Knaus and Zwicker 2011): mean of (x - ref)^2 / (ref^2 + 0.01).
#[must_use]
pub fn relative_mse(image: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    mean_over_channels(image, reference, |value, truth| (value - truth).powi(2) / (truth * truth + 0.01))
}

fn mean_over_channels(image: &[[f32; 3]], reference: &[[f32; 3]], error: impl Fn(f64, f64) -> f64) -> f64 {
    assert_eq!(image.len(), reference.len(), "image and reference differ in size");
    if image.is_empty() {
        return 0.0;
    }
    let total: f64 = image
        .iter()
        .zip(reference)
        .map(|(pixel, truth)| {
            (0..3).map(|channel| error(f64::from(pixel[channel]), f64::from(truth[channel]))).sum::<f64>()
        })
        .sum();
    total / (3.0 * image.len() as f64)
}

/// Least-squares slope of log(y) against log(x) over the points with positive coordinates;
/// `None` with fewer than two such points. Monte Carlo error falls as time^-0.5.
#[must_use]
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> =
        points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    if logs.len() < 2 {
        return None;
    }
    let count = logs.len() as f64;
    let mean_x = logs.iter().map(|point| point.0).sum::<f64>() / count;
    let mean_y = logs.iter().map(|point| point.1).sum::<f64>() / count;
    let covariance: f64 = logs.iter().map(|(x, y)| (x - mean_x) * (y - mean_y)).sum();
    let variance: f64 = logs.iter().map(|(x, _)| (x - mean_x).powi(2)).sum();
    (variance > 0.0).then(|| covariance / variance)
}

/// The first time at which the error curve `points` (time, error), in time order, falls to
/// `target` or below, interpolated in log-log space; `None` if it never does.
#[must_use]
pub fn time_to_reach(points: &[(f64, f64)], target: f64) -> Option<f64> {
    let first = points.first()?;
    if first.1 <= target {
        return Some(first.0);
    }
    points.windows(2).find_map(|pair| {
        let ((time_a, error_a), (time_b, error_b)) = (pair[0], pair[1]);
        if error_b > target || error_a <= 0.0 || error_b <= 0.0 || time_a <= 0.0 {
            return None;
        }
        let fraction = (target.ln() - error_a.ln()) / (error_b.ln() - error_a.ln());
        Some((time_a.ln() + fraction * (time_b.ln() - time_a.ln())).exp())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_match_hand_computed_values() {
        let image = [[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]];
        let reference = [[1.0, 2.0, 1.0], [0.0, 1.0, 0.0]];
        assert!((rmse(&image, &reference) - (5.0f64 / 6.0).sqrt()).abs() < 1e-12);
        let expected_relative = (4.0 / 1.01 + 1.0 / 1.01) / 6.0;
        assert!((relative_mse(&image, &reference) - expected_relative).abs() < 1e-12);
    }

    #[test]
    fn slope_and_crossing_of_a_power_law() {
        let points: Vec<(f64, f64)> = (1..10).map(|k| (f64::from(k), 3.0 / f64::from(k).sqrt())).collect();
        assert!((log_log_slope(&points).expect("enough points") + 0.5).abs() < 1e-12);
        let time = time_to_reach(&points, 1.5).expect("reached");
        assert!((time - 4.0).abs() < 1e-9);
        assert_eq!(time_to_reach(&points, 0.1), None);
    }
}
