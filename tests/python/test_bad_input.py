# The bad-input table of issue 15 for the Python module (docs/input_limits.md): every row must
# raise sprawl.InputError (a ValueError, the CLI's exit code 2) whose message contains a word,
# never RuntimeError, a crash or a silent wrong result. Tiny durations: each row is fast.
import json

import pytest

import sprawl

FAST = {"simulation.transient": 0.05}


def deep(n):
    v = []
    for _ in range(n):
        v = [v]
    return v


@pytest.fixture
def files(tmp_path):
    n = 100000
    (tmp_path / "deep.json").write_text('{"body":{"mass":' + "[" * n + "]" * n + "}}")
    (tmp_path / "overflow.json").write_text('{"hip": {"stiffness": 1e309}}')
    (tmp_path / "bigkey.json").write_text('{"' + "a" * (1 << 20) + '": 1}')
    (tmp_path / "study_metric.json").write_text(json.dumps({
        "name": "s", "factors": [{"path": "hip.stiffness", "unit": "N*m/rad", "levels": [0.1, 0.2]}],
        "design": {"type": "full_factorial"}, "responses": ["nonexistent_metric"],
        "simulation": {"duration": 0.35, "transient": 0.05}}))
    return tmp_path


ROWS = [
    # (case, call, word in the message)
    ("1 deep design file", lambda d: sprawl.design(str(d / "deep.json")), "nested deeper than 64"),
    ("1 deep study file", lambda d: sprawl.run_study(str(d / "deep.json"), out_dir=str(d / "o")), "nested deeper than 64"),
    ("1 deep optimizer spec", lambda d: sprawl.optimize(str(d / "deep.json"), out_dir=str(d / "o")), "nested deeper than 64"),
    ("1 deep results", lambda d: sprawl.analyze(str(d / "deep.json")), "nested deeper than 64"),
    ("1 deep dict", lambda d: sprawl.design({"body": {"mass": deep(100000)}}), "nested deeper than 64"),
    ("1 deep set value", lambda d: sprawl.design(set={"hip.stiffness": deep(1000)}), "nested deeper than 64"),
    ("4 1e309 in a file", lambda d: sprawl.design(str(d / "overflow.json")), "beyond the range of a double"),
    ("5 a directory as design", lambda d: sprawl.design(str(d)), "directory"),
    ("5 a directory as study", lambda d: sprawl.run_study(str(d), out_dir=str(d / "o")), "directory"),
    ("7 duration 1e6", lambda d: sprawl.simulate(None, set=FAST, duration=1e6), "steps"),
    ("7 stride_period 1e-9", lambda d: sprawl.simulate(None, set={"gait.stride_period": 1e-9}), "GiB"),
    ("8 duration 1e300", lambda d: sprawl.simulate(None, duration=1e300), "steps"),
    ("8 duration nan", lambda d: sprawl.simulate(None, duration=float("nan")), "duration"),
    ("8 deflection nan", lambda d: sprawl.step_response(None, deflection_deg=float("nan")), "deflection"),
    ("8 rtol 0", lambda d: sprawl.design(set={"simulation.integrator": "cvode_bdf", "simulation.rtol": 0}),
     "simulation.rtol"),
    ("8 cvode stick_slip", lambda d: sprawl.design(set={"simulation.integrator": "cvode_bdf",
                                                        "contact.friction.law": "stick_slip"}), "contact.friction.law"),
    ("9 study response", lambda d: sprawl.run_study(str(d / "study_metric.json"), out_dir=str(d / "o")),
     "run-summary metric"),
    ("11 lone surrogate in a set path", lambda d: sprawl.design(set={"hip.stiffness\ud800": 0.1}), "Unicode"),
    ("11 lone surrogate in a set value", lambda d: sprawl.design(set={"contact.model": "\ud800"}), "Unicode"),
    ("11 lone surrogate in a design path", lambda d: sprawl.design("\ud800.json"), "Unicode"),
    ("11 seed 2**70", lambda d: sprawl.design(set={"simulation.seed": 2 ** 70}), "64 bits"),
    ("11 duration '1'", lambda d: sprawl.simulate(None, duration="1"), "duration"),
    ("11 duration True", lambda d: sprawl.simulate(None, duration=True), "duration"),
    ("12 1 MB unknown key", lambda d: sprawl.design(str(d / "bigkey.json")), "unknown key"),
    ("12 1 MB unknown set path", lambda d: sprawl.design(set={"a" * (1 << 20): 1}), "unknown parameter path"),
]


@pytest.mark.parametrize("case,call,word", ROWS, ids=[r[0] for r in ROWS])
def test_bad_input_is_an_input_error(files, case, call, word):
    with pytest.raises(sprawl.InputError) as e:
        call(files)
    message = str(e.value)
    assert word in message, "%s: %r lacks %r" % (case, message[:500], word)
    assert len(message) < 2000, "%s: the message echoes too much (%d characters)" % (case, len(message))
    assert isinstance(e.value, ValueError)
