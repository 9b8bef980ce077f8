//! Scene files (`.toml`): an OBJ path, a camera, an image size and default render settings.
//!
//! ```toml
//! obj = "CornellBox-Original.obj"   # relative to this file
//! [camera]
//! eye = [0.0, 1.0, 3.4]
//! target = [0.0, 1.0, 0.0]
//! up = [0.0, 1.0, 0.0]
//! fov_y = 40.0
//! [image]
//! width = 256
//! height = 256
//! [render]                          # every key optional
//! spp = 64
//! max_depth = 8
//! direct = "mis"
//! ```

use std::path::{Path, PathBuf};

use crate::camera::CameraSpec;
use crate::error::{Error, Result};
use crate::heuristic::Heuristic;
use crate::obj::load_obj;
use crate::scene::Scene;
use crate::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

/// Image size in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSize {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Default for ImageSize {
    fn default() -> Self {
        Self { width: 256, height: 256 }
    }
}

/// Render settings a scene file may preset; command-line flags override each one.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // Each field is the command-line flag of the same name.
pub struct RenderDefaults {
    pub spp: Option<u32>,
    pub seed: Option<u64>,
    pub direct: Option<DirectStrategy>,
    pub indirect: Option<IndirectStrategy>,
    pub heuristic: Option<Heuristic>,
    pub beta: Option<f32>,
    pub cutoff_alpha: Option<f32>,
    pub light_pick: Option<LightPick>,
    pub max_depth: Option<u32>,
    pub rr: Option<RouletteMode>,
    pub rr_depth: Option<u32>,
    pub rr_prob: Option<f32>,
    pub exposure: Option<f32>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFileText {
    obj: PathBuf,
    camera: Option<CameraSpec>,
    #[serde(default)]
    image: Option<ImageSize>,
    #[serde(default)]
    render: RenderDefaults,
}

/// A scene with the camera, size and defaults it comes with.
pub struct LoadedScene {
    /// The file that was opened (a `.toml` or an `.obj`).
    pub path: PathBuf,
    /// The geometry, materials and lights.
    pub scene: Scene,
    /// The camera in file coordinates: the scene file's, or one that frames a bare OBJ.
    pub camera: CameraSpec,
    /// Whether `camera` was made up by framing the bounding box.
    pub camera_is_framing: bool,
    /// Image size.
    pub image: ImageSize,
    /// Render defaults from the scene file (empty for a bare OBJ).
    pub defaults: RenderDefaults,
}

/// Opens a scene file (`.toml`) or a bare `.obj`.
pub fn load_scene(path: &Path) -> Result<LoadedScene> {
    let extension = path.extension().and_then(|extension| extension.to_str()).map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("toml") => load_scene_file(path),
        Some("obj") => {
            let scene = Scene::from_mesh(load_obj(path)?)?;
            let summary = scene.summary();
            let camera = CameraSpec::framing(summary.bounds_min.into(), summary.bounds_max.into());
            Ok(LoadedScene {
                path: path.to_path_buf(),
                scene,
                camera,
                camera_is_framing: true,
                image: ImageSize::default(),
                defaults: RenderDefaults::default(),
            })
        }
        _ => Err(Error::file(path, "unknown scene type: expected a .toml scene file or an .obj mesh")),
    }
}

fn load_scene_file(path: &Path) -> Result<LoadedScene> {
    let text = std::fs::read_to_string(path).map_err(|reason| Error::io(path, "read", reason))?;
    let parsed: SceneFileText = toml::from_str(&text).map_err(|error| {
        let line = error.span().map(|span| text[..span.start].lines().count().max(1));
        let message = error.message().to_string();
        match line {
            Some(line) => Error::parse(path, line, message),
            None => Error::file(path, message),
        }
    })?;
    let obj_path = path.parent().unwrap_or(Path::new("")).join(&parsed.obj);
    let scene = Scene::from_mesh(load_obj(&obj_path)?)?;
    let (camera, camera_is_framing) = match parsed.camera {
        Some(camera) => (camera, false),
        None => {
            let summary = scene.summary();
            (CameraSpec::framing(summary.bounds_min.into(), summary.bounds_max.into()), true)
        }
    };
    Ok(LoadedScene {
        path: path.to_path_buf(),
        scene,
        camera,
        camera_is_framing,
        image: parsed.image.unwrap_or_default(),
        defaults: parsed.render,
    })
}
