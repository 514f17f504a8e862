# A tiny optimization from Python: same result.json as the CLI.
import json

import sprawl


def tiny_spec(design):
    return {
        "name": "tiny_opt",
        "base": {"design": design},
        "variables": [{"path": "gait.stride_period", "bounds": [0.1, 0.14]}],
        "objective": {"maximize": "speed"},
        "algorithm": "LN_COBYLA",
        "max_evaluations": 4,
        "seed": 1,
        "simulation": {"duration": 0.8, "transient": 0.3},
    }


def test_tiny_optimize_equals_cli(cli, tmp_path, sprawlita):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(tiny_spec(sprawlita)))
    got = sprawl.optimize(spec, tmp_path / "py", jobs=1)
    cli("optimize", spec, "--out", tmp_path / "cli", "--jobs", 1, "--quiet")
    with open(tmp_path / "cli" / "result.json") as f:
        expected = json.load(f)
    with open(tmp_path / "py" / "result.json") as f:
        written = json.load(f)
    assert got == written
    assert got["best_design"] == str(tmp_path / "py" / "best_design.json")

    def strip(r):  # the output path and the best run's wall time differ, nothing else
        r = {k: v for k, v in r.items() if k != "best_design"}
        r["best_responses"] = {k: v for k, v in r["best_responses"].items() if k != "wall_time_s"}
        return r

    assert strip(got) == strip(expected)
    assert got["found"] and 0.1 <= got["best_set"]["gait.stride_period"] <= 0.14
    assert (tmp_path / "py" / "best_design.json").read_bytes() == (tmp_path / "cli" / "best_design.json").read_bytes()
