#!/usr/bin/env python3
"""How strongly the joint calibration's targets pin each parameter (docs/calibration.md, stage 4):
the best point of `sprawl calibrate` with each parameter moved by -10 % and +10 % of its range
(clamped to the bounds), each scored with the same cost J by `sprawl calibrate SPEC --score`.

    build/apps/sprawl calibrate data/calibration/joint.json --out out/cal4 --jobs 2
    python3 examples/calibration_sensitivity.py data/calibration/joint.json out/cal4 [--sprawl build/apps/sprawl]
        [--relative 0.05]

--relative F moves each parameter by -F and +F of its own value instead (of its range where the
value is 0; not clamped to the search bounds, which are the calibration's, not the robot's): the
robustness target of the fidelity issue (item 3: at least 80 % of the +-5 % one-at-a-time
neighbours keep period-1 at the reference period and no failed run at the in-band periods);
the last line counts them. When the search's robust term ran these neighbours itself
(robustness.mode "one_at_a_time", identify/calibrate.h), the moved values are read from the best
point's robust_runs in result.json, so the check and the search share one definition of a
neighbour (the formula here is the same one, for searches without that mode).

Writes DIR/sensitivity.json (DIR/robustness.json with --relative) (J, its terms and the 130 ms metrics of every moved point) and prints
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
    ap.add_argument("--relative", type=float, default=0.0,
                    help="move by +-F of each value (robustness), not by +-10 %% of the range")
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

    # The search's own neighbours (mode one_at_a_time): (path, sign) -> value.
    searched = {}
    for k, r in enumerate(best.get("robust_runs", [])):
        if "moved" in r:
            searched[(r["moved"]["path"], -1 if k % 2 == 0 else 1)] = r["moved"]["value"]
    rows = []
    for i, p in enumerate(params):
        lo, hi = p["bounds"]
        x = best["x"][p["path"]]
        moved = {}
        step = (a.relative * abs(x) if x != 0 else a.relative * (hi - lo)) if a.relative > 0 else 0.1 * (hi - lo)
        for sign, name in ((-1, "minus"), (1, "plus")):
            v = x + sign * step if a.relative > 0 else min(hi, max(lo, x + sign * step))
            if a.relative > 0 and lo >= 0:
                v = max(v, 0.0)  # as identify/calibrate.cpp perturbed(): no negative drag or length
            if a.relative > 0 and (p["path"], sign) in searched:
                rel = spec.get("robustness", {}).get("relative")
                if rel != a.relative:
                    sys.exit("--relative %r differs from the spec's robustness.relative %r" % (a.relative, rel))
                v = searched[(p["path"], sign)]
            s = score(p["path"], v, "%02d_%s" % (i, name))
            moved[name] = {"value": v, "J": s["J"], "terms": s["terms"], "at_ref": s["at_ref"],
                           "robust": bool(s["at_ref"].get("period1")) and s["terms"]["failed"] == 0}
        rows.append({"path": p["path"], "value": x, "step": step, **moved})
        print("%-36s %.4g: J %s / %s (best %s); period-1 %s / %s" % (
            p["path"], x, moved["minus"]["J"], moved["plus"]["J"], best["J"], moved["minus"]["at_ref"]["period1"],
            moved["plus"]["at_ref"]["period1"]), flush=True)
    kept = sum(r[n]["robust"] for r in rows for n in ("minus", "plus"))
    print("neighbours that keep period-1 at the reference and no failed in-band run: %d of %d (%.0f %%)" % (
        kept, 2 * len(rows), 100.0 * kept / max(1, 2 * len(rows))))
    name = "robustness.json" if a.relative > 0 else "sensitivity.json"
    with open(os.path.join(a.dir, name), "w") as f:
        json.dump({"best_J": best["J"], "relative": a.relative, "kept": kept, "neighbours": 2 * len(rows),
                   "parameters": rows}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    sys.exit(main())
