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
    a = ap.parse_args()
    try:
        with open(a.result) as f:
            r = json.load(f)
        ev = r["evaluations"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit("calibration_pareto: %s: not a sprawl calibrate result.json (%s)" % (a.result, e))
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


if __name__ == "__main__":
    main()
