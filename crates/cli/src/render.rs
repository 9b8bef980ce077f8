//! `pathlab render`: a progressive render to EXR or PNG, with the film's own statistics.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pathlab_render::film::{ErrorEstimate, Film};
use pathlab_render::render::RenderJob;
use serde_json::json;

use crate::args::{resolve, thread_pool, EstimatorArgs, SceneArgs};
use pathlab_render::image_io::{write_image, write_text, ImageFormat};
use pathlab_render::settings::SettingsPatch;

/// Samples per pixel when neither `--spp` nor the scene file gives them.
const DEFAULT_SPP: u32 = 16;

/// A pass shorter than this is followed by one twice its size.
const PASS_GROWTH_LIMIT: Duration = Duration::from_millis(100);

/// Arguments of `pathlab render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Samples per pixel [default: the scene file's, else 16].
    #[arg(long, conflicts_with = "time")]
    spp: Option<u32>,
    /// Render for this many seconds instead of a fixed sample count (whole passes of 1 spp).
    #[arg(long)]
    time: Option<f64>,
    /// Worker threads; 0 uses every core.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Output image: .exr (linear float RGB) or .png (sRGB after --exposure).
    #[arg(long)]
    out: PathBuf,
    /// Also write the per-pixel variance of the mean as a linear EXR.
    #[arg(long)]
    variance_out: Option<PathBuf>,
    /// Write render statistics as JSON.
    #[arg(long)]
    stats_json: Option<PathBuf>,
    /// Exposure in stops applied to PNG output (EXR stays linear) [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f32>,
}

/// Runs `pathlab render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    // Check the output names before spending any time rendering.
    ImageFormat::from_path(&args.out)?;
    if let Some(path) = &args.variance_out {
        if ImageFormat::from_path(path)? != ImageFormat::Exr {
            bail!("--variance-out must be an .exr file: variances are linear values");
        }
    }
    if let Some(seconds) = args.time {
        if !(seconds > 0.0 && seconds.is_finite()) {
            bail!("--time must be a positive number of seconds, got {seconds}");
        }
    }
    let flags = SettingsPatch { spp: args.spp, exposure: args.exposure, ..args.estimator.patch() };
    let resolved = resolve(&args.scene, &flags)?;
    let exposure = resolved.exposure.unwrap_or(0.0);
    let spp = resolved.spp.unwrap_or(DEFAULT_SPP);
    let error_estimate = resolved.settings.sampler.error_estimate(resolved.settings.replicas);
    if args.variance_out.is_some() && error_estimate == ErrorEstimate::NotEstimated {
        bail!(
            "--variance-out needs an error estimate, and sampler={} with replicas=1 has none: use --replicas 2 or more",
            resolved.settings.sampler.name()
        );
    }
    let scene = &resolved.loaded.scene;
    let camera = scene.camera(&resolved.camera, resolved.width, resolved.height)?;
    let job = RenderJob { scene, camera, settings: resolved.settings, seed: resolved.seed };
    let pool = thread_pool(args.threads)?;
    let mut film = Film::new(resolved.width, resolved.height);

    let progress = if std::io::stderr().is_terminal() {
        let bar = match args.time {
            Some(_) => ProgressBar::new_spinner(),
            None => ProgressBar::new(u64::from(spp)),
        };
        bar.set_style(
            ProgressStyle::with_template("{spinner} {elapsed_precise} [{bar:30}] {pos}/{len} spp {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    } else {
        ProgressBar::hidden()
    };

    let start = Instant::now();
    let mut rays = 0u64;
    let mut samples = 0u64;
    // Passes double in size while they take under PASS_GROWTH_LIMIT: one-sample passes cost
    // about 10 % in thread wake-ups and progress updates on the Cornell box, while passes of a
    // fraction of a second keep the progress bar and `--time` fine-grained. The film does not
    // depend on how samples are split into passes.
    // With replicas, every pass is whole rounds of them, so that `--time` ends with equal replicas.
    let round = match error_estimate {
        ErrorEstimate::Replicas(replicas) => replicas,
        _ => 1,
    };
    let mut pass_samples = round;
    loop {
        let this_pass = match args.time {
            Some(seconds) => {
                if film.samples_per_pixel() > 0 && start.elapsed() >= Duration::from_secs_f64(seconds) {
                    break;
                }
                pass_samples
            }
            None => {
                if film.samples_per_pixel() >= spp {
                    break;
                }
                pass_samples.min(spp - film.samples_per_pixel())
            }
        };
        let pass_start = Instant::now();
        let pass = pool.install(|| job.render_pass(&mut film, this_pass));
        if pass_start.elapsed() < PASS_GROWTH_LIMIT {
            pass_samples = pass_samples.saturating_mul(2);
        }
        rays += pass.rays;
        samples += pass.samples;
        progress.set_position(u64::from(film.samples_per_pixel()));
        // The estimate is a sweep of the film while the render threads wait: only for a bar that
        // is shown.
        if !progress.is_hidden() {
            progress.set_message(
                film.estimated_rmse()
                    .map_or_else(|| "error not estimated".to_string(), |rmse| format!("estimated RMSE {rmse:.3e}")),
            );
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    progress.finish_and_clear();

    write_image(&args.out, film.width(), film.height(), &film.mean_image(), exposure)?;
    if let Some(path) = &args.variance_out {
        let Some(variance) = film.variance_of_mean_image() else {
            bail!("the film has no error estimate: its replicas hold unequal sample counts");
        };
        write_image(path, film.width(), film.height(), &variance, 0.0)?;
    }
    let stats = json!({
        "scene": resolved.loaded.path,
        "spp": film.samples_per_pixel(),
        "width": film.width(),
        "height": film.height(),
        "seed": resolved.seed,
        "threads": pool.current_num_threads(),
        "render_seconds": seconds,
        "samples_per_second": samples as f64 / seconds,
        "rays_per_second": rays as f64 / seconds,
        "rays": rays,
        "nonfinite": film.nonfinite_count(),
        "estimated_rmse": film.estimated_rmse(),
        "error_estimate": film.error_estimate().describe(),
        "estimated_rmse_interval": film.estimated_rmse_interval().map(|(low, high)| [low, high]),
        "settings": resolved.settings,
        "config": resolved.settings.label(),
        "scene_summary": scene.summary(),
        "environment": scene.environment().map(|environment| environment.describe()),
        "environment_notes": resolved.loaded.environment_notes,
        "warnings": scene.warnings(),
    });
    let interval = film.estimated_rmse_interval();
    let error = match film.estimated_rmse() {
        Some(rmse) => format!(
            "estimated RMSE {rmse:.4e} from the {}{}",
            film.error_estimate().describe(),
            interval.map_or(String::new(), |(low, high)| format!(" (95 % interval {low:.4e} to {high:.4e})"))
        ),
        None => "error not estimated".into(),
    };
    eprintln!(
        "{} spp in {:.2} s: {:.3} M samples/s, {:.2} M rays/s, {error}, non-finite samples {}",
        film.samples_per_pixel(),
        seconds,
        samples as f64 / seconds / 1e6,
        rays as f64 / seconds / 1e6,
        film.nonfinite_count()
    );
    if error_estimate == ErrorEstimate::NotEstimated {
        eprintln!(
            "note: sampler={} with replicas=1 leaves the error unestimated: its sample variance would overstate it; use --replicas 2 or more",
            resolved.settings.sampler.name()
        );
    }
    if let Some(warning) = film.estimated_rmse().and_then(|rmse| interval_warning(rmse, interval)) {
        eprintln!("warning: {warning}");
    }
    if let Some(path) = &args.stats_json {
        write_text(path, &serde_json::to_string_pretty(&stats)?)?;
    }
    Ok(())
}

/// A warning where the interval for the true RMSE is wide (its upper end above
/// [`WIDE_INTERVAL`] times the estimate): a few pixels then carry most of the estimated error.
pub fn interval_warning(estimated_rmse: f64, interval: Option<(f64, f64)>) -> Option<String> {
    let (_, high) = interval?;
    (high > WIDE_INTERVAL * estimated_rmse).then(|| {
        format!(
            "the error estimate is dominated by a few pixels: the true RMSE may be up to {high:.3e}, {:.1} times the estimate",
            high / estimated_rmse
        )
    })
}

/// How far above the estimate the upper end of its interval may lie before [`interval_warning`].
pub const WIDE_INTERVAL: f64 = 1.5;
