//! `pathlab-viewer [SCENE] [options]`: the interactive viewer. See `--help`.

use std::path::PathBuf;
use std::process::ExitCode;

use pathlab_viewer::app::{ScreenshotRequest, ViewerApp, ViewerOptions};
use pathlab_viewer::display::DisplayMode;

const HELP: &str = "\
pathlab-viewer: watch a path-traced image converge beside its live variance statistics,
switch strategies while it runs, and compare two estimators side by side.

Usage: pathlab-viewer [SCENE] [options]

  SCENE                       scene file (.toml) or bare .obj [default: the bundled Cornell box]
  --a SETTINGS                settings of A over the scene file's, e.g. direct=mis,heuristic=balance
  --b SETTINGS                settings of B over A's, e.g. direct=light (starts A/B mode)
  --compare                   start in A/B mode (B: light sampling against MIS)
  --display MODE              radiance, std-error, rel-variance, light-weight or nan
  --exposure STOPS            exposure of the radiance display
  --size WxH                  render size instead of the scene file's
  --env R,G,B|FILE.exr|none   environment light over the scene file's [environment] (a lat-long
                              map in Mitsuba 3's convention) [default: the file's; none with
                              emitters, a white sky of radiance 1 without]
  --env-scale S               factor on the environment's radiance
  --spp N                     stop at N samples per pixel
  --threads N                 render threads [default: one per core]
  --nice N                    nice value of the render threads, 0-19 [default: 10: the UI first]
  --window WxH                window size in points [default: 1280x800, or 1024x640 with a software
                              rasterizer, which spends CPU in proportion to the window's pixels]
  --screenshot FILE.png       save a screenshot of the window and exit ...
  --screenshot-after-spp N    ... once every configuration has N samples per pixel [default: 64]
  --log-fps                   print the UI frame rate and the render pass rate every second
  --continuous                redraw every frame, not only on change (to measure the frame rate)
  --preview-hz N              refresh the image at most N times a second while rendering [default: 30,
                              or 2 with a software rasterizer, where each refresh of the window takes
                              CPU from the render]
  -h, --help                  this text";

/// The help's last paragraph: the SETTINGS keys, from the renderer's own list so that it names
/// every setting there is.
fn settings_keys_help() -> String {
    let (per_half, first_only): (Vec<&str>, Vec<&str>) =
        pathlab_render::settings::KEYS.iter().copied().partition(|key| !matches!(*key, "seed" | "spp" | "exposure"));
    let text = format!(
        "SETTINGS keys, as in `pathlab render`: {} (and for A: {}).",
        per_half.join(", "),
        first_only.join(", ")
    );
    // Wrapped at the width of the options above.
    let mut wrapped = String::new();
    let mut line_length = 0;
    for word in text.split(' ') {
        if line_length > 0 && line_length + 1 + word.len() > 98 {
            wrapped.push('\n');
            line_length = 0;
        } else if line_length > 0 {
            wrapped.push(' ');
            line_length += 1;
        }
        wrapped.push_str(word);
        line_length += word.len();
    }
    wrapped
}

struct Arguments {
    options: ViewerOptions,
    /// `--window`, if given.
    window: Option<(f32, f32)>,
}

/// The window's size unless `--window` says otherwise.
const WINDOW: (f32, f32) = (1280.0, 800.0);

/// The window's size where it is drawn by a software rasterizer, unless `--window` says
/// otherwise: the rasterizer's CPU per redraw grows with the window's pixels, and at 1280x800
/// the UI of the 2-core test machine (llvmpipe) fell below 20 frames a second while rendering.
const SOFTWARE_WINDOW: (f32, f32) = (1024.0, 640.0);

fn parse_size(text: &str, flag: &str) -> Result<(u32, u32), String> {
    let (width, height) = text.split_once(['x', 'X']).ok_or_else(|| format!("{flag} expects WxH, got `{text}`"))?;
    let parse = |value: &str| value.trim().parse::<u32>().ok().filter(|&value| value > 0);
    match (parse(width), parse(height)) {
        (Some(width), Some(height)) => Ok((width, height)),
        _ => Err(format!("{flag} expects two positive whole numbers WxH, got `{text}`")),
    }
}

fn parse_arguments(arguments: impl Iterator<Item = String>) -> Result<Option<Arguments>, String> {
    let mut options = ViewerOptions { nice: 10, ..ViewerOptions::default() };
    let mut window = None;
    let mut screenshot: Option<PathBuf> = None;
    let mut after_spp: Option<u32> = None;
    let mut arguments = arguments.peekable();
    while let Some(argument) = arguments.next() {
        let (flag, inline) = match argument.split_once('=') {
            Some((flag, value)) if flag.starts_with("--") => (flag.to_string(), Some(value.to_string())),
            _ => (argument.clone(), None),
        };
        let mut value = || inline.clone().or_else(|| arguments.next()).ok_or_else(|| format!("{flag} needs a value"));
        let count =
            |text: String| text.parse::<u32>().map_err(|_| format!("{flag} expects a whole number, got `{text}`"));
        match flag.as_str() {
            "-h" | "--help" => {
                println!("{HELP}\n\n{}", settings_keys_help());
                return Ok(None);
            }
            "--a" => options.a_spec = Some(value()?),
            "--b" => options.b_spec = Some(value()?),
            "--compare" => options.compare = true,
            "--display" => {
                let text = value()?;
                options.display = match text.as_str() {
                    "radiance" => DisplayMode::Radiance,
                    "std-error" => DisplayMode::StdError,
                    "rel-variance" => DisplayMode::RelativeVariance,
                    "light-weight" => DisplayMode::LightWeight,
                    "nan" => DisplayMode::NonFinite,
                    _ => {
                        return Err(format!(
                            "--display: `{text}` is not one of radiance, std-error, rel-variance, light-weight, nan"
                        ))
                    }
                };
            }
            "--exposure" => {
                let text = value()?;
                let exposure: f32 = text.parse().map_err(|_| format!("--exposure expects a number, got `{text}`"))?;
                options.exposure = Some(exposure);
            }
            "--size" => options.size = Some(parse_size(&value()?, "--size")?),
            "--env" => {
                let source = value()?.parse().map_err(|error: pathlab_render::Error| error.to_string())?;
                options.environment.source = Some(source);
            }
            "--env-scale" => {
                let text = value()?;
                let scale: f32 = text.parse().map_err(|_| format!("--env-scale expects a number, got `{text}`"))?;
                options.environment.scale = Some(scale);
            }
            "--window" => {
                let (width, height) = parse_size(&value()?, "--window")?;
                window = Some((width as f32, height as f32));
            }
            "--spp" => options.target_spp = count(value()?)?,
            "--threads" => options.threads = count(value()?)? as usize,
            "--nice" => options.nice = count(value()?)?.min(19) as i32,
            "--screenshot" => screenshot = Some(PathBuf::from(value()?)),
            "--screenshot-after-spp" => after_spp = Some(count(value()?)?.max(1)),
            "--log-fps" => options.log_fps = true,
            "--continuous" => options.continuous = true,
            "--preview-hz" => {
                let text = value()?;
                options.preview_hz = text
                    .parse::<f64>()
                    .ok()
                    .filter(|hz| *hz > 0.0 && hz.is_finite())
                    .ok_or_else(|| format!("--preview-hz expects a positive number, got `{text}`"))?;
            }
            _ if flag.starts_with('-') && flag.len() > 1 => return Err(format!("unknown option {flag}; see --help")),
            _ if options.scene.is_none() => options.scene = Some(PathBuf::from(argument)),
            _ => return Err(format!("unexpected argument `{argument}`: one scene at a time")),
        }
    }
    match (screenshot, after_spp) {
        (Some(path), after_spp) => {
            options.screenshot = Some(ScreenshotRequest { path, after_spp: after_spp.unwrap_or(64) })
        }
        (None, Some(_)) => return Err("--screenshot-after-spp needs --screenshot FILE.png".into()),
        (None, None) => {}
    }
    if options.scene.is_none() {
        options.scene = Some(pathlab_viewer::default_scene());
    }
    Ok(Some(Arguments { options, window }))
}

fn app_logs_frame_rate(app: &ViewerApp) -> bool {
    app.options().log_fps
}

fn main() -> ExitCode {
    let arguments = match parse_arguments(std::env::args().skip(1)) {
        Ok(Some(arguments)) => arguments,
        Ok(None) => return ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            return ExitCode::from(2);
        }
    };
    let screenshot_mode = arguments.options.screenshot.is_some();
    let app = match ViewerApp::new(arguments.options) {
        Ok(app) => app,
        Err(error) => {
            eprintln!("error: cannot start the render thread: {error:#}");
            return ExitCode::FAILURE;
        }
    };
    let outcome = app.outcome();
    let window_given = arguments.window.is_some();
    let requested_window = arguments.window;
    let native_options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        // `--window` and a screenshot run do not become the remembered size.
        persist_window: !window_given && !screenshot_mode,
        viewport: egui::ViewportBuilder::default()
            .with_title("pathlab viewer")
            .with_inner_size(<[f32; 2]>::from(arguments.window.unwrap_or(WINDOW)))
            .with_min_inner_size([800.0, 500.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    let log_fps = app_logs_frame_rate(&app);
    let result = eframe::run_native(
        "pathlab-viewer",
        native_options,
        Box::new(move |creation| {
            let mut app = app;
            let remembered = creation.storage.filter(|_| !screenshot_mode).and_then(|storage| {
                eframe::get_value::<pathlab_viewer::app::Remembered>(storage, pathlab_viewer::app::STORAGE_KEY)
            });
            if let Some(remembered) = &remembered {
                app.restore(remembered);
            }
            if screenshot_mode {
                // A screenshot shows the default layout, not the panel widths of earlier runs.
                creation.egui_ctx.memory_mut(|memory| *memory = egui::Memory::default());
            }
            // eframe opens the window at its remembered size whatever the builder asked for, so
            // the size `--window` names is asked for again.
            if let Some(window) = requested_window {
                creation.egui_ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(window.into()));
            }
            let software = creation.wgpu_render_state.as_ref().is_some_and(|render_state| {
                let info = render_state.adapter.get_info();
                if log_fps {
                    eprintln!("pathlab-viewer: drawing with {} ({:?}, {})", info.name, info.backend, info.driver_info);
                }
                info.device_type == eframe::wgpu::DeviceType::Cpu
            });
            // The smaller window of a software rasterizer is a first-run default: a size the
            // user left the window at last time stands.
            if software && !window_given && remembered.is_none() {
                creation.egui_ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(SOFTWARE_WINDOW.into()));
            }
            let preview_hz = app.adapt_to_rasterizer(&creation.egui_ctx, software);
            if log_fps {
                eprintln!("pathlab-viewer: refreshing the image at most {preview_hz} times a second while rendering");
            }
            Ok(Box::new(app))
        }),
    );
    if let Err(error) = result {
        eprintln!(
            "error: pathlab-viewer needs a display (X11 or Wayland) with a GPU or Mesa's software renderer, and could not open one ({error}); use `pathlab render` to render without a display."
        );
        return ExitCode::FAILURE;
    }
    let outcome = outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
    match (screenshot_mode, outcome) {
        (_, Some(Ok(message))) => {
            eprintln!("pathlab-viewer: {message}");
            ExitCode::SUCCESS
        }
        (_, Some(Err(message))) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
        (true, None) => {
            eprintln!("error: the window closed before the screenshot was taken");
            ExitCode::FAILURE
        }
        (false, None) => ExitCode::SUCCESS,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Option<Arguments>, String> {
        parse_arguments(text.split_whitespace().map(String::from))
    }

    #[test]
    fn screenshot_flags() {
        let arguments =
            parse("scene.toml --screenshot out.png --screenshot-after-spp 8 --b direct=light").ok().flatten();
        let options = arguments.map(|arguments| arguments.options);
        let options = options.as_ref();
        assert_eq!(
            options.and_then(|options| options.screenshot.clone()),
            Some(ScreenshotRequest { path: "out.png".into(), after_spp: 8 })
        );
        assert_eq!(options.and_then(|options| options.scene.clone()), Some(PathBuf::from("scene.toml")));
        assert!(parse("--screenshot-after-spp 8").is_err());
        assert!(parse("--size 0x4").is_err());
        assert!(parse("--bogus").is_err());
    }
}
