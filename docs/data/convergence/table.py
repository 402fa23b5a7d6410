#!/usr/bin/env python3
"""The grain-size convergence table (issue 17, part 5) from the files beside this script.

quick: the three replicates of the session-12 grid (../paper_grid_quick_3rep_s12.csv);
medium and standard: one result.json per case in medium_SLOPE_STONE_rR/ and
standard_SLOPE_STONE_rR/ (until it reruns, standard 45/30 is ../standard_45_30/, session 9).
Prints a markdown table per case: mean +- sample sd (n) of each scalar, and Table 2's angles.
Run: python3 docs/data/convergence/table.py

With --set s22 (session 22: the contact onset time, the flume's step 0.3 T_R): quick from
../paper_grid_quick_3rep_s22.csv, medium and standard from s22/medium_*/ and s22/standard_*/.
"""
import csv
import glob
import json
import math
import os
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)
CASES = [(30, 0), (45, 30), (65, 50)]
SCALARS = [("runout_m", "runout m", 3), ("width_m", "width m", 3),
           ("max_thickness_m", "max thickness m", 4), ("area_m2", "area m²", 3),
           ("angle_pos_x_deg", "γ +x °", 2), ("angle_neg_x_deg", "γ −x °", 2),
           ("angle_mean_deg", "γ mean °", 2), ("critical_distance_m", "L_c m", 2),
           ("deposited_mass_kg", "deposited kg", 2), ("run_time_s", "time to rest s", 2)]
PAPER = {(30, 0): (13.58, 13.46), (45, 30): (6.85, 7.31), (65, 50): (4.26, 4.89)}


def num(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def quick(slope, stone, grid):
    rows = list(csv.DictReader(line for line in open(os.path.join(DATA, grid))
                               if not line.startswith("#")))
    out = []
    for r in rows:
        if r.get("state", "succeeded") != "succeeded":
            continue
        if float(r["slope_deg"]) == slope and float(r["stone_pct"]) == stone:
            d = {k: num(r.get(k)) for k, _, _ in SCALARS}
            a, b = d["angle_pos_x_deg"], d["angle_neg_x_deg"]
            d["angle_mean_deg"] = (a + b) / 2 if a is not None and b is not None else None
            out.append(d)
    return out


def results(pattern):
    out = []
    for path in sorted(glob.glob(pattern)):
        r = json.load(open(path))
        out.append({k: num(r.get(k)) for k, _, _ in SCALARS})
    return out


def cell(values, digits):
    v = [x for x in values if x is not None]
    if not v:
        return "–"
    m = statistics.mean(v)
    if len(v) == 1:
        return f"{m:.{digits}f} (1)"
    return f"{m:.{digits}f} ± {statistics.stdev(v):.{digits}f} ({len(v)})"


def main():
    args = sys.argv[1:]
    if args not in ([], ["--set", "s22"]):
        sys.exit("usage: table.py [--set s22]")
    grid, base = "paper_grid_quick_3rep_s12.csv", HERE
    if args:
        grid, base = "paper_grid_quick_3rep_s22.csv", os.path.join(HERE, "s22")
    for slope, stone in CASES:
        groups = {
            "quick": quick(slope, stone, grid),
            "medium": results(os.path.join(base, f"medium_{slope}_{stone}_r*", "result.json")),
            "standard": results(os.path.join(base, f"standard_{slope}_{stone}_r*", "result.json")),
        }
        if (slope, stone) == (45, 30) and not groups["standard"] and not args:
            groups["standard"] = results(os.path.join(DATA, "standard_45_30", "result.json"))
        print(f"\n| {slope}° / {stone} % | quick | medium | standard | paper |")
        print("|---|---|---|---|---|")
        for key, label, digits in SCALARS:
            paper = "–"
            if key == "angle_pos_x_deg":
                paper = f"{PAPER[(slope, stone)][0]:.2f}"
            elif key == "angle_neg_x_deg":
                paper = f"{PAPER[(slope, stone)][1]:.2f}"
            elif key == "angle_mean_deg":
                paper = f"{sum(PAPER[(slope, stone)]) / 2:.2f}"
            cells = [cell([g[key] for g in groups[p]], digits)
                     for p in ("quick", "medium", "standard")]
            print(f"| {label} | " + " | ".join(cells) + f" | {paper} |")


if __name__ == "__main__":
    main()
