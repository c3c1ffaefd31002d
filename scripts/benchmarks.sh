#!/usr/bin/env bash
# Regenerates the numbers and the plot in BENCHMARKS.md: the paper's scenes, every planner,
# the ablations and a sweep of the path-score weights, then `bench merge` into one summary.
# Copies bench-out/paper/all/summary.md and plots/all.png to benchmarks/ (committed, so the
# document's images and tables match) and rewrites BENCHMARKS.md's measured tables
# (scripts/benchmarks_table.py), the issue-14 table of TAPOM beside RRT-Connect included.
# Takes about 20 minutes on 2 cores with LIMIT=10 (most of it RRT-Connect and the single-tree
# baselines failing on the hard scenes).
#
#   scripts/benchmarks.sh            # defaults below; override with environment variables
#   LIMIT=60 TRIALS=10 JOBS=1 scripts/benchmarks.sh
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-2}"              # parallel runs; more than the free cores inflates times
LIMIT="${LIMIT:-10}"           # seconds per run
TRIALS="${TRIALS:-20}"         # TAPOM, its ablations and RRT-Connect (issue 14: 20 seeds)
BASE_TRIALS="${BASE_TRIALS:-2}" # the baselines that rarely solve (each failure costs LIMIT)
SWEEP_TRIALS="${SWEEP_TRIALS:-3}"
OUT="${OUT:-bench-out/paper}"
SCENES=(scenes/bt.toml scenes/pd.toml scenes/ci.toml scenes/rescue.toml scenes/ra.toml
        scenes/real_shelf.toml scenes/slot_h30.toml scenes/slot_h20.toml scenes/slot_h15.toml
        scenes/slot.toml scenes/deep_hole.toml scenes/double_wall.toml scenes/compartment.toml)
SWEEP_SCENES=(scenes/pd.toml scenes/ra.toml scenes/bt.toml)

cargo build --release --no-default-features
TAPOM="${CARGO_TARGET_DIR:-target}/release/tapom"
common=(--time-limit "$LIMIT" --jobs "$JOBS")

"$TAPOM" bench "${SCENES[@]}" --planners tapom,tapom-no-prioritize,tapom-no-highlevel,rrt-connect \
  --trials "$TRIALS" "${common[@]}" --out "$OUT/main"
"$TAPOM" bench "${SCENES[@]}" --planners rrt,prm,lazy-prm,est,rrt-star \
  --trials "$BASE_TRIALS" "${common[@]}" --out "$OUT/baselines"
"$TAPOM" bench merge "$OUT/main" "$OUT/baselines" --out "$OUT/all"
# path-score weights: one parameter at a time around the defaults (alpha 1, beta 2, gamma 3)
"$TAPOM" bench "${SWEEP_SCENES[@]}" --planners tapom --trials "$SWEEP_TRIALS" "${common[@]}" \
  --sweep alpha=0,1,4 --out "$OUT/sweep_alpha"
"$TAPOM" bench "${SWEEP_SCENES[@]}" --planners tapom --trials "$SWEEP_TRIALS" "${common[@]}" \
  --sweep beta=0,2,6 --out "$OUT/sweep_beta"
"$TAPOM" bench "${SWEEP_SCENES[@]}" --planners tapom --trials "$SWEEP_TRIALS" "${common[@]}" \
  --sweep gamma=1,3,6 --out "$OUT/sweep_gamma"

mkdir -p benchmarks
cp "$OUT/all/summary.md" benchmarks/summary.md
cp "$OUT/all/plots/all.png" benchmarks/all.png
for p in alpha beta gamma; do
  cp "$OUT/sweep_$p/summary.md" "benchmarks/sweep_$p.md"
done
python3 scripts/benchmarks_table.py "$OUT"
echo "benchmarks/ and BENCHMARKS.md updated from $OUT"
