#!/usr/bin/env python3
"""What phase-averaged traces add to explain's detection limits (docs/explain.md, "Phase-averaged traces").

`sprawl synth` data with nothing hidden from DESIGN (default: the tubing-drag design,
data/designs/sprawlita_tubing_drag.json, on which the documented limits were measured; the default
design until 2026-12-20), one experiment per stride period of --periods, short runs, --noise relative noise, recorded twice from the same
runs: (a) the Table 2 scalars only, (b) the same scalars plus the phase-averaged traces of
--traces at --bins bins (simulation.phase_bins). `sprawl explain --no-calibrate` on each gives the
detection limit of every candidate of --candidates; the fits are cut short (--scan 2,
--max-evaluations 3, --fold-evaluations 1): the limits do not depend on the fit, only on the
baseline, the experiments and the sigmas. Prints one row per candidate and writes
OUT/trace_detection_limits.json. Usage:

  bench/trace_detection_limits.py [--sprawl build/apps/sprawl] [--out out/trace_limits]
      [--design data/designs/sprawlita_tubing_drag.json] [--periods 0.12,0.14] [--duration 1.6] [--transient 0.6]
      [--bins 8] [--traces pitch,com_z,hip_front,hip_middle,hip_rear,fz_front,fz_middle,fz_rear]
      [--candidates valve_delay,tether_drag,com_offset] [--noise 0.02] [--seed 1] [--jobs 1]
      [--hide valve_delay.delay=0.0002,...] [--seeds 1,2]

With --hide, each PATH=VALUE (under extensions.) is also hidden in the truth (one case each, seeds
--seeds), and `sprawl explain --no-calibrate --candidates <all of --candidates>` with its default fit
says what it names, from the scalars and from the scalars plus traces: a check by simulation of the
linearized limits (a response that is not smooth in the magnitude, like valve_delay's, which moves
the valve's rise by whole integration steps, makes a secant through a tiny probe meaningless).
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLE2 = ["speed", "delta_com_z", "delta_theta_front", "delta_theta_middle", "delta_theta_rear", "delta_pitch",
          "mean_pitch"]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("trace_detection_limits: failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr[-2000:]))
    return p


def limits(args, tag, observables, bins, sets=(), seed=None, fit=False):
    exp = {"name": "trace_limits_" + tag, "observables": observables,
           "simulation": {"duration": args.duration, "transient": args.transient, "phase_bins": bins},
           "experiments": [{"id": "T%d" % round(1000 * float(t)), "conditions": {"gait.stride_period": float(t)}}
                           for t in args.periods.split(",")]}
    exp_path = os.path.join(args.out, tag + "_experiments.json")
    with open(exp_path, "w") as f:
        json.dump(exp, f, indent=1)
    measured = os.path.join(args.out, tag + "_measured.json")
    cmd = [args.sprawl, "synth", args.design, "--experiments", exp_path, "--noise", str(args.noise), "--seed",
           str(args.seed if seed is None else seed), "--out", measured]
    for s in sets:
        cmd += ["--set", s]
    run(cmd)
    report = os.path.join(args.out, tag + "_report.json")
    cmd = [args.sprawl, "explain", args.design, "--set", "simulation.duration=%g" % args.duration, "--set",
           "simulation.transient=%g" % args.transient, "--measured", measured, "--out", report, "--no-calibrate",
           "--jobs", str(args.jobs), "--candidates", args.candidates, "--figure",
           os.path.join(args.out, tag + "_residuals.png")]
    if not fit:
        cmd += ["--scan", "2", "--max-evaluations", "3", "--fold-evaluations", "1"]
    t0 = time.time()
    run(cmd)
    secs = time.time() - t0
    with open(report) as f:
        r = json.load(f)
    with open(measured) as f:
        n = sum(len(e["observations"]) for e in json.load(f)["experiments"])
    return {"observations": n, "cause": r["cause"], "runs": r["runs"], "seconds": secs,
            "fitted": {c["id"]: c.get("params") for c in r["candidates"]},
            "limits": {c["id"]: c["detection_limit"] for c in r["candidates"]},
            "reasons": {c["id"]: c.get("detection_limit_reason") for c in r["candidates"]}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--out", default=os.path.join("out", "trace_limits"))
    ap.add_argument("--design", default=os.path.join(ROOT, "data", "designs", "sprawlita_tubing_drag.json"))
    ap.add_argument("--periods", default="0.12,0.14")
    ap.add_argument("--duration", type=float, default=1.6)
    ap.add_argument("--transient", type=float, default=0.6)
    ap.add_argument("--bins", type=int, default=8)
    ap.add_argument("--traces", default="pitch,com_z,hip_front,hip_middle,hip_rear,fz_front,fz_middle,fz_rear")
    ap.add_argument("--candidates", default="valve_delay,tether_drag,com_offset")
    ap.add_argument("--noise", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--hide", default="")
    ap.add_argument("--seeds", default="1,2")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    scalars = limits(args, "scalars", TABLE2, 0)
    traces = limits(args, "traces", TABLE2 + ["trace_" + t for t in args.traces.split(",")], args.bins)
    print("%d observations (scalars) vs %d (with traces at %d bins); %d / %d runs, %.0f / %.0f s" %
          (scalars["observations"], traces["observations"], args.bins, scalars["runs"], traces["runs"],
           scalars["seconds"], traces["seconds"]))
    for cid in args.candidates.split(","):
        a, b = scalars["limits"].get(cid), traces["limits"].get(cid)
        fa = "%.4g %s" % (a["value"], a["unit"]) if a else "null (%s)" % scalars["reasons"].get(cid)
        fb = "%.4g %s" % (b["value"], b["unit"]) if b else "null (%s)" % traces["reasons"].get(cid)
        ratio = " (x%.3g)" % (b["delta"] / a["delta"]) if a and b and a["delta"] else ""
        print("%-14s scalars %-24s with traces %s%s" % (cid, fa, fb, ratio))
    cases = []
    for hide in [h for h in args.hide.split(",") if h]:
        path, value = hide.split("=")
        sets = ["extensions.%s.enabled=true" % path.split(".")[0], "extensions." + hide]
        for seed in [int(x) for x in args.seeds.split(",")]:
            row = {"hidden": hide, "seed": seed}
            for tag, obs, bins in (("scalars", TABLE2, 0),
                                   ("traces", TABLE2 + ["trace_" + t for t in args.traces.split(",")], args.bins)):
                r = limits(args, "%s_%s_s%d" % (tag, path.replace(".", "_"), seed), obs, bins, sets, seed, True)
                cid = path.split(".")[0]
                fitted = (r["fitted"].get(cid) or {}).get("extensions." + path)
                row[tag] = {"cause": r["cause"], "fitted": fitted, "runs": r["runs"], "seconds": r["seconds"]}
            cases.append(row)
            print("hidden %s seed %d: scalars -> %s (fitted %s, %d runs, %.0f s); traces -> %s (fitted %s, %d runs, "
                  "%.0f s)" % (hide, seed, row["scalars"]["cause"], row["scalars"]["fitted"], row["scalars"]["runs"],
                               row["scalars"]["seconds"], row["traces"]["cause"], row["traces"]["fitted"],
                               row["traces"]["runs"], row["traces"]["seconds"]))
    with open(os.path.join(args.out, "trace_detection_limits.json"), "w") as f:
        json.dump({"args": vars(args), "scalars": scalars, "traces": traces, "cases": cases}, f, indent=1)


if __name__ == "__main__":
    main()
