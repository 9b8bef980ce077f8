#!/usr/bin/env python3
"""Ray throughput of pathlab's BVH (the one its renderer builds, or another obvhs build preset
with `--build`) against Intel Embree 4 on the very same rays, in the same run.

For each scene and ray kind, `pathlab bench-rays --dump` writes the scene-space triangles (after
pathlab's power-of-two scale, so both trace the same geometry), the rays and pathlab's answers.
This script builds an Embree scene from those triangles (`embreex`, robust mode unless
--no-robust, i.e. watertight like pathlab's test), checks that Embree finds the same closest
triangle (or the same distance, for hits on a shared edge) and the same occlusion for (almost)
all rays, and times closest-hit (`run(..., query='INTERSECT')`) and occlusion (`'OCCLUDED'`)
queries with the same thread counts: one thread in-process; T threads as T forked processes that
share the built scene, each tracing 1/T of the rays (embreex traces in one thread per call).
pathlab and Embree are timed alternately, --rounds times, and the ratio is taken within each
round; the table gives the medians.

Usage:
  python3 bench/compare_embree.py [--pathlab target/release/pathlab] [--scene FILE]... \
      [--kind camera,diffuse] [--count 1000000] [--threads 1,2] [--runs 5] [--rounds 3] \
      [--build medium] [--pathlab-arg=--fov-y=20]...
Needs `pip install embreex` and numpy; skips with a clear message where embreex is missing.

Dump format (little-endian; written by crates/cli/src/bench_rays.rs): magic `PLRAYS01`, u64
triangle count T, u64 ray count R, f64 scene scale; T x 9 f32 vertices; R x 7 f32 (origin, unit
direction, t_max); R x i32 pathlab's closest triangle (-1: miss); R x f32 its distance; R x u8
pathlab's occlusion answer.
"""
import argparse
import json
import multiprocessing
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

try:
    import numpy as np
    import embreex.mesh_construction as embree_mesh
    import embreex.rtcore as embree_core
    import embreex.rtcore_scene as embree_scene
except ImportError as error:  # pragma: no cover - depends on the machine
    print(f"skipped: Embree comparison needs numpy and embreex (`pip install embreex`): {error}")
    sys.exit(0)

# The Embree scene and rays of the current comparison; forked workers inherit them.
STATE = {}


def read_dump(path):
    data = open(path, "rb").read()
    if data[:8] != b"PLRAYS01":
        raise SystemExit(f"{path}: not a pathlab ray dump")
    triangles, rays = (int(value) for value in np.frombuffer(data, np.uint64, 2, 8))
    scale = float(np.frombuffer(data, np.float64, 1, 24)[0])
    offset = 32
    vertices = np.frombuffer(data, np.float32, triangles * 9, offset).reshape(triangles, 3, 3)
    offset += triangles * 36
    ray_data = np.frombuffer(data, np.float32, rays * 7, offset).reshape(rays, 7)
    offset += rays * 28
    closest = np.frombuffer(data, np.int32, rays, offset)
    offset += rays * 4
    distance = np.frombuffer(data, np.float32, rays, offset)
    offset += rays * 4
    occluded = np.frombuffer(data, np.uint8, rays, offset).astype(bool)
    return {
        "scale": scale,
        "vertices": np.ascontiguousarray(vertices),
        "origins": np.ascontiguousarray(ray_data[:, 0:3]),
        "directions": np.ascontiguousarray(ray_data[:, 3:6]),
        "t_max": np.ascontiguousarray(ray_data[:, 6]),
        "closest": closest,
        "distance": distance,
        "occluded": occluded,
    }


def embree_query(task):
    start, end, query = task
    scene, origins, directions = STATE["scene"], STATE["origins"], STATE["directions"]
    began = time.perf_counter()
    scene.run(origins[start:end], directions[start:end], query=query)
    return time.perf_counter() - began


def embree_rates(pools, threads_list, runs, rays):
    """Median rays per second of closest hit and occlusion for each thread count."""
    rates = {}
    for threads in threads_list:
        for query in ("INTERSECT", "OCCLUDED"):
            samples = []
            for _ in range(runs):
                if threads == 1:
                    began = time.perf_counter()
                    embree_query((0, rays, query))
                else:
                    bounds = [rays * k // threads for k in range(threads + 1)]
                    tasks = [(bounds[k], bounds[k + 1], query) for k in range(threads)]
                    began = time.perf_counter()
                    pools[threads].map(embree_query, tasks)
                samples.append(rays / (time.perf_counter() - began))
            rates[(threads, query)] = statistics.median(samples)
    return rates


def run_pathlab(args, scene, kind, dump=None):
    command = [args.pathlab, "bench-rays", scene, "--kind", kind, "--count", str(args.count),
               "--threads", args.threads, "--runs", str(args.runs), "--json"]
    if args.build:
        command += ["--build", args.build]
    if dump:
        command += ["--dump", dump]
    command += args.pathlab_arg
    result = subprocess.run(command, capture_output=True, text=True, check=True)
    report = json.loads(result.stdout)
    rates = {}
    for entry in report["results"]:
        rates[(entry["threads"], "INTERSECT")] = entry["closest_rays_per_second"]
        rates[(entry["threads"], "OCCLUDED")] = entry["occluded_rays_per_second"]
    return report, rates


def agreement(dump, scene):
    """Fractions of rays on which Embree and pathlab agree."""
    result = scene.run(dump["origins"], dump["directions"], query="INTERSECT", output=1)
    embree_id = result["primID"]
    embree_t = np.where(embree_id >= 0, result["tfar"], np.inf).astype(np.float32)
    ours_id, ours_t = dump["closest"], dump["distance"]
    both_miss = (embree_id < 0) & (ours_id < 0)
    same_triangle = (embree_id == ours_id) | both_miss
    hit_both = (embree_id >= 0) & (ours_id >= 0)
    tolerance = 1e-5 * np.maximum(1.0, np.abs(ours_t))
    # Only rays both hit are compared; the others' distances are infinite on one side or both.
    difference = np.subtract(embree_t, ours_t, out=np.zeros_like(ours_t), where=hit_both)
    same_distance = hit_both & (np.abs(difference) <= tolerance)
    occluded = scene.run(dump["origins"], dump["directions"], query="OCCLUDED") != -1
    rays = len(ours_id)
    return {
        "same_triangle": float(np.mean(same_triangle)),
        "same_triangle_or_distance": float(np.mean(same_triangle | same_distance)),
        "hit_only_pathlab": int(np.sum((ours_id >= 0) & (embree_id < 0))),
        "hit_only_embree": int(np.sum((ours_id < 0) & (embree_id >= 0))),
        "same_occlusion": float(np.mean(occluded == dump["occluded"])),
        "rays": rays,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--pathlab", default=os.path.join(ROOT, "target", "release", "pathlab"))
    parser.add_argument("--scene", action="append", help="scene file (repeatable) [cornell box]")
    parser.add_argument("--kind", default="camera,diffuse")
    parser.add_argument("--count", type=int, default=1_000_000)
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--runs", type=int, default=5, help="timed runs per figure (median)")
    parser.add_argument("--rounds", type=int, default=3, help="alternations of pathlab and Embree")
    parser.add_argument("--build", help="pathlab BVH build preset (bench-rays --build)")
    parser.add_argument("--no-robust", action="store_true", help="Embree's default (non-watertight) mode")
    parser.add_argument("--pathlab-arg", action="append", default=[], help="extra bench-rays argument")
    parser.add_argument("--json", help="also write the results here")
    args = parser.parse_args()
    scenes = args.scene or [os.path.join(ROOT, "assets", "scenes", "cornell-box.toml")]
    threads_list = [int(value) for value in args.threads.split(",")]
    if not os.path.exists(args.pathlab):
        raise SystemExit(f"{args.pathlab} not found: cargo build --release -p pathlab-cli")
    device = embree_core.EmbreeDevice()
    rows, results = [], []
    for scene_path in scenes:
        for kind in args.kind.split(","):
            with tempfile.TemporaryDirectory() as folder:
                dump_path = os.path.join(folder, "rays.bin")
                report, _ = run_pathlab(args, scene_path, kind, dump=dump_path)
                dump = read_dump(dump_path)
            began = time.perf_counter()
            scene = embree_scene.EmbreeScene(device, robust=not args.no_robust)
            embree_mesh.TriangleMesh(scene, dump["vertices"])
            scene.run(dump["origins"][:1], dump["directions"][:1], query="INTERSECT")  # commits
            embree_build = time.perf_counter() - began
            check = agreement(dump, scene)
            STATE.update(scene=scene, origins=dump["origins"], directions=dump["directions"])
            rays = len(dump["closest"])
            context = multiprocessing.get_context("fork")
            pools = {threads: context.Pool(threads) for threads in threads_list if threads > 1}
            for threads, pool in pools.items():  # start the workers before timing
                pool.map(embree_query, [(0, min(rays, 1000), "INTERSECT")] * threads)
            rounds = []
            for _ in range(args.rounds):
                _, ours = run_pathlab(args, scene_path, kind)
                theirs = embree_rates(pools, threads_list, args.runs, rays)
                rounds.append((ours, theirs))
            for pool in pools.values():
                pool.close()
            for threads in threads_list:
                for query, label in (("INTERSECT", "closest"), ("OCCLUDED", "occlusion")):
                    ours = statistics.median(r[0][(threads, query)] for r in rounds)
                    theirs = statistics.median(r[1][(threads, query)] for r in rounds)
                    ratio = statistics.median(r[0][(threads, query)] / r[1][(threads, query)] for r in rounds)
                    rows.append((os.path.basename(scene_path), report["triangles"], kind, label, threads,
                                 ours / 1e6, theirs / 1e6, ratio))
            results.append({"scene": scene_path, "kind": kind, "triangles": report["triangles"],
                            "rays": rays, "pathlab_build_seconds": report["build_seconds"],
                            "embree_build_seconds": embree_build, "agreement": check,
                            "rounds": [{f"{t}-{q}": [r[0][(t, q)], r[1][(t, q)]] for t in threads_list
                                        for q in ("INTERSECT", "OCCLUDED")} for r in rounds]})
            print(f"{os.path.basename(scene_path)} ({report['triangles']} triangles), {rays} {kind} rays: "
                  f"build pathlab {report['build_seconds']:.3f} s, Embree {embree_build:.3f} s; "
                  f"agreement: same triangle {check['same_triangle']:.6f}, same triangle or distance "
                  f"{check['same_triangle_or_distance']:.6f} (hit only by pathlab {check['hit_only_pathlab']}, "
                  f"only by Embree {check['hit_only_embree']}), same occlusion {check['same_occlusion']:.6f}",
                  flush=True)
    print()
    print(f"median of {args.runs} runs per figure, {args.rounds} alternating rounds; Embree "
          f"{'default' if args.no_robust else 'robust'} mode, load average {os.getloadavg()[0]:.2f}")
    print("| scene | triangles | rays | query | threads | pathlab M rays/s | Embree M rays/s | pathlab / Embree |")
    print("|---|---|---|---|---|---|---|---|")
    for scene, triangles, kind, label, threads, ours, theirs, ratio in rows:
        print(f"| {scene} | {triangles} | {kind} | {label} | {threads} | {ours:.2f} | {theirs:.2f} | {ratio:.2f} |")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"rows": rows, "results": results}, out, indent=1)


if __name__ == "__main__":
    main()
