#pragma once
// Forward-mode automatic differentiation: a Jet holds a value and the partial derivatives of it
// with respect to n seeded variables (n <= Cap, fixed storage, no heap). Jets nest: a Jet whose
// value and partials are themselves Jets carries second derivatives, and one more level (with a
// single direction) carries third derivatives along that direction.
//
// A constant has n = 0; operations combine operands of different n by treating missing partials
// as zero, so constants and variables mix freely (the trap of Eigen's AutoDiffScalar, whose empty
// derivative vectors meet sized ones, does not exist here). Copies move only the n partials in use,
// or all of a small first-order jet's storage (kCopiesWhole).
//
// Models are written once, templated on the scalar, and instantiated for double and these types.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

namespace rlc {

template <typename S, int Cap>
class Jet {
 public:
  using Scalar = S;
  static constexpr int kCapacity = Cap;

  // Small first-order jets copy their whole storage: a copy of n doubles was a call to memmove,
  // which took a fifth of the SLIP's stance-time search (Jet<double, 1>). Their unused partials
  // are kept zero, so that the copy reads no indeterminate value.
  static constexpr bool kCopiesWhole = std::is_same_v<S, double> && Cap <= 8;

  Jet() : v(), n(0) { ZeroUnused(); }
  // A constant.
  Jet(double value) : v(value), n(0) { ZeroUnused(); }  // NOLINT(google-explicit-constructor): constants mix in
  template <typename U = S, typename = std::enable_if_t<!std::is_same_v<U, double>>>
  explicit Jet(const S& value) : v(value), n(0) {}
  // Variable k of n: value `value`, partial 1 along k.
  Jet(const S& value, int num_variables, int k) : v(value), n(num_variables) {
    ZeroUnused();
    for (int i = 0; i < n; ++i) d[i] = S(i == k ? 1.0 : 0.0);
  }
  Jet(const Jet& other) : v(other.v), n(other.n) { CopyPartials(other); }
  Jet& operator=(const Jet& other) {
    v = other.v;
    n = other.n;
    CopyPartials(other);
    return *this;
  }

  S v;                   // value
  int n;                 // partials in use
  std::array<S, Cap> d;  // d[0..n): partial derivatives

  Jet& operator+=(const Jet& b) { return *this = *this + b; }
  Jet& operator-=(const Jet& b) { return *this = *this - b; }
  Jet& operator*=(const Jet& b) { return *this = *this * b; }
  Jet& operator/=(const Jet& b) { return *this = *this / b; }
  Jet& operator+=(double b) {
    v += b;
    return *this;
  }
  Jet& operator-=(double b) {
    v -= b;
    return *this;
  }
  Jet& operator*=(double b) {
    v *= b;
    for (int i = 0; i < n; ++i) d[i] *= b;
    return *this;
  }
  Jet& operator/=(double b) { return *this *= 1.0 / b; }

 private:
  void ZeroUnused() {
    if constexpr (kCopiesWhole) d.fill(0.0);
  }
  void CopyPartials(const Jet& other) {
    if constexpr (kCopiesWhole) {
      d = other.d;
    } else {
      std::copy(other.d.begin(), other.d.begin() + n, d.begin());
    }
  }
};

// The plain value of a double or of any Jet.
inline double ValueOf(double x) { return x; }
template <typename S, int Cap>
double ValueOf(const Jet<S, Cap>& x) {
  return ValueOf(x.v);
}

namespace jet_detail {

// r = a.d * sa + b.d * sb over the union of the partials in use (sa, sb: factors of type S).
template <typename S, int Cap, typename FA, typename FB>
void Combine(const Jet<S, Cap>& a, const FA& sa, const Jet<S, Cap>& b, const FB& sb, Jet<S, Cap>* r) {
  const int m = std::min(a.n, b.n);
  r->n = std::max(a.n, b.n);
  for (int i = 0; i < m; ++i) r->d[i] = a.d[i] * sa + b.d[i] * sb;
  for (int i = m; i < a.n; ++i) r->d[i] = a.d[i] * sa;
  for (int i = m; i < b.n; ++i) r->d[i] = b.d[i] * sb;
}

// A unary function with value fv and derivative dv at a.v: the chain rule.
template <typename S, int Cap>
Jet<S, Cap> Chain(const Jet<S, Cap>& a, const S& fv, const S& dv) {
  Jet<S, Cap> r(fv);
  r.n = a.n;
  for (int i = 0; i < a.n; ++i) r.d[i] = a.d[i] * dv;
  return r;
}

}  // namespace jet_detail

template <typename S, int Cap>
Jet<S, Cap> operator+(const Jet<S, Cap>& a, const Jet<S, Cap>& b) {
  Jet<S, Cap> r(a.v + b.v);
  const int m = std::min(a.n, b.n);
  r.n = std::max(a.n, b.n);
  for (int i = 0; i < m; ++i) r.d[i] = a.d[i] + b.d[i];
  for (int i = m; i < a.n; ++i) r.d[i] = a.d[i];
  for (int i = m; i < b.n; ++i) r.d[i] = b.d[i];
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator-(const Jet<S, Cap>& a, const Jet<S, Cap>& b) {
  Jet<S, Cap> r(a.v - b.v);
  const int m = std::min(a.n, b.n);
  r.n = std::max(a.n, b.n);
  for (int i = 0; i < m; ++i) r.d[i] = a.d[i] - b.d[i];
  for (int i = m; i < a.n; ++i) r.d[i] = a.d[i];
  for (int i = m; i < b.n; ++i) r.d[i] = -b.d[i];
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator-(const Jet<S, Cap>& a) {
  Jet<S, Cap> r(-a.v);
  r.n = a.n;
  for (int i = 0; i < a.n; ++i) r.d[i] = -a.d[i];
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator+(const Jet<S, Cap>& a) {
  return a;
}
template <typename S, int Cap>
Jet<S, Cap> operator*(const Jet<S, Cap>& a, const Jet<S, Cap>& b) {
  Jet<S, Cap> r(a.v * b.v);
  jet_detail::Combine(a, b.v, b, a.v, &r);
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator/(const Jet<S, Cap>& a, const Jet<S, Cap>& b) {
  // (a / b)' = (a' - (a / b) b') / b
  const S inverse = S(1.0) / b.v;
  Jet<S, Cap> r(a.v * inverse);
  const S minus_ratio_over_b = -r.v * inverse;
  jet_detail::Combine(a, inverse, b, minus_ratio_over_b, &r);
  return r;
}

// With plain numbers on either side.
template <typename S, int Cap>
Jet<S, Cap> operator+(const Jet<S, Cap>& a, double b) {
  Jet<S, Cap> r = a;
  r.v += b;
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator+(double a, const Jet<S, Cap>& b) {
  return b + a;
}
template <typename S, int Cap>
Jet<S, Cap> operator-(const Jet<S, Cap>& a, double b) {
  Jet<S, Cap> r = a;
  r.v -= b;
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator-(double a, const Jet<S, Cap>& b) {
  Jet<S, Cap> r = -b;
  r.v += a;
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator*(const Jet<S, Cap>& a, double b) {
  Jet<S, Cap> r = a;
  r *= b;
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> operator*(double a, const Jet<S, Cap>& b) {
  return b * a;
}
template <typename S, int Cap>
Jet<S, Cap> operator/(const Jet<S, Cap>& a, double b) {
  return a * (1.0 / b);
}
template <typename S, int Cap>
Jet<S, Cap> operator/(double a, const Jet<S, Cap>& b) {
  return Jet<S, Cap>(a) / b;
}

// Comparisons look at the plain values (branches in models follow the point, not its partials).
#define RLC_JET_COMPARISON(op)                                                                   \
  template <typename S, int Cap>                                                                 \
  bool operator op(const Jet<S, Cap>& a, const Jet<S, Cap>& b) {                                 \
    return ValueOf(a) op ValueOf(b);                                                             \
  }                                                                                              \
  template <typename S, int Cap>                                                                 \
  bool operator op(const Jet<S, Cap>& a, double b) {                                             \
    return ValueOf(a) op b;                                                                      \
  }                                                                                              \
  template <typename S, int Cap>                                                                 \
  bool operator op(double a, const Jet<S, Cap>& b) {                                             \
    return a op ValueOf(b);                                                                      \
  }
RLC_JET_COMPARISON(<)
RLC_JET_COMPARISON(>)
RLC_JET_COMPARISON(<=)
RLC_JET_COMPARISON(>=)
RLC_JET_COMPARISON(==)
RLC_JET_COMPARISON(!=)
#undef RLC_JET_COMPARISON

// Elementary functions (found by argument-dependent lookup from templated model code, beside
// std:: for double).
template <typename S, int Cap>
Jet<S, Cap> sin(const Jet<S, Cap>& a) {
  using std::cos;
  using std::sin;
  return jet_detail::Chain(a, S(sin(a.v)), S(cos(a.v)));
}
template <typename S, int Cap>
Jet<S, Cap> cos(const Jet<S, Cap>& a) {
  using std::cos;
  using std::sin;
  return jet_detail::Chain(a, S(cos(a.v)), S(-sin(a.v)));
}
template <typename S, int Cap>
Jet<S, Cap> tan(const Jet<S, Cap>& a) {
  using std::tan;
  const S t = tan(a.v);
  return jet_detail::Chain(a, t, S(1.0 + t * t));
}
template <typename S, int Cap>
Jet<S, Cap> sqrt(const Jet<S, Cap>& a) {
  using std::sqrt;
  const S r = sqrt(a.v);
  return jet_detail::Chain(a, r, S(0.5 / r));
}
template <typename S, int Cap>
Jet<S, Cap> exp(const Jet<S, Cap>& a) {
  using std::exp;
  const S e = exp(a.v);
  return jet_detail::Chain(a, e, e);
}
template <typename S, int Cap>
Jet<S, Cap> log(const Jet<S, Cap>& a) {
  using std::log;
  return jet_detail::Chain(a, S(log(a.v)), S(1.0 / a.v));
}
template <typename S, int Cap>
Jet<S, Cap> pow(const Jet<S, Cap>& a, double p) {
  using std::pow;
  return jet_detail::Chain(a, S(pow(a.v, p)), S(p * pow(a.v, p - 1.0)));
}
template <typename S, int Cap>
Jet<S, Cap> atan(const Jet<S, Cap>& a) {
  using std::atan;
  return jet_detail::Chain(a, S(atan(a.v)), S(1.0 / (1.0 + a.v * a.v)));
}
template <typename S, int Cap>
Jet<S, Cap> asin(const Jet<S, Cap>& a) {
  using std::asin;
  using std::sqrt;
  return jet_detail::Chain(a, S(asin(a.v)), S(1.0 / sqrt(1.0 - a.v * a.v)));
}
template <typename S, int Cap>
Jet<S, Cap> acos(const Jet<S, Cap>& a) {
  using std::acos;
  using std::sqrt;
  return jet_detail::Chain(a, S(acos(a.v)), S(-1.0 / sqrt(1.0 - a.v * a.v)));
}
template <typename S, int Cap>
Jet<S, Cap> atan2(const Jet<S, Cap>& y, const Jet<S, Cap>& x) {
  using std::atan2;
  // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
  const S inverse = S(1.0) / (x.v * x.v + y.v * y.v);
  Jet<S, Cap> r(S(atan2(y.v, x.v)));
  const S wy = x.v * inverse, wx = -y.v * inverse;
  jet_detail::Combine(y, wy, x, wx, &r);
  return r;
}
template <typename S, int Cap>
Jet<S, Cap> abs(const Jet<S, Cap>& a) {
  return ValueOf(a) < 0.0 ? -a : a;
}

// How many orders of derivatives a scalar type carries: 0 for double, one more per Jet level.
template <typename T>
struct JetOrder {
  static constexpr int value = 0;
};
template <typename S, int Cap>
struct JetOrder<Jet<S, Cap>> {
  static constexpr int value = 1 + JetOrder<S>::value;
};

// The jets of the three orders used by the models, for variables z (n <= Cap).
template <int Cap>
using Jet1 = Jet<double, Cap>;
template <int Cap>
using Jet2 = Jet<Jet1<Cap>, Cap>;
// Third order along one direction: the value carries orders 0-2, the partial the derivative of
// all of them along the direction.
template <int Cap>
using Jet3 = Jet<Jet2<Cap>, 1>;

}  // namespace rlc

namespace Eigen {

template <typename S, int Cap>
struct NumTraits<rlc::Jet<S, Cap>> : GenericNumTraits<double> {
  using Real = rlc::Jet<S, Cap>;
  using NonInteger = rlc::Jet<S, Cap>;
  using Nested = rlc::Jet<S, Cap>;
  using Literal = rlc::Jet<S, Cap>;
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

template <typename S, int Cap, typename BinaryOp>
struct ScalarBinaryOpTraits<rlc::Jet<S, Cap>, double, BinaryOp> {
  using ReturnType = rlc::Jet<S, Cap>;
};
template <typename S, int Cap, typename BinaryOp>
struct ScalarBinaryOpTraits<double, rlc::Jet<S, Cap>, BinaryOp> {
  using ReturnType = rlc::Jet<S, Cap>;
};

}  // namespace Eigen
