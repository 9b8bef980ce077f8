//! The eframe app: the persistent [`UiState`], the runtime handles beside it (worker, textures,
//! latest snapshot, messages), and the panels drawn in a fixed order: toolbar, status bar, settings
//! (left, foldable), statistics (right, foldable) with the plot beside them, below the image or in
//! a tab of its own, image (centre). Panels edit the state and return
//! [`Action`]s; after drawing, the app turns actions and state changes into worker commands.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use egui::{Color32, ColorImage, Key, RichText, TextureFilter, TextureHandle, TextureOptions, Ui};
use pathlab_render::environment_choice::{EnvironmentChoice, EnvironmentSource};

mod frame_rate;
mod remembered;
mod screenshot;

pub use remembered::{Remembered, STORAGE_KEY};

pub use screenshot::{Outcome, ScreenshotRequest};

use frame_rate::FrameRate;
use screenshot::ScreenshotState;

use crate::display::{DisplayMode, DisplayOptions};
use crate::image_io::exr_size;
use crate::state::{CentreTab, EnvironmentState, ImageViewState, PlotPlacement, UiState};
use crate::ui::image_view::image_view_ui;
use crate::ui::plot_panel::plot_panel_ui;
use crate::ui::settings_panel::{set_compare, settings_panel_ui};
use crate::ui::stats_panel::stats_panel_ui;
use crate::ui::status_bar::status_bar_ui;
use crate::ui::toolbar::toolbar_ui;
use crate::ui::{expose_visible_rect, Action};
use crate::worker::{Command, SceneInfo, SceneRequest, Snapshot, WorkerEvent, WorkerHandle, HALF_A, HALF_B};

/// How the viewer starts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ViewerOptions {
    /// Scene to open first.
    pub scene: Option<PathBuf>,
    /// Render size instead of the scene file's.
    pub size: Option<(u32, u32)>,
    /// `key=value` settings of A over the scene file's defaults.
    pub a_spec: Option<String>,
    /// `key=value` settings of B over A's; implies A/B mode.
    pub b_spec: Option<String>,
    /// Start in A/B mode.
    pub compare: bool,
    /// What the image shows first.
    pub display: DisplayMode,
    /// Exposure instead of the scene file's.
    pub exposure: Option<f32>,
    /// Stop at this many samples per pixel (0: never).
    pub target_spp: u32,
    /// Start paused.
    pub paused: bool,
    /// Render threads (0: one per core).
    pub threads: usize,
    /// Nice value of the render threads (0: the UI's priority).
    pub nice: i32,
    /// Save a screenshot of the window after this many samples per pixel, then close.
    pub screenshot: Option<ScreenshotRequest>,
    /// Print the UI frame rate and the worker's pass rate to stderr every second.
    pub log_fps: bool,
    /// Refresh the image at most this many times a second while rendering (0: the default,
    /// [`PREVIEW_HZ`] or [`SOFTWARE_PREVIEW_HZ`]).
    pub preview_hz: f64,
    /// Redraw continuously instead of when something changed (to measure the frame rate the
    /// UI sustains, as while dragging the divider).
    pub continuous: bool,
    /// The environment over the scene file's (`--env`, `--env-scale`).
    pub environment: EnvironmentChoice,
}

/// How often the image refreshes while rendering, by default.
pub const PREVIEW_HZ: f64 = 30.0;

/// The default refresh rate where the window is drawn by a software rasterizer (Mesa's
/// llvmpipe or lavapipe): every redraw of the window costs the render CPU (on the 2-core test
/// machine about 50 ms of CPU for 1280x800), so the image refreshes less often while input still
/// redraws at once. There, at 4 a second the viewer accumulated 73-83 % of `pathlab render`'s
/// samples per second, at 2 a second 93-98 %.
pub const SOFTWARE_PREVIEW_HZ: f64 = 2.0;

/// The least height of the error plot beside the statistics, with its toolbar and legend.
const SIDE_PLOT_HEIGHT: f32 = 240.0;

/// The viewer.
pub struct ViewerApp {
    state: UiState,
    /// The state the worker was last told about.
    sent: UiState,
    worker: WorkerHandle,
    options: ViewerOptions,
    scene: Option<Arc<SceneInfo>>,
    snapshot: Option<Arc<Snapshot>>,
    textures: Vec<TextureHandle>,
    uploaded_serial: u64,
    error: Option<String>,
    message: Option<String>,
    frame_rate: FrameRate,
    ui_frames_per_second: f64,
    screenshot: Option<ScreenshotState>,
    outcome: Outcome,
    repaint_sent: bool,
    scenes_loaded: u64,
    /// Whether the window is cleared to the panels' fill before every snapshot (eframe, through
    /// [`eframe::App::clear_color`]), so that the panels need not fill themselves.
    cleared_to_panel_fill: bool,
    /// The images the textures hold, to upload only what changed.
    uploaded_images: Vec<Arc<ColorImage>>,
}

impl ViewerApp {
    /// Starts the worker and asks it to open the first scene.
    pub fn new(options: ViewerOptions) -> anyhow::Result<Self> {
        let worker = WorkerHandle::spawn(options.threads, options.nice)?;
        let mut state = UiState {
            display: DisplayOptions { mode: options.display, exposure: options.exposure.unwrap_or(0.0) },
            target_spp: options.screenshot.as_ref().map_or(options.target_spp, |request| request.after_spp),
            paused: options.paused,
            ..UiState::default()
        };
        let compare = options.compare || options.b_spec.is_some();
        state.compare = compare;
        worker.send(Command::SetDisplay(state.display));
        if options.preview_hz > 0.0 {
            worker.send(Command::SetPublishInterval(Duration::from_secs_f64(1.0 / options.preview_hz)));
        }
        worker.send(Command::SetTargetSpp(state.target_spp));
        worker.send(Command::SetPaused(state.paused));
        if let Some(path) = &options.scene {
            state.open_path = path.display().to_string();
            worker.send(Command::OpenScene(SceneRequest {
                path: path.clone(),
                size: options.size,
                a_spec: options.a_spec.clone(),
                b_spec: options.b_spec.clone(),
                compare: Some(compare),
                environment: options.environment.clone(),
            }));
        }
        let screenshot = options.screenshot.clone().map(ScreenshotState::new);
        Ok(Self {
            sent: state.clone(),
            state,
            worker,
            options,
            scene: None,
            snapshot: None,
            textures: Vec::new(),
            uploaded_serial: 0,
            error: None,
            message: None,
            frame_rate: FrameRate::default(),
            ui_frames_per_second: 0.0,
            screenshot,
            outcome: Arc::new(Mutex::new(None)),
            repaint_sent: false,
            scenes_loaded: 0,
            cleared_to_panel_fill: false,
            uploaded_images: Vec::new(),
        })
    }

    /// Takes over the layout the last run remembered and, when no scene was named on the
    /// command line, opens the last scene again if its file is still there.
    pub fn restore(&mut self, remembered: &Remembered) {
        remembered.apply_to(&mut self.state);
        remembered.apply_to(&mut self.sent);
        if self.options.scene.is_none() {
            if let Some(path) = remembered.last_scene.as_ref().filter(|path| path.is_file()) {
                self.state.open_path = path.display().to_string();
                self.open(path.clone());
            }
        }
    }

    /// What the next run should remember of this one.
    #[must_use]
    pub fn remembered(&self) -> Remembered {
        Remembered::of(&self.state, self.scene.as_ref().map(|scene| scene.path.clone()))
    }

    /// Fits the viewer to a window drawn by a software rasterizer or not: sets the default
    /// refresh rate of the image, unless `--preview-hz` chose one, and returns the rate in
    /// effect. With a software rasterizer egui's animations are also turned off: each of their
    /// frames costs the render as much CPU as a refresh of the image, and at start-up the scroll
    /// bars' and a tooltip's fades drew a dozen frames in half a second.
    pub fn adapt_to_rasterizer(&self, context: &egui::Context, software: bool) -> f64 {
        if software {
            context.all_styles_mut(|style| style.animation_time = 0.0);
        }
        if self.options.preview_hz > 0.0 {
            return self.options.preview_hz;
        }
        let hz = if software { SOFTWARE_PREVIEW_HZ } else { PREVIEW_HZ };
        self.worker.send(Command::SetPublishInterval(Duration::from_secs_f64(1.0 / hz)));
        hz
    }

    /// The shared outcome of a screenshot run (set when the screenshot is written or fails).
    #[must_use]
    pub fn outcome(&self) -> Outcome {
        Arc::clone(&self.outcome)
    }

    /// How the viewer was started.
    #[must_use]
    pub const fn options(&self) -> &ViewerOptions {
        &self.options
    }

    /// The worker, for tests that wait on it.
    #[must_use]
    pub const fn worker(&self) -> &WorkerHandle {
        &self.worker
    }

    /// The UI state.
    #[must_use]
    pub const fn state(&self) -> &UiState {
        &self.state
    }

    /// The scene, once loaded.
    #[must_use]
    pub fn scene(&self) -> Option<&SceneInfo> {
        self.scene.as_deref()
    }

    /// The snapshot on screen.
    #[must_use]
    pub fn snapshot(&self) -> Option<&Snapshot> {
        self.snapshot.as_deref()
    }

    /// The error banner's text.
    #[must_use]
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Draws the whole window. eframe calls this through [`eframe::App::ui`]; tests call it
    /// from an `egui_kittest` harness.
    pub fn show(&mut self, ui: &mut Ui) {
        let started = Instant::now();
        let context = ui.ctx().clone();
        if !self.repaint_sent {
            self.worker.send(Command::SetRepaint(context.clone()));
            self.repaint_sent = true;
        }
        // Count painted frames, not passes: egui may run a second pass of a frame after a
        // layout change, and that pass paints nothing of its own.
        if context.current_pass_index() == 0 {
            self.ui_frames_per_second = self.frame_rate.tick();
        }
        self.log_frame_rate();
        self.receive(&context);

        let mut actions = Vec::new();
        self.shortcuts(&context, &mut actions);
        self.dropped_files(&context, &mut actions);

        let scene = self.scene.clone();
        let snapshot = self.snapshot.clone();
        // Under eframe the window is cleared to the panels' colour (`clear_color`), so the panels
        // need not fill themselves: with a software rasterizer, filling the whole window once
        // more per redraw costs about as much as everything else in it.
        let (mut side, mut central) = (egui::Frame::side_top_panel(ui.style()), egui::Frame::central_panel(ui.style()));
        if self.cleared_to_panel_fill {
            side = side.fill(Color32::TRANSPARENT);
            central = central.fill(Color32::TRANSPARENT);
        }
        egui::Panel::top("toolbar").frame(side).show(ui, |ui| {
            expose_visible_rect(ui);
            ui.add_space(2.0);
            toolbar_ui(ui, &mut self.state, scene.as_deref(), &mut actions);
            ui.add_space(1.0);
        });
        egui::Panel::bottom("status").frame(side).show(ui, |ui| {
            expose_visible_rect(ui);
            status_bar_ui(ui, self.message.as_deref(), snapshot.as_deref(), self.ui_frames_per_second);
        });
        if self.state.show_settings {
            egui::Panel::left("settings")
                .frame(side)
                .resizable(true)
                .default_size(295.0)
                .min_size(220.0)
                .max_size(520.0)
                .show(ui, |ui| {
                    settings_panel_ui(ui, &mut self.state, scene.as_deref(), snapshot.as_deref(), &mut actions);
                });
        }
        let placement = self.state.plot_placement;
        if self.state.show_statistics {
            egui::Panel::right("statistics")
                .frame(side)
                .resizable(true)
                .default_size(290.0)
                .min_size(240.0)
                .max_size(760.0)
                .show(ui, |ui| {
                    // Up and down only: a panel's content fits its width (wrapping or growing the
                    // panel), so nothing is ever cut at its side.
                    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
                        expose_visible_rect(ui);
                        ui.add_space(4.0);
                        ui.label(RichText::new("Statistics").strong());
                        stats_panel_ui(ui, snapshot.as_deref());
                        if placement == PlotPlacement::Side {
                            ui.separator();
                            // What is left of the panel, but never so little that the plot is a
                            // strip: below that the panel scrolls.
                            let size = egui::vec2(ui.available_width(), ui.available_height().max(SIDE_PLOT_HEIGHT));
                            ui.allocate_ui(size, |ui| {
                                plot_panel_ui(ui, &mut self.state, snapshot.as_deref(), &mut actions);
                            });
                        }
                    });
                });
        }
        if placement == PlotPlacement::Below {
            egui::Panel::bottom("plot")
                .frame(side)
                .resizable(true)
                .default_size(220.0)
                .min_size(120.0)
                .max_size(600.0)
                .show(ui, |ui| {
                    expose_visible_rect(ui);
                    ui.add_space(4.0);
                    plot_panel_ui(ui, &mut self.state, snapshot.as_deref(), &mut actions);
                });
        }
        egui::CentralPanel::default().frame(central).show(ui, |ui| {
            expose_visible_rect(ui);
            if let Some(error) = &self.error {
                error_banner_ui(ui, error, &mut actions);
            }
            if placement == PlotPlacement::Tab {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.state.centre_tab, CentreTab::Image, "Image");
                    ui.selectable_value(&mut self.state.centre_tab, CentreTab::Plot, "Plot");
                });
            }
            if placement == PlotPlacement::Tab && self.state.centre_tab == CentreTab::Plot {
                plot_panel_ui(ui, &mut self.state, snapshot.as_deref(), &mut actions);
                return;
            }
            match &snapshot {
                Some(snapshot) if !self.textures.is_empty() => {
                    image_view_ui(ui, &self.textures, snapshot, &mut self.state, &mut actions)
                }
                _ => {
                    ui.centered_and_justified(|ui| {
                        ui.label(RichText::new("Drop a scene (.toml or .obj) here, or open one on the left.").weak());
                    });
                }
            }
            if context.input(|input| !input.raw.hovered_files.is_empty()) {
                let rect = ui.max_rect();
                ui.painter().rect_filled(rect, 0.0, Color32::from_black_alpha(160));
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "Drop: .toml/.obj opens a scene, .exr becomes the reference",
                    egui::FontId::proportional(18.0),
                    Color32::WHITE,
                );
            }
        });

        self.apply(actions);
        self.sync();
        self.screenshot_step(&context);
        if self.options.continuous {
            context.request_repaint();
        }
        self.frame_rate.busy += started.elapsed();
        self.frame_rate.busy_frames += 1;
    }

    fn receive(&mut self, context: &egui::Context) {
        for event in self.worker.events() {
            match event {
                WorkerEvent::SceneLoaded(info) => self.adopt_scene(info),
                WorkerEvent::EnvironmentChanged(info) => {
                    self.message = Some(match &info.environment {
                        Some(environment) => format!("Environment: {environment}"),
                        None => "No environment".into(),
                    });
                    self.scene = Some(info);
                }
                WorkerEvent::SceneFailed(message) => {
                    let kept = if self.scene.is_some() { " (the previous scene stays)" } else { "" };
                    self.error = Some(format!("Cannot open scene: {message}{kept}"));
                    if let Some(screenshot) = &self.screenshot {
                        self.finish(
                            context,
                            Err(format!("{message}; no screenshot written to {}", screenshot.request.path.display())),
                        );
                    } else if self.scenes_loaded == 0 {
                        // The scene named on the command line is refused as `pathlab render`
                        // refuses it: with its message and a failed exit, not an empty window.
                        self.finish(context, Err(message));
                    }
                }
                WorkerEvent::Saved(paths) => {
                    let names: Vec<String> = paths.iter().map(|path| path.display().to_string()).collect();
                    self.message = Some(format!("Saved {}", names.join(", ")));
                }
                WorkerEvent::ReferenceSet(name) => self.message = Some(format!("Reference: {name}")),
                WorkerEvent::Failed(message) => self.error = Some(message),
            }
        }
        let Some(snapshot) = self.worker.latest() else { return };
        if snapshot.serial == self.uploaded_serial {
            return;
        }
        self.uploaded_serial = snapshot.serial;
        let options = TextureOptions {
            magnification: TextureFilter::Nearest,
            minification: TextureFilter::Linear,
            ..TextureOptions::NEAREST
        };
        self.textures.truncate(snapshot.halves.len());
        self.uploaded_images.truncate(snapshot.halves.len());
        for (index, half) in snapshot.halves.iter().enumerate() {
            // A snapshot that changed only the probe or the status shares its images with the last.
            if self.uploaded_images.get(index).is_some_and(|image| Arc::ptr_eq(image, &half.image)) {
                continue;
            }
            match self.textures.get_mut(index) {
                Some(texture) => texture.set(Arc::clone(&half.image), options),
                None => {
                    self.textures.push(context.load_texture(format!("half-{index}"), Arc::clone(&half.image), options))
                }
            }
            match self.uploaded_images.get_mut(index) {
                Some(image) => *image = Arc::clone(&half.image),
                None => self.uploaded_images.push(Arc::clone(&half.image)),
            }
        }
        self.log_target_reached(&snapshot);
        self.snapshot = Some(snapshot);
    }

    fn adopt_scene(&mut self, info: Arc<SceneInfo>) {
        self.scenes_loaded += 1;
        for state in [&mut self.state, &mut self.sent] {
            state.settings[HALF_A] = info.settings;
            state.settings[HALF_B] = info.settings_b;
            state.compare = info.compare;
            state.seed = info.seed;
            state.environment =
                EnvironmentState { on: info.environment.is_some(), scale: info.environment_scale, map: None };
        }
        if self.scenes_loaded > 1 || self.options.exposure.is_none() {
            if let Some(exposure) = info.exposure {
                self.state.display.exposure = exposure;
            }
        }
        self.state.open_path = info.path.display().to_string();
        self.state.hidden_curves.clear();
        if let Some(stem) = info.path.file_stem() {
            self.state.save_stem = stem.to_string_lossy().into_owned();
        }
        self.error = None;
        self.message = Some(format!("Opened {}", info.path.display()));
        self.scene = Some(info);
    }

    fn shortcuts(&mut self, context: &egui::Context, actions: &mut Vec<Action>) {
        if context.egui_wants_keyboard_input() {
            return;
        }
        context.input(|input| {
            if input.key_pressed(Key::Space) {
                self.state.paused = !self.state.paused;
            }
            if input.key_pressed(Key::R) {
                actions.push(Action::Reset);
            }
            if input.key_pressed(Key::C) {
                if let Some(scene) = &self.scene {
                    let compare = !self.state.compare;
                    set_compare(&mut self.state, compare, &scene.summary);
                }
            }
            if input.key_pressed(Key::S) {
                self.state.show_settings = !self.state.show_settings;
            }
            if input.key_pressed(Key::T) {
                self.state.show_statistics = !self.state.show_statistics;
            }
            if input.key_pressed(Key::P) {
                let next = PlotPlacement::ALL.iter().position(|placement| *placement == self.state.plot_placement);
                self.state.plot_placement =
                    PlotPlacement::ALL[next.map_or(0, |index| (index + 1) % PlotPlacement::ALL.len())];
            }
            if input.key_pressed(Key::F) {
                self.state.view = ImageViewState::default();
            }
            if input.key_pressed(Key::Z) {
                self.state.view = ImageViewState { zoom: Some(1.0), pan: egui::Vec2::ZERO };
            }
            let keys = [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5];
            for (key, mode) in keys.into_iter().zip(DisplayMode::ALL) {
                if input.key_pressed(key) {
                    self.state.display.mode = mode;
                }
            }
        });
    }

    /// A dropped scene opens; a dropped EXR is the reference image where it has the image's
    /// size, and otherwise (it cannot be a reference) the environment map.
    fn dropped_files(&mut self, context: &egui::Context, actions: &mut Vec<Action>) {
        let dropped: Vec<PathBuf> =
            context.input(|input| input.raw.dropped_files.iter().map(|file| file.path().to_path_buf()).collect());
        for path in dropped {
            let is_exr = path.extension().is_some_and(|extension| extension.eq_ignore_ascii_case("exr"));
            if !is_exr {
                actions.push(Action::OpenScene(path));
                continue;
            }
            let image_size = self.scene.as_ref().map(|scene| (scene.width, scene.height));
            match (image_size, exr_size(&path)) {
                (Some(image), Ok(size)) if size != image => {
                    self.message = Some(format!(
                        "Took {} as the environment map: its {} x {} cannot be a reference for the {} x {} image",
                        path.display(),
                        size.0,
                        size.1,
                        image.0,
                        image.1
                    ));
                    self.state.environment =
                        EnvironmentState { on: true, map: Some(path), ..self.state.environment.clone() };
                }
                _ => {
                    self.message = Some(format!("Took {} as the reference image", path.display()));
                    actions.push(Action::LoadReference(path));
                }
            }
        }
    }

    fn apply(&mut self, actions: Vec<Action>) {
        for action in actions {
            match action {
                Action::Reset => self.worker.send(Command::Reset),
                Action::OpenScene(path) => self.open(path),
                Action::ReloadScene => {
                    if let Some(scene) = &self.scene {
                        let path = scene.path.clone();
                        self.open(path);
                    }
                }
                Action::Save(format) => self.worker.send(Command::Save {
                    stem: PathBuf::from(self.state.save_stem.trim()),
                    format,
                    exposure: self.state.display.exposure,
                }),
                Action::LoadReference(path) => {
                    self.state.reference_path = path.display().to_string();
                    self.worker.send(Command::LoadReference(path));
                }
                Action::ReferenceFromLane(half) => self.worker.send(Command::ReferenceFromLane(half)),
                Action::ClearReference => self.worker.send(Command::ClearReference),
                Action::ClearCurves => {
                    self.state.hidden_curves.clear();
                    self.worker.send(Command::ClearCurves);
                }
                // A screenshot shows no tooltip wherever the pointer happens to be.
                Action::Probe(_) if self.screenshot.is_some() => {}
                Action::Probe(probe) => self.worker.send(Command::Probe(probe)),
                Action::DismissError => self.error = None,
            }
        }
    }

    fn open(&mut self, path: PathBuf) {
        self.message = Some(format!("Opening {}…", path.display()));
        self.worker.send(Command::OpenScene(SceneRequest {
            path,
            size: self.options.size,
            environment: self.options.environment.clone(),
            ..SceneRequest::default()
        }));
    }

    /// Tells the worker what changed in the state since the last snapshot. Settings that do not
    /// validate are held back (the panel shows why).
    fn sync(&mut self) {
        let (state, sent) = (&self.state, &mut self.sent);
        if state.display != sent.display {
            self.worker.send(Command::SetDisplay(state.display));
        }
        if state.target_spp != sent.target_spp {
            self.worker.send(Command::SetTargetSpp(state.target_spp));
        }
        if state.paused != sent.paused {
            self.worker.send(Command::SetPaused(state.paused));
        }
        if state.seed != sent.seed {
            self.worker.send(Command::SetSeed(state.seed));
        }
        if state.environment != sent.environment {
            let has_own = self.scene.as_ref().is_some_and(|scene| scene.has_own_environment);
            self.worker.send(Command::SetEnvironment(environment_choice(&state.environment, has_own)));
        }
        let valid = |half: usize| state.settings[half].validate().is_ok();
        if state.compare != sent.compare && (!state.compare || valid(HALF_B)) {
            self.worker.send(Command::SetCompare(state.compare.then_some(state.settings[HALF_B])));
            sent.compare = state.compare;
            sent.settings[HALF_B] = state.settings[HALF_B];
        }
        for half in [HALF_A, HALF_B] {
            if state.settings[half] != sent.settings[half] && valid(half) {
                if half == HALF_A || state.compare {
                    self.worker.send(Command::Configure { half, settings: state.settings[half] });
                }
                sent.settings[half] = state.settings[half];
            }
        }
        let (settings, compare) = (sent.settings, sent.compare);
        *sent = state.clone();
        sent.settings = settings;
        sent.compare = compare;
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.cleared_to_panel_fill = true;
        self.show(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        // A screenshot run is not the user's layout.
        if self.screenshot.is_none() {
            eframe::set_value(storage, STORAGE_KEY, &self.remembered());
        }
    }

    fn raw_input_hook(&mut self, _ctx: &egui::Context, raw_input: &mut egui::RawInput) {
        // A screenshot shows the window as it is left alone: no tooltip or hover highlight
        // wherever the display's pointer happens to be.
        if self.screenshot.is_some() {
            raw_input.events.retain(|event| {
                !matches!(
                    event,
                    egui::Event::PointerMoved(_)
                        | egui::Event::MouseMoved(_)
                        | egui::Event::PointerButton { .. }
                        | egui::Event::MouseWheel { .. }
                        | egui::Event::Zoom(_)
                )
            });
        }
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}

/// What the panel's environment asks the renderer for: nothing (`none`) when off; when on, the
/// dropped map, else the scene's own sky, else a white sky of radiance 1; at the panel's scale.
fn environment_choice(environment: &EnvironmentState, has_own: bool) -> EnvironmentChoice {
    let source = if !environment.on {
        Some(EnvironmentSource::None)
    } else if let Some(map) = &environment.map {
        Some(EnvironmentSource::Map(map.clone()))
    } else if has_own {
        None
    } else {
        Some(EnvironmentSource::Constant(pathlab_render::Rgb::ONE))
    };
    EnvironmentChoice { source, scale: Some(environment.scale) }
}

fn error_banner_ui(ui: &mut Ui, error: &str, actions: &mut Vec<Action>) {
    egui::Frame::new()
        .fill(ui.visuals().error_fg_color.gamma_multiply(0.25))
        .stroke(egui::Stroke::new(1.0, ui.visuals().error_fg_color))
        .corner_radius(4.0)
        .inner_margin(6.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.add(egui::Label::new(RichText::new(error).color(Color32::WHITE)).wrap());
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    if ui.small_button("Dismiss").on_hover_text("Hide this message").clicked() {
                        actions.push(Action::DismissError);
                    }
                });
            });
        });
    ui.add_space(4.0);
}
