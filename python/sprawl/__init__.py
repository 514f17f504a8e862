"""sprawl-sim from Python: the same code path as the `sprawl` CLI (apps/api.h).

    import sprawl
    summary = sprawl.simulate(None, set={"gait.stride_period": 0.12}, duration=6.0)
    print(summary["speed"])

Every function releases the GIL while the simulator runs, so threads simulate in parallel.
Bad input raises sprawl.InputError (a ValueError) with the CLI's message; its attributes
`file` and `key` name what was wrong. The API with units is in docs/python.md.
"""

import json as _json
import os as _os

from . import _sprawl
from ._sprawl import InputError

__all__ = [
    "InputError", "Trajectory", "simulate", "step_response", "design", "params", "trajectory_columns",
    "run_study", "study_results", "study_table", "analyze", "analysis_text", "optimize", "calibrate",
    "calibration_score", "explain", "synth", "design_matrix", "misfit", "data_dir",
]


def _input_error(file, key, message):
    """An InputError raised from Python, composed like the C++ one (core/error.h)."""
    text = (file + ": " if file else "") + ("key '%s': " % key if key else "") + message
    err = InputError(text)
    err.file, err.key = file, key
    return err


def _design_arg(design):
    if design is None or isinstance(design, dict):
        return design
    if isinstance(design, (str, _os.PathLike)):
        return _os.fspath(design)
    raise _input_error("design", "", "expected None, a design file's path or a dict, got %r" % (design,))


class Trajectory:
    """A run's recorded samples (docs/trajectory.md for the columns and their SI units).

    array    (N, C) float64 NumPy array, one row per sample at simulation.record_rate; it owns
             the simulator's buffer (no copy was made on the way to Python)
    strobe   (M, C) float64, one row at each stride start t = k * stride_period
    columns  the C column names, in order; units: their units ("s", "m", "N", "-", ...)
    t[name]  traj["x"] is the column as a 1-D view into `array` (no copy)
    dt, stride_period [s], duty [-], body_weight [N], status, end_time [s], steps
    """

    def __init__(self, raw):
        self.array = raw["array"]
        self.strobe = raw["strobe"]
        self.columns = list(raw["columns"])
        self.units = dict(zip(raw["columns"], raw["units"]))
        self._index = {c: i for i, c in enumerate(self.columns)}
        for k in ("dt", "stride_period", "duty", "body_weight", "status", "end_time", "steps"):
            setattr(self, k, raw[k])

    def __getitem__(self, name):
        try:
            return self.array[:, self._index[name]]
        except KeyError:
            raise KeyError("no trajectory column %r (see docs/trajectory.md)" % (name,)) from None

    def __contains__(self, name):
        return name in self._index

    def __len__(self):
        return self.array.shape[0]

    def keys(self):
        return list(self.columns)

    def as_dict(self):
        """{column name: 1-D view into array}."""
        return {c: self.array[:, i] for i, c in enumerate(self.columns)}

    def to_dataframe(self, strobe=False):
        """A pandas.DataFrame of the samples (or of the strobe samples); pandas imported lazily."""
        import pandas
        return pandas.DataFrame(self.strobe if strobe else self.array, columns=self.columns, copy=False)

    def __repr__(self):
        return "<sprawl.Trajectory %d samples x %d columns, status %s, end_time %g s>" % (
            self.array.shape[0], self.array.shape[1], self.status, self.end_time)


def simulate(design=None, set=None, duration=None, stability=False, trajectory=False):
    """One simulated run: the summary `sprawl simulate --out` writes, as a dict.

    design      None (the shipped Sprawlita design), a design file's path, or a dict of design keys
    set         {parameter path: value}, applied in order after the design (like --set)
    duration    simulated time [s] (like --duration; None keeps simulation.duration)
    stability   also compute Floquet multipliers and disturbance rejection (like --stability)
    trajectory  also return the recorded trajectory: (summary, Trajectory)
    """
    out = _sprawl.simulate(_design_arg(design), set, duration, bool(stability), bool(trajectory))
    if trajectory:
        summary, raw = out
        return summary, Trajectory(raw)
    return out


def step_response(design=None, set=None, leg=0, deflection_deg=20.0, duration=0.4, gravity=False, series=False):
    """The leg step response of Fig. 2b (`sprawl step-response`) as a dict.

    With series=True the dict also has "series": {"t": [s], "q": [rad]} as float64 arrays.
    """
    return _sprawl.step_response(_design_arg(design), set, int(leg), float(deflection_deg), float(duration),
                                 bool(gravity), bool(series))


def design(design=None, set=None):
    """The complete design (every parameter) after the overrides, as `sprawl design` writes it."""
    return _sprawl.design(_design_arg(design), set)


def params():
    """Every parameter path: [{"path", "unit", "kind", ["options"]}, ...] (`sprawl params`)."""
    return _sprawl.params()


def trajectory_columns():
    """[(name, unit), ...] of a trajectory's columns, in order."""
    return _sprawl.trajectory_columns()


def data_dir():
    """The shipped data folder (data/ of the source tree, or $SPRAWL_DATA_DIR)."""
    return _sprawl.data_dir()


def run_study(study, out_dir="study_out", jobs=0, quiet=True, name=None):
    """Runs a study like `sprawl doe STUDY --out DIR --jobs N` and returns its results.json as a dict.

    study   a study file's path or a dict (docs/doe.md); relative paths in a dict are relative to
            the current directory unless `name` (a path naming it in messages) says otherwise
    jobs    parallel runs (0: one per hardware thread)
    Resumes from out_dir/runs.jsonl: runs already journaled are not run again.
    """
    out_dir = _os.fspath(out_dir)
    _os.makedirs(out_dir, exist_ok=True)
    if isinstance(study, dict):
        if name is None:
            name = _os.path.join(_os.getcwd(), "(study dict)")
        _sprawl.run_study(study, _os.fspath(name), out_dir, int(jobs), bool(quiet))
    else:
        _sprawl.run_study(_os.fspath(study), "", out_dir, int(jobs), bool(quiet))
    return study_results(out_dir)


def _results_file(results):
    results = _os.fspath(results)
    return _os.path.join(results, "results.json") if _os.path.isdir(results) else results


def study_results(results):
    """A study's results.json (a study directory or the file) as a dict: study, columns, rows."""
    path = _results_file(results)
    try:
        with open(path) as f:
            return _json.load(f)
    except OSError as e:
        raise _input_error(path, "", "cannot open the results file (%s)" % e.strerror) from None


def study_table(results):
    """A study's result table as a pandas.DataFrame, one row per run, columns as in results.csv.

    `attrs["units"]` and `attrs["roles"]` map column names to unit and role (factor, response,
    meta). pandas is imported only here.
    """
    import pandas
    r = study_results(results)
    names = [c["name"] for c in r["columns"]]
    df = pandas.DataFrame([[row.get(n) for n in names] for row in r["rows"]], columns=names)
    df.attrs["units"] = {c["name"]: c.get("unit", "") for c in r["columns"]}
    df.attrs["roles"] = {c["name"]: c.get("role", "") for c in r["columns"]}
    df.attrs["study"] = r.get("study", {}).get("name", "")
    return df


def analyze(results, speed="speed"):
    """Effects, ANOVA, stable fraction, fastest stable point (`sprawl analyze --out`) as a dict."""
    return _sprawl.analyze(_results_file(results), speed)


def analysis_text(analysis):
    """The readable tables `sprawl analyze` prints, from analyze()'s dict."""
    return _sprawl.analysis_text(analysis)


def optimize(spec, out_dir="optimize_out", jobs=0, quiet=True, measured=None, experiment=None):
    """`sprawl optimize SPEC --out DIR`: runs (or resumes) the search; returns result.json as a dict.

    Writes out_dir/result.json, best_design.json (when a feasible point was found) and the
    convergence figure. measured/experiment add the response "misfit" (docs/optimize.md).
    """
    out_dir = _os.fspath(out_dir)
    _os.makedirs(out_dir, exist_ok=True)
    return _sprawl.optimize(_os.fspath(spec), out_dir, int(jobs), bool(quiet),
                            "" if measured is None else _os.fspath(measured), experiment or "")


def calibrate(spec, out_dir="calibrate_out", jobs=2, quiet=True):
    """`sprawl calibrate SPEC --out DIR`: the joint calibration (docs/calibration.md, stage 4).

    Runs (or resumes from out_dir/runs.jsonl) the search, writes out_dir/result.json and
    best_design.json, and returns the summary the CLI prints: J, variant, terms, x (the best
    point), evaluations, best_design, result.
    """
    return _sprawl.calibrate(_os.fspath(spec), _os.fspath(out_dir), int(jobs), bool(quiet))


def calibration_score(spec, design, out_dir="calibrate_out", quiet=True):
    """`sprawl calibrate SPEC --score DESIGN`: the cost J of one design file, no search.

    Returns (and writes to out_dir/score.json) J, its terms and the reference run's metrics.
    """
    return _sprawl.calibration_score(_os.fspath(spec), _os.fspath(design), _os.fspath(out_dir), bool(quiet))


def explain(measured, design=None, set=None, out=None, candidates=None, calibrate=None, no_calibrate=False,
            propose=None, folds=0, jobs=2, scan=9, max_evaluations=20, fold_evaluations=6, max_time=0.0,
            journal=None, quiet=True):
    """`sprawl explain DESIGN --measured FILE`: from measured data to the missing physics (docs/explain.md).

    Returns the report as a dict (docs/architecture.md "Explain report"). design: None (the shipped
    Sprawlita) or a design file's path; set: {path: value} overrides; out: also write the report
    there, with <out>_extended_design.json and <out>_residuals.png beside it; candidates: ids to
    try (default all); calibrate: ["PATH=LO:HI[:log]", ...]; propose: ["PATH=V1,V2,...", ...];
    max_time: wall-clock limit [s] (0 = none); journal: a run journal file (JSONL), the CLI's
    --journal (docs/explain.md "Journal and resume"): every finished simulation is recorded, and a
    rerun on the same file reads them back instead of simulating them again; a journal of another
    design, a damaged one or one in use raises InputError. The other arguments are the CLI's options.
    """
    if isinstance(design, dict):
        raise _input_error("design", "", "explain takes a design file's path or None, not a dict")
    design = _design_arg(design) or ""
    sets = [] if set is None else ["%s=%s" % (k, _json.dumps(v)) for k, v in dict(set).items()]
    return _sprawl.explain(design, sets, _os.fspath(measured), "" if out is None else _os.fspath(out),
                           list(candidates or []), list(calibrate or []), bool(no_calibrate), list(propose or []),
                           int(folds), int(jobs), int(scan), int(max_evaluations), int(fold_evaluations),
                           float(max_time), "" if journal is None else _os.fspath(journal), bool(quiet))


def design_matrix(study, name=None):
    """The runs a study would make, without running them (`sprawl doe` expands the same way).

    study: a study file's path or a dict (name: how messages call it, default "study"). Returns
    {name, runs, factors, design, rows: [{run_index, replicate, seed, factors, set}]} in run order.
    """
    if isinstance(study, dict):
        return _sprawl.design_matrix(study, name or "study")
    return _sprawl.design_matrix(_os.fspath(study), "")


def misfit(summary, measured, experiment):
    """The misfit of a run summary (sprawl.simulate's dict) against one experiment of a measured file.

    Returns {experiment, misfit (sum of squared z-scores, None if a metric is missing), z: {metric: z}}.
    """
    return _sprawl.misfit(summary, _os.fspath(measured), experiment)


def synth(experiments, design=None, set=None, noise=0.02, seed=1, out=None):
    """`sprawl synth DESIGN --experiments FILE`: measured data simulated from a truth design.

    Each observation gets seeded Gaussian noise of standard deviation noise x |value| (a trace's
    bins: noise x the trace's range) and that sigma. design: None (the shipped Sprawlita) or a
    design file's path; set: {path: value} overrides of the truth. Returns the dataset (the
    format `sprawl explain --measured` reads); out: also write it there.
    """
    if isinstance(design, dict):
        raise _input_error("design", "", "synth takes a design file's path or None, not a dict")
    sets = [] if set is None else ["%s=%s" % (k, _json.dumps(v)) for k, v in dict(set).items()]
    data = _sprawl.synth(_design_arg(design) or "", sets, _os.fspath(experiments), float(noise), int(seed))
    if out is not None:
        with open(_os.fspath(out), "w") as f:
            _json.dump(data, f, indent=2)
            f.write("\n")
    return data

