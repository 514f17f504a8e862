#!/usr/bin/env python3
"""How strongly the joint calibration's targets pin each parameter (docs/calibration.md, stage 4):
the best point of `sprawl calibrate` with each parameter moved by -10 % and +10 % of its range
(clamped to the bounds), each scored with the same cost J by `sprawl calibrate SPEC --score`.

    build/apps/sprawl calibrate data/calibration/joint.json --out out/cal4 --jobs 2
    python3 examples/calibration_sensitivity.py data/calibration/joint.json out/cal4 [--sprawl build/apps/sprawl]

Writes DIR/sensitivity.json (J, its terms and the 130 ms metrics of every moved point) and prints
one line per parameter. A thin example over the verb: the cost, the runs and the design files are
all `sprawl`'s (this replaces the --sensitivity option of the former scripts/calibrate.py).
Standard library only.
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec")
    ap.add_argument("dir", help="the --out folder of sprawl calibrate (result.json, best_design.json)")
    ap.add_argument("--sprawl", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build",
                                                     "apps", "sprawl"))
    a = ap.parse_args()
    result = json.load(open(os.path.join(a.dir, "result.json")))
    best = result["best"]
    spec = result["spec_json"]
    variant = next(v for v in spec["variants"] if v["name"] == best["variant"])
    params = spec["parameters"] + variant.get("parameters", [])
    work = os.path.join(a.dir, "sensitivity")
    os.makedirs(work, exist_ok=True)

    def score(path, value, tag):
        design = os.path.join(work, tag + ".json")
        subprocess.run([a.sprawl, "design", os.path.join(a.dir, "best_design.json"), "--set", "%s=%r" % (path, value),
                        "--out", design], check=True)
        subprocess.run([a.sprawl, "calibrate", a.spec, "--score", design, "--out", os.path.join(work, tag), "--quiet"],
                       check=True, stdout=subprocess.DEVNULL)
        return json.load(open(os.path.join(work, tag, "score.json")))

    rows = []
    for i, p in enumerate(params):
        lo, hi = p["bounds"]
        x = best["x"][p["path"]]
        moved = {}
        for sign, name in ((-1, "minus"), (1, "plus")):
            v = min(hi, max(lo, x + sign * 0.1 * (hi - lo)))
            s = score(p["path"], v, "%02d_%s" % (i, name))
            moved[name] = {"value": v, "J": s["J"], "terms": s["terms"], "at_ref": s["at_ref"]}
        rows.append({"path": p["path"], "value": x, "step": 0.1 * (hi - lo), **moved})
        print("%-36s %.4g: J %s / %s (best %s); period-1 %s / %s" % (
            p["path"], x, moved["minus"]["J"], moved["plus"]["J"], best["J"], moved["minus"]["at_ref"]["period1"],
            moved["plus"]["at_ref"]["period1"]), flush=True)
    with open(os.path.join(a.dir, "sensitivity.json"), "w") as f:
        json.dump({"best_J": best["J"], "parameters": rows}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    sys.exit(main())
