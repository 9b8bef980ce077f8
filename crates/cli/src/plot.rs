//! Log-log line charts (SVG and PNG) with `plotters`, for error against time or samples.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Result};
use plotters::prelude::*;

/// One labelled curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points; those with a non-positive coordinate are left out of a log plot.
    pub points: Vec<(f64, f64)>,
}

/// Titles and axis names of a chart.
#[derive(Clone, Copy, Debug)]
pub struct Labels<'a> {
    /// Chart title.
    pub title: &'a str,
    /// x axis name.
    pub x: &'a str,
    /// y axis name.
    pub y: &'a str,
}

/// Fonts plotters can draw text with: DejaVu Sans from the system (Debian `fonts-dejavu-core`).
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let candidates = [
                "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/TTF/DejaVuSans.ttf",
            ];
            let bytes = candidates
                .iter()
                .find_map(|path| std::fs::read(path).ok())
                .ok_or_else(|| "no DejaVu Sans font found (Debian package fonts-dejavu-core)".to_string())?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| "invalid font file".to_string())
        })
        .clone()
        .map_err(|message| anyhow!(message))
}

/// Writes the chart as `<stem>.svg` and `<stem>.png` in `folder`.
pub fn write_log_log_chart(folder: &Path, stem: &str, labels: Labels<'_>, series: &[Series]) -> Result<()> {
    ensure_font()?;
    let points = || {
        series
            .iter()
            .flat_map(|curve| curve.points.iter())
            .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
    };
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for (x, y) in points() {
        x_min = x_min.min(*x);
        x_max = x_max.max(*x);
        y_min = y_min.min(*y);
        y_max = y_max.max(*y);
    }
    if !(x_max > 0.0 && y_max > 0.0) {
        bail!("nothing to plot: no point with positive coordinates");
    }
    // Pad by a factor so that lines do not touch the frame.
    let ranges = ((x_min / 1.2)..(x_max * 1.2), (y_min / 1.5)..(y_max * 1.5));
    let svg_path = folder.join(format!("{stem}.svg"));
    let png_path = folder.join(format!("{stem}.png"));
    draw(SVGBackend::new(&svg_path, (960, 640)).into_drawing_area(), labels, series, ranges.clone())?;
    draw(BitMapBackend::new(&png_path, (960, 640)).into_drawing_area(), labels, series, ranges)?;
    Ok(())
}

fn draw<Backend: DrawingBackend>(
    area: DrawingArea<Backend, plotters::coord::Shift>,
    labels: Labels<'_>,
    series: &[Series],
    (x_range, y_range): (std::ops::Range<f64>, std::ops::Range<f64>),
) -> Result<()>
where
    Backend::ErrorType: 'static,
{
    let failed = |error: DrawingAreaErrorKind<Backend::ErrorType>| anyhow!("cannot draw the chart: {error}");
    area.fill(&WHITE).map_err(failed)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(labels.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
        .map_err(failed)?;
    chart
        .configure_mesh()
        .x_desc(labels.x)
        .y_desc(labels.y)
        .x_label_formatter(&|value| format!("{value:.3e}"))
        .y_label_formatter(&|value| format!("{value:.2e}"))
        .draw()
        .map_err(failed)?;
    for (index, curve) in series.iter().enumerate() {
        let color = Palette99::pick(index).to_rgba();
        let points: Vec<(f64, f64)> = curve.points.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect();
        chart
            .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
            .map_err(failed)?
            .label(curve.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(points.iter().map(|point| Circle::new(*point, 3, color.filled()))).map_err(failed)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(failed)?;
    area.present().map_err(failed)?;
    Ok(())
}
