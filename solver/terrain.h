#pragma once
// Distributions of the per-step terrain parameter h (a slope in rad, a height in m) and the K
// samples with weights that the collocation program takes in place of the expectation.

#include <cstdint>
#include <string>
#include <vector>

#include "common/enum_names.h"

namespace rlc {

// Where the K samples lie (TerrainDistribution::Samples).
enum class SampleRule { kEquallySpaced, kGaussLegendre };
constexpr auto JsonNames(SampleRule) {
  using enum SampleRule;
  return std::to_array<std::pair<SampleRule, const char*>>(
      {{kEquallySpaced, "equally_spaced"}, {kGaussLegendre, "gauss_legendre"}});
}

// A small, fully specified generator so that a seed gives the same walk on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t Next();
  double Uniform01();          // [0, 1)
  double StandardNormal();
  // A generator for stream `index` of `seed` (one per walker), independent of thread order.
  static Rng ForStream(std::uint64_t seed, std::uint64_t index);

 private:
  std::uint64_t state_[4];
};

struct TerrainSample {
  double value;
  double probability;
};

class TerrainDistribution {
 public:
  enum class Type { kUniform, kDiscrete, kNormal };

  static TerrainDistribution Uniform(double low, double high);
  static TerrainDistribution Discrete(std::vector<double> values, std::vector<double> probabilities);
  // A normal distribution truncated to [low, high].
  static TerrainDistribution Normal(double mean, double stddev, double low, double high);

  Type type() const { return type_; }
  double low() const { return low_; }
  double high() const { return high_; }
  double mean() const { return mean_; }
  double stddev() const { return stddev_; }
  const std::vector<double>& values() const { return values_; }
  const std::vector<double>& probabilities() const { return probabilities_; }

  double Sample(Rng& rng) const;

  // K samples with weights summing to 1. kEquallySpaced: K points spanning [low, high] (the
  // paper: 2, 3.5, 5, 6.5, 8 degrees) weighted by the density (equal for uniform);
  // kGaussLegendre: the K-point Gauss-Legendre nodes and weights on [low, high] times the
  // density. A discrete distribution ignores K and the rule and returns its own points.
  std::vector<TerrainSample> Samples(int count, SampleRule rule) const;

 private:
  double Density(double h) const;  // unnormalised, on [low, high]

  Type type_ = Type::kUniform;
  double low_ = 0.0, high_ = 0.0, mean_ = 0.0, stddev_ = 0.0;
  std::vector<double> values_, probabilities_;
};

// Nodes and weights of the K-point Gauss-Legendre rule on [-1, 1].
void GaussLegendre(int count, std::vector<double>* nodes, std::vector<double>* weights);

constexpr auto JsonNames(TerrainDistribution::Type) {
  using enum TerrainDistribution::Type;
  return std::to_array<std::pair<TerrainDistribution::Type, const char*>>(
      {{kUniform, "uniform"}, {kDiscrete, "discrete"}, {kNormal, "normal"}});
}

}  // namespace rlc
