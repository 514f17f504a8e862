#!/usr/bin/env python3
"""Re-evaluate single points of the needle's sheet on the robust spec's models (issue 18, section 1).

Writes, for each point, a one-point copy of data/optimize/outdoor_robust.json into OUT/NAME/spec.json:
every variable's `start` is the point, `"algorithm": "LN_COBYLA"`, `max_evaluations` 1 (the one
candidate is the point, run on its nominal model and the 20 search models of `uncertainty.seed`),
no `validation_samples` and no screen keys; the base design path is rewritten relative to OUT/NAME.
`compare` is the robust optimum as docs/optimize.md prints it (K 0.2200 N*m/rad, legs through
(0.0635, 0.2317) m: the record's values rounded to 4 digits; the record's unrounded point is not
stored). `sprawl optimize` then re-evaluates the nominal optimum (the point, if period-1) and the
compare point on the same 50 fresh models (`fresh_stream(1)`) as the robust record. With --run it
runs each spec (`sprawl optimize OUT/NAME/spec.json --out OUT/NAME/out`, resumable) and prints, from
OUT/NAME/out, the point's stable count and speeds on the 20 search and 50 fresh models (a model
not ok counts speed 0), the valve time constants it is period-1 between, and the compare point's.

Usage: python3 bench/needle_checks.py --out out/needle_checks [--run --sprawl build/apps/sprawl] [--only needle]
       python3 bench/needle_checks.py --out out/needle_checks --summary       (the printout again, no runs)
Python standard library only.
"""
import argparse
import copy
import json
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBUST = os.path.join(REPO, "data", "optimize", "outdoor_robust.json")
KEYS = ["hip.stiffness", "legs.intersection.x", "legs.intersection.z"]

# (name, K N*m/rad, x m, z m): points of the maps (docs/optimize.md, "The needle's neighbourhood")
POINTS = [
    ("needle", 0.075, 0.06, 0.20),  # the grid's best, 0.4582 m/s
    ("coarse_fastest", 0.0725, 0.06, 0.20),  # the coarse map's fastest feasible point
    ("zoom_fastest", 0.070, 0.059375, 0.1925),  # the zoom's fastest (a nose dive at dt 5e-5)
    ("dt_robust_fastest", 0.07875, 0.06375, 0.2325),  # the fastest that also beats the grid at dt 5e-5
]
ROBUST_OPTIMUM = {"hip.stiffness": 0.2200, "legs.intersection.x": 0.0635, "legs.intersection.z": 0.2317}
SCREEN_KEYS = ["screen", "refine", "refine_step", "refine_from", "surrogate", "surrogate_clusters",
               "surrogate_stall", "edge", "starts"]


def one_point_spec(robust, point, where):
    spec = copy.deepcopy(robust)
    spec["name"] = "needle_check_" + point[0]
    spec["description"] = ("One-point re-evaluation of %s (K %g N*m/rad, legs through (%g, %g) m) on the models of "
                           "outdoor_robust.json; written by bench/needle_checks.py." % point)
    design = os.path.normpath(os.path.join(os.path.dirname(ROBUST), robust["base"]["design"]))
    spec["base"] = dict(robust["base"], design=os.path.relpath(design, where))
    if [v["path"] for v in spec["variables"]] != KEYS:
        sys.exit("outdoor_robust.json's variables are not %s" % KEYS)
    for var, value in zip(spec["variables"], point[1:]):
        lo, hi = var["bounds"]
        if not lo <= value <= hi:
            sys.exit("%s %g is outside the robust spec's bounds [%g, %g]" % (var["path"], value, lo, hi))
        var["start"] = value
    spec["algorithm"] = "LN_COBYLA"
    spec["max_evaluations"] = 1
    for k in SCREEN_KEYS:
        spec.pop(k, None)
    spec["uncertainty"].pop("validation_samples", None)
    spec["compare"] = dict(ROBUST_OPTIMUM)
    return spec


def quantile(values, q):
    """Linear interpolation between order statistics, as optimize/uncertainty.cpp's quantile()."""
    v = sorted(values)
    h = (len(v) - 1) * min(1.0, max(0.0, q))
    lo = int(h)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def describe(runs, stats=None):
    """'S / N stable (F not ok), q10 / q50 / q90, mean' of model runs; a run not ok counts speed 0.
    `stats`: the optimizer's own statistics of these runs (result.json's reevaluated `fresh`), read
    instead of recomputed; the search models' runs have none, so theirs are computed here."""
    if stats is None:
        speeds = [r["speed"] if r["status"] == "ok" else 0.0 for r in runs]
        stats = {"stable": sum(r["stable"] for r in runs), "samples": len(runs),
                 "speed_q10": quantile(speeds, 0.1), "speed_q50": quantile(speeds, 0.5),
                 "speed_q90": quantile(speeds, 0.9), "speed_mean": sum(speeds) / len(speeds)}
    return "%d / %d stable (%d not ok), speed q10 / q50 / q90 %.3f / %.3f / %.3f, mean %.3f m/s" % (
        stats["stable"], stats["samples"], sum(r["status"] != "ok" for r in runs), stats["speed_q10"],
        stats["speed_q50"], stats["speed_q90"], stats["speed_mean"])


def tau_band(runs):
    """Where in the valve's time constant the point runs period-1, over the given model runs."""
    stable = [r["at"]["pneumatics.tau"] for r in runs if r["stable"]]
    if not stable:
        return "stable on no model"
    lo, hi = min(stable), max(stable)
    above = [r for r in runs if r["at"]["pneumatics.tau"] > hi]
    below = [r for r in runs if r["at"]["pneumatics.tau"] < lo]
    inside = [r for r in runs if lo <= r["at"]["pneumatics.tau"] <= hi]
    return ("stable models' tau %.2f-%.2f ms; above it %d models (%d not ok, the lowest tau %.2f ms), below it %d "
            "(%d not ok, the highest tau %.2f ms), inside %d (%d stable)" % (
                lo * 1e3, hi * 1e3, len(above), sum(r["status"] != "ok" for r in above),
                min((r["at"]["pneumatics.tau"] for r in above), default=float("nan")) * 1e3, len(below),
                sum(r["status"] != "ok" for r in below),
                max((r["at"]["pneumatics.tau"] for r in below), default=float("nan")) * 1e3, len(inside),
                sum(r["stable"] for r in inside)))


def summary(out_dir):
    """The point's runs on the search models and the fresh ones, and the compare point's fresh runs."""
    with open(os.path.join(out_dir, "result.json")) as f:
        result = json.load(f)
    with open(os.path.join(out_dir, "evaluations.jsonl")) as f:
        rows = [json.loads(line) for line in f][1:]
    if len(rows) != 1:
        sys.exit("%s: expected one evaluation, found %d" % (out_dir, len(rows)))
    row = rows[0]
    search = row["responses"].get("samples", [])
    print("  nominal: %s, %.4f m/s, residual %.3f" % (row["status"], row["responses"].get("speed", 0.0),
                                                      row["responses"].get("period1_residual", float("nan"))))
    print("  search models: " + describe(search))
    again = result.get("robust", {}).get("reevaluated", {})
    fresh = again.get("nominal_optimum", {}).get("fresh_runs")
    if fresh:
        print("  fresh models: " + describe(fresh, again["nominal_optimum"].get("fresh")))
        print("  search + fresh: " + tau_band(search + fresh))
    else:
        print("  fresh models: not re-evaluated (the point is not the nominal optimum: not period-1 nominally)")
    comp = again.get("compare")
    if comp:
        print("  compare %s: nominal %.4f m/s; fresh %s" % (json.dumps(comp["point"]), comp["nominal_speed"],
                                                           describe(comp["fresh_runs"], comp.get("fresh"))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="directory; one sub-directory per point")
    ap.add_argument("--run", action="store_true", help="also run each spec with sprawl optimize")
    ap.add_argument("--summary", action="store_true", help="only print the summary of earlier --run outputs")
    ap.add_argument("--sprawl", default="sprawl", help="the sprawl binary (default: sprawl on PATH)")
    ap.add_argument("--only", nargs="+", choices=[p[0] for p in POINTS], help="only these points")
    a = ap.parse_args()
    with open(ROBUST) as f:
        robust = json.load(f)
    for point in POINTS:
        if a.only and point[0] not in a.only:
            continue
        where = os.path.abspath(os.path.join(a.out, point[0]))
        if a.summary:
            print(point[0] + ":")
            summary(os.path.join(where, "out"))
            continue
        os.makedirs(where, exist_ok=True)
        spec_path = os.path.join(where, "spec.json")
        with open(spec_path, "w") as f:
            json.dump(one_point_spec(robust, point, where), f, indent=2)
            f.write("\n")
        print("wrote " + os.path.join(a.out, point[0], "spec.json"))
        if not a.run:
            continue
        cmd = ["nice", "-n", "10", a.sprawl, "optimize", spec_path, "--out", os.path.join(where, "out"), "--quiet"]
        if subprocess.run(cmd).returncode != 0:
            sys.exit("sprawl optimize failed: " + " ".join(cmd))
        print(point[0] + ":")
        summary(os.path.join(where, "out"))


if __name__ == "__main__":
    main()
