# A tiny study from Python: runs, reads back, resumes, and equals the CLI's tables byte for byte.
import json
import os

import pytest

import sprawl


def tiny_study(design):
    return {
        "name": "tiny",
        "base": {"design": design},
        "factors": [{"path": "gait.stride_period", "unit": "s", "range": [0.1, 0.14], "count": 3}],
        "design": {"type": "full_factorial"},
        "replicates": 1,
        "seed": 1,
        "responses": ["speed", "period1"],
        "simulation": {"duration": 0.8, "transient": 0.3},
    }


def test_tiny_study_runs_reads_back_and_resumes(cli, tmp_path, sprawlita):
    study_file = tmp_path / "tiny.json"
    study_file.write_text(json.dumps(tiny_study(sprawlita)))
    out = tmp_path / "py_out"
    results = sprawl.run_study(study_file, out, jobs=2)
    assert [r["status"] for r in results["rows"]] == ["ok"] * 3
    assert [r["gait.stride_period"] for r in results["rows"]] == pytest.approx([0.1, 0.12, 0.14])
    table = sprawl.study_table(out)
    assert list(table["gait.stride_period"]) == pytest.approx([0.1, 0.12, 0.14])
    assert table.attrs["units"]["gait.stride_period"] == "s" and table.attrs["roles"]["speed"] == "response"
    assert (table["speed"] > 0).all()

    # The CLI on the same study writes the same bytes.
    cli("doe", study_file, "--out", tmp_path / "cli_out", "--jobs", 1, "--quiet")
    for name in ("results.json", "results.csv"):
        assert (out / name).read_bytes() == (tmp_path / "cli_out" / name).read_bytes()

    # Resume: every run is journaled, so nothing runs again and the tables stay the same.
    journal = (out / "runs.jsonl").read_bytes()
    before = (out / "results.json").read_bytes()
    again = sprawl.run_study(study_file, out, jobs=2)
    assert (out / "runs.jsonl").read_bytes() == journal
    assert (out / "results.json").read_bytes() == before and again == results

    # A study given as a dict runs the same design points.
    from_dict = sprawl.run_study(tiny_study(sprawlita), tmp_path / "dict_out", jobs=1)
    assert [r["speed"] for r in from_dict["rows"]] == [r["speed"] for r in results["rows"]]

    analysis = sprawl.analyze(out)
    assert isinstance(analysis, dict)
    cli("analyze", out / "results.json", "--out", tmp_path / "analysis.json")
    with open(tmp_path / "analysis.json") as f:
        assert analysis == json.load(f)
    assert "gait.stride_period" in sprawl.analysis_text(analysis)


def test_bad_study_raises_input_error(tmp_path, sprawlita):
    bad = tiny_study(sprawlita)
    bad["factors"][0]["path"] = "gait.stride_perod"
    with pytest.raises(sprawl.InputError, match="gait.stride_period"):
        sprawl.run_study(bad, tmp_path / "out")
    with pytest.raises(sprawl.InputError):
        sprawl.study_table(tmp_path / "nothing_here")
