#!/usr/bin/env python3
"""Rerun the needle maps' points that beat the grid at a smaller time step (issue 18, section 1).

Reads map journals of `sprawl doe data/studies/needle_*.json` (DIR/runs.jsonl), takes the points
that beat the grid there (bench/needle_map.py's criterion: status ok, period1_residual <= 0.05,
speed >= the grid's 0.4581830744958576 m/s; not loosened here) and any --point given, and writes a
matrix study of exactly those points with the maps' own settings (base design, hip damping
coupled to K, 6 s runs analysed after 4 s) and `simulation.dt` = --dt (default 5e-5 s, half the
design's 1e-4 s): OUT/points.csv and OUT/study.json. It runs that study with
`sprawl doe OUT/study.json --out OUT/runs` (resumable) and reports each point's verdict at both
steps: holds (still beats the grid), nose dive, not period-1, or feasible but slower; the
points that hold as cells of the maps' lattice (their estimated volume as a fraction of the
optimize box, the chance that 150 uniform points hit it, their pieces).

Usage:
  python3 bench/needle_dt_check.py out/zoom/runs.jsonl out/low/runs.jsonl out/high/runs.jsonl \\
      out/gaps[1-9]/runs.jsonl --out out/dt5e-5 --sprawl build/apps/sprawl --jobs 2
  python3 bench/needle_dt_check.py out/needle/runs.jsonl --out out/dt5e-5_coarse --sprawl build/apps/sprawl \\
      --point 0.075 0.0575 0.2 --point 0.075 0.06 0.21      # the coarse map's faster point and two neighbours
  add --dt 2.5e-5 (and another --out) for a quarter step, --points-only to rerun only the --point
  points; --no-run only writes the study.
Python standard library only.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import needle_map  # noqa: E402  (one criterion, one lattice: bench/needle_map.py)

from needle_map import KEYS, Lattice, at_least_grid, components, feasible, fmt  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def map_study(journal):
    """The study file a map journal was written by (data/studies/NAME.json), as parsed JSON."""
    with open(journal) as f:
        name = json.loads(f.readline()).get("study", "")
    path = os.path.join(REPO, "data", "studies", name + ".json")
    if not name or not os.path.exists(path):
        sys.exit("%s: its study '%s' is not a file data/studies/%s.json" % (journal, name, name))
    with open(path) as f:
        return path, json.load(f)


def settings(path, study):
    """What a rerun must share with the map: the base design (absolute), couplings, simulation."""
    base = os.path.normpath(os.path.join(os.path.dirname(path), study["base"]["design"]))
    couple = {f["path"]: {k: v for k, v in f.items() if k in ("unit", "couple")} for f in study["factors"]}
    return base, couple, study.get("simulation", {}), study["responses"]


def verdict(r):
    if r["status"] != "ok":
        return "nose dive" if r["failure_reason"].startswith("nose_dive") else r["status"]
    if not feasible(r):
        return "not period-1"
    return "holds" if at_least_grid(r) else "feasible, slower"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("journal", nargs="+", help="DIR/runs.jsonl of the maps (one lattice, as needle_map.py)")
    ap.add_argument("--out", required=True, help="directory for points.csv, study.json and the doe output runs/")
    ap.add_argument("--sprawl", default="sprawl", help="the sprawl binary (default: sprawl on PATH)")
    ap.add_argument("--dt", type=float, default=5e-5, help="time step of the reruns [s] (default 5e-5)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--point", nargs=3, type=float, action="append", default=[], metavar=("K", "X", "Z"),
                    help="also rerun this map point (N*m/rad, m, m), which must be in the journals")
    ap.add_argument("--points-only", action="store_true", help="rerun only the --point points, not the beating set")
    ap.add_argument("--no-run", action="store_true", help="write the study, do not run it")
    a = ap.parse_args()
    if not a.dt > 0:
        sys.exit("--dt must be positive")

    runs, names = needle_map.load_maps(a.journal)
    lat = Lattice(runs)
    studies = [settings(*map_study(j)) for j in a.journal]
    if any(s != studies[0] for s in studies[1:]):
        sys.exit("the maps' studies differ in base design, couplings, simulation or responses")
    base, couple, simulation, responses = studies[0]
    if "dt" in simulation:
        sys.exit("the maps already set simulation.dt; this script reruns at a dt of its own")

    by_point = {tuple(r["factors"][k] for k in KEYS): r for r in runs}
    chosen = [] if a.points_only else [r for r in runs if at_least_grid(r)]
    for p in a.point:
        match = [r for key, r in by_point.items() if all(abs(key[i] - p[i]) < 1e-12 for i in range(3))]
        if not match:
            sys.exit("--point %g %g %g is not a point of the maps" % tuple(p))
        if match[0] not in chosen:
            chosen.append(match[0])
    if not chosen:
        sys.exit("no point beats the grid in " + ", ".join(a.journal) + " and no --point given")

    os.makedirs(a.out, exist_ok=True)
    out = os.path.abspath(a.out)
    with open(os.path.join(out, "points.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(KEYS)
        for r in chosen:
            w.writerow([repr(r["factors"][k]) for k in KEYS])
    factors = []
    for j, k in enumerate(KEYS):
        if k not in couple:
            sys.exit("the maps' study has no factor %s" % k)
        f = {"path": k, "levels": lat.lv[k]}  # the maps' levels: every point's value is one of them
        f.update(couple[k])
        factors.append(f)
    study = {
        "name": "needle_dt_check",
        "description": "Points of %s rerun at dt %g s (written by bench/needle_dt_check.py)" % (" + ".join(names), a.dt),
        "base": {"design": os.path.relpath(base, out)},
        "factors": factors,
        "design": {"type": "matrix", "csv": "points.csv"},
        "replicates": 1,
        "seed": 1,
        "responses": responses,
        "simulation": dict(simulation, dt=a.dt),
    }
    with open(os.path.join(out, "study.json"), "w") as f:
        json.dump(study, f, indent=2)
        f.write("\n")
    print("wrote %s/study.json: %d points at dt %g s" % (a.out, len(chosen), a.dt))
    if a.no_run:
        return
    cmd = ["nice", "-n", "10", a.sprawl, "doe", os.path.join(out, "study.json"), "--out", os.path.join(out, "runs"),
           "--jobs", str(a.jobs), "--quiet"]
    if subprocess.run(cmd).returncode != 0:
        sys.exit("sprawl doe failed: " + " ".join(cmd))

    fine = {tuple(r["factors"][k] for k in KEYS): r for r in needle_map.load(os.path.join(out, "runs", "runs.jsonl"))}
    counts, holds = {}, []
    print("point: dt 1e-4 -> dt %g (speed m/s, residual): verdict" % a.dt)
    for r in sorted(chosen, key=lambda r: tuple(r["factors"][k] for k in KEYS)):
        key = tuple(r["factors"][k] for k in KEYS)
        if key not in fine:
            sys.exit("the rerun has no run at %s" % (key,))
        s = fine[key]
        v = verdict(s)
        counts[v] = counts.get(v, 0) + 1
        if v == "holds":
            holds.append(r)
        res = s["responses"].get("period1_residual")
        print("  %s -> %s: %s" % (fmt(r), "%s (%.4f m/s, residual %s)" % (s["status"], s["responses"].get("speed") or 0.0,
                                                                          "-" if res is None else "%.3f" % res), v))
    print("verdicts at dt %g: %s" % (a.dt, ", ".join("%s %d" % kv for kv in sorted(counts.items()))))
    for name, journal in zip(names, a.journal):
        mine = {tuple(r["factors"][k] for k in KEYS) for r in needle_map.load(journal)}
        inmap = [r for r in chosen if tuple(r["factors"][k] for k in KEYS) in mine]
        print("  %s: %d of %d rerun points hold" % (name, sum(r in holds for r in inmap), len(inmap)))
    beat = [r for r in chosen if at_least_grid(r)]
    robust = [r for r in holds if r in beat]
    p = len(robust) * lat.cell_volume / needle_map.box_volume()
    print("beat the grid at both steps: %d of %d; estimated volume %.2g of the box, P(150 uniform points hit it) = %.2g"
          % (len(robust), len(beat), p, 1 - (1 - p) ** 150))
    pieces = components([lat.cell(r) for r in robust])
    print("  their pieces on the lattice: sizes %s" % [len(q) for q in pieces])
    if robust:
        top = max(robust, key=lambda r: r["responses"]["speed"])
        s = fine[tuple(top["factors"][k] for k in KEYS)]
        print("  fastest: %s; at dt %g %.4f m/s, residual %.3f" % (fmt(top), a.dt, s["responses"]["speed"],
                                                                   s["responses"]["period1_residual"]))


if __name__ == "__main__":
    main()
