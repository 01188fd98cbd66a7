#include "solver/collocation_point.h"

#include <algorithm>
#include <cassert>
#include <map>
#include <mutex>

#include "solver/periodic_lqr.h"

namespace rlc {

Eigen::MatrixXd WeightMatrixOfPacked(const Eigen::VectorXd& w, int n) {
  Eigen::MatrixXd M(n, n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j, ++k) {
      if (i == j) {
        M(i, i) = w[k];
      } else {
        M(i, j) = M(j, i) = 0.5 * w[k];
      }
    }
  }
  return M;
}

Eigen::VectorXd PackedInnerProducts(const Eigen::MatrixXd& Z) {
  const int n = static_cast<int>(Z.rows());
  Eigen::VectorXd out(SymmetricSize(n));
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j, ++k) out[k] = i == j ? Z(i, i) : Z(i, j) + Z(j, i);
  }
  return out;
}

const std::vector<std::vector<int>>& RatePatternInS(int n) {
  static std::mutex mutex;
  static std::map<int, std::vector<std::vector<int>>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  std::vector<std::pair<int, int>> entries;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) entries.emplace_back(i, j);
  }
  std::vector<std::vector<int>> pattern(entries.size());
  for (std::size_t e = 0; e < entries.size(); ++e) {
    const auto [a, b] = entries[e];
    for (std::size_t f = 0; f < entries.size(); ++f) {
      const auto [c, d] = entries[f];
      if (c == a || c == b || d == a || d == b) pattern[e].push_back(static_cast<int>(f));
    }
  }
  return cache.emplace(n, std::move(pattern)).first->second;
}

namespace {

// The symmetric unit matrix of packed entry e of an n x n matrix.
Eigen::MatrixXd Unit(int e, int n) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(SymmetricSize(n));
  v[e] = 1.0;
  return UnpackSymmetric<double>(v, n);
}

}  // namespace

CollocationPoint::CollocationPoint(const HybridModel& model, const LqrWeights* lqr, VariableGroup state,
                                   std::vector<VariableGroup> inputs, VariableGroup cost_to_go)
    : model_(model), lqr_(lqr), cost_to_go_(cost_to_go) {
  const int nx = model.num_states(), nu = model.num_inputs();
  assert(state.size == nx && !inputs.empty());
  if (!cost_to_go_.empty()) {
    assert(lqr && cost_to_go_.size == SymmetricSize(nx));
    R_inverse_ = lqr->R.inverse();
  }
  z_map_.resize(nx + nu);
  for (int k = 0; k < nx; ++k) z_map_[k].push_back({state[k], 1.0});
  const double share = 1.0 / static_cast<double>(inputs.size());
  for (const VariableGroup& u : inputs) {
    assert(u.size == nu);
    for (int k = 0; k < nu; ++k) z_map_[nx + k].push_back({u[k], share});
  }
  for (const auto& terms : z_map_) {
    for (const Term& t : terms) hessian_variables_.push_back(t.variable);
  }
  for (int k = 0; k < cost_to_go_.size; ++k) hessian_variables_.push_back(cost_to_go_[k]);
  flow_weight_ = Eigen::VectorXd::Zero(nx);
  rate_weight_ = Eigen::VectorXd::Zero(cost_to_go_.size);
}

void CollocationPoint::Update(const double* x) {
  const int nx = model_.num_states(), nu = model_.num_inputs();
  x_.resize(nx);
  u_ = Eigen::VectorXd::Zero(nu);
  for (int k = 0; k < nx; ++k) x_[k] = x[z_map_[k][0].variable];
  for (int k = 0; k < nu; ++k) {
    for (const Term& t : z_map_[nx + k]) u_[k] += t.coefficient * x[t.variable];
  }
  const Derivatives d = model_.FlowDerivatives(x_, u_, has_cost_to_go() ? 2 : 1);
  f_ = d.value;
  jacobian_ = d.jacobian;
  hessian_ = d.hessian;
  if (!has_cost_to_go()) return;

  const int ns = SymmetricSize(nx);
  Eigen::VectorXd packed(ns);
  for (int k = 0; k < ns; ++k) packed[k] = x[cost_to_go_[k]];
  S_ = UnpackSymmetric<double>(packed, nx);
  const Eigen::MatrixXd A = jacobian_.leftCols(nx), B = jacobian_.rightCols(nu);
  const Eigen::MatrixXd G = B * R_inverse_ * B.transpose();
  const Eigen::MatrixXd GS = G * S_;
  rate_ = PackUpper(Eigen::MatrixXd(-(A.transpose() * S_ + S_ * A - S_ * GS + lqr_->Q)));
  // dR[F] = -(A'F + FA - F G S - S G F) = -(P + P'), P = A'F - F G S.
  rate_by_s_.resize(ns, ns);
  for (int f = 0; f < ns; ++f) {
    const Eigen::MatrixXd F = Unit(f, nx);
    const Eigen::MatrixXd P = A.transpose() * F - F * GS;
    rate_by_s_.col(f) = PackUpper(Eigen::MatrixXd(-(P + P.transpose())));
  }
  // dR/dz_c = -(A_c'S + S A_c - S G_c S), (A_c)_ij = d^2 f_i / dx_j dz_c, G_c = B_c W B' + B W B_c'.
  const int nz = nx + nu;
  rate_by_z_.resize(ns, nz);
  Eigen::MatrixXd Ac(nx, nx), Bc(nx, nu);
  for (int c = 0; c < nz; ++c) {
    for (int i = 0; i < nx; ++i) {
      Ac.row(i) = hessian_[i].col(c).head(nx).transpose();
      Bc.row(i) = hessian_[i].col(c).tail(nu).transpose();
    }
    const Eigen::MatrixXd BWBc = B * R_inverse_ * Bc.transpose();
    const Eigen::MatrixXd Gc = BWBc + BWBc.transpose();
    const Eigen::MatrixXd P = S_ * Ac;
    rate_by_z_.col(c) = PackUpper(Eigen::MatrixXd(-(P.transpose() + P - S_ * Gc * S_)));
  }
}

void CollocationPoint::ClearWeights() {
  flow_weight_.setZero();
  rate_weight_.setZero();
}

std::vector<SparseEntry> CollocationPoint::HessianPattern() const {
  std::vector<SparseEntry> out;
  const int n = static_cast<int>(hessian_variables_.size());
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b <= a; ++b) {
      out.push_back({std::max(hessian_variables_[a], hessian_variables_[b]),
                     std::min(hessian_variables_[a], hessian_variables_[b])});
    }
  }
  return out;
}

void CollocationPoint::AddHessian(double* values) const {
  const int nx = model_.num_states(), nu = model_.num_inputs(), nz = nx + nu;
  const int ns = cost_to_go_.size;
  const bool riccati = has_cost_to_go() && !rate_weight_.isZero(0.0);
  if (flow_weight_.isZero(0.0) && !riccati) return;

  // Hessian in z of <m, f> + <M, R>, and (with S) its S-z and S-S blocks.
  Eigen::MatrixXd Hzz, Hsz, Hss;
  if (!riccati) {
    Hzz = model_.FlowCurvature(x_, u_, flow_weight_, Eigen::MatrixXd::Zero(nx, nz));
  } else {
    const Eigen::MatrixXd M = WeightMatrixOfPacked(rate_weight_, nx);
    const Eigen::MatrixXd B = jacobian_.rightCols(nu);
    const Eigen::MatrixXd G = B * R_inverse_ * B.transpose();
    // <M, R> = <-2 S M, A> + <S M S, G> - <M, Q>: a weighted Jacobian, plus G's own curvature.
    const Eigen::MatrixXd SMS = S_ * M * S_;
    Eigen::MatrixXd K(nx, nz);
    K.leftCols(nx) = -2.0 * S_ * M;
    K.rightCols(nu) = 2.0 * SMS * B * R_inverse_;
    Hzz = model_.FlowCurvature(x_, u_, flow_weight_, K);
    std::vector<Eigen::MatrixXd> Bz(nz, Eigen::MatrixXd(nx, nu)), Az(nz, Eigen::MatrixXd(nx, nx));
    for (int c = 0; c < nz; ++c) {
      for (int i = 0; i < nx; ++i) {
        Az[c].row(i) = hessian_[i].col(c).head(nx).transpose();
        Bz[c].row(i) = hessian_[i].col(c).tail(nu).transpose();
      }
    }
    // d^2 <SMS, B W B'> / dz_a dz_b, the part from first derivatives of B: 2 <SMS B_b W, B_a>.
    for (int b = 0; b < nz; ++b) {
      const Eigen::MatrixXd P = SMS * Bz[b] * R_inverse_;
      for (int a = 0; a < nz; ++a) Hzz(a, b) += 2.0 * (P.array() * Bz[a].array()).sum();
    }
    // S-z: <E, -(A_c M + M A_c') + M S G_c + G_c S M>.
    Hsz.resize(ns, nz);
    for (int c = 0; c < nz; ++c) {
      const Eigen::MatrixXd BWBc = B * R_inverse_ * Bz[c].transpose();
      const Eigen::MatrixXd Gc = BWBc + BWBc.transpose();
      const Eigen::MatrixXd AcM = Az[c] * M;
      const Eigen::MatrixXd MSGc = M * S_ * Gc;
      Hsz.col(c) = PackedInnerProducts(-(AcM + AcM.transpose()) + MSGc + MSGc.transpose());
    }
    // S-S: <E, M F G + G F M>.
    Hss.resize(ns, ns);
    for (int f = 0; f < ns; ++f) {
      const Eigen::MatrixXd MFG = M * Unit(f, nx) * G;
      Hss.col(f) = PackedInnerProducts(MFG + MFG.transpose());
    }
  }

  // Into the point's variables: z's entries map to variables with coefficients (a midpoint's input
  // is the mean of two knots'), S's entries are variables themselves.
  const int n = static_cast<int>(hessian_variables_.size());
  Eigen::MatrixXd local = Eigen::MatrixXd::Zero(n, n);
  std::vector<std::vector<std::pair<int, double>>> z_local(nz);
  int next = 0;
  for (int c = 0; c < nz; ++c) {
    for (const Term& t : z_map_[c]) z_local[c].emplace_back(next++, t.coefficient);
  }
  const int s_local = next;
  for (int a = 0; a < nz; ++a) {
    for (int b = 0; b < nz; ++b) {
      for (const auto& [la, ca] : z_local[a]) {
        for (const auto& [lb, cb] : z_local[b]) local(la, lb) += ca * cb * Hzz(a, b);
      }
    }
  }
  if (riccati) {
    for (int e = 0; e < ns; ++e) {
      for (int c = 0; c < nz; ++c) {
        for (const auto& [lc, cc] : z_local[c]) {
          local(s_local + e, lc) += cc * Hsz(e, c);
          local(lc, s_local + e) += cc * Hsz(e, c);
        }
      }
      for (int f = 0; f < ns; ++f) local(s_local + e, s_local + f) += Hss(e, f);
    }
  }
  int k = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b <= a; ++b, ++k) values[k] += local(a, b);
  }
}

}  // namespace rlc
