// rlc._core: the library's JSON entry points (solver/run.h) for Python, with dicts for JSON
// (pybind11_json). rlc/__init__.py wraps them; nothing here is meant to be called directly.
//
// Solves and simulations release the GIL; a progress callback takes it back once per Ipopt
// iteration, and Ctrl-C (or an exception in the callback) stops the solve and is raised after it.

#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11_json/pybind11_json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/version.h"
#include "models/registry.h"
#include "solver/export.h"
#include "solver/problem.h"
#include "solver/reference_law.h"
#include "solver/result.h"
#include "solver/run.h"

namespace py = pybind11;

namespace {

// Rows of equal-length vectors as an (n, m) array.
py::array_t<double> Stack(const std::vector<Eigen::VectorXd>& rows) {
  const py::ssize_t n = static_cast<py::ssize_t>(rows.size());
  const py::ssize_t m = rows.empty() ? 0 : static_cast<py::ssize_t>(rows.front().size());
  py::array_t<double> out({n, m});
  auto a = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t j = 0; j < m; ++j) a(i, j) = rows[i][j];
  }
  return out;
}

// Square matrices as an (n, m, m) array.
py::array_t<double> Stack(const std::vector<Eigen::MatrixXd>& matrices) {
  const py::ssize_t n = static_cast<py::ssize_t>(matrices.size());
  const py::ssize_t m = matrices.empty() ? 0 : static_cast<py::ssize_t>(matrices.front().rows());
  py::array_t<double> out({n, m, m});
  auto a = out.mutable_unchecked<3>();
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t j = 0; j < m; ++j) {
      for (py::ssize_t k = 0; k < m; ++k) a(i, j, k) = matrices[i](j, k);
    }
  }
  return out;
}

nlohmann::json Solve(const nlohmann::json& problem, const py::object& progress) {
  std::optional<py::error_already_set> raised;  // Ctrl-C, or the callback's own exception
  rlc::SolveOptions options;
  options.progress = [&](const rlc::IterationProgress& p) {
    py::gil_scoped_acquire gil;
    if (raised) return false;  // stopped already (a solve may ask again, on its next mesh)
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (progress.is_none()) return true;
      py::dict d;
      d["iteration"] = p.iteration;
      d["objective"] = p.objective;
      d["constraint_violation"] = p.constraint_violation;
      d["dual_infeasibility"] = p.dual_infeasibility;
      d["elapsed_seconds"] = p.elapsed_seconds;
      d["barrier"] = p.barrier;
      d["regularization"] = p.regularization;
      d["primal_step"] = p.primal_step;
      d["dual_step"] = p.dual_step;
      d["line_search_trials"] = p.line_search_trials;
      const py::object answer = progress(d);
      return answer.is_none() || PyObject_IsTrue(answer.ptr()) == 1;  // None or truthy: go on
    } catch (py::error_already_set& e) {
      raised = std::move(e);
      return false;
    }
  };
  rlc::SolveOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = rlc::RunSolve(problem, options);
  }
  if (raised) throw *raised;
  return {{"result", std::move(outcome.result)}, {"success", outcome.success}, {"message", outcome.message}};
}

nlohmann::json Simulate(const nlohmann::json& document, const nlohmann::json& request, int threads) {
  rlc::JsonObjectReader reader(request, "");
  rlc::SimulationRequest parsed = rlc::ReadSimulationRequest(reader);
  reader.Finish();
  if (threads < 0 || threads > 1024) {
    throw rlc::InputError("/threads", "must be an integer in [0, 1024] (got " + std::to_string(threads) + ")");
  }
  parsed.threads = threads;
  py::gil_scoped_release release;
  return rlc::RunSimulation(document, parsed);
}

// The knots of a result's tape with the rates its interpolants use (xdot = f(x, u), the Riccati
// rate of S), as rlc::LoadResult computes them.
py::dict TapeKnots(const nlohmann::json& result) {
  const rlc::LoadedResult loaded = rlc::LoadResult(result);
  const rlc::Tape& tape = loaded.tape;
  py::dict d;
  d["t"] = py::array_t<double>(static_cast<py::ssize_t>(tape.t.size()), tape.t.data());
  d["x"] = Stack(tape.x);
  d["xdot"] = Stack(tape.xdot);
  d["u"] = Stack(tape.u);
  d["S"] = Stack(tape.S);
  d["Sdot"] = Stack(tape.Sdot);
  return d;
}

// rlc::Tape's own interpolants at the given times (what the Python Tape is tested against).
py::dict TapeAt(const nlohmann::json& result, const std::vector<double>& times) {
  const rlc::LoadedResult loaded = rlc::LoadResult(result);
  std::vector<Eigen::VectorXd> x, xdot, u;
  std::vector<Eigen::MatrixXd> S;
  for (double t : times) {
    x.push_back(loaded.tape.State(t));
    xdot.push_back(loaded.tape.StateRate(t));
    u.push_back(loaded.tape.Input(t));
    S.push_back(loaded.tape.CostToGo(t));
  }
  py::dict d;
  d["x"] = Stack(x);
  d["xdot"] = Stack(xdot);
  d["u"] = Stack(u);
  d["S"] = Stack(S);
  return d;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "rlc's C++ entry points (see the rlc package)";
  m.attr("version") = rlc::kVersion;
  // InputError becomes rlc.errors.InputError(message, pointer, detail), a ValueError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const rlc::InputError& e) {
      const py::object type = py::module_::import("rlc.errors").attr("InputError");
      PyErr_SetObject(type.ptr(), py::make_tuple(e.what(), e.pointer(), e.detail()).ptr());
    }
  });
  m.def("solve", &Solve, py::arg("problem"), py::arg("progress"));
  m.def("simulate", &Simulate, py::arg("document"), py::arg("request"), py::arg("threads"));
  m.def("passive", [](const nlohmann::json& problem) {
    py::gil_scoped_release release;
    return rlc::RunPassive(problem);
  });
  m.def("with_warm_start", &rlc::WithWarmStart);
  m.def("models", &rlc::ModelCatalogJson);
  m.def("problem_schema", &rlc::ProblemSchema);
  m.def("export_csv", &rlc::ExportCsv);
  m.def("export_npz", [](const nlohmann::json& document) { return py::bytes(rlc::ExportNpz(document)); });
  m.def("tape_knots", &TapeKnots);
  m.def("tape_at", &TapeAt);
}
