#!/usr/bin/env python3
"""The viewer's accumulation speed against `pathlab render`'s on the same settings.

The viewer renders with the same renderer and settings as `pathlab render`, beside a window that
it redraws; its goal is at least 0.9 of the command line's samples per second. On a shared
virtual machine the speed drifts by more than that between runs, so this script alternates the
two (C V C V C ..., one viewer run a round) and takes each viewer run over the mean of the two
command-line runs beside it, then the median and the range of those ratios over the rounds.

Each command-line run is `PATHLAB render SCENE --spp N --out TEMP.exr`, its figure the
`M samples/s` it prints. Each viewer run is `VIEWER SCENE --spp N --log-fps`, its figure the
wall-time rate of the line it prints when the target is reached ("reached N spp: ..."); the
script then closes the window. The viewer needs a display: under Xvfb, `Xvfb :99 &` and
`DISPLAY=:99`. Its saved settings are kept out of the way (a fresh XDG_DATA_HOME per run).

Each round also gives the viewer's rate after its first progress line (about a second in, once
the window is up), over the same command-line mean: the accumulation without the window's
start (lavapipe compiling its pipelines and drawing the first frames beside the first passes).
It comes from the progress lines' cumulative figures, the samples (spp times the pixels) and
their wall-time rate, against the target's line.

Two builds of the viewer (`--viewer A --viewer B`) take turns within each round (C A C B C ...),
so that both meet the same phases of a noisy machine.

Usage:
  python3 bench/viewer_ratio.py --viewer target/release/pathlab-viewer [--viewer OTHER] \
      --pathlab target/release/pathlab [--rounds 4] [--spp 256] [--scene S] [--timeout 120]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time


def cli_rate(pathlab, scene, spp, folder):
    """One `pathlab render` run's M samples per second."""
    command = [pathlab, "render", scene, "--spp", str(spp), "--out", os.path.join(folder, "render.exr")]
    finished = subprocess.run(command, capture_output=True, text=True)
    if finished.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{finished.stderr.strip()}")
    found = re.search(r"([0-9.]+) M samples/s", finished.stdout + finished.stderr)
    if not found:
        raise SystemExit(f"no 'M samples/s' in the output of {' '.join(command)}")
    return float(found.group(1))


def viewer_rate(viewer, scene, spp, timeout):
    """One viewer run's M samples per second of wall time up to its target, and from its first
    progress line with samples to its target (None if it printed none before the target)."""
    command = [viewer, scene, "--spp", str(spp), "--log-fps"]
    with tempfile.TemporaryDirectory() as data, tempfile.TemporaryDirectory() as runtime:
        os.chmod(runtime, 0o700)
        env = dict(os.environ, XDG_DATA_HOME=data, XDG_RUNTIME_DIR=runtime)
        process = subprocess.Popen(command, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env)
        deadline = time.monotonic() + timeout
        rate, lines, first, steady = None, [], None, None
        try:
            for line in process.stderr:
                lines.append(line.rstrip())
                progress = re.search(r" (\d+) spp, .* ([0-9.]+) M samples/s of wall time", line)
                if first is None and progress and int(progress.group(1)) > 0:
                    first = (int(progress.group(1)), float(progress.group(2)))
                found = re.search(r"reached \d+ spp: (\d+) samples in ([0-9.]+) s of wall time \(([0-9.]+) M samples/s\), ",
                                  line)
                if found:
                    rate = float(found.group(3))
                    samples, wall = int(found.group(1)), float(found.group(2))
                    if first is not None and first[0] < spp:
                        first_samples = first[0] * samples / spp
                        first_wall = first_samples / (first[1] * 1e6)
                        steady = (samples - first_samples) / (wall - first_wall) / 1e6
                    break
                if time.monotonic() > deadline:
                    break
        finally:
            process.terminate()
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    if rate is None:
        tail = "\n".join(lines[-10:])
        raise SystemExit(f"{' '.join(command)} did not report reaching {spp} spp within {timeout} s "
                         f"(exit {process.returncode}); its last lines:\n{tail}")
    return rate, steady


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--viewer", required=True, action="append",
                        help="the pathlab-viewer binary (twice: two builds in turn)")
    parser.add_argument("--pathlab", required=True, help="the pathlab binary")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--spp", type=int, default=256, help="samples per pixel of every run")
    parser.add_argument("--scene", default="assets/scenes/cornell-box.toml")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds a viewer run may take")
    args = parser.parse_args()
    if args.rounds < 1 or args.spp < 1:
        parser.error("--rounds and --spp must be at least 1")
    if len(args.viewer) > 2:
        parser.error("--viewer: one build, or two to compare")
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise SystemExit("the viewer needs a display: start `Xvfb :99 &` and set DISPLAY=:99")
    ratios = {viewer: ([], []) for viewer in args.viewer}
    with tempfile.TemporaryDirectory() as folder:
        before = cli_rate(args.pathlab, args.scene, args.spp, folder)
        for round_index in range(args.rounds):
            for viewer in args.viewer:
                measured, steady = viewer_rate(viewer, args.scene, args.spp, args.timeout)
                after = cli_rate(args.pathlab, args.scene, args.spp, folder)
                whole, after_start = ratios[viewer]
                whole.append(2 * measured / (before + after))
                name = f" {viewer}" if len(args.viewer) > 1 else ""
                line = (f"round {round_index + 1}{name}: render {before:.3f}, viewer {measured:.3f}, "
                        f"render {after:.3f} M samples/s: viewer / render {whole[-1]:.3f}")
                if steady is not None:
                    after_start.append(2 * steady / (before + after))
                    line += f"; after the first second {steady:.3f} M samples/s, {after_start[-1]:.3f}"
                print(line, file=sys.stderr)
                before = after
    print(f"{args.scene} at {args.spp} spp, {args.rounds} rounds of render, viewer, render")
    for viewer, (whole, after_start) in ratios.items():
        name = f"{viewer}: " if len(args.viewer) > 1 else ""
        print(f"{name}viewer / render: median {statistics.median(whole):.3f}, "
              f"range {min(whole):.3f} to {max(whole):.3f}")
        if after_start:
            print(f"{name}after the viewer's first second, {len(after_start)} rounds: median "
                  f"{statistics.median(after_start):.3f}, range {min(after_start):.3f} to {max(after_start):.3f}")


if __name__ == "__main__":
    try:
        main()
    except OSError as error:
        raise SystemExit(f"{sys.argv[0]}: cannot run {error.filename}: {error.strerror}")
