#pragma once
// The flow at one collocation point, shared by the blocks of the segments that meet there: a knot
// z = (x_k, u_k) or a segment's midpoint z = (x_m, (u_i + u_i+1) / 2). Where the cost-to-go is
// collocated the point also holds the Riccati rate
//   R(S, z) = -(A'S + SA - S G S + Q),  A = df/dx, B = df/du, G = B R^-1 B',
// with its derivatives in S and z. Blocks push the weights of their Lagrangian terms
// (<m, f> and <M, R>) and the point adds the exact Hessian of those terms in (z, S), using the
// model's third derivatives through HybridModel::FlowCurvature.

#include <vector>

#include <Eigen/Dense>

#include "models/hybrid_model.h"
#include "solver/nlp.h"

namespace rlc {

// Symmetric matrices as their upper triangles, row by row: (0,0), (0,1), ..., (1,1), ...
inline int SymmetricSize(int n) { return n * (n + 1) / 2; }
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> UnpackSymmetric(const Eigen::Matrix<T, Eigen::Dynamic, 1>& upper,
                                                                 int n) {
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> S(n, n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j, ++k) {
      S(i, j) = upper[k];
      S(j, i) = upper[k];
    }
  }
  return S;
}
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, 1> PackUpper(const Eigen::MatrixBase<Derived>& S) {
  const int n = static_cast<int>(S.rows());
  Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, 1> out(SymmetricSize(n));
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) out[k++] = S(i, j);
  }
  return out;
}
// The symmetric matrix M with <M, X> = w . PackUpper(X) for every symmetric X (the weights of
// packed rows as a matrix: off-diagonal weights are split between the two entries).
Eigen::MatrixXd WeightMatrixOfPacked(const Eigen::VectorXd& w, int n);
// <E_e, Z> for the symmetric unit E_e of packed entry e: Z_aa, or 2 Z_ab off the diagonal.
Eigen::VectorXd PackedInnerProducts(const Eigen::MatrixXd& Z);
// The packed entries (c, d) of S that entry (a, b) of the Riccati rate depends on ({c, d} meets
// {a, b}), per packed entry.
const std::vector<std::vector<int>>& RatePatternInS(int n);

struct LqrWeights;

class CollocationPoint final : public SharedTerm {
 public:
  // `inputs`: one group (a knot's input) or two, averaged (a midpoint's). `cost_to_go`: the
  // point's S (packed), or empty where S is not collocated (then `lqr` may be null).
  CollocationPoint(const HybridModel& model, const LqrWeights* lqr, VariableGroup state,
                   std::vector<VariableGroup> inputs, VariableGroup cost_to_go);

  void Update(const double* x) override;
  void ClearWeights() override;
  std::vector<SparseEntry> HessianPattern() const override;
  void AddHessian(double* values) const override;

  bool has_cost_to_go() const { return !cost_to_go_.empty(); }
  // After Update: the flow and its Jacobian in z = [x; u].
  const Eigen::VectorXd& f() const { return f_; }
  const Eigen::MatrixXd& jacobian() const { return jacobian_; }
  // After Update, with a cost-to-go: R (packed) and its derivatives (ns x ns in packed S, ns x nz).
  const Eigen::VectorXd& rate() const { return rate_; }
  const Eigen::MatrixXd& rate_by_cost_to_go() const { return rate_by_s_; }
  const Eigen::MatrixXd& rate_by_z() const { return rate_by_z_; }

  // The Lagrangian terms whose Hessian the point adds: <m, f> and <w, R> (w: packed row weights).
  void AddFlowWeight(const Eigen::VectorXd& m) { flow_weight_ += m; }
  void AddRateWeight(const Eigen::VectorXd& w) { rate_weight_ += w; }

  // Where z's entries live among the variables: per entry of z, (variable, coefficient) pairs.
  struct Term {
    int variable;
    double coefficient;
  };
  const std::vector<std::vector<Term>>& z_map() const { return z_map_; }
  const VariableGroup& cost_to_go() const { return cost_to_go_; }

 private:
  const HybridModel& model_;
  const LqrWeights* lqr_;
  Eigen::MatrixXd R_inverse_;
  VariableGroup cost_to_go_;
  std::vector<std::vector<Term>> z_map_;
  std::vector<int> hessian_variables_;  // z's variables, then S's

  Eigen::VectorXd x_, u_;
  Eigen::MatrixXd S_;
  Eigen::VectorXd f_;
  Eigen::MatrixXd jacobian_;
  std::vector<Eigen::MatrixXd> hessian_;
  Eigen::VectorXd rate_;
  Eigen::MatrixXd rate_by_s_, rate_by_z_;

  Eigen::VectorXd flow_weight_, rate_weight_;
};

}  // namespace rlc
