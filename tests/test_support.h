#pragma once
// Helpers shared by the test suites: reading files of the source tree, the example compass gait,
// and an integrator independent of the library's DOPRI5 (fixed-step classical RK4 with its own
// event location) for re-checking the solver's trajectories.

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "models/compass_gait.h"
#include "models/hybrid_model.h"

namespace rlc::test_support {

// A file of the source tree (RLC_SOURCE_DIR is set by tests/CMakeLists.txt).
inline std::string SourcePath(const std::string& relative) {
  return std::string(RLC_SOURCE_DIR) + "/" + relative;
}

inline std::string ReadSourceFile(const std::string& relative) {
  std::ifstream in(SourcePath(relative));
  if (!in) throw std::runtime_error("cannot open " + SourcePath(relative));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

inline CompassGait DefaultCompassGait() {
  return CompassGait({}, Eigen::VectorXd::Constant(1, -30.0), Eigen::VectorXd::Constant(1, 30.0));
}

inline Eigen::VectorXd Rk4Step(const HybridModel& model, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& u, double h) {
  const Eigen::VectorXd k1 = model.Flow(x, u);
  const Eigen::VectorXd k2 = model.Flow(x + 0.5 * h * k1, u);
  const Eigen::VectorXd k3 = model.Flow(x + 0.5 * h * k2, u);
  const Eigen::VectorXd k4 = model.Flow(x + h * k3, u);
  return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

struct GuardCrossing {
  double t = 0.0;  // signed time from the start
  Eigen::VectorXd x;
};

// Integrates the unforced flow from x0 with fixed RK4 steps of signed size `dt` until the guard
// of `terrain` is crossed where it is active: forward (dt > 0) until it becomes <= 0, backward
// (dt < 0) until it becomes > 0. The crossing is located by bisection on the length of the last
// step, each trial a single RK4 step from that step's start.
inline GuardCrossing Rk4ToGuard(const HybridModel& model, const Eigen::VectorXd& x0,
                                double terrain, double dt, double max_time) {
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(model.num_inputs());
  const auto crossed = [&](const Eigen::VectorXd& x) {
    if (!model.GuardActive(x)) return false;
    const double g = model.Guard(x, u, terrain);
    return dt > 0 ? g <= 0.0 : g > 0.0;
  };
  double t = 0.0;
  Eigen::VectorXd x = x0;
  while (std::fabs(t) < max_time) {
    const Eigen::VectorXd next = Rk4Step(model, x, u, dt);
    if (crossed(next)) {
      double lo = 0.0, hi = 1.0;  // fractions of dt
      for (int i = 0; i < 100 && hi - lo > 1e-17; ++i) {
        const double mid = 0.5 * (lo + hi);
        (crossed(Rk4Step(model, x, u, mid * dt)) ? hi : lo) = mid;
      }
      return {t + hi * dt, Rk4Step(model, x, u, hi * dt)};
    }
    x = next;
    t += dt;
  }
  throw std::runtime_error("Rk4ToGuard: no guard crossing");
}

}  // namespace rlc::test_support
