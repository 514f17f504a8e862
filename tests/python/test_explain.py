# sprawl.explain and sprawl.synth: the CLI's report and dataset, from Python, on tiny cases.
import json

import pytest

import sprawl

MEASURED = {"name": "tiny", "source": "test", "experiments": [
    {"id": "a", "conditions": {"gait.stride_period": 0.13},
     "observations": {"speed": {"value": 0.5, "sigma": 0.02}}},
    {"id": "b", "conditions": {"gait.stride_period": 0.10},
     "observations": {"speed": {"value": 0.45, "sigma": 0.02}}}]}
SETS = {"simulation.duration": 0.6, "simulation.transient": 0.2}
ARGS = ["--candidates", "tether_drag", "--no-calibrate", "--scan", "2", "--max-evaluations", "2",
        "--fold-evaluations", "1", "--jobs", "1", "--propose", "gait.stride_period=0.13"]


def strip(r):  # wall times differ, nothing else
    return {k: v for k, v in r.items() if k not in ("elapsed_s", "run_seconds_by_phase")}


def test_explain_equals_cli(cli, tmp_path, sprawlita):
    measured = tmp_path / "m.json"
    measured.write_text(json.dumps(MEASURED))
    got = sprawl.explain(measured, design=sprawlita, set=SETS, out=tmp_path / "py.json", candidates=["tether_drag"],
                         no_calibrate=True, scan=2, max_evaluations=2, fold_evaluations=1, jobs=1,
                         propose=["gait.stride_period=0.13"])
    sets = []
    for k, v in SETS.items():
        sets += ["--set", "%s=%s" % (k, v)]
    cli("explain", sprawlita, "--measured", measured, *sets, *ARGS, "--out", tmp_path / "cli.json")
    expected = json.loads((tmp_path / "cli.json").read_text())
    written = json.loads((tmp_path / "py.json").read_text())
    assert strip(got) == strip(written)
    assert strip(got) == strip(expected)
    assert [c["id"] for c in got["candidates"]] == ["tether_drag"]
    assert got["runs"] > 0 and got["cause"] in ("none", "tether_drag", "ambiguous")
    assert (tmp_path / "py_extended_design.json").exists()


def test_explain_bad_input(tmp_path):
    with pytest.raises(sprawl.InputError, match="nonexistent"):
        sprawl.explain(tmp_path / "nonexistent.json")
    measured = tmp_path / "m.json"
    measured.write_text(json.dumps(MEASURED))
    with pytest.raises(sprawl.InputError, match="jobs"):
        sprawl.explain(measured, jobs=0)
    with pytest.raises(sprawl.InputError, match="dict"):
        sprawl.explain(measured, design={"hip": {"stiffness": 0.1}})


def test_synth_equals_cli(cli, tmp_path, sprawlita):
    plan = {"name": "p", "observables": ["speed", "delta_com_z"],
            "simulation": {"duration": 0.6, "transient": 0.2},
            "experiments": [{"id": "a", "conditions": {"gait.stride_period": 0.13}},
                            {"id": "b", "conditions": {"gait.stride_period": 0.10}}]}
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(plan))
    got = sprawl.synth(f, design=sprawlita, set={"tether.c": 0.4}, noise=0.03, seed=5, out=tmp_path / "py.json")
    cli("synth", sprawlita, "--set", "tether.c=0.4", "--experiments", f, "--noise", 0.03, "--seed", 5,
        "--out", tmp_path / "cli.json")
    assert got == json.loads((tmp_path / "cli.json").read_text())
    assert json.loads((tmp_path / "py.json").read_text()) == got
    assert [e["id"] for e in got["experiments"]] == ["a", "b"]
    obs = got["experiments"][0]["observations"]["speed"]
    assert obs["sigma"] > 0
    with pytest.raises(sprawl.InputError, match="noise"):
        sprawl.synth(f, noise=-1)


def test_explain_journal_resumes_and_refuses_another_design(tmp_path, sprawlita):
    # journal= is the CLI's --journal (docs/explain.md "Journal and resume"), through the same
    # sprawl::api::explain: the rerun reads every run back and simulates none.
    measured = tmp_path / "m.json"
    measured.write_text(json.dumps(MEASURED))
    journal = tmp_path / "run.jsonl"
    kw = dict(design=sprawlita, candidates=["tether_drag"], no_calibrate=True, scan=2, max_evaluations=2,
              fold_evaluations=1, jobs=1, propose=["gait.stride_period=0.13"], journal=journal)
    first = sprawl.explain(measured, set=SETS, **kw)
    assert first["runs"] > 0
    assert first["runs_journaled"] == 0 and first["runs_simulated"] == first["runs"]
    lines = journal.read_text().splitlines()
    assert len(lines) == first["runs"] + 1  # the header and one line per simulation
    second = sprawl.explain(measured, set=SETS, **kw)
    assert second["runs_simulated"] == 0
    assert second["runs_journaled"] == second["runs"] == first["runs"]
    assert second["cause"] == first["cause"]
    drop = ("runs_journaled", "runs_simulated")
    assert {k: v for k, v in strip(second).items() if k not in drop} == \
        {k: v for k, v in strip(first).items() if k not in drop}
    assert journal.read_text().splitlines() == lines, "nothing new was appended"
    # Another design's journal (other overrides): a clear InputError naming the file, not a crash,
    # and the journal left as it was.
    other = dict(SETS, **{"hip.stiffness": 0.2})
    with pytest.raises(sprawl.InputError, match="another design") as err:
        sprawl.explain(measured, set=other, **kw)
    assert err.value.file == str(journal)
    assert journal.read_text().splitlines() == lines
