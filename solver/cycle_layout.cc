#include "solver/cycle_layout.h"

#include <algorithm>
#include <cmath>

#include "solver/periodic_lqr.h"

namespace rlc {

int CycleLayout::first_pre_impact_knot() const {
  int first = knots;
  for (const CycleSample& s : samples) first = std::min(first, s.pre_impact_knot);
  return first;
}

double CycleLayout::SampleGap(int segment) const {
  const CycleSample *projected0 = nullptr, *projected1 = nullptr, *impact0 = nullptr, *impact1 = nullptr;
  for (const CycleSample& s : samples) {
    if (s.projected_knot == segment) projected0 = &s;
    if (s.projected_knot == segment + 1) projected1 = &s;
    if (s.pre_impact_knot == segment) impact0 = &s;
    if (s.pre_impact_knot == segment + 1) impact1 = &s;
  }
  if (projected0 && projected1) return std::fabs(projected1->value - projected0->value);
  if (impact0 && impact1) return std::fabs(impact1->value - impact0->value);
  return 0.0;
}

double GapRatio(double gap, double reference) {
  return std::fabs(gap - reference) > 1e-9 * std::max(gap, reference) ? gap / reference : 1.0;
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

void SetMidpoints(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout,
                  CycleIterate* it) {
  const int N = layout.knots;
  const Eigen::MatrixXd R_inverse = lqr.R.inverse();
  it->x_mid.resize(N);
  it->S_mid.resize(N);
  for (int i = 0; i < N; ++i) {
    const double dt = it->dt[i];
    const Eigen::VectorXd f0 = model.Flow(it->x[i], it->u[i]), f1 = model.Flow(it->x[i + 1], it->u[i + 1]);
    it->x_mid[i] = 0.5 * (it->x[i] + it->x[i + 1]) + dt / 8.0 * (f0 - f1);
    if (layout.collocates_cost_to_go(i)) {
      const Eigen::MatrixXd r0 = RiccatiRate(model, it->x[i], it->u[i], it->S[i], lqr.Q, R_inverse);
      const Eigen::MatrixXd r1 = RiccatiRate(model, it->x[i + 1], it->u[i + 1], it->S[i + 1], lqr.Q, R_inverse);
      it->S_mid[i] = 0.5 * (it->S[i] + it->S[i + 1]) + dt / 8.0 * (r0 - r1);
    } else {
      it->S_mid[i] = it->S[i];
    }
  }
}

}  // namespace rlc
