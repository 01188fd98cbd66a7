// Terrain distributions: the K samples the collocation takes in place of the expectation, the
// Gauss-Legendre rule, the per-step sampling, and the generator's streams.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "solver/terrain.h"

namespace rlc {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kDraws = 100000;

TEST(TerrainSamplesTest, EquallySpacedUniformIsThePapersFiveSlopes) {
  const TerrainDistribution d = TerrainDistribution::Uniform(2.0 * kDeg, 8.0 * kDeg);
  const std::vector<TerrainSample> samples = d.Samples(5, SampleRule::kEquallySpaced);
  const std::vector<double> degrees = {2.0, 3.5, 5.0, 6.5, 8.0};
  ASSERT_EQ(samples.size(), degrees.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_DOUBLE_EQ(samples[i].value, degrees[i] * kDeg) << i;
    EXPECT_DOUBLE_EQ(samples[i].probability, 0.2) << i;
  }
  EXPECT_EQ(samples.front().value, 2.0 * kDeg);  // the ends exactly
  EXPECT_EQ(samples.back().value, 8.0 * kDeg);
}

TEST(TerrainSamplesTest, OneSampleIsTheMean) {
  const std::vector<TerrainSample> uniform = TerrainDistribution::Uniform(0.02, 0.1).Samples(1, SampleRule::kEquallySpaced);
  ASSERT_EQ(uniform.size(), 1u);
  EXPECT_DOUBLE_EQ(uniform[0].value, 0.06);
  EXPECT_EQ(uniform[0].probability, 1.0);
  const std::vector<TerrainSample> normal =
      TerrainDistribution::Normal(0.5, 0.1, 0.0, 0.3).Samples(1, SampleRule::kGaussLegendre);
  ASSERT_EQ(normal.size(), 1u);
  EXPECT_EQ(normal[0].value, 0.3);  // the mean clamped into the truncation range
}

double Power(double x, int d) {
  double p = 1.0;
  for (int i = 0; i < d; ++i) p *= x;
  return p;
}

TEST(GaussLegendreTest, IntegratesPolynomialsOfDegree2KMinus1Exactly) {
  for (int k = 1; k <= 6; ++k) {
    SCOPED_TRACE(::testing::Message() << "K = " << k);
    std::vector<double> nodes, weights;
    GaussLegendre(k, &nodes, &weights);
    ASSERT_EQ(nodes.size(), static_cast<std::size_t>(k));
    ASSERT_EQ(weights.size(), static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) {
      EXPECT_GT(nodes[i], -1.0);
      EXPECT_LT(nodes[i], 1.0);
      EXPECT_GT(weights[i], 0.0);
      if (i > 0) {
        EXPECT_LT(nodes[i - 1], nodes[i]);
      }
      // Symmetric about zero.
      EXPECT_NEAR(nodes[i], -nodes[k - 1 - i], 1e-15);
      EXPECT_NEAR(weights[i], weights[k - 1 - i], 1e-14);
    }
    for (int degree = 0; degree <= 2 * k; ++degree) {
      double quadrature = 0.0;
      for (int i = 0; i < k; ++i) quadrature += weights[i] * Power(nodes[i], degree);
      const double exact = degree % 2 == 1 ? 0.0 : 2.0 / (degree + 1.0);
      if (degree <= 2 * k - 1) {
        EXPECT_NEAR(quadrature, exact, 1e-14) << "degree " << degree;
      } else {
        // Degree 2K is the first the rule cannot integrate: it really is a K-point rule.
        EXPECT_GT(std::fabs(quadrature - exact), 1e-5) << "degree " << degree;
      }
    }
  }
}

TEST(GaussLegendreTest, KnownNodesForThreePoints) {
  std::vector<double> nodes, weights;
  GaussLegendre(3, &nodes, &weights);
  EXPECT_NEAR(nodes[0], -std::sqrt(0.6), 1e-15);
  EXPECT_NEAR(nodes[1], 0.0, 1e-15);
  EXPECT_NEAR(weights[0], 5.0 / 9.0, 1e-14);
  EXPECT_NEAR(weights[1], 8.0 / 9.0, 1e-14);
}

TEST(TerrainSamplesTest, GaussLegendreOnUniformIntegratesItsPolynomialsExactly) {
  const double low = 2.0 * kDeg, high = 8.0 * kDeg;
  const TerrainDistribution d = TerrainDistribution::Uniform(low, high);
  for (int k = 1; k <= 6; ++k) {
    const std::vector<TerrainSample> samples = d.Samples(k, SampleRule::kGaussLegendre);
    ASSERT_EQ(samples.size(), static_cast<std::size_t>(k));
    for (int degree = 0; degree <= 2 * k - 1; ++degree) {
      double expectation = 0.0;
      for (const TerrainSample& s : samples) expectation += s.probability * Power(s.value, degree);
      const double exact = (Power(high, degree + 1) - Power(low, degree + 1)) /
                           ((degree + 1.0) * (high - low));
      EXPECT_NEAR(expectation, exact, 1e-13 * std::max(1.0, exact)) << "K " << k << " degree " << degree;
    }
  }
}

TEST(TerrainSamplesTest, GaussLegendreOnASymmetricTruncatedNormal) {
  const TerrainDistribution d = TerrainDistribution::Normal(0.05, 0.02, 0.01, 0.09);
  const std::vector<TerrainSample> samples = d.Samples(6, SampleRule::kGaussLegendre);
  double total = 0.0, mean = 0.0;
  for (const TerrainSample& s : samples) {
    EXPECT_GT(s.value, 0.01);
    EXPECT_LT(s.value, 0.09);
    total += s.probability;
    mean += s.probability * s.value;
  }
  EXPECT_NEAR(total, 1.0, 1e-14);
  EXPECT_NEAR(mean, 0.05, 1e-14);  // by symmetry
  // The density weights the middle more than the ends.
  EXPECT_GT(samples[2].probability / samples[0].probability, 2.0);
}

TEST(TerrainSamplesTest, DiscreteReturnsItsOwnPointsSortedAndNormalised) {
  const TerrainDistribution d = TerrainDistribution::Discrete({0.08, 0.02, 0.05}, {2.0, 1.0, 1.0});
  EXPECT_EQ(d.low(), 0.02);
  EXPECT_EQ(d.high(), 0.08);
  EXPECT_DOUBLE_EQ(d.mean(), 0.5 * 0.08 + 0.25 * 0.02 + 0.25 * 0.05);
  for (const SampleRule rule : {SampleRule::kEquallySpaced, SampleRule::kGaussLegendre}) {
    const std::vector<TerrainSample> samples = d.Samples(7, rule);
    ASSERT_EQ(samples.size(), 3u);
    EXPECT_EQ(samples[0].value, 0.02);
    EXPECT_EQ(samples[1].value, 0.05);
    EXPECT_EQ(samples[2].value, 0.08);
    EXPECT_DOUBLE_EQ(samples[0].probability, 0.25);
    EXPECT_DOUBLE_EQ(samples[2].probability, 0.5);
  }
}

// A rule is an enum: an unknown name is rejected where it is read, naming the field.
TEST(TerrainSamplesTest, UnknownRuleIsRejected) {
  EXPECT_EQ(ParseName<SampleRule>("gauss_legendre", "/terrain/samples/rule"), SampleRule::kGaussLegendre);
  try {
    ParseName<SampleRule>("monte_carlo", "/terrain/samples/rule");
    FAIL() << "an unknown rule was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(error.pointer(), "/terrain/samples/rule");
    EXPECT_EQ(error.detail(), "must be \"equally_spaced\" or \"gauss_legendre\" (got \"monte_carlo\")");
  }
}

// ----- sampling -----

struct Moments {
  double mean = 0, variance = 0, min = 1e300, max = -1e300;
};

Moments Draw(const TerrainDistribution& d, std::uint64_t seed, std::vector<double>* values = nullptr) {
  Rng rng(seed);
  Moments m;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double h = d.Sample(rng);
    sum += h;
    sum2 += h * h;
    m.min = std::min(m.min, h);
    m.max = std::max(m.max, h);
    if (values) values->push_back(h);
  }
  m.mean = sum / kDraws;
  m.variance = sum2 / kDraws - m.mean * m.mean;
  return m;
}

TEST(TerrainSamplingTest, UniformMeanVarianceAndRange) {
  const double low = 2.0, high = 8.0;
  const Moments m = Draw(TerrainDistribution::Uniform(low, high), 1);
  const double sigma2 = (high - low) * (high - low) / 12.0;
  const double se_mean = std::sqrt(sigma2 / kDraws);
  // Var of the sample variance of a uniform: (mu4 - sigma^4) / n with mu4 = 9/5 sigma^4.
  const double se_var = std::sqrt(0.8 * sigma2 * sigma2 / kDraws);
  EXPECT_NEAR(m.mean, 5.0, 5 * se_mean);
  EXPECT_NEAR(m.variance, sigma2, 5 * se_var);
  EXPECT_GE(m.min, low);
  EXPECT_LT(m.max, high);
  EXPECT_LT(m.min, low + 1e-3 * (high - low));
  EXPECT_GT(m.max, high - 1e-3 * (high - low));
}

double StandardNormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double StandardNormalPdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); }

TEST(TerrainSamplingTest, NormalMeanVarianceAndTruncation) {
  {
    // Truncation far in the tails: the plain normal.
    const Moments m = Draw(TerrainDistribution::Normal(0.05, 0.01, -1.0, 1.0), 2);
    EXPECT_NEAR(m.mean, 0.05, 5 * 0.01 / std::sqrt(kDraws));
    EXPECT_NEAR(m.variance, 1e-4, 5 * 1e-4 * std::sqrt(2.0 / kDraws));
  }
  {
    // Truncated to [mean - sigma, mean + 2 sigma]: the truncated-normal moments.
    const double mu = 0.05, sigma = 0.02, a = -1.0, b = 2.0;
    const Moments m = Draw(TerrainDistribution::Normal(mu, sigma, mu + a * sigma, mu + b * sigma), 3);
    const double z = StandardNormalCdf(b) - StandardNormalCdf(a);
    const double mean_z = (StandardNormalPdf(a) - StandardNormalPdf(b)) / z;
    const double var_z =
        1.0 + (a * StandardNormalPdf(a) - b * StandardNormalPdf(b)) / z - mean_z * mean_z;
    EXPECT_NEAR(m.mean, mu + sigma * mean_z, 5 * sigma * std::sqrt(var_z / kDraws));
    // Var of the sample variance is (mu4 - var^2) / n <= 2 var^2 / n for this light-tailed law.
    EXPECT_NEAR(m.variance, sigma * sigma * var_z, 5 * sigma * sigma * var_z * std::sqrt(2.0 / kDraws));
    EXPECT_GE(m.min, mu + a * sigma);
    EXPECT_LE(m.max, mu + b * sigma);
    EXPECT_LT(m.min, mu + a * sigma + 1e-2 * sigma);
    EXPECT_GT(m.max, mu + b * sigma - 1e-2 * sigma);
  }
}

TEST(TerrainSamplingTest, DiscreteFrequencies) {
  const std::vector<double> values = {1.0, 2.0, 4.0};
  const std::vector<double> p = {0.2, 0.5, 0.3};
  std::vector<double> draws;
  const Moments m = Draw(TerrainDistribution::Discrete(values, p), 4, &draws);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double frequency =
        static_cast<double>(std::count(draws.begin(), draws.end(), values[i])) / kDraws;
    EXPECT_NEAR(frequency, p[i], 5 * std::sqrt(p[i] * (1 - p[i]) / kDraws)) << values[i];
  }
  // Only the given values appear.
  EXPECT_EQ(std::count(draws.begin(), draws.end(), 1.0) + std::count(draws.begin(), draws.end(), 2.0) +
                std::count(draws.begin(), draws.end(), 4.0),
            kDraws);
  const double mean = 0.2 * 1 + 0.5 * 2 + 0.3 * 4;
  const double variance = 0.2 * 1 + 0.5 * 4 + 0.3 * 16 - mean * mean;
  EXPECT_NEAR(m.mean, mean, 5 * std::sqrt(variance / kDraws));
}

TEST(TerrainSamplingTest, ASingleDiscreteValueIsConstant) {
  const TerrainDistribution d = TerrainDistribution::Discrete({5.0 * kDeg}, {1.0});
  Rng rng(9);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(d.Sample(rng), 5.0 * kDeg);
}

// ----- the generator -----

TEST(RngTest, MatchesTheReferenceXoshiro256StarStarSeededBySplitMix64) {
  // Values from an independent transcription of the reference algorithms (Blackman and Vigna).
  Rng zero(0);
  EXPECT_EQ(zero.Next(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(zero.Next(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(zero.Next(), 0x1a5f849d4933e6e0ULL);
  Rng other(12345);
  EXPECT_EQ(other.Next(), 0xbe6a36374160d49bULL);
  EXPECT_EQ(other.Next(), 0x214aaa0637a688c6ULL);
  EXPECT_EQ(other.Next(), 0xf69d16de9954d388ULL);
}

TEST(RngTest, UniformAndStandardNormal) {
  Rng rng(5);
  double sum = 0, sum2 = 0, within_one = 0, umin = 1, umax = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double u = rng.Uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    const double z = rng.StandardNormal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
    within_one += std::fabs(z) < 1.0 ? 1 : 0;
  }
  EXPECT_LT(umin, 1e-3);
  EXPECT_GT(umax, 1 - 1e-3);
  EXPECT_NEAR(sum / kDraws, 0.0, 5 / std::sqrt(kDraws));
  EXPECT_NEAR(sum2 / kDraws, 1.0, 5 * std::sqrt(2.0 / kDraws));
  const double p1 = 0.6826894921370859;
  EXPECT_NEAR(within_one / kDraws, p1, 5 * std::sqrt(p1 * (1 - p1) / kDraws));
}

TEST(RngTest, StreamsAreReproducibleAndDistinct) {
  const int streams = 16;
  std::set<std::uint64_t> first_values;
  for (int i = 0; i < streams; ++i) {
    Rng a = Rng::ForStream(42, i), b = Rng::ForStream(42, i);
    std::vector<std::uint64_t> sa, sb;
    for (int k = 0; k < 100; ++k) {
      sa.push_back(a.Next());
      sb.push_back(b.Next());
    }
    EXPECT_EQ(sa, sb) << "stream " << i << " is not reproducible";
    first_values.insert(sa.front());
  }
  EXPECT_EQ(first_values.size(), static_cast<std::size_t>(streams)) << "streams coincide";
  // Another seed gives other streams.
  for (int i = 0; i < streams; ++i) {
    Rng a = Rng::ForStream(42, i), b = Rng::ForStream(43, i);
    EXPECT_NE(a.Next(), b.Next()) << "stream " << i;
  }
  // Neighbouring streams are uncorrelated.
  Rng s0 = Rng::ForStream(7, 0), s1 = Rng::ForStream(7, 1);
  const int n = 20000;
  double sxy = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
  for (int k = 0; k < n; ++k) {
    const double x = s0.Uniform01(), y = s1.Uniform01();
    sx += x;
    sy += y;
    sxy += x * y;
    sxx += x * x;
    syy += y * y;
  }
  const double cov = sxy / n - (sx / n) * (sy / n);
  const double correlation = cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
  EXPECT_LT(std::fabs(correlation), 5.0 / std::sqrt(n));
}

}  // namespace
}  // namespace rlc
