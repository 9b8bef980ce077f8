//! The viewer driven through its UI with egui_kittest, headless: the render worker is real and
//! deterministic, and each test waits on it (never on wall-clock sleeps) between UI steps.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use pathlab_render::environment_choice::{EnvironmentChoice, EnvironmentSource};
use pathlab_render::film::Film;
use pathlab_render::integrator_choice::Integrator;
use pathlab_render::render::RenderJob;
use pathlab_render::scene_file::load_scene;
use pathlab_render::settings::RenderSettings;
use pathlab_render::strategy::DirectStrategy;
use pathlab_viewer::worker::WorkerStatus;
use pathlab_viewer::{ViewerApp, ViewerOptions};

const TIMEOUT: Duration = Duration::from_secs(120);
const SIZE: (u32, u32) = (24, 24);

fn cornell_box() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/cornell-box.toml")
}

fn no_lights() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/no-lights.obj")
}

fn harness(options: ViewerOptions) -> Harness<'static, ViewerApp> {
    let app = ViewerApp::new(ViewerOptions { threads: 2, ..options }).expect("the render thread starts");
    Harness::builder().with_size(egui::vec2(1440.0, 900.0)).build_ui_state(|ui, app: &mut ViewerApp| app.show(ui), app)
}

/// Steps the UI until `done` holds for the app, waiting for the worker's next snapshot between
/// steps; panics with `what` after the timeout.
fn step_until(harness: &mut Harness<'_, ViewerApp>, what: &str, done: impl Fn(&ViewerApp) -> bool) {
    let deadline = Instant::now() + TIMEOUT;
    harness.step();
    while !done(harness.state()) {
        assert!(Instant::now() < deadline, "timed out waiting until {what}");
        let serial = harness.state().worker().latest().map_or(0, |snapshot| snapshot.serial);
        harness.state().worker().wait_for(Duration::from_millis(100), |snapshot| snapshot.serial > serial);
        harness.step();
    }
    // One more step so that what the state shows is also what the panels drew.
    harness.step();
}

fn spp_of(app: &ViewerApp, half: usize) -> Option<u32> {
    app.snapshot().and_then(|snapshot| snapshot.halves.get(half)).map(|half| half.stats.spp)
}

fn finished(app: &ViewerApp, spp: u32) -> bool {
    app.snapshot().is_some_and(|snapshot| {
        snapshot.status == WorkerStatus::TargetReached && snapshot.halves.iter().all(|half| half.stats.spp == spp)
    })
}

/// The film the viewer should hold: the same scene, size, settings and seed rendered by the
/// renderer directly.
fn reference_film(scene: &Path, settings: RenderSettings, spp: u32) -> Film {
    let loaded = load_scene(scene).expect("the scene loads");
    let camera = loaded.scene.camera(&loaded.camera, SIZE.0, SIZE.1).expect("the camera is valid");
    let job = RenderJob { scene: &loaded.scene, camera, settings, seed: 0 };
    let mut film = Film::new(SIZE.0, SIZE.1);
    job.render_pass(&mut film, spp);
    film
}

#[test]
fn choosing_a_strategy_in_the_ui_restarts_the_worker_with_it() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 4,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "4 spp of the default MIS configuration", |app| finished(app, 4));
    let before =
        harness.state().snapshot().map(|snapshot| (snapshot.restarts, snapshot.curves.len())).expect("a snapshot");
    assert_eq!(
        harness.state().snapshot().map(|snapshot| snapshot.halves[0].settings.direct),
        Some(DirectStrategy::Mis)
    );
    assert!(
        harness.query_all_by_label_contains("direct=mis").count() >= 1,
        "the statistics name the running configuration"
    );

    // Pause first: then the restart is visible as 0 spp rather than racing the next pass.
    harness.get_by_label("Pause").click();
    harness.step();
    harness.get_by_label("light").click();
    step_until(&mut harness, "the worker runs direct=light", |app| {
        app.snapshot().is_some_and(|snapshot| snapshot.halves[0].settings.direct == DirectStrategy::Light)
    });
    let snapshot = harness.state().snapshot().expect("a snapshot").clone();
    assert_eq!(snapshot.halves[0].stats.spp, 0, "accumulation starts again from zero");
    assert!(snapshot.restarts > before.0, "the worker restarted");
    assert_eq!(snapshot.curves.len(), before.1 + 1, "the new configuration gets its own curve; the old one stays");
    assert!(snapshot.halves[0].label.starts_with("direct=light"), "{}", snapshot.halves[0].label);
    assert!(harness.query_all_by_label_contains("direct=light").count() >= 1, "the panel shows the new configuration");

    harness.get_by_label("Resume").click();
    step_until(&mut harness, "4 spp of direct=light", |app| finished(app, 4));
    let snapshot = harness.state().snapshot().expect("a snapshot").clone();
    let curve = &snapshot.curves[snapshot.halves[0].curve];
    let spps: Vec<u32> = curve.points.iter().map(|point| point.spp).collect();
    // One quick pass after the restart, then passes that grow while they are quick, ending at
    // the target.
    assert_eq!(spps.first(), Some(&1), "the new run counted its samples from the first: {spps:?}");
    assert_eq!(spps.last(), Some(&4), "{spps:?}");
    assert!(spps.windows(2).all(|pair| pair[0] < pair[1]), "{spps:?}");
    let settings = RenderSettings { direct: DirectStrategy::Light, ..RenderSettings::default() };
    let film = reference_film(&cornell_box(), settings, 4);
    assert_eq!(
        snapshot.halves[0].stats.estimated_rmse,
        film.estimated_rmse(),
        "the viewer's film is a fresh direct=light film"
    );
}

#[test]
fn choosing_the_integrator_in_the_ui_restarts_the_worker_with_it() {
    let builtin = Integrator::default();
    let other = Integrator::ALL.into_iter().find(|&integrator| integrator != builtin).expect("two integrators");
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 2,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "2 spp with the default integrator", |app| finished(app, 2));
    let before =
        harness.state().snapshot().map(|snapshot| (snapshot.restarts, snapshot.curves.len())).expect("a snapshot");
    assert_eq!(harness.state().snapshot().map(|snapshot| snapshot.halves[0].settings.integrator), Some(builtin));
    // The menu shows the running integrator; opened, it offers every one.
    harness.get_by_value(builtin.name()).click();
    harness.run_steps(2);
    for integrator in Integrator::ALL {
        assert!(harness.query_all_by_label(integrator.name()).next().is_some(), "the menu offers {integrator:?}");
    }
    harness.get_by_label(other.name()).click();
    step_until(&mut harness, "the worker runs the other integrator", |app| {
        app.snapshot().is_some_and(|snapshot| snapshot.halves[0].settings.integrator == other)
    });
    let snapshot = harness.state().snapshot().expect("a snapshot").clone();
    assert!(snapshot.restarts > before.0, "the worker restarted");
    assert_eq!(snapshot.curves.len(), before.1 + 1, "the other integrator gets its own curve");
    let label = &snapshot.halves[0].label;
    assert!(label.ends_with(&format!(",integrator={}", other.name())), "{label}");
    step_until(&mut harness, "2 spp with the other integrator", |app| finished(app, 2));
    assert!(harness.query_by_value(other.name()).is_some(), "the menu shows the new integrator");
}

#[test]
fn statistics_panel_shows_the_figures_of_the_film() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 6,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "6 spp", |app| finished(app, 6));
    let film = reference_film(&cornell_box(), RenderSettings::default(), 6);
    let stats = harness.state().snapshot().map(|snapshot| snapshot.halves[0].stats).expect("a snapshot");
    assert_eq!(stats.spp, film.samples_per_pixel());
    assert_eq!(stats.estimated_rmse, film.estimated_rmse());
    // The figure by its definition, computed here from the film's pixels (not by the viewer's
    // own function): per pixel, the variance of the mean over the squared mean, averaged over the
    // channels with a positive mean; then averaged over the pixels where it is defined.
    let mut per_pixel = Vec::new();
    for pixel in film.pixels().iter().filter(|pixel| pixel.count >= 2) {
        let variance = pixel.variance_of_mean();
        let ratios: Vec<f64> =
            (0..3).filter(|&c| pixel.mean[c] > 0.0).map(|c| variance[c] / (pixel.mean[c] * pixel.mean[c])).collect();
        if !ratios.is_empty() {
            per_pixel.push(ratios.iter().sum::<f64>() / ratios.len() as f64);
        }
    }
    let expected_relative_variance = per_pixel.iter().sum::<f64>() / per_pixel.len() as f64;
    assert!(
        (stats.mean_relative_variance - expected_relative_variance).abs() <= 1e-12 * expected_relative_variance,
        "{} against {expected_relative_variance}",
        stats.mean_relative_variance
    );
    assert_eq!(stats.nonfinite, film.nonfinite_count());
    assert_eq!(stats.samples, u64::from(SIZE.0 * SIZE.1) * 6);
    assert!(stats.seconds > 0.0 && stats.samples_per_second() > 0.0);

    // Shown with four significant digits, as 1.234e-2.
    let estimated_rmse = film.estimated_rmse().expect("independent samples estimate their error");
    for (figure, text) in [
        ("estimated RMSE", format!("{estimated_rmse:.3e}")),
        ("mean relative variance", format!("{expected_relative_variance:.3e}")),
        ("efficiency", format!("{:.3e}", 1.0 / (estimated_rmse.powi(2) * stats.seconds))),
    ] {
        assert!(harness.query_all_by_label(&text).count() >= 1, "the panel shows the {figure} {text}");
    }
    assert!(harness.query_all_by_label("6").count() >= 1, "the panel shows 6 samples per pixel");
    assert!(harness.query_by_label("samples / px").is_some());
    assert!(harness.query_by_label("NaN / Inf").is_some());
    harness.check_accessibility();
}

#[test]
fn controls_that_do_not_apply_are_absent_for_a_scene_without_emitters() {
    // Without the default white sky (`--env none`), nothing lights it.
    let mut harness = harness(ViewerOptions {
        scene: Some(no_lights()),
        size: Some((16, 16)),
        target_spp: 2,
        environment: EnvironmentChoice { source: Some(EnvironmentSource::None), scale: None },
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "the scene without emitters is loaded", |app| app.scene().is_some() && finished(app, 2));
    assert_eq!(harness.state().scene().map(|scene| scene.summary.emitters), Some(0));
    for absent in ["Direct light", "light", "mis", "MIS heuristic", "Light pick"] {
        assert!(harness.query_by_label(absent).is_none(), "`{absent}` does not apply without emitters");
    }
    assert!(harness.query_by_label("Continuation").is_some(), "continuation sampling still applies");
    assert!(harness.query_by_label_contains("Light sampling does not apply").is_some());
    assert_eq!(
        harness.state().snapshot().map(|snapshot| snapshot.halves[0].settings.direct),
        Some(DirectStrategy::Brdf),
        "it runs what it shows"
    );

    // The same panel for the Cornell box offers them.
    let mut lit = harness_for_contrast();
    for present in ["Direct light", "light", "mis", "MIS heuristic", "Light pick"] {
        assert!(lit.query_by_label(present).is_some(), "`{present}` applies to the Cornell box");
    }
    lit.step();
}

fn harness_for_contrast() -> Harness<'static, ViewerApp> {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 1,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "the Cornell box is loaded", |app| app.scene().is_some());
    harness
}

#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|error| error.to_string())
    }
}

#[test]
fn a_bad_dropped_file_shows_the_loaders_error_and_keeps_the_scene() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 2,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "the Cornell box renders", |app| finished(app, 2));
    let directory = std::env::temp_dir().join(format!("pathlab-viewer-test-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a temporary directory");
    let bad = directory.join("broken.toml");
    std::fs::write(&bad, "obj = \"missing.obj\"\n[camera]\neye = [0, 1]\n").expect("the bad scene is written");

    harness.input_mut().dropped_files.push(Arc::new(Dropped(bad.clone())));
    step_until(&mut harness, "the error is shown", |app| app.error().is_some());
    let error = harness.state().error().expect("an error").to_string();
    assert!(error.contains("broken.toml"), "the message names the file: {error}");
    assert!(error.contains("previous scene stays"), "{error}");
    assert!(harness.query_by_label(&error).is_some(), "the window shows it");
    let scene = harness.state().scene().map(|scene| scene.path.clone());
    assert_eq!(scene, Some(cornell_box()), "the Cornell box stays");
    assert!(harness.state().snapshot().is_some_and(|snapshot| snapshot.halves[0].stats.spp == 2));
    let _ = std::fs::remove_dir_all(&directory);
}

#[test]
fn ab_mode_renders_both_configurations_to_equal_sample_counts() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 3,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "A renders", |app| finished(app, 3));
    harness.get_by_label("A/B").click();
    step_until(&mut harness, "A and B reach 3 spp", |app| {
        app.snapshot().is_some_and(|snapshot| snapshot.halves.len() == 2) && finished(app, 3)
    });
    let snapshot = harness.state().snapshot().expect("a snapshot").clone();
    assert_eq!(snapshot.halves[0].settings.direct, DirectStrategy::Mis);
    assert_eq!(snapshot.halves[1].settings.direct, DirectStrategy::Light, "B starts as light sampling against A's MIS");
    assert_ne!(snapshot.halves[0].curve, snapshot.halves[1].curve, "each side has its own curve");
    assert!(snapshot.halves[0].label.starts_with("A: ") && snapshot.halves[1].label.starts_with("B: "));
    let light = reference_film(&cornell_box(), snapshot.halves[1].settings, 3);
    assert_eq!(snapshot.halves[1].stats.estimated_rmse, light.estimated_rmse(), "B's film is its own");
    assert_eq!(spp_of(harness.state(), 0), spp_of(harness.state(), 1));
    assert!(harness.query_by_label("B/A").is_some(), "the statistics compare the sides");

    // Dragging across the image moves the divider to the pointer.
    assert_eq!(harness.state().state().divider, 0.5);
    let image = harness.get_by_label("rendered images A and B").rect();
    let target = egui::pos2(image.left() + 0.25 * image.width(), image.center().y);
    harness.drag_at(image.center());
    harness.step();
    harness.hover_at(target);
    harness.step();
    harness.drop_at(target);
    harness.step();
    let divider = harness.state().state().divider;
    assert!((divider - 0.25).abs() < 0.02, "the divider follows the pointer: {divider}");

    // A drag that starts away from the divider pans the image and leaves the divider alone.
    let before = harness.get_by_label("rendered images A and B").rect();
    let start = egui::pos2(before.left() + 0.75 * before.width(), before.center().y);
    let offset = egui::vec2(-30.0, 20.0);
    harness.drag_at(start);
    harness.step();
    harness.hover_at(start + offset);
    harness.step();
    harness.drop_at(start + offset);
    harness.step();
    assert_eq!(harness.state().state().divider, divider, "panning does not move the divider");
    let view = harness.state().state().view;
    assert!((view.pan - offset).length() < 1.0, "the image moved with the pointer: {:?}", view.pan);
    // The view's own rectangle: the accesskit node is cut to the image area where the image leaves it.
    let view_rect = |harness: &Harness<'_, ViewerApp>, zoom: f32| {
        let centre = harness.get_by_label("image area").rect().center() + harness.state().state().view.pan;
        egui::Rect::from_center_size(centre, egui::vec2(SIZE.0 as f32, SIZE.1 as f32) * zoom)
    };
    let panned = view_rect(&harness, view.zoom.expect("panning keeps the fitted zoom"));
    assert!((panned.size() - before.size()).length() < 0.5, "panning keeps the zoom");

    // The wheel zooms about the pointer: the image point under it stays under it.
    let pointer = panned.center() + egui::vec2(10.0, 5.0);
    let under_pointer = |rect: egui::Rect| (pointer - rect.min) / rect.size();
    harness.hover_at(pointer);
    harness.step();
    harness.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 60.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
    harness.run_steps(20);
    let zoomed = harness.state().state().view.zoom.expect("the wheel sets a zoom");
    let fitted = panned.width() / SIZE.0 as f32;
    assert!(zoomed > 1.2 * fitted, "scrolling up zooms in: {fitted} to {zoomed}");
    let rect = view_rect(&harness, zoomed);
    let (was, is) = (under_pointer(panned), under_pointer(rect));
    assert!((was - is).length() < 1e-3, "the point under the pointer stays: {was:?} then {is:?}");

    // Fit brings the whole image back.
    harness.get_by_label("Fit").click();
    harness.run_steps(2);
    assert_eq!(harness.state().state().view.zoom, None);
    let fitted_again = harness.get_by_label("rendered images A and B").rect();
    assert!((fitted_again.size() - before.size()).length() < 0.5, "{fitted_again:?} against {before:?}");
}

#[test]
fn display_mode_and_exposure_change_the_image_but_do_not_restart() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 3,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "3 spp", |app| finished(app, 3));
    let before = harness.state().snapshot().map(|snapshot| (snapshot.restarts, snapshot.serial)).expect("a snapshot");
    harness.get_by_label("std error").click();
    step_until(&mut harness, "the std error image", |app| {
        app.snapshot().is_some_and(|snapshot| snapshot.display.mode == pathlab_viewer::display::DisplayMode::StdError)
    });
    harness.key_press(egui::Key::Num1);
    harness.get_by_role_and_label(egui::accesskit::Role::Slider, "exposure (EV)").set_value_accesskit(2.0);
    step_until(&mut harness, "radiance at +2 EV", |app| {
        app.snapshot().is_some_and(|snapshot| {
            snapshot.display.mode == pathlab_viewer::display::DisplayMode::Radiance && snapshot.display.exposure == 2.0
        })
    });
    let snapshot = harness.state().snapshot().expect("a snapshot");
    assert_eq!(snapshot.restarts, before.0, "no restart");
    assert!(snapshot.serial > before.1, "new images were published");
    assert_eq!(snapshot.halves[0].stats.spp, 3, "the samples stay");
}

#[test]
fn a_refused_first_scene_ends_the_viewer_with_the_loaders_message() {
    let directory = std::env::temp_dir().join(format!("pathlab-viewer-refused-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a temporary directory");
    let path = directory.join("scene.toml");
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/CornellBox-Original.obj");
    std::fs::write(&path, format!("obj = {:?}\n[render]\nbeta = -3.0\n", obj.display().to_string()))
        .expect("the scene file is written");
    let expected = load_scene(&path).err().expect("beta = -3 is refused").to_string();
    let mut harness = harness(ViewerOptions { scene: Some(path), ..ViewerOptions::default() });
    let outcome = harness.state().outcome();
    let ended = move |_: &ViewerApp| outcome.lock().is_ok_and(|outcome| outcome.is_some());
    step_until(&mut harness, "the viewer gives up on the scene", ended);
    let outcome = harness.state().outcome().lock().map(|outcome| outcome.clone()).expect("not poisoned");
    // main() prints this message after "error: " and exits with status 1, as `pathlab render` does.
    assert_eq!(outcome, Some(Err(expected)));
    let _ = std::fs::remove_dir_all(&directory);
}

/// eframe's storage in memory, as eframe keeps it on disk between runs.
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_string(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn the_next_run_gets_the_panel_layout_and_the_last_scene_back() {
    let mut harness = harness(ViewerOptions {
        scene: Some(cornell_box()),
        size: Some(SIZE),
        target_spp: 1,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "the scene renders", |app| finished(app, 1));
    // T folds the statistics panel; P moves the plot: beside, below, into its own tab.
    harness.key_press(egui::Key::T);
    harness.key_press(egui::Key::P);
    harness.key_press(egui::Key::P);
    harness.run_steps(2);
    assert!(harness.query_by_label("Plot").is_some(), "the plot has its own tab");
    let mut storage = MemoryStorage::default();
    eframe::App::save(harness.state_mut(), &mut storage);

    let remembered: pathlab_viewer::app::Remembered =
        eframe::get_value(&storage, pathlab_viewer::app::STORAGE_KEY).expect("the layout was saved");
    let mut next = ViewerApp::new(ViewerOptions { threads: 2, size: Some(SIZE), ..ViewerOptions::default() })
        .expect("the render thread starts");
    next.restore(&remembered);
    let state = next.state();
    assert!(state.show_settings && !state.show_statistics, "the folded statistics panel stays folded");
    assert_eq!(state.plot_placement, pathlab_viewer::state::PlotPlacement::Tab);
    let mut next = Harness::builder()
        .with_size(egui::vec2(1024.0, 640.0))
        .build_ui_state(|ui, app: &mut ViewerApp| app.show(ui), next);
    step_until(&mut next, "the last scene opens again", |app| app.scene().is_some());
    let opened = next.state().scene().map(|scene| scene.path.canonicalize().ok());
    assert_eq!(opened, Some(cornell_box().canonicalize().ok()), "the last scene is opened again");
}

#[test]
fn the_sky_light_toggle_switches_the_environment_and_the_choices_that_need_it() {
    let mut harness = harness(ViewerOptions {
        scene: Some(no_lights()),
        size: Some((16, 16)),
        target_spp: 2,
        ..ViewerOptions::default()
    });
    step_until(&mut harness, "the scene is loaded under the default sky", |app| {
        app.scene().is_some() && finished(app, 2)
    });
    assert_eq!(harness.state().scene().map(|scene| scene.summary.has_environment), Some(true));
    assert!(harness.query_by_label("MIS heuristic").is_some(), "the sky can be light-sampled");
    assert!(harness.query_by_label_contains("uniform sky of radiance (1, 1, 1)").is_some());

    harness.get_by_label("Sky light").click();
    step_until(&mut harness, "the sky is off", |app| {
        app.scene().is_some_and(|scene| !scene.summary.has_environment) && finished(app, 2)
    });
    assert!(harness.query_by_label("MIS heuristic").is_none(), "nothing to light-sample without the sky");
    assert!(harness.query_by_label("now: none").is_some());
}
