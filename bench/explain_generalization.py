#!/usr/bin/env python3
"""Measure how well `sprawl explain` generalizes (issue 19 section 1; docs/explain.md, "Generalization").

Reads a case grid (default data/explain_cases/generalization.json: designs, experiment sets, the
candidates' small and realistic magnitudes with their sources, nuisance shifts, and grids whose
product is the case list). For each selected case: `sprawl synth` data from the design with the
candidate hidden (or nothing, or a nuisance shift) at the case's noise and seed, then `sprawl
explain` from the design as given, bounded by --max-time. A finished case keeps its report in
OUT/cases/ID/ and is not rerun (resumable). A rerun (a changed time limit, --rerun-incomplete, or a
deleted report after a rule change) reads back the simulations of its run journal
OUT/cases/ID/journal.jsonl; a case changed in anything else (design, experiments, overrides,
explain arguments) starts a new journal. After a change of the simulator's physics, delete the
journals (explain cannot tell).

Scoring (issue 19 section 1, never loosened):
- realistic magnitude: right = the hidden cause named, or `ambiguous` listing it;
- small magnitude: the same, or `none` when the report's detection limit for the hidden candidate
  is in the hidden departure's direction and larger than it (a limit that is null does not count);
- null (nothing hidden) and nuisance (a calibrated parameter off, nothing hidden) cases: right =
  `none`; a named cause or `ambiguous` is a false cause;
- `incomplete` (time limit) or a failed explain is counted as incomplete, never as right.
The parameter error is the named departure against the hidden one (relative), for cases whose
cause is the hidden one. Writes a markdown summary to stdout and OUT/summary.json; --docs replaces
the generated part of docs/explain.md's "Generalization" section (between its markers).

  bench/explain_generalization.py [--grid FILE] [--out DIR] [--cases PATTERN[,PATTERN]] [--max-cases N]
                                  [--jobs N] [--max-time S] [--list] [--rerun-incomplete] [--docs] [--paired]
"""
import argparse
import datetime
import fnmatch
import itertools
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from explain_bench import RunError, explain_cmd, magnitude, paired, run_checked, synth_cmd, timed_report, \
    value_at  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_GRID = os.path.join(ROOT, "data", "explain_cases", "generalization.json")
DOCS = os.path.join(ROOT, "docs", "explain.md")
BEGIN = "<!-- generalization:begin (bench/explain_generalization.py --docs) -->"
END = "<!-- generalization:end -->"
# Registry baselines (docs/explain.md, "Detection limits"): the value at which a candidate changes nothing.
BASELINE = {"tether_drag": 0.0, "hip_tubing_drag": 0.0, "ground_compliance": "infinity", "valve_delay": 0.0,
            "pressure_asymmetry": 1.0, "lateral_hip_flexure": "infinity", "com_offset": 0.0}

KEYS = {
    "top": {"name", "source", "simulation", "max_time", "explain_args", "designs", "observables", "experiment_sets",
            "candidates", "nuisances", "grids"},
    "simulation": {"duration", "transient", "note"},
    "experiment_set": {"note", "experiments"},
    "candidate": {"param", "realistic", "small", "realistic_if_enabled", "small_if_enabled", "tied", "source"},
    "nuisance": {"sets", "relative", "source"},
    "grid": {"name", "designs", "experiments", "hidden", "magnitudes", "nuisance", "noise", "seeds"},
}


def bad(msg):
    sys.stderr.write("explain_generalization: %s\n" % msg)
    sys.exit(2)


def check_keys(obj, kind, where):
    if not isinstance(obj, dict):
        bad("%s: expected an object" % where)
    for k in obj:
        if k not in KEYS[kind]:
            bad("%s: unknown key '%s' (expected one of %s)" % (where, k, ", ".join(sorted(KEYS[kind]))))


def load_grid(path):
    try:
        with open(path) as f:
            g = json.load(f)
    except OSError as e:
        bad("cannot read the case grid %s: %s" % (path, e.strerror))
    except json.JSONDecodeError as e:
        bad("%s: not JSON: %s" % (path, e))
    check_keys(g, "top", path)
    for k in ("designs", "experiment_sets", "candidates", "grids", "observables"):
        if k not in g:
            bad("%s: missing key '%s'" % (path, k))
    check_keys(g.get("simulation", {}), "simulation", path + ": simulation")
    for name, d in g["designs"].items():
        full = d if os.path.isabs(d) else os.path.join(ROOT, d)
        if not os.path.isfile(full):
            bad("%s: designs.%s: design file '%s' not found" % (path, name, d))
    for name, e in g["experiment_sets"].items():
        check_keys(e, "experiment_set", "%s: experiment_sets.%s" % (path, name))
        if len(e.get("experiments", [])) < 2:
            bad("%s: experiment_sets.%s.experiments: at least 2 experiments (explain's held-out cost)" % (path, name))
    for cid, c in g["candidates"].items():
        check_keys(c, "candidate", "%s: candidates.%s" % (path, cid))
        if cid not in BASELINE:
            bad("%s: candidates.%s: unknown candidate (expected one of %s)" % (path, cid, ", ".join(BASELINE)))
        for k in ("param", "realistic", "small"):
            if k not in c:
                bad("%s: candidates.%s: missing key '%s'" % (path, cid, k))
    for nid, n in g.get("nuisances", {}).items():
        check_keys(n, "nuisance", "%s: nuisances.%s" % (path, nid))
    for i, gr in enumerate(g["grids"]):
        where = "%s: grids[%d]" % (path, i)
        check_keys(gr, "grid", where)
        for k in ("designs", "experiments", "hidden", "noise", "seeds"):
            if k not in gr:
                bad("%s: missing key '%s'" % (where, k))
        for d in gr["designs"]:
            if d not in g["designs"]:
                bad("%s.designs: unknown design '%s' (expected one of %s)" % (where, d, ", ".join(g["designs"])))
        for e in gr["experiments"]:
            if e not in g["experiment_sets"]:
                bad("%s.experiments: unknown experiment set '%s'" % (where, e))
        for h in gr["hidden"]:
            if h != "none" and h not in g["candidates"]:
                bad("%s.hidden: unknown candidate '%s' (expected none or one of %s)" % (where, h,
                                                                                     ", ".join(g["candidates"])))
        for m in gr.get("magnitudes", ["realistic"]):
            if m not in ("realistic", "small"):
                bad("%s.magnitudes: unknown magnitude '%s' (expected realistic or small)" % (where, m))
        for n in gr.get("nuisance", [None]):
            if n is not None and n not in g.get("nuisances", {}):
                bad("%s.nuisance: unknown nuisance '%s'" % (where, n))
        for x in gr["noise"]:
            if not isinstance(x, (int, float)) or not 0 < x < 1:
                bad("%s.noise: %r is not a relative noise in (0, 1)" % (where, x))
        for s in gr["seeds"]:
            if not isinstance(s, int) or s < 0:
                bad("%s.seeds: %r is not a non-negative integer" % (where, s))
    return g


def design_json(g, name):
    d = g["designs"][name]
    with open(d if os.path.isabs(d) else os.path.join(ROOT, d)) as f:
        return json.load(f)


def lookup(obj, path):
    for k in path.split("."):
        obj = obj[k]
    return obj


def expand(g):
    """The case list: every grid's product, in file order, first occurrence of an id kept."""
    cases, seen = [], set()
    for gr in g["grids"]:
        for dname, ename, hidden, mag, nuis, noise, seed in itertools.product(
                gr["designs"], gr["experiments"], gr["hidden"], gr.get("magnitudes", ["realistic"]),
                gr.get("nuisance", [None]), gr["noise"], gr["seeds"]):
            if hidden == "none":
                mag = None
            cid = "%s.%s.%s%s.n%g.s%d%s" % (dname, ename, hidden, "" if mag is None else "." + mag, 100 * noise,
                                            seed, "" if nuis is None else "." + nuis)
            if cid in seen:
                continue
            seen.add(cid)
            cases.append(resolve(g, cid, dname, ename, hidden, mag, nuis, noise, seed))
    return cases


def resolve(g, cid, dname, ename, hidden, mag, nuis, noise, seed):
    design = design_json(g, dname)
    sets = {}
    case = {"id": cid, "design": g["designs"][dname], "design_name": dname, "experiments": ename,
            "hidden": hidden, "magnitude": mag, "nuisance": nuis, "noise": noise, "seed": seed}
    if nuis is not None:
        n = g["nuisances"][nuis]
        for path, v in n["sets"].items():
            sets[path] = lookup(design, path) * v if n.get("relative") else lookup(design, path) + v
    if hidden != "none":
        c = g["candidates"][hidden]
        ext = design.get("extensions", {}).get(hidden, {})
        enabled = bool(ext.get("enabled", False))
        base = ext[c["param"]] if enabled and BASELINE[hidden] != "infinity" else BASELINE[hidden]
        x = c.get(mag + "_if_enabled", c[mag]) if enabled else c[mag]
        if BASELINE[hidden] == "infinity":  # the grid gives a stiffness; its departure is the compliance
            value = x
            x = magnitude(value, "infinity")
        else:
            value = value_at(x, base)
        sets["extensions.%s.enabled" % hidden] = "true"
        sets["extensions.%s.%s" % (hidden, c["param"])] = value
        for p, ratio in c.get("tied", {}).items():
            sets["extensions.%s.%s" % (hidden, p)] = ratio * value
        case.update({"param": "extensions.%s.%s" % (hidden, c["param"]), "hidden_value": value,
                     "baseline_value": base, "hidden_departure": x})
    case["sets"] = ["%s=%s" % (k, v if isinstance(v, str) else "%.9g" % v) for k, v in sets.items()]
    return case


def experiments_file(g, ename):
    sim = g.get("simulation", {})
    return {"name": ename, "experiments": g["experiment_sets"][ename]["experiments"],
            "observables": g["observables"],
            "simulation": {"duration": sim.get("duration", 1.6), "transient": sim.get("transient", 0.6)}}


def run_case(args, g, case):
    """Synthesize and explain one case unless its report is already there; returns (report or None, note)."""
    d = os.path.join(args.out, "cases", case["id"])
    os.makedirs(d, exist_ok=True)
    spec = dict(case, max_time=args.max_time, explain_args=g.get("explain_args", []),
                experiments_file=experiments_file(g, case["experiments"]))
    report_path = os.path.join(d, "report.json")
    spec_path = os.path.join(d, "case.json")
    journal = os.path.join(d, "journal.jsonl")
    journal_key_path = os.path.join(d, "journal_key.json")
    new = json.loads(json.dumps(spec))
    if os.path.isfile(report_path) and os.path.isfile(spec_path):
        with open(spec_path) as f:
            same = json.load(f) == new
        with open(report_path) as f:
            rep = json.load(f)
        if same and not (args.rerun_incomplete and rep.get("cause") == "incomplete"):
            return rep, "kept"
    # The run journal is kept for a rerun of the same case (a changed rule, or after --max-time): it
    # reads back the simulations already made. explain refuses a journal of another design,
    # experiments or overrides, so the journal's key (the case without its time limit) is written
    # before explain runs, and a journal without it (a run killed before this rule) or with another
    # is started anew.
    key = dict(new)
    key.pop("max_time", None)
    old_key = None
    if os.path.isfile(journal_key_path):
        with open(journal_key_path) as f:
            old_key = json.load(f)
    if old_key != key and os.path.exists(journal):
        os.remove(journal)
    with open(journal_key_path, "w") as f:
        json.dump(key, f, indent=1)
    for p in (report_path, spec_path):
        if os.path.exists(p):
            os.remove(p)
    exp = os.path.join(d, "experiments.json")
    with open(exp, "w") as f:
        json.dump(spec["experiments_file"], f, indent=1)
    measured = os.path.join(d, "measured.json")
    design = os.path.join(ROOT, case["design"])
    sim = spec["experiments_file"]["simulation"]
    try:
        run_checked(synth_cmd(args.sprawl, design, exp, case["noise"], case["seed"], measured, case["sets"]))
        cmd = explain_cmd(args.sprawl, design, measured, report_path, sim["duration"], sim["transient"],
                          ["--jobs", str(args.jobs), "--max-time", "%g" % args.max_time,
                           "--journal", journal] + spec["explain_args"])
        rep, secs = timed_report(cmd, report_path, checked=True)
    except RunError as e:
        with open(os.path.join(d, "error.txt"), "w") as f:
            f.write(str(e))
        return None, "failed: " + str(e).splitlines()[0]
    rep["bench_wall_s"] = secs
    with open(report_path, "w") as f:
        json.dump(rep, f, indent=1)
    with open(spec_path, "w") as f:
        json.dump(spec, f, indent=1)
    return rep, "ran in %.0f s" % secs


def kind(case):
    if case["hidden"] == "none":
        return "null" if case["nuisance"] is None else "nuisance"
    return case["magnitude"]


def candidate_entry(rep, cid):
    return next((c for c in rep.get("candidates", []) if c.get("id") == cid), None)


def score(case, rep):
    """One row: the outcome and whether it is right by the issue's rules."""
    row = {k: case[k] for k in ("id", "design_name", "experiments", "hidden", "magnitude", "nuisance", "noise",
                                "seed")}
    row["kind"] = kind(case)
    if rep is None:
        row.update(outcome="incomplete", right=False, false_cause=False, note="explain failed")
        return row
    cause = rep["cause"]
    amb = rep.get("ambiguous") or []
    gain = rep.get("gain") or {}
    shift = rep.get("nuisance_shift") or {}
    row.update(outcome=cause, ambiguous=amb, nuisance_shift=shift.get("id"), runs=rep.get("runs"),
               elapsed_s=rep.get("elapsed_s"),
               gain=gain.get("reduction"), holdout_before=gain.get("holdout_cost_before"),
               holdout_after=gain.get("holdout_cost_after"))
    if cause == "incomplete":
        row.update(right=False, false_cause=False, provisional=rep.get("provisional_cause"))
        return row
    if row["kind"] in ("null", "nuisance"):
        row["right"] = cause == "none"
        row["false_cause"] = cause != "none"
        return row
    hid = case["hidden"]
    found = cause == hid or (cause == "ambiguous" and hid in amb)
    row["false_cause"] = not found and cause != "none"
    row["right"] = found
    c = candidate_entry(rep, hid)
    lim = c.get("detection_limit") if c else None
    if lim is not None:
        row["limit"] = lim["value"]
        row["limit_departure"] = magnitude(lim["value"], lim["baseline_value"]) if lim["baseline_value"] == \
            "infinity" else lim["delta"]
    if cause == "none" and row["kind"] == "small" and lim is not None:
        x, L = case["hidden_departure"], row["limit_departure"]
        row["right"] = x * L > 0 and abs(L) > abs(x)  # same direction and the limit above the hidden magnitude
        row["none_covered_by_limit"] = row["right"]
    if found and c is not None:
        named = (rep.get("extended_sets") or {}).get(case["param"], (c.get("params") or {}).get(case["param"]))
        row["named_value"] = named
        row["hidden_value"] = case["hidden_value"]
        xn = magnitude(named, case["baseline_value"]) if named is not None else None
        row["param_rel_error"] = None if xn is None else abs(xn - case["hidden_departure"]) / abs(
            case["hidden_departure"])
    return row


def pct(a, b):
    return "%d/%d (%.0f %%)" % (a, b, 100.0 * a / b) if b else "0/0"


def summarize(rows, g, selected, total):
    out = []
    cands = list(g["candidates"])
    cols = cands + ["none", "ambiguous", "incomplete"]
    out.append("Confusion (rows: what was hidden; columns: what explain answered; `ambiguous` cells list the pair "
               "in the per-case table):\n")
    out.append("| hidden \\ answer | " + " | ".join("`%s`" % c for c in cols) + " |")
    out.append("|---" * (len(cols) + 1) + "|")
    groups = {}
    for r in rows:
        key = "%s (%s)" % (r["hidden"], r["magnitude"]) if r["hidden"] != "none" else (
            "none (null)" if r["nuisance"] is None else "none (nuisance)")
        groups.setdefault(key, []).append(r)
    for key in sorted(groups):
        counts = {c: 0 for c in cols}
        for r in groups[key]:
            o = r["outcome"] if r["outcome"] in counts else "incomplete"
            counts[o] += 1
        out.append("| %s | " % key + " | ".join(str(counts[c]) if counts[c] else "." for c in cols) + " |")
    stats = {}
    for k in ("realistic", "small", "null", "nuisance"):
        rs = [r for r in rows if r["kind"] == k]
        stats[k] = {"cases": len(rs), "right": sum(r["right"] for r in rs),
                    # of them `none` with the hidden effect under the report's limit (small cases): no
                    # detection, the limit covers it
                    "none_under_limit": sum(bool(r.get("none_covered_by_limit")) for r in rs),
                    "false_cause": sum(r["false_cause"] for r in rs),
                    "incomplete": sum(r["outcome"] == "incomplete" for r in rs)}
    errs = [r["param_rel_error"] for r in rows if r.get("param_rel_error") is not None]
    nulls = stats["null"]["cases"] + stats["nuisance"]["cases"]
    nf = stats["null"]["false_cause"] + stats["nuisance"]["false_cause"]
    targets = {
        "realistic_right": {"target": ">= 90 %", "value": stats["realistic"]["right"],
                            "of": stats["realistic"]["cases"],
                            "met": bool(stats["realistic"]["cases"]) and
                            stats["realistic"]["right"] >= 0.9 * stats["realistic"]["cases"]},
        "null_false_cause": {"target": "<= 5 %", "value": nf, "of": nulls, "met": bool(nulls) and nf <= 0.05 * nulls},
        "param_within_25pct": {"target": "all named", "value": sum(e <= 0.25 for e in errs), "of": len(errs),
                               "met": bool(errs) and all(e <= 0.25 for e in errs)},
    }
    out.append("")
    out.append("| class | cases | right | of them `none` under the limit | false cause | incomplete |")
    out.append("|---|---|---|---|---|---|")
    for k, s in stats.items():
        out.append("| %s | %d | %s | %d | %d | %d |" % (k, s["cases"], pct(s["right"], s["cases"]),
                                                       s["none_under_limit"], s["false_cause"], s["incomplete"]))
    out.append("")
    def verdict(t):
        return "not measured (no case)" if not t["of"] else ("met" if t["met"] else "not met")

    out.append("Targets (issue 19): right cause at realistic magnitudes %s: %s, **%s**; false cause on null and "
               "nuisance cases %s: %s, **%s**; parameter within 25 %% when named (relative error of the departure "
               "from the baseline): %s, **%s**." % (
                   targets["realistic_right"]["target"], pct(stats["realistic"]["right"], stats["realistic"]["cases"]),
                   verdict(targets["realistic_right"]), targets["null_false_cause"]["target"], pct(nf, nulls),
                   verdict(targets["null_false_cause"]), pct(targets["param_within_25pct"]["value"], len(errs)),
                   verdict(targets["param_within_25pct"])))
    out.append("")
    out.append("| case | answer | right | named / hidden | rel. error | detection limit | held-out cost (gain) | runs | s |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ans = r["outcome"] + (" %s" % ",".join(r.get("ambiguous", [])) if r["outcome"] == "ambiguous" else "")
        if r.get("nuisance_shift"):
            ans += " (%s explains it)" % r["nuisance_shift"]
        if r["outcome"] == "incomplete" and r.get("provisional"):
            ans += " (provisional %s)" % r["provisional"]
        nv = "%.4g / %.4g" % (r["named_value"], r["hidden_value"]) if r.get("named_value") is not None else "-"
        re_ = "%.0f %%" % (100 * r["param_rel_error"]) if r.get("param_rel_error") is not None else "-"
        lim = "%.4g" % r["limit"] if r.get("limit") is not None else "-"
        gain = "%.4g -> %.4g (%.2f)" % (r["holdout_before"], r["holdout_after"], r["gain"]) \
            if r.get("gain") is not None else "-"
        out.append("| `%s` | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["id"], ans, "yes" if r["right"] else ("**false cause**" if r["false_cause"] else "no"), nv, re_, lim,
            gain, r.get("runs", "-"), "%.0f" % r["elapsed_s"] if r.get("elapsed_s") is not None else "-"))
    out.append("")
    out.append("%d of the grid's %d cases run (%d selected); the rest not run." % (len(rows), total, selected))
    return "\n".join(out), {"stats": stats, "targets": targets, "param_rel_errors": errs}


def paired_rows(case_id, rep):
    """The held-out rule's statistics of one report (docs/explain.md, "The held-out rule, measured"): per fit,
    dBIC, the old margin 2 sqrt(2n), the gain D over the baseline, its noise standard error and its sample one;
    then the best eligible fit (the report's holdout_paired_best) against each fit within ambiguity_bic of it
    (D = the other's held-out cost minus the best's)."""
    b = rep.get("baseline") or {}
    bz = b.get("holdout_z")
    if not bz:
        return [], []
    n = len(bz)
    crit = rep.get("criteria", {})
    sd = crit.get("holdout_sd", 2.0)
    fits = [c for c in rep.get("candidates", []) + rep.get("nuisance_shifts", []) if c.get("holdout_z")]
    rows = []
    for c in fits:
        d, se, sse, mse, pse = paired(bz, c["holdout_z"], b.get("holdout_pick_var"), c.get("holdout_pick_var"))
        rep_p = c.get("holdout_paired_baseline") or {}
        if rep_p and abs(rep_p["difference"] - d) > 1e-6 * max(1.0, abs(d)):
            bad("%s: %s: holdout_paired_baseline %g, recomputed %g" % (case_id, c["id"], rep_p["difference"], d))
        if rep_p and abs(rep_p["se"] - se) > 1e-6 * max(1.0, se):
            bad("%s: %s: holdout_paired_baseline se %g, recomputed %g" % (case_id, c["id"], rep_p["se"], se))
        rows.append({"case": case_id, "fit": c["id"], "n": n, "delta_bic": c["delta_bic"],
                     "old_margin": sd * math.sqrt(2 * n), "D": d, "se": se, "measurement_se": mse, "pick_se": pse,
                     "sample_se": sse,
                     "z": d / se if se > 0 else None, "z_sample": d / sse if sse > 0 else None,
                     "beats": c.get("beats_baseline")})
    rivals = []
    # The rivals' rule pairs with the best ELIGIBLE fit (beats the baseline, profile excludes no effect), which
    # the report names in every other fit's holdout_paired_best; not the lowest-BIC fit, which may be ineligible.
    names = {c["holdout_paired_best"]["best"] for c in fits if c.get("holdout_paired_best")}
    if len(names) > 1:
        bad("%s: holdout_paired_best names %s: expected one best eligible fit" % (case_id, sorted(names)))
    best = next((c for c in fits if c["id"] in names), None)
    if best is not None:
        for c in fits:
            if c is best or c["bic"] - best["bic"] >= crit.get("ambiguity_bic", 6.0):
                continue
            d, se, sse, mse, pse = paired(c["holdout_z"], best["holdout_z"], c.get("holdout_pick_var"),
                                          best.get("holdout_pick_var"))
            rep_p = c.get("holdout_paired_best") or {}
            if rep_p and abs(rep_p["difference"] - d) > 1e-6 * max(1.0, abs(d)):
                bad("%s: %s: holdout_paired_best %g, recomputed %g" % (case_id, c["id"], rep_p["difference"], d))
            if rep_p and abs(rep_p["se"] - se) > 1e-6 * max(1.0, se):
                bad("%s: %s: holdout_paired_best se %g, recomputed %g" % (case_id, c["id"], rep_p["se"], se))
            rivals.append({"case": case_id, "best": best["id"], "fit": c["id"], "dbic": c["bic"] - best["bic"],
                           "best_delta_bic": best["delta_bic"], "old_margin": sd * math.sqrt(2 * n), "D": d,
                           "se": se, "measurement_se": mse, "pick_se": pse, "sample_se": sse, "z": d / se if se > 0 else None,
                           "z_sample": d / sse if sse > 0 else None})
    return rows, rivals


def fold_row(case_id, rep):
    """The fold refits of one report (docs/explain.md "Fold refits: the start"): over the baseline and every fit,
    how many refits there are, how many moved off the full fit, how many started from another point of the
    full fit's (start_from_pool; reports before 2026-12-24 have none), how many the sweeps took below their
    start, and how many fitted models' held-out cost equals their training cost (every refit unmoved: a
    held-out z that is a training residual; a baseline without parameters is not counted there)."""
    models = [rep.get("baseline") or {}] + rep.get("candidates", []) + rep.get("nuisance_shifts", [])
    models = [m for m in models if m.get("fold_refits")]
    refits = [f for m in models for f in m["fold_refits"]]
    # A model without free parameters (the baseline with nothing calibrated) has nothing to refit: its
    # held-out cost is its training cost exactly, not a training residual standing in for a prediction.
    fitted = [m for m in models if not (m is rep.get("baseline") and not m.get("parameters"))]
    def train(m):  # the baseline's training cost is its "cost"
        return m["train_cost"] if "train_cost" in m else m["cost"]

    same = sum(1 for m in fitted if abs(m["holdout_cost"] - train(m)) <= 1e-9 * max(1.0, train(m)))
    return {"case": case_id, "models": len(models), "refits": len(refits),
            "moved": sum(1 for f in refits if f.get("moved")),
            # the sweeps' own work: a training cost below the start's (the full fit's before 2026-12-24)
            "swept_lower": sum(1 for f in refits if f["train_cost"] < f.get("train_cost_at_start",
                                                                              f["train_cost_at_full_fit"])),
            "from_pool": sum(1 for f in refits if f.get("start_from_pool")) if refits and all(
                "start_from_pool" in f for f in refits) else None,
            "holdout_equals_train": same}


def fold_text(frows):
    out = ["| case | models | fold refits | moved | started from the pool | sweeps lowered the cost | "
           "held-out == train |", "|---|---|---|---|---|---|---|"]
    tot = {"models": 0, "refits": 0, "moved": 0, "from_pool": 0, "swept_lower": 0, "holdout_equals_train": 0}
    for r in frows:
        out.append("| `%s` | %d | %d | %d | %s | %d | %d |" % (
            r["case"], r["models"], r["refits"], r["moved"], "-" if r["from_pool"] is None else r["from_pool"],
            r["swept_lower"], r["holdout_equals_train"]))
        for k in tot:
            tot[k] = None if tot[k] is None or r[k] is None else tot[k] + r[k]
    out.append("| all | %d | %d | %d | %s | %d | %d |" % (
        tot["models"], tot["refits"], tot["moved"], "-" if tot["from_pool"] is None else tot["from_pool"],
        tot["swept_lower"], tot["holdout_equals_train"]))
    return "\n".join(out)


def paired_text(rows, rivals):
    def f(v, fmt="%.2f"):
        return "-" if v is None else fmt % v

    out = ["| case | fit | dBIC | old margin | D (gain) | measurement SE | pick SE | SE | D / SE | sample SE | "
           "D / sample SE | beats (report) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append("| `%s` | `%s` | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["case"], r["fit"], f(r["delta_bic"], "%.1f"), f(r["old_margin"]), f(r["D"]), f(r["measurement_se"]),
            f(r["pick_se"]), f(r["se"]), f(r["z"]), f(r["sample_se"]), f(r["z_sample"]), "yes" if r["beats"] else "no"))
    out += ["", "| case | best eligible (its dBIC) | other fit | BIC above best | old margin | D (other - best) | "
            "measurement SE | pick SE | SE | D / SE | sample SE | D / sample SE |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rivals:
        out.append("| `%s` | `%s` (%s) | `%s` | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["case"], r["best"], f(r["best_delta_bic"], "%.1f"), r["fit"], f(r["dbic"]), f(r["old_margin"]),
            f(r["D"]), f(r["measurement_se"]), f(r["pick_se"]), f(r["se"]), f(r["z"]), f(r["sample_se"]),
            f(r["z_sample"])))
    return "\n".join(out)


def write_docs(text):
    with open(DOCS) as f:
        s = f.read()
    if BEGIN not in s or END not in s:
        bad("%s: the markers of the Generalization section are missing (%s ... %s)" % (DOCS, BEGIN, END))
    head, rest = s.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    with open(DOCS, "w") as f:
        f.write(head + BEGIN + "\n" + text + "\n" + END + tail)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.split("\n")[1:]))
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build", "apps", "sprawl"))
    ap.add_argument("--grid", default=DEFAULT_GRID, help="the case grid (JSON)")
    ap.add_argument("--out", default=os.path.join("out", "explain_generalization"))
    ap.add_argument("--cases", default="*", help="comma-separated glob patterns over case ids (default: all)")
    ap.add_argument("--max-cases", type=int, default=0, help="run at most N of the selected cases (0: all)")
    ap.add_argument("--jobs", type=int, default=1, help="explain's --jobs (the report does not depend on it)")
    ap.add_argument("--max-time", type=float, default=None, help="explain's --max-time per case [s] (default: the "
                    "grid's max_time)")
    ap.add_argument("--list", action="store_true", help="list the selected case ids and stop")
    ap.add_argument("--rerun-incomplete", action="store_true", help="rerun kept cases whose answer was incomplete")
    ap.add_argument("--docs", action="store_true", help="write the summary into docs/explain.md (Generalization)")
    ap.add_argument("--paired", action="store_true", help="also print the held-out rule's paired statistics of "
                    "every fit (and write OUT/paired.json)")
    args = ap.parse_args()
    if args.max_cases < 0:
        bad("--max-cases: %d is negative" % args.max_cases)
    if args.jobs < 1:
        bad("--jobs: %d is not a positive number of jobs" % args.jobs)
    g = load_grid(args.grid)
    if args.max_time is None:
        args.max_time = float(g.get("max_time", 600))
    if not args.max_time > 0:
        bad("--max-time: %g; a case must not run forever (give a positive limit)" % args.max_time)
    cases = expand(g)
    pats = args.cases.split(",")
    sel = [c for c in cases if any(fnmatch.fnmatchcase(c["id"], p) for p in pats)]
    if not sel:
        bad("--cases: '%s' matches none of the %d case ids (see --list)" % (args.cases, len(cases)))
    if args.max_cases:
        sel = sel[:args.max_cases]
    if args.list:
        print("\n".join(c["id"] for c in sel))
        return
    if not os.access(args.sprawl, os.X_OK):
        bad("--sprawl: '%s' is not an executable (build it: cmake --build build --target sprawl)" % args.sprawl)
    rows, prow, privals, frows = [], [], [], []
    for i, case in enumerate(sel):
        rep, note = run_case(args, g, case)
        row = score(case, rep)
        rows.append(row)
        if rep is not None:
            pr, pv = paired_rows(case["id"], rep)
            prow += pr
            privals += pv
            frows.append(fold_row(case["id"], rep))
        sys.stderr.write("[%d/%d] %s: %s (%s)\n" % (i + 1, len(sel), case["id"], row["outcome"], note))
    text, agg = summarize(rows, g, len(sel), len(cases))
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    chosen = "`--cases %s`" % args.cases if len(args.cases) <= 80 else "the ids below, by `--cases`"
    header = ("Measured %s: %d cases of `%s` (%s, `--max-time %g`, explain `--jobs %d`)." %
              (date, len(rows), os.path.relpath(args.grid, ROOT), chosen, args.max_time, args.jobs))
    print(header + "\n\n" + text)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump({"date": date, "grid": os.path.relpath(args.grid, ROOT), "cases_pattern": args.cases,
                   "max_time": args.max_time, "jobs": args.jobs, "cases_in_grid": len(cases), "rows": rows, **agg},
                  f, indent=1)
    if args.paired:
        print("\n" + paired_text(prow, privals) + "\n\n" + fold_text(frows))
        with open(os.path.join(args.out, "paired.json"), "w") as f:
            json.dump({"fits": prow, "rivals": privals, "folds": frows}, f, indent=1)
    if args.docs:
        write_docs(header + "\n\n" + text)


if __name__ == "__main__":
    main()
