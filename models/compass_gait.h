#pragma once
// The compass gait walker in Drake's convention (examples/compass_gait): two rigid legs of length
// l with point masses m at distance b below the hip (a = l - b above the foot), a point mass m_h at
// the hip, and a hip torque u acting between the legs with B = [-1, 1].
//
// State x = [stance, swing, stancedot, swingdot]; both angles are those of the foot-to-hip
// direction, clockwise from vertical, so that the hip is at foot + l (sin stance, cos stance) and
// the walker moves in +x, down a slope gamma that descends in +x.
//
// Guard, in terrain units: phi = gamma - (stance + swing) / 2. It is positive while the swing foot
// (ahead of the stance foot) is above the slope and zero on it. Reset: the impulse through the
// planar floating-base mass matrix at the stance foot that makes the swing foot stick (the old
// stance foot leaves the ground freely), then the legs swap.

#include <cmath>

#include "models/hybrid_model.h"

namespace rlc {

class CompassGait final : public AutoDiffModel<CompassGait, 5> {
 public:
  static constexpr const char* kName = "compass_gait";
  static std::vector<ParameterSpec> ParameterSpecs();
  static std::vector<ParameterRelation> ParameterRelations();
  static Eigen::Vector2d DefaultInputLimits() { return {-30.0, 30.0}; }
  static TerrainSpec TerrainParameter();

  // `parameters` may omit any; each given one is validated (InputError naming
  // "/model/parameters/<name>" on nonsense such as a negative mass or b >= l).
  CompassGait(const std::map<std::string, double>& parameters, const Eigen::VectorXd& input_lower,
              const Eigen::VectorXd& input_upper);

  std::vector<std::string> StateNames() const override;
  std::vector<std::string> InputNames() const override { return {"hip_torque"}; }
  std::vector<std::string> StateUnits() const override { return {"rad", "rad", "rad/s", "rad/s"}; }
  std::vector<std::string> InputUnits() const override { return {"N m"}; }
  nlohmann::json DrawingJson() const override;
  TerrainSpec Terrain() const override { return TerrainParameter(); }
  // M qddot = B u - bias: affine in the hip torque.
  bool FlowAffineInInput() const override { return true; }
  // The simulator's path: DoFlow<double>'s arithmetic without its allocation, and B = M^-1 [-1; 1]
  // in closed form (the probe flows' difference to rounding).
  void FlowInto(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const override;
  void InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const override;
  int PhaseComponent() const override { return 0; }
  std::optional<std::string> FallReason(const Eigen::VectorXd& x, double slope) const override;
  double Energy(const Eigen::VectorXd& x) const override;
  // A symmetric step of half inter-leg angle 0.3 rad about the slope: in the basin of the passive
  // gait for slopes of about 1 to 6 degrees.
  Eigen::VectorXd GaitGuess(double slope) const override {
    Eigen::VectorXd x(4);
    x << slope - 0.3, slope + 0.3, 1.2, 1.0;
    return x;
  }

  // Angular momentum of the three point masses about `point` (planar, z component), for the
  // impact invariant test. `q` = [foot_x, foot_y, stance, swing] and `v` its rate.
  double AngularMomentumAbout(const Eigen::Vector4d& q, const Eigen::Vector4d& v,
                              const Eigen::Vector2d& point) const;
  // Position of the swing foot relative to the stance foot.
  Eigen::Vector2d SwingFootPosition(const Eigen::VectorXd& x) const;

  template <typename T>
  VectorX<T> DoFlow(const VectorX<T>& x, const VectorX<T>& u) const;
  template <typename T>
  T DoGuard(const VectorX<T>& x, const VectorX<T>& /*u*/, double slope) const {
    return slope - (x[0] + x[1]) / 2.0;
  }
  template <typename T>
  VectorX<T> DoReset(const VectorX<T>& x, const VectorX<T>& u) const;
  template <typename T>
  T DoPhase(const VectorX<T>& x) const {
    return x[0];
  }
  // The swing foot is ahead once the legs have crossed.
  template <typename T>
  T DoGuardActivation(const VectorX<T>& x) const {
    return x[0] - x[1];
  }

 private:
  // The parts of M qddot = B u - bias that do not depend on u: M's off-diagonal entry, the bias
  // and det M (the diagonal is constant).
  template <typename T>
  struct FlowTerms {
    T m12, bias1, bias2, det;
  };
  template <typename T>
  FlowTerms<T> TermsOfFlow(const T& st, const T& sw, const T& stdot, const T& swdot) const;
  // qddot = M^-1 (B u - bias) from the terms.
  template <typename T>
  T StanceAcceleration(const FlowTerms<T>& terms, const T& u) const {
    return (m22_ * (-u - terms.bias1) - terms.m12 * (u - terms.bias2)) / terms.det;
  }
  template <typename T>
  T SwingAcceleration(const FlowTerms<T>& terms, const T& u) const {
    return (m11_ * (u - terms.bias2) - terms.m12 * (-u - terms.bias1)) / terms.det;
  }

  // Floating-base mass matrix for q = [foot_x, foot_y, stance, swing].
  template <typename T>
  Eigen::Matrix<T, 4, 4> FloatingBaseMassMatrix(const T& stance, const T& swing) const;
  // Jacobian of the swing foot position with respect to q.
  template <typename T>
  Eigen::Matrix<T, 2, 4> SwingFootJacobian(const T& stance, const T& swing) const;

  double mh_;
  double m_;
  double l_;
  double b_;
  double a_;
  double g_;
  double m11_;  // M's constant diagonal
  double m22_;
};

}  // namespace rlc
