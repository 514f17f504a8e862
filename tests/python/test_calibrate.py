# scripts/calibrate.py (docs/calibration.md, stage 4): a tiny joint calibration runs, its cost is
# the sum of its documented terms, it reproduces bit for bit, it resumes from its journal without
# simulating again, and bad input is a clear error (exit 2), never a traceback.
import json
import math
import os
import subprocess
import sys

import pytest


def tiny_spec(source_dir, tmp_path, **over):
    spec = {
        "name": "tiny",
        "base": {"design": str(source_dir / "data" / "designs" / "sprawlita.json"),
                 "set": {"simulation.duration": 1.4, "simulation.transient": 0.6}, "duration": 1.4},
        "variants": [
            {"name": "rigid_lateral", "set": {"extensions.hip_tubing_drag.enabled": False}},
            {"name": "tubing_drag", "set": {"extensions.hip_tubing_drag.enabled": True},
             "parameters": [{"path": "extensions.hip_tubing_drag.damping", "bounds": [0.0, 1.0e-3]}]},
        ],
        "parameters": [{"path": "pneumatics.p_max", "bounds": [2.8e5, 3.4e5]},
                       {"path": "tether.c", "bounds": [0.1, 0.5]}],
        "table2": {"measured": str(source_dir / "data" / "measured" / "paper_table2.json"),
                   "experiment": "table2_model"},
        "shape_periods": {"in_band": [0.10, 0.16], "out_of_band": [0.09]},
        "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3.0, "period1_margin": 0.025, "band_drop": 0.05},
        "lhs": {"samples": 3, "seed": 7},
        "refine": {"starts": 1, "max_evaluations": 4, "initial_step": 0.1},
    }
    spec.update(over)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def run(source_dir, spec, out):
    return subprocess.run([sys.executable, str(source_dir / "scripts" / "calibrate.py"), str(spec), "--out", str(out)],
                          capture_output=True, text=True, env=dict(os.environ))


def test_joint_calibration_scores_reproduces_and_resumes(source_dir, tmp_path, cli):
    spec = tiny_spec(source_dir, tmp_path)
    p = run(source_dir, spec, tmp_path / "a")
    assert p.returncode == 0, p.stderr
    result = json.loads((tmp_path / "a" / "result.json").read_text())
    evals = result["evaluations"]
    # 3 LHS points per variant, then the refinement's evaluations and the best point once more.
    assert len(evals) > 6
    table2 = json.loads((source_dir / "data" / "measured" / "paper_table2.json").read_text())
    obs = [x for x in table2["experiments"] if x["id"] == "table2_model"][0]["observations"]
    for e in evals:
        assert math.isclose(e["J"], sum(e["terms"].values()), rel_tol=1e-12)
        ref = e["at_ref"]
        if ref["status"] != "ok":
            assert e["terms"]["misfit_t3"] == 100.0 and e["terms"]["failed"] >= 1000.0
            continue
        # Each term from its documented formula (scripts/calibrate.py header), recomputed here.
        misfit = sum(((ref[k] - o["value"]) / o["sigma"]) ** 2 for k, o in obs.items())
        assert math.isclose(e["terms"]["misfit_t3"], misfit, rel_tol=1e-9)
        r = ref["period1_residual"]
        assert math.isclose(e["terms"]["period1"], 3.0 * max(0.0, math.log(r / 0.025)), rel_tol=1e-9, abs_tol=1e-12)
        v = ref["speed"]
        sp = e["shape_speeds"]
        band = [sp["0.1"], sp["0.16"]]
        shape = sum((max(0.0, u - 0.95 * v) / 0.01) ** 2 for u in band if u is not None)
        v_band = max([v] + [u for u in band if u is not None])
        shape += (max(0.0, sp["0.09"] - v_band) / 0.01) ** 2 if sp["0.09"] is not None else 0.0
        assert math.isclose(e["terms"]["shape"], shape, rel_tol=1e-9, abs_tol=1e-12)
        assert math.isclose(e["terms"]["level"], (max(0.0, 0.42 - v) / 0.01) ** 2, rel_tol=1e-9, abs_tol=1e-12)
        assert e["terms"]["failed"] == 1000.0 * sum(u is None for u in band)
    best = result["best"]
    assert best["J"] == min(r["J"] for r in result["refined"])
    assert best["J"] <= min(e["J"] for e in evals) + 1e-12
    # The tubing variant's own parameter is part of its points and of the design written.
    assert any("extensions.hip_tubing_drag.damping" in e["x"] for e in evals if e["variant"] == "tubing_drag")
    design = tmp_path / "a" / "best_design.json"
    d = json.loads(design.read_text())
    assert d["extensions"]["hip_tubing_drag"]["enabled"] == (best["variant"] == "tubing_drag")
    # The written design reproduces the best point's 130 ms run.
    s = json.loads(cli("simulate", design, "--set", "gait.stride_period=0.13", "--duration", "1.4").stdout)
    assert s["status"] == best["at_ref"]["status"]
    if s["status"] == "ok":
        assert s["speed"] == best["at_ref"]["speed"]
    # Bit for bit from a fresh folder; and a rerun in the same folder reads its journal back.
    p2 = run(source_dir, spec, tmp_path / "b")
    assert p2.returncode == 0, p2.stderr
    assert (tmp_path / "b" / "result.json").read_bytes() == (tmp_path / "a" / "result.json").read_bytes()
    lines = (tmp_path / "a" / "runs.jsonl").read_text().count("\n")
    p3 = run(source_dir, spec, tmp_path / "a")
    assert p3.returncode == 0, p3.stderr
    assert (tmp_path / "a" / "runs.jsonl").read_text().count("\n") == lines  # nothing simulated again
    assert (tmp_path / "a" / "result.json").read_bytes() == (tmp_path / "b" / "result.json").read_bytes()
    # A crash that cut the journal's last line: the cut run is simulated again, the journal is
    # whole again afterwards, and the result does not change.
    journal = tmp_path / "b" / "runs.jsonl"
    text = journal.read_text()
    journal.write_text(text[:len(text) - 40])
    for _ in range(2):
        p4 = run(source_dir, spec, tmp_path / "b")
        assert p4.returncode == 0, p4.stderr
        assert journal.read_text().count("\n") == lines
        for line in journal.read_text().splitlines():
            json.loads(line)
        assert (tmp_path / "b" / "result.json").read_bytes() == (tmp_path / "a" / "result.json").read_bytes()


@pytest.mark.parametrize("over, message", [
    ({"weights": None}, "missing key 'weights'"),
    ({"parameters": [{"path": "hip.stifness", "bounds": [0.04, 0.06]}]}, "hip.stifness"),
    ({"parameters": [{"path": "tether.c", "bounds": [0.5, 0.1]}]}, "bounds must be increasing"),
    ({"parameters": {"path": "tether.c"}}, "'parameters' must be a list"),
    ({"variants": [{"set": {}}]}, "each variant needs a 'name'"),
    ({"lhs": {"samples": 0, "seed": 1}}, "must be at least 1"),
    ({"refine": {"starts": 1}}, "refine.max_evaluations must be an integer"),
    ({"table2": {"measured": "/nonexistent/m.json", "experiment": "table2_model"}}, "not a measured-data file"),
    ({"base": {"design": "/nonexistent/d.json"}}, "no such file"),
    ({"base": {"design": "DESIGN", "set": {"simulation.dt": -1.0}}}, "simulation.dt"),
])
def test_bad_spec_is_a_clear_error(source_dir, tmp_path, over, message):
    design = str(source_dir / "data" / "designs" / "sprawlita.json")
    over = {k: (json.loads(json.dumps(v).replace('"DESIGN"', json.dumps(design))) if v is not None else None)
            for k, v in over.items()}
    spec = tiny_spec(source_dir, tmp_path, **{k: v for k, v in over.items() if v is not None})
    if any(v is None for v in over.values()):
        d = json.loads(spec.read_text())
        for k, v in over.items():
            if v is None:
                del d[k]
        spec.write_text(json.dumps(d))
    p = run(source_dir, spec, tmp_path / "out")
    assert p.returncode == 2, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    assert message in p.stderr
