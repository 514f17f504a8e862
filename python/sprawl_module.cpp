// sprawl._sprawl: the Python binding of apps/api.h (docs/python.md). The pure-Python layer in
// python/sprawl/__init__.py wraps these functions with keyword defaults and the Trajectory class.
//
// Every function converts its Python arguments to JSON with the GIL held, releases the GIL for
// the C++ work (so Python threads simulate in parallel), and converts the CLI's JSON back to
// Python objects (JSON null and non-finite numbers, which the CLI prints as null, become None).
// sprawl::InputError becomes sprawl.InputError (a ValueError) with the same message and the
// attributes `file` and `key`.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "apps/api.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "core/trajectory_io.h"
#include "doe/analysis.h"

namespace py = pybind11;
using sprawl::Json;

namespace {

// ---- JSON <-> Python -------------------------------------------------------------------------

template <class J>
py::object to_python(const J& j) {
  switch (j.type()) {
    case J::value_t::null:
      return py::none();
    case J::value_t::boolean:
      return py::bool_(j.template get<bool>());
    case J::value_t::number_integer:
      return py::int_(j.template get<std::int64_t>());
    case J::value_t::number_unsigned:
      return py::int_(j.template get<std::uint64_t>());
    case J::value_t::number_float: {
      const double v = j.template get<double>();
      if (!std::isfinite(v)) return py::none();  // nlohmann::json writes NaN and inf as null
      return py::float_(v);
    }
    case J::value_t::string:
      return py::str(j.template get_ref<const std::string&>());
    case J::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(to_python(e));
      return std::move(l);
    }
    case J::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(*it);
      return std::move(d);
    }
    default:
      return py::none();  // binary and discarded values never occur here
  }
}

// repr(o), bounded (a 1 MB str is not echoed whole).
std::string shown_repr(const py::handle& o) { return sprawl::excerpt_text(py::repr(o).cast<std::string>()); }

// A Python str as UTF-8, or InputError naming `where` (a lone surrogate cannot be encoded: the
// cast would be pybind11's RuntimeError).
std::string utf8(const py::handle& o, const std::string& where) {
  if (!py::isinstance<py::str>(o)) throw sprawl::InputError(where, "", "got " + shown_repr(o) + ", expected a str");
  Py_ssize_t size = 0;
  const char* data = PyUnicode_AsUTF8AndSize(o.ptr(), &size);
  if (!data) {
    PyErr_Clear();
    throw sprawl::InputError(
        where, "", "got a str that is not valid Unicode (a lone surrogate?), expected text encodable as UTF-8");
  }
  return std::string(data, static_cast<std::size_t>(size));
}

// Nested at most kMaxJsonDepth deep, as a JSON file (core/json_io.h): the conversion recurses.
Json to_json(const py::handle& o, const std::string& where, int depth = 0) {
  if (o.is_none()) return nullptr;
  if (depth > sprawl::kMaxJsonDepth)
    throw sprawl::InputError(
        where, "", "nested deeper than " + std::to_string(sprawl::kMaxJsonDepth) + " levels (docs/input_limits.md)");
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) {
    // Python ints are unbounded; JSON here is int64 (or uint64 for large positives).
    try {
      return o.cast<std::int64_t>();
    } catch (const py::cast_error&) {
    }
    try {
      return o.cast<std::uint64_t>();
    } catch (const py::cast_error&) {
      throw sprawl::InputError(where, "",
                               "got the integer " + shown_repr(o) + ", expected one within 64 bits (-2^63 .. 2^64-1)");
    }
  }
  if (py::isinstance<py::float_>(o)) return o.cast<double>();  // includes numpy.float64
  if (py::isinstance<py::str>(o)) return utf8(o, where);
  if (py::isinstance<py::dict>(o)) {
    Json j = Json::object();
    for (const auto& kv : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(kv.first))
        throw sprawl::InputError(where, "", "dictionary keys must be strings, got " + shown_repr(kv.first));
      const std::string k = utf8(kv.first, where);
      j[k] = to_json(kv.second, where, depth + 1);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    Json j = Json::array();
    for (const auto& e : o) j.push_back(to_json(e, where, depth + 1));
    return j;
  }
  if (py::hasattr(o, "item") && py::hasattr(o, "dtype"))
    return to_json(o.attr("item")(), where, depth + 1);  // numpy scalar
  throw sprawl::InputError(
      where, "", "cannot convert " + shown_repr(o) + " to JSON (expected None, bool, int, float, str, list or dict)");
}

// {path: value, ...} -> overrides in the dict's order.
sprawl::api::Overrides overrides(const py::object& sets) {
  sprawl::api::Overrides out;
  if (sets.is_none()) return out;
  if (!py::isinstance<py::dict>(sets))
    throw sprawl::InputError("set", "", "expected a dict {path: value}, got " + shown_repr(sets));
  for (const auto& kv : sets.cast<py::dict>()) {
    if (!py::isinstance<py::str>(kv.first))
      throw sprawl::InputError("set", "", "parameter paths must be strings, got " + shown_repr(kv.first));
    out.emplace_back(utf8(kv.first, "set"), to_json(kv.second, "set"));
  }
  return out;
}

// A design argument: None (shipped design), a path (str), or a dict of design keys.
struct DesignArg {
  std::string path;
  bool is_json = false;
  Json json;
};

DesignArg design_arg(const py::object& design) {
  DesignArg d;
  if (design.is_none()) return d;
  if (py::isinstance<py::str>(design)) {
    d.path = utf8(design, "design");
    return d;
  }
  if (py::isinstance<py::dict>(design)) {
    d.is_json = true;
    d.json = to_json(design, "design");
    return d;
  }
  throw sprawl::InputError("design", "", "expected None, a design file's path or a dict, got " + shown_repr(design));
}

sprawl::Scenario resolve(const DesignArg& d, const sprawl::api::Overrides& sets, std::string* source) {
  return d.is_json ? sprawl::api::resolve_design_json(d.json, "(design dict)", sets, source)
                   : sprawl::api::resolve_design(d.path, sets, source);
}

// ---- NumPy arrays owned by capsules ----------------------------------------------------------

// A (rows, cols) float64 array over `v`'s buffer without copying it: the vector moves into a
// heap object that the array's capsule deletes with the last view.
py::array_t<double> owned_matrix(std::vector<double>&& v, std::size_t rows, std::size_t cols) {
  auto* heap = new std::vector<double>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  const auto stride = static_cast<py::ssize_t>(sizeof(double));
  return py::array_t<double>({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
                             {static_cast<py::ssize_t>(cols) * stride, stride}, heap->data(), owner);
}

py::array_t<double> owned_vector(std::vector<double>&& v) {
  const std::size_t n = v.size();
  auto* heap = new std::vector<double>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(double))}, heap->data(),
                             owner);
}

py::dict trajectory_dict(sprawl::Trajectory&& tr) {
  const auto cols = sprawl::trajectory_csv_columns();
  py::list names, units;
  for (const auto& c : cols) {
    names.append(c.name);
    units.append(c.unit);
  }
  std::vector<double> samples, strobe;
  {
    py::gil_scoped_release release;
    samples = sprawl::trajectory_table(tr.samples);
    strobe = sprawl::trajectory_table(tr.strobe);
  }
  py::dict d;
  d["array"] = owned_matrix(std::move(samples), tr.samples.size(), cols.size());
  d["strobe"] = owned_matrix(std::move(strobe), tr.strobe.size(), cols.size());
  d["columns"] = names;
  d["units"] = units;
  d["dt"] = tr.dt;
  d["stride_period"] = tr.stride_period;
  d["duty"] = tr.duty;
  d["body_weight"] = tr.body_weight;
  d["status"] = tr.status;
  d["end_time"] = tr.end_time;
  d["steps"] = tr.steps;
  return d;
}

// ---- the functions ---------------------------------------------------------------------------

py::object simulate(const py::object& design, const py::object& sets, const py::object& duration, bool stability,
                    bool trajectory) {
  const DesignArg d = design_arg(design);
  sprawl::api::Overrides o = overrides(sets);
  double dur = 0;
  if (!duration.is_none()) {
    if (py::isinstance<py::bool_>(duration) ||
        !(py::isinstance<py::float_>(duration) || py::isinstance<py::int_>(duration)))
      throw sprawl::InputError("duration", "duration",
                               "got " + shown_repr(duration) + ", expected a positive number [s] (or None)");
    dur = duration.cast<double>();
    if (!(dur > 0) || !std::isfinite(dur))
      throw sprawl::InputError("duration", "duration",
                               "got " + std::to_string(dur) + ", expected a positive finite number [s]");
  }
  nlohmann::ordered_json summary;
  sprawl::RunResult run;
  {
    py::gil_scoped_release release;
    std::string source;
    const sprawl::Scenario s = resolve(d, sprawl::api::simulate_overrides(std::move(o), dur, stability), &source);
    summary = sprawl::api::simulate_summary(s, source, trajectory ? &run : nullptr);
  }
  py::object out = to_python(summary);
  if (!trajectory) return out;
  return py::make_tuple(out, trajectory_dict(std::move(run.trajectory)));
}

py::object step_response(const py::object& design, const py::object& sets, int leg, double deflection_deg,
                         double duration, bool gravity, bool series) {
  const DesignArg d = design_arg(design);
  const sprawl::api::Overrides o = overrides(sets);
  sprawl::api::StepOptions options;
  options.leg = leg;
  options.deflection_deg = deflection_deg;
  options.duration = duration;
  options.gravity = gravity;
  nlohmann::ordered_json j;
  sprawl::StepResponseRun run;
  {
    py::gil_scoped_release release;
    std::string source;
    const sprawl::Scenario s = resolve(d, o, &source);
    j = sprawl::api::step_response(s, source, options, series ? &run : nullptr);
  }
  py::dict out = to_python(j).cast<py::dict>();
  if (series) {
    py::dict sr;
    sr["t"] = owned_vector(std::move(run.t));
    sr["q"] = owned_vector(std::move(run.q));
    out["series"] = sr;
  }
  return std::move(out);
}

py::object design(const py::object& design, const py::object& sets) {
  const DesignArg d = design_arg(design);
  const sprawl::api::Overrides o = overrides(sets);
  std::string source;
  const sprawl::Scenario s = resolve(d, o, &source);
  return to_python(sprawl::scenario_to_json(s));
}

void run_study(const py::object& study, const std::string& name, const std::string& out_dir, int jobs, bool quiet) {
  if (jobs < 0) throw sprawl::InputError("jobs", "jobs", "expected 0 (one per hardware thread) or more");
  if (py::isinstance<py::dict>(study)) {
    const nlohmann::json j = to_json(study, name);
    py::gil_scoped_release release;
    sprawl::api::run_study(name, &j, out_dir, jobs, quiet);
  } else {
    const std::string file = utf8(study, "study");
    py::gil_scoped_release release;
    sprawl::api::run_study(file, nullptr, out_dir, jobs, quiet);
  }
}

// Runs an api call with the GIL released (simulations take seconds; other Python threads run
// meanwhile) and converts its JSON result.
template <class F>
py::object released(F&& call) {
  nlohmann::ordered_json r;
  {
    py::gil_scoped_release release;
    r = call();
  }
  return to_python(r);
}

py::object synth(const std::string& design, const std::vector<std::string>& sets, const std::string& experiments,
                 double noise, int seed) {
  sprawl::api::SynthOptions o;
  o.design = design;
  o.sets = sets;
  o.experiments = experiments;
  o.noise = noise;
  o.seed = seed;
  return released([&] { return sprawl::api::synth(o); });
}

py::object design_matrix(const py::object& study, const std::string& name) {
  nlohmann::ordered_json r;
  if (py::isinstance<py::dict>(study)) {
    const nlohmann::json j = to_json(study, name);
    r = sprawl::api::design_matrix(name, &j);
  } else {
    r = sprawl::api::design_matrix(utf8(study, "study"), nullptr);
  }
  return to_python(r);
}

py::object misfit(const py::object& summary, const std::string& measured, const std::string& experiment) {
  return to_python(sprawl::api::misfit(to_json(summary, "summary"), measured, experiment));
}

py::object analyze(const std::string& results_file, const std::string& speed) {
  nlohmann::ordered_json a;
  {
    py::gil_scoped_release release;
    a = sprawl::api::analyze(results_file, speed);
  }
  return to_python(a);
}

std::string analysis_text(const py::object& analysis) {
  return sprawl::doe::analysis_text(to_json(analysis, "analysis"));
}

py::object optimize(const std::string& spec, const std::string& out_dir, int jobs, bool quiet,
                    const std::string& measured, const std::string& experiment) {
  if (jobs < 0) throw sprawl::InputError("jobs", "jobs", "expected 0 (one per hardware thread) or more");
  sprawl::api::OptimizeOptions o;
  o.out_dir = out_dir;
  o.jobs = jobs;
  o.quiet = quiet;
  o.measured = measured;
  o.experiment = experiment;
  return released([&] { return sprawl::api::optimize(spec, o); });
}

py::object calibrate(const std::string& spec, const std::string& out_dir, int jobs, bool quiet) {
  sprawl::api::CalibrateOptions o;
  o.out_dir = out_dir;
  o.jobs = jobs;
  o.quiet = quiet;
  return released([&] { return sprawl::api::calibrate(spec, o); });
}

py::object calibration_score(const std::string& spec, const std::string& design, const std::string& out_dir,
                             bool quiet) {
  sprawl::api::CalibrateOptions o;
  o.out_dir = out_dir;
  o.jobs = 1;
  o.quiet = quiet;
  return released([&] { return sprawl::api::calibration_score(spec, design, o); });
}

py::object explain(const std::string& design, const std::vector<std::string>& sets, const std::string& measured,
                   const std::string& out, const std::vector<std::string>& candidates,
                   const std::vector<std::string>& calibrate, bool no_calibrate,
                   const std::vector<std::string>& proposals, int folds, int jobs, int scan, int max_evaluations,
                   int fold_evaluations, double max_time, const std::string& journal, bool quiet) {
  sprawl::api::ExplainOptions o;
  o.design = design;
  o.sets = sets;
  o.measured = measured;
  o.out = out;
  o.candidates = candidates;
  o.calibrate = calibrate;
  o.no_calibrate = no_calibrate;
  o.proposals = proposals;
  o.folds = folds;
  o.jobs = jobs;
  o.scan = scan;
  o.max_evals = max_evaluations;
  o.fold_evals = fold_evaluations;
  o.max_time = max_time;
  o.journal = journal;  // the CLI's --journal: the same sprawl::api::explain opens and checks it
  o.quiet = quiet;
  return released([&] { return sprawl::api::explain(o); });
}

py::list params() {
  py::list out;
  for (const sprawl::ParamInfo& p : sprawl::parameter_list()) {
    py::dict d;
    d["path"] = p.path;
    d["unit"] = p.unit;
    d["kind"] = p.kind;
    if (p.kind == "choice") d["options"] = p.options;
    out.append(d);
  }
  return out;
}

py::list trajectory_columns() {
  py::list out;
  for (const auto& c : sprawl::trajectory_csv_columns()) out.append(py::make_tuple(c.name, c.unit));
  return out;
}

}  // namespace

PYBIND11_MODULE(_sprawl, m) {
  m.doc() = "sprawl-sim: the Sprawl hexapod simulator (C++ core; see docs/python.md)";

  // sprawl.InputError(ValueError): bad input, the CLI's exit code 2. Attributes file and key.
  static py::exception<sprawl::InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const sprawl::InputError& e) {
      py::object err = py::reinterpret_borrow<py::object>(input_error.ptr())(e.what());
      err.attr("file") = e.file();
      err.attr("key") = e.key();
      PyErr_SetObject(input_error.ptr(), err.ptr());
    }
  });

  m.def("simulate", &simulate, py::arg("design"), py::arg("set"), py::arg("duration"), py::arg("stability"),
        py::arg("trajectory"));
  m.def("step_response", &step_response, py::arg("design"), py::arg("set"), py::arg("leg"), py::arg("deflection_deg"),
        py::arg("duration"), py::arg("gravity"), py::arg("series"));
  m.def("design", &design, py::arg("design"), py::arg("set"));
  m.def("run_study", &run_study, py::arg("study"), py::arg("name"), py::arg("out_dir"), py::arg("jobs"),
        py::arg("quiet"));
  m.def("synth", &synth, py::arg("design"), py::arg("sets"), py::arg("experiments"), py::arg("noise"), py::arg("seed"));
  m.def("design_matrix", &design_matrix, py::arg("study"), py::arg("name"));
  m.def("misfit", &misfit, py::arg("summary"), py::arg("measured"), py::arg("experiment"));
  m.def("analyze", &analyze, py::arg("results_file"), py::arg("speed"));
  m.def("analysis_text", &analysis_text, py::arg("analysis"));
  m.def("optimize", &optimize, py::arg("spec"), py::arg("out_dir"), py::arg("jobs"), py::arg("quiet"),
        py::arg("measured"), py::arg("experiment"));
  m.def("calibrate", &calibrate, py::arg("spec"), py::arg("out_dir"), py::arg("jobs"), py::arg("quiet"));
  m.def("calibration_score", &calibration_score, py::arg("spec"), py::arg("design"), py::arg("out_dir"),
        py::arg("quiet"));
  m.def("explain", &explain, py::arg("design"), py::arg("sets"), py::arg("measured"), py::arg("out"),
        py::arg("candidates"), py::arg("calibrate"), py::arg("no_calibrate"), py::arg("proposals"), py::arg("folds"),
        py::arg("jobs"), py::arg("scan"), py::arg("max_evaluations"), py::arg("fold_evaluations"), py::arg("max_time"),
        py::arg("journal"), py::arg("quiet"));
  m.def("params", &params);
  m.def("trajectory_columns", &trajectory_columns);
  m.def("data_dir", &sprawl::cli::data_dir);
}
