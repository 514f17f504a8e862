# sprawl.simulate and friends against the CLI: same JSON, same errors, documented arrays.
import json

import numpy as np
import pytest

import sprawl

# Short runs: transient + 2 strides must fit in the duration (core/scenario_io.cpp).
SHORT = {"simulation.transient": 0.3}


def cli_json(cli, tmp_path, name, *args):
    out = tmp_path / name
    cli(*args, "--out", out)
    with open(out) as f:
        return json.load(f)


def without_wall_time(summary):
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def test_simulate_equals_cli_bit_for_bit(cli, tmp_path, sprawlita):
    sets = {"gait.stride_period": 0.11, "hip.stiffness": 0.1, **SHORT}
    csv = tmp_path / "traj.csv"
    expected = cli_json(cli, tmp_path, "cli.json", "simulate", sprawlita, "--duration", 1.0, "--trajectory", csv,
                        *sum((["--set", "%s=%r" % kv] for kv in sets.items()), []))
    got, traj = sprawl.simulate(sprawlita, set=sets, duration=1.0, trajectory=True)
    assert list(got) == list(expected)  # same keys in the same order
    assert "wall_time_s" in got
    # Exact equality: float == float for every number, recursively (dict and list ==).
    assert without_wall_time(got) == without_wall_time(expected)
    assert got["status"] == "ok" and got["speed"] > 0
    # The CLI's CSV (9 significant digits) is the same trajectory.
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert table.shape == traj.array.shape
    np.testing.assert_allclose(traj.array, table, rtol=2e-8, atol=1e-12)


def test_shipped_design_and_dict_design(cli, tmp_path, sprawlita):
    expected = cli_json(cli, tmp_path, "cli.json", "simulate", "--duration", 0.6, "--set", "simulation.transient=0.3")
    got = sprawl.simulate(None, set=SHORT, duration=0.6)
    assert without_wall_time(got) == without_wall_time(expected)
    with open(sprawlita) as f:
        as_dict = json.load(f)
    from_dict = sprawl.simulate(as_dict, set=SHORT, duration=0.6)
    assert from_dict["design"] == "(design dict)"
    assert {k: v for k, v in without_wall_time(from_dict).items() if k != "design"} == \
        {k: v for k, v in without_wall_time(expected).items() if k != "design"}


def test_unknown_path_raises_input_error_like_the_cli(cli, sprawlita):
    with pytest.raises(sprawl.InputError) as info:
        sprawl.simulate(sprawlita, set={"hip.stifness": 0.1})
    err = info.value
    assert isinstance(err, ValueError)
    assert "hip.stifness" in str(err) and "hip.stiffness" in str(err)  # names the key, suggests the nearest
    assert err.key == "hip.stifness"
    p = cli("simulate", sprawlita, "--set", "hip.stifness=0.1", check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == "sprawl: error: " + str(err)


def test_bad_values_raise_input_error(sprawlita):
    with pytest.raises(sprawl.InputError, match="hip.stiffness"):
        sprawl.simulate(sprawlita, set={"hip.stiffness": -1.0})
    with pytest.raises(sprawl.InputError, match="no_such_design.json"):
        sprawl.simulate("no_such_design.json")
    with pytest.raises(sprawl.InputError, match="design") as info:
        sprawl.simulate(42)
    assert info.value.file == "design" and info.value.key == ""
    with pytest.raises(sprawl.InputError):
        sprawl.simulate(None, set={"hip.stiffness": object()})


def test_trajectory_arrays_have_documented_shapes_and_units():
    summary, traj = sprawl.simulate(None, set=SHORT, duration=0.6, trajectory=True)
    names = [n for n, _ in sprawl.trajectory_columns()]
    n = round(0.6 * 1000.0) + 1  # record_rate 1 kHz, both ends included (docs/trajectory.md)
    assert traj.columns == names
    assert len(names) == 1 + 3 + 4 + 3 + 3 + 3 + 6 * 6 + 10 * 7 == 123
    assert traj.array.dtype == np.float64 and traj.array.shape == (n, len(names))
    assert traj.array.flags.c_contiguous and not traj.array.flags.owndata  # the capsule owns the buffer
    assert summary["steps"] == traj.steps
    t = traj["t"]
    assert np.shares_memory(t, traj.array) and t.shape == (n,)
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.6)
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)
    for legs in ("L1", "R1", "L2", "R2", "L3", "R3"):
        for c in ("hip_q_", "hip_qd_", "piston_x_", "piston_xd_", "pressure_", "valve_"):
            assert c + legs in traj
        for c in ("_fx", "_fy", "_fz", "_px", "_py", "_pz", "_depth"):
            assert "foot_" + legs + c in traj
    for corner in ("FL", "FR", "RL", "RR"):
        assert "corner_%s_fz" % corner in traj
    units = traj.units
    assert units["t"] == "s" and units["x"] == "m" and units["qw"] == "-" and units["vx"] == "m/s"
    assert units["wz"] == "rad/s" and units["pitch"] == "rad" and units["hip_q_L1"] == "rad"
    assert units["pressure_R3"] == "Pa" and units["foot_L1_fz"] == "N" and units["corner_RR_depth"] == "m"
    assert set(np.unique(traj["valve_L1"])) <= {0.0, 1.0}
    # The strobe: one sample per stride start, t = k * T.
    T = traj.stride_period
    assert traj.strobe.shape[1] == len(names)
    np.testing.assert_allclose(traj.strobe[:, 0], T * np.arange(traj.strobe.shape[0]), atol=1e-9)
    # Over the run the ground carries the robot's weight on average (forces in N, weight in N).
    fz = sum(traj[c] for c in names if c.endswith("_fz"))
    assert 0.5 * traj.body_weight < fz.mean() < 1.5 * traj.body_weight
    df = traj.to_dataframe()
    assert list(df.columns) == names and len(df) == n


def test_step_response_equals_cli(cli, tmp_path, sprawlita):
    expected = cli_json(cli, tmp_path, "step.json", "step-response", sprawlita, "--leg", 2, "--duration", 0.2)
    got = sprawl.step_response(sprawlita, leg=2, duration=0.2, series=True)
    series = got.pop("series")
    assert got == expected
    assert series["t"].shape == series["q"].shape and series["t"][0] == 0.0
    assert series["q"][0] == pytest.approx(np.radians(20.0))
    with pytest.raises(sprawl.InputError, match="--leg"):
        sprawl.step_response(leg=7)


def test_design_and_params():
    d = sprawl.design(None, set={"hip.stiffness": 0.2})
    assert d["hip"]["stiffness"] == 0.2
    paths = {p["path"]: p for p in sprawl.params()}
    assert paths["hip.stiffness"]["unit"] == "N*m/rad"
