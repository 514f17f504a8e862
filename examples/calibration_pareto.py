#!/usr/bin/env python3
"""What the calibration's targets trade against each other (docs/calibration.md, 'Paper damping'):
every candidate a `sprawl calibrate` search evaluated (DIR/result.json, its `evaluations`), in two
panels, and the non-dominated (Pareto) set of the first.

  left:  Table 2 misfit (J's misfit_t3 at 130 ms) against Fig. 4's shape term (J's shape), for the
         candidates with no failed run at 130 ms or in the band; filled = period-1 at 130 ms
         (core/metrics.h's criterion), hollow = not; the line joins the period-1 candidates that no
         other period-1 candidate beats on both terms;
  right: the front legs' swing at 130 ms against the period-1 residual there (log), with Table 2's
         40.4 deg and the 0.05 period-1 threshold: can the front swing grow while the gait stays
         period-1?

    build/apps/sprawl calibrate data/calibration/paper_damping.json --out out/cal_pd --jobs 2
    python3 examples/calibration_pareto.py out/cal_pd/result.json docs/figures/calibration_pareto.png

With --robust (a search whose robust term runs the one-at-a-time neighbours, robustness.mode
"one_at_a_time", e.g. data/calibration/paper_damping_v3.json), the two panels are instead, for the
candidates period-1 at 130 ms with no failed run at 130 ms or in the band:

  left:  Table 2 misfit against the number of the 2P one-at-a-time +-5 % neighbours that run
         period-1 at 130 ms (J's robust runs, each candidate's `robust_runs`), with the issue's 80 %
         line; the marker says where the candidate nose-dives outside the band (J's no_failure
         periods, e.g. 90 / 180 / 200 ms), filled = Fig. 4's shape term 0 (both band ends >= 5 %
         slower, optimum inside); a line joins each nose-dive group's Pareto set among the candidates
         that meet Fig. 4's shape (more neighbours, smaller misfit);
  right: Fig. 4's shape term against the same count, same markers.

    python3 examples/calibration_pareto.py out/cal_pd3/result.json docs/figures/calibration_pareto_v3.png \
        --robust --mark 84

--mark N (repeatable, --robust only) rings evaluation N (0-based index into `evaluations`); a
marked evaluation without a numeric J, terms.misfit_t3 and terms.shape is refused by name. Prints each group's
Pareto set among all its candidates and among those with Fig. 4's shape met (evaluation,
neighbours, misfit, shape, J). The neighbour count here is J's (period-1 at
130 ms); the issue's check also asks for no failed run at 100-160 ms
(examples/calibration_sensitivity.py), which can only lower it.

Prints the Pareto set (J's terms, speed, front swing of each). matplotlib (python3-matplotlib).
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TABLE2_FRONT = 40.4   # deg, paper Table 2 (model column), front legs' swing
PERIOD1_TOL = 0.05    # core/metrics.h MetricsOptions::period1_tol


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("result", help="DIR/result.json of sprawl calibrate")
    ap.add_argument("png", help="the figure to write")
    ap.add_argument("--robust", action="store_true",
                    help="one-at-a-time neighbours kept against Table 2 misfit and Fig. 4 shape")
    ap.add_argument("--mark", type=int, action="append", default=[], help="ring evaluation N (0-based)")
    a = ap.parse_args()
    if a.mark and not a.robust:
        sys.exit("calibration_pareto: --mark needs --robust (only the --robust figure rings evaluations)")
    try:
        with open(a.result) as f:
            r = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit("calibration_pareto: %s: not a sprawl calibrate result.json (%s)" % (a.result, e))
    if not isinstance(r, dict) or not isinstance(r.get("evaluations"), list):
        sys.exit("calibration_pareto: %s: not a sprawl calibrate result.json (no 'evaluations' list in a JSON "
                 "object)" % a.result)
    ev = r["evaluations"]
    for m in a.mark:
        if not 0 <= m < len(ev):
            sys.exit("calibration_pareto: --mark %d: %s has evaluations 0-%d" % (m, a.result, len(ev) - 1))
        e = ev[m]
        t = e.get("terms") if isinstance(e, dict) else None
        missing = [k for k in ("misfit_t3", "shape")
                   if not isinstance(t, dict) or not isinstance(t.get(k), (int, float))]
        if not isinstance(e, dict) or not isinstance(e.get("J"), (int, float)):
            missing.append("J")
        if missing:
            sys.exit("calibration_pareto: --mark %d: %s: evaluations[%d] has no numeric %s" % (
                m, a.result, m, ", ".join(("terms." + k) if k != "J" else k for k in missing)))
    if a.robust:
        robust_figure(r, ev, a)
        return
    ok = [e for e in ev if e.get("terms", {}).get("failed", 1) == 0 and e.get("at_ref", {}).get("status") == "ok"]
    p1 = [e for e in ok if e["at_ref"].get("period1")]
    front = []
    for e in sorted(p1, key=lambda e: (e["terms"]["misfit_t3"], e["terms"]["shape"])):
        if not front or e["terms"]["shape"] < front[-1]["terms"]["shape"]:
            front.append(e)
    fig, (l, rt) = plt.subplots(1, 2, figsize=(11, 4.6))
    for e in ok:
        t = e["terms"]
        filled = e["at_ref"].get("period1")
        l.scatter(t["misfit_t3"], t["shape"] + 1e-3, s=18, facecolors="C0" if filled else "none", edgecolors="C0")
    l.plot([e["terms"]["misfit_t3"] for e in front], [e["terms"]["shape"] + 1e-3 for e in front], "C3-o", ms=4,
           label="Pareto set (period-1 at 130 ms)")
    best = r.get("best", {})
    if best.get("terms"):
        l.scatter(best["terms"]["misfit_t3"], best["terms"]["shape"] + 1e-3, marker="*", s=160, c="C1", zorder=5,
                  label="best J")
    l.set_xscale("log")
    l.set_yscale("log")
    l.set_xlabel("Table 2 misfit at 130 ms (sum of z^2, 6 entries, 30 % sigmas)")
    l.set_ylabel("Fig. 4 shape term + 0.001")
    l.set_title("%d of %d candidates without a failed run" % (len(ok), len(ev)))
    l.legend(fontsize=8)
    for e in ok:
        a_ = e["at_ref"]
        rt.scatter(max(a_.get("period1_residual") or 1e-4, 1e-4), a_.get("delta_theta_front") or 0, s=14,
                   facecolors="C0" if a_.get("period1") else "none", edgecolors="C0")
    rt.axhline(TABLE2_FRONT, color="C2", ls="--", label="Table 2 model: 40.4 deg")
    rt.axvline(PERIOD1_TOL, color="C3", ls=":", label="period-1 threshold 0.05")
    rt.set_xscale("log")
    rt.set_xlabel("period-1 residual at 130 ms")
    rt.set_ylabel("front legs' swing at 130 ms (deg)")
    rt.legend(fontsize=8)
    fig.suptitle(r.get("spec", r.get("name", a.result)) if isinstance(r.get("spec"), str) else "calibration trade-offs")
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print("Pareto set (period-1 at 130 ms, no failed run): Table 2 misfit, shape, speed, front swing")
    for e in front:
        print("  %.3f  %.3f  %.4f m/s  %.1f deg" % (e["terms"]["misfit_t3"], e["terms"]["shape"], e["at_ref"]["speed"],
                                                   e["at_ref"]["delta_theta_front"]))
    fronts = [e["at_ref"]["delta_theta_front"] for e in p1]
    print("front swing over the %d period-1 candidates: max %.1f deg; over all %d ok ones: max %.1f deg" % (
        len(p1), max(fronts) if fronts else float("nan"), len(ok),
        max(e["at_ref"].get("delta_theta_front") or 0 for e in ok) if ok else float("nan")))


def neighbours_kept(e):
    """The one-at-a-time neighbours of a candidate that run period-1 at 130 ms (J's robust runs)."""
    return sum(1 for x in e.get("robust_runs", []) if x.get("status") == "ok" and x.get("period1"))


def robust_figure(r, ev, a):
    if not any(e.get("robust_runs") and all("moved" in x for x in e["robust_runs"]) for e in ev):
        sys.exit("calibration_pareto: --robust: %s has no one-at-a-time robust runs (robustness.mode "
                 "one_at_a_time)" % a.result)
    ok = [(i, e) for i, e in enumerate(ev) if e.get("terms", {}).get("failed", 1) == 0
          and e.get("at_ref", {}).get("status") == "ok" and e["at_ref"].get("period1")]
    n_nb = max(len(e.get("robust_runs", [])) for e in ev)

    def dives(e):
        return tuple(sorted(float(p) for p, st in e.get("no_failure_status", {}).items() if st != "ok"))

    groups = sorted(set(dives(e) for _, e in ok), key=lambda g: (len(g), g))
    markers = ["o", "^", "s", "D", "v", "P", "X"]
    # The largest group is drawn first, small and light, so the few candidates of the others stay visible.
    size = {g: sum(1 for _, e in ok if dives(e) == g) for g in groups}
    order = sorted(range(len(groups)), key=lambda gi: -size[groups[gi]])
    fig, (l, rt) = plt.subplots(1, 2, figsize=(11.5, 4.8))
    print("Pareto sets (period-1 at 130 ms, no failed run): evaluation, neighbours kept of %d, Table 2 misfit, "
          "shape, J" % n_nb)
    for z, gi in enumerate(order):
        g = groups[gi]
        mk = markers[gi % len(markers)]
        col = "C%d" % gi
        big = size[g] == max(size.values()) and len(groups) > 1
        mem = [(i, e) for i, e in ok if dives(e) == g]
        lab = "nose dive at " + (", ".join("%g" % (1000 * p) for p in g) + " ms" if g else "none") + \
            " (%d)" % len(mem)
        for ax, term in ((l, "misfit_t3"), (rt, "shape")):
            for k, (i, e) in enumerate(mem):
                filled = e["terms"]["shape"] == 0
                ax.scatter(neighbours_kept(e), e["terms"][term] + (1e-3 if term == "shape" else 0), marker=mk,
                           s=18 if big else 40, alpha=0.45 if big else 1.0, zorder=2 + z,
                           facecolors=col if filled else "none", edgecolors=col, label=lab if k == 0 else None)

        def pareto(cands):
            front = []
            for i, e in sorted(cands, key=lambda t: (-neighbours_kept(t[1]), t[1]["terms"]["misfit_t3"])):
                if not front or e["terms"]["misfit_t3"] < front[-1][1]["terms"]["misfit_t3"]:
                    front.append((i, e))
            return front

        shaped = pareto([(i, e) for i, e in mem if e["terms"]["shape"] == 0])
        l.plot([neighbours_kept(e) for _, e in shaped], [e["terms"]["misfit_t3"] for _, e in shaped], col + "-",
               lw=1.2, zorder=2 + z)
        for name, front in (("all", pareto(mem)), ("Fig. 4 shape met", shaped)):
            print("  %s, %s:" % (lab, name))
            for i, e in front:
                print("    %3d  %2d  %.2f  %.2f  %.2f" % (i, neighbours_kept(e), e["terms"]["misfit_t3"],
                                                       e["terms"]["shape"], e["J"]))
    best = min(range(len(ev)), key=lambda i: ev[i].get("J", float("inf")))
    for ax, term in ((l, "misfit_t3"), (rt, "shape")):
        off = 1e-3 if term == "shape" else 0
        ax.scatter(neighbours_kept(ev[best]), ev[best]["terms"][term] + off, marker="*", s=170, c="k", zorder=5,
                   label="best J (evaluation %d, J %.2f)" % (best, ev[best]["J"]))
        for m in a.mark:
            ax.scatter(neighbours_kept(ev[m]), ev[m]["terms"][term] + off, marker="o", s=260, facecolors="none",
                       edgecolors="C3", lw=2, zorder=6, label="evaluation %d (J %.2f)" % (m, ev[m]["J"]))
        ax.axvline(0.8 * n_nb, color="C3", ls=":", label="80 %% of %d neighbours" % n_nb)
        ax.set_xlabel("one-at-a-time +-5 %% neighbours period-1 at 130 ms (of %d)" % n_nb)
    l.set_ylabel("Table 2 misfit at 130 ms (sum of z^2, 6 entries)")
    rt.set_ylabel("Fig. 4 shape term + 0.001 (0: both ends >= 5 % slower)")
    rt.set_yscale("log")
    l.set_title("%d of %d candidates period-1, no failed run; filled = Fig. 4 shape met" % (len(ok), len(ev)),
                fontsize=9)
    l.legend(fontsize=7)
    rt.legend(fontsize=7)
    fig.suptitle(r.get("spec") if isinstance(r.get("spec"), str) else "calibration trade-offs")
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)


if __name__ == "__main__":
    main()
