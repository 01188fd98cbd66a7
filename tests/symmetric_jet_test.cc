// SymmetricJet3 (models/symmetric_jet.h) against the nested Jet3 of models/jet.h: every operation
// and elementary function, composed into functions of three variables, gives the same value and
// first, second and third partials (the nested jets carry the third along one direction per
// pass). A second implementation of the same derivatives, so the two agree to rounding.

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "models/autodiff.h"
#include "models/symmetric_jet.h"

namespace rlc {
namespace {

constexpr int kCap = 4;
using S3 = SymmetricJet3<kCap>;
using N3 = Jet3<kCap>;

// A test function, written once and instantiated for both jets.
struct TestFunction {
  std::string name;
  std::function<S3(const S3&, const S3&, const S3&)> symmetric;
  std::function<N3(const N3&, const N3&, const N3&)> nested;
  Eigen::Vector3d at;
};

#define RLC_TEST_FUNCTION(name, body, at)                                              \
  TestFunction {                                                                       \
    name, [](const S3& x, const S3& y, const S3& z) -> S3 { return body; },            \
        [](const N3& x, const N3& y, const N3& z) -> N3 { return body; }, at           \
  }

std::vector<TestFunction> Functions() {
  const Eigen::Vector3d p(0.3, -0.7, 1.2);
  const Eigen::Vector3d unit(0.3, -0.4, 0.2);  // where asin and acos are defined
  return {
      RLC_TEST_FUNCTION("products", x * y * z + 2.0 * x * x - z * 3.0, p),
      RLC_TEST_FUNCTION("sums and constants", (x + 1.5) - (2.0 - y) + (-z) + (+x) - 0.5 * z, p),
      RLC_TEST_FUNCTION("quotients", x / y + 1.0 / (z * z + x) - y / 4.0, p),
      RLC_TEST_FUNCTION("sin and cos", sin(x * y) * cos(z - x) + cos(y), p),
      RLC_TEST_FUNCTION("tan", tan(0.5 * x + 0.2 * y * z), p),
      RLC_TEST_FUNCTION("sqrt", sqrt(x * x + y * y + z * z), p),
      RLC_TEST_FUNCTION("exp and log", exp(x * z) * log(2.0 + y * x + z), p),
      RLC_TEST_FUNCTION("pow", pow(z * z + x * x, 1.7) + pow(z, 3.0), p),
      RLC_TEST_FUNCTION("atan", atan(x * y - z), p),
      RLC_TEST_FUNCTION("asin and acos", asin(x * y + z) + acos(x - y * z), unit),
      RLC_TEST_FUNCTION("abs", abs(x - z) * y, p),
      RLC_TEST_FUNCTION("compound assignment", [&] {
        auto r = x;
        r += y;
        r *= z;
        r -= x * y;
        r /= (z + 3.0);
        r *= 2.0;
        r += 1.0;
        r -= 0.5;
        r /= 4.0;
        return r;
      }(), p),
  };
}
#undef RLC_TEST_FUNCTION

TEST(SymmetricJetTest, MatchesNestedJetsToThirdOrder) {
  const int n = 3;
  for (const TestFunction& f : Functions()) {
    const S3 s = f.symmetric(S3(f.at[0], n, 0), S3(f.at[1], n, 1), S3(f.at[2], n, 2));
    ASSERT_EQ(s.n, n) << f.name;
    const double scale = std::max(1.0, std::fabs(s.v));
    for (int c = 0; c < n; ++c) {
      // Nested: third order along z_c.
      N3 in[3];
      for (int i = 0; i < n; ++i) {
        in[i] = N3(autodiff_detail::Seed2<kCap>(f.at[i], n, i));
        in[i].n = 1;
        in[i].d[0] = Jet2<kCap>(i == c ? 1.0 : 0.0);
      }
      const N3 y = f.nested(in[0], in[1], in[2]);
      // A jet's partials past its n are zero (not stored).
      const auto partial = [](const auto& jet, int k) -> decltype(jet.v) {
        return k < jet.n ? jet.d[k] : decltype(jet.v)(0.0);
      };
      EXPECT_NEAR(s.v, y.v.v.v, 1e-14 * scale) << f.name;
      for (int a = 0; a < n; ++a) {
        EXPECT_NEAR(s.g[a], partial(y.v.v, a), 1e-12 * scale) << f.name << " d/dz" << a;
        for (int b = 0; b < n; ++b) {
          const int lo = std::min(a, b), hi = std::max(a, b);
          EXPECT_NEAR(s.h[S3::SecondIndex(lo, hi)], partial(partial(y.v, a), b), 1e-11 * scale)
              << f.name << " d2/dz" << a << "dz" << b;
          const double nested_third = partial(partial(partial(y, 0), a), b);
          int idx[3] = {a, b, c};
          std::sort(idx, idx + 3);
          EXPECT_NEAR(s.t[S3::ThirdIndex(idx[0], idx[1], idx[2])], nested_third, 1e-10 * scale)
              << f.name << " d3/dz" << a << "dz" << b << "dz" << c;
        }
      }
    }
  }
}

// A constant (n = 0) and variables of fewer partials mix as if the missing ones were zero.
TEST(SymmetricJetTest, OperandsOfFewerPartialsMixAsZeros) {
  const S3 x(0.4, 3, 0), y(1.3, 3, 1);
  S3 few(0.9, 2, 1);  // the same variable as y, seeded with two partials
  const S3 wide = x * y * y + sin(y) / x;
  const S3 mixed = x * few * y + sin(few) / x;
  ASSERT_EQ(mixed.n, 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mixed.g[i], (x * S3(0.9, 3, 1) * y + sin(S3(0.9, 3, 1)) / x).g[i], 1e-14);
  for (int i = 0; i < S3::ThirdCount(3); ++i) {
    EXPECT_NEAR(mixed.t[i], (x * S3(0.9, 3, 1) * y + sin(S3(0.9, 3, 1)) / x).t[i], 1e-12);
  }
  const S3 constant(2.5);
  const S3 scaled = constant * wide + constant;
  EXPECT_EQ(scaled.n, 3);
  for (int i = 0; i < S3::ThirdCount(3); ++i) EXPECT_DOUBLE_EQ(scaled.t[i], 2.5 * wide.t[i]);
  EXPECT_DOUBLE_EQ(scaled.v, 2.5 * wide.v + 2.5);
}

// Entries are ordered by their largest index: those of the first n variables come first.
TEST(SymmetricJetTest, PackedIndicesCountEveryEntryOnce) {
  std::vector<int> seen(S3::kThird, 0);
  for (int c = 0; c < kCap; ++c) {
    for (int b = 0; b <= c; ++b) {
      for (int a = 0; a <= b; ++a) ++seen[S3::ThirdIndex(a, b, c)];
    }
    EXPECT_EQ(S3::ThirdIndex(0, 0, c), S3::ThirdCount(c));
  }
  for (int k = 0; k < S3::kThird; ++k) EXPECT_EQ(seen[k], 1) << k;
  std::vector<int> second(S3::kSecond, 0);
  for (int b = 0; b < kCap; ++b) {
    for (int a = 0; a <= b; ++a) ++second[S3::SecondIndex(a, b)];
  }
  for (int k = 0; k < S3::kSecond; ++k) EXPECT_EQ(second[k], 1) << k;
}

}  // namespace
}  // namespace rlc
