#include "models/autodiff.h"

namespace rlc {

VectorX<AD1> SeedAD1(const Eigen::VectorXd& values) {
  const Eigen::Index n = values.size();
  VectorX<AD1> out(n);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = AD1(values[i], n, i);
  return out;
}

VectorX<AD2> SeedAD2(const Eigen::VectorXd& values) {
  const Eigen::Index n = values.size();
  VectorX<AD2> out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    VectorX<AD1> outer(n);
    for (Eigen::Index j = 0; j < n; ++j) {
      outer[j] = AD1(i == j ? 1.0 : 0.0, Eigen::VectorXd::Zero(n));
    }
    out[i] = AD2(AD1(values[i], n, i), outer);
  }
  return out;
}

Eigen::MatrixXd JacobianOf(const VectorX<AD1>& y, int num_variables) {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(y.size(), num_variables);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    // A constant output carries an empty derivative vector.
    if (y[i].derivatives().size() == num_variables) jac.row(i) = y[i].derivatives().transpose();
  }
  return jac;
}

SecondOrder SecondOrderOf(const AD2& y, int num_variables) {
  SecondOrder out{y.value().value(), Eigen::VectorXd::Zero(num_variables),
                  Eigen::MatrixXd::Zero(num_variables, num_variables)};
  if (y.value().derivatives().size() == num_variables) out.gradient = y.value().derivatives();
  if (y.derivatives().size() == num_variables) {
    for (int j = 0; j < num_variables; ++j) {
      const AD1& dj = y.derivatives()[j];
      if (dj.derivatives().size() == num_variables) out.hessian.row(j) = dj.derivatives().transpose();
    }
  }
  return out;
}

}  // namespace rlc
