#!/usr/bin/env python3
"""Do explain's fold refits refit? (docs/explain.md "Fold refits", issue 19)

A small simulated case, the simulator's hidden-effect test of the tether drag
(tests/apps/explain_test.cpp) with the calibration on: the Table 2 fit design with a tether drag
of 0.15 N*s/m hidden, stride periods 100, 130 and 160 ms, the seven Table 2 observables at 2 %
noise (seed 3), 1.6 s runs (0.6 s transient); explain with the default calibration
(pneumatics.p_max), so the candidate has 2 free parameters and the baseline 1, candidate
tether_drag only, no nuisance shift, --scan 5 --starts 1, and --fold-evaluations B for each B given. Prints, per model (baseline, candidates, shift), the
training cost, the held-out cost and per fold the fold's training cost at the full fit and after
the refit, its held-out cost and whether the refit moved (reports without `fold_refits`, made by
a binary before it, show only held-out against training cost).

    bench/explain_fold_probe.py --evals 6,24 --out out/fold_probe
    bench/explain_fold_probe.py --sprawl OLD_BINARY --evals 6,30 --out out/fold_probe_old
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

EXPERIMENTS = {
    "name": "explain_fold_probe (docs/explain.md 'Fold refits'): three stride periods, 1.6 s runs",
    "observables": ["speed", "delta_com_z", "delta_theta_front", "delta_theta_middle", "delta_theta_rear",
                    "delta_pitch", "mean_pitch"],
    "simulation": {"duration": 1.6, "transient": 0.6},
    "experiments": [{"id": "T%03d" % int(round(1000 * t)), "conditions": {"gait.stride_period": t}}
                    for t in (0.10, 0.13, 0.16)],
}


def rows(report):
    models = [("baseline", report["baseline"], report["baseline"]["cost"])]
    for c in report.get("candidates", []) + report.get("nuisance_shifts", []):
        models.append((c["id"], c, c["train_cost"]))
    out = []
    for name, m, train in models:
        out.append("%s: train %.2f, held-out %.2f%s" % (name, train, m["holdout_cost"],
                                                          "  (held-out == train)" if abs(m["holdout_cost"] - train) < 1e-9 else ""))
        for k, f in enumerate(m.get("fold_refits", [])):
            out.append("  fold %d: train %.2f at the full fit -> %.2f refitted (%s, %d evaluations, %d sweeps), held-out %.2f"
                       % (k, f["train_cost_at_full_fit"], f["train_cost"], "moved" if f["moved"] else "NOT moved",
                          f["evaluations"], f["sweeps"], f["holdout_cost"]))
    out.append("cause %s; runs %d (%s), %.0f s" % (report["cause"], report["runs"],
                                                   ", ".join("%s %d" % (p, n) for p, n in report["runs_by_phase"].items()
                                                             if p.endswith("/folds")), report["elapsed_s"]))
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--evals", default="6", help="--fold-evaluations values, comma separated")
    ap.add_argument("--out", default="out/fold_probe")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    design = os.path.join(ROOT, "data", "designs", "sprawlita_table2_fit.json")
    exp = os.path.join(a.out, "experiments.json")
    with open(exp, "w") as f:
        json.dump(EXPERIMENTS, f, indent=1)
    measured = os.path.join(a.out, "measured.json")
    subprocess.run([a.sprawl, "synth", design, "--set", "extensions.tether_drag.enabled=true", "--set",
                    "extensions.tether_drag.c=0.15", "--experiments", exp, "--noise", "0.02", "--seed", "3",
                    "--out", measured], check=True, stdout=subprocess.DEVNULL)
    for b in a.evals.split(","):
        report = os.path.join(a.out, "report_B%s.json" % b)
        t0 = time.time()
        subprocess.run([a.sprawl, "explain", design, "--measured", measured, "--candidates", "tether_drag", "--nuisance", "none",
                        "--scan", "5", "--starts", "1", "--fold-evaluations", b, "--jobs", str(a.jobs),
                        "--out", report], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(report) as f:
            r = json.load(f)
        print("## --fold-evaluations %s (%.0f s)" % (b, time.time() - t0))
        print(rows(r))
        print()
        sys.stdout.flush()


if __name__ == "__main__":
    main()
