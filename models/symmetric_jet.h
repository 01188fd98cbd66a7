#pragma once
// Third-order forward-mode differentiation in one pass: a SymmetricJet3 holds a value and its
// first, second and third partial derivatives with respect to n seeded variables (n <= Cap), each
// symmetric set stored once (a <= b, a <= b <= c). The nested Jet3 of models/jet.h carries the
// third derivatives along one direction per pass and every mixed partial in both orders, so the
// exact Hessian's curvature (WeightedCurvature) and the third derivatives of Differentiate needed n
// passes that each redid the second order; this type needs one, with about a sixth of the
// arithmetic for the compass gait's five variables.
//
// Entries are ordered by their largest index (h(a, b) at b (b + 1) / 2 + a, t(a, b, c) at
// c (c + 1) (c + 2) / 6 + b (b + 1) / 2 + a), so that those of the first n variables come first
// whatever the capacity. A constant has n = 0; operands of different n mix as if the missing
// partials were zero.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "models/jet.h"

namespace rlc {

template <int Cap>
class SymmetricJet3 {
 public:
  static constexpr int kCapacity = Cap;
  static constexpr int kSecond = Cap * (Cap + 1) / 2;
  static constexpr int kThird = Cap * (Cap + 1) * (Cap + 2) / 6;
  static constexpr int SecondCount(int n) { return n * (n + 1) / 2; }
  static constexpr int ThirdCount(int n) { return n * (n + 1) * (n + 2) / 6; }
  static constexpr int SecondIndex(int a, int b) { return b * (b + 1) / 2 + a; }  // a <= b
  static constexpr int ThirdIndex(int a, int b, int c) {                           // a <= b <= c
    return ThirdCount(c) + SecondIndex(a, b);
  }

  SymmetricJet3() : v(0.0), n(0) {}
  SymmetricJet3(double value) : v(value), n(0) {}  // NOLINT(google-explicit-constructor): constants mix in
  // Variable k of n.
  SymmetricJet3(double value, int num_variables, int k) : v(value), n(num_variables) {
    for (int i = 0; i < n; ++i) g[i] = i == k ? 1.0 : 0.0;
    std::fill(h.begin(), h.begin() + SecondCount(n), 0.0);
    std::fill(t.begin(), t.begin() + ThirdCount(n), 0.0);
  }
  SymmetricJet3(const SymmetricJet3& o) : v(o.v), n(o.n) { CopyPartials(o); }
  SymmetricJet3& operator=(const SymmetricJet3& o) {
    v = o.v;
    n = o.n;
    CopyPartials(o);
    return *this;
  }

  double v;
  int n;
  std::array<double, Cap> g;      // g[a] = dv / dz_a
  std::array<double, kSecond> h;  // h[SecondIndex(a, b)] = d^2 v / dz_a dz_b
  std::array<double, kThird> t;   // t[ThirdIndex(a, b, c)] = d^3 v / dz_a dz_b dz_c

  // The partials as those of n variables, zeros where this has fewer.
  SymmetricJet3 Widened(int to) const {
    SymmetricJet3 r = *this;
    if (to <= n) return r;
    for (int i = n; i < to; ++i) r.g[i] = 0.0;
    std::fill(r.h.begin() + SecondCount(n), r.h.begin() + SecondCount(to), 0.0);
    std::fill(r.t.begin() + ThirdCount(n), r.t.begin() + ThirdCount(to), 0.0);
    r.n = to;
    return r;
  }

  SymmetricJet3& operator+=(const SymmetricJet3& b) { return *this = *this + b; }
  SymmetricJet3& operator-=(const SymmetricJet3& b) { return *this = *this - b; }
  SymmetricJet3& operator*=(const SymmetricJet3& b) { return *this = *this * b; }
  SymmetricJet3& operator/=(const SymmetricJet3& b) { return *this = *this / b; }
  SymmetricJet3& operator+=(double b) {
    v += b;
    return *this;
  }
  SymmetricJet3& operator-=(double b) {
    v -= b;
    return *this;
  }
  SymmetricJet3& operator*=(double b) {
    v *= b;
    for (int i = 0; i < n; ++i) g[i] *= b;
    for (int i = 0; i < SecondCount(n); ++i) h[i] *= b;
    for (int i = 0; i < ThirdCount(n); ++i) t[i] *= b;
    return *this;
  }
  SymmetricJet3& operator/=(double b) { return *this *= 1.0 / b; }

 private:
  void CopyPartials(const SymmetricJet3& o) {
    std::copy(o.g.begin(), o.g.begin() + n, g.begin());
    std::copy(o.h.begin(), o.h.begin() + SecondCount(n), h.begin());
    std::copy(o.t.begin(), o.t.begin() + ThirdCount(n), t.begin());
  }
};

// Model code that iterates once per derivative order (the SLIP's implicit stance time) reads it here.
template <int Cap>
struct JetOrder<SymmetricJet3<Cap>> {
  static constexpr int value = 3;
};

template <int Cap>
double ValueOf(const SymmetricJet3<Cap>& x) {
  return x.v;
}

namespace symmetric_jet_detail {

// r = sa * a + sb * b, partials and value, over the larger n.
template <int Cap>
SymmetricJet3<Cap> Linear(double sa, const SymmetricJet3<Cap>& a, double sb, const SymmetricJet3<Cap>& b) {
  using J = SymmetricJet3<Cap>;
  if (a.n != b.n) {
    const int n = std::max(a.n, b.n);
    return Linear(sa, a.Widened(n), sb, b.Widened(n));
  }
  J r(sa * a.v + sb * b.v);
  const int n = a.n;
  r.n = n;
  for (int i = 0; i < n; ++i) r.g[i] = sa * a.g[i] + sb * b.g[i];
  for (int i = 0; i < J::SecondCount(n); ++i) r.h[i] = sa * a.h[i] + sb * b.h[i];
  for (int i = 0; i < J::ThirdCount(n); ++i) r.t[i] = sa * a.t[i] + sb * b.t[i];
  return r;
}

// phi(a) from phi's derivatives d1, d2, d3 at a.v (Faa di Bruno to third order).
template <int Cap>
SymmetricJet3<Cap> Chain(const SymmetricJet3<Cap>& a, double value, double d1, double d2, double d3) {
  using J = SymmetricJet3<Cap>;
  J r(value);
  const int n = a.n;
  r.n = n;
  for (int i = 0; i < n; ++i) r.g[i] = d1 * a.g[i];
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x <= y; ++x) {
      const int xy = J::SecondIndex(x, y);
      r.h[xy] = d1 * a.h[xy] + d2 * a.g[x] * a.g[y];
    }
  }
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y <= z; ++y) {
      const double hyz = a.h[J::SecondIndex(y, z)], gy = a.g[y], gz = a.g[z];
      for (int x = 0; x <= y; ++x) {
        const int xyz = J::ThirdIndex(x, y, z);
        const double gx = a.g[x];
        r.t[xyz] = d1 * a.t[xyz] +
                   d2 * (a.h[J::SecondIndex(x, y)] * gz + a.h[J::SecondIndex(x, z)] * gy + hyz * gx) +
                   d3 * gx * gy * gz;
      }
    }
  }
  return r;
}

}  // namespace symmetric_jet_detail

template <int Cap>
SymmetricJet3<Cap> operator+(const SymmetricJet3<Cap>& a, const SymmetricJet3<Cap>& b) {
  return symmetric_jet_detail::Linear(1.0, a, 1.0, b);
}
template <int Cap>
SymmetricJet3<Cap> operator-(const SymmetricJet3<Cap>& a, const SymmetricJet3<Cap>& b) {
  return symmetric_jet_detail::Linear(1.0, a, -1.0, b);
}
template <int Cap>
SymmetricJet3<Cap> operator-(const SymmetricJet3<Cap>& a) {
  SymmetricJet3<Cap> r = a;
  r *= -1.0;
  return r;
}
template <int Cap>
SymmetricJet3<Cap> operator+(const SymmetricJet3<Cap>& a) {
  return a;
}
// Leibniz: each partial of a b is the sum over the splits of its variables between a and b.
template <int Cap>
SymmetricJet3<Cap> operator*(const SymmetricJet3<Cap>& a, const SymmetricJet3<Cap>& b) {
  using J = SymmetricJet3<Cap>;
  if (a.n == 0) return b * a.v;
  if (b.n == 0) return a * b.v;
  if (a.n != b.n) {
    const int n = std::max(a.n, b.n);
    return a.Widened(n) * b.Widened(n);
  }
  J r(a.v * b.v);
  const int n = a.n;
  r.n = n;
  for (int i = 0; i < n; ++i) r.g[i] = a.g[i] * b.v + a.v * b.g[i];
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x <= y; ++x) {
      const int xy = J::SecondIndex(x, y);
      r.h[xy] = a.h[xy] * b.v + a.v * b.h[xy] + a.g[x] * b.g[y] + a.g[y] * b.g[x];
    }
  }
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y <= z; ++y) {
      const int yz = J::SecondIndex(y, z);
      for (int x = 0; x <= y; ++x) {
        const int xyz = J::ThirdIndex(x, y, z), xy = J::SecondIndex(x, y), xz = J::SecondIndex(x, z);
        r.t[xyz] = a.t[xyz] * b.v + a.v * b.t[xyz] + a.h[xy] * b.g[z] + a.h[xz] * b.g[y] + a.h[yz] * b.g[x] +
                   a.g[x] * b.h[yz] + a.g[y] * b.h[xz] + a.g[z] * b.h[xy];
      }
    }
  }
  return r;
}
template <int Cap>
SymmetricJet3<Cap> Reciprocal(const SymmetricJet3<Cap>& a) {
  const double r = 1.0 / a.v, r2 = r * r;
  return symmetric_jet_detail::Chain(a, r, -r2, 2.0 * r2 * r, -6.0 * r2 * r2);
}
template <int Cap>
SymmetricJet3<Cap> operator/(const SymmetricJet3<Cap>& a, const SymmetricJet3<Cap>& b) {
  if (b.n == 0) return a * (1.0 / b.v);
  return a * Reciprocal(b);
}

template <int Cap>
SymmetricJet3<Cap> operator+(const SymmetricJet3<Cap>& a, double b) {
  SymmetricJet3<Cap> r = a;
  r.v += b;
  return r;
}
template <int Cap>
SymmetricJet3<Cap> operator+(double a, const SymmetricJet3<Cap>& b) {
  return b + a;
}
template <int Cap>
SymmetricJet3<Cap> operator-(const SymmetricJet3<Cap>& a, double b) {
  SymmetricJet3<Cap> r = a;
  r.v -= b;
  return r;
}
template <int Cap>
SymmetricJet3<Cap> operator-(double a, const SymmetricJet3<Cap>& b) {
  SymmetricJet3<Cap> r = -b;
  r.v += a;
  return r;
}
template <int Cap>
SymmetricJet3<Cap> operator*(const SymmetricJet3<Cap>& a, double b) {
  SymmetricJet3<Cap> r = a;
  r *= b;
  return r;
}
template <int Cap>
SymmetricJet3<Cap> operator*(double a, const SymmetricJet3<Cap>& b) {
  return b * a;
}
template <int Cap>
SymmetricJet3<Cap> operator/(const SymmetricJet3<Cap>& a, double b) {
  return a * (1.0 / b);
}
template <int Cap>
SymmetricJet3<Cap> operator/(double a, const SymmetricJet3<Cap>& b) {
  return Reciprocal(b) * a;
}

#define RLC_SYMMETRIC_JET_COMPARISON(op)                                                  \
  template <int Cap>                                                                      \
  bool operator op(const SymmetricJet3<Cap>& a, const SymmetricJet3<Cap>& b) {            \
    return a.v op b.v;                                                                    \
  }                                                                                       \
  template <int Cap>                                                                      \
  bool operator op(const SymmetricJet3<Cap>& a, double b) {                               \
    return a.v op b;                                                                      \
  }                                                                                       \
  template <int Cap>                                                                      \
  bool operator op(double a, const SymmetricJet3<Cap>& b) {                               \
    return a op b.v;                                                                      \
  }
RLC_SYMMETRIC_JET_COMPARISON(<)
RLC_SYMMETRIC_JET_COMPARISON(>)
RLC_SYMMETRIC_JET_COMPARISON(<=)
RLC_SYMMETRIC_JET_COMPARISON(>=)
RLC_SYMMETRIC_JET_COMPARISON(==)
RLC_SYMMETRIC_JET_COMPARISON(!=)
#undef RLC_SYMMETRIC_JET_COMPARISON

// Elementary functions, with their first three derivatives.
template <int Cap>
SymmetricJet3<Cap> sin(const SymmetricJet3<Cap>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return symmetric_jet_detail::Chain(a, s, c, -s, -c);
}
template <int Cap>
SymmetricJet3<Cap> cos(const SymmetricJet3<Cap>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return symmetric_jet_detail::Chain(a, c, -s, -c, s);
}
template <int Cap>
SymmetricJet3<Cap> tan(const SymmetricJet3<Cap>& a) {
  const double t = std::tan(a.v), d1 = 1.0 + t * t;
  return symmetric_jet_detail::Chain(a, t, d1, 2.0 * t * d1, 2.0 * d1 * (1.0 + 3.0 * t * t));
}
template <int Cap>
SymmetricJet3<Cap> sqrt(const SymmetricJet3<Cap>& a) {
  const double r = std::sqrt(a.v), d1 = 0.5 / r, d2 = -0.5 * d1 / a.v;
  return symmetric_jet_detail::Chain(a, r, d1, d2, -1.5 * d2 / a.v);
}
template <int Cap>
SymmetricJet3<Cap> exp(const SymmetricJet3<Cap>& a) {
  const double e = std::exp(a.v);
  return symmetric_jet_detail::Chain(a, e, e, e, e);
}
template <int Cap>
SymmetricJet3<Cap> log(const SymmetricJet3<Cap>& a) {
  const double r = 1.0 / a.v;
  return symmetric_jet_detail::Chain(a, std::log(a.v), r, -r * r, 2.0 * r * r * r);
}
template <int Cap>
SymmetricJet3<Cap> pow(const SymmetricJet3<Cap>& a, double p) {
  return symmetric_jet_detail::Chain(a, std::pow(a.v, p), p * std::pow(a.v, p - 1.0),
                                     p * (p - 1.0) * std::pow(a.v, p - 2.0),
                                     p * (p - 1.0) * (p - 2.0) * std::pow(a.v, p - 3.0));
}
template <int Cap>
SymmetricJet3<Cap> atan(const SymmetricJet3<Cap>& a) {
  const double x = a.v, q = 1.0 / (1.0 + x * x);
  return symmetric_jet_detail::Chain(a, std::atan(x), q, -2.0 * x * q * q, (6.0 * x * x - 2.0) * q * q * q);
}
template <int Cap>
SymmetricJet3<Cap> asin(const SymmetricJet3<Cap>& a) {
  const double x = a.v, w = 1.0 / (1.0 - x * x), d1 = std::sqrt(w);
  return symmetric_jet_detail::Chain(a, std::asin(x), d1, x * d1 * w, (1.0 + 2.0 * x * x) * d1 * w * w);
}
template <int Cap>
SymmetricJet3<Cap> acos(const SymmetricJet3<Cap>& a) {
  const double x = a.v, w = 1.0 / (1.0 - x * x), d1 = std::sqrt(w);
  return symmetric_jet_detail::Chain(a, std::acos(x), -d1, -x * d1 * w, -(1.0 + 2.0 * x * x) * d1 * w * w);
}
template <int Cap>
SymmetricJet3<Cap> abs(const SymmetricJet3<Cap>& a) {
  return a.v < 0.0 ? -a : a;
}

}  // namespace rlc

namespace Eigen {

template <int Cap>
struct NumTraits<rlc::SymmetricJet3<Cap>> : GenericNumTraits<double> {
  using Real = rlc::SymmetricJet3<Cap>;
  using NonInteger = rlc::SymmetricJet3<Cap>;
  using Nested = rlc::SymmetricJet3<Cap>;
  using Literal = rlc::SymmetricJet3<Cap>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 3,
    MulCost = 3,
  };
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real dummy_precision() { return Real(1e-12); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(std::numeric_limits<double>::lowest()); }
  static int digits10() { return std::numeric_limits<double>::digits10; }
};

template <int Cap, typename BinaryOp>
struct ScalarBinaryOpTraits<rlc::SymmetricJet3<Cap>, double, BinaryOp> {
  using ReturnType = rlc::SymmetricJet3<Cap>;
};
template <int Cap, typename BinaryOp>
struct ScalarBinaryOpTraits<double, rlc::SymmetricJet3<Cap>, BinaryOp> {
  using ReturnType = rlc::SymmetricJet3<Cap>;
};

}  // namespace Eigen
