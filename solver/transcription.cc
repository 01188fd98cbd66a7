#include "solver/transcription.h"

#include <algorithm>
#include <stdexcept>

#include "solver/collocation_point.h"

namespace rlc {
namespace {

Eigen::VectorXd Constant(int size, double value) { return Eigen::VectorXd::Constant(size, value); }

// Lower bounds of packed S: its diagonal >= 0. The periodic Riccati equation has indefinite
// periodic solutions besides the stabilising one and the objective rewards them (a negative
// cost-to-go); the diagonal bounds (necessary for S >= 0) keep the program on the stabilising
// branch the backward sweep finds, and SolveRobustCycle checks definiteness itself.
Eigen::VectorXd DiagonalNonNegative(int nx, int count) {
  const int ns = SymmetricSize(nx);
  Eigen::VectorXd lower = Constant(ns * count, -kInfinity);
  for (int k = 0; k < count; ++k) {
    int entry = 0;
    for (int i = 0; i < nx; ++i) {
      for (int j = i; j < nx; ++j, ++entry) {
        if (i == j) lower[ns * k + entry] = 0.0;
      }
    }
  }
  return lower;
}

}  // namespace

Transcription::Transcription(const Problem& problem, const CycleLayout& layout, const CycleIterate& initial,
                             NlpProblem* nlp)
    : problem_(problem),
      layout_(layout),
      nx_(problem.model->num_states()),
      nu_(problem.model->num_inputs()),
      ns_(SymmetricSize(problem.model->num_states())) {
  const HybridModel& model = *problem.model;
  const TranscriptionOptions& opt = problem.transcription;
  const int N = layout.knots, K = static_cast<int>(layout.samples.size());

  // States, with the pinned ones held at the initial guess's post-impact values.
  Eigen::VectorXd x_lo = Constant(nx_ * (N + 1), -kInfinity), x_hi = Constant(nx_ * (N + 1), kInfinity);
  for (const int j : opt.pinned_states) {
    const int index = nx_ * layout.post_impact_knot() + j;
    x_lo[index] = x_hi[index] = initial.x[layout.post_impact_knot()][j];
  }
  x_ = nlp->AddVariables("x", nx_ * (N + 1), x_lo, x_hi, 1.0, nx_);

  // Inputs: the limits, shrunk about their midpoint by the headroom.
  const Eigen::VectorXd mid = 0.5 * (model.input_lower() + model.input_upper());
  const double keep = 1.0 - opt.input_headroom;
  Eigen::VectorXd u_lo(nu_ * (N + 1)), u_hi(nu_ * (N + 1));
  for (int k = 0; k <= N; ++k) {
    u_lo.segment(k * nu_, nu_) = mid + keep * (model.input_lower() - mid);
    u_hi.segment(k * nu_, nu_) = mid + keep * (model.input_upper() - mid);
  }
  const double u_scale =
      std::max(model.input_lower().cwiseAbs().maxCoeff(), model.input_upper().cwiseAbs().maxCoeff());
  u_ = nlp->AddVariables("u", nu_ * (N + 1), u_lo, u_hi, u_scale > 0.0 ? u_scale : 1.0, nu_);

  x_mid_ = nlp->AddVariables("x_mid", nx_ * N, Constant(nx_ * N, -kInfinity), Constant(nx_ * N, kInfinity), 1.0, nx_);

  // Durations: with uniform_body the body's segments share one (two when the activation knot
  // splits the body, so that it can sit exactly where the legs cross).
  const int body_start = K - 1, body_end = layout.first_pre_impact_knot();
  const int split =
      layout.activation_knot > body_start && layout.activation_knot < body_end ? layout.activation_knot : -1;
  int n_dt = 0;
  for (int i = 0; i < N; ++i) {
    const bool shared = opt.durations == Durations::kUniformBody && i > body_start && i < body_end && i != split;
    duration_of_segment_.push_back(shared ? duration_of_segment_[i - 1] : n_dt++);
  }
  // A segment between two samples' events lasts about its share of their terrain gaps (see the
  // duration ratio in RobustCycleProgram::AddDynamics): Gauss-Legendre nodes can lie a tenth of a
  // millisecond from the nominal added between them. Equal gaps keep min_duration.
  double largest_gap = 0.0;
  for (int i = 0; i < N; ++i) largest_gap = std::max(largest_gap, layout.SampleGap(i));
  min_duration_ = Constant(n_dt, opt.min_duration);
  for (int i = 0; i < N; ++i) {
    const double gap = layout.SampleGap(i);
    if (gap > 0.0) min_duration_[duration_of_segment_[i]] = opt.min_duration * std::min(1.0, GapRatio(gap, largest_gap));
  }
  dt_ = nlp->AddVariables("dt", n_dt, min_duration_, Constant(n_dt, opt.max_duration), opt.max_duration);

  // S grows with Q: its typical magnitude is Q's largest entry.
  const double s_scale = std::max(1.0, problem.lqr.Q.cwiseAbs().maxCoeff());
  S_ = nlp->AddVariables("S", ns_ * (N + 1), DiagonalNonNegative(nx_, N + 1), Constant(ns_ * (N + 1), kInfinity),
                         s_scale, ns_);
  int n_s_mid = 0;
  for (int i = 0; i < N; ++i) s_mid_of_segment_.push_back(layout.collocates_cost_to_go(i) ? n_s_mid++ : -1);
  S_mid_ = nlp->AddVariables("S_mid", ns_ * n_s_mid, DiagonalNonNegative(nx_, n_s_mid),
                             Constant(ns_ * n_s_mid, kInfinity), s_scale, ns_);

  post_ = nlp->AddVariables("x_post", nx_ * K, Constant(nx_ * K, -kInfinity), Constant(nx_ * K, kInfinity), 1.0, nx_);
  if (problem.objective == Objective::kWorstCaseCostToGo) {
    epigraph_ = nlp->AddVariables("worst_case_cost", 1, Constant(1, 0.0), Constant(1, kInfinity), 1.0);
  } else {
    epigraph_ = {"worst_case_cost", nlp->num_variables(), 0, 1.0, 1};
  }
}

VariableGroup Transcription::midpoint_cost_to_go(int segment) const {
  const int group = s_mid_of_segment_.at(segment);
  if (group < 0) throw std::logic_error("segment " + std::to_string(segment) + " holds no midpoint cost-to-go");
  return Group(S_mid_, ns_, group);
}

Eigen::VectorXd Transcription::Pack(const CycleIterate& it) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(epigraph_.offset + epigraph_.size);
  const auto put = [&z](const VariableGroup& g, const Eigen::VectorXd& v) { z.segment(g.offset, g.size) = v; };
  for (int k = 0; k <= layout_.knots; ++k) {
    put(state(k), it.x[k]);
    put(input(k), it.u[k]);
    put(cost_to_go(k), PackUpper(it.S[k]));
  }
  for (int i = 0; i < layout_.knots; ++i) {
    put(midpoint_state(i), it.x_mid[i]);
    if (layout_.collocates_cost_to_go(i)) put(midpoint_cost_to_go(i), PackUpper(it.S_mid[i]));
    z[duration(i)[0]] = it.dt[i];
  }
  for (std::size_t n = 0; n < it.post_impact.size(); ++n) put(post_impact(static_cast<int>(n)), it.post_impact[n]);
  if (!worst_case_bound().empty()) {
    double worst = 0.0;
    for (std::size_t n = 0; n < layout_.samples.size(); ++n) {
      if (layout_.samples[n].probability <= 0.0) continue;
      const int p = layout_.samples[n].projected_knot;
      const Eigen::VectorXd e = it.post_impact[n] - it.x[p];
      worst = std::max(worst, e.dot(it.S[p] * e));
    }
    z[worst_case_bound()[0]] = worst;
  }
  return z;
}

CycleIterate Transcription::Unpack(const Eigen::VectorXd& z) const {
  CycleIterate it;
  const auto get = [&z](const VariableGroup& g) { return Eigen::VectorXd(z.segment(g.offset, g.size)); };
  for (int k = 0; k <= layout_.knots; ++k) {
    it.x.push_back(get(state(k)));
    it.u.push_back(get(input(k)));
    it.S.push_back(UnpackSymmetric<double>(get(cost_to_go(k)), nx_));
  }
  for (int i = 0; i < layout_.knots; ++i) {
    it.x_mid.push_back(get(midpoint_state(i)));
    it.S_mid.push_back(layout_.collocates_cost_to_go(i) ? UnpackSymmetric<double>(get(midpoint_cost_to_go(i)), nx_)
                                                        : it.S[i]);
    it.dt.push_back(z[duration(i)[0]]);
  }
  for (std::size_t n = 0; n < layout_.samples.size(); ++n) it.post_impact.push_back(get(post_impact(static_cast<int>(n))));
  return it;
}

}  // namespace rlc
