#!/usr/bin/env python3
"""Side-by-side speed and convergence of pathlab and Mitsuba 3 on the bundled Cornell box.

Both render the same scene (256x256, box filter, path tracing with max depth 8, Russian roulette
from depth 5, power-heuristic MIS, independent sampling) and are timed in the same run on the same
machine. Each renderer's error is measured against its own converged reference, so that a
mirrored image convention or a different pixel filter cannot bias the comparison; the two
references are also compared with each other as a check that the scenes match.

Usage: python3 bench/compare_mitsuba.py [--variant llvm_ad_rgb] [--spp 16,64,256] [--reference-spp 4096] [--rounds 8]
       python3 bench/compare_mitsuba.py --samplers [--variant llvm_ad_rgb] [--spp 64] [--runs 2] [--threads 2]
       ... [--pathlab-arg=--integrator=reference]...   (extra `pathlab render` arguments, every render)

With --rounds N it then alternates the two renderers N times at the last sample count (M P M P
... M) and takes each pathlab run against the mean of the Mitsuba runs on either side: one run
of each, as above, can meet two different phases of a shared machine's speed.

With --samplers it compares the samplers instead, at one sample count: pathlab's independent,
stratified (default replicas) and sobol (1, 2, 4 and 8 replicas) against Mitsuba's independent, stratified and
multijitter, each run --runs times with seeds of its own; it prints MSE against the renderer's
own converged reference (low-discrepancy samples at --reference-spp), seconds, efficiency
1 / (MSE x seconds) with the spread over the runs, and pathlab's estimated over true RMSE.

Needs `pip install mitsuba` (and Debian's libllvm19 for the llvm variant); skips with a clear
message where Mitsuba is missing. Writes its table to stdout.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE_DIR = os.path.join(ROOT, "assets", "scenes")
WIDTH = HEIGHT = 256


def parse_cornell():
    """Materials and faces of the bundled OBJ, grouped by material (Mitsuba takes one BSDF per shape)."""
    materials, current = {}, None
    for line in open(os.path.join(SCENE_DIR, "CornellBox-Original.mtl")):
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0] == "newmtl":
            current = words[1]
            materials[current] = {"Kd": [0, 0, 0], "Ke": [0, 0, 0]}
        elif words[0] in ("Kd", "Ke"):
            materials[current][words[0]] = [float(v) for v in words[1:4]]
    positions, groups, material = [], {}, None
    for line in open(os.path.join(SCENE_DIR, "CornellBox-Original.obj")):
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0] == "v":
            positions.append([float(v) for v in words[1:4]])
        elif words[0] == "usemtl":
            material = words[1]
        elif words[0] == "f":
            indices = [int(w.split("/")[0]) for w in words[1:]]
            indices = [i - 1 if i > 0 else len(positions) + i for i in indices]
            groups.setdefault(material, []).append([positions[i] for i in indices])
    return materials, groups


def mitsuba_scene(mi, materials, groups, folder, sampler="independent", sample_count=1):
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 8, "rr_depth": 5},
        "sensor": {
            "type": "perspective",
            "fov": 40,
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 1, 3.4], target=[0, 1, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": WIDTH, "height": HEIGHT, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": sampler, "sample_count": sample_count},
        },
    }
    for name, faces in groups.items():
        path = os.path.join(folder, f"{name}.obj")
        with open(path, "w") as obj:
            count = 0
            for face in faces:
                for vertex in face:
                    obj.write("v %r %r %r\n" % tuple(vertex))
                obj.write("f " + " ".join(str(count + k + 1) for k in range(len(face))) + "\n")
                count += len(face)
        shape = {"type": "obj", "filename": path, "face_normals": True,
                 "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": materials[name]["Kd"]}}}}
        if any(materials[name]["Ke"]):
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": materials[name]["Ke"]}}
        scene[name] = shape
    return mi.load_dict(scene)


def render_mitsuba(mi, scene, spp, seed):
    start = time.perf_counter()
    image = mi.render(scene, spp=spp, seed=seed)
    array = np.array(image)[:, :, :3]
    return array, time.perf_counter() - start


def render_pathlab(binary, spp, seed, folder, mi, extra=(), with_stats=False):
    """Renders with pathlab; returns the image and the render time pathlab measured itself
    (excluding scene loading, as the Mitsuba timing excludes `load_dict`), and its stats JSON
    when `with_stats`."""
    out = os.path.join(folder, f"pathlab-{spp}-{seed}")
    command = [binary, "render", os.path.join(SCENE_DIR, "cornell-box.toml"), "--spp", str(spp), "--seed", str(seed),
               "--max-depth", "8", "--direct", "mis", "--heuristic", "power", "--rr", "throughput", "--rr-depth", "5",
               "--out", out + ".exr", "--stats-json", out + ".json", *extra]
    finished = subprocess.run(command, capture_output=True, text=True)
    if finished.returncode != 0:
        raise SystemExit(f"pathlab render failed ({' '.join(command)}):\n{finished.stderr.strip()}")
    stats = json.load(open(out + ".json"))
    image = np.array(mi.Bitmap(out + ".exr"))[:, :, :3]
    if with_stats:
        return image, stats["render_seconds"], stats
    return image, stats["render_seconds"]


def spread(values):
    """Mean and half the range of `values`, as `mean ± half-range`."""
    values = np.asarray(values, dtype=np.float64)
    return f"{values.mean():.3g} ± {(values.max() - values.min()) / 2:.2g}"


def compare_samplers(mi, args):
    """The --samplers table: error, time and efficiency of each sampler of both renderers."""
    spp = int(args.spp.split(",")[-1])
    threads = ["--threads", str(args.threads)]
    materials, groups = parse_cornell()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        # Each renderer against its own converged reference, by its best unbiased sampler.
        reference_scene = mitsuba_scene(mi, materials, groups, folder, "multijitter", args.reference_spp)
        render_mitsuba(mi, reference_scene, 1, 0)
        mitsuba_reference, _ = render_mitsuba(mi, reference_scene, args.reference_spp, 999)
        pathlab_reference, _, reference_stats = render_pathlab(
            args.pathlab, args.reference_spp, 999, folder, mi, ["--sampler", "sobol", *threads, *args.pathlab_arg],
            with_stats=True)
        reference_mse = (reference_stats["estimated_rmse"] or 0.0) ** 2
        agreement = min(rmse(mitsuba_reference, pathlab_reference), rmse(mitsuba_reference[:, ::-1], pathlab_reference))
        print(f"references ({args.reference_spp} spp, Mitsuba multijitter, pathlab sobol): mean radiance Mitsuba "
              f"{mitsuba_reference.mean():.5f}, pathlab {pathlab_reference.mean():.5f}, RMSE between them "
              f"{agreement:.4e}; pathlab reference's estimated RMSE {reference_mse ** 0.5:.3e}")
        for sampler in ("independent", "stratified", "multijitter"):
            scene = mitsuba_scene(mi, materials, groups, folder, sampler, spp)
            render_mitsuba(mi, scene, spp, 0)  # warm-up: kernels compiled for this sampler
            runs = []
            for run in range(args.runs):
                image, seconds = render_mitsuba(mi, scene, spp, 1 + run)
                runs.append((rmse(image, mitsuba_reference) ** 2, seconds, None))
            rows.append((f"Mitsuba 3 {args.variant} `{sampler}`", runs))
        # Sobol points with 1 to 8 replicas: what the replicas cost in error.
        pathlab_samplers = [("independent", None), ("stratified", None)] + [("sobol", k) for k in (1, 2, 4, 8)]
        for sampler, replicas in pathlab_samplers:
            extra = ["--sampler", sampler, *threads, *args.pathlab_arg] + (
                [] if replicas is None else ["--replicas", str(replicas)])
            runs = []
            for run in range(args.runs):
                image, seconds, stats = render_pathlab(args.pathlab, spp, 1 + run, folder, mi, extra, with_stats=True)
                mse = rmse(image, pathlab_reference) ** 2
                estimated = stats["estimated_rmse"]
                ratio = estimated / max(mse - reference_mse, 1e-30) ** 0.5 if estimated is not None else None
                runs.append((mse, seconds, (ratio, stats["error_estimate"])))
            label = f"pathlab `{sampler}`" + ("" if replicas is None else f", replicas {replicas}")
            rows.append((label, runs))
    print(f"\nCornell box {WIDTH}x{HEIGHT}, max depth 8, MIS power, {spp} spp, {args.threads} threads (pathlab; "
          f"Mitsuba's LLVM backend uses its own thread pool), {args.runs} runs each (mean ± half the range)\n")
    print("| renderer, sampler | MSE | seconds | efficiency 1/(MSE s) | pathlab estimated / true RMSE (estimate) |")
    print("|---|---|---|---|---|")
    for label, runs in rows:
        mse = [run[0] for run in runs]
        seconds = [run[1] for run in runs]
        efficiency = [1.0 / (m * t) for m, t, _ in runs]
        ratios = [run[2] for run in runs if run[2] is not None]
        ratio = "-" if not ratios else (", ".join("-" if r is None else f"{r:.2f}" for r, _ in ratios)
                                        + f" ({ratios[0][1]})")
        print(f"| {label} | {spread(mse)} | {spread(seconds)} | {spread(efficiency)} | {ratio} |")
    return 0


def rmse(image, reference):
    return float(np.sqrt(np.mean((image.astype(np.float64) - reference) ** 2)))


def time_to_reach(curve, target):
    """Time at which a (seconds, rmse) curve reaches `target`, interpolated in log-log space."""
    for (t0, e0), (t1, e1) in zip(curve, curve[1:]):
        if e1 <= target <= e0:
            fraction = (np.log(target) - np.log(e0)) / (np.log(e1) - np.log(e0))
            return float(np.exp(np.log(t0) + fraction * (np.log(t1) - np.log(t0))))
    if curve and curve[0][1] <= target:
        return curve[0][0] * (curve[0][1] / target) ** 2
    # Beyond the last point: extrapolate with the Monte Carlo rate, error ~ time^-1/2.
    last_time, last_error = curve[-1]
    return last_time * (last_error / target) ** 2


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variant", default="llvm_ad_rgb")
    parser.add_argument("--spp", default="16,64,256")
    parser.add_argument("--reference-spp", type=int, default=4096)
    parser.add_argument("--pathlab", default=os.path.join(ROOT, "target", "release", "pathlab"))
    parser.add_argument("--samplers", action="store_true", help="compare the samplers at the last --spp")
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=1,
                        help="with more than 1: that many rounds of Mitsuba and pathlab alternated at the last --spp, "
                             "with the median and range of the ratios")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--pathlab-arg", action="append", default=[],
                        help="extra `pathlab render` argument for every render, e.g. --pathlab-arg=--integrator=reference")
    args = parser.parse_args()
    try:
        import mitsuba as mi
        mi.set_variant(args.variant)
    except Exception as error:  # ImportError, or a variant that cannot load (e.g. no libLLVM)
        print(f"skipped: Mitsuba 3 variant {args.variant} is not available here ({error}); "
              "install it with `pip install mitsuba` (llvm variants also need Debian's libllvm19)")
        return 0
    if not os.path.exists(args.pathlab):
        raise SystemExit(f"{args.pathlab} not found: build it with `cargo build --release -p pathlab-cli`")
    if args.samplers:
        return compare_samplers(mi, args)
    spp_list = [int(value) for value in args.spp.split(",")]
    materials, groups = parse_cornell()
    with tempfile.TemporaryDirectory() as folder:
        scene = mitsuba_scene(mi, materials, groups, folder)
        render_mitsuba(mi, scene, 1, 0)  # warm-up: the llvm variant compiles its kernels here
        mitsuba_reference, _ = render_mitsuba(mi, scene, args.reference_spp, 999)
        pathlab_reference, _ = render_pathlab(args.pathlab, args.reference_spp, 999, folder, mi, args.pathlab_arg)
        # Sanity: the two renderers must agree on the converged image (possibly mirrored in x).
        agreement = min(rmse(mitsuba_reference, pathlab_reference), rmse(mitsuba_reference[:, ::-1], pathlab_reference))
        print(f"references ({args.reference_spp} spp): mean radiance Mitsuba {mitsuba_reference.mean():.5f}, "
              f"pathlab {pathlab_reference.mean():.5f}, RMSE between them {agreement:.4e}")
        rows, curves = [], {"mitsuba": [], "pathlab": []}
        for spp in spp_list:
            for name in ("mitsuba", "pathlab"):
                if name == "mitsuba":
                    image, seconds = render_mitsuba(mi, scene, spp, 1)
                    error = rmse(image, mitsuba_reference)
                else:
                    image, seconds = render_pathlab(args.pathlab, spp, 1, folder, mi, args.pathlab_arg)
                    error = rmse(image, pathlab_reference)
                curves[name].append((seconds, error))
                rows.append((name, spp, seconds, spp * WIDTH * HEIGHT / seconds, error))
        print(f"\n| renderer | spp | seconds | samples/s | RMSE vs own reference |\n|---|---|---|---|---|")
        for name, spp, seconds, rate, error in rows:
            label = f"Mitsuba 3 {args.variant}" if name == "mitsuba" else "pathlab"
            print(f"| {label} | {spp} | {seconds:.3f} | {rate / 1e6:.3f} M | {error:.4e} |")
        target = curves["mitsuba"][-1][1]
        mitsuba_time = curves["mitsuba"][-1][0]
        pathlab_time = time_to_reach(curves["pathlab"], target)
        rate_ratio = (rows[-1][3] / rows[-2][3])
        print(f"\nsamples per second, pathlab / Mitsuba at {spp_list[-1]} spp: {rate_ratio:.3f}")
        print(f"time to Mitsuba's RMSE at {spp_list[-1]} spp ({target:.4e}): Mitsuba {mitsuba_time:.3f} s, "
              f"pathlab {pathlab_time:.3f} s, ratio {pathlab_time / mitsuba_time:.3f}")
        if args.rounds > 1:
            bracketed_rounds(mi, scene, args, spp_list[-1], folder, mitsuba_reference, pathlab_reference)
    return 0


def bracketed_rounds(mi, scene, args, spp, folder, mitsuba_reference, pathlab_reference):
    """--rounds: Mitsuba and pathlab alternated at `spp` (M P M P ... M), each pathlab run against
    the mean time of the Mitsuba runs on either side, so that a drift of the machine's speed that
    is slow against one round cancels out; prints each round and the median and range of the speed
    and efficiency ratios. Both renderers use the same seed every run, so each one's error is the
    same every round and only the times differ."""
    image, seconds = render_mitsuba(mi, scene, spp, 1)
    mitsuba_times, pathlab_times = [seconds], []
    mitsuba_mse = rmse(image, mitsuba_reference) ** 2
    for _ in range(args.rounds):
        image, seconds = render_pathlab(args.pathlab, spp, 1, folder, mi, args.pathlab_arg)
        pathlab_times.append(seconds)
        pathlab_mse = rmse(image, pathlab_reference) ** 2
        image, seconds = render_mitsuba(mi, scene, spp, 1)
        mitsuba_times.append(seconds)
    speed, efficiency = [], []
    print(f"\n{args.rounds} rounds at {spp} spp, Mitsuba and pathlab alternated (M P M ... P M):")
    for index, pathlab_seconds in enumerate(pathlab_times):
        mitsuba_seconds = (mitsuba_times[index] + mitsuba_times[index + 1]) / 2
        speed.append(mitsuba_seconds / pathlab_seconds)
        efficiency.append((mitsuba_mse * mitsuba_seconds) / (pathlab_mse * pathlab_seconds))
        print(f"round {index + 1}: Mitsuba {mitsuba_times[index]:.3f} s and {mitsuba_times[index + 1]:.3f} s, "
              f"pathlab {pathlab_seconds:.3f} s: samples per second {speed[-1]:.3f}, efficiency {efficiency[-1]:.3f}")
    for name, ratios in (("samples per second", speed), ("efficiency 1/(MSE s)", efficiency)):
        print(f"{name}, pathlab / Mitsuba: median {np.median(ratios):.3f}, range {min(ratios):.3f} to "
              f"{max(ratios):.3f} ({args.rounds} rounds)")


if __name__ == "__main__":
    sys.exit(main())
