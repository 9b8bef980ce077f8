//! The `pathlab` binary end to end: outputs, statistics, and clear errors for bad input, with no
//! partial file left over a good one.

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::{cornell, pathlab};

fn folder(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("pathlab-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("temporary folder");
    folder
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn render_writes_images_and_statistics() {
    let dir = folder("render");
    let png = dir.join("box.png");
    let exr = dir.join("box.exr");
    let variance = dir.join("variance.exr");
    let stats = dir.join("stats.json");
    let output = pathlab(&[
        "render",
        &cornell(),
        "--spp",
        "2",
        "--width",
        "32",
        "--height",
        "24",
        "--out",
        png.to_str().expect("utf-8"),
        "--stats-json",
        stats.to_str().expect("utf-8"),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let decoded = image::open(&png).expect("PNG decodes");
    assert_eq!((decoded.width(), decoded.height()), (32, 24));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats written")).expect("JSON");
    for key in ["spp", "render_seconds", "samples_per_second", "nonfinite", "estimated_rmse", "scene_summary"] {
        assert!(json.get(key).is_some(), "stats JSON lacks {key}: {json}");
    }
    assert_eq!(json["spp"], 2);
    assert_eq!(json["nonfinite"], 0);
    assert_eq!(json["scene_summary"]["triangles"], 36);
    assert_eq!(json["scene_summary"]["emitters"], 2);
    assert!(json["estimated_rmse"].as_f64().expect("number") > 0.0);
    // Two samples per pixel are too few for the interval of the true RMSE (it needs four).
    assert!(json["estimated_rmse_interval"].is_null(), "{json}");

    let output = pathlab(&[
        "render",
        &cornell(),
        "--spp",
        "2",
        "--width",
        "16",
        "--height",
        "16",
        "--direct",
        "light",
        "--out",
        exr.to_str().expect("utf-8"),
        "--variance-out",
        variance.to_str().expect("utf-8"),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    for file in [&exr, &variance] {
        let image = exr::prelude::read_first_rgba_layer_from_file(
            file,
            |resolution, _| vec![0.0f32; resolution.width() * resolution.height()],
            |pixels, position, (red, _, _, _): (f32, f32, f32, f32)| pixels[position.y() * 16 + position.x()] = red,
        )
        .expect("EXR decodes");
        let pixels = image.layer_data.channel_data.pixels;
        assert!(pixels.iter().all(|value| value.is_finite() && *value >= 0.0));
        assert!(pixels.iter().any(|value| *value > 0.0), "not a black image");
    }
}

#[test]
fn bad_input_gets_a_clear_error_and_leaves_a_good_file_alone() {
    let dir = folder("errors");
    let out = dir.join("keep.png");
    std::fs::write(&out, b"a good image from before").expect("write");
    std::fs::write(dir.join("broken.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n").expect("write");
    std::fs::write(dir.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").expect("write");
    std::fs::write(dir.join("bad.toml"), "obj = \"flat.obj\"\n[camera]\neye = [0, 0]\n").expect("write");
    let broken = dir.join("broken.obj").display().to_string();
    let flat = dir.join("flat.obj").display().to_string();
    let bad_toml = dir.join("bad.toml").display().to_string();
    let missing = dir.join("missing.obj").display().to_string();
    let out_text = out.display().to_string();
    let cornell = cornell();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![&broken], "broken.obj:3: vertex coordinate `nan` is not finite"),
        (vec![&flat], "flat.obj:4: degenerate triangle"),
        (vec![&bad_toml], "bad.toml:3:"),
        (vec![&missing], "missing.obj: cannot read"),
        (vec![&cornell, "--spp", "0"], "spp must be at least 1"),
        (vec![&cornell, "--beta", "NaN"], "beta must be a number"),
        (vec![&cornell, "--fov-y", "0"], "field of view"),
        (vec![&cornell, "--width", "0"], "image size"),
        (vec![&cornell, "--rr-prob", "2"], "survival probability"),
        (vec![&cornell, "--max-depth", "-5"], "max-depth must be a positive number"),
        (vec![&cornell, "--max-depth", "0", "--rr", "off"], "never ends a path"),
        (vec![&cornell, "--eye", "0,1,nan"], "not finite"),
        (vec![&cornell, "--eye", "0,1,0", "--target", "0,1,0"], "eye and target"),
    ];
    for (mut arguments, expected) in cases {
        let mut full = vec!["render"];
        if !arguments.contains(&"--spp") {
            full.extend(["--spp", "1"]);
        }
        full.append(&mut arguments);
        full.extend(["--out", &out_text]);
        let output = pathlab(&full);
        let message = stderr(&output);
        assert!(!output.status.success(), "{full:?} should fail");
        assert!(message.contains(expected), "{full:?}: {message:?} should contain {expected:?}");
        assert!(!message.contains("panicked"), "{full:?} panicked: {message}");
        assert_eq!(
            std::fs::read(&out).expect("still there"),
            b"a good image from before",
            "{full:?} touched the output"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("list")
        .filter_map(Result::ok)
        .filter(|entry| entry.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
}

/// The help text of each option of `pathlab render --help`: from its `--flag` line to the next
/// option's.
fn option_sections(help: &str) -> Vec<(String, String)> {
    let mut sections: Vec<(String, String)> = Vec::new();
    for line in help.lines() {
        let trimmed = line.trim_start();
        let flag = trimmed.strip_prefix("-h, ").unwrap_or(trimmed);
        if line.starts_with("  ") && flag.starts_with("--") {
            let name = flag.split_whitespace().next().unwrap_or_default().to_string();
            sections.push((name, String::new()));
        } else if let Some((_, text)) = sections.last_mut() {
            *text += line;
            *text += "\n";
        }
    }
    sections
}

#[test]
fn help_explains_the_strategies() {
    use pathlab_render::heuristic::Heuristic;
    use pathlab_render::integrator_choice::Integrator;
    use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};
    let output = pathlab(&["render", "--help"]);
    let help = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success());
    let sections = option_sections(&help);
    // Each flag's own section lists each of its values with an explanation: "- light: ...".
    // Searching the whole text for "light" would also match --light-pick.
    let flags: [(&str, Vec<&str>); 6] = [
        ("--direct", DirectStrategy::ALL.iter().map(|value| value.name()).collect()),
        ("--indirect", IndirectStrategy::ALL.iter().map(|value| value.name()).collect()),
        ("--heuristic", Heuristic::ALL.iter().map(|value| value.name()).collect()),
        ("--light-pick", LightPick::ALL.iter().map(|value| value.name()).collect()),
        ("--rr", RouletteMode::ALL.iter().map(|value| value.name()).collect()),
        ("--integrator", Integrator::ALL.iter().map(|value| value.name()).collect()),
    ];
    for (flag, values) in flags {
        let (_, text) = sections
            .iter()
            .find(|(name, _)| name == flag)
            .unwrap_or_else(|| panic!("render --help has no {flag}: {help}"));
        assert!(text.contains("Possible values:"), "{flag}: {text}");
        for value in values {
            let explained = text.lines().any(|line| {
                line.trim_start().strip_prefix(&format!("- {value}:")).is_some_and(|rest| rest.trim().len() > 10)
            });
            assert!(explained, "render --help does not explain {flag} {value}: {text}");
        }
    }
    for flag in ["--beta", "--cutoff-alpha", "--max-depth", "--rr-depth", "--rr-prob", "--seed", "--spp"] {
        assert!(sections.iter().any(|(name, _)| name == flag), "render --help lacks {flag}");
    }
    // The integrator's help says that the choice does not change the estimate, and names the
    // renderer's own default.
    let (_, integrator) = sections.iter().find(|(name, _)| name == "--integrator").expect("--integrator");
    let integrator = integrator.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(integrator.contains("same estimate"), "{integrator}");
    assert!(integrator.contains(&format!("[default: {}]", Integrator::default().name())), "{integrator}");
    // Every subcommand that takes the estimator's flags offers it.
    for command in ["report", "bench"] {
        let output = pathlab(&[command, "--help"]);
        let help = String::from_utf8_lossy(&output.stdout);
        assert!(option_sections(&help).iter().any(|(name, _)| name == "--integrator"), "{command} --help: {help}");
    }
}

#[test]
fn report_writes_csv_markdown_and_plots_with_a_cached_reference() {
    let dir = folder("report");
    common::copy_stiff_scene(&dir, "huge");
    let scene = dir.join("huge.toml").display().to_string();
    let out = dir.join("out");
    let arguments = [
        "report",
        &scene,
        "--width",
        "16",
        "--height",
        "12",
        "--time",
        "0.2",
        "--reference-spp",
        "16",
        "--config",
        "direct=light",
        "--config",
        "direct=mis,heuristic=balance",
        "--out-dir",
        out.to_str().expect("utf-8"),
    ];
    let output = pathlab(&arguments);
    assert!(output.status.success(), "{}", stderr(&output));
    let csv = std::fs::read_to_string(out.join("report.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("config,seconds,spp,rmse,relmse,estimated_rmse"));
    let rows: Vec<&str> = lines.collect();
    assert!(
        rows.iter().any(|row| row.starts_with("\"direct=light"))
            && rows.iter().any(|row| row.contains("heuristic=balance"))
    );
    for row in &rows {
        let fields: Vec<f64> = row.rsplitn(6, ',').take(5).map(|field| field.parse().expect("number")).collect();
        assert!(fields.iter().all(|value| value.is_finite() && *value >= 0.0), "{row}");
    }
    let markdown = std::fs::read_to_string(out.join("report.md")).expect("markdown");
    assert!(markdown.contains("| `direct=light,indirect=brdf,light-pick=power,max-depth=2` |"), "{markdown}");
    assert!(out.join("error_vs_time.svg").exists() && out.join("error_vs_time.png").exists());
    // The reference was cached beside the scene; a second run uses it.
    let cache = std::fs::read_dir(dir.join(".pathlab-cache")).expect("cache folder").count();
    assert_eq!(cache, 2, "reference EXR and its statistics");
    let again = pathlab(&arguments);
    assert!(stderr(&again).contains("using cached reference"), "{}", stderr(&again));
    // A bad configuration is named.
    let bad = pathlab(&[
        "report",
        &scene,
        "--time",
        "0.1",
        "--config",
        "direct=sideways",
        "--out-dir",
        out.to_str().expect("utf-8"),
    ]);
    assert!(!bad.status.success() && stderr(&bad).contains("direct=sideways"), "{}", stderr(&bad));
}

#[test]
fn render_states_the_interval_of_the_true_rmse() {
    let dir = folder("interval");
    let stats = dir.join("stats.json");
    let out = dir.join("box.exr");
    let output = pathlab(&[
        "render",
        &cornell(),
        "--spp",
        "8",
        "--width",
        "16",
        "--height",
        "16",
        "--out",
        out.to_str().expect("utf-8"),
        "--stats-json",
        stats.to_str().expect("utf-8"),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats written")).expect("JSON");
    let estimate = json["estimated_rmse"].as_f64().expect("a number");
    let interval: Vec<f64> = json["estimated_rmse_interval"]
        .as_array()
        .expect("[low, high]")
        .iter()
        .map(|value| value.as_f64().expect("a number"))
        .collect();
    assert!(interval.len() == 2 && interval[0] < estimate && estimate < interval[1], "{interval:?} around {estimate}");
    assert!(stderr(&output).contains("(95 % interval "), "{}", stderr(&output));
}

#[test]
fn render_names_the_error_estimate_of_its_sampler_and_refuses_a_variance_it_cannot_estimate() {
    let dir = folder("sampler");
    let exr = dir.join("box.exr");
    let stats = dir.join("stats.json");
    let variance = dir.join("variance.exr");
    let render = |extra: &[&str]| {
        let mut arguments = vec![
            "render",
            &cornell(),
            "--width",
            "16",
            "--height",
            "16",
            "--out",
            exr.to_str().expect("utf-8"),
            "--stats-json",
            stats.to_str().expect("utf-8"),
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        arguments.extend(extra.iter().map(|argument| argument.to_string()));
        pathlab(&arguments.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let read_stats = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats written")).expect("JSON")
    };
    let output = render(&["--sampler", "sobol", "--replicas", "4", "--spp", "8"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json = read_stats();
    assert_eq!(json["error_estimate"], "4 replicas", "{json}");
    assert!(json["estimated_rmse"].as_f64().expect("a number") > 0.0);
    assert!(stderr(&output).contains("from the 4 replicas"), "{}", stderr(&output));

    let output = render(&["--sampler", "stratified", "--replicas", "1", "--spp", "8"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json = read_stats();
    assert_eq!(json["error_estimate"], "not estimated", "{json}");
    assert!(json["estimated_rmse"].is_null() && json["estimated_rmse_interval"].is_null(), "{json}");
    assert!(stderr(&output).contains("error not estimated"), "{}", stderr(&output));

    let output = render(&[
        "--sampler",
        "sobol",
        "--replicas",
        "1",
        "--spp",
        "8",
        "--variance-out",
        variance.to_str().expect("utf-8"),
    ]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("--variance-out needs an error estimate"), "{}", stderr(&output));
    assert!(!variance.exists(), "no variance image without an estimate");

    let output = render(&["--sampler", "sobol", "--spp", "10"]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("spp 10 is not a multiple of replicas 4"), "{}", stderr(&output));
}
