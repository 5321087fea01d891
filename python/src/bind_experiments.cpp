// python/src/bind_experiments.cpp - scenarios (a file, or YAML/JSON text: a dict is passed as JSON
// by the package), their runs with the summary exactly as the command line writes it, the
// trajectory table, and robustness sweeps with a progress callback. Runs and sweeps release the
// GIL and stop on Ctrl-C (long_call.hpp).
#include <cmath>
#include <filesystem>

#include "common.hpp"
#include "long_call.hpp"
#include "vservo/core/error.hpp"
#include "vservo/experiments/scenario.hpp"
#include "vservo/experiments/sweep.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/results.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/io/sweep_files.hpp"

namespace vservo::python {

namespace {

/// A run's result with its scenario (summary.json needs both).
struct PyRunResult {
  Scenario scenario;
  RunResult result;
  /// summary.json's text, byte for byte as `vservo run` writes it.
  std::string summaryJsonText() const {
    nlohmann::json s = summaryJson(scenario, result);
    s["scenario_file"] = scenario.file;
    return s.dump(2) + "\n";
  }
  py::array trajectoryData() const {
    const TrajectoryLog& t = result.trajectory;
    const py::ssize_t rows = static_cast<py::ssize_t>(t.rows()), cols = static_cast<py::ssize_t>(t.columns().size());
    py::array_t<double> a({rows, cols});
    auto w = a.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < rows; ++i)
      for (py::ssize_t j = 0; j < cols; ++j) w(i, j) = t.at(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
    return a;
  }
  std::vector<std::string> trajectoryText() const {
    std::vector<std::string> out;
    out.reserve(result.trajectory.rows());
    for (std::size_t i = 0; i < result.trajectory.rows(); ++i) out.emplace_back(result.trajectory.text(i));
    return out;
  }
  /// Writes trajectory.csv then summary.json (atomically) into `dir`, as `vservo run --out`.
  void write(const std::filesystem::path& dir) const {
    std::filesystem::create_directories(dir);
    writeFileAtomically(dir / "trajectory.csv", trajectoryCsv(result.trajectory));
    writeFileAtomically(dir / "summary.json", summaryJsonText());
  }
};

py::dict recordDict(const sweep::Sweep& sw, const sweep::RunRecord& r) {
  py::dict d;
  d["index"] = r.index;
  d["grid_index"] = r.grid_index;
  d["run"] = r.run;
  d["seed"] = r.seed;
  py::dict pert, metrics;
  const auto pc = sw.perturbationColumns();
  for (std::size_t i = 0; i < pc.size() && i < r.perturbation.size(); ++i) pert[py::str(pc[i])] = r.perturbation[i];
  const auto mc = sw.metricColumns();
  for (std::size_t i = 0; i < mc.size() && i < r.metrics.size(); ++i) metrics[py::str(mc[i])] = r.metrics[i];
  d["perturbation"] = pert;
  d["status"] = r.status;
  d["converged"] = r.converged;
  d["metrics"] = metrics;
  d["note"] = r.note;
  d["wall_s"] = r.wall_s;
  return d;
}

}  // namespace

void bindExperiments(py::module_& m) {
  py::class_<Scenario>(m, "Scenario", "A loaded and validated scenario (docs/scenarios.md).")
      .def_readonly("file", &Scenario::file, "the path as given (messages only)")
      .def_readonly("name", &Scenario::name, "'name' field, or the file stem")
      .def_readonly("kind", &Scenario::kind, "'ibvs', 'i4r', 'arm_ibvs' or 'planning'")
      .def("__repr__", [](const Scenario& s) { return "Scenario('" + s.name + "', kind='" + s.kind + "')"; });
  m.def("load_scenario", [](const std::string& path) { return loadScenario(path); }, py::arg("path"),
        "Loads and validates a scenario file. ScenarioError (a ValueError) 'file:line:column: field: reason'.");
  m.def("parse_scenario", &parseScenario, py::arg("text"), py::arg("file") = "<text>",
        "Loads a scenario from YAML (or JSON) text; `file` names it in messages and gives the default name.");

  py::class_<PyRunResult>(m, "RunResult", "A run's summary and trajectory (the package's vservo.RunResult wraps it).")
      .def_property_readonly("status", [](const PyRunResult& r) { return r.result.summary.status; }, "RunStatus of the run")
      .def_property_readonly("converged", [](const PyRunResult& r) { return r.result.summary.converged(); }, "status == Converged")
      .def_property_readonly("scenario", [](const PyRunResult& r) { return r.scenario; }, "the Scenario that was run")
      .def("summary_json", &PyRunResult::summaryJsonText, "summary.json's text, byte for byte as `vservo run` writes it")
      .def("trajectory_columns", [](const PyRunResult& r) { return r.result.trajectory.columns(); }, "names of the numeric columns of trajectory.csv")
      .def("trajectory_text_column", [](const PyRunResult& r) { return r.result.trajectory.textColumn(); }, "name of the text column (last in trajectory.csv)")
      .def("trajectory_data", &PyRunResult::trajectoryData, "the numeric columns, (rows, columns) float64")
      .def("trajectory_text", &PyRunResult::trajectoryText, "the text column, one string per row")
      .def("trajectory_csv", [](const PyRunResult& r) { return trajectoryCsv(r.result.trajectory); }, "trajectory.csv's text, as `vservo run` writes it")
      .def("write", [](const PyRunResult& r, const std::string& dir) { r.write(dir); }, py::arg("out"),
           "Writes trajectory.csv then summary.json into `out` (each atomically), as `vservo run --out`.");

  m.def("run_scenario",
        [](const Scenario& sc, py::object out) {
          auto r = runLongCall<PyRunResult>([&](const std::atomic<bool>* interrupt) {
            RunControl control;
            control.interrupt = interrupt;
            PyRunResult res;
            res.scenario = sc;
            res.result = runScenario(sc, control);
            return res;
          });
          if (!out.is_none()) r.value.write(py::str(out).cast<std::string>());
          if (r.interrupted) raiseInterrupted(*r.signal_error, py::cast(std::move(r.value)));
          return r.value;
        },
        py::arg("scenario"), py::arg("out") = py::none(),
        "Runs a scenario without the GIL; with `out`, writes its files as `vservo run --out` does. Ctrl-C ends the\n"
        "run at its next cycle with status interrupted, writes the files (with `out`) and raises\n"
        "vservo.Interrupted (.result: the RunResult). ValueError if the task does not validate.");

  // ---- sweeps ----
  m.def("sweep_parameters", []() {
        py::list out;
        for (const sweep::ParameterInfo& p : sweep::parameters()) {
          py::dict d;
          d["key"] = std::string(p.key);
          d["unit"] = std::string(p.unit);
          d["setting"] = p.setting;
          d["kinds"] = std::string(p.kinds);
          d["meaning"] = std::string(p.meaning);
          out.append(d);
        }
        return out;
      }, "The perturbation parameters (docs/robustness.md): key, unit, setting, kinds, meaning.");
  m.def("run_sweep",
        [](const std::string& scenario_text, const std::string& scenario_file_name, long runs, std::uint64_t seed,
           const std::map<std::string, double>& params, const std::vector<std::pair<std::string, std::vector<double>>>& grid,
           int threads, const std::string& shard_text, py::object progress, py::object out) {
          sweep::SweepSpec spec;
          spec.scenario_text = scenario_text;
          spec.scenario_file_name = scenario_file_name;
          spec.runs = runs;
          spec.seed = seed;
          spec.params = params;
          for (const auto& [k, v] : grid) {
            spec.grid_keys.push_back(k);
            spec.grid_values.push_back(v);
          }
          const sweep::Sweep sw = sweep::makeSweep(spec);
          const sweep::Shard shard = sweep::parseShard(shard_text);
          if (!progress.is_none() && !PyCallable_Check(progress.ptr())) throwType("progress: expected a callable");
          auto r = runLongCall<sweep::ExecuteResult>([&](const std::atomic<bool>* interrupt) {
            sweep::ExecuteOptions opt;
            opt.threads = threads;
            opt.shard = shard;
            opt.interrupt = interrupt;
            if (!progress.is_none())
              opt.progress = [&progress](const sweep::Progress& p) {
                py::gil_scoped_acquire gil;
                try {
                  progress(p.done, p.total, p.elapsed_s);
                } catch (py::error_already_set& e) {
                  if (CallbackContext* ctx = callbackContext()) ctx->fail(e);
                }
              };
            return sweep::execute(sw, opt);
          });
          py::dict res;
          py::list records;
          for (const auto& rec : r.value.records) records.append(recordDict(sw, rec));
          res["records"] = records;
          res["hash"] = sw.hash();
          res["threads"] = r.value.threads;
          res["wall_s"] = r.value.wall_s;
          res["interrupted"] = r.value.interrupted;
          if (r.callback_error) throw std::move(*r.callback_error);
          if (r.interrupted || r.value.interrupted) {
            if (r.signal_error) raiseInterrupted(*r.signal_error, res);
            return res;
          }
          res["runs_csv"] = sweep::runsCsv(sw, r.value.records);
          // As the command line: the aggregate is computed from the text of runs.csv.
          res["aggregate"] = sweep::aggregate(sw, sweep::parseRunsCsv(sw, res["runs_csv"].cast<std::string>(), "runs.csv"),
                                              shard, true).dump();
          if (!out.is_none()) sweep::writeOutputs(py::str(out).cast<std::string>(), sw, shard, r.value.records);
          return res;
        },
        py::arg("scenario_text"), py::arg("scenario_file_name"), py::arg("runs"), py::arg("seed"), py::arg("params"),
        py::arg("grid"), py::arg("threads"), py::arg("shard"), py::arg("progress"), py::arg("out"),
        "The engine of vservo.sweep() (use that).");
}

}  // namespace vservo::python
