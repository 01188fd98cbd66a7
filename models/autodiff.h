#pragma once
// Scalar types for automatic differentiation (Eigen's AutoDiffScalar, nested for second order)
// and the small helpers that seed and read them. Every model is written once, templated on the
// scalar, and instantiated for these three types.

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace rlc {

template <typename T>
using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using MatrixX = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// First order: value and gradient.
using AD1 = Eigen::AutoDiffScalar<Eigen::VectorXd>;
// Second order: an AutoDiffScalar whose value and gradient entries are themselves AD1.
using AD2 = Eigen::AutoDiffScalar<VectorX<AD1>>;

// The plain value of any of the three scalar types.
inline double ValueOf(double x) { return x; }
inline double ValueOf(const AD1& x) { return x.value(); }
inline double ValueOf(const AD2& x) { return x.value().value(); }

template <typename T>
Eigen::VectorXd ValuesOf(const VectorX<T>& v) {
  Eigen::VectorXd out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = ValueOf(v[i]);
  return out;
}

// A constant of scalar type T whose derivative vectors have the sizes of `like`'s. Eigen's
// AutoDiffScalar asserts (and in release builds reads out of bounds) when a constant with empty
// derivatives meets a variable in a sum or product, so models build constants with this.
inline double ConstantLike(double value, double /*like*/) { return value; }
inline AD1 ConstantLike(double value, const AD1& like) {
  return AD1(value, Eigen::VectorXd::Zero(like.derivatives().size()));
}
inline AD2 ConstantLike(double value, const AD2& like) {
  VectorX<AD1> derivatives(like.derivatives().size());
  for (Eigen::Index i = 0; i < derivatives.size(); ++i) {
    derivatives[i] = ConstantLike(0.0, like.value());
  }
  return AD2(ConstantLike(value, like.value()), derivatives);
}

// Seeds `values` as the independent variables of a first-order AD evaluation.
VectorX<AD1> SeedAD1(const Eigen::VectorXd& values);
// Seeds `values` for second order: both levels differentiate with respect to the same variables.
VectorX<AD2> SeedAD2(const Eigen::VectorXd& values);

// Jacobian of an AD1 vector (rows: outputs, columns: the seeded variables).
Eigen::MatrixXd JacobianOf(const VectorX<AD1>& y, int num_variables);

// Value, gradient and Hessian of one AD2 scalar.
struct SecondOrder {
  double value;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd hessian;
};
SecondOrder SecondOrderOf(const AD2& y, int num_variables);

}  // namespace rlc
