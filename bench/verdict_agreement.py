#!/usr/bin/env python3
"""Verdict agreement of a time step against its dt/8 reference (docs/timestep.md, "Converged verdicts").

Runs every study of the validation set (default data/studies/validation/*.json) with `sprawl doe`
twice: at simulation.dt = DT (the candidate) and at DT / RATIO (the reference), nothing else
different unless --candidate-set adds simulation keys to the candidate only (an integrator option,
say). Then compares the runs pairwise and prints the table of the criteria:

  status     the metrics status (ok, nose_dive, flip, stall, ...) agrees on every run;
  period-1   the verdict agrees on >= 95 % of the runs, and on each disagreement both residuals lie
             within 20 % of the threshold (core/metrics.h period1_tol = 0.05: 0.04 to 0.06);
  speed      within 1 % of the reference on every run that is ok in both.

Exit 0 if all three hold, 1 if not, 2 on bad input. Results stay in OUT (the doe journals resume
an interrupted study). Usage:

  bench/verdict_agreement.py [--dt 2e-4] [--ratio 8] [--out out/verdicts] [--jobs 2]
                             [--sprawl build/apps/sprawl] [--candidate-set simulation.KEY=VALUE]...
                             [--per-run] [--fresh] [STUDY.json ...]
"""
import argparse
import csv
import glob
import json
import os
import shutil
import subprocess
import sys
import time

PERIOD1_TOL = 0.05   # core/metrics.h MetricsOptions::period1_tol [-]
BAND = 0.2           # disagreements allowed within this fraction of the threshold
AGREE_MIN = 0.95     # fraction of runs whose period-1 verdict must agree
SPEED_TOL = 0.01     # relative speed difference allowed on ok runs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(msg):
    print("verdict_agreement: " + msg, file=sys.stderr)
    sys.exit(2)


def parse_value(text):
    try:
        return json.loads(text)
    except ValueError:
        return text


def write_variant(study_path, dt, extra, out_dir):
    """A copy of the study with absolute paths and simulation.dt (plus extra simulation keys)."""
    with open(study_path) as f:
        spec = json.load(f)
    here = os.path.dirname(os.path.abspath(study_path))
    base = spec.get("base", {})
    if "design" in base:
        base["design"] = os.path.normpath(os.path.join(here, base["design"]))
    design = spec.get("design", {})
    if "csv" in design:
        design["csv"] = os.path.normpath(os.path.join(here, design["csv"]))
    sim = spec.setdefault("simulation", {})
    sim["dt"] = dt
    sim.update(extra)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "study.json")
    with open(path, "w") as f:
        json.dump(spec, f, indent=1)
    return path


def run_doe(sprawl, study, out_dir, jobs):
    """The study's rows and the wall time of the doe call [s] (0 if its journal held every run)."""
    cmd = [sprawl, "doe", study, "--out", out_dir, "--jobs", str(jobs), "--quiet"]
    start = time.monotonic()
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - start
    if r.returncode != 0:
        fail("'%s' exited %d: %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    with open(os.path.join(out_dir, "results.csv")) as f:
        rows = list(csv.DictReader(f))
    return rows, wall


def num(row, key):
    v = row.get(key, "")
    try:
        return float(v)
    except ValueError:
        return float("nan")


def metrics_status(row):
    if row.get("status") == "ok":
        return "ok"
    reason = row.get("failure_reason", "") or row.get("status", "")
    return reason.split(":")[0].strip() or row.get("status", "?")


def is_period1(row):
    return row.get("period1", "").strip().lower() in ("true", "1")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("studies", nargs="*")
    ap.add_argument("--dt", type=float, default=2e-4)
    ap.add_argument("--ratio", type=float, default=8.0)
    ap.add_argument("--out", default="out/verdicts")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--candidate-set", action="append", default=[], metavar="simulation.KEY=VALUE")
    ap.add_argument("--reference-set", action="append", default=[], metavar="simulation.KEY=VALUE")
    ap.add_argument("--per-run", action="store_true", help="print every run's pair of verdicts")
    ap.add_argument("--fresh", action="store_true", help="delete the studies' output directories first")
    a = ap.parse_args()
    if not (a.dt > 0) or not (a.ratio >= 1):
        fail("--dt must be > 0 and --ratio >= 1")
    studies = a.studies or sorted(glob.glob(os.path.join(ROOT, "data", "studies", "validation", "*.json")))
    if not studies:
        fail("no study files")

    def extras(items, flag):
        out = {}
        for s in items:
            if "=" not in s or not s.startswith("simulation."):
                fail("%s '%s': expected simulation.KEY=VALUE" % (flag, s))
            k, v = s.split("=", 1)
            out[k[len("simulation."):]] = parse_value(v)
        return out

    cand_extra = extras(a.candidate_set, "--candidate-set")
    ref_extra = extras(a.reference_set, "--reference-set")
    dt_ref = float("%.12g" % (a.dt / a.ratio))  # 3e-4 / 12 is 2.5e-5, not 2.4999999999999998e-05
    tag = "".join("_%s=%s" % (k, v) for k, v in sorted(cand_extra.items()))

    pairs = []  # (study name, run index, candidate row, reference row)
    walls = [0.0, 0.0]  # wall time of the candidate's and the reference's doe calls [s]
    for study in studies:
        name = os.path.splitext(os.path.basename(study))[0]
        cdir = os.path.join(a.out, name, "dt%g%s" % (a.dt, tag))
        rdir = os.path.join(a.out, name, "dt%g_ref%s" % (dt_ref, "".join("_%s=%s" % kv for kv in sorted(ref_extra.items()))))
        if a.fresh:
            for d in (cdir, rdir):
                shutil.rmtree(d, ignore_errors=True)
        journaled = [os.path.exists(os.path.join(d, "results.csv")) for d in (cdir, rdir)]
        crow, cw = run_doe(a.sprawl, write_variant(study, a.dt, cand_extra, cdir), cdir, a.jobs)
        rrow, rw = run_doe(a.sprawl, write_variant(study, dt_ref, ref_extra, rdir), rdir, a.jobs)
        if len(crow) != len(rrow):
            fail("%s: %d candidate rows against %d reference rows" % (name, len(crow), len(rrow)))
        print("%s: %d runs, wall time %.1f s at dt %g%s, %.1f s at dt %g%s" %
              (name, len(crow), cw, a.dt, " (from its journal)" if journaled[0] else "", rw, dt_ref,
               " (from its journal)" if journaled[1] else ""), file=sys.stderr)
        walls[0] += cw
        walls[1] += rw
        for c, r in zip(crow, rrow):
            pairs.append((name, c.get("run_index", "?"), c, r))

    n = len(pairs)
    status_bad, p1_bad, p1_outside, speed_bad, speed_p1_bad = [], [], [], [], []
    ok_both = ok_p1_both = 0
    max_speed = max_speed_p1 = 0.0
    lo, hi = PERIOD1_TOL * (1 - BAND), PERIOD1_TOL * (1 + BAND)
    res_c, res_r = [], []
    cv_c, cv_r = [], []  # speed_cv (stride-to-stride speed variation) on ok runs, where both are > 0
    for name, idx, c, r in pairs:
        sc, sr = metrics_status(c), metrics_status(r)
        if sc != sr:
            status_bad.append((name, idx, sc, sr))
        pc, pr = is_period1(c), is_period1(r)
        rc, rr = num(c, "period1_residual"), num(r, "period1_residual")
        if pc != pr:
            p1_bad.append((name, idx, rc, rr))
            if not (lo <= rc <= hi and lo <= rr <= hi):
                p1_outside.append((name, idx, rc, rr))
        if sc == "ok" and sr == "ok":
            ok_both += 1
            d = abs(num(c, "speed") / num(r, "speed") - 1)
            max_speed = max(max_speed, d)
            if not d <= SPEED_TOL:
                speed_bad.append((name, idx, num(c, "speed"), num(r, "speed")))
            if pc and pr:
                ok_p1_both += 1
                max_speed_p1 = max(max_speed_p1, d)
                if not d <= SPEED_TOL:
                    speed_p1_bad.append((name, idx))
            if rc == rc and rr == rr and rr > 0:
                res_c.append(rc)
                res_r.append(rr)
            vc, vr = num(c, "speed_cv"), num(r, "speed_cv")
            if vc == vc and vr == vr and vr > 0 and vc > 0:
                cv_c.append(vc)
                cv_r.append(vr)
        if a.per_run:
            print("  %s #%s: status %s/%s, period1 %s/%s (residual %.4f/%.4f), speed %.4f/%.4f m/s" %
                  (name, idx, sc, sr, pc, pr, rc, rr, num(c, "speed"), num(r, "speed")))

    agree = (n - len(p1_bad)) / n if n else float("nan")
    ok_status = not status_bad
    ok_p1 = agree >= AGREE_MIN and not p1_outside
    ok_speed = not speed_bad
    cand = "dt %g%s" % (a.dt, "".join(" %s=%s" % kv for kv in sorted(cand_extra.items())))
    print("Candidate %s against reference dt %g (%d runs, %d studies)\n" % (cand, dt_ref, n, len(studies)))
    print("| criterion | required | measured | met |")
    print("|---|---|---|---|")
    print("| status agrees | every run | %d of %d | %s |" % (n - len(status_bad), n, "yes" if ok_status else "**no**"))
    print("| period-1 verdict agrees | >= 95 %% | %d of %d (%.1f %%) | %s |" %
          (n - len(p1_bad), n, 100 * agree, "yes" if agree >= AGREE_MIN else "**no**"))
    print("| disagreements' residuals in [%.2f, %.2f] | all | %d of %d | %s |" %
          (lo, hi, len(p1_bad) - len(p1_outside), len(p1_bad), "yes" if not p1_outside else "**no**"))
    print("| speed within 1 %% (ok in both) | every run | %d of %d (max %.2f %%) | %s |" %
          (ok_both - len(speed_bad), ok_both, 100 * max_speed, "yes" if ok_speed else "**no**"))
    print("| speed within 1 %% (period-1 in both) | (information) | %d of %d (max %.2f %%) | - |" %
          (ok_p1_both - len(speed_p1_bad), ok_p1_both, 100 * max_speed_p1))
    if res_r:
        import statistics
        ratios = sorted(c / r for c, r in zip(res_c, res_r))
        print("| period-1 residual, candidate / reference (ok runs) | (information) | median %.2f, range %.2f-%.2f | - |" %
              (statistics.median(ratios), ratios[0], ratios[-1]))
    if cv_r:
        import statistics
        cvs = sorted(c / r for c, r in zip(cv_c, cv_r))
        within = sum(1 for x in cvs if 0.5 <= x <= 2.0)
        print("| speed_cv, candidate / reference (ok runs) | (information) | median %.2f, range %.2f-%.2f; "
              "within a factor 2 on %d of %d | - |" % (statistics.median(cvs), cvs[0], cvs[-1], within, len(cvs)))
    print("\nwall time of the doe calls (--jobs %d): candidate %.1f s, reference %.1f s (ratio %.2f)" %
          (a.jobs, walls[0], walls[1], walls[1] / walls[0] if walls[0] > 0 else float("nan")))
    print("converged: %s" % ("yes" if ok_status and ok_p1 and ok_speed else "no"))
    for name, idx, sc, sr in status_bad:
        print("  status differs: %s run %s: %s against %s" % (name, idx, sc, sr))
    for name, idx, rc, rr in p1_bad:
        print("  period-1 differs: %s run %s: residual %.4f against %.4f%s" %
              (name, idx, rc, rr, "" if (name, idx, rc, rr) not in p1_outside else " (outside the band)"))
    for name, idx, vc, vr in speed_bad:
        print("  speed differs: %s run %s: %.4f against %.4f m/s (%+.2f %%)" % (name, idx, vc, vr, 100 * (vc / vr - 1)))
    return 0 if ok_status and ok_p1 and ok_speed else 1


if __name__ == "__main__":
    sys.exit(main())
