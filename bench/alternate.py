#!/usr/bin/env python3
"""Which of two pathlab builds renders faster, measured on a machine whose speed drifts.

On a shared virtual machine the speed of one build can change by 20 % between two runs a minute
apart, more than most changes are worth. This script brackets every run of build B between two
runs of build A (A B A, one round), takes B's samples per second over the mean of its two
neighbours, and reports the median and the range of those ratios over the rounds: a drift that
is slow against one round cancels out, and the range says how far to trust the median.

Each run is `BINARY bench SCENE --runs 1` with the given options (`pathlab bench --help`).

Usage:
  python3 bench/alternate.py A B [--rounds 10] [--scene assets/scenes/cornell-box.toml] \
      [--bench-arg=--spp=8 --bench-arg=--threads=2 ...]
Defaults: 10 rounds, the Cornell box, `--max-depth 8 --spp 8 --threads 2` unless --bench-arg is
given (then only those).
"""
import argparse
import re
import statistics
import subprocess
import sys

DEFAULT_ARGS = ["--max-depth", "8", "--spp", "8", "--threads", "2"]


def samples_per_second(binary, scene, bench_args):
    """One `pathlab bench` run's M samples per second."""
    command = [binary, "bench", scene, "--runs", "1", *bench_args]
    finished = subprocess.run(command, capture_output=True, text=True)
    if finished.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{finished.stderr.strip()}")
    found = re.search(r"([0-9.]+) M samples/s", finished.stdout)
    if not found:
        raise SystemExit(f"no 'M samples/s' in the output of {' '.join(command)}:\n{finished.stdout}")
    return float(found.group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a", help="the build to compare against (a pathlab binary)")
    parser.add_argument("b", help="the build being measured")
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--scene", default="assets/scenes/cornell-box.toml")
    parser.add_argument("--bench-arg", action="append", default=[], help="an option for `pathlab bench` (repeat)")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    bench_args = args.bench_arg or DEFAULT_ARGS
    ratios, rates_a, rates_b = [], [], []
    for round_index in range(args.rounds):
        before = samples_per_second(args.a, args.scene, bench_args)
        measured = samples_per_second(args.b, args.scene, bench_args)
        after = samples_per_second(args.a, args.scene, bench_args)
        rates_a += [before, after]
        rates_b.append(measured)
        ratios.append(2 * measured / (before + after))
        print(f"round {round_index + 1}: A {before:.3f}, B {measured:.3f}, A {after:.3f} M samples/s: "
              f"B / A {ratios[-1]:.4f}", file=sys.stderr)
    print(f"{args.scene} ({' '.join(bench_args)}), {args.rounds} rounds of A B A")
    print(f"A {args.a}: median {statistics.median(rates_a):.3f} M samples/s")
    print(f"B {args.b}: median {statistics.median(rates_b):.3f} M samples/s")
    print(f"B / A: median {statistics.median(ratios):.4f}, range {min(ratios):.4f} to {max(ratios):.4f}")


if __name__ == "__main__":
    try:
        main()
    except OSError as error:
        raise SystemExit(f"{sys.argv[0]}: cannot run {error.filename}: {error.strerror}")
