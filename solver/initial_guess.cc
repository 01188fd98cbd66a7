#include "solver/initial_guess.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/input_error.h"
#include "solver/nominal_gait.h"
#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"
#include "solver/result.h"

namespace rlc {
namespace {

std::vector<int> Ranks(const std::vector<double>& keys) {
  std::vector<int> order(keys.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  std::vector<int> rank(keys.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  return rank;
}

// The indices of a layout's samples in increasing order of value: a new sample set takes the
// old one's knots (or ends) by rank.
std::vector<int> SamplesByValue(const CycleLayout& layout) {
  std::vector<int> order(layout.samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return layout.samples[a].value < layout.samples[b].value; });
  return order;
}

}  // namespace

void RequireKnotsForSamples(const Problem& problem, int K) {
  const int N = problem.transcription.knots;
  if (N - 2 * (K - 1) < 2) {
    throw InputError("/transcription/knots", "must be at least " + std::to_string(2 * K) +
                                                 " for " + std::to_string(K) + " samples");
  }
}

// Where each sample's step begins and ends on a cycle's tape: the time of its projected
// post-impact state and of its impact, with the states there.
struct SampleEnds {
  std::vector<double> t_pre, t_proj;
  std::vector<Eigen::VectorXd> x_pre, x_post;
};

// The knots laid out on a cycle's dense tape (with S, covering every sample's step) between the
// samples' ends: each sample's projection and impact on a knot of its own, ordered by time, and
// the body between uniform on each side of the guard's activation, with a knot on it. The
// layout's samples are set; their knots are set here.
CycleIterate LayOutKnots(const Problem& problem, const Tape& dense, const SampleEnds& ends, CycleLayout* layout) {
  const HybridModel& model = *problem.model;
  const int N = problem.transcription.knots;
  layout->knots = N;
  const int K = static_cast<int>(layout->samples.size());
  const std::vector<int> pre_rank = Ranks(ends.t_pre), proj_rank = Ranks(ends.t_proj);
  double last_proj = -1e300, first_pre = 1e300;
  for (int n = 0; n < K; ++n) {
    layout->samples[n].projected_knot = proj_rank[n];
    layout->samples[n].pre_impact_knot = N - K + 1 + pre_rank[n];
    last_proj = std::max(last_proj, ends.t_proj[n]);
    first_pre = std::min(first_pre, ends.t_pre[n]);
  }
  if (!(last_proj < first_pre)) {
    throw std::runtime_error("the terrain range is too wide: some sample projects after another "
                             "sample's impact");
  }
  std::vector<double> times(N + 1);
  for (int n = 0; n < K; ++n) {
    times[layout->samples[n].projected_knot] = ends.t_proj[n];
    times[layout->samples[n].pre_impact_knot] = ends.t_pre[n];
  }
  const int body = N - 2 * (K - 1);
  const auto activation = [&](double t) { return model.GuardActivation(dense.State(t)); };
  if (activation(last_proj) <= 0.0 && activation(first_pre) > 0.0) {
    double lo = last_proj, hi = first_pre;
    for (int i = 0; i < 100 && hi - lo > 1e-14; ++i) {
      const double mid = 0.5 * (lo + hi);
      (activation(mid) > 0.0 ? hi : lo) = mid;
    }
    const int before_crossing =
        std::clamp(static_cast<int>(std::lround(body * (hi - last_proj) / (first_pre - last_proj))), 1, body - 1);
    for (int k = 1; k <= before_crossing; ++k) {
      times[K - 1 + k] = last_proj + (hi - last_proj) * k / before_crossing;
    }
    for (int k = 1; k < body - before_crossing; ++k) {
      times[K - 1 + before_crossing + k] = hi + (first_pre - hi) * k / (body - before_crossing);
    }
    layout->activation_knot = K - 1 + before_crossing;
    layout->clearance_start = layout->activation_knot;
  } else {
    for (int k = 1; k < body; ++k) times[K - 1 + k] = last_proj + (first_pre - last_proj) * k / body;
    layout->activation_knot = -1;
    layout->clearance_start = K - 1;
  }

  CycleIterate guess;
  for (int k = 0; k <= N; ++k) {
    guess.x.push_back(dense.State(times[k]));
    guess.u.push_back(dense.Input(times[k]));
    guess.S.push_back(dense.CostToGo(times[k]));
    if (k < N) guess.dt.push_back(times[k + 1] - times[k]);
  }
  for (int n = 0; n < K; ++n) {
    guess.x[layout->samples[n].pre_impact_knot] = ends.x_pre[n];
    guess.post_impact.push_back(ends.x_post[n]);
  }
  SetMidpoints(model, problem.lqr, *layout, &guess);
  return guess;
}

// Where sample n's step begins and ends on a cycle's dense tape (with S, covering the sample's
// step) whose nominal post-impact state is `post_impact`: its impact located on the tape, its reset
// projected back onto it.
void LocateSampleEnds(const HybridModel& model, const Tape& dense, const Eigen::VectorXd& post_impact,
                      const CycleSample& s, int n, SampleEnds* ends) {
  if (s.nominal) {
    ends->t_pre[n] = dense.t[dense.pre_impact_knot];
    ends->x_pre[n] = dense.x[dense.pre_impact_knot];
  } else {
    ends->t_pre[n] = FirstGuardCrossing(model, dense, dense.post_impact_knot + 1, s.value);
    ends->x_pre[n] = dense.State(ends->t_pre[n]);
  }
  ends->x_post[n] = s.nominal ? post_impact : model.Reset(ends->x_pre[n], dense.Input(ends->t_pre[n]));
  const double phase = model.Phase(ends->x_post[n]);
  if (phase <= dense.phases().front()) {
    throw std::runtime_error("the post-impact state of terrain " + std::to_string(s.value) +
                             " lies before the cycle's tape; narrow the terrain range");
  }
  ends->t_proj[n] = s.nominal ? dense.t[dense.post_impact_knot] : dense.TimeOfPhase(model, phase);
}

// Sample n's ends as a solved cycle had them: the tape at its pre-impact and projected knots.
void KeepSampleEnds(const Tape& tape, const CycleSample& was, const Eigen::VectorXd& post_impact, int n,
                    SampleEnds* ends) {
  ends->t_pre[n] = tape.t[was.pre_impact_knot];
  ends->x_pre[n] = tape.x[was.pre_impact_knot];
  ends->t_proj[n] = tape.t[was.projected_knot];
  ends->x_post[n] = post_impact;
}

SampleEnds SizedEnds(int K) {
  SampleEnds ends;
  ends.t_pre.resize(K);
  ends.t_proj.resize(K);
  ends.x_pre.resize(K);
  ends.x_post.resize(K);
  return ends;
}

// The program's starting point from a cycle's dense tape (with S, extended on both sides to cover
// every sample) whose nominal post-impact state is `post_impact`: each sample's ends located on the
// tape, and the knots laid out between.
CycleIterate GuessFromCycleTape(const Problem& problem, const Tape& dense, const Eigen::VectorXd& post_impact,
                                CycleLayout* layout) {
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  RequireKnotsForSamples(problem, K);
  SampleEnds ends = SizedEnds(K);
  for (int n = 0; n < K; ++n) {
    if (layout->samples[n].nominal) layout->nominal_sample = n;
    LocateSampleEnds(*problem.model, dense, post_impact, layout->samples[n], n, &ends);
  }
  return LayOutKnots(problem, dense, ends, layout);
}

// A warm start on another sample set (a terrain step of a sweep): a sample the previous result had
// keeps its ends there (the lowest sample's foot grazes the ground at the legs' crossing, where
// locating its impact again on the tape is ill-posed); a new one is located on the result's tape.
CycleIterate GuessForNewSamples(const Problem& problem, const LoadedResult& previous, CycleLayout* layout) {
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  RequireKnotsForSamples(problem, K);
  const Tape& tape = previous.tape;
  const Eigen::VectorXd& post_impact = previous.post_impact[previous.layout.nominal_sample];
  SampleEnds ends = SizedEnds(K);
  for (int n = 0; n < K; ++n) {
    const CycleSample& s = layout->samples[n];
    if (s.nominal) layout->nominal_sample = n;
    const auto same = std::find_if(previous.layout.samples.begin(), previous.layout.samples.end(), [&](const CycleSample& old) {
      return std::fabs(old.value - s.value) <= 1e-9 * std::max(1.0, std::fabs(s.value));
    });
    if (same == previous.layout.samples.end()) {
      // The nominal's impact closes the cycle: a new nominal needs another cycle, not this one.
      if (s.nominal) throw std::runtime_error("the nominal terrain is not one of the result's samples");
      LocateSampleEnds(*problem.model, tape, post_impact, s, n, &ends);
      continue;
    }
    KeepSampleEnds(tape, *same, previous.post_impact[same - previous.layout.samples.begin()], n, &ends);
  }
  return LayOutKnots(problem, tape, ends, layout);
}

CycleIterate PassiveInitialGuess(const Problem& problem, CycleLayout* layout) {
  const HybridModel& model = *problem.model;
  RequireKnotsForSamples(problem, static_cast<int>(MakeSamples(problem).size()));
  const double h0 = problem.terrain_nominal;
  const PassiveGait gait = FindPassiveGait(model, h0, PassiveGaitGuess(model, h0));
  // The passive cycle with generous margins; S from the periodic LQR along it.
  const double T = gait.period;
  Tape dense = PassiveTape(model, gait, 0.5 * T, 1.0 * T);
  SolvePeriodicLqr(model, h0, problem.lqr, &dense);
  return GuessFromCycleTape(problem, dense, gait.post_impact_state, layout);
}

CycleIterate NominalGaitInitialGuess(const Problem& problem, const ProgressCallback& progress, CycleLayout* layout) {
  const HybridModel& model = *problem.model;
  RequireKnotsForSamples(problem, static_cast<int>(MakeSamples(problem).size()));
  const NominalGait gait = FindNominalGait(problem, progress);
  // The gait's own tape, extended on both sides with its end inputs held; S from the periodic LQR.
  Tape dense = ExtendedTape(model, gait.tape, 0.5 * gait.period, 1.0 * gait.period);
  SolvePeriodicLqr(model, problem.terrain_nominal, problem.lqr, &dense);
  return GuessFromCycleTape(problem, dense, gait.post_impact_state, layout);
}

CycleIterate RefinedInitialGuess(const Problem& problem, const CycleLayout& solved_layout, const Tape& solved_tape,
                                 const std::vector<Eigen::VectorXd>& solved_post_impact, CycleLayout* layout) {
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  if (static_cast<int>(solved_layout.samples.size()) != K) {
    throw std::invalid_argument("mesh refinement needs the same samples on both meshes");
  }
  RequireKnotsForSamples(problem, K);
  const std::vector<int> old = SamplesByValue(solved_layout);
  SampleEnds ends = SizedEnds(K);
  for (int n = 0; n < K; ++n) {
    if (layout->samples[n].nominal) layout->nominal_sample = n;
    KeepSampleEnds(solved_tape, solved_layout.samples[old[n]], solved_post_impact[old[n]], n, &ends);
  }
  return LayOutKnots(problem, solved_tape, ends, layout);
}

CycleIterate ResultInitialGuess(const Problem& problem, const nlohmann::json& result, CycleLayout* layout,
                                Multipliers* multipliers) {
  const std::string where = "/initial_guess/result";
  LoadedResult loaded;
  try {
    loaded = LoadResult(result);
  } catch (const InputError& e) {
    throw InputError(where + e.pointer(), e.detail() + " (the warm start)");
  }
  const HybridModel& model = *problem.model;
  if (loaded.problem.model->name() != model.name() ||
      loaded.problem.model->num_states() != model.num_states() ||
      loaded.problem.model->num_inputs() != model.num_inputs()) {
    throw InputError(where + "/problem/model", "must be the same model as the problem's (" + model.name() + ")");
  }
  const int N = problem.transcription.knots;
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  if (static_cast<int>(loaded.layout.samples.size()) != K) {
    // Another sample set (a terrain step of a sweep): the new samples' impacts located on the old
    // cycle's tape, as on the passive guess's; no multipliers carry over.
    *multipliers = Multipliers{};
    try {
      return GuessForNewSamples(problem, loaded, layout);
    } catch (const InputError&) {
      throw;  // names its own field
    } catch (const std::runtime_error& e) {
      throw InputError(where + "/samples", "holds " + std::to_string(loaded.layout.samples.size()) + " samples, this problem " +
                                               std::to_string(K) + ", and its cycle cannot start them: " + e.what());
    }
  }
  const std::vector<int> old = SamplesByValue(loaded.layout);
  if (loaded.tape.size() != N + 1) {
    // Its multipliers belong to a program of another size and are dropped.
    *multipliers = Multipliers{};
    return RefinedInitialGuess(problem, loaded.layout, loaded.tape, loaded.post_impact, layout);
  }
  layout->knots = N;
  CycleIterate guess;
  for (int n = 0; n < K; ++n) {
    CycleSample& s = layout->samples[n];
    if (s.nominal) layout->nominal_sample = n;
    s.pre_impact_knot = loaded.layout.samples[old[n]].pre_impact_knot;
    s.projected_knot = loaded.layout.samples[old[n]].projected_knot;
    guess.post_impact.push_back(loaded.post_impact[old[n]]);
  }
  layout->activation_knot = loaded.layout.activation_knot;
  layout->clearance_start = loaded.layout.clearance_start;
  for (int k = 0; k <= N; ++k) {
    guess.x.push_back(loaded.tape.x[k]);
    guess.u.push_back(loaded.tape.u[k]);
    guess.S.push_back(loaded.tape.S[k]);
    if (k < N) guess.dt.push_back(loaded.tape.t[k + 1] - loaded.tape.t[k]);
  }
  SetMidpoints(model, problem.lqr, *layout, &guess);
  // The multipliers only from a solve whose last step is known to have needed no Hessian
  // perturbation (as the compass gait's and the SLIP's examples' do). From one that did (the
  // five-link biped's), a neighbour's Newton steps with them followed the negative curvature
  // towards an indefinite S: Q x 1.1 drifted past 680 iterations, where the start without them
  // (Ipopt's near-solution settings) takes 23 (BENCHMARKS.md, "Warm starts from a solve whose
  // last step was perturbed"). Unknown (a result from before the field, a solve that took no
  // step) counts as perturbed.
  const bool unperturbed = loaded.final_hessian_perturbation && *loaded.final_hessian_perturbation == 0.0;
  *multipliers = unperturbed ? loaded.multipliers : Multipliers{};
  return guess;
}

}  // namespace rlc
