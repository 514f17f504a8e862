#!/usr/bin/env python3
"""Per-pair geometry probe (issue 17 item 1): can the front legs' length and hip height lengthen
the front swing toward Table 2's model column (40.4 deg) while the gait stays period-1?

    build/apps/sprawl doe data/studies/pair_geometry_probe.json --out out/pair_geom --jobs 1
    python3 examples/pair_geometry_probe.py out/pair_geom/results.csv

38 runs of 4 s at dt 5e-5 s (about 40 s on one core). Prints the table of docs/validation.md,
"Per-pair geometry probe": per point the front length offset, the front hips' height relative
to the middle and rear hips, status, period-1 (residual; the criterion is the simulator's own,
0.05), speed and the three leg swings against Table 2's model column (data/measured/paper_table2.json).
Standard library only.
"""
import csv
import sys

TABLE2_MODEL = {"front": 40.4, "middle": 30.6, "rear": 15.5}  # deg, Table 2, model column


def main(path):
    rows = list(csv.DictReader(open(path)))
    print("| front length offset (mm) | front hip height rel. middle/rear (mm) | status | period-1 (residual) "
          "| speed (m/s) | swing front / middle / rear (deg) | mean pitch (deg) |")
    print("|---|---|---|---|---|---|---|")
    best = None
    for r in rows:
        dl = float(r["legs.front.length_offset"]) * 1000
        rel = (float(r["hips.front_z_offset"]) - float(r["hips.middle_z_offset"])) * 1000
        num = lambda k: float(r[k]) if r[k] not in ("", "null") else float("nan")
        p1 = r["period1"] == "true"
        sw = [num("delta_theta_" + k) for k in ("front", "middle", "rear")]
        print("| %+.0f | %+.1f | %s | %s (%.3f) | %.3f | %.1f / %.1f / %.1f | %.2f |" % (
            dl, rel, r["status"], "yes" if p1 else "no", num("period1_residual"), num("speed"), *sw,
            num("mean_pitch")))
        if p1 and r["status"] == "ok" and (best is None or sw[0] > best[0]):
            best = (sw[0], dl, rel, sw, num("speed"))
    if best:
        print("\nlongest period-1 front swing: %.1f deg (Table 2 model %.1f) at front length %+.0f mm, front hip %+.1f mm; "
              "middle %.1f (%.1f), rear %.1f (%.1f) deg, speed %.3f m/s" % (
                  best[0], TABLE2_MODEL["front"], best[1], best[2], best[3][1], TABLE2_MODEL["middle"], best[3][2],
                  TABLE2_MODEL["rear"], best[4]))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/pair_geom/results.csv")
