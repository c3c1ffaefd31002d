#!/usr/bin/env python3
"""Writes the measured tables of BENCHMARKS.md (between its `<!-- bench:... -->` markers) from
the summary.json files of scripts/benchmarks.sh, next to the paper's numbers (robots.md)."""
import csv
import json
import re
import statistics
import sys
from pathlib import Path

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out/paper")
DOC = Path("BENCHMARKS.md")

# The paper's Table (TAPOM, 600 s limit, 10 trials, i9-12900H): success, avg, avg successful.
PAPER = {
    "bt": ("Beam Transportation (BT)", "100 %", "71.62", "71.62"),
    "pd": ("Part Delivery (PD)", "90 %", "224.96", "183.28"),
    "ci": ("Ceiling Installation (CI)", "90 %", "287.07", "252.30"),
    "rescue": ("Rescue", "100 %", "173.09", "173.09"),
    "ra": ("Rebar Assembly (RA)", "80 %", "325.99", "257.49"),
}


def load(p):
    return json.loads((OUT / p / "summary.json").read_text())


def order(cells, key):
    """Distinct values of cells[i][key] in order of first appearance."""
    out = []
    for c in cells:
        if c[key] not in out:
            out.append(c[key])
    return out


def grid(lines, title, cells, scenes, planners):
    """A table of successes / trials and average time, scenes by planners."""
    by = {(c["scene"], c["planner"]): c for c in cells}
    lines += ["", title, "", "| scene | " + " | ".join(planners) + " |",
              "|---|" + "---|" * len(planners)]
    for sc in scenes:
        row = []
        for pl in planners:
            c = by.get((sc, pl))
            row.append("-" if c is None else f'{c["successes"]}/{c["trials"]}, {c["avg_time_s"]:.1f}')
        lines.append(f"| {sc} | " + " | ".join(row) + " |")


def cell_text(c):
    ok = "-" if c["avg_success_time_s"] is None else f'{c["avg_success_time_s"]:.2f}'
    return f'{c["successes"]}/{c["trials"]} | {c["avg_time_s"]:.2f} | {ok}'


def main():
    s = load("all")
    cells = {(c["scene"], c["planner"]): c for c in s["cells"]}
    scenes = order(s["cells"], "scene")
    planners = order(s["cells"], "planner")
    info = s["info"]
    lines = []
    lines.append(
        f'Measured on `{info["machine"]["host"]}` ({info["machine"]["cpu"]}, '
        f'{info["machine"]["logical_cpus"]} logical CPUs), {info["jobs"]} parallel jobs, '
        f'time limit {cells[(scenes[0], planners[0])]["time_limit_s"]:g} s per run, '
        f'tapom {info["tapom_version"]}, {info["wall_s"]:.0f} s of wall time in all.'
    )
    lines.append("")
    lines.append("### TAPOM beside the paper")
    lines.append("")
    lines.append(
        "| scenario | paper: success | paper: avg (s) | paper: avg successful (s) "
        "| tapom here: success | avg (s) | avg successful (s) "
        "| rrt-connect here: success | avg (s) | avg successful (s) |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for sc in scenes:
        p = PAPER.get(sc)
        name = p[0] if p else f"`{sc}`"
        paper = " | ".join(p[1:]) if p else "- | - | -"
        t = cells.get((sc, "tapom"))
        r = cells.get((sc, "rrt-connect"))
        lines.append(
            f"| {name} | {paper} | {cell_text(t) if t else '- | - | -'} "
            f"| {cell_text(r) if r else '- | - | -'} |"
        )
    grid(lines, "### Every planner: successes / trials, average time with failures at the limit (s)",
         s["cells"], scenes, planners)
    for p in ["alpha", "beta", "gamma"]:
        if not (OUT / f"sweep_{p}" / "summary.json").exists():
            continue
        sw = load(f"sweep_{p}")["cells"]
        grid(lines, f"### Sweep of {p} (TAPOM): successes / trials, average time (s)",
             sw, order(sw, "scene"), order(sw, "planner"))
    block = "\n".join(lines)
    text = DOC.read_text()
    new = targets(replace_block(text, "bench", block))
    DOC.write_text(new)
    print(f"{DOC}: measured tables rewritten from {OUT}")


def replace_block(text, tag, block):
    """`text` with what stands between <!-- TAG:begin --> and <!-- TAG:end --> replaced by
    `block`; exits when there is not exactly one such block."""
    out, n = re.subn(
        rf"<!-- {tag}:begin -->.*<!-- {tag}:end -->",
        lambda _: f"<!-- {tag}:begin -->\n" + block + f"\n<!-- {tag}:end -->",
        text,
        flags=re.S,
    )
    if n != 1:
        sys.exit(f"{DOC}: expected one <!-- {tag}:begin --> ... <!-- {tag}:end --> block")
    return out


HARD = ["deep_hole", "double_wall", "compartment"]


def targets(text):
    """The issue-14 table: TAPOM beside RRT-Connect per scene over every trial of the main
    bench (median and p90 with failures at the limit, success, the median ratio, and how
    TAPOM's runs ended), between the <!-- bench14:... --> markers."""
    runs = list(csv.DictReader((OUT / "main" / "runs.csv").open()))
    by = {}
    for r in runs:
        t = float(r["time_s"]) if r["success"] == "true" else float(r["time_limit_s"])
        by.setdefault((r["scene"], r["planner"]), []).append((r["success"] == "true", t, r.get("route", "")))
    scenes = []
    for r in runs:
        if r["scene"] not in scenes:
            scenes.append(r["scene"])
    lines = ["", "| scene | kind | TAPOM success | TAPOM median (s) | TAPOM p90 (s) "
             "| RRT-Connect success | RRT-Connect median (s) | RRT-Connect p90 (s) "
             "| median ratio TAPOM / RRT-Connect | TAPOM runs by route: probe / keyframes / direct |",
             "|---|---|---|---|---|---|---|---|---|---|"]

    def q(v, f):
        v = sorted(v)
        return v[min(len(v) - 1, int(f * len(v)))]

    for sc in scenes:
        t = by.get((sc, "tapom"), [])
        r = by.get((sc, "rrt-connect"), [])
        if not t or not r:
            continue
        mt = statistics.median([x[1] for x in t])
        mr = statistics.median([x[1] for x in r])
        routes = [x[2] for x in t if x[0]]
        lines.append(
            f"| {sc} | {'hard' if sc in HARD else 'easy'} | {sum(x[0] for x in t)}/{len(t)} | {mt:.3f} "
            f"| {q([x[1] for x in t], 0.9):.3f} | {sum(x[0] for x in r)}/{len(r)} | {mr:.3f} "
            f"| {q([x[1] for x in r], 0.9):.3f} | {mt / max(mr, 1e-9):.2f} "
            f"| {routes.count('probe')} / {routes.count('keyframes')} / {routes.count('direct')} |"
        )
    return replace_block(text, "bench14", "\n".join(lines))


if __name__ == "__main__":
    main()
