//! The render worker without a UI: saving images, references and the true RMSE, seeds, and
//! restarts that interrupt the pass in progress.

use std::path::{Path, PathBuf};
use std::time::Duration;

use pathlab_render::settings::{RenderSettings, SettingsPatch};
use pathlab_render::strategy::DirectStrategy;
use pathlab_viewer::display::{DisplayMode, DisplayOptions};
use pathlab_viewer::image_io::{read_exr, ImageFormat};
use pathlab_viewer::worker::{Command, SceneRequest, Snapshot, WorkerEvent, WorkerHandle, WorkerStatus, HALF_A};

const TIMEOUT: Duration = Duration::from_secs(120);

fn cornell_box() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/cornell-box.toml")
}

fn finished_at(spp: u32) -> impl Fn(&Snapshot) -> bool {
    move |snapshot| {
        snapshot.status == WorkerStatus::TargetReached && snapshot.halves.iter().all(|half| half.stats.spp == spp)
    }
}

fn next_event(worker: &WorkerHandle) -> WorkerEvent {
    let deadline = std::time::Instant::now() + TIMEOUT;
    loop {
        if let Some(event) = worker.events().into_iter().next() {
            return event;
        }
        assert!(std::time::Instant::now() < deadline, "no event from the worker");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn saves_images_and_measures_the_true_rmse_against_a_reference() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::SetTargetSpp(4));
    worker.send(Command::OpenScene(SceneRequest {
        path: cornell_box(),
        size: Some((20, 16)),
        ..SceneRequest::default()
    }));
    assert!(matches!(next_event(&worker), WorkerEvent::SceneLoaded(_)));
    worker.wait_for(TIMEOUT, finished_at(4)).expect("4 spp");

    let directory = std::env::temp_dir().join(format!("pathlab-viewer-worker-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a temporary directory");
    let stem = directory.join("cornell");
    for format in [ImageFormat::Exr, ImageFormat::Png] {
        worker.send(Command::Save { stem: stem.clone(), format, exposure: 0.0 });
        match next_event(&worker) {
            WorkerEvent::Saved(paths) => assert_eq!(paths, [stem.with_extension(format.extension())]),
            other => panic!("expected Saved, got {other:?}"),
        }
    }
    let saved = read_exr(&stem.with_extension("exr")).expect("the EXR reads back");
    assert_eq!((saved.width, saved.height), (20, 16));

    // The saved image as the reference: the true RMSE of the same film is zero (up to rounding to f32), and it grows
    // once a different seed renders a different image.
    worker.send(Command::LoadReference(stem.with_extension("exr")));
    assert!(matches!(next_event(&worker), WorkerEvent::ReferenceSet(_)));
    let snapshot =
        worker.wait_for(TIMEOUT, |snapshot| snapshot.reference.is_some()).expect("a snapshot with the reference");
    let same = snapshot.halves[0].stats.true_rmse.expect("a true RMSE");
    assert!(same < 1e-6, "the film against its own image (rounded to f32): {same}");
    worker.send(Command::SetSeed(7));
    let snapshot =
        worker.wait_for(TIMEOUT, |snapshot| snapshot.seed == 7 && finished_at(4)(snapshot)).expect("seed 7 at 4 spp");
    let true_rmse = snapshot.halves[0].stats.true_rmse.expect("a true RMSE");
    assert!(true_rmse > 0.0, "another seed differs from the reference");
    let curve = &snapshot.curves[snapshot.halves[0].curve];
    assert!(curve.points.iter().all(|point| point.true_rmse.is_some()), "the curve records the true RMSE");
    // The plot's band: the interval of the true RMSE from four samples per pixel on.
    for point in &curve.points {
        assert_eq!(point.estimated_rmse_interval.is_some(), point.spp >= 4, "at {} spp", point.spp);
        if let Some((low, high)) = point.estimated_rmse_interval {
            let estimated = point.estimated_rmse.expect("independent samples estimate their error");
            assert!(low <= estimated && estimated <= high, "{low} {high}");
        }
    }

    // A reference of another size is refused with a reason.
    worker.send(Command::OpenScene(SceneRequest {
        path: cornell_box(),
        size: Some((8, 8)),
        ..SceneRequest::default()
    }));
    assert!(matches!(next_event(&worker), WorkerEvent::SceneLoaded(_)));
    worker.send(Command::LoadReference(stem.with_extension("exr")));
    match next_event(&worker) {
        WorkerEvent::Failed(message) => assert!(message.contains("20x16") && message.contains("8x8"), "{message}"),
        other => panic!("expected Failed, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(&directory);
}

#[test]
fn a_missing_scene_fails_with_the_loaders_message() {
    let worker = WorkerHandle::spawn(1, 0).expect("the worker starts");
    worker.send(Command::OpenScene(SceneRequest { path: "no/such/scene.toml".into(), ..SceneRequest::default() }));
    match next_event(&worker) {
        WorkerEvent::SceneFailed(message) => assert!(message.contains("no/such/scene.toml"), "{message}"),
        other => panic!("expected SceneFailed, got {other:?}"),
    }
}

/// A pass at this size takes hundreds of milliseconds even on a fast machine (786 432 camera
/// paths of up to 64 segments with no roulette), so a command sent as soon as a pass begins
/// arrives while it runs.
fn slow_scene() -> SceneRequest {
    SceneRequest {
        path: cornell_box(),
        size: Some((1024, 768)),
        a_spec: Some("max-depth=64,rr=off".into()),
        ..SceneRequest::default()
    }
}

#[test]
fn a_settings_change_interrupts_the_pass_in_progress() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::OpenScene(slow_scene()));
    let info = match next_event(&worker) {
        WorkerEvent::SceneLoaded(info) => info,
        other => panic!("expected SceneLoaded, got {other:?}"),
    };
    // The snapshot published when accumulation starts, just before the first pass.
    let started = worker
        .wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Rendering && snapshot.halves[0].stats.spp == 0)
        .expect("the first pass starts");
    assert_eq!(started.cancelled_passes, 0);

    let settings = RenderSettings { direct: DirectStrategy::Light, ..info.settings };
    assert_ne!(settings, info.settings);
    worker.send(Command::Configure { half: HALF_A, settings });
    let restarted = worker
        .wait_for(TIMEOUT, |snapshot| snapshot.halves[0].settings == settings)
        .expect("a snapshot with the new settings");
    // The first snapshot with the new settings comes before any pass of them, and the pass of the
    // old settings that was running did not finish: it was interrupted, and none of its samples
    // reached the film.
    let half = &restarted.halves[0];
    assert!(half.stats.spp <= 1, "{} spp", half.stats.spp);
    assert_eq!(half.stats.samples, u64::from(half.stats.spp) * 1024 * 768, "only whole passes of the new settings");
    assert_eq!(restarted.cancelled_passes, 1, "the pass in progress was interrupted");
    assert_eq!(restarted.curves[half.curve].base_label, settings.label());
    let old_curve = restarted.curves.iter().find(|curve| curve.base_label == info.settings.label());
    assert!(old_curve.is_some_and(|curve| curve.points.is_empty()), "the interrupted run has no points");
}

#[test]
fn a_display_change_lets_the_pass_in_progress_finish() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::OpenScene(slow_scene()));
    assert!(matches!(next_event(&worker), WorkerEvent::SceneLoaded(_)));
    worker
        .wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Rendering && snapshot.halves[0].stats.spp == 0)
        .expect("the first pass starts");
    let display = DisplayOptions { mode: DisplayMode::StdError, exposure: 1.0 };
    worker.send(Command::SetDisplay(display));
    worker.send(Command::SetPaused(true));
    let snapshot =
        worker.wait_for(TIMEOUT, |snapshot| snapshot.display == display).expect("a snapshot with the new display");
    assert_eq!(snapshot.cancelled_passes, 0, "a display change interrupts nothing");
    assert_eq!(snapshot.halves[0].stats.spp, 1, "the pass in progress finished");
}

#[test]
fn settings_equal_to_the_current_ones_interrupt_nothing() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::OpenScene(slow_scene()));
    let WorkerEvent::SceneLoaded(info) = next_event(&worker) else { panic!("the scene loads") };
    worker
        .wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Rendering && snapshot.halves[0].stats.spp == 0)
        .expect("the first pass starts");
    // The worker decides from its own state: the same settings and the same seed restart nothing.
    worker.send(Command::Configure { half: HALF_A, settings: info.settings });
    worker.send(Command::SetSeed(info.seed));
    worker.send(Command::SetPaused(true));
    let snapshot = worker.wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Paused).expect("paused");
    assert_eq!(snapshot.cancelled_passes, 0);
    assert_eq!(snapshot.halves[0].stats.spp, 1, "the pass in progress finished");
    assert_eq!(snapshot.restarts, 1, "only the scene's start");
}

#[test]
fn a_scene_that_fails_to_load_during_a_pass_costs_no_samples() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::OpenScene(slow_scene()));
    assert!(matches!(next_event(&worker), WorkerEvent::SceneLoaded(_)));
    let before = worker
        .wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Rendering && snapshot.halves[0].stats.spp == 1)
        .expect("the first pass ends");
    // Sent while a later pass runs: opening a scene would restart the half, so the pass stops;
    // the scene then fails to load, and the film is as it was before that pass. A command can
    // also arrive between two passes (then nothing is interrupted): send again until one lands
    // inside a pass.
    let mut cancelled = 0;
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(20));
        worker.send(Command::OpenScene(SceneRequest { path: "no/such/scene.toml".into(), ..SceneRequest::default() }));
        assert!(matches!(next_event(&worker), WorkerEvent::SceneFailed(_)));
        cancelled = worker.latest().map_or(0, |snapshot| snapshot.cancelled_passes);
        if cancelled > 0 {
            break;
        }
    }
    assert!(cancelled > 0, "no command arrived during a pass in five tries");
    worker.send(Command::SetPaused(true));
    let after = worker.wait_for(TIMEOUT, |snapshot| snapshot.status == WorkerStatus::Paused).expect("paused");
    let (half, half_before) = (&after.halves[0], &before.halves[0]);
    assert_eq!(half.curve, half_before.curve, "the same run goes on");
    assert!(half.stats.spp >= 1, "the first pass's samples stay");
    assert_eq!(half.stats.samples, u64::from(half.stats.spp) * 1024 * 768, "whole passes only");
    let curve = &after.curves[half.curve];
    assert_eq!(curve.points.last().map(|point| point.spp), Some(half.stats.spp), "the curve goes on too");
}

/// A scene file with `render` as its `[render]` table, beside the bundled Cornell box's OBJ.
fn cornell_with(name: &str, render: &str) -> PathBuf {
    let directory = std::env::temp_dir().join(format!("pathlab-viewer-settings-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a temporary directory");
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/CornellBox-Original.obj");
    let path = directory.join("scene.toml");
    let text = format!("obj = {:?}\n[image]\nwidth = 8\nheight = 6\n[render]\n{render}\n", obj.display().to_string());
    std::fs::write(&path, text).expect("the scene file is written");
    path
}

#[test]
fn the_worker_resolves_a_scene_file_as_the_renderer_and_the_command_line_do() {
    let path = cornell_with(
        "agree",
        "max_depth = 5\nheuristic = \"cutoff\"\ncutoff_alpha = 0.25\nrr_prob = 0.5\nseed = 3\nintegrator = \"fast\"",
    );
    let loaded = pathlab_render::scene_file::load_scene(&path).expect("the scene loads");
    let (expected, _) = loaded.settings(&SettingsPatch::default()).expect("valid");
    let worker = WorkerHandle::spawn(1, 0).expect("the worker starts");
    worker.send(Command::SetPaused(true));
    worker.send(Command::OpenScene(SceneRequest { path: path.clone(), ..SceneRequest::default() }));
    let WorkerEvent::SceneLoaded(info) = next_event(&worker) else { panic!("the scene loads") };
    assert_eq!(info.settings, expected.settings);
    assert_eq!(info.settings.integrator, pathlab_render::integrator_choice::Integrator::Fast, "the file's integrator");
    assert_eq!(info.seed, 3);
    assert_eq!(info.settings_b, expected.settings.counterpart(loaded.scene.summary()));

    // --a over the file, --b over A.
    worker.send(Command::OpenScene(SceneRequest {
        path: path.clone(),
        a_spec: Some("beta=3,heuristic=power".into()),
        b_spec: Some("direct=light".into()),
        compare: Some(true),
        ..SceneRequest::default()
    }));
    let WorkerEvent::SceneLoaded(info) = next_event(&worker) else { panic!("the scene loads") };
    let over: SettingsPatch = "beta=3,heuristic=power".parse().expect("valid");
    assert_eq!(info.settings, loaded.settings(&over).expect("valid").0.settings);
    assert_eq!(info.settings_b, RenderSettings { direct: DirectStrategy::Light, ..info.settings });
    assert!(info.compare);
    let _ = std::fs::remove_dir_all(path.parent().expect("a folder"));
}

#[test]
fn an_invalid_scene_file_value_is_the_renderers_error() {
    let path = cornell_with("invalid", "beta = -3.0");
    let expected = pathlab_render::scene_file::load_scene(&path).err().expect("refused").to_string();
    assert!(expected.contains("scene.toml:6: [render] beta must be"), "{expected}");
    let worker = WorkerHandle::spawn(1, 0).expect("the worker starts");
    worker.send(Command::OpenScene(SceneRequest { path: path.clone(), ..SceneRequest::default() }));
    match next_event(&worker) {
        WorkerEvent::SceneFailed(message) => assert_eq!(message, expected),
        other => panic!("expected SceneFailed, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(path.parent().expect("a folder"));
}

#[test]
fn the_environment_switches_off_and_on_and_the_scene_info_follows() {
    use pathlab_render::environment_choice::{EnvironmentChoice, EnvironmentSource};
    let no_lights = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/no-lights.obj");
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::SetTargetSpp(2));
    worker.send(Command::OpenScene(SceneRequest { path: no_lights, size: Some((8, 8)), ..SceneRequest::default() }));
    let WorkerEvent::SceneLoaded(info) = next_event(&worker) else { panic!("the scene loads") };
    assert!(info.summary.has_environment && info.has_own_environment, "the default sky lights it");
    assert!(info.notes.iter().any(|note| note.contains("uniform white sky")), "{:?}", info.notes);

    worker.send(Command::SetEnvironment(EnvironmentChoice { source: Some(EnvironmentSource::None), scale: None }));
    let WorkerEvent::EnvironmentChanged(off) = next_event(&worker) else { panic!("the environment changes") };
    assert!(!off.summary.has_environment && !off.summary.light_sampling_applies && off.environment.is_none());
    assert_eq!(off.generation, info.generation, "the same scene");

    worker.send(Command::SetEnvironment(EnvironmentChoice { source: None, scale: Some(2.5) }));
    let WorkerEvent::EnvironmentChanged(on) = next_event(&worker) else { panic!("the environment changes") };
    assert!(on.summary.has_environment && on.environment_scale == 2.5, "{:?}", on.environment);
    worker.wait_for(TIMEOUT, finished_at(2)).expect("2 spp under the scaled sky");

    worker.send(Command::SetEnvironment(EnvironmentChoice {
        source: Some(EnvironmentSource::Map("no/such/sky.exr".into())),
        scale: None,
    }));
    match next_event(&worker) {
        WorkerEvent::Failed(message) => assert!(message.contains("no/such/sky.exr"), "{message}"),
        _ => panic!("a missing map is refused"),
    }
}
