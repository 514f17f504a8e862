# sprawl.design_matrix (the runs a study would make) and sprawl.misfit (a summary against measured data).
import json
import os

import pytest

import sprawl


def study(design):
    return {
        "name": "dm",
        "base": {"design": design},
        "factors": [{"path": "gait.stride_period", "unit": "s", "range": [0.1, 0.14], "count": 3},
                    {"path": "gait.duty", "unit": "-", "levels": [0.45, 0.55]}],
        "design": {"type": "full_factorial"},
        "replicates": 2,
        "seed": 7,
        "responses": ["speed"],
        "simulation": {"duration": 0.6, "transient": 0.2},
    }


def test_design_matrix_is_what_the_study_runs(cli, tmp_path, sprawlita):
    spec = study(sprawlita)
    dm = sprawl.design_matrix(spec)
    assert dm["runs"] == 12 and len(dm["rows"]) == 12
    assert dm["factors"] == ["gait.stride_period", "gait.duty"]
    assert [r["run_index"] for r in dm["rows"]] == list(range(12))
    assert [r["replicate"] for r in dm["rows"]] == [0] * 6 + [1] * 6  # the whole design before a replicate
    pairs = {(round(r["factors"]["gait.stride_period"], 9), r["factors"]["gait.duty"]) for r in dm["rows"][:6]}
    assert pairs == {(p, d) for p in (0.1, 0.12, 0.14) for d in (0.45, 0.55)}
    for r in dm["rows"]:
        assert r["set"]["gait.duty"] == r["factors"]["gait.duty"]
        assert r["set"]["simulation.duration"] == 0.6
    # The same file gives the same matrix, and the seeds are the ones `sprawl doe` journals.
    f = tmp_path / "dm.json"
    f.write_text(json.dumps(spec))
    assert sprawl.design_matrix(f)["rows"] == dm["rows"]
    spec["replicates"] = 1
    f.write_text(json.dumps(spec))
    cli("doe", f, "--out", tmp_path / "out", "--jobs", 2, "--quiet")
    with open(tmp_path / "out" / "results.json") as fh:
        rows = json.load(fh)["rows"]
    assert [r["seed"] for r in rows] == [r["seed"] for r in sprawl.design_matrix(f)["rows"]]


def test_design_matrix_bad_input(sprawlita):
    bad = study(sprawlita)
    bad["factors"][0]["path"] = "gait.stride_perod"
    with pytest.raises(sprawl.InputError, match="gait.stride_period"):
        sprawl.design_matrix(bad)


def test_misfit_is_the_sum_of_squared_z_scores(sprawlita):
    measured = os.path.join(sprawl.data_dir(), "measured", "paper_table2.json")
    with open(measured) as fh:
        exp = next(e for e in json.load(fh)["experiments"] if e["id"] == "table2_model")
    summary = sprawl.simulate(sprawlita, duration=1.0, set={"simulation.transient": 0.4})
    got = sprawl.misfit(summary, measured, "table2_model")
    assert got["experiment"] == "table2_model"
    total = 0.0
    for name, obs in exp["observations"].items():
        z = (summary[name] - obs["value"]) / obs["sigma"]
        assert got["z"][name] == pytest.approx(z, rel=1e-12)
        total += z * z
    assert got["misfit"] == pytest.approx(total, rel=1e-12)
    with pytest.raises(sprawl.InputError, match="no experiment"):
        sprawl.misfit(summary, measured, "nope")
