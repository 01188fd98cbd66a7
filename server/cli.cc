#include "server/cli.h"

#include <cstdio>
#include <fstream>
#include <optional>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/verification.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  rlc passive PROBLEM.json\n"
    "  rlc solve PROBLEM.json [-o RESULT.json] [--warm-start RESULT.json]\n"
    "  rlc simulate FILE --walkers W --steps N --seed S [--index time|phase] [--threads T]\n"
    "     FILE: a problem (its passive cycle is walked) or a solve result (its tape and S)\n";

// A command-line usage error (exit 2), like InputError but for flags.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot open " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseJsonText(buffer.str());
}

// Flags of the form --name value; each may appear once and must be known.
class Flags {
 public:
  Flags(const std::vector<std::string>& args, std::size_t first,
        const std::vector<std::string>& known) {
    for (std::size_t i = first; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a.rfind("--", 0) != 0 && a != "-o") throw UsageError("unexpected argument " + a);
      const std::string name = a == "-o" ? "output" : a.substr(2);
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        throw UsageError("unknown flag --" + name);
      }
      if (i + 1 >= args.size()) throw UsageError("--" + name + " needs a value");
      if (!values_.emplace(name, args[++i]).second) throw UsageError("--" + name + " given twice");
    }
  }
  long long Integer(const std::string& name, long long fallback, long long lo, long long hi) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return fallback;
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(it->second, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != it->second.size() || v < lo || v > hi) {
      throw UsageError("--" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "] (got " + it->second + ")");
    }
    return v;
  }
  std::string String(const std::string& name, const std::string& fallback) const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }

 private:
  std::map<std::string, std::string> values_;
};

nlohmann::json ComplexListJson(const std::vector<std::complex<double>>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : values) out.push_back({{"re", v.real()}, {"im", v.imag()}, {"abs", std::abs(v)}});
  return out;
}

int Passive(const std::vector<std::string>& args, std::ostream& out) {
  if (args.size() != 2) throw UsageError("passive takes one PROBLEM.json");
  const Problem problem = ParseProblem(ReadJsonFile(args[1]));
  const HybridModel& model = *problem.model;
  const PassiveGait gait = FindPassiveGait(model, problem.terrain_nominal,
                                           PassiveGaitGuess(model, problem.terrain_nominal));
  const Eigen::VectorXd& x = gait.post_impact_state;
  out << nlohmann::json{{"post_impact_state", std::vector<double>(x.data(), x.data() + x.size())},
                        {"state_names", model.StateNames()},
                        {"period", gait.period},
                        {"return_map_eigenvalues", ComplexListJson(gait.return_map_eigenvalues)},
                        {"stable", gait.stable},
                        {"slope", gait.terrain},
                        {"terrain", problem.TerrainFromSi(gait.terrain)},
                        {"terrain_unit", problem.terrain_unit},
                        {"newton_iterations", gait.iterations},
                        {"residual", gait.residual}}
                         .dump(2)
      << "\n";
  return 0;
}

int Solve(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("-", 0) == 0) throw UsageError("solve needs a PROBLEM.json");
  const Flags flags(args, 2, {"output", "warm-start"});
  nlohmann::json document = ReadJsonFile(args[1]);
  if (const std::string warm = flags.String("warm-start", ""); !warm.empty()) {
    if (!document.is_object()) throw InputError("", "must be an object");
    document["initial_guess"] = {{"type", "result"}, {"result", ReadJsonFile(warm)}};
  }
  const Problem problem = ParseProblem(document);
  const ProgressCallback progress = [&err](const IterationProgress& p) {
    char line[160];
    std::snprintf(line, sizeof line, "iter %5d  objective %.8e  violation %.3e  dual %.3e  %.1f s\n",
                  p.iteration, p.objective, p.constraint_violation, p.dual_infeasibility, p.elapsed_seconds);
    err << line << std::flush;
    return true;
  };
  const SolveReport report = SolveRobustCycle(problem, progress);
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  std::optional<Verification> verification;
  std::string verification_error;
  try {
    verification = VerifySolution(problem, report.layout, tape);
  } catch (const std::exception& e) {
    verification_error = e.what();
  }
  nlohmann::json result = ResultJson(problem, report, tape, verification);
  if (!verification_error.empty()) result["verification_error"] = verification_error;
  const std::string output = flags.String("output", "");
  if (!output.empty()) {
    std::ofstream file(output);
    if (!file) throw UsageError("cannot write " + output);
    file << result.dump(1) << "\n";
    nlohmann::json summary = {{"status", result["status"]},
                              {"objective", result["objective"]},
                              {"objective_value", result["objective_value"]},
                              {"initial_objective_value", result["initial_objective_value"]},
                              {"integrated_objective_value", result["integrated_objective_value"]},
                              {"solver", result["solver"]},
                              {"result_file", output}};
    if (result.contains("verification")) summary["verification"] = result["verification"];
    out << summary.dump(2) << "\n";
  } else {
    out << result.dump(1) << "\n";
  }
  if (!report.success) {
    err << "rlc: the solve failed: Ipopt status " << report.ipopt.status_name
        << "; largest constraint violation " << report.largest_violation.amount << " ("
        << report.largest_violation.description << ")\n";
    return 1;
  }
  return 0;
}

int Simulate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("--", 0) == 0) throw UsageError("simulate needs a FILE");
  const Flags flags(args, 2, {"walkers", "steps", "seed", "index", "threads"});
  const nlohmann::json document = ReadJsonFile(args[1]);
  const bool is_result = LooksLikeResult(document);
  std::optional<LoadedResult> loaded;
  if (is_result) loaded = LoadResult(document);
  const Problem problem = is_result ? loaded->problem : ParseProblem(document);
  SimulationOptions options;
  options.walkers = static_cast<int>(flags.Integer("walkers", 20, 1, 100000));
  options.steps = static_cast<int>(flags.Integer("steps", 100, 1, 100000000));
  options.seed = static_cast<std::uint64_t>(flags.Integer("seed", 1, 0, (1LL << 62)));
  options.threads = static_cast<int>(flags.Integer("threads", 0, 0, 1024));
  options.index = problem.tracking_index;
  if (const std::string index = flags.String("index", ""); !index.empty()) {
    if (index != "time" && index != "phase") throw UsageError("--index must be time or phase (got " + index + ")");
    options.index = ParseTrackingIndex(index, "--index");
  }
  Tape tape;
  if (is_result) {
    tape = loaded->tape;
    // A tracking controller with other weights than the design's needs its own cost-to-go.
    if (!problem.tracking.Q.isApprox(problem.lqr.Q) || !problem.tracking.R.isApprox(problem.lqr.R)) {
      SolvePeriodicLqr(*problem.model, problem.terrain_nominal, problem.tracking.Q, problem.tracking.R, &tape);
    }
    err << "rlc simulate: optimised tape of " << tape.size() << " knots; " << options.walkers
        << " walkers x " << options.steps << " steps\n";
  } else {
    PassiveReference ref = MakePassiveReference(problem);
    err << "rlc simulate: passive cycle on " << problem.TerrainFromSi(problem.terrain_nominal) << " "
        << problem.terrain_unit << ", period " << ref.gait.period << " s, periodic LQR in "
        << ref.lqr.sweeps << " sweeps; " << options.walkers << " walkers x " << options.steps
        << " steps\n";
    tape = std::move(ref.tape);
  }
  const SimulationReport report =
      SimulateWalkers(*problem.model, tape, problem.tracking.R, problem.terrain, options);
  nlohmann::json result = SimulationReportJson(report, problem, options);
  result["reference"] = is_result ? "result" : "passive";
  out << result.dump(2) << "\n";
  return 0;
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "help") {
      (args.empty() ? err : out) << kUsage;
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "passive") return Passive(args, out);
    if (args[0] == "solve") return Solve(args, out, err);
    if (args[0] == "simulate") return Simulate(args, out, err);
    throw UsageError("unknown command " + args[0]);
  } catch (const InputError& e) {
    err << "rlc: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    err << "rlc: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    err << "rlc: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace rlc
