#include "solver/robust_cycle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/collocation.h"
#include "solver/lifted_model.h"
#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"

namespace rlc {
namespace {

std::vector<int> Range(int offset, int size) {
  std::vector<int> out(size);
  std::iota(out.begin(), out.end(), offset);
  return out;
}

std::vector<int> Cat(std::initializer_list<std::vector<int>> parts) {
  std::vector<int> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<int> Ranks(const std::vector<double>& keys) {
  std::vector<int> order(keys.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  std::vector<int> rank(keys.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  return rank;
}

}  // namespace

int CycleLayout::first_pre_impact_knot() const {
  int first = knots;
  for (const CycleSample& s : samples) first = std::min(first, s.pre_impact_knot);
  return first;
}

std::vector<CycleSample> MakeSamples(const Problem& problem) {
  std::vector<CycleSample> samples;
  bool has_nominal = false;
  const double h0 = problem.terrain_nominal;
  for (const TerrainSample& s : problem.terrain.Samples(problem.samples.count, problem.samples.rule)) {
    CycleSample c;
    c.value = s.value;
    c.probability = s.probability;
    c.nominal = !has_nominal && std::fabs(s.value - h0) <= 1e-9 * std::max(1.0, std::fabs(h0));
    if (c.nominal) c.value = h0;
    has_nominal = has_nominal || c.nominal;
    samples.push_back(c);
  }
  if (!has_nominal) samples.push_back(CycleSample{h0, 0.0, true, 0, 0});
  std::sort(samples.begin(), samples.end(), [](const auto& a, const auto& b) { return a.value < b.value; });
  return samples;
}

CycleIterate PassiveInitialGuess(const Problem& problem, CycleLayout* layout) {
  const HybridModel& model = *problem.model;
  const int N = problem.transcription.knots;
  const Eigen::VectorXd u0 = model.GaitInput(problem.terrain_nominal);
  layout->knots = N;
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  if (N - 2 * (K - 1) < 2) {
    throw InputError("/transcription/knots", "must be at least " + std::to_string(2 * K) +
                                                 " for " + std::to_string(K) + " samples");
  }
  const double h0 = problem.terrain_nominal;
  const PassiveGait gait = FindPassiveGait(model, h0, PassiveGaitGuess(model, h0));
  const double T = gait.period;
  // The passive cycle with generous margins; S from the periodic LQR along it.
  const double before = 0.5 * T, after = 1.0 * T;
  Tape dense = PassiveTape(model, gait, before, after);
  SolvePeriodicLqr(model, h0, problem.lqr, &dense);

  std::vector<double> t_pre(K), t_proj(K);
  std::vector<Eigen::VectorXd> x_pre(K), x_post(K);
  for (int n = 0; n < K; ++n) {
    CycleSample& s = layout->samples[n];
    if (s.nominal) {
      layout->nominal_sample = n;
      t_pre[n] = dense.t[dense.pre_impact_knot];
      x_pre[n] = dense.x[dense.pre_impact_knot];
    } else {
      t_pre[n] = FirstGuardCrossing(model, dense, dense.post_impact_knot + 1, s.value);
      x_pre[n] = dense.State(t_pre[n]);
    }
    x_post[n] = s.nominal ? gait.post_impact_state : model.Reset(x_pre[n], u0);
    const double phase = model.Phase(x_post[n]);
    if (phase <= dense.phases().front()) {
      throw std::runtime_error("the post-impact state of terrain " + std::to_string(s.value) +
                               " lies before the extended passive tape; narrow the terrain range");
    }
    t_proj[n] = s.nominal ? dense.t[dense.post_impact_knot] : dense.TimeOfPhase(model, phase);
  }
  const std::vector<int> pre_rank = Ranks(t_pre), proj_rank = Ranks(t_proj);
  double last_proj = -1e300, first_pre = 1e300;
  for (int n = 0; n < K; ++n) {
    layout->samples[n].projected_knot = proj_rank[n];
    layout->samples[n].pre_impact_knot = N - K + 1 + pre_rank[n];
    last_proj = std::max(last_proj, t_proj[n]);
    first_pre = std::min(first_pre, t_pre[n]);
  }
  if (!(last_proj < first_pre)) {
    throw std::runtime_error("the terrain range is too wide: some sample projects after another "
                             "sample's impact");
  }
  // Knot times: the projections, the body (uniform on each side of the guard's activation, with a
  // knot on it), the impacts.
  std::vector<double> times(N + 1);
  for (int n = 0; n < K; ++n) {
    times[layout->samples[n].projected_knot] = t_proj[n];
    times[layout->samples[n].pre_impact_knot] = t_pre[n];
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
    guess.u.push_back(u0);
    guess.S.push_back(dense.CostToGo(times[k]));
    if (k < N) guess.dt.push_back(times[k + 1] - times[k]);
  }
  for (int n = 0; n < K; ++n) {
    guess.x[layout->samples[n].pre_impact_knot] = x_pre[n];
    guess.post_impact.push_back(x_post[n]);
  }
  return guess;
}

CycleIterate ResultInitialGuess(const Problem& problem, const nlohmann::json& result,
                                CycleLayout* layout, Multipliers* multipliers) {
  const std::string where = "/initial_guess/result";
  const HybridModel& model = *problem.model;
  const int nx = model.num_states(), nu = model.num_inputs();
  const int N = problem.transcription.knots;
  layout->knots = N;
  layout->samples = MakeSamples(problem);
  const int K = static_cast<int>(layout->samples.size());
  try {
    const nlohmann::json& tape = result.at("tape");
    const auto& t = tape.at("t");
    if (static_cast<int>(t.size()) != N + 1) {
      throw InputError(where + "/tape/t", "must have knots + 1 = " + std::to_string(N + 1) +
                                              " entries for a warm start (got " + std::to_string(t.size()) + ")");
    }
    const auto& samples = result.at("samples");
    if (static_cast<int>(samples.size()) != K) {
      throw InputError(where + "/samples", "must hold " + std::to_string(K) +
                                               " samples for a warm start (got " + std::to_string(samples.size()) + ")");
    }
    CycleIterate guess;
    for (int k = 0; k <= N; ++k) {
      const std::vector<double> x = tape.at("x").at(k).get<std::vector<double>>();
      const std::vector<double> u = tape.at("u").at(k).get<std::vector<double>>();
      const auto S = tape.at("S").at(k).get<std::vector<std::vector<double>>>();
      if (static_cast<int>(x.size()) != nx || static_cast<int>(u.size()) != nu ||
          static_cast<int>(S.size()) != nx) {
        throw InputError(where + "/tape", "has a knot of the wrong dimension at " + std::to_string(k));
      }
      guess.x.push_back(Eigen::Map<const Eigen::VectorXd>(x.data(), nx));
      guess.u.push_back(Eigen::Map<const Eigen::VectorXd>(u.data(), nu));
      Eigen::MatrixXd Sm(nx, nx);
      for (int i = 0; i < nx; ++i) {
        if (static_cast<int>(S[i].size()) != nx) throw InputError(where + "/tape/S", "is not square");
        for (int j = 0; j < nx; ++j) Sm(i, j) = S[i][j];
      }
      guess.S.push_back(Sm);
      if (k < N) guess.dt.push_back(t.at(k + 1).get<double>() - t.at(k).get<double>());
    }
    // Samples by rank of value: the new sample set keeps the old one's knots.
    std::vector<const nlohmann::json*> old(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) old[i] = &samples[i];
    std::sort(old.begin(), old.end(), [](const auto* a, const auto* b) {
      return a->at("value").template get<double>() < b->at("value").template get<double>();
    });
    for (int n = 0; n < K; ++n) {
      CycleSample& s = layout->samples[n];
      if (s.nominal) layout->nominal_sample = n;
      // Range-checked as 64-bit integers first: get<int>() of 1e300 would be undefined.
      const long long pre = RequireInteger(old[n]->at("pre_impact_knot"), where + "/samples/pre_impact_knot");
      const long long projected = RequireInteger(old[n]->at("projected_knot"), where + "/samples/projected_knot");
      if (pre < 1 || pre > N || projected < 0 || projected >= N) {
        throw InputError(where + "/samples", "has knot indices outside the tape");
      }
      s.pre_impact_knot = static_cast<int>(pre);
      s.projected_knot = static_cast<int>(projected);
      const std::vector<double> xp = old[n]->at("post_impact_state").get<std::vector<double>>();
      if (static_cast<int>(xp.size()) != nx) throw InputError(where + "/samples", "has a post-impact state of the wrong size");
      guess.post_impact.push_back(Eigen::Map<const Eigen::VectorXd>(xp.data(), nx));
    }
    if (result.contains("solver") && result["solver"].contains("multipliers")) {
      const nlohmann::json& m = result["solver"]["multipliers"];
      const auto read = [&](const char* key) {
        const std::vector<double> v = m.at(key).get<std::vector<double>>();
        return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
      };
      multipliers->constraints = read("constraints");
      multipliers->lower_bounds = read("lower_bounds");
      multipliers->upper_bounds = read("upper_bounds");
    }
    const nlohmann::json& nominal = result.at("nominal");
    const long long activation =
        nominal.contains("activation_knot") ? RequireInteger(nominal["activation_knot"], where + "/nominal/activation_knot") : -1;
    const long long clearance =
        nominal.contains("clearance_start_knot") ? RequireInteger(nominal["clearance_start_knot"], where + "/nominal/clearance_start_knot") : 0;
    if (activation < -1 || activation >= N || clearance < 0 || clearance > N) {
      throw InputError(where + "/nominal", "has knot indices outside the tape");
    }
    layout->activation_knot = static_cast<int>(activation);
    layout->clearance_start = static_cast<int>(clearance);
    return guess;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where, std::string("is not a usable result for a warm start: ") + e.what());
  }
}

RobustCycleProgram::RobustCycleProgram(const Problem& problem, const CycleLayout& layout,
                                       const CycleIterate& initial)
    : problem_(problem), layout_(layout) {
  const HybridModel& model = *problem.model;
  const TranscriptionOptions& opt = problem.transcription;
  const int nx = model.num_states(), nu = model.num_inputs(), ns = SymmetricSize(nx);
  const int N = layout.knots;
  const int K = static_cast<int>(layout.samples.size());

  const auto constant = [](int size, double v) { return Eigen::VectorXd::Constant(size, v); };
  Eigen::VectorXd u_lo(nu * (N + 1)), u_hi(nu * (N + 1));
  for (int k = 0; k <= N; ++k) {
    // Headroom shrinks the limits about their midpoint.
    const Eigen::VectorXd mid = 0.5 * (model.input_lower() + model.input_upper());
    const double keep = 1.0 - opt.input_headroom;
    u_lo.segment(k * nu, nu) = mid + keep * (model.input_lower() - mid);
    u_hi.segment(k * nu, nu) = mid + keep * (model.input_upper() - mid);
  }
  const int n_x = nx * (N + 1), n_u = nu * (N + 1), n_s = ns * (N + 1), n_p = nx * K;
  Eigen::VectorXd x_lo = constant(n_x, -kInfinity), x_hi = constant(n_x, kInfinity);
  for (const int j : opt.pinned_states) {
    const int index = nx * layout.post_impact_knot() + j;
    x_lo[index] = x_hi[index] = initial.x[layout.post_impact_knot()][j];
  }
  x_ = nlp_.AddVariables("x", n_x, x_lo, x_hi, constant(n_x, 0));
  u_ = nlp_.AddVariables("u", n_u, u_lo, u_hi, constant(n_u, 0));
  // Interval -> duration variable: the body's intervals share one with uniform_body.
  const int body_start = K - 1, body_end = layout.first_pre_impact_knot();
  int n_dt = 0;
  // (two shared durations when the activation knot splits the body, so that it can sit exactly
  // where the legs cross).
  const int split = layout.activation_knot > body_start && layout.activation_knot < body_end ? layout.activation_knot : -1;
  for (int i = 0; i < N; ++i) {
    const bool shared = opt.durations == "uniform_body" && i > body_start && i < body_end && i != split;
    duration_of_interval_.push_back(shared ? duration_of_interval_[i - 1] : n_dt++);
  }
  dt_ = nlp_.AddVariables("dt", n_dt, constant(n_dt, opt.min_duration), constant(n_dt, opt.max_duration), constant(n_dt, opt.min_duration));
  // The periodic Riccati equation has indefinite periodic solutions besides the stabilising one,
  // and the objective rewards them (a negative cost-to-go); diagonal entries >= 0 (necessary for
  // S >= 0) keep the program on the stabilising branch the backward sweep finds.
  Eigen::VectorXd s_lo = constant(n_s, -kInfinity);
  for (int k = 0; k <= N; ++k) {
    int entry = 0;
    for (int i = 0; i < nx; ++i) {
      for (int j = i; j < nx; ++j, ++entry) {
        if (i == j) s_lo[ns * k + entry] = 0.0;
      }
    }
  }
  S_ = nlp_.AddVariables("S", n_s, s_lo, constant(n_s, kInfinity), constant(n_s, 0));
  post_ = nlp_.AddVariables("x_post", n_p, constant(n_p, -kInfinity), constant(n_p, kInfinity), constant(n_p, 0));
  const bool worst_case = problem.objective == Objective::kWorstCaseCostToGo;
  if (worst_case) {
    epigraph_ = nlp_.AddVariables("worst_case_cost", 1, constant(1, 0.0), constant(1, kInfinity), constant(1, 0));
  }

  const auto X = [&](int i) { return Range(x_.offset + nx * i, nx); };
  const auto U = [&](int i) { return Range(u_.offset + nu * i, nu); };
  const auto DT = [&](int i) { return std::vector<int>{DurationIndex(i)}; };
  const auto Sv = [&](int i) { return Range(S_.offset + ns * i, ns); };
  const auto P = [&](int n) { return Range(post_.offset + nx * n, nx); };
  const auto segment = [&](int i) { return Cat({X(i), U(i), X(i + 1), U(i + 1), DT(i)}); };

  const int p0 = layout.post_impact_knot(), c0 = layout.pre_impact_knot();
  // S, and so every row of the cost-to-go's constraints, grows with Q: their violations are
  // judged relative to its largest entry.
  const double s_scale = std::max(1.0, problem.lqr.Q.cwiseAbs().maxCoeff());
  const auto scaled = [s_scale](std::unique_ptr<NlpBlock> block) {
    block->SetScale(s_scale);
    return block;
  };
  for (int i = 0; i < N; ++i) {
    nlp_.AddConstraint(StateDefect(model, i, segment(i)));
    if (i < c0) {
      nlp_.AddConstraint(scaled(RiccatiDefect(model, problem.lqr.Q, problem.lqr.R, i,
                                              Cat({segment(i), Sv(i), Sv(i + 1)}))));
    } else {
      nlp_.AddConstraint(scaled(HoldCostToGo(nx, i, Cat({Sv(i), Sv(i + 1)}))));
    }
    nlp_.AddConstraint(PhaseAdvance(model, opt.min_phase_advance, i, Cat({X(i), X(i + 1)})));
    if (i + 1 < N && opt.max_duration_ratio < 1e3 && DurationIndex(i) != DurationIndex(i + 1)) {
      nlp_.AddConstraint(DurationRatio(opt.max_duration_ratio, i, Cat({DT(i), DT(i + 1)})));
    }
  }
  const auto sample_name = [&](int n) {
    return "sample " + std::to_string(n) + " (terrain " + std::to_string(problem.TerrainFromSi(layout.samples[n].value)) + " " + problem.terrain_unit + ")";
  };
  for (int n = 0; n < K; ++n) {
    const CycleSample& s = layout.samples[n];
    const int c = s.pre_impact_knot;
    nlp_.AddConstraint(ImpactGuard(model, s.value, sample_name(n), Cat({X(c), U(c)})));
    nlp_.AddConstraint(ImpactReset(model, sample_name(n), Cat({P(n), X(c), U(c)})));
    if (s.nominal) {
      nlp_.AddConstraint(Periodicity(nx, model.PeriodicStates(), Cat({P(n), X(s.projected_knot)})));
    } else {
      nlp_.AddConstraint(Projection(model, sample_name(n), Cat({P(n), X(s.projected_knot)})));
    }
  }
  nlp_.AddConstraint(scaled(JumpRiccati(model, problem.terrain_nominal, problem.lqr.discount,
                                        Cat({X(c0), U(c0), U(c0 - 1), DT(c0 - 1), X(p0), U(p0), Sv(c0), Sv(p0)}))));
  if (layout.activation_knot >= 0) {
    nlp_.AddConstraint(ActivationKnot(model, layout.activation_knot, X(layout.activation_knot)));
  }
  if (opt.clearance) {
    // Eq. (6): before its own impact knot no sample's guard is reached. The margin applies in
    // mid-swing, up to the interval before the first impact knot (where every guard must still
    // be able to fall to zero).
    const int first_pre = layout.first_pre_impact_knot();
    for (int n = 0; n < K; ++n) {
      const CycleSample& s = layout.samples[n];
      for (int j = layout.clearance_start; j < s.pre_impact_knot; ++j) {
        const double margin = j < first_pre - 1 ? opt.clearance_margin : 0.0;
        nlp_.AddConstraint(KnotClearance(model, s.value, margin,
                                         sample_name(n) + ", knot " + std::to_string(j), Cat({X(j), U(j)})));
        nlp_.AddConstraint(MidpointClearance(model, s.value, margin,
                                             sample_name(n) + ", segment " + std::to_string(j), segment(j)));
      }
    }
  }

  switch (problem.objective) {
    case Objective::kExpectedCostToGo:
      for (int n = 0; n < K; ++n) {
        const CycleSample& s = layout.samples[n];
        if (s.probability > 0.0) {
          nlp_.AddCost(SampleCost(nx, sample_name(n), Cat({P(n), X(s.projected_knot), Sv(s.projected_knot)})), s.probability);
        }
      }
      break;
    case Objective::kWorstCaseCostToGo:
      nlp_.AddCost(LinearCost("worst-case cost-to-go", epigraph_.offset), 1.0);
      for (int n = 0; n < K; ++n) {
        const CycleSample& s = layout.samples[n];
        if (s.probability > 0.0) {
          nlp_.AddConstraint(EpigraphBound(nx, sample_name(n), Cat({{epigraph_.offset}, P(n), X(s.projected_knot), Sv(s.projected_knot)})));
        }
      }
      break;
    case Objective::kEffort:
      for (int i = p0; i < c0; ++i) nlp_.AddCost(Effort(nu, i, Cat({U(i), U(i + 1), DT(i)})), 1.0);
      break;
  }
  // The starting point, clipped into the variable bounds (shared durations start at their mean).
  CycleIterate start = initial;
  if (opt.durations == "uniform_body") {
    for (int first = 0; first < N;) {
      int last = first;
      while (last + 1 < N && DurationIndex(last + 1) == DurationIndex(first)) ++last;
      double sum = 0.0;
      for (int i = first; i <= last; ++i) sum += start.dt[i];
      for (int i = first; i <= last; ++i) start.dt[i] = sum / (last - first + 1);
      first = last + 1;
    }
  }
  for (auto& u : start.u) u = model.ClipInput(u);
  for (double& d : start.dt) d = std::clamp(d, opt.min_duration, opt.max_duration);
  const Eigen::VectorXd z = Pack(start);
  nlp_.SetInitial(z);
}

Eigen::VectorXd RobustCycleProgram::Pack(const CycleIterate& it) const {
  const int nx = problem_.model->num_states(), nu = problem_.model->num_inputs();
  const int ns = SymmetricSize(nx);
  Eigen::VectorXd z = nlp_.initial();
  z.resize(nlp_.num_variables());
  for (int k = 0; k <= layout_.knots; ++k) {
    z.segment(x_.offset + nx * k, nx) = it.x[k];
    z.segment(u_.offset + nu * k, nu) = it.u[k];
    z.segment(S_.offset + ns * k, ns) = PackUpper(it.S[k]);
    if (k < layout_.knots) z[DurationIndex(k)] = it.dt[k];
  }
  for (std::size_t n = 0; n < it.post_impact.size(); ++n) {
    z.segment(post_.offset + nx * n, nx) = it.post_impact[n];
  }
  if (epigraph_.size) {
    const std::vector<double> costs = SampleCosts(it);
    z[epigraph_.offset] = costs.empty() ? 0.0 : *std::max_element(costs.begin(), costs.end());
  }
  return z;
}

CycleIterate RobustCycleProgram::Unpack(const Eigen::VectorXd& z) const {
  const int nx = problem_.model->num_states(), nu = problem_.model->num_inputs();
  const int ns = SymmetricSize(nx);
  CycleIterate it;
  for (int k = 0; k <= layout_.knots; ++k) {
    it.x.push_back(z.segment(x_.offset + nx * k, nx));
    it.u.push_back(z.segment(u_.offset + nu * k, nu));
    it.S.push_back(UnpackSymmetric<double>(z.segment(S_.offset + ns * k, ns), nx));
    if (k < layout_.knots) it.dt.push_back(z[DurationIndex(k)]);
  }
  for (std::size_t n = 0; n < layout_.samples.size(); ++n) {
    it.post_impact.push_back(z.segment(post_.offset + nx * n, nx));
  }
  return it;
}

std::vector<double> RobustCycleProgram::SampleCosts(const CycleIterate& it) const {
  std::vector<double> costs;
  for (std::size_t n = 0; n < layout_.samples.size(); ++n) {
    const int p = layout_.samples[n].projected_knot;
    costs.push_back(SampleCostValue(it.post_impact[n], it.x[p], it.S[p]));
  }
  return costs;
}

double RobustCycleProgram::Objective(const CycleIterate& it) const {
  const std::vector<double> costs = SampleCosts(it);
  switch (problem_.objective) {
    case Objective::kExpectedCostToGo: {
      double sum = 0.0;
      for (std::size_t n = 0; n < costs.size(); ++n) sum += layout_.samples[n].probability * costs[n];
      return sum;
    }
    case Objective::kWorstCaseCostToGo: {
      double worst = 0.0;
      for (std::size_t n = 0; n < costs.size(); ++n) {
        if (layout_.samples[n].probability > 0.0) worst = std::max(worst, costs[n]);
      }
      return worst;
    }
    case Objective::kEffort: {
      double sum = 0.0;
      for (int i = layout_.post_impact_knot(); i < layout_.pre_impact_knot(); ++i) {
        const Eigen::VectorXd& a = it.u[i];
        const Eigen::VectorXd& b = it.u[i + 1];
        sum += it.dt[i] * (a.squaredNorm() + a.dot(b) + b.squaredNorm()) / 3.0;
      }
      return sum;
    }
  }
  return 0.0;
}

Tape TapeOf(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout,
            const CycleIterate& it) {
  Tape tape;
  double t = 0.0;
  for (int k = 0; k <= layout.knots; ++k) {
    tape.t.push_back(t);
    if (k < layout.knots) t += it.dt[k];
    tape.x.push_back(it.x[k]);
    tape.u.push_back(it.u[k]);
    tape.xdot.push_back(model.Flow(it.x[k], it.u[k]));
    tape.S.push_back(it.S[k]);
  }
  tape.post_impact_knot = layout.post_impact_knot();
  tape.pre_impact_knot = layout.pre_impact_knot();
  AttachRiccatiRates(model, lqr.Q, lqr.R, &tape);
  // Phases only where they advance: a failed solve's iterate may not, and must still be reported.
  try {
    tape.ComputePhases(model);
  } catch (const std::runtime_error&) {
  }
  return tape;
}

double SmallestRelativeEigenvalue(const std::vector<Eigen::MatrixXd>& S, int* knot) {
  std::vector<double> smallest(S.size());
  double largest = 0.0;
  for (std::size_t k = 0; k < S.size(); ++k) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(S[k], Eigen::EigenvaluesOnly);
    smallest[k] = eigen.eigenvalues().minCoeff();
    largest = std::max(largest, eigen.eigenvalues().cwiseAbs().maxCoeff());
  }
  double relative = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < S.size(); ++k) {
    const double r = smallest[k] / std::max(largest, std::numeric_limits<double>::min());
    if (r < relative) {
      relative = r;
      if (knot) *knot = static_cast<int>(k);
    }
  }
  return relative;
}

SolveReport SolveRobustCycle(const Problem& problem, const ProgressCallback& progress) {
  SolveReport report;
  Multipliers warm;
  report.initial = problem.initial_guess.type == "result"
                       ? ResultInitialGuess(problem, problem.initial_guess.result, &report.layout, &warm)
                       : PassiveInitialGuess(problem, &report.layout);
  RobustCycleProgram program(problem, report.layout, report.initial);
  report.initial_objective = program.Objective(report.initial);
  report.initial_sample_costs = program.SampleCosts(report.initial);
  IpoptOptions options;
  options.max_iterations = problem.solver.max_iterations;
  options.tolerance = problem.solver.tolerance;
  options.max_cpu_seconds = problem.solver.max_cpu_seconds;
  options.extra = problem.solver.ipopt;
  report.ipopt = SolveNlp(program.nlp(), options, progress, warm);
  report.evaluation_seconds = program.nlp().evaluation_seconds();
  report.evaluations = program.nlp().evaluations();
  report.num_variables = program.nlp().num_variables();
  report.num_constraints = program.nlp().num_constraints();
  report.num_jacobian_entries = program.nlp().num_jacobian_entries();
  report.solution = program.Unpack(report.ipopt.x);
  program.nlp().Evaluate(report.ipopt.x.data());
  report.largest_violation = program.nlp().LargestViolation();
  report.objective = program.Objective(report.solution);
  report.sample_costs = program.SampleCosts(report.solution);
  // The diagonal bounds on S keep most solves on the stabilising branch but cannot exclude every
  // indefinite periodic solution, which the objective rewards (a negative cost-to-go).
  report.smallest_cost_to_go_eigenvalue =
      SmallestRelativeEigenvalue(report.solution.S, &report.smallest_cost_to_go_eigenvalue_knot);
  report.cost_to_go_definite = report.smallest_cost_to_go_eigenvalue >= -kIndefiniteCostToGo;
  report.success = report.ipopt.converged && report.largest_violation.relative <= 1e-5 && report.cost_to_go_definite;
  return report;
}

}  // namespace rlc
