//! The render worker without a UI: saving images, references and the true RMSE, seeds.

use std::path::{Path, PathBuf};
use std::time::Duration;

use pathlab_viewer::image_io::{read_exr, ImageFormat};
use pathlab_viewer::worker::{Command, Frame, SceneRequest, WorkerEvent, WorkerHandle, WorkerStatus};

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
