//! One settings pipeline: `pathlab render` resolves a scene file's `[render]` table and its flags
//! exactly as the renderer's `LoadedScene::settings` does (which the viewer calls too), labels
//! what actually renders, and refuses an invalid value in a scene file with the renderer's own
//! message, naming the file and line.

mod common;

use std::path::{Path, PathBuf};

use common::{pathlab, workspace};
use pathlab_render::integrator_choice::Integrator;
use pathlab_render::scene_file::load_scene;
use pathlab_render::settings::{RenderSettings, SettingsPatch};

fn folder(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("pathlab-settings-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("temporary folder");
    folder
}

/// A copy of the Cornell box scene file in `dir` with `render` as its `[render]` table.
fn scene_with(dir: &Path, render: &str) -> PathBuf {
    let obj = workspace().join("assets/scenes/CornellBox-Original.obj");
    let path = dir.join("scene.toml");
    let text = format!(
        "obj = {:?}\n[camera]\neye = [0.0, 1.0, 3.4]\ntarget = [0.0, 1.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y = 40.0\n[image]\nwidth = 8\nheight = 6\n[render]\n{render}\n",
        obj.display().to_string()
    );
    std::fs::write(&path, text).expect("scene file written");
    path
}

/// The integrator that is not the default, whichever the default is.
fn other_integrator() -> Integrator {
    Integrator::ALL.into_iter().find(|&integrator| integrator != Integrator::default()).expect("two integrators")
}

/// The `settings` and `config` that `pathlab render` wrote for `arguments`.
fn rendered_settings(dir: &Path, arguments: &[&str]) -> (RenderSettings, String, String) {
    let out = dir.join("out.exr");
    let stats = dir.join("stats.json");
    let mut full = vec!["render"];
    full.extend(arguments);
    full.extend(["--out", out.to_str().expect("utf-8"), "--stats-json", stats.to_str().expect("utf-8")]);
    let output = pathlab(&full);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{full:?}: {stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats written")).expect("JSON");
    let settings = serde_json::from_value(json["settings"].clone()).expect("settings in the stats");
    (settings, json["config"].as_str().expect("a label").to_string(), stderr)
}

#[test]
fn the_command_line_resolves_a_scene_file_as_the_renderer_does() {
    let dir = folder("agree");
    let other = other_integrator();
    let scene = scene_with(
        &dir,
        &format!(
            "spp = 1\nmax_depth = 5\nheuristic = \"cutoff\"\ncutoff_alpha = 0.25\nrr_prob = 0.5\nseed = 3\nintegrator = \"{}\"",
            other.name()
        ),
    );
    let loaded = load_scene(&scene).expect("the scene loads");

    let (settings, label, _) = rendered_settings(&dir, &[scene.to_str().expect("utf-8")]);
    let (expected, _) = loaded.settings(&SettingsPatch::default()).expect("valid");
    assert_eq!(settings, expected.settings);
    assert_eq!(expected.seed, 3);
    assert_eq!(label, expected.settings.label());
    assert!(label.contains("max-depth=5") && label.contains("rr=fixed") && label.contains("rr-prob=0.5"), "{label}");
    assert_eq!(settings.integrator, other, "the file's integrator");
    assert!(label.ends_with(&format!(",integrator={}", other.name())), "{label}");

    // Flags over the file, as a patch over the file's.
    let builtin = Integrator::default().name();
    let flags = ["--heuristic", "power", "--beta", "3", "--rr", "throughput", "--integrator", builtin];
    let mut arguments = vec![scene.to_str().expect("utf-8")];
    arguments.extend(flags);
    let (settings, _, _) = rendered_settings(&dir, &arguments);
    let over: SettingsPatch =
        format!("heuristic=power,beta=3,rr=throughput,integrator={builtin}").parse().expect("valid");
    let (expected, _) = loaded.settings(&over).expect("valid");
    assert_eq!(settings, expected.settings);
    assert_eq!(settings.mis.beta, 3.0);
    assert_eq!(settings.max_depth, 5, "the file's depth stays under other flags");
    assert_eq!(settings.integrator, Integrator::default(), "--integrator over the file's");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_is_labelled_with_what_renders() {
    let dir = folder("fit");
    let obj = workspace().join("crates/viewer/tests/data/no-lights.obj");
    let (settings, label, stderr) = rendered_settings(
        &dir,
        &[
            obj.to_str().expect("utf-8"),
            "--env",
            "none",
            "--spp",
            "1",
            "--direct",
            "light",
            "--width",
            "4",
            "--height",
            "4",
        ],
    );
    assert_eq!(settings.direct, pathlab_render::strategy::DirectStrategy::Brdf);
    assert!(label.starts_with("direct=brdf"), "{label}");
    assert!(stderr.contains("note: direct=light has nothing to sample in this scene (no emitters)"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_invalid_scene_file_value_is_the_renderers_error_with_file_and_line() {
    let dir = folder("invalid");
    let scene = scene_with(&dir, "spp = 1\nbeta = -3.0");
    let error = load_scene(&scene).err().expect("beta = -3 is refused").to_string();
    assert!(error.contains("scene.toml:12: [render] beta must be a number in [0, 64], got -3"), "{error}");
    let output =
        pathlab(&["render", scene.to_str().expect("utf-8"), "--out", dir.join("x.exr").to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&error), "{stderr} should contain {error}");
    assert!(!dir.join("x.exr").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_configs_keep_their_seed_and_integrator() {
    let dir = folder("report");
    let scene = scene_with(&dir, "max_depth = 3");
    let other = format!("integrator={}", other_integrator().name());
    let reference = dir.join("reference.exr");
    let output =
        pathlab(&["render", scene.to_str().expect("utf-8"), "--spp", "4", "--out", reference.to_str().expect("utf-8")]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let out_dir = dir.join("report");
    let output = pathlab(&[
        "report",
        scene.to_str().expect("utf-8"),
        "--time",
        "0.05",
        "--reference",
        reference.to_str().expect("utf-8"),
        "--config",
        "direct=light",
        "--config",
        "direct=light,seed=9",
        "--config",
        &format!("direct=light,{other}"),
        "--out-dir",
        out_dir.to_str().expect("utf-8"),
    ]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let csv = std::fs::read_to_string(out_dir.join("report.csv")).expect("report.csv");
    let labels: std::collections::BTreeSet<&str> =
        csv.lines().skip(1).filter_map(|line| line.split('"').nth(1)).collect();
    assert_eq!(
        labels.into_iter().collect::<Vec<_>>(),
        [
            "direct=light,indirect=brdf,light-pick=power,max-depth=3".to_string(),
            format!("direct=light,indirect=brdf,light-pick=power,max-depth=3,{other}"),
            "direct=light,indirect=brdf,light-pick=power,max-depth=3,seed=9".to_string()
        ],
        "{csv}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn env_lights_a_scene_and_bad_values_are_refused_with_a_reason() {
    let dir = folder("env");
    let obj = workspace().join("crates/viewer/tests/data/no-lights.obj");
    let obj = obj.to_str().expect("utf-8");
    let size = ["--spp", "1", "--width", "4", "--height", "4"];
    // No emitters, no --env: the default white sky, with one note.
    let (settings, _, stderr) = rendered_settings(&dir, &[&[obj][..], &size[..]].concat());
    assert_eq!(settings.direct, pathlab_render::strategy::DirectStrategy::Mis, "the sky can be light-sampled");
    assert_eq!(stderr.matches("uniform white sky of radiance 1").count(), 1, "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).expect("stats")).expect("JSON");
    assert_eq!(json["environment"], "uniform sky of radiance (1, 1, 1)");
    // A colour and a scale.
    let (_, _, stderr) =
        rendered_settings(&dir, &[&[obj, "--env", "0.5,0.25,1", "--env-scale", "2"][..], &size[..]].concat());
    assert!(!stderr.contains("white sky"), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).expect("stats")).expect("JSON");
    assert_eq!(json["environment"], "uniform sky of radiance (0.5, 0.25, 1), scale 2");
    for (value, message) in [
        (["--env", "sky.png"], "env: `sky.png` is not R,G,B radiance, a .exr map or none"),
        (["--env", "1,nan,1"], "env radiance must be finite and non-negative"),
        (["--env", "missing.exr"], "missing.exr: cannot read"),
        (["--env-scale", "-1"], "env-scale must be a finite number >= 0, got -1"),
    ] {
        let out = dir.join("refused.exr");
        let arguments = [&["render", obj][..], &value[..], &["--out", out.to_str().expect("utf-8")][..]].concat();
        let output = pathlab(&arguments);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success() && stderr.contains(message), "{value:?}: {stderr}");
        assert!(!out.exists(), "no image is written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
