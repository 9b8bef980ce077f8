//! Command-line arguments shared by the subcommands that render: the scene, its camera and image
//! size, and the estimator. Each flag overrides the scene file's value, which overrides the
//! built-in default.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use pathlab_render::camera::CameraSpec;
use pathlab_render::environment_choice::{EnvironmentChoice, EnvironmentSource};
use pathlab_render::heuristic::Heuristic;
use pathlab_render::integrator_choice::Integrator;
use pathlab_render::material::GgxSampling;
use pathlab_render::sampler::Sampler;
use pathlab_render::scene_file::{load_scene, LoadedScene};
use pathlab_render::settings::{RenderSettings, ResolvedSettings, SettingsPatch};
use pathlab_render::shading::ShadingNormals;
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

/// The scene and how to look at it.
#[derive(Args, Clone, Debug)]
pub struct SceneArgs {
    /// Scene file (.toml: OBJ path, camera, image size, defaults) or a bare .obj.
    pub scene: PathBuf,
    /// Camera position, as X,Y,Z in the file's coordinates.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub eye: Option<[f32; 3]>,
    /// Point the camera looks at, X,Y,Z.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub target: Option<[f32; 3]>,
    /// Up direction, X,Y,Z.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub fov_y: Option<f32>,
    /// Image width in pixels.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    pub height: Option<u32>,
    /// The environment that lights the scene from afar: R,G,B radiance, a latitude-longitude
    /// .exr map (Mitsuba 3's convention: u = atan2(x, -z) / 2pi, v = acos(y) / pi, row 0 at +y),
    /// or none [default: the scene file's [environment]; else none for a scene with emitters,
    /// a white sky of radiance 1 for one without].
    #[arg(long, value_parser = parse_environment, allow_hyphen_values = true)]
    pub env: Option<EnvironmentSource>,
    /// Factor on the environment's radiance [default: the scene file's scale, or 1].
    #[arg(long, allow_negative_numbers = true)]
    pub env_scale: Option<f32>,
}

/// Parses `--env` with the renderer's parser.
fn parse_environment(text: &str) -> Result<EnvironmentSource, String> {
    text.parse().map_err(|error: pathlab_render::Error| error.to_string())
}

/// The estimator: strategies, heuristic, depth, roulette and seed.
#[derive(Args, Clone, Debug, Default)]
pub struct EstimatorArgs {
    /// How each vertex estimates direct light [default: mis].
    #[arg(long, value_enum)]
    pub direct: Option<DirectStrategy>,
    /// How the continuation direction is drawn [default: brdf].
    #[arg(long, value_enum)]
    pub indirect: Option<IndirectStrategy>,
    /// MIS heuristic for --direct mis [default: power].
    #[arg(long, value_enum)]
    pub heuristic: Option<Heuristic>,
    /// Exponent of the power heuristic [default: 2].
    #[arg(long)]
    pub beta: Option<f32>,
    /// Threshold of the cutoff heuristic, relative to the larger pdf [default: 0.1].
    #[arg(long)]
    pub cutoff_alpha: Option<f32>,
    /// How light sampling picks an emitting triangle [default: power].
    #[arg(long, value_enum)]
    pub light_pick: Option<LightPick>,
    /// Path segments including the camera ray; 1 shows emitters only, 2 adds direct light,
    /// 0 or -1 is unlimited [default: unlimited].
    #[arg(long, allow_negative_numbers = true)]
    pub max_depth: Option<i64>,
    /// Russian roulette mode [default: throughput, or fixed when --rr-prob is given].
    #[arg(long, value_enum)]
    pub rr: Option<RouletteMode>,
    /// Path segments before Russian roulette starts [default: 5].
    #[arg(long)]
    pub rr_depth: Option<u32>,
    /// Fixed survival probability after --rr-depth (implies --rr fixed) [default: 0.8].
    #[arg(long)]
    pub rr_prob: Option<f32>,
    /// Normals that shade smooth models: `shading` interpolates the file's vertex normals, `geometric`
    /// shades every triangle flat [default: shading].
    #[arg(long, value_enum)]
    pub normals: Option<ShadingNormals>,
    /// How BRDF sampling draws the microfacet normals of GGX surfaces: the normal distribution
    /// (Walter et al. 2007) or the visible normals (Heitz 2018) [default: vndf].
    #[arg(long, value_enum)]
    pub ggx_sampling: Option<GgxSampling>,
    /// How the numbers of a pixel's samples are placed: independent, jittered strata (sets of
    /// 16 per replica), or Owen-scrambled Sobol points, progressive in powers of two
    /// [default: independent].
    #[arg(long, value_enum)]
    pub sampler: Option<Sampler>,
    /// Independently randomised replicas per pixel for stratified and Sobol samples: the error
    /// of the mean is estimated from their spread (their sample variance overstates it); 1
    /// leaves the error unestimated. The sample count should be a multiple of it [default: 4].
    #[arg(long)]
    pub replicas: Option<u32>,
    /// Which implementation of the path tracer renders: `reference`, the readable `trace_path`
    /// that follows one path at a time, or `fast`, the wavefront, which advances a batch of paths
    /// stage by stage to render faster. Both give the same estimate, in fact the same samples bit
    /// for bit (the fast one is tested against the reference): the choice changes the speed, not
    /// the image [default: fast].
    #[arg(long, value_enum)]
    pub integrator: Option<Integrator>,
    /// Seed of the counter-based sampler [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Everything needed to render, resolved from flags, scene file and defaults.
pub struct Resolved {
    /// The loaded scene.
    pub loaded: LoadedScene,
    /// The camera in file coordinates.
    pub camera: CameraSpec,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The estimator.
    pub settings: RenderSettings,
    /// The sampler's seed.
    pub seed: u64,
    /// Samples per pixel, if the flags or the file gave them.
    pub spp: Option<u32>,
    /// Exposure in stops, if the flags or the file gave it.
    pub exposure: Option<f32>,
}

/// Parses "X,Y,Z" into three finite numbers.
pub fn parse_vector(text: &str) -> Result<[f32; 3], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("expected three numbers X,Y,Z, got `{text}`"));
    };
    let mut values = [0.0f32; 3];
    for (value, part) in values.iter_mut().zip([x, y, z]) {
        *value = part.parse().map_err(|_| format!("`{part}` is not a number"))?;
        if !value.is_finite() {
            return Err(format!("`{part}` is not finite"));
        }
    }
    Ok(values)
}

impl SceneArgs {
    /// Loads the scene and applies the camera and size flags.
    pub fn load(&self) -> Result<(LoadedScene, CameraSpec, u32, u32)> {
        let environment = EnvironmentChoice { source: self.env.clone(), scale: self.env_scale };
        let loaded = open_scene(&self.scene, &environment)?;
        let mut camera = loaded.camera;
        if let Some(eye) = self.eye {
            camera.eye = eye;
        }
        if let Some(target) = self.target {
            camera.target = target;
        }
        if let Some(up) = self.up {
            camera.up = up;
        }
        if let Some(fov_y) = self.fov_y {
            camera.fov_y_degrees = fov_y;
        }
        let width = self.width.unwrap_or(loaded.image.width);
        let height = self.height.unwrap_or(loaded.image.height);
        Ok((loaded, camera, width, height))
    }
}

/// Opens a scene, lights it with `environment` over the scene file's, and prints its warnings
/// and the environment's notes to stderr.
pub fn open_scene(path: &Path, environment: &EnvironmentChoice) -> Result<LoadedScene> {
    let mut loaded = load_scene(path).with_context(|| format!("cannot load scene {}", path.display()))?;
    let notes = loaded.set_environment(environment).context("cannot set the environment")?;
    for warning in loaded.scene.warnings() {
        eprintln!("warning: {warning}");
    }
    for note in notes {
        eprintln!("note: {note}");
    }
    Ok(loaded)
}

impl EstimatorArgs {
    /// What these flags say, as a patch to lay over the scene file's `[render]` table.
    #[must_use]
    pub fn patch(&self) -> SettingsPatch {
        SettingsPatch {
            direct: self.direct,
            indirect: self.indirect,
            heuristic: self.heuristic,
            beta: self.beta,
            cutoff_alpha: self.cutoff_alpha,
            light_pick: self.light_pick,
            max_depth: self.max_depth,
            rr: self.rr,
            rr_depth: self.rr_depth,
            rr_prob: self.rr_prob,
            normals: self.normals,
            ggx_sampling: self.ggx_sampling,
            sampler: self.sampler,
            replicas: self.replicas,
            integrator: self.integrator,
            seed: self.seed,
            ..SettingsPatch::default()
        }
    }
}

/// The scene file's settings under `flags`, resolved and fitted to the scene in the renderer;
/// prints a note for each choice the scene leaves out.
pub fn scene_settings(loaded: &LoadedScene, flags: &SettingsPatch) -> Result<ResolvedSettings> {
    let (resolved, notes) = loaded.settings(flags)?;
    for note in notes {
        eprintln!("note: {note}");
    }
    Ok(resolved)
}

/// Resolves scene, camera and settings together; `flags` holds every settings flag given.
pub fn resolve(scene_args: &SceneArgs, flags: &SettingsPatch) -> Result<Resolved> {
    let (loaded, camera, width, height) = scene_args.load()?;
    let resolved = scene_settings(&loaded, flags)?;
    Ok(Resolved {
        loaded,
        camera,
        width,
        height,
        settings: resolved.settings,
        seed: resolved.seed,
        spp: resolved.spp,
        exposure: resolved.exposure,
    })
}

/// Builds a rayon pool of `threads` threads (0: one per core).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads")
}
