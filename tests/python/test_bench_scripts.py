# The bench scripts' own checks: bad options exit 2 with a message (bench/optimize_seeds.py,
# bench/nose_dive_probe.py), and the nose-dive probe's stride classification on a synthetic
# trajectory (a stroke used up before touchdown is "skipped" only if the foot then stays up).
import importlib.util
import subprocess
import sys

import pytest


def run_script(source_dir, name, *args):
    return subprocess.run([sys.executable, str(source_dir / "bench" / name), *map(str, args)],
                          capture_output=True, text=True)


@pytest.mark.parametrize("args, word", [
    (["--jobs", "0"], "--jobs"),
    (["--jobs", "2", "--parallel", "3"], "--parallel"),
    (["--parallel", "0"], "--parallel"),
    (["--seeds", "1", "1"], "--seeds"),
    (["--seeds", "-1"], "--seeds"),
    (["--seeds", "1", "...", "20"], "--seeds"),
    (["--max-evaluations", "0"], "--max-evaluations"),
    (["--strategy", "nope"], "unknown strategy"),
])
def test_optimize_seeds_bad_input(source_dir, tmp_path, args, word):
    p = run_script(source_dir, "optimize_seeds.py", "--out", tmp_path / "o", *args)
    assert p.returncode == 2, p.stderr
    assert word in p.stderr
    assert not (tmp_path / "o").exists()  # nothing run, nothing written


@pytest.mark.parametrize("args, word", [
    (["--periods", "0.13,x"], "--periods"),
    (["--periods", "1.5"], "--periods"),
    (["--jobs", "3"], "--jobs"),
    (["--duty-mode", "vent"], "--hold"),
    (["--set", "=1"], "--set"),
])
def test_nose_dive_probe_bad_input(source_dir, tmp_path, args, word):
    p = run_script(source_dir, "nose_dive_probe.py", "--out", tmp_path / "o", *args)
    assert p.returncode == 2, p.stderr
    assert word in p.stderr


def load_probe(source_dir):
    spec = importlib.util.spec_from_file_location("nose_dive_probe", source_dir / "bench" / "nose_dive_probe.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_nose_dive_probe_classifies_strides(source_dir):
    np = pytest.importorskip("numpy")
    probe = load_probe(source_dir)
    period, stroke, dt = 0.1, 0.02, 0.001
    t = np.arange(0.0, 0.4 + dt / 2, dt)
    zero = np.zeros_like(t)
    cols = {"t": t, "x": zero, "y": zero, "z": zero + 0.05, "pitch": zero, "yaw": zero}
    legs = ("L1", "R1", "L2", "R2", "L3", "R3")
    for leg in legs:
        for c in ("fx", "fy", "fz", "px", "py", "pz"):
            cols["foot_%s_%s" % (leg, c)] = zero.copy()
        cols["piston_x_" + leg] = zero.copy()
        cols["piston_xd_" + leg] = zero.copy()
    for c in ("FL", "FR", "RL", "RR"):
        for k in ("fx", "fy", "fz", "px", "py", "pz"):
            cols["corner_%s_%s" % (c, k)] = zero.copy()
    # L1 opens at 0, 0.1, 0.2: stride 0 lands at 0.03 before the stop (planted); stride 1 hits the
    # stop at 0.11 and lands at 0.13 for 0.05 s (contact 0.5: late, not skipped); stride 2 hits the
    # stop at 0.21 and lands at 0.29 for 0.01 s (contact 0.1 <= 0.16: skipped).
    fz, px = cols["foot_L1_fz"], cols["piston_x_L1"]
    for a, b in ((0.03, 0.08), (0.13, 0.18), (0.29, 0.30)):
        fz[(t >= a - 1e-9) & (t < b - 1e-9)] = 1.0
    for a, b in ((0.05, 0.06), (0.11, 0.12), (0.21, 0.22)):
        px[(t >= a - 1e-9) & (t < b - 1e-9)] = stroke
    strides, t_dive = probe.reduce(cols, period, stroke, 0.0)
    l1 = [r for r in strides if r["leg"] == "L1"]
    assert t_dive is None
    assert [r["stop_air"] for r in l1[:3]] == [False, True, True]
    assert [r["skipped"] for r in l1[:3]] == [False, False, True]
    assert [r["planted"] for r in l1[:3]] == [True, True, False]
    s = probe.summarize(strides, t_dive)
    assert s["n_stop_air"] == 2 and s["n_skipped"] == 1
    # R1 never touches and never reaches the stop: neither skipped nor planted.
    r1 = [r for r in strides if r["leg"] == "R1"]
    assert r1 and not any(r["planted"] or r["skipped"] for r in r1)
