#!/usr/bin/env python3
"""Do explain's fold refits refit? (docs/explain.md "Fold refits", issue 19)

A small simulated case, the simulator's hidden-effect test of the tether drag
(tests/apps/explain_test.cpp) with the calibration on: the Table 2 fit design with a tether drag
of 0.15 N*s/m hidden, stride periods 100, 130 and 160 ms, the seven Table 2 observables at 2 %
noise (seed 3), synthesized from 1.6 s runs (0.6 s transient) while explain runs the design's own
5 s runs (3 s transient), so the fits never reach the truth's cost; explain with the default calibration
(pneumatics.p_max), so the candidate has 2 free parameters and the baseline 1, candidate
tether_drag only, no nuisance shift, --scan 5 --starts 1, and --fold-evaluations B for each B given. Prints, per model (baseline, candidates, shift), the
training cost, the held-out cost and per fold the fold's training cost at the full fit and after
the refit, its held-out cost and whether the refit moved (reports without `fold_refits`, made by
a binary before it, show only held-out against training cost).

    bench/explain_fold_probe.py --evals 6,24 --out out/fold_probe
    bench/explain_fold_probe.py --sprawl OLD_BINARY --evals 6,30 --out out/fold_probe_old

With --scan REPORT (the diagnosis of docs/explain.md "Fold refits"): no explain; instead one
model of an explain report (--model baseline, a candidate id or shift:PATH), its full fit moved by
+-offsets of the unit box (--offsets) along each free parameter and, for two, along the diagonal and
the anti-diagonal, each point simulated under every experiment of --measured with `sprawl simulate`
(the report's design and --set of explain); prints every fold's training cost against the full
fit's (a negative entry is a lower point the refit could have found) and the report's refits:

    bench/explain_fold_probe.py --scan out/fold_probe/report_B6.json --measured out/fold_probe/measured.json \
        --model tether_drag --bounds extensions.tether_drag.c=0:1,pneumatics.p_max=309400:418600

The bounds must be the ones explain used (the report does not record them): the calibrated
pneumatics.p_max within +-15 % of the design's (apps/explain_command.cpp), a candidate's from
core/extensions.cpp candidate_registry(). Every parameter of the model needs bounds (or --couple);
a value outside its bounds is an error. A scan whose full-fit fold costs differ from the report's
train_cost_at_full_fit (another design, --set or binary than explain's) says so loudly on stderr.

Known limit of the probe (not rerun): its explain runs the design's own 5 s runs (3 s transient)
against data synthesized from 1.6 s runs (0.6 s transient), so no fit reaches the truth's cost
(train 285 where the truth costs about n = 21; docs/explain.md "Fold refits"). Its numbers measure
the fold refits on a poor fit, which is what they were used for; they are not a model of a good one.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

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


def unit(v, lo, hi, log):
    return (math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)) if log else (v - lo) / (hi - lo)


def value(u, lo, hi, log):
    u = min(1.0, max(0.0, u))
    return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log else lo + u * (hi - lo)


def die(msg):
    """Bad input or a failed run: a message naming the file and key, exit 2 (no traceback)."""
    print("explain_fold_probe.py: " + msg, file=sys.stderr)
    sys.exit(2)


class SprawlFailed(Exception):
    pass


def run_sprawl(cmd):
    """One sprawl command's stdout; a failure raises SprawlFailed with its command line and
    sprawl's stderr (die() in the main thread reports it once)."""
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SprawlFailed("sprawl failed (exit %d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr.strip()))
    return p.stdout


def scan(a):
    """Fine scans of one model's fold training costs around its full fit (docs/explain.md "Fold
    refits", the diagnosis): each free parameter alone, and for two the diagonal and the
    anti-diagonal, at +-offsets of the unit box; every point is one `sprawl simulate` per experiment
    (all folds' training costs from the same runs)."""
    if not a.measured:
        die("--scan needs --measured (the measured data of %s)" % a.scan)
    report, measured = load_json(a.scan), load_json(a.measured)
    exps = measured.get("experiments") if isinstance(measured, dict) else None
    if not isinstance(exps, list) or not exps:
        die("%s: no 'experiments' list" % a.measured)
    for i, e in enumerate(exps):
        for key in ("conditions", "observations"):
            if not isinstance(e, dict) or not isinstance(e.get(key), dict):
                die("%s: experiments[%d] has no '%s' object" % (a.measured, i, key))
    folds_in_report = report.get("criteria", {}).get("folds")
    if a.folds > 0:
        k = a.folds
        if folds_in_report is not None and folds_in_report != k:
            print("WARNING: --folds %d but %s was made with %d folds" % (k, a.scan, folds_in_report), file=sys.stderr)
    elif folds_in_report is not None:
        k = int(folds_in_report)
    else:
        k = min(len(exps), 5)
    if a.model == "baseline":
        model, fixed, key = need(report, "baseline", a.scan), [], "calibrated"
    else:
        models = need(report, "candidates", a.scan) + report.get("nuisance_shifts", [])
        model = next((c for c in models if c.get("id") == a.model), None)
        if model is None:
            die("%s: no candidate or shift with id '%s' (ids: %s)"
                % (a.scan, a.model, ", ".join(str(c.get("id")) for c in models)))
        fixed = [] if a.model.startswith("shift:") else ["extensions.%s.enabled=true" % a.model]
        key = "params"
    for need_key in (key, "fold_refits"):
        if need_key not in model:
            die("%s: model '%s' has no '%s' (an incomplete report, or one made before fold_refits)"
                % (a.scan, a.model, need_key))
    values = dict(model[key])
    if not a.bounds:
        die("--scan needs --bounds PATH=LO:HI[:log],... for the free parameters of '%s' (%s)"
            % (a.model, ", ".join(values)))
    bounds = {}
    for b in a.bounds.split(","):
        try:
            path, rng = b.split("=")
            parts = rng.split(":")
            if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
                raise ValueError(rng)
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            die("--bounds: '%s' is not PATH=LO:HI[:log]" % b)
        if not lo < hi or (len(parts) == 3 and lo <= 0):
            die("--bounds: '%s' needs LO < HI (and LO > 0 with log)" % b)
        bounds[path] = (lo, hi, len(parts) == 3)
    for p in bounds:
        if p not in values:
            die("--bounds: '%s' is not a parameter of '%s' (%s)" % (p, a.model, ", ".join(values)))
    for p in values:
        if p not in bounds and p not in a.couple_of:
            die("'%s' of model '%s' has neither --bounds nor --couple (it would be held fixed)" % (p, a.model))
    free = [p for p in values if p in bounds]
    for p in free:
        lo, hi, _ = bounds[p]
        if not lo <= values[p] <= hi:
            die("'%s' = %s lies outside its --bounds %s:%s" % (p, json.dumps(values[p]), json.dumps(lo), json.dumps(hi)))
    coupled = {}
    for p, src in a.couple_of.items():
        if p not in values:
            die("--couple: '%s' is not a parameter of '%s'" % (p, a.model))
        if src not in free:
            die("--couple: '%s=%s': the source '%s' is not a free parameter (give it --bounds)" % (p, src, src))
        if values[src] == 0:
            die("--couple: '%s=%s': the source is 0 at the full fit, no ratio to keep" % (p, src))
        coupled[p] = values[p] / values[src]
    u0 = {p: unit(values[p], *bounds[p]) for p in free}

    def sets_at(u):
        s = list(fixed)
        for p in values:
            if p in free:
                v = values[p] if u[p] == u0[p] else value(u[p], *bounds[p])
            elif p in coupled:
                src = a.couple_of[p]
                v = coupled[p] * (values[src] if u[src] == u0[src] else value(u[src], *bounds[src]))
            else:
                v = values[p]
            s.append("%s=%s" % (p, json.dumps(v)))
        return s

    def exp_cost(args):
        sets, e = args
        cmd = [a.sprawl, "simulate", a.design] + sum([["--set", x] for x in a.set + sets], [])
        cmd += sum([["--set", "%s=%s" % (p, json.dumps(v))] for p, v in e["conditions"].items()], [])
        s = json.loads(run_sprawl(cmd))
        c = 0.0
        for name, o in e["observations"].items():
            x = s.get(name)
            z = (x - o["value"]) / o["sigma"] if isinstance(x, (int, float)) and math.isfinite(x) else 100.0
            c += z * z
        return c

    dirs = [{p: 1.0} for p in free]
    if len(free) == 2:
        dirs += [{free[0]: 1.0, free[1]: 1.0}, {free[0]: 1.0, free[1]: -1.0}]
    offs = [float(x) for x in a.offsets.split(",")]
    points = [("full fit", dict(u0))]
    for d in dirs:
        name = " ".join(("+" if s > 0 else "-") + p.split(".")[-1] for p, s in d.items())
        for o in offs:
            for sg in (-1, 1):
                u = dict(u0)
                for p, s in d.items():
                    u[p] = u0[p] + sg * s * o
                points.append(("%s %+g" % (name, sg * o), u))
    jobs = [(sets_at(u), e) for _, u in points for e in exps]
    try:
        with ThreadPoolExecutor(a.jobs) as pool:
            costs = list(pool.map(exp_cost, jobs))
    except SprawlFailed as e:
        die(str(e))
    n = len(exps)
    per = [costs[i * n:(i + 1) * n] for i in range(len(points))]
    folds = [[i for i in range(n) if i % k != j] for j in range(k)]
    print("## %s, free %s at u %s (%d runs)" % (a.model, free, ["%.4f" % u0[p] for p in free], len(jobs)))
    refits = model.get("fold_refits", [])
    base = [sum(per[0][i] for i in tr) for tr in folds]
    reported = [f["train_cost_at_full_fit"] for f in refits]
    if len(reported) != k or any(abs(b - r) > 1e-6 * max(1.0, abs(r)) for b, r in zip(base, reported)):
        print("WARNING: the recomputed fold costs at the full fit (%s) differ from the report's "
              "train_cost_at_full_fit (%s): another design, --set, bounds or binary than explain's; "
              "the scan below is not of the report's folds" % (", ".join("%.6g" % b for b in base),
                                                                   ", ".join("%.6g" % r for r in reported)),
              file=sys.stderr)
    print("fold training cost at the full fit (report: %s): %s" %
          (", ".join("%.3f" % f["train_cost_at_full_fit"] for f in refits), ", ".join("%.3f" % b for b in base)))
    print("refit (report): %s" % ", ".join("%.3f%s" % (f["train_cost"], "" if f["moved"] else " (not moved)") for f in refits))
    print("%-28s %s   %s" % ("point", "  ".join("fold %d: dcost" % j for j in range(k)), "all"))
    for (name, _), c in zip(points, per):
        tr = [sum(c[i] for i in f) - b for f, b in zip(folds, base)]
        print("%-28s %s   %+9.3f" % (name, "  ".join("%+13.3f" % t for t in tr), sum(c) - sum(per[0])))
    sys.stdout.flush()


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        die("%s: %s" % (path, e.strerror))
    except ValueError as e:
        die("%s: not JSON (%s)" % (path, e))


def need(obj, key, path):
    if not isinstance(obj, dict) or key not in obj:
        die("%s: no '%s'" % (path, key))
    return obj[key]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--evals", default="6", help="--fold-evaluations values, comma separated")
    ap.add_argument("--out", default="out/fold_probe")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scan", metavar="REPORT", help="instead: fine scans of one model's fold training costs around "
                    "its full fit in REPORT (an explain report of --measured)")
    ap.add_argument("--measured", help="with --scan: the measured data of REPORT")
    ap.add_argument("--design", default=os.path.join(ROOT, "data", "designs", "sprawlita_table2_fit.json"))
    ap.add_argument("--model", default="baseline", help="with --scan: baseline, a candidate id or shift:PATH")
    ap.add_argument("--bounds", default="", help="with --scan: PATH=LO:HI[:log],... of the model's free parameters")
    ap.add_argument("--couple", default="", help="with --scan: PATH=OF,... (a coupled path moves with OF)")
    ap.add_argument("--set", action="append", default=[], help="with --scan: PATH=VALUE of every run (as explain's)")
    ap.add_argument("--offsets", default="0.002,0.005,0.01,0.02", help="with --scan: offsets in the unit box")
    ap.add_argument("--folds", type=int, default=0)
    a = ap.parse_args()
    try:
        run(a)
    except SprawlFailed as e:
        die(str(e))


def run(a):
    if a.scan:
        a.couple_of = {}
        for x in a.couple.split(","):
            if x:
                if x.count("=") != 1:
                    die("--couple: '%s' is not PATH=OF" % x)
                p, src = x.split("=")
                a.couple_of[p] = src
        scan(a)
        return
    os.makedirs(a.out, exist_ok=True)
    design = os.path.join(ROOT, "data", "designs", "sprawlita_table2_fit.json")
    exp = os.path.join(a.out, "experiments.json")
    with open(exp, "w") as f:
        json.dump(EXPERIMENTS, f, indent=1)
    measured = os.path.join(a.out, "measured.json")
    run_sprawl([a.sprawl, "synth", design, "--set", "extensions.tether_drag.enabled=true", "--set",
                "extensions.tether_drag.c=0.15", "--experiments", exp, "--noise", "0.02", "--seed", "3",
                "--out", measured])
    for b in a.evals.split(","):
        report = os.path.join(a.out, "report_B%s.json" % b)
        t0 = time.time()
        # Known limit (docstring): explain runs the design's 5 s runs against the 1.6 s data.
        run_sprawl([a.sprawl, "explain", design, "--measured", measured, "--candidates", "tether_drag", "--nuisance",
                    "none", "--scan", "5", "--starts", "1", "--fold-evaluations", b, "--jobs", str(a.jobs),
                    "--out", report])
        with open(report) as f:
            r = json.load(f)
        print("## --fold-evaluations %s (%.0f s)" % (b, time.time() - t0))
        print(rows(r))
        print()
        sys.stdout.flush()


if __name__ == "__main__":
    main()
