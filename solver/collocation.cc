#include "solver/collocation.h"

#include <array>
#include <stdexcept>
#include <unordered_map>

namespace rlc {
namespace {

// What each of a segment's points weighs, per unit of dt, in the midpoint and Simpson rows.
struct PointRole {
  double midpoint;
  double simpson;
};
constexpr std::array<PointRole, 3> kRoles = {{{-1.0 / 8.0, -1.0 / 6.0},    // start knot
                                              {1.0 / 8.0, -1.0 / 6.0},     // end knot
                                              {0.0, -4.0 / 6.0}}};         // midpoint

// A segment's block: two row groups (midpoint, Simpson) of `width` rows each over the segment's
// variables, with the three points' z mapped to local columns.
class SegmentBlock : public NlpBlock {
 public:
  std::string RowName(int row) const override {
    return std::string(row < width_ ? "midpoint" : "simpson") + " row " + std::to_string(row % width_);
  }

 protected:
  SegmentBlock(std::string description, std::vector<int> variables, int width, const SegmentPoints& points,
               int dt_local)
      : NlpBlock(std::move(description), std::move(variables), 2 * width),
        width_(width),
        points_{points.start, points.end, points.mid},
        dt_local_(dt_local) {
    std::unordered_map<int, int> local;
    for (std::size_t k = 0; k < this->variables().size(); ++k) local[this->variables()[k]] = static_cast<int>(k);
    for (int p = 0; p < 3; ++p) {
      for (const auto& terms : points_[p]->z_map()) {
        std::vector<std::pair<int, double>> columns;
        for (const CollocationPoint::Term& t : terms) columns.emplace_back(local.at(t.variable), t.coefficient);
        z_columns_[p].push_back(std::move(columns));
      }
    }
  }

  // Adds coefficient * (d rows / d z_p) columns: block(row0.., z of point p) += scale * by_z.
  void AddByZ(int p, int row0, double scale, const Eigen::MatrixXd& by_z, Eigen::MatrixXd* dense) const {
    for (std::size_t c = 0; c < z_columns_[p].size(); ++c) {
      for (const auto& [column, coefficient] : z_columns_[p][c]) {
        dense->block(row0, column, by_z.rows(), 1) += (scale * coefficient) * by_z.col(c);
      }
    }
  }
  // The dt row of the block's own Hessian: d^2 L / d dt d z_p += g_z (per z entry of point p).
  void AddDtByZ(int p, const Eigen::VectorXd& g_z, Eigen::MatrixXd* hessian) const {
    for (std::size_t c = 0; c < z_columns_[p].size(); ++c) {
      for (const auto& [column, coefficient] : z_columns_[p][c]) {
        (*hessian)(dt_local_, column) += coefficient * g_z[c];
        (*hessian)(column, dt_local_) += coefficient * g_z[c];
      }
    }
  }
  // Every (dt, other) pair in lower-triangle order.
  std::vector<SparseEntry> DtRowPattern() const {
    std::vector<SparseEntry> out;
    const int n = static_cast<int>(variables().size());
    for (int l = 0; l < n; ++l) {
      if (l < dt_local_) out.push_back({dt_local_, l});
      if (l > dt_local_) out.push_back({l, dt_local_});
    }
    return out;
  }

  int width_;
  std::array<CollocationPoint*, 3> points_;
  std::array<std::vector<std::vector<std::pair<int, double>>>, 3> z_columns_;
  int dt_local_;
};

class StateCollocationBlock final : public SegmentBlock {
 public:
  StateCollocationBlock(const HybridModel& model, int segment, const SegmentVariables& v, const SegmentPoints& points)
      : SegmentBlock("state collocation, segment " + std::to_string(segment),
                     Concat({v.x0, v.u0, v.x1, v.u1, v.xm, v.dt}), model.num_states(), points,
                     3 * model.num_states() + 2 * model.num_inputs()),
        nx_(model.num_states()),
        nu_(model.num_inputs()) {
    SetHessianPattern(DtRowPattern());
  }

  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    const int nx = nx_, nu = nu_;
    const Eigen::Map<const Eigen::VectorXd> x0(local, nx), x1(local + nx + nu, nx), xm(local + 2 * (nx + nu), nx);
    const double dt = local[dt_local_];
    Eigen::VectorXd midpoint = xm - 0.5 * (x0 + x1), simpson = x1 - x0;
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(2 * nx, static_cast<Eigen::Index>(variables().size()));
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nx, nx);
    dense.block(0, 0, nx, nx) = -0.5 * I;
    dense.block(0, nx + nu, nx, nx) = -0.5 * I;
    dense.block(0, 2 * (nx + nu), nx, nx) = I;
    dense.block(nx, 0, nx, nx) = -I;
    dense.block(nx, nx + nu, nx, nx) = I;
    for (int p = 0; p < 3; ++p) {
      const PointRole role = kRoles[p];
      midpoint += dt * role.midpoint * points_[p]->f();
      simpson += dt * role.simpson * points_[p]->f();
      dense.block(0, dt_local_, nx, 1) += role.midpoint * points_[p]->f();
      dense.block(nx, dt_local_, nx, 1) += role.simpson * points_[p]->f();
      if (role.midpoint != 0.0) AddByZ(p, 0, dt * role.midpoint, points_[p]->jacobian(), &dense);
      AddByZ(p, nx, dt * role.simpson, points_[p]->jacobian(), &dense);
    }
    Eigen::Map<Eigen::VectorXd>(rows, nx) = midpoint;
    Eigen::Map<Eigen::VectorXd>(rows + nx, nx) = simpson;
    ScatterJacobian(dense, jacobian);
  }

  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    const int nx = nx_;
    const double dt = local[dt_local_];
    const Eigen::Map<const Eigen::VectorXd> midpoint(weights, nx), simpson(weights + nx, nx);
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(variables().size()),
                                                  static_cast<Eigen::Index>(variables().size()));
    for (int p = 0; p < 3; ++p) {
      const Eigen::VectorXd omega = kRoles[p].midpoint * midpoint + kRoles[p].simpson * simpson;
      points_[p]->AddFlowWeight(dt * omega);
      AddDtByZ(p, points_[p]->jacobian().transpose() * omega, &dense);
    }
    ScatterHessian(dense, hessian);
  }

 private:
  int nx_, nu_;
};

class RiccatiCollocationBlock final : public SegmentBlock {
 public:
  RiccatiCollocationBlock(const HybridModel& model, int segment, const SegmentVariables& v, VariableGroup S0,
                          VariableGroup S1, VariableGroup Sm, const SegmentPoints& points)
      : SegmentBlock("riccati collocation, segment " + std::to_string(segment),
                     Concat({v.x0, v.u0, v.x1, v.u1, v.xm, v.dt, S0, S1, Sm}), SymmetricSize(model.num_states()),
                     points, 3 * model.num_states() + 2 * model.num_inputs()),
        nx_(model.num_states()),
        ns_(SymmetricSize(model.num_states())) {
    // Structure: the rate's entry e depends on the S entries that share an index with it, and on
    // all of z; the midpoint rows do not read the midpoint's rate.
    const int ns = ns_;
    const std::vector<std::vector<int>>& in_s = RatePatternInS(nx_);
    std::vector<SparseEntry> pattern;
    for (int row = 0; row < 2 * ns; ++row) {
      const int e = row % ns;
      const bool simpson = row >= ns;
      std::vector<bool> used(variables().size(), false);
      for (int p = 0; p < 3; ++p) {
        const double role = simpson ? kRoles[p].simpson : kRoles[p].midpoint;
        if (role == 0.0) continue;
        for (const auto& columns : z_columns_[p]) {
          for (const auto& column : columns) used[column.first] = true;
        }
        for (int f : in_s[e]) used[SLocal(p) + f] = true;
      }
      used[dt_local_] = true;
      used[SLocal(simpson ? 1 : 2) + e] = true;  // the linear terms: S1 - S0, Sm - (S0 + S1)/2
      used[SLocal(0) + e] = true;
      if (!simpson) used[SLocal(1) + e] = true;
      for (std::size_t c = 0; c < used.size(); ++c) {
        if (used[c]) pattern.push_back({row, static_cast<int>(c)});
      }
    }
    SetJacobianPattern(std::move(pattern));
    SetHessianPattern(DtRowPattern());
  }

  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    const int ns = ns_;
    const double dt = local[dt_local_];
    const Eigen::Map<const Eigen::VectorXd> S0(local + SLocal(0), ns), S1(local + SLocal(1), ns),
        Sm(local + SLocal(2), ns);
    Eigen::VectorXd midpoint = Sm - 0.5 * (S0 + S1), simpson = S1 - S0;
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(2 * ns, static_cast<Eigen::Index>(variables().size()));
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(ns, ns);
    dense.block(0, SLocal(2), ns, ns) = I;
    dense.block(0, SLocal(0), ns, ns) = -0.5 * I;
    dense.block(0, SLocal(1), ns, ns) = -0.5 * I;
    dense.block(ns, SLocal(1), ns, ns) = I;
    dense.block(ns, SLocal(0), ns, ns) = -I;
    for (int p = 0; p < 3; ++p) {
      const PointRole role = kRoles[p];
      const CollocationPoint& point = *points_[p];
      midpoint += dt * role.midpoint * point.rate();
      simpson += dt * role.simpson * point.rate();
      dense.block(0, dt_local_, ns, 1) += role.midpoint * point.rate();
      dense.block(ns, dt_local_, ns, 1) += role.simpson * point.rate();
      if (role.midpoint != 0.0) {
        dense.block(0, SLocal(p), ns, ns) += dt * role.midpoint * point.rate_by_cost_to_go();
        AddByZ(p, 0, dt * role.midpoint, point.rate_by_z(), &dense);
      }
      dense.block(ns, SLocal(p), ns, ns) += dt * role.simpson * point.rate_by_cost_to_go();
      AddByZ(p, ns, dt * role.simpson, point.rate_by_z(), &dense);
    }
    Eigen::Map<Eigen::VectorXd>(rows, ns) = midpoint;
    Eigen::Map<Eigen::VectorXd>(rows + ns, ns) = simpson;
    ScatterJacobian(dense, jacobian);
  }

  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    const int ns = ns_;
    const double dt = local[dt_local_];
    const Eigen::Map<const Eigen::VectorXd> midpoint(weights, ns), simpson(weights + ns, ns);
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(variables().size()),
                                                  static_cast<Eigen::Index>(variables().size()));
    for (int p = 0; p < 3; ++p) {
      const Eigen::VectorXd omega = kRoles[p].midpoint * midpoint + kRoles[p].simpson * simpson;
      points_[p]->AddRateWeight(dt * omega);
      AddDtByZ(p, points_[p]->rate_by_z().transpose() * omega, &dense);
      const Eigen::VectorXd by_s = points_[p]->rate_by_cost_to_go().transpose() * omega;
      dense.block(SLocal(p), dt_local_, ns, 1) += by_s;
      dense.block(dt_local_, SLocal(p), 1, ns) += by_s.transpose();
    }
    ScatterHessian(dense, hessian);
  }

 private:
  // The first local index of point p's S (start, end, midpoint).
  int SLocal(int p) const { return dt_local_ + 1 + p * ns_; }
  int nx_, ns_;
};

class HoldBlock final : public NlpBlock {
 public:
  HoldBlock(int num_states, int segment, VariableGroup S0, VariableGroup S1)
      : NlpBlock("cost-to-go hold after the nominal impact, segment " + std::to_string(segment), Concat({S0, S1}),
                 SymmetricSize(num_states)),
        ns_(SymmetricSize(num_states)) {
    std::vector<SparseEntry> pattern;
    for (int e = 0; e < ns_; ++e) {
      pattern.push_back({e, e});
      pattern.push_back({e, ns_ + e});
    }
    SetJacobianPattern(std::move(pattern));
  }
  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    for (int e = 0; e < ns_; ++e) {
      rows[e] = local[ns_ + e] - local[e];
      jacobian[2 * e] = -1.0;
      jacobian[2 * e + 1] = 1.0;
    }
  }

 private:
  int ns_;
};

}  // namespace

std::unique_ptr<NlpBlock> StateCollocation(const HybridModel& model, int segment, const SegmentVariables& v,
                                           const SegmentPoints& points) {
  const std::string what = "state collocation, segment " + std::to_string(segment);
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(v.x0, nx, "x_i", what);
  RequireSize(v.u0, nu, "u_i", what);
  RequireSize(v.x1, nx, "x_i+1", what);
  RequireSize(v.u1, nu, "u_i+1", what);
  RequireSize(v.xm, nx, "the midpoint state", what);
  RequireSize(v.dt, 1, "dt_i", what);
  return std::make_unique<StateCollocationBlock>(model, segment, v, points);
}

std::unique_ptr<NlpBlock> RiccatiCollocation(const HybridModel& model, int segment, const SegmentVariables& v,
                                             VariableGroup S0, VariableGroup S1, VariableGroup Sm,
                                             const SegmentPoints& points) {
  const std::string what = "riccati collocation, segment " + std::to_string(segment);
  const int ns = SymmetricSize(model.num_states());
  RequireSize(S0, ns, "S_i", what);
  RequireSize(S1, ns, "S_i+1", what);
  RequireSize(Sm, ns, "the midpoint S", what);
  for (const CollocationPoint* p : {points.start, points.end, points.mid}) {
    if (!p->has_cost_to_go()) throw std::logic_error(what + ": a point without a cost-to-go");
  }
  RequireSize(v.dt, 1, "dt_i", what);
  return std::make_unique<RiccatiCollocationBlock>(model, segment, v, S0, S1, Sm, points);
}

std::unique_ptr<NlpBlock> HoldCostToGo(int num_states, int segment, VariableGroup S0, VariableGroup S1) {
  const std::string what = "cost-to-go hold, segment " + std::to_string(segment);
  RequireSize(S0, SymmetricSize(num_states), "S_i", what);
  RequireSize(S1, SymmetricSize(num_states), "S_i+1", what);
  return std::make_unique<HoldBlock>(num_states, segment, S0, S1);
}

}  // namespace rlc
