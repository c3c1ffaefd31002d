#!/usr/bin/env bash
# Before/after of two tapom binaries as whole `tapom bench` runs: A, B, A, B, ... (ROUNDS
# times each), so that the VM's slow and fast phases fall on both alike, then one run of the
# baseline planner with binary B on the same scenes. Prints a markdown table per scene:
# success, median and p90 (failures at the limit) of every run, the routes of B's first run
# (probe / keyframes / direct) and the median ratio of each B run to the baseline.
# ab_plan.sh compares single `tapom plan` runs seed by seed; this one compares what
# `tapom bench` reports (its jobs, its limit, its failures at the limit).
#
#   scripts/ab_bench.sh A_BINARY B_BINARY [SCENE ...]
#
# Environment: PLANNER (default tapom), BASELINE (default rrt-connect; empty: none), TRIALS
# (20), LIMIT (10), JOBS (2), ROUNDS (2), OUT (a temporary folder, removed afterwards unless
# given). BASELINE_SCENES (default: the scenes given) limits the baseline run, e.g. to the
# scenes it solves, since each of its failures costs the whole limit.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 A_BINARY B_BINARY [SCENE ...]" >&2
  exit 2
fi
for bin in "$1" "$2"; do
  if [ ! -x "$bin" ]; then
    echo "$0: $bin is not an executable tapom binary" >&2
    exit 2
  fi
done
a=$(realpath "$1")
b=$(realpath "$2")
shift 2
cd "$(dirname "$0")/.."
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=(bt pd ci rescue ra real_shelf slot_h30 slot_h20 slot_h15 slot deep_hole double_wall
          compartment)
fi
paths=()
for sc in "${scenes[@]}"; do paths+=("scenes/$sc.toml"); done
if [ -n "${OUT:-}" ]; then
  out=$OUT
  mkdir -p "$out"
else
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
planner=${PLANNER:-tapom}
flags=(--trials "${TRIALS:-20}" --time-limit "${LIMIT:-10}" --jobs "${JOBS:-2}")
runs=()
for round in $(seq 1 "${ROUNDS:-2}"); do
  for side in A B; do
    bin=$a
    [ "$side" = B ] && bin=$b
    dir="$out/$side$round"
    echo "== $side, round $round: $bin" >&2
    "$bin" bench "${paths[@]}" --planners "$planner" "${flags[@]}" --out "$dir" \
      >"$dir.log" 2>&1 || { tail -n 5 "$dir.log" >&2; exit 1; }
    runs+=("$side$round=$dir/runs.csv")
  done
done
base=""
if [ -n "${BASELINE-rrt-connect}" ]; then
  bpaths=("${paths[@]}")
  if [ -n "${BASELINE_SCENES:-}" ]; then
    bpaths=()
    for sc in $BASELINE_SCENES; do bpaths+=("scenes/$sc.toml"); done
  fi
  echo "== baseline ${BASELINE-rrt-connect}: $b" >&2
  "$b" bench "${bpaths[@]}" --planners "${BASELINE-rrt-connect}" "${flags[@]}" \
    --out "$out/baseline" >"$out/baseline.log" 2>&1 || { tail -n 5 "$out/baseline.log" >&2; exit 1; }
  base="$out/baseline/runs.csv"
fi
python3 - "$base" "${runs[@]}" <<'EOF'
import collections, csv, statistics as st, sys

def load(path):
    by = collections.defaultdict(list)
    for r in csv.DictReader(open(path)):
        by[r['scene']].append(r)
    return by

def t(r):
    return float(r['time_s']) if r['success'] == 'true' else float(r['time_limit_s'])

def stats(rows):
    ts = sorted(t(r) for r in rows)
    p90 = ts[min(len(ts) - 1, round(0.9 * (len(ts) - 1)))]
    ok = sum(r['success'] == 'true' for r in rows)
    return ok, len(rows), st.median(ts), p90

base = load(sys.argv[1]) if sys.argv[1] else {}
runs = [(name, load(path)) for name, path in (a.split('=', 1) for a in sys.argv[2:])]
first_b = next(by for name, by in runs if name.startswith('B'))
head = ['scene']
if base:
    head.append('baseline: success, median (s)')
head += [f'{name}: success, median (s), p90 (s)' for name, _ in runs]
head.append('routes probe / keyframes / direct (B1)')
if base:
    head.append('median ratio B / baseline')
print('| ' + ' | '.join(head) + ' |')
print('|' + '---|' * len(head))
for scene in runs[0][1]:
    cells = [scene]
    bm = None
    if base:
        if scene in base:
            ok, n, bm, _ = stats(base[scene])
            cells.append(f'{ok}/{n}, {bm:.3f}')
        else:
            cells.append('-')
    ratios = []
    for name, by in runs:
        ok, n, m, p90 = stats(by[scene])
        cells.append(f'{ok}/{n}, {m:.3f}, {p90:.3f}')
        if name.startswith('B') and bm:
            ratios.append(f'{m / bm:.2f}')
    routes = collections.Counter(r.get('route', '') for r in first_b[scene] if r['success'] == 'true')
    cells.append(' / '.join(str(routes.get(k, 0)) for k in ('probe', 'keyframes', 'direct')))
    if base:
        cells.append(', '.join(ratios) if ratios else '-')
    print('| ' + ' | '.join(cells) + ' |')
EOF
