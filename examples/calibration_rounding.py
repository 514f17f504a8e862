#!/usr/bin/env python3
"""The rounding target of the fidelity issue (item 3: the shipped file's values rounded to N
significant digits give the same verdicts and a speed within 0.5 %): the best point of
`sprawl calibrate` rounded, written as a design, and both run at the band's stride periods.

    build/apps/sprawl calibrate data/calibration/paper_damping_v3.json --out out/cal_pd3 --jobs 2
    python3 examples/calibration_rounding.py out/cal_pd3 --out rounded.json [--digits 4]
        [--periods 0.1 0.115 0.13 0.145 0.16] [--sprawl build/apps/sprawl]

Writes the rounded design to --out (`sprawl design DIR/best_design.json --set PATH=VALUE ...`,
the step that made data/designs/sprawlita.json, the default design since 2026-12-20) and DIR/rounding.json; prints one
line per period: status, period-1 verdict and residual, speed of both, and the speed change.
The verdicts are `sprawl simulate`'s (core/metrics.h), unchanged. Standard library only.
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", help="the --out folder of sprawl calibrate (result.json, best_design.json)")
    ap.add_argument("--out", required=True, help="the rounded design file to write")
    ap.add_argument("--digits", type=int, default=4)
    ap.add_argument("--periods", type=float, nargs="+", default=[0.1, 0.115, 0.13, 0.145, 0.16])
    ap.add_argument("--sprawl", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build",
                                                     "apps", "sprawl"))
    a = ap.parse_args()
    best = json.load(open(os.path.join(a.dir, "result.json")))["best"]
    full = os.path.join(a.dir, "best_design.json")
    rounded = {p: float("%.*g" % (a.digits, v)) for p, v in best["x"].items()}
    cmd = [a.sprawl, "design", full]
    for p, v in rounded.items():
        cmd += ["--set", "%s=%r" % (p, v)]
    subprocess.run(cmd + ["--out", a.out], check=True)

    def run(design, period):
        out = subprocess.run([a.sprawl, "simulate", design, "--set", "gait.stride_period=%r" % period], check=True,
                             capture_output=True, text=True).stdout
        s = json.loads(out)
        m = s.get("metrics", s)
        return {k: m.get(k) for k in ("status", "speed", "period1", "period1_residual")}

    rows = []
    same = True
    for t in a.periods:
        u, r = run(full, t), run(a.out, t)
        change = (100.0 * (r["speed"] / u["speed"] - 1.0) if u["speed"] and r["speed"] else None)
        verdicts = (u["status"], u["period1"]) == (r["status"], r["period1"])
        same = same and verdicts
        rows.append({"period": t, "best": u, "rounded": r, "speed_change_percent": change, "same_verdicts": verdicts})
        print("%.3f s: best %s period-1 %s (%.4f) %.4f m/s; rounded %s period-1 %s (%.4f) %.4f m/s; %s %%" % (
            t, u["status"], u["period1"], u["period1_residual"] or float("nan"), u["speed"] or float("nan"),
            r["status"], r["period1"], r["period1_residual"] or float("nan"), r["speed"] or float("nan"),
            "%+.2f" % change if change is not None else "-"), flush=True)
    print("same verdicts at every period: %s" % same)
    with open(os.path.join(a.dir, "rounding.json"), "w") as f:
        json.dump({"digits": a.digits, "x": rounded, "periods": rows, "same_verdicts": same}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    sys.exit(main())
