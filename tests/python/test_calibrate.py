# sprawl.calibrate and sprawl.calibration_score: the verb of the CLI, same files, same J.
import json
import os

import pytest

import sprawl


def tiny_spec(design, measured):
    return {
        "name": "tiny_cal",
        "base": {"design": design, "set": {"simulation.transient": 0.1}, "duration": 0.5},
        "variants": [{"name": "plain"}],
        "parameters": [{"path": "tether.c", "unit": "N*s/m", "bounds": [0.1, 0.5]}],
        "table2": {"measured": measured, "experiment": "table2_model"},
        "shape_periods": {"in_band": [0.1, 0.16], "out_of_band": [0.09]},
        "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3.0, "period1_margin": 0.025,
                    "band_drop": 0.05},
        "lhs": {"samples": 2, "seed": 3},
        "refine": {"starts": 1, "max_evaluations": 1, "initial_step": 0.1},
    }


def test_tiny_calibration_equals_cli(cli, tmp_path, sprawlita):
    measured = os.path.join(sprawl.data_dir(), "measured", "paper_table2.json")
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(tiny_spec(sprawlita, measured)))
    got = sprawl.calibrate(spec, tmp_path / "py", jobs=1)
    cli("calibrate", spec, "--out", tmp_path / "cli", "--jobs", 2, "--quiet")
    assert (tmp_path / "py" / "result.json").read_bytes() == (tmp_path / "cli" / "result.json").read_bytes()
    assert (tmp_path / "py" / "best_design.json").read_bytes() == (tmp_path / "cli" / "best_design.json").read_bytes()
    assert got["evaluations"] == 4 and 0.1 <= got["x"]["tether.c"] <= 0.5
    # J of the best design, scored without a search, is the search's J.
    score = sprawl.calibration_score(spec, tmp_path / "py" / "best_design.json", tmp_path / "score")
    assert score["J"] == got["J"]
    assert json.loads((tmp_path / "score" / "score.json").read_text())["J"] == got["J"]


def test_bad_input_is_input_error(tmp_path, sprawlita):
    spec = tmp_path / "bad.json"
    spec.write_text('{"name": "x"}')
    with pytest.raises(sprawl.InputError, match="bad.json"):
        sprawl.calibrate(spec, tmp_path / "out")
    good = tmp_path / "good.json"
    good.write_text(json.dumps(tiny_spec(sprawlita, os.path.join(sprawl.data_dir(), "measured", "paper_table2.json"))))
    with pytest.raises(sprawl.InputError, match="jobs"):
        sprawl.calibrate(good, tmp_path / "out", jobs=0)
    with pytest.raises(sprawl.InputError, match="nonexistent"):
        sprawl.calibration_score(good, tmp_path / "nonexistent.json", tmp_path / "score")
