#!/usr/bin/env python3
"""What pitches the nose up before a skipped front touchdown? (issue 17 item 4; docs/validation.md,
"The default's misses", bullet "Nose dives at 180 and 200 ms")

Runs `sprawl simulate DESIGN --trajectory` at each stride period of --periods, with the valve duty
set one of three ways (one factor at a time):
  --duty-mode design   the design's gait.duty at every period (the shipped run parameter);
  --duty-mode vent     the vent phase (1 - duty) T held at --hold (s): duty = 1 - hold / T;
  --duty-mode open     the valve-open phase duty T held at --hold (s): duty = hold / T;
plus any --set PATH=VALUE passed through to every run (e.g. legs.rear.length_offset=-0.003).
Then reduces each run's trajectory CSV (docs/trajectory.md) per front leg and stride, the stride
of a leg starting at its own valve opening (L1 with tripod A at k T, R1 half a period later):
  pitch0, z0  body pitch [deg, > 0 nose up] and body COM height [m] at the valve opening
  contact     fraction of the stride the foot carries a normal force
  td          touchdown after the opening, fraction of the stride (none: never)
  stop_air    the piston reaches its extended stop (>= piston.stroke) while the foot has not
              touched the ground since the opening: the stroke is used up before touchdown
              (the foot may still land later and stay down)
  skipped     stop_air and a contact fraction <= SKIP_CONTACT (0.16): the touchdown is missed,
              not only late (at 130 ms a normal stride's contact is 0.365)
  planted     a contact fraction > SKIP_CONTACT; a stride neither skipped nor planted (short
              contact without the stop, or none) is counted in neither group
  L_<src>     nose-up angular impulse about the body COM over the half stride before the opening
              [mN*m*s], of the ground forces on the front, middle, rear feet and the body corners:
              the integral of -(r x F) . lateral, r from the body COM to the contact point,
              lateral = (-sin yaw, cos yaw, 0) (a rotation about +lateral lowers the nose). Gravity
              acts at the robot's COM and the tether at the box's rear centre; neither is in the CSV,
              both are left out, so the sum is the ground's share only. The sums are over the
              CSV's samples (simulation.record_rate, 1 kHz in the shipped designs), each sample's
              force held for the time to the next sample, not over every 0.1 ms step, so a
              touchdown spike shorter than a sample is under- or over-weighted.
  ext_<pair>  over the same half stride, the piston extension [mm] of the other tripod's leg of each
              pair (the tripod that opened half a stride before) while its foot is on the ground:
              the integral of max(piston_xd, 0) over the planted samples; dpitch_prev the pitch
              change over that half stride [deg]. With three feet planted the body's pitch is set
              by the legs' lengths, so this says which pair's push lifts the nose.
Strides are counted from --from (s) until the first front body-corner contact of the run (t_dive)
or the end.
Criteria (status, period1) are the summary's, core/metrics.h's, unchanged.

    bench/nose_dive_probe.py --periods 0.13,0.16,0.17,0.18,0.19,0.2 --duty-mode design --out out/nose/design
    bench/nose_dive_probe.py --periods 0.17,0.18,0.19,0.2 --duty-mode vent --hold 0.073151 --out out/nose/vent
    bench/nose_dive_probe.py --reduce out/nose/design/T0.180.csv --period 0.18 --strides --profile --stats

--stats: per run, the regression the docs quote (stride_stats: the simple and the partial slopes
of the pitch change on the pistons' extensions, the lag-1 correlation of pitch0, the means and sds).

--profile (with --reduce): over the planted front strides, the mean pitch and the leg's piston
extension at phases 0, 0.05 .. 0.5 of its stride, grouped by whether the other front leg, opening
at 0.5, then skips its touchdown or plants; and the mean touchdown phase and piston extension.

Bad input (a missing or unreadable design, a period outside (0, 1] s, a duty outside (0, 1), a
malformed --set, a CSV without the columns it needs, a key sprawl rejects) exits 2 with a message;
a failed sprawl run exits 1 with its stderr. Needs numpy (run it with /usr/bin/python3 on Debian).
"""
import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
FRONT = ("L1", "R1")
PAIRS = {"front": ("L1", "R1"), "middle": ("L2", "R2"), "rear": ("L3", "R3")}
CORNERS = {"corner_front": ("FL", "FR"), "corner_rear": ("RL", "RR")}
OTHER_TRIPOD = {"L1": ("R1", "L2", "R3"), "R1": ("L1", "R2", "L3")}  # docs/trajectory.md: A = L1 R2 L3
STROKE_TOL = 1e-5  # [m] the extended stop counts as reached within 0.01 mm of the stroke (estimated)
# [-] a stride with at most this contact fraction has missed its touchdown: the bound the trace
# reading at 180 ms used (docs/validation.md, "Nose dives at 180 and 200 ms"; estimated, between
# the skipped strides' 0-0.14 and the planted ones' >= 0.24)
SKIP_CONTACT = 0.16


class BadInput(Exception):
    pass


def die_bad(msg):
    print("nose_dive_probe: " + msg, file=sys.stderr)
    sys.exit(2)


def parse_periods(text):
    try:
        periods = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise BadInput("--periods: '%s' is not a comma-separated list of seconds" % text)
    if not periods:
        raise BadInput("--periods: empty")
    for p in periods:
        if not (0.0 < p <= 1.0) or not math.isfinite(p):
            raise BadInput("--periods: %g s is outside (0, 1]" % p)
    return periods


def parse_sets(items):
    out = []
    for s in items or []:
        if "=" not in s or s.startswith("=") or s.endswith("="):
            raise BadInput("--set: '%s' is not PATH=VALUE" % s)
        out.append(s)
    return out


def load_design(path):
    try:
        with open(path) as f:
            d = json.load(f)
    except OSError as e:
        raise BadInput("design %s: %s" % (path, e.strerror))
    except json.JSONDecodeError as e:
        raise BadInput("design %s: not JSON (%s)" % (path, e))
    try:
        return float(d["gait"]["duty"]), float(d["piston"]["stroke"])
    except (KeyError, TypeError, ValueError):
        raise BadInput("design %s: needs gait.duty and piston.stroke" % path)


def duty_for(mode, hold, design_duty, period):
    if mode == "design":
        duty = design_duty
    elif mode == "vent":
        duty = 1.0 - hold / period
    else:
        duty = hold / period
    if not (0.0 < duty < 1.0):
        raise BadInput("--duty-mode %s --hold %g at %g s gives duty %g, outside (0, 1)" % (mode, hold, period, duty))
    return duty


def read_csv(path):
    import numpy as np
    try:
        with open(path) as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except OSError as e:
        raise BadInput("trajectory %s: %s" % (path, e.strerror))
    except ValueError as e:
        raise BadInput("trajectory %s: not a numeric CSV (%s)" % (path, e))
    cols = {name: data[:, i] for i, name in enumerate(header) if i < data.shape[1]}
    need = ["t", "x", "y", "z", "pitch", "yaw"]
    for leg in PAIRS["front"] + PAIRS["middle"] + PAIRS["rear"]:
        need += ["foot_%s_%s" % (leg, c) for c in ("fx", "fy", "fz", "px", "py", "pz")]
    for leg in PAIRS["front"] + PAIRS["middle"] + PAIRS["rear"]:
        need += ["piston_x_" + leg, "piston_xd_" + leg]
    for c in ("FL", "FR", "RL", "RR"):
        need += ["corner_%s_%s" % (c, k) for k in ("fx", "fy", "fz", "px", "py", "pz")]
    missing = [n for n in need if n not in cols]
    if missing:
        raise BadInput("trajectory %s: missing column(s) %s" % (path, ", ".join(missing[:5])))
    if data.shape[0] < 3:
        raise BadInput("trajectory %s: fewer than 3 samples" % path)
    return cols


def nose_up_moment(cols, name):
    """-(r x F) . lateral for the contact `name` (foot_L1, corner_FL), per sample [N*m]."""
    import numpy as np
    fx, fy, fz = cols[name + "_fx"], cols[name + "_fy"], cols[name + "_fz"]
    on = (fx != 0) | (fy != 0) | (fz != 0)
    rx = np.where(on, cols[name + "_px"] - cols["x"], 0.0)
    ry = np.where(on, cols[name + "_py"] - cols["y"], 0.0)
    rz = np.where(on, cols[name + "_pz"] - cols["z"], 0.0)
    s, c = np.sin(cols["yaw"]), np.cos(cols["yaw"])
    tx = ry * fz - rz * fy
    ty = rz * fx - rx * fz
    return -(-s * tx + c * ty)


def reduce(cols, period, stroke, t_from):
    import numpy as np
    t = cols["t"]
    # The force in a row acts over the step from its t to the next row's (docs/trajectory.md).
    dt = np.append(np.diff(t), 0.0)
    pitch = np.degrees(cols["pitch"])
    moments = {}
    for pair, legs in PAIRS.items():
        moments[pair] = sum(nose_up_moment(cols, "foot_" + l) for l in legs)
    for pair, cs in CORNERS.items():
        moments[pair] = sum(nose_up_moment(cols, "corner_" + c) for c in cs)
    front_corner = (cols["corner_FL_fz"] > 0) | (cols["corner_FR_fz"] > 0)
    i_dive = int(np.argmax(front_corner)) if np.any(front_corner) else None
    t_dive = float(t[i_dive]) if i_dive is not None else None
    t_end = t_dive if t_dive is not None else float(t[-1])

    def angular_impulse(m, a, b):
        sel = (t >= a) & (t < b)
        return float(np.sum(m[sel] * dt[sel]))

    strides = []
    for leg, phase in (("L1", 0.0), ("R1", 0.5)):
        k = 0
        while True:
            t0 = (k + phase) * period
            k += 1
            if t0 + period > t_end + 1e-9:
                break
            if t0 < t_from:
                continue
            sel = (t >= t0) & (t < t0 + period)
            fz = cols["foot_%s_fz" % leg][sel]
            px = cols["piston_x_" + leg][sel]
            ts = t[sel]
            touch = np.nonzero(fz > 0)[0]
            i_td = int(touch[0]) if touch.size else None
            before = px[: i_td] if i_td is not None else px
            on_stop = bool(before.size and np.max(before) >= stroke - STROKE_TOL)
            contact = float(np.sum(dt[sel][fz > 0]) / period)
            rec = {
                "leg": leg,
                "t0": round(t0, 6),
                "pitch0": float(np.interp(t0, t, pitch)),
                "z0": float(np.interp(t0, t, cols["z"])),
                "contact": contact,
                "td": (float((ts[i_td] - t0) / period) if i_td is not None else None),
                "piston_max_before_td": float(np.max(before)) if before.size else None,
                "stop_air": on_stop,
                "skipped": on_stop and contact <= SKIP_CONTACT,
                "planted": contact > SKIP_CONTACT,
            }
            for src, m in moments.items():
                rec["L_" + src] = 1e3 * angular_impulse(m, t0 - 0.5 * period, t0)
            # The other tripod opened at t0 - T/2: its legs' piston extension while planted [mm].
            prev = (t >= t0 - 0.5 * period) & (t < t0)
            rec["dpitch_prev"] = float(np.interp(t0, t, pitch) - np.interp(t0 - 0.5 * period, t, pitch))
            for pair, legs in PAIRS.items():
                other = [l for l in legs if l in OTHER_TRIPOD[leg]][0]
                planted = cols["foot_%s_fz" % other] > 0
                xd = np.maximum(cols["piston_xd_" + other], 0.0)
                rec["ext_" + pair] = 1e3 * float(np.sum((xd * dt)[prev & planted]))
            strides.append(rec)
    strides.sort(key=lambda r: r["t0"])
    return strides, t_dive


def summarize(strides, t_dive):
    import numpy as np
    out = {"t_dive": t_dive, "front_strides": len(strides), "n_skipped": sum(r["skipped"] for r in strides),
           "n_stop_air": sum(r["stop_air"] for r in strides), "n_planted": sum(r["planted"] for r in strides)}
    if strides:
        p = np.array([r["pitch0"] for r in strides])
        out.update(pitch0_median=float(np.median(p)), pitch0_min=float(p.min()), pitch0_max=float(p.max()))
        first = [r["t0"] for r in strides if r["skipped"]]
        out["first_skip"] = first[0] if first else None
        for group, sel in (("planted_mean", [r for r in strides if r["planted"]]),
                           ("skipped_mean", [r for r in strides if r["skipped"]])):
            if not sel:
                continue
            g = {"n": len(sel), "pitch0_mean": float(np.mean([r["pitch0"] for r in sel])),
                 "z0_mean": float(np.mean([r["z0"] for r in sel]))}
            for src in list(PAIRS) + list(CORNERS):
                g["L_" + src] = float(np.mean([r["L_" + src] for r in sel]))
            for key in ["dpitch_prev"] + ["ext_" + p for p in PAIRS]:
                g[key] = float(np.mean([r[key] for r in sel]))
            out[group] = g
    return out


def stride_stats(strides):
    """The regression the docs quote (--stats), over all front strides counted: dpitch_prev [deg]
    against the other tripod's planted piston extensions ext_front, ext_middle, ext_rear [mm].
      simple      slope [deg/mm] and correlation r of dpitch_prev on ext_front alone;
      partial     the slopes [deg/mm] of the least-squares fit on all three with an intercept
                  (each with the other two held), and that fit's R^2;
      lag_r       the correlation of pitch0 at consecutive front openings (L1, R1 alternating,
                  in time order): < 0 is the period-2 alternation;
      ext_<pair>  mean and sample sd [mm] of the extension."""
    import numpy as np
    n = len(strides)
    out = {"n": n}
    if n < 5:
        return out
    y = np.array([r["dpitch_prev"] for r in strides])
    x = {p: np.array([r["ext_" + p] for r in strides]) for p in PAIRS}
    for p in PAIRS:
        out["ext_%s_mean" % p] = float(np.mean(x[p]))
        out["ext_%s_sd" % p] = float(np.std(x[p], ddof=1))
    if np.std(x["front"]) > 0 and np.std(y) > 0:
        out["simple_slope_front"] = float(np.polyfit(x["front"], y, 1)[0])
        out["simple_r_front"] = float(np.corrcoef(x["front"], y)[0, 1])
    a = np.column_stack([np.ones(n)] + [x[p] for p in PAIRS])
    coef, _, rank, _ = np.linalg.lstsq(a, y, rcond=None)
    if rank == a.shape[1]:
        res = y - a @ coef
        ss = float(np.sum((y - np.mean(y)) ** 2))
        for i, p in enumerate(PAIRS):
            out["partial_slope_" + p] = float(coef[i + 1])
        out["partial_r2"] = float(1.0 - np.sum(res ** 2) / ss) if ss > 0 else None
    p0 = np.array([r["pitch0"] for r in sorted(strides, key=lambda r: r["t0"])])
    if p0.size >= 3 and np.std(p0[:-1]) > 0 and np.std(p0[1:]) > 0:
        out["lag_r"] = float(np.corrcoef(p0[:-1], p0[1:])[0, 1])
    return out


def print_stats(st):
    def g(k, f="%.2f"):
        return fmt(st.get(k), f)
    print("stats over %d front strides: dpitch_prev on ext_front alone: slope %s deg/mm, r %s; "
          "partial slopes (3-regressor fit) front %s, middle %s, rear %s deg/mm, R^2 %s; "
          "lag-1 r of pitch0 %s; ext (mm) front %s +- %s, middle %s +- %s, rear %s +- %s" % (
              st["n"], g("simple_slope_front", "%.3f"), g("simple_r_front"), g("partial_slope_front"),
              g("partial_slope_middle"), g("partial_slope_rear"), g("partial_r2"), g("lag_r"),
              g("ext_front_mean", "%.1f"), g("ext_front_sd", "%.1f"), g("ext_middle_mean", "%.1f"),
              g("ext_middle_sd", "%.1f"), g("ext_rear_mean", "%.1f"), g("ext_rear_sd", "%.1f")))


def run_one(args, period, duty, stroke):
    tag = "T%.3f" % period
    csv = os.path.join(args.out, tag + ".csv")
    summ = os.path.join(args.out, tag + ".json")
    cmd = [args.sprawl, "simulate", args.design, "--set", "gait.stride_period=%.17g" % period,
           "--set", "gait.duty=%.17g" % duty, "--out", summ, "--trajectory", csv]
    for s in args.set:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return period, duty, cmd, None, p.stderr.strip(), p.returncode
    with open(summ) as f:
        summary = json.load(f)
    strides, t_dive = reduce(read_csv(csv), period, stroke, args.from_t)
    with open(os.path.join(args.out, tag + "_strides.json"), "w") as f:
        json.dump(strides, f, indent=1)
    return period, duty, cmd, (summary, strides, t_dive), None, 0


def phase_profile(cols, strides, period, bins=10):
    """Mean pitch [deg] and piston extension [mm] of the front leg over the first half of its
    planted strides, at bins + 1 phases 0 .. 0.5, grouped by what the other front leg does at the
    half stride (its opening): 'before_skip' or 'before_plant'."""
    import numpy as np
    t, pitch = cols["t"], np.degrees(cols["pitch"])
    by_t0 = {round(r["t0"], 6): r for r in strides}
    phases = np.linspace(0.0, 0.5, bins + 1)
    groups = {"before_skip": [], "before_plant": []}
    for r in strides:
        nxt = by_t0.get(round(r["t0"] + 0.5 * period, 6))
        if nxt is None or not r["planted"] or r["td"] is None:
            continue
        ts = r["t0"] + phases * period
        x = 1e3 * cols["piston_x_" + r["leg"]]
        groups["before_skip" if nxt["skipped"] else "before_plant"].append(
            (np.interp(ts, t, pitch), np.interp(ts, t, x), r["td"], float(np.interp(r["t0"] + r["td"] * period, t, x))))
    out = {"phase": [float(p) for p in phases]}
    for g, v in groups.items():
        if v:
            out[g] = {"n": len(v), "td": float(np.mean([a[2] for a in v])),
                      "piston_at_td_mm": float(np.mean([a[3] for a in v])),
                      "pitch_deg": [float(p) for p in np.mean([a[0] for a in v], 0)],
                      "piston_mm": [float(p) for p in np.mean([a[1] for a in v], 0)]}
    return out


def print_profile(prof):
    print("phase of the front leg's stride " + " ".join("%5.2f" % p for p in prof["phase"]))
    for g in ("before_skip", "before_plant"):
        if g in prof:
            v = prof[g]
            print("%s: n %d, touchdown at %.3f with the piston %.1f mm out" % (g, v["n"], v["td"], v["piston_at_td_mm"]))
            print("  pitch (deg)                    " + " ".join("%5.1f" % p for p in v["pitch_deg"]))
            print("  piston (mm)                    " + " ".join("%5.1f" % p for p in v["piston_mm"]))


def fmt(v, f="%.2f"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else (f % v)


def print_strides(strides):
    print("leg   t0(s)  pitch0  contact    td stop_air skipped  L_front L_middle  L_rear L_crnF L_crnR (mN*m*s)"
          "  dpitch_prev ext_front ext_mid ext_rear (mm)")
    for r in strides:
        print("%-3s %7.3f %7.2f %8.3f %5s %8s %7s %8.2f %8.2f %7.2f %6.2f %6.2f %13.2f %9.2f %7.2f %8.2f" % (
            r["leg"], r["t0"], r["pitch0"], r["contact"], fmt(r["td"]), "yes" if r["stop_air"] else "no", "yes" if r["skipped"] else "no",
            r["L_front"], r["L_middle"], r["L_rear"], r["L_corner_front"], r["L_corner_rear"],
            r["dpitch_prev"], r["ext_front"], r["ext_middle"], r["ext_rear"]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--design", default=os.path.join(ROOT, "data/designs/sprawlita.json"))
    ap.add_argument("--sprawl", default=os.path.join(ROOT, "build/apps/sprawl"))
    ap.add_argument("--periods", default="0.13,0.16,0.17,0.18,0.19,0.2", help="stride periods [s], comma-separated")
    ap.add_argument("--duty-mode", choices=("design", "vent", "open"), default="design")
    ap.add_argument("--hold", type=float, help="the held phase [s] for --duty-mode vent/open")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="passed to every run")
    ap.add_argument("--from", dest="from_t", type=float, default=1.0, help="count strides from this time [s]")
    ap.add_argument("--out", default=os.path.join(ROOT, "out/nose_dive_probe"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reduce", metavar="CSV", help="only reduce an existing trajectory (needs --period)")
    ap.add_argument("--period", type=float, help="the stride period of --reduce's run [s]")
    ap.add_argument("--stroke", type=float, default=0.02, help="piston stroke for --reduce [m] (Table 1)")
    ap.add_argument("--strides", action="store_true", help="print every front-leg stride")
    ap.add_argument("--stats", action="store_true",
                    help="the regression of the pitch change on the pistons' extensions (stride_stats)")
    ap.add_argument("--profile", action="store_true",
                    help="with --reduce: the front leg's pitch and piston over the first half of its planted strides")
    args = ap.parse_args()
    if importlib.util.find_spec("numpy") is None:
        die_bad("needs numpy (Debian python3-numpy; scripts/install_deps.sh installs it for /usr/bin/python3)")
    try:
        if not (math.isfinite(args.from_t) and args.from_t >= 0):
            raise BadInput("--from: %g is not a time >= 0" % args.from_t)
        if args.reduce:
            if args.period is None or not (0.0 < args.period <= 1.0):
                raise BadInput("--reduce needs --period in (0, 1] s")
            if not (0.0 < args.stroke < 1.0):
                raise BadInput("--stroke: %g m is not a stroke" % args.stroke)
            cols = read_csv(args.reduce)
            strides, t_dive = reduce(cols, args.period, args.stroke, args.from_t)
            if args.strides:
                print_strides(strides)
            if args.profile:
                print_profile(phase_profile(cols, strides, args.period))
            out = summarize(strides, t_dive)
            if args.stats:
                out["stats"] = stride_stats(strides)
                print_stats(out["stats"])
            print(json.dumps(out, indent=1))
            return 0
        periods = parse_periods(args.periods)
        args.set = parse_sets(args.set)
        if args.jobs < 1 or args.jobs > 2:
            raise BadInput("--jobs: %d, the machine is shared: 1 or 2" % args.jobs)
        if args.duty_mode != "design" and (args.hold is None or not (args.hold > 0) or not math.isfinite(args.hold)):
            raise BadInput("--duty-mode %s needs --hold > 0 (s)" % args.duty_mode)
        if not os.access(args.sprawl, os.X_OK):
            raise BadInput("--sprawl %s: not an executable" % args.sprawl)
        design_duty, stroke = load_design(args.design)
        duties = [duty_for(args.duty_mode, args.hold, design_duty, p) for p in periods]
        os.makedirs(args.out, exist_ok=True)
        with ThreadPoolExecutor(max_workers=args.jobs) as ex:
            results = list(ex.map(lambda pd: run_one(args, pd[0], pd[1], stroke), zip(periods, duties)))
    except BadInput as e:
        die_bad(str(e))
    failed = False
    bad = [r for r in results if r[3] is None and r[5] == 2]
    if bad:
        die_bad("sprawl rejected the input (exit 2): %s" % bad[0][4])
    table = []
    print("T(ms)  duty  open(ms) vent(ms) status     speed  p1res  strides stop_air skipped first_skip t_dive "
          "pitch0 med/max  skipped: L_front L_mid L_rear | planted: L_front L_mid L_rear")
    for period, duty, cmd, res, err, _ in results:
        if res is None:
            print("sprawl failed at %g s: %s\n  %s" % (period, err, " ".join(cmd)), file=sys.stderr)
            failed = True
            continue
        summary, strides, t_dive = res
        s = summarize(strides, t_dive)
        sk, pl = s.get("skipped_mean"), s.get("planted_mean")
        row = {"period": period, "duty": duty, "status": summary.get("status"), "speed": summary.get("speed"),
               "period1": summary.get("period1"), "period1_residual": summary.get("period1_residual"),
               "mean_pitch": summary.get("mean_pitch"), "delta_pitch": summary.get("delta_pitch"), "probe": s,
               "command": " ".join(cmd)}
        table.append(row)

        def grp(g):
            return "%7s %5s %6s" % ((fmt(g["L_front"]), fmt(g["L_middle"]), fmt(g["L_rear"])) if g else ("-", "-", "-"))
        print("%5.0f %5.3f %8.1f %8.1f %-10s %5s %6s %8d %8d %7d %10s %6s %6s/%4s   %s | %s" % (
            1e3 * period, duty, 1e3 * duty * period, 1e3 * (1 - duty) * period, summary["status"],
            fmt(summary.get("speed"), "%.3f"), fmt(summary.get("period1_residual")), s["front_strides"],
            s["n_stop_air"], s["n_skipped"], fmt(s.get("first_skip")), fmt(t_dive), fmt(s.get("pitch0_median"), "%.1f"),
            fmt(s.get("pitch0_max"), "%.1f"), grp(sk), grp(pl)))
        if args.strides:
            print_strides(strides)
        if args.stats:
            s["stats"] = stride_stats(strides)
            print_stats(s["stats"])
    with open(os.path.join(args.out, "probe.json"), "w") as f:
        json.dump(table, f, indent=1)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
