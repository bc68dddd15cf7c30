#!/usr/bin/env python3
"""Rewrites the figure tables of docs/maps.md from runs, between their <!-- NAME --> and
<!-- /NAME --> markers:

  python3 docs/regenerate_maps.py bench   # runs `cargo bench --bench maps`, reads criterion's medians
  python3 docs/regenerate_maps.py bench-table   # the same table from criterion's last run
  python3 docs/regenerate_maps.py cycles  # runs `cargo bench --bench cycles`: a flight's cycles, each on
                                          # a new costmap (median, p90, p99, largest)
  python3 docs/regenerate_maps.py suite   # runs `hdwa suite --family barn` with the sensor on and off
                                          # (seeds 1, 2, 3; HDWA_SEEDS=1,7 picks others)

`suite` flies target/debug/hdwa (HDWA_BIN overrides it; outcomes are simulated time, so any build
of the same source gives the same table)."""

import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "maps.md"

# criterion's folder under target/criterion (a bench_function's "/" becomes "_") -> what it measures
BENCHES = [
    ("map_build/grid-2000x2000-0.05m_obstacle", "a 2000 x 2000 costmap of 0.05 m cells: the obstacle (cells and their index)"),
    ("map_build/grid-2000x2000-0.05m_map", "the same, with its clearance field at a 0.25 m robot's spacing (nothing held)"),
    ("map_build/scan-1000-rays_map", "a 1,000-ray scan: obstacle and field (nothing held)"),
    ("map_update/scan-1000-rays_narrow-passage-map", "the narrow passage's drawn map held, a new 1,000-ray scan added (the map alone)"),
    ("map_update/scan-1000-rays_narrow-passage-plan", "the same with a plan (its navigation function built on the new map)"),
    ("plan_map/held/narrow-passage", "/v1/plan through the engine, narrow passage, map held"),
    ("plan_map/new/narrow-passage", "the same, map new to the engine (field and navigation built)"),
    ("plan_map/held/s-passage", "/v1/plan, s-passage, map held"),
    ("plan_map/new/s-passage", "the same, map new"),
    ("plan_new_grid/robot-posts_held", "a robot (0.25 m) among posts, 0.05 m costmap of 240 x 90 cells, map held"),
    ("plan_new_grid/robot-posts_new", "the same with a new costmap every cycle"),
    ("plan_new_grid/robot-posts_rectangle-held", "the BARN robot's 0.508 x 0.430 m rectangle (exact near contact), map held"),
    ("plan_new_grid/robot-posts_rectangle-new", "the same rectangle with a new costmap every cycle"),
]

SEEDS = [int(s) for s in os.environ.get("HDWA_SEEDS", "1,2,3").split(",")]
MAPS = 20
# The BARN robot without its sensor: `hdwa suite --vehicle` replaces the family's vehicle.
NO_SENSOR = {"vx_max": 2, "vx_min": 0, "vy_max": 1, "ax_max": 1, "ay_max": 1, "omega_max": 1.57, "omega_dot_max": 3,
             "transition_speed": 1, "radius": 0.333, "tau_x": 0.5, "tau_y": 0.7, "tau_omega": 0.3,
             "footprint": [[0.254, 0.215], [0.254, -0.215], [-0.254, -0.215], [-0.254, 0.215]]}


def replace(name, table):
    text = DOC.read_text()
    pattern = re.compile(rf"(<!-- {name} -->\n).*?(<!-- /{name} -->)", re.S)
    if not pattern.search(text):
        sys.exit(f"docs/maps.md has no <!-- {name} --> ... <!-- /{name} --> markers")
    DOC.write_text(pattern.sub(lambda m: m.group(1) + table + m.group(2), text))


def fmt(ns):
    return f"{ns / 1e6:.1f} ms" if ns >= 1e5 else f"{ns / 1e3:.0f} us"


def bench():
    subprocess.run(["cargo", "bench", "--bench", "maps"], cwd=ROOT, check=True)
    bench_table()


def bench_table():
    """The table from criterion's last run, without running it."""
    rows = ["| bench | what | median |", "|---|---|---|"]
    for bid, what in BENCHES:
        est = json.loads((ROOT / "target" / "criterion" / bid / "new" / "estimates.json").read_text())
        rows.append(f"| `{bid}` | {what} | {fmt(est['median']['point_estimate'])} |")
    replace("bench", "\n".join(rows) + "\n")


def cycles():
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        subprocess.run(["cargo", "bench", "--bench", "cycles", "--", "--json", out.name], cwd=ROOT, check=True)
        rows = json.loads(pathlib.Path(out.name).read_text())
    table = ["| cycles on a new costmap | cycles | median | p90 | p99 | largest |", "|---|---|---|---|---|---|"]
    for r in rows:
        cells = " | ".join(f"{r[k]:.1f} ms" for k in ("median", "p90", "p99", "max"))
        table.append(f"| {r['what']} | {r['n']} | {cells} |")
    replace("cycles", "\n".join(table) + "\n")


def suite():
    hdwa = os.environ.get("HDWA_BIN", str(ROOT / "target" / "debug" / "hdwa"))
    totals = {}
    for label, extra in [("sensor on", []), ("sensor off (whole map)", ["--vehicle", json.dumps(NO_SENSOR)])]:
        for seed in SEEDS:
            with tempfile.NamedTemporaryFile(suffix=".csv") as out:
                subprocess.run([hdwa, "suite", "--seed", str(seed), "--maps", str(MAPS), "--family", "barn", "--threads", "2",
                                "--flights", out.name, *extra], cwd=ROOT, check=True, capture_output=True)
                csv = pathlib.Path(out.name).read_text()
            for line in csv.splitlines():
                f = line.split(",")
                if len(f) < 7 or f[0] != "barn":
                    continue
                t = totals.setdefault((label, f[2]), {"n": 0, "reached": 0, "collided": 0, "ratios": []})
                t["n"] += 1
                t["reached"] += f[3] == "reached"
                t["collided"] += f[3] == "collided"
                if f[3] == "reached":
                    t["ratios"].append(float(f[4]) / float(f[6]))
    rows = ["| map | mode | reached | collided | median time / t_lb (reached) |", "|---|---|---|---|---|"]
    for (label, mode), t in totals.items():
        r = sorted(t["ratios"])
        median = r[len(r) // 2] if r else float("nan")
        rows.append(f"| {label} | {mode} | {t['reached']}/{t['n']} | {t['collided']} | {median:.2f} |")
    seeds = ", ".join(map(str, SEEDS))
    replace("suite", f"`hdwa suite --family barn --maps {MAPS}`, seeds {seeds}:\n\n" + "\n".join(rows) + "\n")


if __name__ == "__main__":
    {"bench": bench, "bench-table": bench_table, "cycles": cycles, "suite": suite}[sys.argv[1] if len(sys.argv) > 1 else sys.exit(__doc__)]()
