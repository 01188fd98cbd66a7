#pragma once

#include <Eigen/Core>

namespace rlc {

// The cubic Hermite basis on an interval of length h at s = (t - t0) / h: the one definition
// behind the tape's interpolation (states, S) and the integrator's dense output.
struct HermiteWeights {
  double h00, h10, h01, h11;  // value weights (h10 and h11 multiply the derivatives: h is in them)
  double d00, d10, d01, d11;  // d/dt weights
};

inline HermiteWeights HermiteWeightsAt(double s, double h) {
  HermiteWeights w;
  w.h00 = (1 + 2 * s) * (1 - s) * (1 - s);
  w.h10 = s * (1 - s) * (1 - s) * h;
  w.h01 = s * s * (3 - 2 * s);
  w.h11 = s * s * (s - 1) * h;
  w.d00 = 6 * s * (s - 1) / h;
  w.d10 = (1 - s) * (1 - 3 * s);
  w.d01 = -6 * s * (s - 1) / h;
  w.d11 = s * (3 * s - 2);
  return w;
}

// out = a h00 + b h10 + c h01 + d h11 (a, c the values, b, d the derivatives), coefficient by
// coefficient in the order Eigen's expression evaluates it (so the same to the bit): at a state's
// or S's size Eigen's expression machinery costs more than this arithmetic, and the simulator
// does it at every right-hand side.
inline void HermiteInto(const HermiteWeights& w, const double* __restrict a, const double* __restrict b,
                        const double* __restrict c, const double* __restrict d, Eigen::Index n,
                        double* __restrict out) {
  for (Eigen::Index k = 0; k < n; ++k) out[k] = w.h00 * a[k] + w.h10 * b[k] + w.h01 * c[k] + w.h11 * d[k];
}

}  // namespace rlc
