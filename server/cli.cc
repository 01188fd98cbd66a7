#include "server/cli.h"

#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  rlc passive PROBLEM.json\n"
    "  rlc simulate FILE --walkers W --steps N --seed S [--index time|phase] [--threads T]\n";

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
      if (a.rfind("--", 0) != 0) throw UsageError("unexpected argument " + a);
      const std::string name = a.substr(2);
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

int Simulate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("--", 0) == 0) throw UsageError("simulate needs a FILE");
  const Flags flags(args, 2, {"walkers", "steps", "seed", "index", "threads"});
  const Problem problem = ParseProblem(ReadJsonFile(args[1]));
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
  const PassiveReference ref = MakePassiveReference(problem);
  err << "rlc simulate: passive cycle on " << problem.TerrainFromSi(problem.terrain_nominal) << " "
      << problem.terrain_unit << ", period " << ref.gait.period << " s, periodic LQR in "
      << ref.lqr.sweeps << " sweeps; " << options.walkers << " walkers x " << options.steps
      << " steps\n";
  const SimulationReport report =
      SimulateWalkers(*problem.model, ref.tape, problem.tracking.R, problem.terrain, options);
  nlohmann::json result = SimulationReportJson(report, problem, options);
  result["reference"] = "passive";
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
