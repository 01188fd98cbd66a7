#pragma once
// The spring-loaded inverted pendulum (SLIP) runner of the paper's section III-A: a point mass m on
// a massless spring leg of rest length l0 and stiffness k.
//
// The continuous mode is the flight phase, state x = [x, y, xdot, ydot] (Drake's SLIP ordering),
// ballistic. The control is the leg's angle of attack alpha from vertical: the foot lands ahead of
// the mass at x + l0 sin(alpha), so alpha enters the touchdown guard, not the flow.
//   Guard:  phi = y - l0 cos(alpha) - h, h the height of the next step's ground (m, absolute).
//   Reset:  the whole stance phase (the paper's Delta = Delta_2 o stance flow o Delta_1): spring
//           dynamics about the foot until the leg is back at l0; the state after lift-off has x
//           measured from that foot, so that the cycle is periodic in every coordinate.
//   Phase:  -ydot / g, the time since the apex (an off-nominal lift-off is matched to the tape
//           point of equal vertical velocity; see DoPhase).
// The stance is integrated by a fixed number of RK4 steps over the stance time T, with T the root
// of |leg|(T) = l0; derivatives come from AD through the integrator, T's by the implicit function
// theorem (Newton steps taken in the AD type, see DoReset).

#include <optional>
#include <string>

#include "models/hybrid_model.h"

namespace rlc {

class Slip final : public AutoDiffModel<Slip, 5> {
 public:
  static constexpr const char* kName = "slip";
  static constexpr int kStanceSteps = 120;  // RK4 steps per stance (energy drift ~1e-7 of m g l0)
  static std::vector<ParameterSpec> ParameterSpecs();
  static std::vector<ParameterRelation> ParameterRelations();
  static Eigen::Vector2d DefaultInputLimits() { return {0.0, 1.2}; }
  static TerrainSpec TerrainParameter();

  Slip(const std::map<std::string, double>& parameters, const Eigen::VectorXd& input_lower,
       const Eigen::VectorXd& input_upper);

  std::vector<std::string> StateNames() const override { return {"x", "y", "xdot", "ydot"}; }
  std::vector<std::string> InputNames() const override { return {"angle_of_attack"}; }
  std::vector<std::string> StateUnits() const override { return {"m", "m", "m/s", "m/s"}; }
  std::vector<std::string> InputUnits() const override { return {"rad"}; }
  nlohmann::json DrawingJson() const override { return {{"type", "spring_leg"}, {"rest_length", l0_}}; }
  // A runner's words: the guard is the touchdown and the reset the whole stance, so a recorded
  // step is a flight, drawn against its vertical velocity as in the paper's Fig. 6.
  ViewerSpec Viewer() const override {
    return {.impact = "touchdown",
            .pre_impact = "touchdown",
            .post_impact = "lift-off",
            .resets = "stances",
            .recording = "A SLIP step records its flight; the stance is the reset, so each gap is a stance",
            .phase_view = ViewerSpec::PhaseView::kFlight,
            .phase_label = "Flight phase (Fig. 6)"};
  }
  TerrainSpec Terrain() const override { return TerrainParameter(); }
  // Ballistic flight: the angle of attack enters only the guard.
  bool FlowAffineInInput() const override { return true; }
  // B = 0 (the input is not in the flow): no probe flows, and no allocation on the simulator's path.
  void InputMatrixInto(const Eigen::VectorXd&, Eigen::MatrixXd& B) const override { B.setZero(); }
  int PhaseComponent() const override { return 3; }  // the phase is -ydot / g
  std::optional<std::string> FallReason(const Eigen::VectorXd& x, double h) const override;
  double Energy(const Eigen::VectorXd& x) const override;
  // The post-take-off state of the gait whose apex is (apex_height, apex_speed) on ground h,
  // under the constant angle of attack GaitInput(h).
  Eigen::VectorXd GaitGuess(double h) const override;
  Eigen::VectorXd GaitInput(double h) const override;
  // x, y and ydot: flight and stance conserve the energy, which then fixes xdot (> 0).
  std::vector<int> PeriodicStates() const override { return {0, 1, 3}; }

  // An apex of the flight phase: height above the datum and forward speed.
  struct Apex {
    double height = 0.0;
    double speed = 0.0;
  };
  Apex NominalApex() const { return {apex_height_, apex_speed_}; }
  // The next apex after landing on ground h with angle of attack alpha from apex `from`. Throws
  // std::runtime_error when the runner cannot land there, falls in stance or leaves it downward.
  Apex NextApex(const Apex& from, double alpha, double h) const;
  // The flight state at touchdown on ground h with angle alpha, falling from apex `from` (x = 0
  // at the apex), and the time since the apex.
  Eigen::VectorXd TouchdownState(const Apex& from, double alpha, double h, double* time_since_apex) const;
  // The angle of attack whose step onto ground h returns the same apex (Ernst, Geyer and
  // Blickhan's deadbeat condition), the root nearest `near`. Throws std::runtime_error when no
  // angle within the input limits does.
  double DeadbeatAngle(const Apex& apex, double h, double near) const;
  // Stance time of the touchdown state x with angle alpha (throws as Reset does).
  double StanceDuration(const Eigen::VectorXd& x, double alpha) const;

  template <typename T>
  VectorX<T> DoFlow(const VectorX<T>& x, const VectorX<T>& /*u*/) const {
    VectorX<T> xdot(4);
    xdot << x[2], x[3], ConstantLike(0.0, x[0]), ConstantLike(-g_, x[0]);
    return xdot;
  }
  template <typename T>
  T DoGuard(const VectorX<T>& x, const VectorX<T>& u, double h) const {
    using std::cos;
    return x[1] - l0_ * cos(u[0]) - h;
  }
  template <typename T>
  VectorX<T> DoReset(const VectorX<T>& x, const VectorX<T>& u) const;
  // Time since the apex. The paper matches a lift-off to the nominal point of equal height; height
  // is not monotonic over a flight (it rises to the apex and falls), vertical velocity is, and on
  // the nominal parabola both pick the same point of the ascent.
  template <typename T>
  T DoPhase(const VectorX<T>& x) const {
    return -x[3] / g_;
  }
  // Touchdown can only happen on the way down.
  template <typename T>
  T DoGuardActivation(const VectorX<T>& x) const {
    return -x[3];
  }

 private:
  // Stance state w = [px, py, vx, vy]: the mass relative to the foot and its velocity.
  template <typename T>
  Eigen::Matrix<T, 4, 1> StanceRate(const Eigen::Matrix<T, 4, 1>& w) const;
  // kStanceSteps RK4 steps over stance time `duration`, started at w0.
  template <typename T>
  Eigen::Matrix<T, 4, 1> IntegrateStance(const Eigen::Matrix<T, 4, 1>& w0, const T& duration) const;
  // Root of |p(T)|^2 = l0^2 on the discrete stance map and its slope dF/dT there.
  struct StanceTime {
    double duration;
    double slope;
  };
  StanceTime FindStanceTime(const Eigen::Vector4d& w0) const;

  double m_;
  double l0_;
  double k_;
  double g_;
  double apex_height_;
  double apex_speed_;
};

}  // namespace rlc
