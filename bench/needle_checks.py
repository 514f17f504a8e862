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
runs each spec (`sprawl optimize OUT/NAME/spec.json --out OUT/NAME/out`, resumable) and prints the
stable fractions from OUT/NAME/out/result.json.

Usage: python3 bench/needle_checks.py --out out/needle_checks [--run --sprawl build/sprawl] [--only needle]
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="directory; one sub-directory per point")
    ap.add_argument("--run", action="store_true", help="also run each spec with sprawl optimize")
    ap.add_argument("--sprawl", default="sprawl", help="the sprawl binary (default: sprawl on PATH)")
    ap.add_argument("--only", nargs="+", choices=[p[0] for p in POINTS], help="only these points")
    a = ap.parse_args()
    with open(ROBUST) as f:
        robust = json.load(f)
    for point in POINTS:
        if a.only and point[0] not in a.only:
            continue
        where = os.path.abspath(os.path.join(a.out, point[0]))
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
        with open(os.path.join(where, "out", "result.json")) as f:
            result = json.load(f)
        print(json.dumps({k: result[k] for k in result if k in ("best", "samples", "reevaluated", "found")})[:4000])


if __name__ == "__main__":
    main()
