//! The render worker without a UI: saving images, references and the true RMSE, seeds, and
//! restarts that interrupt the pass in progress.

use std::path::{Path, PathBuf};
use std::time::Duration;

use pathlab_render::settings::RenderSettings;
use pathlab_render::strategy::DirectStrategy;
use pathlab_viewer::config::run_label;
use pathlab_viewer::display::{DisplayMode, DisplayOptions};
use pathlab_viewer::image_io::{read_exr, ImageFormat};
use pathlab_viewer::worker::{Command, Frame, SceneRequest, WorkerEvent, WorkerHandle, WorkerStatus, LANE_A};

const TIMEOUT: Duration = Duration::from_secs(120);

fn cornell_box() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/cornell-box.toml")
}

fn finished_at(spp: u32) -> impl Fn(&Frame) -> bool {
    move |frame| frame.status == WorkerStatus::TargetReached && frame.lanes.iter().all(|lane| lane.stats.spp == spp)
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
    let frame = worker.wait_for(TIMEOUT, |frame| frame.reference.is_some()).expect("a frame with the reference");
    let same = frame.lanes[0].stats.true_rmse.expect("a true RMSE");
    assert!(same < 1e-6, "the film against its own image (rounded to f32): {same}");
    worker.send(Command::SetSeed(7));
    let frame = worker.wait_for(TIMEOUT, |frame| frame.seed == 7 && finished_at(4)(frame)).expect("seed 7 at 4 spp");
    let true_rmse = frame.lanes[0].stats.true_rmse.expect("a true RMSE");
    assert!(true_rmse > 0.0, "another seed differs from the reference");
    let curve = &frame.curves[frame.lanes[0].curve];
    assert!(curve.points.iter().all(|point| point.true_rmse.is_some()), "the curve records the true RMSE");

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
    // The frame published when accumulation starts, just before the first pass.
    let started = worker
        .wait_for(TIMEOUT, |frame| frame.status == WorkerStatus::Rendering && frame.lanes[0].stats.spp == 0)
        .expect("the first pass starts");
    assert_eq!(started.cancelled_passes, 0);

    let settings = RenderSettings { direct: DirectStrategy::Light, ..info.settings };
    assert_ne!(settings, info.settings);
    worker.send(Command::Configure { lane: LANE_A, settings });
    let restarted =
        worker.wait_for(TIMEOUT, |frame| frame.lanes[0].settings == settings).expect("a frame with the new settings");
    // The first frame with the new settings comes before any pass of them, and the pass of the
    // old settings that was running did not finish: it was interrupted, and none of its samples
    // reached the film.
    let lane = &restarted.lanes[0];
    assert!(lane.stats.spp <= 1, "{} spp", lane.stats.spp);
    assert_eq!(lane.stats.samples, u64::from(lane.stats.spp) * 1024 * 768, "only whole passes of the new settings");
    assert_eq!(restarted.cancelled_passes, 1, "the pass in progress was interrupted");
    assert_eq!(restarted.curves[lane.curve].base_label, run_label(&settings));
    let old_curve = restarted.curves.iter().find(|curve| curve.base_label == run_label(&info.settings));
    assert!(old_curve.is_some_and(|curve| curve.points.is_empty()), "the interrupted run has no points");
}

#[test]
fn a_display_change_lets_the_pass_in_progress_finish() {
    let worker = WorkerHandle::spawn(2, 0).expect("the worker starts");
    worker.send(Command::OpenScene(slow_scene()));
    assert!(matches!(next_event(&worker), WorkerEvent::SceneLoaded(_)));
    worker
        .wait_for(TIMEOUT, |frame| frame.status == WorkerStatus::Rendering && frame.lanes[0].stats.spp == 0)
        .expect("the first pass starts");
    let display = DisplayOptions { mode: DisplayMode::StdError, exposure: 1.0 };
    worker.send(Command::SetDisplay(display));
    worker.send(Command::SetPaused(true));
    let frame = worker.wait_for(TIMEOUT, |frame| frame.display == display).expect("a frame with the new display");
    assert_eq!(frame.cancelled_passes, 0, "a display change interrupts nothing");
    assert_eq!(frame.lanes[0].stats.spp, 1, "the pass in progress finished");
}
