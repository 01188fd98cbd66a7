// Foundation benchmarks: simulated walking steps per second (the passive 5-degree reference
// tracked by LQR, on slopes uniform in [2, 8] degrees and on the constant 5-degree slope; solved
// results: the survival cycle by phase and the paper's cycle by time), the one-off cost of building
// that reference, and the compass gait's model evaluations.
//
//   build/release/bench/rlc_bench --benchmark_min_time=0.5

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "models/compass_gait.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

nlohmann::json SourceJson(const std::string& relative) {
  const std::string path = std::string(RLC_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseJsonText(buffer.str());
}

nlohmann::json RoughJson() { return SourceJson("examples/compass_gait_rough.json"); }

struct Scenario {
  Problem problem;
  PassiveReference reference;  // for a solved result, only its tape
  TrackingIndex index = TrackingIndex::kTime;
};

Scenario MakeScenario(bool constant_slope) {
  nlohmann::json doc = RoughJson();
  if (constant_slope) doc["terrain"]["distribution"] = {{"type", "discrete"}, {"values", {5.0}}};
  Scenario s{ParseProblem(doc), {}};
  s.reference = MakePassiveReference(s.problem);
  return s;
}

const Scenario& Rough() {
  static const Scenario s = MakeScenario(false);
  return s;
}

const Scenario& Constant() {
  static const Scenario s = MakeScenario(true);
  return s;
}

// A result solved by the build of 8c83171 (tests/data/reference_outcomes), tracked by its own index.
Scenario SolvedScenario(const std::string& name) {
  LoadedResult loaded = LoadResult(SourceJson("tests/data/reference_outcomes/" + name));
  Scenario s{std::move(loaded.problem), {}};
  s.reference.tape = std::move(loaded.tape);
  s.index = s.problem.tracking_index;
  return s;
}

// The survival cycle (Q = diag(1e4, 1e4, 1e3, 1e3), tracked by phase): walks every step.
const Scenario& Survival() {
  static const Scenario s = SolvedScenario("compass_gait_survival.result.json");
  return s;
}

// The paper's cycle (Q = diag(10, 10, 1, 1), tracked by time): falls after about 7 steps.
const Scenario& Paper() {
  static const Scenario s = SolvedScenario("compass_gait_robust.result.json");
  return s;
}

// One walker per thread slot, single-threaded, so that the figure is per core. Items are the
// steps actually walked (a walker that falls contributes the steps it took before the fall).
void RunWalkers(benchmark::State& state, const Scenario& s, int walkers, int steps) {
  SimulationOptions options;
  options.walkers = walkers;
  options.steps = steps;
  options.threads = 1;
  options.index = s.index;
  std::uint64_t seed = 1;
  std::int64_t walked = 0, falls = 0;
  for (auto _ : state) {
    options.seed = seed++;
    const SimulationReport report = SimulateWalkers(*s.problem.model, s.reference.tape,
                                                    s.problem.tracking.R, s.problem.terrain, options);
    for (const WalkerOutcome& w : report.walkers) {
      walked += w.steps;
      falls += w.survived ? 0 : 1;
    }
    benchmark::DoNotOptimize(report.mean_steps);
  }
  state.SetItemsProcessed(walked);
  state.counters["mean_steps"] =
      benchmark::Counter(static_cast<double>(walked) / (static_cast<double>(state.iterations()) * walkers));
  state.counters["falls_per_s"] = benchmark::Counter(static_cast<double>(falls), benchmark::Counter::kIsRate);
}

// Slopes uniform in [2, 8] deg: walkers fall after about 3 steps, so this includes the cost of
// starting walkers and of the falls.
void BM_SimulateRoughTerrain(benchmark::State& state) { RunWalkers(state, Rough(), 20, 100); }
BENCHMARK(BM_SimulateRoughTerrain)->Unit(benchmark::kMillisecond);

// The constant 5-deg slope: every walker walks all its steps.
void BM_SimulateConstantSlope(benchmark::State& state) { RunWalkers(state, Constant(), 1, 200); }
BENCHMARK(BM_SimulateConstantSlope)->Unit(benchmark::kMillisecond);

// Solved results on slopes uniform in [2, 8] deg, as `rlc simulate RESULT` walks them.
void BM_SimulateSurvivalCycle(benchmark::State& state) { RunWalkers(state, Survival(), 2, 100); }
BENCHMARK(BM_SimulateSurvivalCycle)->Unit(benchmark::kMillisecond);

void BM_SimulatePaperCycle(benchmark::State& state) { RunWalkers(state, Paper(), 20, 100); }
BENCHMARK(BM_SimulatePaperCycle)->Unit(benchmark::kMillisecond);

// A robot described by the user: examples/five_link_biped_stairs.json as solved by 7f4df57 (the
// file records af1dea3, the commit that build was configured at, without the local change that
// became 7f4df57): 10 states, tracked by the hip's phase, on steps up or down of up to 2 cm.
void BM_SimulateFiveLinkBiped(benchmark::State& state) {
  static const Scenario s = SolvedScenario("five_link_biped_stairs.result.json");
  RunWalkers(state, s, 1, 20);
}
BENCHMARK(BM_SimulateFiveLinkBiped)->Unit(benchmark::kMillisecond);

// Newton on the return map, the tape with margins and the periodic LQR sweeps.
void BM_MakePassiveReference(benchmark::State& state) {
  const Problem problem = ParseProblem(RoughJson());
  for (auto _ : state) {
    const PassiveReference ref = MakePassiveReference(problem);
    benchmark::DoNotOptimize(ref.gait.period);
  }
}
BENCHMARK(BM_MakePassiveReference)->Unit(benchmark::kMillisecond);

// ----- model evaluations -----

const CompassGait& Model() {
  static const CompassGait model({}, Eigen::VectorXd::Constant(1, -30.0),
                                 Eigen::VectorXd::Constant(1, 30.0));
  return model;
}

Eigen::VectorXd BenchState() {
  Eigen::VectorXd x(4);
  x << 0.15, -0.2, 1.1, -0.4;
  return x;
}

void BM_CompassGaitFlow(benchmark::State& state) {
  const Eigen::VectorXd x = BenchState();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 1.5);
  for (auto _ : state) {
    Eigen::VectorXd f = Model().Flow(x, u);
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CompassGaitFlow);

void BM_CompassGaitFlowDerivatives(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  const Eigen::VectorXd x = BenchState();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 1.5);
  for (auto _ : state) {
    Derivatives d = Model().FlowDerivatives(x, u, order);
    benchmark::DoNotOptimize(d.jacobian.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CompassGaitFlowDerivatives)->ArgName("order")->Arg(1)->Arg(2)->Arg(3);

// The exact Hessian's inner loop (CollocationPoint::AddHessian): the curvature of <m, f> + <K, df/dz>
// with every column of K in use, as at a point whose cost-to-go is collocated.
void BM_CompassGaitFlowCurvature(benchmark::State& state) {
  const Eigen::VectorXd x = BenchState();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 1.5);
  Eigen::VectorXd m(4);
  m << 0.3, -0.7, 1.1, 0.2;
  Eigen::MatrixXd K(4, 5);
  for (int i = 0; i < 4; ++i) {
    for (int c = 0; c < 5; ++c) K(i, c) = 0.1 * (i + 1) - 0.05 * c;
  }
  for (auto _ : state) {
    Eigen::MatrixXd h = Model().FlowCurvature(x, u, m, K);
    benchmark::DoNotOptimize(h.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CompassGaitFlowCurvature);

void BM_CompassGaitReset(benchmark::State& state) {
  const Eigen::VectorXd x = BenchState();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  for (auto _ : state) {
    Eigen::VectorXd r = Model().Reset(x, u);
    benchmark::DoNotOptimize(r.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CompassGaitReset);

void BM_CompassGaitResetDerivatives(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  const Eigen::VectorXd x = BenchState();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  for (auto _ : state) {
    Derivatives d = Model().ResetDerivatives(x, u, order);
    benchmark::DoNotOptimize(d.jacobian.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CompassGaitResetDerivatives)->ArgName("order")->Arg(1)->Arg(2)->Arg(3);

}  // namespace
}  // namespace rlc
