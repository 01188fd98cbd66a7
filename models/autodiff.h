#pragma once
// Derivatives of a model's vector functions y(z), z = [x; u], by forward-mode automatic
// differentiation with Jets (models/jet.h): order 1 (Jacobian), 2 (Hessians) and 3 (the Hessians'
// derivatives, by symmetric jets, models/symmetric_jet.h), and the curvature of a weighted
// Jacobian, which the exact Hessian of the Riccati constraints needs.
//
// A function is given as a generic callable fn(const VectorX<T>& z) -> VectorX<T>, instantiated
// for the Jet types of capacity Cap (Cap >= z.size()).

#include <algorithm>
#include <vector>

#include <Eigen/Dense>

#include "models/jet.h"
#include "models/symmetric_jet.h"

namespace rlc {

template <typename T>
using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using MatrixX = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// A constant of scalar type T (kept for templated model code written against "a constant like
// this variable"; with Jets every constant mixes with every variable).
template <typename T>
T ConstantLike(double value, const T& /*like*/) {
  return T(value);
}

// A vector function y(z) with its derivatives at one point.
struct Derivatives {
  Eigen::VectorXd value;
  Eigen::MatrixXd jacobian;              // rows: outputs, columns: z
  std::vector<Eigen::MatrixXd> hessian;  // hessian[i](a, b) = d^2 y_i / dz_a dz_b; order >= 2
  // third[i][c](a, b) = d^3 y_i / dz_c dz_a dz_b; order 3.
  std::vector<std::vector<Eigen::MatrixXd>> third;
};

namespace autodiff_detail {

template <int Cap>
VectorX<Jet1<Cap>> Seed1(const Eigen::VectorXd& z) {
  const int n = static_cast<int>(z.size());
  VectorX<Jet1<Cap>> out(n);
  for (int i = 0; i < n; ++i) out[i] = Jet1<Cap>(z[i], n, i);
  return out;
}

template <int Cap>
Jet2<Cap> Seed2(double value, int n, int i) {
  Jet2<Cap> out(Jet1<Cap>(value, n, i));
  out.n = n;
  for (int k = 0; k < n; ++k) out.d[k] = Jet1<Cap>(k == i ? 1.0 : 0.0);
  return out;
}

template <int Cap>
VectorX<Jet2<Cap>> Seed2(const Eigen::VectorXd& z) {
  const int n = static_cast<int>(z.size());
  VectorX<Jet2<Cap>> out(n);
  for (int i = 0; i < n; ++i) out[i] = Seed2<Cap>(z[i], n, i);
  return out;
}

template <int Cap>
VectorX<SymmetricJet3<Cap>> SeedSymmetric3(const Eigen::VectorXd& z) {
  const int n = static_cast<int>(z.size());
  VectorX<SymmetricJet3<Cap>> out(n);
  for (int i = 0; i < n; ++i) out[i] = SymmetricJet3<Cap>(z[i], n, i);
  return out;
}

template <int Cap>
void Read1(const Jet1<Cap>& y, int n, double* value, double* gradient /* n, or null */) {
  *value = y.v;
  if (!gradient) return;
  for (int k = 0; k < n; ++k) gradient[k] = k < y.n ? y.d[k] : 0.0;
}

// The Hessian part of a second-order jet into h (n x n).
template <int Cap>
void ReadHessian(const Jet2<Cap>& y, int n, Eigen::MatrixXd* h) {
  h->setZero(n, n);
  for (int a = 0; a < y.n; ++a) {
    const Jet1<Cap>& row = y.d[a];
    for (int b = 0; b < row.n; ++b) (*h)(a, b) = row.d[b];
  }
}

}  // namespace autodiff_detail

// y and its derivatives up to `order` (1, 2 or 3) at z.
template <int Cap, typename Fn>
Derivatives Differentiate(const Eigen::VectorXd& z, int order, const Fn& fn) {
  using namespace autodiff_detail;
  const int n = static_cast<int>(z.size());
  eigen_assert(n <= Cap && order >= 1 && order <= 3);
  Derivatives out;
  if (order == 1) {
    const VectorX<Jet1<Cap>> y = fn(Seed1<Cap>(z));
    out.value.resize(y.size());
    out.jacobian.resize(y.size(), n);
    Eigen::VectorXd gradient(n);
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      Read1<Cap>(y[i], n, &out.value[i], gradient.data());
      out.jacobian.row(i) = gradient.transpose();
    }
    return out;
  }
  const auto read2 = [&](const VectorX<Jet2<Cap>>& y) {
    out.value.resize(y.size());
    out.jacobian.resize(y.size(), n);
    out.hessian.resize(y.size());
    Eigen::VectorXd gradient(n);
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      Read1<Cap>(y[i].v, n, &out.value[i], gradient.data());
      out.jacobian.row(i) = gradient.transpose();
      ReadHessian<Cap>(y[i], n, &out.hessian[i]);
    }
  };
  if (order == 2) {
    read2(fn(Seed2<Cap>(z)));
    return out;
  }
  // Third order: one pass of symmetric jets (every partial once) instead of n passes of nested
  // jets along one direction each.
  using J = SymmetricJet3<Cap>;
  const VectorX<J> y = fn(SeedSymmetric3<Cap>(z));
  out.value.resize(y.size());
  out.jacobian.resize(y.size(), n);
  out.hessian.assign(y.size(), Eigen::MatrixXd(n, n));
  out.third.assign(y.size(), std::vector<Eigen::MatrixXd>(n, Eigen::MatrixXd(n, n)));
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const J yi = y[i].Widened(n);  // a constant output has no partials stored
    out.value[i] = yi.v;
    for (int a = 0; a < n; ++a) out.jacobian(i, a) = yi.g[a];
    for (int b = 0; b < n; ++b) {
      for (int a = 0; a <= b; ++a) out.hessian[i](a, b) = out.hessian[i](b, a) = yi.h[J::SecondIndex(a, b)];
    }
    // d^3 y_i / dz_a dz_b dz_c, stored once per sorted triple a <= b <= c, into every ordering.
    for (int c = 0; c < n; ++c) {
      for (int b = 0; b <= c; ++b) {
        for (int a = 0; a <= b; ++a) {
          const double t = yi.t[J::ThirdIndex(a, b, c)];
          out.third[i][a](b, c) = out.third[i][a](c, b) = t;
          out.third[i][b](a, c) = out.third[i][b](c, a) = t;
          out.third[i][c](a, b) = out.third[i][c](b, a) = t;
        }
      }
    }
  }
  return out;
}

// The Hessian in z of <m, y(z)> + <K, dy/dz(z)>, i.e. of sum_i m_i y_i + sum_ic K_ic dy_i/dz_c
// (m: one weight per output, K: outputs x z), from one pass of third-order symmetric jets
// (models/symmetric_jet.h); with K zero, from second-order jets alone.
template <int Cap, typename Fn>
Eigen::MatrixXd WeightedCurvature(const Eigen::VectorXd& z, const Eigen::VectorXd& m,
                                  const Eigen::MatrixXd& K, const Fn& fn) {
  using namespace autodiff_detail;
  using J = SymmetricJet3<Cap>;
  const int n = static_cast<int>(z.size());
  Eigen::MatrixXd total = Eigen::MatrixXd::Zero(n, n);
  if (K.isZero(0.0)) {
    const VectorX<Jet2<Cap>> y = fn(Seed2<Cap>(z));
    Jet2<Cap> weighted(0.0);
    for (Eigen::Index i = 0; i < y.size(); ++i) weighted = weighted + y[i] * m[i];
    ReadHessian<Cap>(weighted, n, &total);
    return total;
  }
  const VectorX<J> y = fn(SeedSymmetric3<Cap>(z));
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (y[i].n == 0) continue;  // a constant output
    const J yi = y[i].Widened(n);
    for (int b = 0; b < n; ++b) {
      for (int a = 0; a <= b; ++a) {
        double sum = m[i] * yi.h[J::SecondIndex(a, b)];
        // d^3 y_i / dz_c dz_a dz_b, its indices sorted.
        for (int c = 0; c < n; ++c) {
          if (K(i, c) == 0.0) continue;
          const int lo = std::min(a, c), hi = std::max(b, c), mid = a + b + c - lo - hi;
          sum += K(i, c) * yi.t[J::ThirdIndex(lo, mid, hi)];
        }
        total(a, b) += sum;
        if (a != b) total(b, a) += sum;
      }
    }
  }
  return total;
}

}  // namespace rlc
