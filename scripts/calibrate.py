#!/usr/bin/env python3
"""Joint calibration of the tethered Sprawlita (docs/calibration.md, stage 4).

Stage 2/3 of the calibration scored Table 2 alone, at 130 ms, and found designs that meet it
while losing Fig. 4 (their speed keeps rising with the stride period). This script scores every
candidate on all three of issue 3's tuning targets at once, so the calibrated design is one
design:

  J = misfit_T3                                   Table 2 model column at 130 ms, sum of the six
                                                  squared z-scores (30 % sigmas,
                                                  data/measured/paper_table2.json)
    + sum_T (max(0, v_T - (1 - d) v_130) / s_v)^2 T2a, "peaking near 130 ms" with "a significant and
                                                  non-linear effect" of the stride period: the band's
                                                  edges (spec "shape_periods.in_band", 100 and 160 ms)
                                                  run at least d = weights.band_drop (5 %) slower
                                                  than 130 ms (s_v 0.01 m/s, the stride-to-stride
                                                  speed scatter of an irregular gait)
    + sum_T (max(0, v_T - max v_band) / s_v)^2    T2a, the optimum inside 100-160 ms: no period
                                                  outside the band ("out_of_band", 80, 90, 180 ms)
                                                  runs faster than the band's fastest (a run that
                                                  fails out of the band adds nothing: Fig. 4's
                                                  robot and model both stop at the ends)
    + (max(0, v_min - v_130) / s_v)^2             T2b: the robot's speed range starts at 0.42 m/s
    + w_p1 * max(0, ln(r_130 / r_max))            T2c: period-1 residual r; r_max = 0.025, half of
                                                  core/metrics.h's threshold 0.05, the margin stage 3
                                                  used so that perturbed and longer runs stay period-1
    + 1000 per failed run in the band (nose dive, flip, stall at 100, 130 or 160 ms), and
      misfit_T3 = 100 when the 130 ms run itself fails (no Table 2 metrics to score)

The weights are fixed in the spec (data/calibration/joint.json) and reported with the result;
the period-1 criterion itself is core/metrics.h's and is not changed here.

Procedure: a seeded Latin hypercube over the spec's parameters for each model variant (e.g.
lateral hip flexure off/on), every point run at 130 ms and at each shape period; then bounded
Nelder-Mead (scipy) on J from the best points of each variant; the best refined point is
written as DIR/best_design.json (a complete design file) with DIR/result.json (every
evaluation, the terms of J, the seeds). Deterministic: same spec -> same result, bit for bit.

Usage:  scripts/calibrate.py data/calibration/joint.json --out out/cal4 [--jobs 2]
Needs a built tree (build/python, /usr/bin/python3 with numpy and scipy).
"""
import argparse
import hashlib
import json
import math
import os
import random
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(msg):
    print("calibrate.py: error: " + msg, file=sys.stderr)
    sys.exit(2)


try:
    import sprawl  # PYTHONPATH first (as ctest sets it), else this tree's build/python
except ImportError:
    sys.path.append(os.path.join(ROOT, "build", "python"))
    try:
        import sprawl
    except ImportError as e:
        fail("cannot import the sprawl module (%s): build the tree first (scripts/build.sh)" % e)
try:
    from scipy.optimize import minimize
except ImportError:
    fail("scipy is missing: apt-get install python3-scipy")


def load_spec(path):
    try:
        with open(path) as f:
            spec = json.load(f)
    except (OSError, ValueError) as e:
        fail("%s: %s" % (path, e))
    if not isinstance(spec, dict):
        fail("%s: expected a JSON object" % path)
    need = ["base", "parameters", "variants", "table2", "shape_periods", "weights", "lhs", "refine"]
    for k in need:
        if k not in spec:
            fail("%s: missing key '%s'" % (path, k))
    sp = spec["shape_periods"]
    if not isinstance(sp, dict) or not all(isinstance(sp.get(k), list) for k in ("in_band", "out_of_band")):
        fail("%s: 'shape_periods' must be {\"in_band\": [...], \"out_of_band\": [...]}" % path)
    for k in ("speed_scale", "speed_min", "period1", "period1_margin", "band_drop"):
        if not isinstance(spec["weights"], dict) or not isinstance(spec["weights"].get(k), (int, float)):
            fail("%s: weights.%s must be a number" % (path, k))
    if not isinstance(spec["variants"], list) or not spec["variants"]:
        fail("%s: 'variants' must be a non-empty list" % path)
    for v in spec["variants"]:
        if not isinstance(v, dict) or not isinstance(v.get("name"), str) or \
                not isinstance(v.get("set", {}), dict) or not isinstance(v.get("parameters", []), list):
            fail("%s: each variant needs a 'name', and 'set' {...} / 'parameters' [...] if given (got %s)"
                 % (path, json.dumps(v)))
    if not isinstance(spec["parameters"], list):
        fail("%s: 'parameters' must be a list" % path)
    base = spec["base"]
    if not isinstance(base, dict) or not isinstance(base.get("design"), str) or \
            not isinstance(base.get("set", {}), dict) or not isinstance(base.get("duration", 5.0), (int, float)):
        fail("%s: 'base' needs 'design' (a path), and 'set' {...} / 'duration' (s) if given" % path)
    t2 = spec["table2"]
    if not isinstance(t2, dict) or not isinstance(t2.get("measured"), str) or not isinstance(t2.get("experiment"), str):
        fail("%s: 'table2' needs 'measured' (a path) and 'experiment' (an id)" % path)
    for k in ("in_band", "out_of_band"):
        if not all(isinstance(t, (int, float)) and t > 0 for t in sp[k]):
            fail("%s: shape_periods.%s: stride periods must be positive numbers (s)" % (path, k))
    for sec, keys in (("lhs", ("samples", "seed")), ("refine", ("starts", "max_evaluations"))):
        for k in keys:
            if not isinstance(spec[sec], dict) or not isinstance(spec[sec].get(k), int):
                fail("%s: %s.%s must be an integer" % (path, sec, k))
    if spec["lhs"]["samples"] < 1 or spec["refine"]["starts"] < 1 or spec["refine"]["max_evaluations"] < 1:
        fail("%s: lhs.samples, refine.starts and refine.max_evaluations must be at least 1" % path)
    if not isinstance(spec["refine"].get("initial_step"), (int, float)) or not 0 < spec["refine"]["initial_step"] < 1:
        fail("%s: refine.initial_step must be a number in (0, 1) (a fraction of each range)" % path)
    for p in spec["parameters"] + [q for v in spec["variants"] for q in v.get("parameters", [])]:
        b = p.get("bounds") if isinstance(p, dict) else None
        if not isinstance(p, dict) or not isinstance(p.get("path"), str) or not isinstance(b, list) or len(b) != 2 \
                or not all(isinstance(x, (int, float)) for x in b):
            fail("%s: each parameter needs a 'path' and 'bounds': [LO, HI] (got %s)" % (path, json.dumps(p)))
        lo, hi = b
        if not lo < hi:
            fail("%s: parameter %s: bounds must be increasing" % (path, p["path"]))
    return spec


class Calibration:
    def __init__(self, spec, spec_dir, jobs):
        self.spec = spec
        self.jobs = jobs
        base = spec["base"]
        self.design = os.path.normpath(os.path.join(spec_dir, base["design"]))
        if not os.path.isfile(self.design):
            fail("base.design: no such file %s" % self.design)
        self.base_set = dict(base.get("set", {}))
        self.duration = float(base.get("duration", 5.0))
        mpath = os.path.normpath(os.path.join(spec_dir, spec["table2"]["measured"]))
        try:
            with open(mpath) as f:
                m = json.load(f)
            exp = [e for e in m["experiments"] if e["id"] == spec["table2"]["experiment"]]
            if not exp:
                fail("%s: no experiment '%s'" % (mpath, spec["table2"]["experiment"]))
            self.obs = {k: {"value": float(o["value"]), "sigma": float(o["sigma"])}
                        for k, o in exp[0]["observations"].items()}
            self.t_ref = float(exp[0]["conditions"]["gait.stride_period"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            fail("%s: not a measured-data file with experiments, observations {value, sigma} and "
                 "conditions.gait.stride_period (%s: %s)" % (mpath, type(e).__name__, e))
        with open(self.design, "rb") as f:
            self.design_sha = hashlib.sha256(f.read()).hexdigest()
        self.band = [float(t) for t in spec["shape_periods"]["in_band"]]
        self.outer = [float(t) for t in spec["shape_periods"]["out_of_band"]]
        self.shape = self.band + self.outer
        self.w = spec["weights"]
        self.params = spec["parameters"]
        self.log = []  # every evaluation, in order
        self.cache = {}
        self.journal = None

    def open_journal(self, path):
        """Every run is appended to DIR/runs.jsonl as it finishes; a rerun of the same spec reads
        the runs back instead of simulating them again (resume after a crash or Ctrl-C).  The
        result is the same either way: the runs are deterministic."""
        kept = []
        if os.path.exists(path):
            with open(path) as f:
                for line in f:
                    try:
                        e = json.loads(line)
                        self.cache[e["key"]] = e["summary"]
                        kept.append(line if line.endswith("\n") else line + "\n")
                    except (ValueError, KeyError, TypeError):
                        pass  # a line cut by a crash: dropped, the run is simulated again
            # Rewrite the journal without the cut lines before appending to it.
            tmp = path + ".tmp"
            with open(tmp, "w") as f:
                f.writelines(kept)
            os.replace(tmp, path)
        self.journal = open(path, "a")
        self.lock = threading.Lock()

    def variant_params(self, variant):
        """The spec's common parameters, then the variant's own (e.g. an extension's magnitude)."""
        return self.params + variant.get("parameters", [])

    def sets(self, variant, x):
        s = dict(self.base_set)
        s.update(variant.get("set", {}))
        for p, v in zip(self.variant_params(variant), x):
            s[p["path"]] = v
        return s

    def run(self, sets):
        # A run is known by everything that defines it: the design file's bytes, the duration and
        # the overrides (so an edited design or spec never reuses a stale run).
        key = json.dumps({"design_sha256": self.design_sha, "duration": self.duration, "set": sets}, sort_keys=True)
        if key in self.cache:
            return self.cache[key]
        try:
            r = sprawl.simulate(self.design, set=sets, duration=self.duration)
        except sprawl.InputError as e:
            if e.key != "simulation.dt" or "stability limit" not in str(e):
                raise
            # The point lies where dt = simulation.dt is beyond the explicit stability limit of
            # the regularized friction (too small a v_s): not simulable at this step, so
            # infeasible, as a failed run.
            r = {"status": "invalid_dt", "failure_reason": str(e)}
        keep = {k: v for k, v in r.items() if not isinstance(v, (dict, list)) and k != "wall_time_s"}
        self.cache[key] = keep
        if self.journal:
            with self.lock:
                self.journal.write(json.dumps({"key": key, "summary": keep}) + "\n")
                self.journal.flush()
        return keep

    def evaluate_many(self, variant, xs):
        """Runs every point at the reference and shape periods (in parallel) and scores them."""
        jobs = []
        for x in xs:
            s = self.sets(variant, x)
            for t in [self.t_ref] + self.shape:
                s2 = dict(s)
                s2["gait.stride_period"] = t
                jobs.append(s2)
        try:
            with ThreadPoolExecutor(self.jobs) as ex:
                runs = list(ex.map(self.run, jobs))
        except sprawl.InputError as e:
            fail(str(e))
        out = []
        n = 1 + len(self.shape)
        for i, x in enumerate(xs):
            rs = runs[i * n:(i + 1) * n]
            out.append(self.score(variant, x, rs[0], rs[1:]))
        return out

    def score(self, variant, x, ref, shape_runs):
        w = self.w
        terms = {"misfit_t3": 0.0, "shape": 0.0, "level": 0.0, "period1": 0.0, "failed": 0.0}
        band_runs, outer_runs = shape_runs[:len(self.band)], shape_runs[len(self.band):]
        failed = [r for r in [ref] + band_runs if r["status"] != "ok"]
        terms["failed"] = 1000.0 * len(failed)
        if ref["status"] == "ok":
            terms["misfit_t3"] = sum(((ref[k] - o["value"]) / o["sigma"]) ** 2 for k, o in self.obs.items())
            v = ref["speed"]
            for r in band_runs:
                if r["status"] == "ok":
                    terms["shape"] += (max(0.0, r["speed"] - (1.0 - w["band_drop"]) * v) / w["speed_scale"]) ** 2
            v_band = max([v] + [r["speed"] for r in band_runs if r["status"] == "ok"])
            for r in outer_runs:
                if r["status"] == "ok":
                    terms["shape"] += (max(0.0, r["speed"] - v_band) / w["speed_scale"]) ** 2
            terms["level"] = (max(0.0, w["speed_min"] - v) / w["speed_scale"]) ** 2
            terms["period1"] = w["period1"] * max(0.0, math.log(max(ref["period1_residual"], 1e-12) / w["period1_margin"]))
        else:
            terms["misfit_t3"] = 100.0
        j = sum(terms.values())
        rec = {
            "variant": variant["name"],
            "x": {p["path"]: xi for p, xi in zip(self.variant_params(variant), x)},
            "J": j,
            "terms": terms,
            "at_ref": {k: ref.get(k) for k in ["status", "speed", "period1", "period1_residual", "speed_cv",
                                                "delta_com_z", "delta_theta_front", "delta_theta_middle",
                                                "delta_theta_rear", "delta_pitch", "mean_pitch",
                                                "rear_body_contact_fraction"]},
            "shape_speeds": {("%g" % t): (r["speed"] if r["status"] == "ok" else None)
                             for t, r in zip(self.shape, shape_runs)},
        }
        self.log.append(rec)
        return rec


def lhs(params, n, seed):
    rng = random.Random(seed)
    cols = []
    for p in params:
        lo, hi = p["bounds"]
        perm = list(range(n))
        rng.shuffle(perm)
        cols.append([lo + (hi - lo) * (perm[i] + rng.random()) / n for i in range(n)])
    return [[cols[j][i] for j in range(len(params))] for i in range(n)]


def main():
    ap = argparse.ArgumentParser(description="Joint calibration of Sprawlita against T2 and T3 (docs/calibration.md)")
    ap.add_argument("spec")
    ap.add_argument("--out", default="calibrate_out")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sensitivity", action="store_true",
                    help="also score the best point with each parameter moved by -10 %% and +10 %% of its range "
                         "(DIR/sensitivity.json): how strongly the targets pin each parameter")
    a = ap.parse_args()
    if a.jobs < 1:
        fail("--jobs must be at least 1")
    spec = load_spec(a.spec)
    os.makedirs(a.out, exist_ok=True)
    cal = Calibration(spec, os.path.dirname(os.path.abspath(a.spec)), a.jobs)
    cal.open_journal(os.path.join(a.out, "runs.jsonl"))
    t0 = time.time()
    starts = []
    for vi, variant in enumerate(spec["variants"]):
        xs = lhs(cal.variant_params(variant), int(spec["lhs"]["samples"]), int(spec["lhs"]["seed"]) + vi)
        recs = []
        chunk = 50
        for i in range(0, len(xs), chunk):
            recs += cal.evaluate_many(variant, xs[i:i + chunk])
            print("lhs %s: %d/%d points, best J %.2f (%.0f s)" % (variant["name"], len(recs), len(xs),
                  min(r["J"] for r in recs), time.time() - t0), flush=True)
        recs.sort(key=lambda r: r["J"])
        for r in recs[:int(spec["refine"]["starts"])]:
            starts.append((variant, [r["x"][p["path"]] for p in cal.variant_params(variant)], r["J"]))

    refined = []
    for k, (variant, x0, j0) in enumerate(starts):
        lo = [p["bounds"][0] for p in cal.variant_params(variant)]
        hi = [p["bounds"][1] for p in cal.variant_params(variant)]

        def to_x(u):
            return [l + (h - l) * min(1.0, max(0.0, ui)) for ui, l, h in zip(u, lo, hi)]
        u0 = [(xi - l) / (h - l) for xi, l, h in zip(x0, lo, hi)]
        best = {"J": j0, "x": x0}

        def f(u):
            r = cal.evaluate_many(variant, [to_x(u)])[0]
            if r["J"] < best["J"]:
                best.update(J=r["J"], x=to_x(u))
            return r["J"]
        step = float(spec["refine"]["initial_step"])
        simplex = [u0] + [[ui + (step if i == d else 0.0) * (1 if ui + step <= 1 else -1) for i, ui in enumerate(u0)]
                          for d in range(len(u0))]
        minimize(f, u0, method="Nelder-Mead",
                 options={"maxfev": int(spec["refine"]["max_evaluations"]), "initial_simplex": simplex,
                          "xatol": 1e-3, "fatol": 0.05})
        print("refine %d/%d (%s): J %.2f -> %.2f (%.0f s)" % (k + 1, len(starts), variant["name"], j0, best["J"],
              time.time() - t0), flush=True)
        refined.append((best["J"], variant, best["x"]))
    refined.sort(key=lambda t: t[0])
    jbest, variant, xbest = refined[0]
    best_rec = cal.evaluate_many(variant, [xbest])[0]
    result = {"spec": spec, "best": best_rec, "refined": [{"J": j, "variant": v["name"],
              "x": {p["path"]: xi for p, xi in zip(cal.variant_params(v), x)}} for j, v, x in refined],
              "evaluations": cal.log}
    with open(os.path.join(a.out, "result.json"), "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    design = sprawl.design(cal.design, set=cal.sets(variant, xbest))
    with open(os.path.join(a.out, "best_design.json"), "w") as f:
        json.dump(design, f, indent=2)
        f.write("\n")
    if a.sensitivity:
        params = cal.variant_params(variant)
        rows = []
        for i, p in enumerate(params):
            span = p["bounds"][1] - p["bounds"][0]
            xs = []
            for sign in (-1, 1):
                x = list(xbest)
                x[i] = min(p["bounds"][1], max(p["bounds"][0], x[i] + sign * 0.1 * span))
                xs.append(x)
            lo_rec, hi_rec = cal.evaluate_many(variant, xs)
            rows.append({"path": p["path"], "value": xbest[i], "step": 0.1 * span,
                         "minus": {"J": lo_rec["J"], "terms": lo_rec["terms"], "at_ref": lo_rec["at_ref"]},
                         "plus": {"J": hi_rec["J"], "terms": hi_rec["terms"], "at_ref": hi_rec["at_ref"]}})
            print("sensitivity %-36s %.4g: J %.2f / %.2f (best %.2f); misfit %.2f / %.2f; period-1 %s / %s" % (
                p["path"], xbest[i], lo_rec["J"], hi_rec["J"], best_rec["J"], lo_rec["terms"]["misfit_t3"],
                hi_rec["terms"]["misfit_t3"], lo_rec["at_ref"]["period1"], hi_rec["at_ref"]["period1"]), flush=True)
        with open(os.path.join(a.out, "sensitivity.json"), "w") as f:
            json.dump({"best_J": best_rec["J"], "parameters": rows}, f, indent=1)
            f.write("\n")
    print("best: variant %s, J %.2f %s" % (variant["name"], best_rec["J"], json.dumps(best_rec["terms"])))
    print(json.dumps(best_rec["at_ref"]))
    print("shape speeds", json.dumps(best_rec["shape_speeds"]))
    print("wrote %s/best_design.json and result.json (%d evaluations, %.0f s)" % (a.out, len(cal.log), time.time() - t0))


if __name__ == "__main__":
    main()
