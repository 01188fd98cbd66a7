#include "solver/terrain.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace rlc {
namespace {

std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

Rng::Rng(std::uint64_t seed) {
  for (auto& s : state_) s = SplitMix64(seed);
}

Rng Rng::ForStream(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t mix = seed;
  const std::uint64_t a = SplitMix64(mix);
  std::uint64_t mix_index = index ^ 0xd1b54a32d192ed03ULL;
  return Rng(a ^ SplitMix64(mix_index));
}

// xoshiro256** (Blackman and Vigna).
std::uint64_t Rng::Next() {
  const std::uint64_t result = Rotl(state_[1] * 5, 7) * 9;
  const std::uint64_t t = state_[1] << 17;
  state_[2] ^= state_[0];
  state_[3] ^= state_[1];
  state_[1] ^= state_[2];
  state_[0] ^= state_[3];
  state_[2] ^= t;
  state_[3] = Rotl(state_[3], 45);
  return result;
}

double Rng::Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double Rng::StandardNormal() {
  // Box-Muller; 1 - U keeps the logarithm finite.
  const double u1 = 1.0 - Uniform01();
  const double u2 = Uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

TerrainDistribution TerrainDistribution::Uniform(double low, double high) {
  TerrainDistribution d;
  d.type_ = Type::kUniform;
  d.low_ = low;
  d.high_ = high;
  d.mean_ = 0.5 * (low + high);
  return d;
}

TerrainDistribution TerrainDistribution::Discrete(std::vector<double> values,
                                                  std::vector<double> probabilities) {
  TerrainDistribution d;
  d.type_ = Type::kDiscrete;
  const double total = std::accumulate(probabilities.begin(), probabilities.end(), 0.0);
  for (double& p : probabilities) p /= total;
  d.values_ = std::move(values);
  d.probabilities_ = std::move(probabilities);
  d.low_ = *std::min_element(d.values_.begin(), d.values_.end());
  d.high_ = *std::max_element(d.values_.begin(), d.values_.end());
  d.mean_ = 0.0;
  for (std::size_t i = 0; i < d.values_.size(); ++i) d.mean_ += d.values_[i] * d.probabilities_[i];
  return d;
}

TerrainDistribution TerrainDistribution::Normal(double mean, double stddev, double low, double high) {
  TerrainDistribution d;
  d.type_ = Type::kNormal;
  d.mean_ = mean;
  d.stddev_ = stddev;
  d.low_ = low;
  d.high_ = high;
  return d;
}



double TerrainDistribution::Sample(Rng& rng) const {
  switch (type_) {
    case Type::kUniform:
      return low_ + (high_ - low_) * rng.Uniform01();
    case Type::kDiscrete: {
      const double u = rng.Uniform01();
      double cumulative = 0.0;
      for (std::size_t i = 0; i < values_.size(); ++i) {
        cumulative += probabilities_[i];
        if (u < cumulative) return values_[i];
      }
      return values_.back();
    }
    case Type::kNormal:
      // Rejection keeps the exact truncated law; the parser guarantees a non-negligible mass.
      for (int attempt = 0; attempt < 1000000; ++attempt) {
        const double h = mean_ + stddev_ * rng.StandardNormal();
        if (h >= low_ && h <= high_) return h;
      }
      throw std::runtime_error("truncated normal: the range holds almost no probability");
  }
  return mean_;
}

double TerrainDistribution::Density(double h) const {
  if (type_ == Type::kNormal) {
    const double z = (h - mean_) / stddev_;
    return std::exp(-0.5 * z * z);
  }
  return 1.0;
}

void GaussLegendre(int count, std::vector<double>* nodes, std::vector<double>* weights) {
  nodes->assign(count, 0.0);
  weights->assign(count, 0.0);
  for (int i = 0; i < count; ++i) {
    // Newton on P_count from the Chebyshev-like initial guess.
    double x = std::cos(std::numbers::pi * (i + 0.75) / (count + 0.5));
    double dp = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= count; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = count * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / dp;
      x -= step;
      if (std::fabs(step) < 1e-15) break;
    }
    (*nodes)[count - 1 - i] = x;
    (*weights)[count - 1 - i] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
}

std::vector<TerrainSample> TerrainDistribution::Samples(int count, SampleRule rule) const {
  std::vector<TerrainSample> out;
  if (type_ == Type::kDiscrete) {
    for (std::size_t i = 0; i < values_.size(); ++i) out.push_back({values_[i], probabilities_[i]});
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.value < b.value; });
    return out;
  }
  if (count == 1) {
    out.push_back({type_ == Type::kNormal ? std::clamp(mean_, low_, high_) : mean_, 1.0});
    return out;
  }
  if (rule == SampleRule::kGaussLegendre) {
    std::vector<double> nodes, weights;
    GaussLegendre(count, &nodes, &weights);
    for (int i = 0; i < count; ++i) {
      const double h = 0.5 * (low_ + high_) + 0.5 * (high_ - low_) * nodes[i];
      out.push_back({h, weights[i] * Density(h)});
    }
  } else {
    for (int i = 0; i < count; ++i) {
      const double h = low_ + (high_ - low_) * i / (count - 1.0);
      out.push_back({h, Density(h)});
    }
  }
  double total = 0.0;
  for (const auto& s : out) total += s.probability;
  for (auto& s : out) s.probability /= total;
  return out;
}

}  // namespace rlc
