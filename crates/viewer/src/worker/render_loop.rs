//! The worker's loop: scene loading, the halves and their films, passes, restarts, publishing.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::ColorImage;
use pathlab_render::camera::Camera;
use pathlab_render::environment_choice::EnvironmentChoice;
use pathlab_render::film::{ErrorEstimate, Film};
use pathlab_render::render::RenderJob;
use pathlab_render::scene_file::{load_scene, LoadedScene};
use pathlab_render::settings::{RenderSettings, ResolvedSettings, SettingsPatch};

use super::{
    Command, Curve, CurvePoint, HalfSnapshot, Inbox, SceneInfo, SceneRequest, Snapshot, SnapshotSlot, WorkerEvent,
    WorkerStatus, HALF_A, HALF_B, PUBLISH_INTERVAL,
};
use crate::display::{display_images, ColorScale, DisplayOptions, PixelView};
use crate::image_io::{read_exr, write_image, ImageFormat, Reference};
use crate::stats::HalfStats;

struct LoadedBundle {
    loaded: LoadedScene,
    camera: Camera,
    generation: u64,
    /// What the UI was last told about the scene.
    info: Arc<SceneInfo>,
}

struct Half {
    settings: RenderSettings,
    film: Film,
    seconds: f64,
    samples: u64,
    rays: u64,
    curve: usize,
    /// Samples per pixel of this half's next pass: one round at first, doubled while passes
    /// end well within a publish interval (`next_pass_samples`).
    pass_samples: u32,
    /// When this run started, and when its latest pass ended.
    started: Instant,
    last_pass_end: Instant,
    /// The statistics of `film` as it is, once measured: a sweep of the film costs milliseconds
    /// in which the render threads wait, so each pass measures it once for its curve point and
    /// its snapshot (`None` once the film or the reference changes).
    stats: Option<HalfStats>,
}

impl Half {
    fn new(settings: RenderSettings, width: u32, height: u32) -> Self {
        let now = Instant::now();
        Self {
            settings,
            film: Film::new(width, height),
            seconds: 0.0,
            samples: 0,
            rays: 0,
            curve: 0,
            pass_samples: 1,
            started: now,
            last_pass_end: now,
            stats: None,
        }
    }
}

/// Tells the worker's inbox that the pass has ended when dropped.
struct PassEndedOnDrop<'a>(&'a Sender<Inbox>);

impl Drop for PassEndedOnDrop<'_> {
    fn drop(&mut self) {
        let _ = self.0.send(Inbox::PassEnded);
    }
}

pub(super) struct Worker {
    pool: rayon::ThreadPool,
    slot: Arc<SnapshotSlot>,
    events: Sender<WorkerEvent>,
    /// The worker's own way into its inbox, for the thread of a pass to say that it has ended:
    /// the worker then sleeps during a pass until a command or that news arrives (polling
    /// instead, every 0.5 ms, woke it some 1 700 times a second, cost 6 % of a core and preempted
    /// the render threads as often).
    inbox: Sender<Inbox>,
    repaint: Option<egui::Context>,
    scene: Option<LoadedBundle>,
    generations: u64,
    halves: Vec<Half>,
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
    /// Passes interrupted by a restarting command since the worker started.
    cancelled_passes: u64,
    /// The film of the half being rendered as it was before the pass, to go back to when the
    /// pass is interrupted (kept between passes so that its memory is reused).
    film_before_pass: Film,
    /// The display images and scale of the last snapshot, while still valid (no pass, restart or
    /// display change since): a snapshot that only changes the probe or the status reuses them.
    images: Option<(Vec<Arc<ColorImage>>, Option<ColorScale>)>,
}

impl Worker {
    pub(super) fn new(
        pool: rayon::ThreadPool,
        slot: Arc<SnapshotSlot>,
        events: Sender<WorkerEvent>,
        inbox: Sender<Inbox>,
    ) -> Self {
        Self {
            pool,
            slot,
            events,
            inbox,
            repaint: None,
            scene: None,
            generations: 0,
            halves: Vec::new(),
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
            cancelled_passes: 0,
            film_before_pass: Film::new(0, 0),
            images: None,
        }
    }

    pub(super) fn run(mut self, inbox: &Receiver<Inbox>) {
        loop {
            loop {
                match inbox.try_recv() {
                    Ok(Inbox::Command(command)) => self.handle(command),
                    Ok(Inbox::PassEnded) => {}
                    Err(TryRecvError::Empty) => break,
                    Ok(Inbox::Shutdown) | Err(TryRecvError::Disconnected) => return,
                }
            }
            if !self.should_render() {
                if self.dirty {
                    self.publish();
                }
                match inbox.recv() {
                    Ok(Inbox::Command(command)) => self.handle(command),
                    Ok(Inbox::PassEnded) => {}
                    Ok(Inbox::Shutdown) | Err(_) => return,
                }
                continue;
            }
            if self.publish_now {
                self.publish();
            }
            let Some(arrived) = self.render_pass(inbox) else { return };
            for command in arrived {
                self.handle(command);
            }
            if self.last_publish.elapsed() >= self.publish_interval || !self.should_render() {
                self.publish();
            }
        }
    }

    /// Whether `command`, handled now, would restart the half `rendering`: the same decisions as
    /// [`Self::handle`] makes, taken before it makes them, so that the pass in progress can stop.
    /// A scene to open counts as a restart even though it may fail to load.
    fn would_restart(&self, command: &Command, rendering: usize) -> bool {
        match command {
            Command::OpenScene(_) | Command::SetEnvironment(_) | Command::Reset | Command::SetCompare(Some(_)) => true,
            Command::SetSeed(seed) => *seed != self.seed,
            Command::SetCompare(None) => rendering == HALF_B,
            Command::Configure { half, settings } => {
                *half == rendering && self.halves.get(*half).is_some_and(|current| current.settings != *settings)
            }
            _ => false,
        }
    }

    fn status(&self) -> WorkerStatus {
        if self.scene.is_none() {
            WorkerStatus::NoScene
        } else if self.paused {
            WorkerStatus::Paused
        } else if self.target_spp > 0 && self.halves.iter().all(|half| half.film.samples_per_pixel() >= self.target_spp)
        {
            WorkerStatus::TargetReached
        } else {
            WorkerStatus::Rendering
        }
    }

    fn should_render(&self) -> bool {
        self.status() == WorkerStatus::Rendering && !self.halves.is_empty()
    }

    /// Something the next snapshot shows changed: publish before the next pass.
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
            Command::SetEnvironment(choice) => self.set_environment(&choice),
            Command::Configure { half, settings } => {
                if self.halves.get(half).is_some_and(|current| current.settings != settings) {
                    self.halves[half].settings = settings;
                    self.restart(half, true);
                }
            }
            Command::SetCompare(settings_b) => match (settings_b, self.halves.len()) {
                (Some(settings_b), 1 | 2) => {
                    self.halves.truncate(1);
                    let (width, height) = (self.halves[HALF_A].film.width(), self.halves[HALF_A].film.height());
                    self.halves.push(Half::new(settings_b, width, height));
                    self.restart(HALF_A, true);
                    self.restart(HALF_B, true);
                }
                (None, 2) => {
                    self.halves.truncate(1);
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
            Command::ReferenceFromLane(half) => {
                if let Some(half) = self.halves.get(half) {
                    let name = format!("{} at {} spp", half.settings.label(), half.film.samples_per_pixel());
                    let reference = Reference {
                        name,
                        width: half.film.width(),
                        height: half.film.height(),
                        pixels: half.film.mean_image(),
                    };
                    self.set_reference(reference);
                }
            }
            Command::ClearReference => {
                self.replace_reference(None);
                self.changed();
            }
            Command::ClearCurves => {
                let keep: Vec<usize> = self.halves.iter().map(|half| half.curve).collect();
                let mut kept = Vec::new();
                for (new_index, &old) in keep.iter().enumerate() {
                    let mut curve = Arc::clone(&self.curves[old]);
                    Arc::make_mut(&mut curve).index = new_index;
                    kept.push(curve);
                    self.halves[new_index].curve = new_index;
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
    /// request with a second snapshot "to let things settle", and with a software rasterizer each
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
        let mut loaded = match load_scene(path) {
            Ok(loaded) => loaded,
            Err(error) => return self.event(WorkerEvent::SceneFailed(error.to_string())),
        };
        let environment_notes = match loaded.set_environment(&request.environment) {
            Ok(notes) => notes,
            Err(error) => return self.event(WorkerEvent::SceneFailed(error.to_string())),
        };
        let (width, height) = request.size.unwrap_or((loaded.image.width, loaded.image.height));
        let camera = match loaded.scene.camera(&loaded.camera, width, height) {
            Ok(camera) => camera,
            Err(error) => return self.event(WorkerEvent::SceneFailed(format!("{}: {error}", path.display()))),
        };
        let (resolved, settings_b, settings_notes) = match halves_settings(&loaded, request) {
            Ok(settings) => settings,
            Err(error) => return self.event(WorkerEvent::SceneFailed(error)),
        };
        let (settings, seed) = (resolved.settings, resolved.seed);
        let summary = loaded.scene.summary().clone();
        let compare = request.compare.unwrap_or(self.halves.len() == 2);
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
            compare,
            notes: environment_notes.into_iter().chain(settings_notes).collect(),
            environment: loaded.scene.environment().map(|environment| environment.describe()),
            environment_scale: loaded.scene.environment().map_or(1.0, |environment| environment.scale),
            has_own_environment: loaded.has_own_environment(),
            seed,
            exposure: resolved.exposure,
            spp: resolved.spp,
        };
        let info = Arc::new(info);
        self.scene = Some(LoadedBundle { loaded, camera, generation: self.generations, info: Arc::clone(&info) });
        self.seed = seed;
        self.curves.clear();
        self.probe = None;
        if self.reference.as_ref().is_some_and(|reference| (reference.width, reference.height) != (width, height)) {
            self.reference = None;
        }
        let halves = if compare { vec![settings, settings_b] } else { vec![settings] };
        self.halves = halves.into_iter().map(|settings| Half::new(settings, width, height)).collect();
        self.restart_all(true);
        self.event(WorkerEvent::SceneLoaded(info));
    }

    /// Lights the scene with `choice`, restarts every half, and tells the UI what the scene is
    /// now; on an error nothing changes.
    fn set_environment(&mut self, choice: &EnvironmentChoice) {
        let Some(bundle) = &mut self.scene else { return };
        let environment_notes = match bundle.loaded.set_environment(choice) {
            Ok(notes) => notes,
            Err(error) => return self.event(WorkerEvent::Failed(error.to_string())),
        };
        let scene = &bundle.loaded.scene;
        let settings_notes = bundle.info.settings.fit_to(scene.summary()).notes();
        let info = Arc::new(SceneInfo {
            summary: scene.summary().clone(),
            warnings: scene.warnings().to_vec(),
            notes: environment_notes.into_iter().chain(settings_notes).collect(),
            environment: scene.environment().map(|environment| environment.describe()),
            environment_scale: scene.environment().map_or(1.0, |environment| environment.scale),
            ..(*bundle.info).clone()
        });
        bundle.info = Arc::clone(&info);
        self.restart_all(true);
        self.event(WorkerEvent::EnvironmentChanged(info));
    }

    fn restart_all(&mut self, new_curves: bool) {
        for half in 0..self.halves.len() {
            self.restart(half, new_curves);
        }
    }

    /// Clears a half's film; starts a new curve, or empties the current one on a reset.
    fn restart(&mut self, half: usize, new_curve: bool) {
        self.restarts += 1;
        let state = &mut self.halves[half];
        state.film.clear();
        state.started = Instant::now();
        state.last_pass_end = state.started;
        state.seconds = 0.0;
        state.samples = 0;
        state.rays = 0;
        state.stats = None;
        // The first image after a restart comes after one quick pass.
        state.pass_samples = 1;
        let reuse = !new_curve && self.curves.get(state.curve).is_some_and(|curve| curve.half == half);
        if reuse {
            let curve = Arc::make_mut(&mut self.curves[state.curve]);
            curve.points.clear();
            curve.last_is_provisional = false;
        } else {
            let index = self.curves.len();
            let base_label = state.settings.label();
            self.curves.push(Arc::new(Curve {
                base_label,
                label: String::new(),
                half,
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
        let running: Vec<usize> = self.halves.iter().map(|half| half.curve).collect();
        let compare = self.halves.len() == 2;
        let mut seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
        for curve in &mut self.curves {
            let count = seen.entry(curve.base_label.clone()).or_insert(0);
            *count += 1;
            let label = if *count > 1 { format!("{} #{count}", curve.base_label) } else { curve.base_label.clone() };
            let label = if compare && running.contains(&curve.index) {
                format!("{}: {label}", if curve.half == HALF_A { "A" } else { "B" })
            } else {
                label
            };
            if curve.label != label {
                Arc::make_mut(curve).label = label;
            }
        }
    }

    fn set_reference(&mut self, reference: Reference) {
        if let Some(half) = self.halves.first() {
            if (reference.width, reference.height) != (half.film.width(), half.film.height()) {
                return self.event(WorkerEvent::Failed(format!(
                    "reference {} is {}x{}, the render is {}x{}",
                    reference.name,
                    reference.width,
                    reference.height,
                    half.film.width(),
                    half.film.height()
                )));
            }
        }
        let name = reference.name.clone();
        self.replace_reference(Some(reference));
        self.event(WorkerEvent::ReferenceSet(name));
        self.changed();
    }

    /// Sets the reference, which every half's true error is measured against.
    fn replace_reference(&mut self, reference: Option<Reference>) {
        self.reference = reference;
        for half in &mut self.halves {
            half.stats = None;
        }
    }

    /// Renders one pass of the half with fewer samples, reading the commands that arrive
    /// meanwhile; returns them, to be handled in order (`None` when the UI has gone). A command
    /// that restarts the half being rendered interrupts the pass at its next row, and the film
    /// goes back to where it was before the pass.
    fn render_pass(&mut self, inbox: &Receiver<Inbox>) -> Option<Vec<Command>> {
        let mut arrived = Vec::new();
        let Some(bundle) = &self.scene else { return Some(arrived) };
        let Some(index) = (0..self.halves.len()).min_by_key(|&index| self.halves[index].film.samples_per_pixel())
        else {
            return Some(arrived);
        };
        let settings = self.halves[index].settings;
        let mut film = std::mem::replace(&mut self.halves[index].film, Film::new(0, 0));
        self.film_before_pass.clone_from(&film);
        let job = RenderJob { scene: &bundle.loaded.scene, camera: bundle.camera, settings, seed: self.seed };
        let cancel = AtomicBool::new(false);
        let mut closed = false;
        let start = Instant::now();
        // Whole rounds of the replicas (one sample without them), so that every snapshot has an
        // error estimate; as many as fit in half a publish interval, up to the target.
        let round = match settings.sampler.error_estimate(settings.replicas) {
            ErrorEstimate::Replicas(replicas) => replicas,
            _ => 1,
        };
        let samples = pass_samples(self.halves[index].pass_samples, round, film.samples_per_pixel(), self.target_spp);
        let pass = std::thread::scope(|scope| {
            let pass = scope.spawn(|| {
                // Also if the pass panics, so that the loop below still ends and the panic is
                // passed on at the join.
                let _ended = PassEndedOnDrop(&self.inbox);
                self.pool.install(|| job.render_pass_cancellable(&mut film, samples, &cancel))
            });
            loop {
                match inbox.recv() {
                    Ok(Inbox::Command(command)) => {
                        if self.would_restart(&command, index) {
                            cancel.store(true, Ordering::Relaxed);
                        }
                        arrived.push(command);
                    }
                    Ok(Inbox::PassEnded) => break,
                    Ok(Inbox::Shutdown) | Err(_) => {
                        cancel.store(true, Ordering::Relaxed);
                        closed = true;
                        break;
                    }
                }
            }
            pass.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        });
        if closed {
            return None;
        }
        let half = &mut self.halves[index];
        half.film = film;
        let Some(pass) = pass else {
            half.film.clone_from(&self.film_before_pass);
            self.cancelled_passes += 1;
            return Some(arrived);
        };
        half.last_pass_end = Instant::now();
        let pass_time = half.last_pass_end.duration_since(start);
        half.pass_samples = next_pass_samples(samples, pass_time, self.publish_interval);
        half.seconds += pass_time.as_secs_f64();
        half.samples += pass.samples;
        half.rays += pass.rays;
        let reference = self.reference.as_ref().map(|reference| reference.pixels.as_slice());
        let stats = HalfStats::measure(&half.film, half.seconds, half.samples, half.rays, reference);
        half.stats = Some(stats);
        let point = CurvePoint {
            spp: stats.spp,
            seconds: stats.seconds,
            estimated_rmse: stats.estimated_rmse,
            estimated_rmse_interval: stats.estimated_rmse_interval,
            true_rmse: stats.true_rmse,
        };
        if let Some(curve) = self.curves.get_mut(half.curve) {
            Arc::make_mut(curve).record(point);
        }
        let now = Instant::now();
        self.pass_times.push_back(now);
        while self.pass_times.front().is_some_and(|&time| now.duration_since(time) > Duration::from_secs(1)) {
            self.pass_times.pop_front();
        }
        self.images = None;
        self.dirty = true;
        Some(arrived)
    }

    fn publish(&mut self) {
        self.dirty = false;
        self.publish_now = false;
        self.last_publish = Instant::now();
        self.serial += 1;
        let (images, scale) = self
            .images
            .get_or_insert_with(|| {
                let films: Vec<&Film> = self.halves.iter().map(|half| &half.film).collect();
                let (images, scale) = display_images(&films, self.display);
                (images.into_iter().map(Arc::new).collect(), scale)
            })
            .clone();
        let reference = self.reference.as_ref().map(|reference| reference.pixels.as_slice());
        let probe = self.probe;
        let halves = self
            .halves
            .iter_mut()
            .zip(images)
            .map(|(half, image)| HalfSnapshot {
                settings: half.settings,
                label: self.curves.get(half.curve).map(|curve| curve.label.clone()).unwrap_or_default(),
                curve: half.curve,
                stats: *half.stats.get_or_insert_with(|| {
                    HalfStats::measure(&half.film, half.seconds, half.samples, half.rays, reference)
                }),
                wall_seconds: half.last_pass_end.duration_since(half.started).as_secs_f64(),
                image,
                probe: probe
                    .filter(|&(x, y)| x < half.film.width() && y < half.film.height())
                    .map(|(x, y)| PixelView::of(&half.film, (y * half.film.width() + x) as usize)),
            })
            .collect();
        let passes_per_second = if self.should_render() { self.pass_times.len() as f64 } else { 0.0 };
        let snapshot = Snapshot {
            serial: self.serial,
            scene_generation: self.scene.as_ref().map_or(0, |bundle| bundle.generation),
            restarts: self.restarts,
            halves,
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
        self.slot.publish(snapshot);
        self.wake_ui();
    }

    fn save(&self, stem: &Path, format: ImageFormat, exposure: f32) {
        let mut written = Vec::new();
        for (index, half) in self.halves.iter().enumerate() {
            let suffix = match (self.halves.len(), index) {
                (1, _) => String::new(),
                (_, HALF_A) => "-a".into(),
                _ => "-b".into(),
            };
            let mut name = stem.as_os_str().to_owned();
            name.push(format!("{suffix}.{}", format.extension()));
            let path = PathBuf::from(name);
            let film = &half.film;
            if let Err(error) = write_image(&path, film.width(), film.height(), &film.mean_image(), exposure) {
                return self.event(WorkerEvent::Failed(format!("{error:#}")));
            }
            written.push(path);
        }
        self.event(WorkerEvent::Saved(written));
    }
}

/// The settings of A (with the seed, sample count and exposure) and of B for a scene request, and
/// the notes on what the scene left out: the scene file's `[render]` table under `--a`, and
/// A's settings under `--b`, resolved and fitted in the renderer as `pathlab render` resolves its
/// flags. An error says which half and which value.
fn halves_settings(
    loaded: &LoadedScene,
    request: &SceneRequest,
) -> Result<(ResolvedSettings, RenderSettings, Vec<String>), String> {
    let parse = |spec: &Option<String>, half: &str| -> Result<SettingsPatch, String> {
        spec.as_deref()
            .map_or(Ok(SettingsPatch::default()), str::parse)
            .map_err(|error| format!("settings of {half} `{}`: {error}", spec.as_deref().unwrap_or_default()))
    };
    let a_patch = parse(&request.a_spec, "A")?;
    let (resolved, notes) = loaded.settings(&a_patch).map_err(|error| error.to_string())?;
    let summary = loaded.scene.summary();
    let settings_b = match &request.b_spec {
        None => resolved.settings.counterpart(summary),
        Some(spec) => {
            let b_patch = parse(&request.b_spec, "B")?;
            if b_patch.seed.is_some() || b_patch.spp.is_some() || b_patch.exposure.is_some() {
                return Err(format!(
                    "settings of B `{spec}`: seed, spp and exposure are shared by A and B; give them for A"
                ));
            }
            let b = SettingsPatch::from(resolved.settings).overlay(&b_patch).resolve();
            b.map_err(|error| format!("settings of B `{spec}`: {error}"))?.settings.fit_to(summary).settings
        }
    };
    Ok((resolved, settings_b, notes))
}

/// The most samples per pixel in one pass: at this many a pass takes seconds on large films.
const MAX_PASS_SAMPLES: u32 = 256;

/// Samples per pixel of the next pass: `planned`, made whole rounds of `round` (at least one),
/// and no more than the rounds left to `target_spp` (0: no target).
fn pass_samples(planned: u32, round: u32, done: u32, target_spp: u32) -> u32 {
    let mut samples = planned.max(round) / round * round;
    if target_spp > 0 {
        let remaining_rounds = target_spp.saturating_sub(done) / round;
        samples = samples.min(remaining_rounds.max(1) * round);
    }
    samples
}

/// Passes of one sample cost the render about a tenth in thread wake-ups, the film's copy and
/// the curve's statistics; so a pass that took under half a publish interval is followed by one
/// twice its size (the image is published between passes, so it still refreshes as often).
fn next_pass_samples(samples: u32, pass_time: Duration, publish_interval: Duration) -> u32 {
    if pass_time < publish_interval / 2 {
        samples.saturating_mul(2).min(MAX_PASS_SAMPLES)
    } else {
        samples
    }
}

#[cfg(test)]
mod pass_size_tests {
    use super::*;

    #[test]
    fn passes_are_whole_rounds_and_stop_at_the_target() {
        assert_eq!(pass_samples(1, 4, 0, 0), 4, "at least one round");
        assert_eq!(pass_samples(16, 4, 0, 0), 16);
        assert_eq!(pass_samples(10, 4, 0, 0), 8, "whole rounds");
        assert_eq!(pass_samples(64, 1, 250, 256), 6, "no more than the target");
        assert_eq!(pass_samples(64, 4, 248, 256), 8);
        assert_eq!(pass_samples(64, 4, 255, 256), 4, "one round even past the target's last whole round");
    }

    #[test]
    fn passes_grow_while_they_are_quick_and_stop_growing_when_not() {
        let interval = Duration::from_millis(500);
        assert_eq!(next_pass_samples(1, Duration::from_millis(10), interval), 2);
        assert_eq!(next_pass_samples(8, Duration::from_millis(300), interval), 8);
        assert_eq!(next_pass_samples(MAX_PASS_SAMPLES, Duration::ZERO, interval), MAX_PASS_SAMPLES);
    }
}
