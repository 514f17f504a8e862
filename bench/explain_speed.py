#!/usr/bin/env python3
"""Where explain's simulations go (docs/explain.md "Speed", issue 19 section 5).

Runs the 8-experiment case of docs/validation.md (bench/explain_speed_eight.json: stride periods
80-200 ms, the Table 2 observables, 3 s runs; data from the first-estimate design with a 4 ms valve
delay hidden, seed 5) unless --report gives an explain report already made, and prints its
runs_by_phase as a markdown table: per phase kind (the baseline's calibration and folds, the
candidates' scans, each start, their folds, the profiles, the detection limits, the next
experiments, the separating experiment), then per candidate.

    bench/explain_speed.py --jobs 2 --out out/explain_speed      # synth + explain, then the table
    bench/explain_speed.py --report out/explain_speed/report.json  # the table of a report
"""
import argparse
import collections
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def kind(phase):
    """The kind of a phase key: 'ID/scan calibrated' -> 'scan calibrated', 'ID/start 2 design' -> 'start 2'."""
    if "/" not in phase:
        return phase
    owner, what = phase.split("/", 1)
    if owner == "baseline":
        return "baseline " + what
    if what.startswith("start "):
        return " ".join(what.split()[:2])
    return what


def table(report):
    runs = report["runs_by_phase"]
    secs = report.get("run_seconds_by_phase", {})
    total = report["runs"]
    by_kind = collections.OrderedDict()
    for phase, n in runs.items():
        k = kind(phase)
        r, s = by_kind.get(k, (0, 0.0))
        by_kind[k] = (r + n, s + secs.get(phase, 0.0))
    out = ["| phase | runs | share | simulation s |", "|---|---|---|---|"]
    for k, (r, s) in sorted(by_kind.items(), key=lambda kv: -kv[1][0]):
        out.append("| %s | %d | %.0f %% | %.0f |" % (k, r, 100.0 * r / max(total, 1), s))
    sim = sum(secs.values())
    out.append("| **all** | **%d** | 100 %% | %.0f |" % (total, sim))
    owners = collections.OrderedDict()
    for phase, n in runs.items():
        if "/" in phase:
            o = phase.split("/", 1)[0]
            owners[o] = owners.get(o, 0) + n
    out.append("")
    out.append("| fit | runs |")
    out.append("|---|---|")
    for o, n in owners.items():
        out.append("| %s | %d |" % (o, n))
    ms = report.get("multi_start", {})
    if "profiled" in ms:  # the lazy profiles (docs/explain.md "Profiles"): fits profiled, and skipped as unable to matter
        out.append("")
        out.append("profiles: %d fits profiled, %d skipped (neither the best eligible fit nor a rival), %d runs"
                   % (ms["profiled"], ms["profiles_skipped"], ms.get("profile_runs", 0)))
    wall = report["elapsed_s"]
    out.append("")
    out.append("wall %.0f s, %d runs, simulation seconds %.0f (summed over threads): %.2f of the wall on average"
               % (wall, total, sim, sim / wall if wall > 0 else 0.0))
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--report", help="an explain report to tabulate (no run)")
    ap.add_argument("--out", default="out/explain_speed")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.report:
        with open(a.report) as f:
            print(table(json.load(f)))
        return
    os.makedirs(a.out, exist_ok=True)
    design = os.path.join(ROOT, "data", "designs", "sprawlita_first_estimate.json")
    measured = os.path.join(a.out, "m8.json")
    report = os.path.join(a.out, "report.json")
    subprocess.run([a.sprawl, "synth", design, "--set", "extensions.valve_delay.enabled=true", "--set",
                    "extensions.valve_delay.delay=0.004", "--experiments",
                    os.path.join(HERE, "explain_speed_eight.json"), "--seed", "5", "--out", measured], check=True)
    t0 = time.time()
    subprocess.run([a.sprawl, "explain", design, "--measured", measured, "--jobs", str(a.jobs), "--out", report],
                   check=True)
    print("explain took %.0f s" % (time.time() - t0), file=sys.stderr)
    with open(report) as f:
        print(table(json.load(f)))


if __name__ == "__main__":
    main()
