#!/usr/bin/env python3
"""Time parameterisation against the `toppra` package (issue 15): for every scene, plan with
`tapom plan --timing-path`, then time the SAME geometric path (the natural cubic spline
through the same knots, by the same chord-length parameter) within the same joint velocity
and acceleration limits with toppra, on tapom's grid and on toppra's own, and print both
durations and their ratio.

    python3 scripts/toppra_reference.py --tapom target/debug/tapom scenes/*.toml
    python3 scripts/toppra_reference.py --paths FILE.json ...   # dumps written already

Needs numpy, scipy and toppra (pip install toppra). --json prints one object per scene.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

ta.setup_logging("WARNING")


def constraints(d):
    v = np.array(d["velocity"], dtype=float)
    a = np.array(d["acceleration"], dtype=float)
    # toppra's acceleration constraint discretises by interpolation (both ends of each
    # stage), as tapom's does
    return [
        constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
        constraint.JointAccelerationConstraint(np.vstack([-a, a]).T),
    ]


def toppra_duration(s, knots, d, gridpoints=None):
    path = ta.SplineInterpolator(s, knots, bc_type="natural")
    inst = algo.TOPPRA(constraints(d), path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    if traj is None:
        raise RuntimeError("toppra found no parameterisation")
    return float(traj.duration), len(inst.problem_data.gridpoints)


def compare(d):
    s = np.array(d["s"], dtype=float)
    knots = np.array(d["knots"], dtype=float)
    out = {
        "scene": d["scene"],
        "path": d["path"],
        "knots": len(knots),
        "inserted_knots": d["timing"].get("inserted_knots"),
        "rounds": d["timing"].get("rounds"),
        "before_velocity_only_s": d["timing"].get("rest_to_rest_velocity_only_s"),
        "rest_to_rest_s": d["timing"].get("rest_to_rest_s"),
        "tapom_s": d["duration_s"],
        "grid": len(d["grid"]),
    }
    if d["path"].startswith("natural cubic spline"):
        same, _ = toppra_duration(s, knots, d, np.array(d["grid"], dtype=float))
        own, n_own = toppra_duration(s, knots, d)
    else:
        # a polyline with a stop at every knot: toppra per straight segment, summed
        same = own = 0.0
        n_own = 0
        for k in range(len(s) - 1):
            seg_s = np.array([0.0, s[k + 1] - s[k]])
            seg = knots[k : k + 2]
            g = np.array([x - s[k] for x in d["grid"] if s[k] <= x <= s[k + 1]])
            t, _ = toppra_duration(seg_s, seg, d, g)
            same += t
            t, n = toppra_duration(seg_s, seg, d)
            own += t
            n_own += n
    out["toppra_same_grid_s"] = same
    out["toppra_own_grid_s"] = own
    out["toppra_own_grid"] = n_own
    out["ratio_same_grid"] = d["duration_s"] / same
    out["ratio_own_grid"] = d["duration_s"] / own
    return out


def plan(tapom, scene, outdir, seed):
    name = os.path.splitext(os.path.basename(scene))[0]
    dump = os.path.join(outdir, name + ".json")
    r = subprocess.run(
        [tapom, "plan", scene, "--seed", str(seed), "--json", "--timing-path", dump],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0 or not os.path.exists(dump):
        return None, f"{name}: tapom plan failed ({r.returncode}): {r.stderr.strip()[-300:]}"
    return dump, None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes", nargs="*", help="scene files to plan (with --tapom)")
    ap.add_argument("--tapom", help="the tapom binary")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--paths", nargs="*", default=[], help="--timing-path dumps to compare")
    ap.add_argument("--json", action="store_true", help="one JSON object per line")
    args = ap.parse_args()
    dumps = list(args.paths)
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        if args.scenes:
            if not args.tapom:
                ap.error("scenes need --tapom")
            for sc in args.scenes:
                dump, err = plan(args.tapom, sc, tmp, args.seed)
                if err:
                    failed.append(err)
                    print(err, file=sys.stderr)
                else:
                    dumps.append(dump)
        rows = []
        for f in dumps:
            with open(f) as fh:
                rows.append(compare(json.load(fh)))
    if args.json:
        for r in rows:
            print(json.dumps(r))
    else:
        print(
            "| scene | knots (inserted, rounds) | path | before: rest-to-rest, velocity only (s) "
            "| rest-to-rest within both limits (s) | tapom TOPP-RA (s) | toppra, same grid (s) "
            "| ratio | toppra, own grid (s) | ratio |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['scene']} | {r['knots']} ({r['inserted_knots']}, {r['rounds']}) | "
                f"{'spline' if r['path'].startswith('natural') else 'polyline (fallback)'} | "
                f"{r['before_velocity_only_s']:.3f} | {r['rest_to_rest_s']:.3f} | {r['tapom_s']:.3f} | "
                f"{r['toppra_same_grid_s']:.3f} | {r['ratio_same_grid']:.4f} | "
                f"{r['toppra_own_grid_s']:.3f} | {r['ratio_own_grid']:.4f} |"
            )
        if rows:
            worst = max(max(r["ratio_same_grid"], r["ratio_own_grid"]) for r in rows)
            print(f"\nworst ratio tapom / toppra: {worst:.4f} (target <= 1.2)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
