#!/usr/bin/env python3
"""Check explain's linearized detection limits by simulation (docs/explain.md, "Detection limits").

1. `sprawl synth` data from the truth design with nothing hidden (three stride periods, 1.6 s runs,
   2 % noise, the setup of tests/apps/explain_test.cpp), and `sprawl explain` on it: the detection
   limit L of each candidate.
2. For each candidate, factor F (default 1 and 3) and seed: data with the candidate hidden at F x L
   (its departure from the baseline value; a stiffness at L / F), and `sprawl explain --candidates
   ID` on it: is it named (it beats the baseline by the same BIC and held-out rules)?

At 1 x L the predicted chi-square drop equals what the rules ask for, so noise makes it a coin
toss (about half named); at 3 x L it is nine times that and should be named every time. Prints
one row per case and writes OUT/detection_limits.json. Usage:

  bench/detection_limits.py [--sprawl build/apps/sprawl] [--out out/detection_limits]
                            [--design data/designs/sprawlita_table2_fit.json] [--periods 0.10,0.13,0.16]
                            [--candidates tether_drag,valve_delay] [--factors 1,3] [--seeds 1,2,3]
                            [--noise 0.02] [--duration 1.6] [--transient 0.6] [--jobs 1]
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from explain_bench import explain_cmd, limit_magnitude, run, synth_cmd, timed_report, value_at  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_DESIGN = os.path.join(ROOT, "data", "designs", "sprawlita_table2_fit.json")
EXPERIMENTS = {
    "name": "detection",
    "experiments": [],  # one per stride period of --periods
    "observables": ["speed", "delta_com_z", "delta_theta_front", "delta_theta_middle", "delta_theta_rear",
                    "delta_pitch", "mean_pitch"],
    "simulation": {"duration": 1.6, "transient": 0.6},
}


def synth(args, sets, seed, path):
    run(synth_cmd(args.sprawl, args.design, os.path.join(args.out, "experiments.json"), args.noise, seed, path, sets),
        "detection_limits")


def explain(args, measured, report, candidates):
    cmd = explain_cmd(args.sprawl, args.design, measured, report, args.duration, args.transient,
                      ["--no-calibrate", "--jobs", str(args.jobs), "--candidates", candidates])
    return timed_report(cmd, report)


def hidden_sets(limit, factor):
    """The truth overrides that hide the candidate at factor x its limit."""
    cid = limit["param"].split(".")[1]
    value = value_at(factor * limit_magnitude(limit), limit["baseline_value"])  # a stiffness: its compliance
    return ["extensions.%s.enabled=true" % cid, "%s=%.6g" % (limit["param"], value)], value


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--out", default=os.path.join("out", "detection_limits"))
    ap.add_argument("--design", default=DEFAULT_DESIGN)
    ap.add_argument("--periods", default="0.10,0.13,0.16", help="stride periods of the experiments [s]")
    ap.add_argument("--duration", type=float, default=1.6, help="simulated time of a run [s]")
    ap.add_argument("--transient", type=float, default=0.6, help="transient left out of the metrics [s]")
    ap.add_argument("--candidates", default="tether_drag,valve_delay")
    ap.add_argument("--factors", default="1,3")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--noise", type=float, default=0.02)
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    EXPERIMENTS["simulation"] = {"duration": args.duration, "transient": args.transient}
    for t in args.periods.split(","):
        EXPERIMENTS["experiments"].append({"id": "T%d" % round(1000 * float(t)),
                                           "conditions": {"gait.stride_period": float(t)}})
    with open(os.path.join(args.out, "experiments.json"), "w") as f:
        json.dump(EXPERIMENTS, f, indent=1)
    seeds = [int(s) for s in args.seeds.split(",")]
    factors = [float(x) for x in args.factors.split(",")]

    null = os.path.join(args.out, "null.json")
    synth(args, [], seeds[0], null)
    r, secs = explain(args, null, os.path.join(args.out, "null_report.json"), args.candidates)
    print("null data (seed %d): cause %s, %d runs (%d for the limits) in %.1f s" %
          (seeds[0], r["cause"], r["runs"], r["detection_limits"]["runs"], secs))
    limits = {c["id"]: c["detection_limit"] for c in r["candidates"]}
    rows = []
    for cid, limit in limits.items():
        if limit is None:
            print("%s: no limit (%s)" % (cid, next(c for c in r["candidates"] if c["id"] == cid)
                                         .get("detection_limit_reason")))
            continue
        print("%s: limit %.4g %s (probe %.4g)" % (cid, limit["value"], limit["unit"], limit["probe"]))
        for factor in factors:
            sets, value = hidden_sets(limit, factor)
            for seed in seeds:
                tag = "%s_x%g_s%d" % (cid, factor, seed)
                measured = os.path.join(args.out, tag + ".json")
                synth(args, sets, seed, measured)
                rep, secs = explain(args, measured, os.path.join(args.out, tag + "_report.json"), cid)
                c = rep["candidates"][0]
                row = {"candidate": cid, "factor": factor, "hidden": value, "seed": seed, "cause": rep["cause"],
                       "named": rep["cause"] == cid, "fitted": c["params"][limit["param"]],
                       "delta_bic": c["delta_bic"], "holdout_gain": c["holdout_gain"],
                       # the held-out rule's paired difference against the baseline and the rule's SE
                       # (measurement and fold picks; docs/explain.md, "The held-out rule", "Fold refits:
                       # the pick's noise"): a held-out gain only when the
                       # difference > max(holdout_sd SE, holdout_floor)
                       "holdout_sd": rep["criteria"]["holdout_sd"],
                       "holdout_floor": rep["criteria"]["holdout_floor"],
                       "holdout_se": c["holdout_paired_baseline"]["se"],
                       "holdout_ratio": c["holdout_paired_baseline"]["ratio"], "runs": rep["runs"], "seconds": secs}
                rows.append(row)
                ratio = row["holdout_ratio"]
                print("  %-12s x%g (%.4g) seed %d: cause %-12s fitted %.4g  dBIC %+7.2f  held-out gain %+7.2f "
                      "(SE %.2f, %s SE; needs > %g SE and > %g)  %d runs %.0f s" %
                      (cid, factor, value, seed, row["cause"], row["fitted"], row["delta_bic"], row["holdout_gain"],
                       row["holdout_se"], "-" if ratio is None else "%.2f" % ratio, row["holdout_sd"],
                       row["holdout_floor"], row["runs"], secs))
    with open(os.path.join(args.out, "detection_limits.json"), "w") as f:
        json.dump({"limits": limits, "cases": rows}, f, indent=1)


if __name__ == "__main__":
    main()
