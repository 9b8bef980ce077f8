#!/bin/sh
# Samples per second against triangle count (10^2 .. 10^6, bench/make_mesh.py's family: a
# displaced cube-sphere in a Cornell-box-like room with a ceiling light) and thread count (1, 2),
# plus load time per size. `pathlab bench` with --max-depth 8 --direct mis --heuristic power.
#
# Usage: sh bench/scaling.sh [PATHLAB] [MESH_DIR]   (defaults: target/release/pathlab, target/bench-mesh)
# Env: SPP (default 4), RUNS (default 5), SIZES (default "100 1000 10000 100000 1000000").
# Prints one Markdown row per size: triangles, load seconds, samples/s at 1 and 2 threads, and
# the load average before the row.
set -eu
PATHLAB=${1:-target/release/pathlab}
MESH_DIR=${2:-target/bench-mesh}
SPP=${SPP:-4}
RUNS=${RUNS:-5}
SIZES=${SIZES:-"100 1000 10000 100000 1000000"}
HERE=$(dirname "$0")
echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $PATHLAB, --spp $SPP --runs $RUNS (median), 256x256, --max-depth 8 --direct mis --heuristic power"
echo "| triangles | load s (parse + scene + BVH) | M samples/s, 1 thread | M samples/s, 2 threads | 2 / 1 | load average |"
echo "|---|---|---|---|---|---|"
for size in $SIZES; do
    [ -f "$MESH_DIR/mesh-$size.toml" ] || python3 "$HERE/make_mesh.py" --triangles "$size" --out-dir "$MESH_DIR" >/dev/null
    load=$(cut -d' ' -f1 /proc/loadavg)
    seconds=$("$PATHLAB" bench-load "$MESH_DIR/mesh-$size.obj" --runs 3 --json | python3 -c 'import json,sys; r=json.load(sys.stdin); print("%.3f" % r["load_seconds"])')
    rate() {
        "$PATHLAB" bench "$MESH_DIR/mesh-$size.toml" --max-depth 8 --direct mis --heuristic power \
            --spp "$SPP" --runs "$RUNS" --threads "$1" --json 2>/dev/null |
            python3 -c 'import json,sys; r=json.load(sys.stdin); print(r["triangles"], "%.3f" % (r["median_samples_per_second"] / 1e6))'
    }
    one=$(rate 1)
    two=$(rate 2)
    triangles=${one% *}
    r1=${one#* }
    r2=${two#* }
    ratio=$(python3 -c "print(f'{$r2/$r1:.2f}')")
    echo "| $triangles | $seconds | $r1 | $r2 | $ratio | $load |"
done
