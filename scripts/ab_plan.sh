#!/usr/bin/env bash
# Before/after of two tapom binaries on the same plans, run by run: for every scene, planner
# and seed, binary A then binary B (`tapom plan --json`, one core), so that the VM's slow and
# fast phases fall on both alike. Prints a markdown table: success, median `time_s` of each,
# the median of the per-run ratios B / A, and the median collision checks of each (equal
# checks seed by seed mean the two searches were the same).
#
#   scripts/ab_plan.sh A_BINARY B_BINARY [SCENE ...]
#
# Environment: PLANNERS (default "rrt-connect tapom"), SEEDS (default "0 1 2 3 4"),
# LIMIT (time limit per run, default 20), CORE (default 0).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 A_BINARY B_BINARY [SCENE ...]" >&2
  exit 2
fi
a=$1
b=$2
shift 2
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=(bt pd ci rescue ra real_shelf slot_h30 slot_h20 slot_h15 slot window)
fi
cd "$(dirname "$0")/.."
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for sc in "${scenes[@]}"; do
  for planner in ${PLANNERS:-rrt-connect tapom}; do
    for seed in ${SEEDS:-0 1 2 3 4}; do
      for side in A B; do
        bin=$a
        [ "$side" = B ] && bin=$b
        json=$(taskset -c "${CORE:-0}" "$bin" plan "scenes/$sc.toml" --planner "$planner" \
          --seed "$seed" --time-limit "${LIMIT:-20}" --json 2>/dev/null | tr -d '\n' || true)
        echo "$sc $planner $seed $side $json" >>"$out"
      done
    done
  done
done
python3 - "$out" <<'EOF'
import collections, json, statistics as st, sys
runs = collections.defaultdict(dict)
for line in open(sys.argv[1]):
    sc, planner, seed, side, js = (line.rstrip('\n') + ' ').split(' ', 4)
    try:
        d = json.loads(js)
        runs[(sc, planner)].setdefault(side, []).append(
            (d.get('success') is True, float(d['time_s']), int(d.get('collision_checks') or 0)))
    except (ValueError, KeyError):
        runs[(sc, planner)].setdefault(side, []).append((False, float('nan'), 0))
print('| scene | planner | solved A -> B | median time A (s) | median time B (s) | median of ratios B / A | checks A -> B (median) |')
print('|---|---|---|---|---|---|---|')
ratios = []
for (sc, planner), v in runs.items():
    A, B = v.get('A', []), v.get('B', [])
    r = [y[1] / x[1] for x, y in zip(A, B) if x[1] > 0 and x[1] == x[1] and y[1] == y[1]]
    ratios += r
    med = lambda xs: st.median(xs) if xs else float('nan')
    print(f"| {sc} | {planner} | {sum(x[0] for x in A)}/{len(A)} -> {sum(y[0] for y in B)}/{len(B)} "
          f"| {med([x[1] for x in A]):.4f} | {med([y[1] for y in B]):.4f} | {med(r):.2f} "
          f"| {med([x[2] for x in A]):.0f} -> {med([y[2] for y in B]):.0f} |")
if ratios:
    print()
    print(f"all {len(ratios)} runs: median ratio B / A {st.median(ratios):.3f}, mean {st.mean(ratios):.3f}")
EOF
