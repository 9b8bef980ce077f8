//! The render thread: owns the scene and one film per configuration (two in A/B mode), renders
//! 1-spp passes on its own rayon pool through the same [`RenderJob`] as `pathlab render`, and
//! publishes only the latest [`Frame`] into a one-value slot (latest wins, no queue). The UI
//! sends [`Command`]s and never renders.
//!
//! In A/B mode the film with fewer samples is rendered next, so the two halves always show equal
//! sample counts (after a restart of one side, that side catches up first).
//!
//! A command that restarts a configuration also interrupts its pass in progress: the handle sets
//! that lane's cancel flag as it sends the command, the pass stops at its next row
//! ([`RenderJob::render_pass_cancellable`]), and the worker handles the command at once instead
//! of after the pass. Commands that restart nothing (display, exposure, pause, probe) never cancel.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use egui::ColorImage;
use pathlab_render::camera::Camera;
use pathlab_render::film::{Film, PixelStats};
use pathlab_render::render::RenderJob;
use pathlab_render::scene::SceneSummary;
use pathlab_render::scene_file::{load_scene, LoadedScene};
use pathlab_render::settings::RenderSettings;

use crate::config::{apply_label, counterpart, fit_to_scene, run_label, settings_from_defaults};
use crate::display::{display_images, ColorScale, DisplayOptions};
use crate::image_io::{read_exr, write_image, ImageFormat, Reference};
use crate::stats::LaneStats;

/// How often at most a frame is published while rendering, unless set otherwise.
pub const PUBLISH_INTERVAL: Duration = Duration::from_millis(33);

/// Index of configuration A; B is 1.
pub const LANE_A: usize = 0;
/// Index of configuration B.
pub const LANE_B: usize = 1;

/// What the UI asks the worker to do.
pub enum Command {
    /// Load a scene file or bare OBJ; on failure the current scene stays.
    OpenScene(SceneRequest),
    /// New settings for one configuration; restarts it when they differ.
    Configure {
        /// [`LANE_A`] or [`LANE_B`].
        lane: usize,
        /// The estimator.
        settings: RenderSettings,
    },
    /// Start A/B mode with these settings for B (both restart), or leave it with `None`.
    SetCompare(Option<RenderSettings>),
    /// New seed; restarts every configuration.
    SetSeed(u64),
    /// How images are shown; restarts nothing.
    SetDisplay(DisplayOptions),
    /// Stop rendering at this many samples per pixel (0: never).
    SetTargetSpp(u32),
    /// Stop or continue rendering.
    SetPaused(bool),
    /// Forget every sample and start again with the same settings.
    Reset,
    /// Report the statistics of this pixel in every frame.
    Probe(Option<(u32, u32)>),
    /// Load a reference EXR for the true RMSE.
    LoadReference(PathBuf),
    /// Use the current mean image of a configuration as the reference.
    ReferenceFromLane(usize),
    /// Forget the reference.
    ClearReference,
    /// Forget the curves of configurations no longer running.
    ClearCurves,
    /// Save the mean image of every configuration as `<stem>.<ext>` (`<stem>-a`, `<stem>-b` in A/B mode).
    Save {
        /// Path without extension.
        stem: PathBuf,
        /// Format.
        format: ImageFormat,
        /// Exposure for PNG.
        exposure: f32,
    },
    /// Wake this context whenever a frame is published.
    SetRepaint(egui::Context),
    /// Publish at most this often while rendering (each frame costs the UI a redraw, which
    /// with a software rasterizer takes CPU from the render).
    SetPublishInterval(Duration),
}

/// A scene to open and how to set up its configurations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneRequest {
    /// The file.
    pub path: PathBuf,
    /// Render at this size instead of the scene file's.
    pub size: Option<(u32, u32)>,
    /// `key=value` settings applied over the scene file's defaults for A.
    pub a_spec: Option<String>,
    /// `key=value` settings applied over A's for B (else B is [`counterpart`] of A).
    pub b_spec: Option<String>,
    /// A/B mode on or off; `None` keeps the current mode.
    pub compare: Option<bool>,
}

/// What the scene is and how the worker set it up, sent once per successful load.
#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// Increments with every scene loaded.
    pub generation: u64,
    /// The file.
    pub path: PathBuf,
    /// What the scene contains and which controls apply.
    pub summary: SceneSummary,
    /// Loader warnings.
    pub warnings: Vec<String>,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The settings A starts with.
    pub settings: RenderSettings,
    /// The settings B starts with if A/B mode is on.
    pub settings_b: Option<RenderSettings>,
    /// The seed.
    pub seed: u64,
    /// The scene file's exposure.
    pub exposure: Option<f32>,
    /// The scene file's sample count.
    pub spp: Option<u32>,
}

/// Things that happened once and must not be lost (unlike frames, these queue).
#[derive(Clone, Debug)]
pub enum WorkerEvent {
    /// A scene was loaded and is rendering.
    SceneLoaded(Arc<SceneInfo>),
    /// A scene failed to load: the loader's message. The previous scene stays.
    SceneFailed(String),
    /// Images written.
    Saved(Vec<PathBuf>),
    /// A reference was set.
    ReferenceSet(String),
    /// Something else failed: saving, a reference.
    Failed(String),
}

/// One point of an error-against-time curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Samples per pixel.
    pub spp: u32,
    /// Render seconds.
    pub seconds: f64,
    /// The film's estimated RMSE.
    pub estimated_rmse: f64,
    /// RMSE against the reference, if one was loaded at the time.
    pub true_rmse: Option<f64>,
}

/// The error-against-time record of one configuration run.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// [`run_label`] of the settings.
    pub base_label: String,
    /// The base label with a repeat count when it recurs, and the side in A/B mode.
    pub label: String,
    /// The lane that ran it.
    pub lane: usize,
    /// Stable index for its colour.
    pub index: usize,
    /// Points, log-spaced in time, ending at the latest pass.
    pub points: Vec<CurvePoint>,
    /// Whether the last point is the provisional latest one (replaced by the next pass).
    last_is_provisional: bool,
}

impl Curve {
    fn record(&mut self, point: CurvePoint) {
        if self.last_is_provisional {
            self.points.pop();
        }
        let keep = match self.points.last() {
            None => true,
            Some(last) => point.spp <= 16 || point.seconds.log10() >= last.seconds.log10() + 0.01,
        };
        self.points.push(point);
        self.last_is_provisional = !keep;
    }
}

/// One configuration in a frame.
#[derive(Clone, Debug)]
pub struct LaneFrame {
    /// The settings rendering.
    pub settings: RenderSettings,
    /// Their label in the plot.
    pub label: String,
    /// Index of this run's curve in [`Frame::curves`].
    pub curve: usize,
    /// The statistics.
    pub stats: LaneStats,
    /// Wall-clock seconds from the start of this run to the end of its latest pass: render
    /// time plus everything else the worker did meanwhile (publishing, the other lane of A/B),
    /// and time other processes (the UI among them) took the CPU. Samples over this is the
    /// viewer's accumulation rate as a user sees it.
    pub wall_seconds: f64,
    /// The display image (the same allocation as the previous frame's when the film and the
    /// display options did not change, so the UI uploads nothing).
    pub image: Arc<ColorImage>,
    /// The probed pixel's statistics.
    pub probe: Option<PixelStats>,
}

/// What the worker is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorkerStatus {
    /// No scene is loaded.
    NoScene,
    /// Accumulating.
    Rendering,
    /// Paused by the user.
    Paused,
    /// Stopped at the target sample count.
    TargetReached,
}

/// The latest state of the render, published after passes.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Increments with every frame published.
    pub serial: u64,
    /// The scene this frame shows.
    pub scene_generation: u64,
    /// Increments with every restart of any configuration.
    pub restarts: u64,
    /// One or two configurations.
    pub lanes: Vec<LaneFrame>,
    /// How the images were made.
    pub display: DisplayOptions,
    /// The shared colour scale of a false-colour mode.
    pub scale: Option<ColorScale>,
    /// Every curve of this session's runs on this scene.
    /// (Each curve is shared with the worker until its next point: publishing copies no points.)
    pub curves: Vec<Arc<Curve>>,
    /// What the worker is doing.
    pub status: WorkerStatus,
    /// Rendering stops at this many samples per pixel (0: never).
    pub target_spp: u32,
    /// The seed.
    pub seed: u64,
    /// The probed pixel.
    pub probe: Option<(u32, u32)>,
    /// Name of the reference, if one is loaded.
    pub reference: Option<String>,
    /// Passes rendered per second of wall time over the last second.
    pub passes_per_second: f64,
    /// Passes interrupted by a restarting command since the worker started.
    pub cancelled_passes: u64,
}

/// The one-value slot frames are published into.
#[derive(Default)]
pub struct FrameSlot {
    latest: Mutex<Option<Arc<Frame>>>,
    changed: Condvar,
}

impl FrameSlot {
    fn publish(&self, frame: Frame) {
        let mut latest = self.latest.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        *latest = Some(Arc::new(frame));
        self.changed.notify_all();
    }

    /// The latest frame, if any was published.
    #[must_use]
    pub fn latest(&self) -> Option<Arc<Frame>> {
        self.latest.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone()
    }

    /// Blocks until the latest frame satisfies `accept` or `timeout` passes; returns that frame.
    pub fn wait_for(&self, timeout: Duration, accept: impl Fn(&Frame) -> bool) -> Option<Arc<Frame>> {
        let deadline = Instant::now() + timeout;
        let mut latest = self.latest.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        loop {
            if let Some(frame) = latest.as_ref().filter(|frame| accept(frame)) {
                return Some(Arc::clone(frame));
            }
            let now = Instant::now();
            if now >= deadline {
                return None;
            }
            latest =
                self.changed.wait_timeout(latest, deadline - now).unwrap_or_else(std::sync::PoisonError::into_inner).0;
        }
    }
}

/// One flag per lane: set by the handle when it sends a command that restarts that lane,
/// cleared by the worker before it reads its commands.
type CancelFlags = Arc<[AtomicBool; 2]>;

/// The lanes a command restarts (and whose pass in progress it may therefore interrupt).
fn lanes_restarted_by(command: &Command) -> &'static [usize] {
    match command {
        Command::OpenScene(_) | Command::SetSeed(_) | Command::Reset | Command::SetCompare(Some(_)) => {
            &[LANE_A, LANE_B]
        }
        Command::Configure { lane: LANE_A, .. } => &[LANE_A],
        Command::Configure { lane: LANE_B, .. } | Command::SetCompare(None) => &[LANE_B],
        _ => &[],
    }
}

/// The UI's end of the worker: send commands, read the latest frame and the events.
pub struct WorkerHandle {
    commands: Sender<Command>,
    events: Receiver<WorkerEvent>,
    slot: Arc<FrameSlot>,
    cancel: CancelFlags,
    thread: Option<JoinHandle<()>>,
}

impl WorkerHandle {
    /// Starts the render thread with a pool of `threads` threads (0: one per core), each at
    /// `nice` (Linux: 0 to 19, higher is kinder to the UI; elsewhere ignored).
    pub fn spawn(threads: usize, nice: i32) -> anyhow::Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|index| format!("pathlab-render-{index}"))
            .start_handler(move |_| lower_priority(nice))
            .build()?;
        let (commands, command_receiver) = mpsc::channel();
        let (event_sender, events) = mpsc::channel();
        let slot = Arc::new(FrameSlot::default());
        let cancel: CancelFlags = Arc::new([AtomicBool::new(false), AtomicBool::new(false)]);
        let worker = Worker::new(pool, Arc::clone(&slot), event_sender, Arc::clone(&cancel));
        let thread =
            std::thread::Builder::new().name("pathlab-worker".into()).spawn(move || worker.run(&command_receiver))?;
        Ok(Self { commands, events, slot, cancel, thread: Some(thread) })
    }

    /// Sends a command (ignored if the worker has stopped). A command that restarts a
    /// configuration interrupts that configuration's pass in progress, so it takes effect
    /// within a row's time rather than a pass's.
    pub fn send(&self, command: Command) {
        let lanes = lanes_restarted_by(&command);
        // Send first, then flag: the worker clears the flags before it reads the channel, so a
        // flag it sees always belongs to a command it will read before its next pass.
        let _ = self.commands.send(command);
        for &lane in lanes {
            self.cancel[lane].store(true, Ordering::Relaxed);
        }
    }

    /// The latest frame.
    #[must_use]
    pub fn latest(&self) -> Option<Arc<Frame>> {
        self.slot.latest()
    }

    /// Blocks until the latest frame satisfies `accept` (for tests and the screenshot mode).
    pub fn wait_for(&self, timeout: Duration, accept: impl Fn(&Frame) -> bool) -> Option<Arc<Frame>> {
        self.slot.wait_for(timeout, accept)
    }

    /// Events that arrived since the last call.
    pub fn events(&self) -> Vec<WorkerEvent> {
        self.events.try_iter().collect()
    }
}

impl Drop for WorkerHandle {
    fn drop(&mut self) {
        // Closing the channel ends the loop; the flags end the current pass at its next row.
        let (closed, _) = mpsc::channel();
        drop(std::mem::replace(&mut self.commands, closed));
        for flag in self.cancel.iter() {
            flag.store(true, Ordering::Relaxed);
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

struct LoadedBundle {
    loaded: LoadedScene,
    camera: Camera,
    generation: u64,
}

struct Lane {
    settings: RenderSettings,
    film: Film,
    seconds: f64,
    samples: u64,
    rays: u64,
    curve: usize,
    /// A pass of this lane was interrupted (its film is empty) and no restart has followed yet.
    interrupted: bool,
    /// When this run started, and when its latest pass ended.
    started: Instant,
    last_pass_end: Instant,
}

impl Lane {
    fn new(settings: RenderSettings, width: u32, height: u32) -> Self {
        let now = Instant::now();
        Self {
            settings,
            film: Film::new(width, height),
            seconds: 0.0,
            samples: 0,
            rays: 0,
            curve: 0,
            interrupted: false,
            started: now,
            last_pass_end: now,
        }
    }
}

struct Worker {
    pool: rayon::ThreadPool,
    slot: Arc<FrameSlot>,
    events: Sender<WorkerEvent>,
    repaint: Option<egui::Context>,
    scene: Option<LoadedBundle>,
    generations: u64,
    lanes: Vec<Lane>,
    seed: u64,
    display: DisplayOptions,
    target_spp: u32,
    paused: bool,
    probe: Option<(u32, u32)>,
    reference: Option<Reference>,
    curves: Vec<Arc<Curve>>,
    restarts: u64,
    serial: u64,
    dirty: bool,
    publish_now: bool,
    last_publish: Instant,
    publish_interval: Duration,
    pass_times: std::collections::VecDeque<Instant>,
    cancel: CancelFlags,
    cancelled_passes: u64,
    /// The display images and scale of the last frame, while still valid (no pass, restart or
    /// display change since): a frame that only changes the probe or the status reuses them.
    images: Option<(Vec<Arc<ColorImage>>, Option<ColorScale>)>,
}

impl Worker {
    fn new(pool: rayon::ThreadPool, slot: Arc<FrameSlot>, events: Sender<WorkerEvent>, cancel: CancelFlags) -> Self {
        Self {
            pool,
            slot,
            events,
            repaint: None,
            scene: None,
            generations: 0,
            lanes: Vec::new(),
            seed: 0,
            display: DisplayOptions::default(),
            target_spp: 0,
            paused: false,
            probe: None,
            reference: None,
            curves: Vec::new(),
            restarts: 0,
            serial: 0,
            dirty: true,
            publish_now: true,
            last_publish: Instant::now(),
            publish_interval: PUBLISH_INTERVAL,
            pass_times: std::collections::VecDeque::new(),
            cancel,
            cancelled_passes: 0,
            images: None,
        }
    }

    fn run(mut self, commands: &Receiver<Command>) {
        loop {
            if self.should_render() {
                // Clear before reading: a flag set from here on belongs to a command read now
                // (then at worst it interrupts a pass of a lane that just restarted) or to one
                // sent later, whose pass in progress it is meant to interrupt.
                for flag in self.cancel.iter() {
                    flag.store(false, Ordering::Relaxed);
                }
                loop {
                    match commands.try_recv() {
                        Ok(command) => self.handle(command),
                        Err(TryRecvError::Empty) => break,
                        Err(TryRecvError::Disconnected) => return,
                    }
                }
                self.restart_interrupted();
            } else {
                if self.dirty {
                    self.publish();
                }
                match commands.recv() {
                    Ok(command) => self.handle(command),
                    Err(_) => return,
                }
                self.restart_interrupted();
                continue;
            }
            if self.publish_now {
                self.publish();
            }
            if !self.should_render() {
                continue;
            }
            if !self.render_pass() {
                // Interrupted: read the command that did it before showing anything.
                continue;
            }
            if self.last_publish.elapsed() >= self.publish_interval || !self.should_render() {
                self.publish();
            }
        }
    }

    fn status(&self) -> WorkerStatus {
        if self.scene.is_none() {
            WorkerStatus::NoScene
        } else if self.paused {
            WorkerStatus::Paused
        } else if self.target_spp > 0 && self.lanes.iter().all(|lane| lane.film.samples_per_pixel() >= self.target_spp)
        {
            WorkerStatus::TargetReached
        } else {
            WorkerStatus::Rendering
        }
    }

    fn should_render(&self) -> bool {
        self.status() == WorkerStatus::Rendering && !self.lanes.is_empty()
    }

    /// Something the next frame shows changed: publish before the next pass.
    fn changed(&mut self) {
        self.dirty = true;
        self.publish_now = true;
    }

    /// A film or the display options changed: the images must be made again, too.
    fn images_changed(&mut self) {
        self.images = None;
        self.changed();
    }

    fn handle(&mut self, command: Command) {
        match command {
            Command::OpenScene(request) => self.open_scene(&request),
            Command::Configure { lane, settings } => {
                if self.lanes.get(lane).is_some_and(|current| current.settings != settings) {
                    self.lanes[lane].settings = settings;
                    self.restart(lane, true);
                }
            }
            Command::SetCompare(settings_b) => match (settings_b, self.lanes.len()) {
                (Some(settings_b), 1 | 2) => {
                    self.lanes.truncate(1);
                    let (width, height) = (self.lanes[LANE_A].film.width(), self.lanes[LANE_A].film.height());
                    self.lanes.push(Lane::new(settings_b, width, height));
                    self.restart(LANE_A, true);
                    self.restart(LANE_B, true);
                }
                (None, 2) => {
                    self.lanes.truncate(1);
                    self.relabel_curves();
                    self.images_changed();
                }
                _ => {}
            },
            Command::SetSeed(seed) => {
                if seed != self.seed {
                    self.seed = seed;
                    self.restart_all(true);
                }
            }
            Command::SetDisplay(display) => {
                if display != self.display {
                    self.display = display;
                    self.images_changed();
                }
            }
            Command::SetTargetSpp(target) => {
                self.target_spp = target;
                self.changed();
            }
            Command::SetPaused(paused) => {
                self.paused = paused;
                self.changed();
            }
            Command::Reset => self.restart_all(false),
            Command::Probe(probe) => {
                if probe != self.probe {
                    self.probe = probe;
                    self.changed();
                }
            }
            Command::LoadReference(path) => match read_exr(&path) {
                Ok(reference) => self.set_reference(reference),
                Err(error) => self.event(WorkerEvent::Failed(format!("{error:#}"))),
            },
            Command::ReferenceFromLane(lane) => {
                if let Some(lane) = self.lanes.get(lane) {
                    let name = format!("{} at {} spp", run_label(&lane.settings), lane.film.samples_per_pixel());
                    let reference = Reference {
                        name,
                        width: lane.film.width(),
                        height: lane.film.height(),
                        pixels: lane.film.mean_image(),
                    };
                    self.set_reference(reference);
                }
            }
            Command::ClearReference => {
                self.reference = None;
                self.changed();
            }
            Command::ClearCurves => {
                let keep: Vec<usize> = self.lanes.iter().map(|lane| lane.curve).collect();
                let mut kept = Vec::new();
                for (new_index, &old) in keep.iter().enumerate() {
                    let mut curve = Arc::clone(&self.curves[old]);
                    Arc::make_mut(&mut curve).index = new_index;
                    kept.push(curve);
                    self.lanes[new_index].curve = new_index;
                }
                self.curves = kept;
                self.changed();
            }
            Command::Save { stem, format, exposure } => self.save(&stem, format, exposure),
            Command::SetPublishInterval(interval) => self.publish_interval = interval,
            Command::SetRepaint(context) => {
                self.repaint = Some(context);
                self.changed();
            }
        }
    }

    /// Asks the UI for one redraw. (`request_repaint` would give two: egui answers an immediate
    /// request with a second frame "to let things settle", and with a software rasterizer each
    /// redraw of the window costs tens of milliseconds of the CPU the render needs; a request
    /// with a delay, however short, is answered with one.)
    fn wake_ui(&self) {
        if let Some(context) = &self.repaint {
            context.request_repaint_after(Duration::from_millis(1));
        }
    }

    fn event(&self, event: WorkerEvent) {
        let _ = self.events.send(event);
        self.wake_ui();
    }

    fn open_scene(&mut self, request: &SceneRequest) {
        let path = request.path.as_path();
        let loaded = match load_scene(path) {
            Ok(loaded) => loaded,
            Err(error) => return self.event(WorkerEvent::SceneFailed(error.to_string())),
        };
        let (width, height) = request.size.unwrap_or((loaded.image.width, loaded.image.height));
        let camera = match loaded.scene.camera(&loaded.camera, width, height) {
            Ok(camera) => camera,
            Err(error) => return self.event(WorkerEvent::SceneFailed(format!("{}: {error}", path.display()))),
        };
        let (defaults, seed) = settings_from_defaults(&loaded.defaults);
        let summary = loaded.scene.summary().clone();
        let apply = |base: RenderSettings, spec: &Option<String>, side: &str| match spec {
            Some(spec) => apply_label(base, spec).map_err(|error| format!("settings of {side} `{spec}`: {error}")),
            None => Ok(base),
        };
        let settings = match apply(defaults, &request.a_spec, "A") {
            Ok(settings) => fit_to_scene(settings, &summary),
            Err(error) => return self.event(WorkerEvent::SceneFailed(error)),
        };
        let compare = request.compare.unwrap_or(self.lanes.len() == 2);
        let settings_b = if compare {
            let base = if request.b_spec.is_some() { settings } else { counterpart(&settings, &summary) };
            match apply(base, &request.b_spec, "B") {
                Ok(settings_b) => Some(fit_to_scene(settings_b, &summary)),
                Err(error) => return self.event(WorkerEvent::SceneFailed(error)),
            }
        } else {
            None
        };
        self.generations += 1;
        let info = SceneInfo {
            generation: self.generations,
            path: path.to_path_buf(),
            summary,
            warnings: loaded.scene.warnings().to_vec(),
            width,
            height,
            settings,
            settings_b,
            seed,
            exposure: loaded.defaults.exposure,
            spp: loaded.defaults.spp,
        };
        self.scene = Some(LoadedBundle { loaded, camera, generation: self.generations });
        self.seed = seed;
        self.curves.clear();
        self.probe = None;
        if self.reference.as_ref().is_some_and(|reference| (reference.width, reference.height) != (width, height)) {
            self.reference = None;
        }
        self.lanes =
            std::iter::once(settings).chain(settings_b).map(|settings| Lane::new(settings, width, height)).collect();
        self.restart_all(true);
        self.event(WorkerEvent::SceneLoaded(Arc::new(info)));
    }

    /// A lane whose pass was interrupted by a command that then restarted nothing (a scene that
    /// failed to load, settings equal to the current ones) lost its film: start it again on a
    /// new curve, so the samples it had stay on the plot.
    fn restart_interrupted(&mut self) {
        for lane in 0..self.lanes.len() {
            if self.lanes[lane].interrupted {
                self.restart(lane, true);
            }
        }
    }

    fn restart_all(&mut self, new_curves: bool) {
        for lane in 0..self.lanes.len() {
            self.restart(lane, new_curves);
        }
    }

    /// Clears a lane's film; starts a new curve, or empties the current one on a reset.
    fn restart(&mut self, lane: usize, new_curve: bool) {
        self.restarts += 1;
        let state = &mut self.lanes[lane];
        state.film.clear();
        state.interrupted = false;
        state.started = Instant::now();
        state.last_pass_end = state.started;
        state.seconds = 0.0;
        state.samples = 0;
        state.rays = 0;
        let reuse = !new_curve && self.curves.get(state.curve).is_some_and(|curve| curve.lane == lane);
        if reuse {
            let curve = Arc::make_mut(&mut self.curves[state.curve]);
            curve.points.clear();
            curve.last_is_provisional = false;
        } else {
            let index = self.curves.len();
            let base_label = run_label(&state.settings);
            self.curves.push(Arc::new(Curve {
                base_label,
                label: String::new(),
                lane,
                index,
                points: Vec::new(),
                last_is_provisional: false,
            }));
            state.curve = index;
        }
        self.relabel_curves();
        self.images_changed();
    }

    /// Labels every curve with its settings; repeats of a label get a count, and in A/B mode
    /// the running ones are prefixed with their side.
    fn relabel_curves(&mut self) {
        let running: Vec<usize> = self.lanes.iter().map(|lane| lane.curve).collect();
        let compare = self.lanes.len() == 2;
        let mut seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
        for curve in &mut self.curves {
            let count = seen.entry(curve.base_label.clone()).or_insert(0);
            *count += 1;
            let label = if *count > 1 { format!("{} #{count}", curve.base_label) } else { curve.base_label.clone() };
            let label = if compare && running.contains(&curve.index) {
                format!("{}: {label}", if curve.lane == LANE_A { "A" } else { "B" })
            } else {
                label
            };
            if curve.label != label {
                Arc::make_mut(curve).label = label;
            }
        }
    }

    fn set_reference(&mut self, reference: Reference) {
        if let Some(lane) = self.lanes.first() {
            if (reference.width, reference.height) != (lane.film.width(), lane.film.height()) {
                return self.event(WorkerEvent::Failed(format!(
                    "reference {} is {}x{}, the render is {}x{}",
                    reference.name,
                    reference.width,
                    reference.height,
                    lane.film.width(),
                    lane.film.height()
                )));
            }
        }
        let name = reference.name.clone();
        self.reference = Some(reference);
        self.event(WorkerEvent::ReferenceSet(name));
        self.changed();
    }

    /// Renders one pass of the lane with fewer samples; false if a restarting command
    /// interrupted it.
    fn render_pass(&mut self) -> bool {
        let Some(bundle) = &self.scene else { return true };
        let Some(index) = (0..self.lanes.len()).min_by_key(|&index| self.lanes[index].film.samples_per_pixel()) else {
            return true;
        };
        let lane = &mut self.lanes[index];
        let job =
            RenderJob { scene: &bundle.loaded.scene, camera: bundle.camera, settings: lane.settings, seed: self.seed };
        let start = Instant::now();
        let cancel = &self.cancel[index];
        let Some(pass) = self.pool.install(|| job.render_pass_cancellable(&mut lane.film, 1, cancel)) else {
            // The film is cleared; the command that interrupted the pass restarts the lane.
            lane.interrupted = true;
            lane.seconds = 0.0;
            lane.samples = 0;
            lane.rays = 0;
            self.cancelled_passes += 1;
            self.images = None;
            self.dirty = true;
            return false;
        };
        lane.last_pass_end = Instant::now();
        lane.seconds += lane.last_pass_end.duration_since(start).as_secs_f64();
        lane.samples += pass.samples;
        lane.rays += pass.rays;
        let reference = self.reference.as_ref().map(|reference| reference.pixels.as_slice());
        let point = CurvePoint {
            spp: lane.film.samples_per_pixel(),
            seconds: lane.seconds,
            estimated_rmse: lane.film.estimated_rmse(),
            true_rmse: reference.map(|reference| crate::stats::rmse_against(&lane.film, reference)),
        };
        if let Some(curve) = self.curves.get_mut(lane.curve) {
            Arc::make_mut(curve).record(point);
        }
        let now = Instant::now();
        self.pass_times.push_back(now);
        while self.pass_times.front().is_some_and(|&time| now.duration_since(time) > Duration::from_secs(1)) {
            self.pass_times.pop_front();
        }
        self.images = None;
        self.dirty = true;
        true
    }

    fn publish(&mut self) {
        self.dirty = false;
        self.publish_now = false;
        self.last_publish = Instant::now();
        self.serial += 1;
        let (images, scale) = self
            .images
            .get_or_insert_with(|| {
                let films: Vec<&Film> = self.lanes.iter().map(|lane| &lane.film).collect();
                let (images, scale) = display_images(&films, self.display);
                (images.into_iter().map(Arc::new).collect(), scale)
            })
            .clone();
        let reference = self.reference.as_ref().map(|reference| reference.pixels.as_slice());
        let probe = self.probe;
        let lanes = self
            .lanes
            .iter()
            .zip(images)
            .map(|(lane, image)| LaneFrame {
                settings: lane.settings,
                label: self.curves.get(lane.curve).map(|curve| curve.label.clone()).unwrap_or_default(),
                curve: lane.curve,
                stats: LaneStats::measure(&lane.film, lane.seconds, lane.samples, lane.rays, reference),
                wall_seconds: lane.last_pass_end.duration_since(lane.started).as_secs_f64(),
                image,
                probe: probe
                    .filter(|&(x, y)| x < lane.film.width() && y < lane.film.height())
                    .map(|(x, y)| *lane.film.pixel(x, y)),
            })
            .collect();
        let passes_per_second = if self.should_render() { self.pass_times.len() as f64 } else { 0.0 };
        let frame = Frame {
            serial: self.serial,
            scene_generation: self.scene.as_ref().map_or(0, |bundle| bundle.generation),
            restarts: self.restarts,
            lanes,
            display: self.display,
            scale,
            curves: self.curves.clone(),
            status: self.status(),
            target_spp: self.target_spp,
            seed: self.seed,
            probe,
            reference: self.reference.as_ref().map(|reference| reference.name.clone()),
            passes_per_second,
            cancelled_passes: self.cancelled_passes,
        };
        self.slot.publish(frame);
        self.wake_ui();
    }

    fn save(&self, stem: &Path, format: ImageFormat, exposure: f32) {
        let mut written = Vec::new();
        for (index, lane) in self.lanes.iter().enumerate() {
            let suffix = match (self.lanes.len(), index) {
                (1, _) => String::new(),
                (_, LANE_A) => "-a".into(),
                _ => "-b".into(),
            };
            let mut name = stem.as_os_str().to_owned();
            name.push(format!("{suffix}.{}", format.extension()));
            let path = PathBuf::from(name);
            let film = &lane.film;
            if let Err(error) = write_image(&path, film.width(), film.height(), &film.mean_image(), exposure) {
                return self.event(WorkerEvent::Failed(format!("{error:#}")));
            }
            written.push(path);
        }
        self.event(WorkerEvent::Saved(written));
    }
}

/// Lowers the calling thread's scheduling priority to `nice`, so that on a machine with few
/// cores the render threads yield to the UI thread and the compositor: the UI keeps its frame
/// rate, and the render still gets every cycle the UI does not use. On Linux the nice value is
/// per thread; elsewhere this does nothing.
fn lower_priority(nice: i32) {
    #[cfg(target_os = "linux")]
    if nice > 0 {
        // Best effort: without permission the threads simply keep the default priority.
        let _ = rustix::process::setpriority_process(None, nice.min(19));
    }
    #[cfg(not(target_os = "linux"))]
    let _ = nice;
}
