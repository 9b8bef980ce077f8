//! `pathlab bench-rays` and `pathlab bench-load`: deterministic rays, a dump that agrees with the
//! printed counts, and clear errors.

mod common;

use std::process::Output;

use common::{cornell, pathlab, workspace};

fn json(output: &Output) -> serde_json::Value {
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
}

fn u64_at(bytes: &[u8], offset: usize) -> u64 {
    u64::from_le_bytes(bytes[offset..offset + 8].try_into().expect("8 bytes"))
}

fn i32_at(bytes: &[u8], offset: usize) -> i32 {
    i32::from_le_bytes(bytes[offset..offset + 4].try_into().expect("4 bytes"))
}

#[test]
fn dump_holds_the_scene_the_rays_and_the_answers() {
    let dir = std::env::temp_dir().join(format!("pathlab-bench-rays-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    for kind in ["camera", "diffuse"] {
        let dump = dir.join(format!("{kind}.bin"));
        let arguments =
            ["bench-rays", &cornell(), "--kind", kind, "--count", "2000", "--threads", "1,2", "--runs", "1", "--json"];
        let dumped = [&arguments[..], &["--dump", dump.to_str().expect("utf-8 path")]].concat();
        let report = json(&pathlab(&dumped));
        assert_eq!(report["rays"], 2000);
        assert_eq!(report["triangles"], 36);
        assert_eq!(report["results"].as_array().expect("results").len(), 2);
        let bytes = std::fs::read(&dump).expect("dump written");
        assert_eq!(&bytes[..8], b"PLRAYS01");
        let (triangles, rays) = (u64_at(&bytes, 8) as usize, u64_at(&bytes, 16) as usize);
        assert_eq!((triangles, rays), (36, 2000));
        assert_eq!(bytes.len(), 32 + triangles * 36 + rays * (28 + 4 + 4 + 1));
        let answers = 32 + triangles * 36 + rays * 28;
        let hits = (0..rays).filter(|ray| i32_at(&bytes, answers + ray * 4) >= 0).count();
        let occluded = bytes[answers + rays * 8..].iter().filter(|&&flag| flag == 1).count();
        assert_eq!(report["hits"], hits);
        assert_eq!(report["occluded"], occluded);
        // With t_max infinite, a ray is occluded exactly when it hits something.
        assert_eq!(hits, occluded);
        if kind == "camera" {
            assert_eq!(hits, rays, "every camera ray of the closed-back Cornell box hits");
        } else {
            assert!(hits > rays / 2 && hits < rays, "{hits} of {rays} diffuse rays hit (the front is open)");
        }
        // Deterministic: the same arguments give the same rays and answers.
        pathlab(&dumped);
        assert_eq!(std::fs::read(&dump).expect("dump rewritten"), bytes);
        // Another tree (obvhs's fastest build, one triangle a leaf) traces the same rays with the
        // same answers, but for which of two triangles is named where a ray meets both at the
        // same distance (an edge).
        let with_tree = [&dumped[..], &["--build", "fastest"]].concat();
        assert_eq!(json(&pathlab(&with_tree))["build"], "Fastest");
        let tree_bytes = std::fs::read(&dump).expect("dump rewritten");
        assert_eq!(tree_bytes.len(), bytes.len());
        assert_eq!(tree_bytes[..answers], bytes[..answers], "the tree's dump holds other rays");
        for ray in 0..rays {
            let (id, distance) = (answers + ray * 4, answers + rays * 4 + ray * 4);
            assert_eq!(i32_at(&tree_bytes, id) >= 0, i32_at(&bytes, id) >= 0, "ray {ray}: hit or miss");
            assert_eq!(tree_bytes[distance..distance + 4], bytes[distance..distance + 4], "ray {ray}: distance");
        }
        assert_eq!(tree_bytes[answers + rays * 8..], bytes[answers + rays * 8..], "occlusion");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_load_times_each_phase() {
    let obj = workspace().join("assets/scenes/CornellBox-Original.obj");
    let report = json(&pathlab(&["bench-load", obj.to_str().expect("utf-8 path"), "--runs", "1", "--json"]));
    assert_eq!(report["triangles"], 36);
    for key in ["parse_seconds", "scene_seconds", "build_seconds", "load_seconds"] {
        assert!(report[key].as_f64().is_some_and(|seconds| seconds >= 0.0), "{key}: {report}");
    }
}

#[test]
fn bad_arguments_are_refused() {
    let output = pathlab(&["bench-rays", &cornell(), "--count", "0"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("--count must be at least 1"));
    let output = pathlab(&["bench-load", "nowhere.obj"]);
    assert!(!output.status.success());
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("nowhere.obj"));
    // The operating system's reason is given once, not once per level of the error chain.
    assert_eq!(message.matches("os error").count(), 1, "{message}");
    let output = pathlab(&["bench-load", &cornell()]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("bench-load times a bare OBJ mesh"));
}
