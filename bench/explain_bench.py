"""Shared helpers of the explain benchmarks (bench/detection_limits.py, bench/explain_generalization.py):
run `sprawl synth` and `sprawl explain` as subprocesses, and read a candidate's magnitude the way explain's
detection limits do (docs/explain.md, "Detection limits")."""
import json
import math
import subprocess
import sys
import time


class RunError(Exception):
    """A sprawl command failed; the message holds the command and the tail of its stderr."""


def run(cmd, who="bench"):
    """Run cmd; on a non-zero exit stop the benchmark with the command and its stderr."""
    try:
        return run_checked(cmd)
    except RunError as e:
        sys.exit("%s: %s" % (who, e))


def run_checked(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RunError("failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr[-2000:]))
    return p


def synth_cmd(sprawl, design, experiments, noise, seed, out, sets=()):
    cmd = [sprawl, "synth", design, "--experiments", experiments, "--noise", str(noise), "--seed", str(seed),
           "--out", out]
    for s in sets:
        cmd += ["--set", s]
    return cmd


def explain_cmd(sprawl, design, measured, report, duration, transient, extra=()):
    """explain with the short runs of the experiments file (explain takes them from the design)."""
    return [sprawl, "explain", design, "--set", "simulation.duration=%g" % duration, "--set",
            "simulation.transient=%g" % transient, "--measured", measured, "--out", report] + list(extra)


def timed_report(cmd, report, checked=False):
    """Run an explain command and read its report; returns (report, seconds)."""
    t0 = time.time()
    if checked:
        run_checked(cmd)
    else:
        run(cmd)
    with open(report) as f:
        return json.load(f), time.time() - t0


def magnitude(value, baseline_value):
    """A candidate parameter's departure x from its baseline value, as explain's detection_limit measures it:
    value - baseline, or the compliance 1/value for a stiffness (baseline "infinity")."""
    if baseline_value == "infinity" or (isinstance(baseline_value, float) and math.isinf(baseline_value)):
        return 1.0 / value
    return value - baseline_value


def value_at(x, baseline_value):
    """The parameter value at departure x (inverse of magnitude)."""
    if baseline_value == "infinity" or (isinstance(baseline_value, float) and math.isinf(baseline_value)):
        return 1.0 / x
    return baseline_value + x


def limit_magnitude(limit):
    """The signed departure of a detection_limit (its one-sided direction is the sign of delta)."""
    if limit["baseline_value"] == "infinity":
        return 1.0 / limit["value"]
    return limit["delta"]


def paired(za, zb, va=0.0, vb=0.0):
    """The paired difference of two models' held-out z-scores (docs/explain.md, "The held-out rule" and "Fold
    refits: the pick's noise"): (sum(za_i^2 - zb_i^2), the rule's standard error sqrt(measurement^2 + pick^2),
    the sample one sqrt(n) sd(za_i^2 - zb_i^2), the measurement noise's 2 sqrt(sum (za_i - zb_i)^2), the fold
    picks' sqrt(va + vb)); identify/explain.cpp's paired_difference, recomputed from a report's holdout_z and
    holdout_pick_var (absent: 0) as a cross-check."""
    if len(za) != len(zb) or len(za) < 2:
        raise ValueError("paired: %d and %d z-scores (expected the same number, at least 2)" % (len(za), len(zb)))
    d = [a * a - b * b for a, b in zip(za, zb)]
    n = len(d)
    mean = sum(d) / n
    meas = 2.0 * math.sqrt(sum((a - b) ** 2 for a, b in zip(za, zb)))
    pick = math.sqrt((va or 0.0) + (vb or 0.0))
    return (sum(d), math.sqrt(meas * meas + pick * pick), math.sqrt(n * sum((x - mean) ** 2 for x in d) / (n - 1)),
            meas, pick)
