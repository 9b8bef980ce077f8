//! What the UI and the worker say to each other: commands one way, events and scene
//! descriptions the other.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use pathlab_render::environment_choice::EnvironmentChoice;
use pathlab_render::scene::SceneSummary;
use pathlab_render::settings::RenderSettings;

use crate::display::DisplayOptions;
use crate::image_io::ImageFormat;

/// What the UI asks the worker to do.
pub enum Command {
    /// Load a scene file or bare OBJ; on failure the current scene stays.
    OpenScene(SceneRequest),
    /// New settings for one configuration; restarts it when they differ.
    Configure {
        /// [`HALF_A`] or [`HALF_B`].
        half: usize,
        /// The estimator.
        settings: RenderSettings,
    },
    /// Light the scene with this environment over the scene file's; restarts every
    /// configuration. On an error the environment stays as it was.
    SetEnvironment(EnvironmentChoice),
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
    /// Report the statistics of this pixel in every snapshot.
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
    /// Wake this context whenever a snapshot is published.
    SetRepaint(egui::Context),
    /// Publish at most this often while rendering (each snapshot costs the UI a redraw, which
    /// with a software rasterizer takes CPU from the render).
    SetPublishInterval(Duration),
}

/// What arrives at the worker: the UI's commands, and the news that its own pass has ended, on
/// one channel, so that the worker sleeps until either comes instead of polling during a pass.
pub(super) enum Inbox {
    /// A command from the UI.
    Command(Command),
    /// The pass in progress has ended (sent by the thread that ran it).
    PassEnded,
    /// The UI has gone: stop, and end the pass in progress at its next row.
    Shutdown,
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
    /// `key=value` settings applied over A's for B (else B is A's
    /// [`RenderSettings::counterpart`]).
    pub b_spec: Option<String>,
    /// A/B mode on or off; `None` keeps the current mode.
    pub compare: Option<bool>,
    /// The environment over the scene file's (`--env`, `--env-scale`).
    pub environment: EnvironmentChoice,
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
    /// The settings B starts with, or would start with when A/B mode is turned on.
    pub settings_b: RenderSettings,
    /// Whether A/B mode is on.
    pub compare: bool,
    /// What the scene left out of the settings asked for, and what was said about its
    /// environment, one sentence each.
    pub notes: Vec<String>,
    /// The environment that lights the scene, in a few words; `None` without one.
    pub environment: Option<String>,
    /// The environment's scale (1 without one).
    pub environment_scale: f32,
    /// Whether the scene lights itself with an environment when nothing is asked (the scene
    /// file's `[environment]`, or the default sky of a scene without emitters).
    pub has_own_environment: bool,
    /// The seed.
    pub seed: u64,
    /// The scene file's exposure.
    pub exposure: Option<f32>,
    /// The scene file's sample count.
    pub spp: Option<u32>,
}

/// Things that happened once and must not be lost (unlike snapshots, these queue).
#[derive(Clone, Debug)]
pub enum WorkerEvent {
    /// A scene was loaded and is rendering.
    SceneLoaded(Arc<SceneInfo>),
    /// The environment changed: the scene as it is now (same generation, settings unchanged).
    EnvironmentChanged(Arc<SceneInfo>),
    /// A scene failed to load: the loader's message. The previous scene stays.
    SceneFailed(String),
    /// Images written.
    Saved(Vec<PathBuf>),
    /// A reference was set.
    ReferenceSet(String),
    /// Something else failed: saving, a reference.
    Failed(String),
}
