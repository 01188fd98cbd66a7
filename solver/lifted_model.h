#pragma once
// Model functions evaluated at points whose coordinates are AD1 in an NLP block's local variables.
// The model supplies first and second derivatives with respect to z = [x; u] at the plain values;
// the chain rule lifts them, so a block gets f and A = df/dx (and the guard, reset and phase, with
// their Jacobians) as AD1 values whose derivatives are with respect to its own variables. This is
// how the Riccati defects, which contain A and B, get exact Jacobians from second derivatives of f.

#include "models/hybrid_model.h"

namespace rlc {

struct Lifted {
  VectorX<AD1> value;
  MatrixX<AD1> jacobian;  // d value / d z, present when asked for
};

Lifted LiftFlow(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                int num_local, bool with_jacobian);
Lifted LiftGuard(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                 double terrain, int num_local, bool with_jacobian);
Lifted LiftReset(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                 int num_local, bool with_jacobian);
Lifted LiftPhase(const HybridModel& model, const VectorX<AD1>& x, int num_local, bool with_jacobian);

// A constant AD1 with a zero derivative vector of `num_local` entries.
inline AD1 Constant(double value, int num_local) {
  return AD1(value, Eigen::VectorXd::Zero(num_local));
}
MatrixX<AD1> Constant(const Eigen::MatrixXd& value, int num_local);

// Symmetric matrices as their upper triangles, row by row: (0,0), (0,1), ..., (1,1), ...
inline int SymmetricSize(int n) { return n * (n + 1) / 2; }
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> UnpackSymmetric(const VectorX<T>& upper, int n) {
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> S(n, n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      S(i, j) = upper[k];
      S(j, i) = upper[k];
      ++k;
    }
  }
  return S;
}
template <typename Derived>
VectorX<typename Derived::Scalar> PackUpper(const Eigen::MatrixBase<Derived>& S) {
  const int n = static_cast<int>(S.rows());
  VectorX<typename Derived::Scalar> out(SymmetricSize(n));
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) out[k++] = S(i, j);
  }
  return out;
}

// Plain values of AD1 containers.
Eigen::VectorXd Values(const VectorX<AD1>& v);

}  // namespace rlc
