#!/usr/bin/env python3
"""Reruns docs/optimize.md's seed table: each search strategy on the outdoor designs, seeds 1..5.

For every (design, strategy, seed) it writes a spec derived from
data/optimize/outdoor_fastest_stable.json (same variables, objective, constraint and simulation
settings; base.design, seed and the strategy's keys replaced), runs `sprawl optimize` on it and
reads back the best period-1 speed and after how many distinct simulated points (in history order,
which is the same for every --jobs) a point beat the grid's best period-1 speed.

The grid reference is the 605-run Fig. 8 grid (data/studies/stiffness_x_angle.json) on the same
design and simulation settings (SIMULATION: the study's own for the default, the 3 s runs the older
designs' records were measured with). With --grid the grids are run here (605 runs per design, about
0.4 s each for the v3 default's 6 s runs, 0.17 s for the older designs' 3 s runs); without it the numbers measured that way and recorded in docs/optimize.md are used.

    python3 bench/optimize_seeds.py --sprawl build/apps/sprawl --out opt_seeds --jobs 2
    python3 bench/optimize_seeds.py --strategy multistart6 screen60_r3 --seeds 1 2 --designs outdoor_sprawl_tubing_drag
    python3 bench/optimize_seeds.py --designs outdoor_sprawl --seeds 1 2 3 4 --jobs 2 --parallel 2 --max-evaluations 300

Each run's directory holds its history, result.json and convergence.png (the CLI's figure, with
the end of the screen marked). The table goes to stdout and to OUT/table.md, the numbers to
OUT/table.json. A directory that already holds a run resumes it (nothing is simulated twice).

Bad options (--jobs, --parallel below 1 or --parallel above --jobs, a negative or repeated seed,
--max-evaluations below 1, an unknown strategy) exit 2 with a message.
"""
import argparse
import concurrent.futures
import copy
import csv
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DESIGNS = ["outdoor_sprawl", "outdoor_sprawl_tubing_drag", "outdoor_sprawl_first_estimate"]
# Each design's run settings (the spec's "simulation" section) and its grid study, so that the grid
# and the search judge a point alike: the paper-damping (v3) design settles slowly and is run as its
# studies run it (6 s, the first 4 s a transient, the design's dt 1e-4 s); the two older designs as
# their records were measured (3 s, the design's own transient and dt).
SIMULATION = {"outdoor_sprawl": {"duration": 6.0, "transient": 4.0},
              "outdoor_sprawl_tubing_drag": {"duration": 3.0}, "outdoor_sprawl_first_estimate": {"duration": 3.0}}
GRID_STUDY = "data/studies/stiffness_x_angle.json"
# Fastest period-1 (status ok, period1_residual <= 0.05) point of each design's 605-run grid
# (docs/optimize.md; rerun with --grid).
GRID_BEST = {"outdoor_sprawl": 0.4581830744955835,
             "outdoor_sprawl_tubing_drag": 0.24337555972320543, "outdoor_sprawl_first_estimate": 0.44190406552089234}

RESIDUAL = [{"response": "period1_residual", "max": 0.05}]  # core/metrics.h: period1_tol, not looser
STRATEGIES = {
    "multistart6": {"algorithm": "MULTISTART:LN_COBYLA", "starts": 6},  # the former shipped spec
    "multistart6_residual": {"algorithm": "MULTISTART:LN_COBYLA", "starts": 6, "constraints": RESIDUAL},
}
# screen<N>_r<R>[_s<step in %>][_residual][_objective|_mixed]: SCREEN+LN_COBYLA, screen N, refine R,
# refine_step S/100 (0.1 unless _s), the residual constraint (else period1 == true), refine_from
# (else "feasible").
for n in (30, 40, 50, 60, 80, 100):
    for r in (1, 2, 3, 4):
        for step in (5, 10, 20):
            for resid in (False, True):
                name = "screen%d_r%d" % (n, r) + ("" if step == 10 else "_s%d" % step) + ("_residual" if resid else "")
                STRATEGIES[name] = {"algorithm": "SCREEN+LN_COBYLA", "screen": n, "refine": r, "refine_step": step / 100.0}
                if resid:
                    STRATEGIES[name]["constraints"] = RESIDUAL
                for frm in ("objective", "mixed"):
                    STRATEGIES[name + "_" + frm] = dict(STRATEGIES[name], refine_from=frm)
# screen<N>_gp<M>_r<R>[_s<S>]_residual[_objective|_mixed]: the same with M surrogate-proposed points
# between the screen and the local searches (optimize/surrogate.h); the residual constraint always.
for n in (20, 30, 40, 60):
    for m in range(10, 140, 10):
        for r in (1, 2, 3):
            for step in (2, 5, 10):
                name = "screen%d_gp%d_r%d" % (n, m, r) + ("" if step == 10 else "_s%d" % step) + "_residual"
                STRATEGIES[name] = {"algorithm": "SCREEN+LN_COBYLA", "screen": n, "surrogate": m, "refine": r,
                                    "refine_step": step / 100.0, "constraints": RESIDUAL}
                for frm in ("objective", "mixed"):
                    STRATEGIES[name + "_" + frm] = dict(STRATEGIES[name], refine_from=frm)
                    # _c<k>: the surrogate's local points split over the k best clusters (surrogate_clusters)
                    for k in (1, 2, 3):
                        STRATEGIES[name + "_" + frm + "_c%d" % k] = dict(STRATEGIES[name], refine_from=frm,
                                                                          surrogate_clusters=k)
                        # _w<W>: a local point is proposed globally when the last W points did not improve
                        for w in (5, 10, 20):
                            STRATEGIES[name + "_" + frm + "_c%d_w%d" % (k, w)] = dict(
                                STRATEGIES[name], refine_from=frm, surrogate_clusters=k, surrogate_stall=w)
                            # _e<E>: E points bisecting towards the feasibility edge after the surrogate
                            for e in (10, 20, 30, 40, 50):
                                STRATEGIES[name + "_" + frm + "_c%d_w%d_e%d" % (k, w, e)] = dict(
                                    STRATEGIES[name], refine_from=frm, surrogate_clusters=k, surrogate_stall=w, edge=e)
STRATEGY_KEYS = ["algorithm", "starts", "screen", "refine", "refine_step", "refine_from", "surrogate",
                 "surrogate_clusters", "surrogate_stall", "edge", "constraints"]


def grid_best(sprawl, design, out, jobs):
    study = json.load(open(os.path.join(ROOT, GRID_STUDY)))
    study["name"] = "grid_" + design
    study["simulation"] = copy.deepcopy(SIMULATION[design])
    study["base"]["design"] = os.path.join(ROOT, "data/designs", design + ".json")
    path = os.path.join(out, "grid_%s.json" % design)
    json.dump(study, open(path, "w"), indent=1)
    run_dir = os.path.join(out, "grid_" + design)
    subprocess.run([sprawl, "doe", path, "--out", run_dir, "--jobs", str(jobs), "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    best = None
    for r in csv.DictReader(open(os.path.join(run_dir, "results.csv"))):
        if r["status"] == "ok" and r["period1"] == "true" and (best is None or float(r["speed"]) > best):
            best = float(r["speed"])
    return best


def run(sprawl, design, name, seed, out, jobs, max_evaluations=150):
    spec = json.load(open(os.path.join(ROOT, "data/optimize/outdoor_fastest_stable.json")))
    for k in STRATEGY_KEYS:
        spec.pop(k, None)
    spec["constraints"] = [{"response": "period1", "equals": True}]
    spec.update(copy.deepcopy(STRATEGIES[name]))
    spec["name"] = "%s_%s_seed%d" % (design, name, seed)
    spec["base"]["design"] = os.path.join(ROOT, "data/designs", design + ".json")
    spec["seed"] = seed
    spec["max_evaluations"] = max_evaluations
    spec["simulation"] = copy.deepcopy(SIMULATION[design])
    run_dir = os.path.join(out, design, name + ("" if max_evaluations == 150 else "_e%d" % max_evaluations),
                           "seed%d" % seed)
    os.makedirs(run_dir, exist_ok=True)
    # A larger budget continues the 150-point search from its journal (max_evaluations is not in the
    # spec's hash): its first 150 points are the same, and none is simulated again.
    journal = os.path.join(run_dir, "evaluations.jsonl")
    base_journal = os.path.join(out, design, name, "seed%d" % seed, "evaluations.jsonl")
    if max_evaluations > 150 and not os.path.exists(journal) and os.path.exists(base_journal):
        shutil.copyfile(base_journal, journal)
    spec_file = os.path.join(run_dir, "spec.json")
    json.dump(spec, open(spec_file, "w"), indent=1)
    subprocess.run([sprawl, "optimize", spec_file, "--out", run_dir, "--jobs", str(jobs), "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    result = json.load(open(os.path.join(run_dir, "result.json")))
    history = json.load(open(os.path.join(run_dir, "history.json")))
    return result, history


def summarize(result, history, reference):
    seen, beat, best = set(), None, None
    for row in history["rows"]:
        key = tuple(row[v["path"]] for v in history["spec"]["variables"])
        seen.add(key)
        if row["feasible"] and (best is None or row["objective"] > best):
            best = row["objective"]
        if beat is None and row["feasible"] and row["objective"] > reference:
            beat = len(seen)
    near = result.get("nearest_infeasible")
    return {"best": best, "beat_at": beat, "points": result["points"], "best_point": result["best_point"],
            "nearest_infeasible": near["distance"] if near else None}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sprawl", default=os.path.join(ROOT, "build/apps/sprawl"))
    p.add_argument("--out", default="opt_seeds")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    p.add_argument("--designs", nargs="+", default=DESIGNS, choices=DESIGNS)
    p.add_argument("--strategy", nargs="+", default=["screen30_gp120_r1_residual_mixed_c2_w10"], metavar="NAME",
                   help="the shipped spec's strategy unless given: multistart6, multistart6_residual, "
                        "screen<N>_r<R>[_s<S>][_residual][_objective|_mixed] or "
                        "screen<N>_gp<M>_r<R>[_s<S>]_residual[_objective|_mixed][_c<k>[_w<W>[_e<E>]]] (docs/optimize.md)")
    p.add_argument("--grid", action="store_true", help="run the grid studies for the reference speeds")
    p.add_argument("--max-evaluations", type=int, default=150,
                   help="the budget (150 unless given; a larger one resumes the 150-point run's journal)")
    p.add_argument("--parallel", type=int, default=1,
                   help="searches run at once, each with --jobs JOBS/PARALLEL (at least 1); the surrogate "
                        "phase is sequential, so 2 searches keep 2 cores busy where one search cannot")
    a = p.parse_args()
    if a.jobs < 1:
        p.error("--jobs %d: at least 1" % a.jobs)
    if a.parallel < 1 or a.parallel > a.jobs:
        p.error("--parallel %d: between 1 and --jobs (%d); each search gets --jobs / --parallel" % (a.parallel, a.jobs))
    if any(seed < 0 for seed in a.seeds) or len(set(a.seeds)) != len(a.seeds):
        p.error("--seeds %s: seeds are distinct integers >= 0" % " ".join(str(x) for x in a.seeds))
    if a.max_evaluations < 1:
        p.error("--max-evaluations %d: at least 1" % a.max_evaluations)
    for name in a.strategy:
        if name not in STRATEGIES:
            p.error("unknown strategy '%s'" % name)
    os.makedirs(a.out, exist_ok=True)
    reference = dict(GRID_BEST)
    if a.grid:
        for d in a.designs:
            reference[d] = grid_best(a.sprawl, d, a.out, a.jobs)
    for d in a.designs:
        if reference[d] is None:
            p.error("no grid reference recorded for %s: run with --grid" % d)
    table, lines = [], ["| design | strategy | seed | best speed (m/s) | grid best | simulations to beat the grid | "
                        "points | nearest infeasible (normalized) |", "|---|---|---|---|---|---|---|---|"]
    tasks = [(d, name, seed) for d in a.designs for name in a.strategy for seed in a.seeds]
    jobs_each = max(1, a.jobs // max(1, a.parallel))
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.parallel)) as pool:
        futures = [pool.submit(run, a.sprawl, d, name, seed, a.out, jobs_each, a.max_evaluations)
                   for d, name, seed in tasks]
        for (d, name, seed), future in zip(tasks, futures):
            result, history = future.result()
            s = summarize(result, history, reference[d])
            s.update({"design": d, "strategy": name, "seed": seed, "grid_best": reference[d]})
            table.append(s)
            line = "| %s | %s | %d | %s | %.4f | %s | %d | %s |" % (
                d, name, seed, "%.4f" % s["best"] if s["best"] is not None else "none", reference[d],
                s["beat_at"] if s["beat_at"] is not None else "**not beaten**", s["points"],
                "%.3f" % s["nearest_infeasible"] if s["nearest_infeasible"] is not None else "-")
            lines.append(line)
            print(line, flush=True)
    open(os.path.join(a.out, "table.md"), "w").write("\n".join(lines) + "\n")
    json.dump(table, open(os.path.join(a.out, "table.json"), "w"), indent=1)
    beaten = sum(1 for s in table if s["beat_at"] is not None)
    print("%d of %d runs beat the grid" % (beaten, len(table)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
