#!/usr/bin/env python3
"""Fly the suite's six paper-vehicle families with vehicles drawn at random: how the planner's
scaled defaults generalise to vehicles nobody tuned on (docs/planner.md, "Defaults that follow the vehicle").

    python3 docs/random_vehicles.py SEED N [--hdwa target/release/hdwa] [--maps 2] [--out DIR]

Vehicle i of batch SEED flies `hdwa suite --seed SEED*100+i --maps MAPS` over forest, city,
corridor, wall, dead_end and s_passage; its flights go to DIR/SEED*100+i.csv. Printed: each vehicle
with the flights that did not arrive, then per mode the arrivals, the collisions, and on how many
maps the hybrid is within 1.05 x of the best other mode.
"""
import argparse, csv, json, os, random, subprocess

FAMILIES = "forest,city,corridor,wall,dead_end,s_passage"
MODES = ("holonomic", "nonholonomic", "hybrid")


def vehicle(rng):
    """Top speed 2-45 m/s, transition speed 0.3-0.6 of it, lateral speed up to 0.3-0.4 of the top
    speed (never above the transition speed), accelerations 1-5 m/s^2, turn rate 0.2-2 rad/s,
    footprint radius 0.15-2.5 m; three in ten with their own lags, one in five flying backward."""
    vx = round(rng.uniform(2, 45), 1)
    vc = round(vx * rng.uniform(0.3, 0.6), 2)
    v = {"vx_max": vx, "vy_max": round(min(vc, rng.uniform(0.3, 0.4) * vx), 2),
         "ax_max": round(rng.uniform(1, 5), 2), "ay_max": round(rng.uniform(1, 5), 2),
         "omega_max": round(rng.uniform(0.2, 2.0), 2), "omega_dot_max": round(rng.uniform(0.4, 4), 2),
         "transition_speed": vc, "radius": round(rng.uniform(0.15, 2.5), 2)}
    if rng.random() < 0.3:
        v.update(tau_x=round(rng.uniform(0.3, 1.5), 2), tau_y=round(rng.uniform(0.4, 2), 2), tau_omega=round(rng.uniform(0.2, 1), 2))
    if rng.random() < 0.2:
        v["vx_min"] = -round(0.3 * vc, 2)
    return v


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("seed", type=int)
    p.add_argument("n", type=int)
    p.add_argument("--hdwa", default="target/release/hdwa")
    p.add_argument("--maps", type=int, default=2)
    p.add_argument("--out", default="random-vehicles")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rng = random.Random(a.seed)
    reached = {m: 0 for m in MODES}
    flights = collisions = within = compared = 0
    for i in range(a.n):
        v, s = vehicle(rng), a.seed * 100 + i
        path = os.path.join(a.out, f"{s}.csv")
        subprocess.run([a.hdwa, "suite", "--seed", str(s), "--maps", str(a.maps), "--threads", "2", "--family", FAMILIES,
                        "--vehicle", json.dumps(v), "--flights", path], check=True, capture_output=True)
        rows = list(csv.DictReader(open(path)))
        maps = {}
        for r in rows:
            maps.setdefault((r["family"], r["map"]), {})[r["mode"]] = r
            reached[r["mode"]] += r["outcome"] == "reached"
            collisions += "coll" in r["outcome"]
        flights += len(maps)
        for by_mode in maps.values():
            others = [float(by_mode[m]["time"]) for m in MODES[:2] if by_mode[m]["outcome"] == "reached"]
            if others:
                compared += 1
                h = by_mode["hybrid"]
                within += h["outcome"] == "reached" and float(h["time"]) <= 1.05 * min(others)
        missed = [(r["family"], r["map"], r["mode"], r["outcome"]) for r in rows if r["outcome"] != "reached"]
        print(s, json.dumps(v), missed, flush=True)
    print("reached of", flights, reached, "collisions", collisions, "hybrid within 1.05 x", within, "of", compared)


if __name__ == "__main__":
    main()
