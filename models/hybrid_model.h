#pragma once
// The hybrid model of the paper's eqs. (1)-(4): one continuous mode with flow f(x, u), a guard
// phi(x, u, h) that reaches zero at impact on terrain of parameter h (positive before it), a reset
// Delta(x-, u-) to the post-impact state, and a scalar phase coordinate used by the projection Pi
// (post-impact states are matched to the nominal tape point of equal phase).
//
// The solver needs derivatives of f, phi, Delta and the phase: first and second order for the
// constraints' Jacobian (the Riccati constraints contain A = df/dx), and one order more for the
// exact Hessian of the Lagrangian. Models written as templated closed forms (or, like the SLIP's
// stance, as a templated integration) derive from AutoDiffModel (below) and get all of them from
// automatic differentiation with Jets (models/autodiff.h).

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "common/enum_names.h"
#include "models/autodiff.h"

namespace rlc {

// One physical parameter: its default, the open interval it must lie in, and what it means.
struct ParameterSpec {
  std::string name;
  double default_value;
  double lower;  // exclusive
  double upper;  // exclusive
  std::string unit;
  std::string description;
};

// A relation between two parameters that their intervals cannot say: left < factor x right, or
// left > factor x right (the compass gait's b < l). Declared by the model beside its specs, it is
// checked by ParametersWithDefaults and published with the model (GET /api/v1/models), where the
// viewer checks it too. `requirement` is the error's text before "(got ...)".
struct ParameterRelation {
  enum class Comparison { kLess, kGreater };
  std::string left;
  Comparison comparison;
  double factor;
  std::string right;
  std::string requirement;
};
constexpr auto JsonNames(ParameterRelation::Comparison) {
  using enum ParameterRelation::Comparison;
  return std::to_array<std::pair<ParameterRelation::Comparison, const char*>>({{kLess, "<"}, {kGreater, ">"}});
}

// The given parameters completed with the specs' defaults, each checked against its open interval
// and then the relations (InputError naming "/model/parameters/<name>", also for a name that is
// not a parameter of `model_name`).
std::map<std::string, double> ParametersWithDefaults(const std::vector<ParameterSpec>& specs,
                                                     const std::vector<ParameterRelation>& relations,
                                                     const std::map<std::string, double>& given,
                                                     const std::string& model_name);

// What the terrain parameter h of the guard is for this model.
struct TerrainSpec {
  std::string parameter;           // "slope" or "height"
  std::string si_unit;             // "rad" or "m"; h is always passed in this unit
  std::vector<std::string> units;  // units a problem may state it in ("deg", "rad"; "m")
  double lower;                    // physically meaningful range, in si_unit
  double upper;
};

// How the viewer presents the model, so that it names no model: its words for a step's events and
// the figures of its phase tab (published with the model by ViewerJson, below). The defaults are
// the paper's walker's: an impact with an instantaneous reset, each coordinate against its rate
// (Fig. 9). A model whose event is not an impact declares its own (the SLIP: touchdown, lift-off,
// the whole stance as the reset, its flight drawn as in Fig. 6).
struct ViewerSpec {
  enum class PhaseView { kCoordinates, kFlight };
  std::string impact = "impact";            // the guard's event
  std::string pre_impact = "pre-impact";    // the state at it
  std::string post_impact = "post-impact";  // the state after the reset
  std::string resets = "impacts";           // the resets, the gaps of a recorded trajectory
  // What a recorded step holds, for a reset that is not an instant (else empty): the rollouts say it.
  std::string recording;
  // The phase tab: each coordinate against its rate, or (kFlight) a point mass's flight against its
  // vertical velocity, the phase of the flight (states y, xdot, ydot); and the tab's label.
  PhaseView phase_view = PhaseView::kCoordinates;
  std::string phase_label = "Phase portraits";
};
constexpr auto JsonNames(ViewerSpec::PhaseView) {
  using enum ViewerSpec::PhaseView;
  return std::to_array<std::pair<ViewerSpec::PhaseView, const char*>>({{kCoordinates, "coordinates"}, {kFlight, "flight"}});
}

// An input clipped to its limits [lower, upper]: the one definition of the clip, for the solver's
// start, the tracking controller and the integration's held branches (a NaN demand stays NaN).
inline double ClipToLimits(double v, double lower, double upper) { return std::min(std::max(v, lower), upper); }

class HybridModel {
 public:
  HybridModel(std::string name, int num_states, int num_inputs, std::vector<ParameterSpec> specs,
              std::map<std::string, double> parameters, Eigen::VectorXd input_lower,
              Eigen::VectorXd input_upper);
  virtual ~HybridModel() = default;
  HybridModel(const HybridModel&) = delete;
  HybridModel& operator=(const HybridModel&) = delete;

  const std::string& name() const { return name_; }
  int num_states() const { return num_states_; }
  int num_inputs() const { return num_inputs_; }
  const std::vector<ParameterSpec>& parameter_specs() const { return specs_; }
  const std::map<std::string, double>& parameters() const { return parameters_; }
  double parameter(const std::string& name) const { return parameters_.at(name); }
  const Eigen::VectorXd& input_lower() const { return input_lower_; }
  const Eigen::VectorXd& input_upper() const { return input_upper_; }
  Eigen::VectorXd ClipInput(const Eigen::VectorXd& u) const;

  virtual std::vector<std::string> StateNames() const = 0;
  virtual std::vector<std::string> InputNames() const = 0;
  // The units of the states and inputs ("rad", "m/s", "N m"), for reports and figures.
  virtual std::vector<std::string> StateUnits() const = 0;
  virtual std::vector<std::string> InputUnits() const = 0;
  virtual TerrainSpec Terrain() const = 0;
  // What the viewer needs to draw the model: {"type": "links", ...} (a planar link tree, drawn by
  // forward kinematics from the state) or {"type": "spring_leg", "rest_length": l0} (a point mass
  // on a massless spring leg).
  virtual nlohmann::json DrawingJson() const = 0;
  // The viewer's words and phase figures for the model (a walker's unless it says otherwise).
  virtual ViewerSpec Viewer() const { return {}; }

  // Values, on the hot paths of the simulator.
  virtual Eigen::VectorXd Flow(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const = 0;
  virtual double Guard(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h) const = 0;
  virtual Eigen::VectorXd Reset(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const = 0;
  virtual double Phase(const Eigen::VectorXd& x) const = 0;
  // The simulator's value-only fast path (no derivatives). FlowInto writes f(x, u) into `xdot`
  // (already sized); a model may override it to allocate nothing. FlowAffineInInput says that
  // f(x, u) = a(x) + b(x) u, so that B = df/du is exactly a difference of two flows, which the
  // simulator's controller uses instead of differentiating.
  virtual void FlowInto(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const {
    xdot = Flow(x, u);
  }
  virtual bool FlowAffineInInput() const { return false; }
  // For a flow affine in u: B = df/du at x into `B` (sized), column j the difference of the flows
  // at u = kInputProbe e_j and u = 0, divided by kInputProbe. A large probe (a power of two, so
  // that the division is exact) keeps the rounding of the difference at the level of B's own. A
  // model may override it with B in closed form (the same to rounding) or sharing the work of the
  // two flows.
  static constexpr double kInputProbe = 1024.0;
  virtual void InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const;
  // The one state component that Phase reads, or -1 (then Phase may read them all): the phase
  // search on a tape interpolates that component alone.
  virtual int PhaseComponent() const { return -1; }

  // Derivatives with respect to z = [x; u]; `order` is 1, 2 or 3.
  virtual Derivatives FlowDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                      int order) const = 0;
  // The Hessian in z of <m, f(z)> + <K, df/dz(z)> (m: nx weights, K: nx x nz): the curvature of the
  // flow terms of the Lagrangian (the Riccati defects weigh A and B = df/dz).
  virtual Eigen::MatrixXd FlowCurvature(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                        const Eigen::VectorXd& m, const Eigen::MatrixXd& K) const = 0;
  virtual Derivatives GuardDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h,
                                       int order) const = 0;
  virtual Derivatives ResetDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                       int order) const = 0;
  virtual Derivatives PhaseDerivatives(const Eigen::VectorXd& x, int order) const = 0;

  // Where the guard is armed: a zero crossing of the guard counts as an impact only where the
  // activation is positive (the compass gait's swing foot must be ahead of the stance foot, so
  // early-swing scuffing is ignored, as in Drake). The program places a knot where it crosses zero.
  virtual double GuardActivation(const Eigen::VectorXd& x) const = 0;
  virtual Derivatives GuardActivationDerivatives(const Eigen::VectorXd& x, int order) const = 0;
  bool GuardActive(const Eigen::VectorXd& x) const { return GuardActivation(x) > 0.0; }
  // Why the robot has fallen at x during a step on terrain h, or nullopt while it is upright.
  virtual std::optional<std::string> FallReason(const Eigen::VectorXd& x, double h) const = 0;
  // Why the impact at pre-impact state x cannot happen physically (the impulse pulls the foot into
  // the ground, the old stance foot does not leave it), with the values; nullopt when it can, or
  // when the model does not check.
  virtual std::optional<std::string> ImpactFault(const Eigen::VectorXd& /*x*/, const Eigen::VectorXd& /*u*/) const {
    return std::nullopt;
  }
  // Total mechanical energy (for invariant tests and diagnostics).
  virtual double Energy(const Eigen::VectorXd& x) const = 0;
  // A post-impact state near which an unforced periodic gait on terrain h is to be found (the
  // starting point of the Newton search on the return map).
  virtual Eigen::VectorXd GaitGuess(double terrain) const = 0;
  // The state components the periodicity constraint of the program holds. A component that a
  // conserved quantity already fixes is left out (the SLIP's xdot, by its energy), or the
  // constraints are linearly dependent and Ipopt's multipliers grow without bound.
  virtual std::vector<int> PeriodicStates() const;
  // The constant input of that unforced gait (zero torque for the compass gait; the SLIP's fixed
  // angle of attack).
  virtual Eigen::VectorXd GaitInput(double /*terrain*/) const { return Eigen::VectorXd::Zero(num_inputs()); }

  // f, A = df/dx and B = df/du at (x, u).
  void Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::MatrixXd* A,
                 Eigen::MatrixXd* B) const;

 private:
  std::string name_;
  int num_states_;
  int num_inputs_;
  std::vector<ParameterSpec> specs_;
  std::map<std::string, double> parameters_;
  Eigen::VectorXd input_lower_;
  Eigen::VectorXd input_upper_;
};

// The model's Viewer() as GET /api/v1/models and a solve's phase data publish it: {"words":
// {"impact", "pre_impact", "post_impact", "resets", "terrain"}, "recording", "phase": {"view",
// "label"}}, "terrain" naming the terrain's values as figures do ("slopes", "ground heights").
nlohmann::json ViewerJson(const HybridModel& model);

// Derives every derivative of HybridModel from templated closed forms in Derived:
//   template <typename T> VectorX<T> DoFlow(const VectorX<T>& x, const VectorX<T>& u) const;
//   template <typename T> T DoGuard(const VectorX<T>& x, const VectorX<T>& u, double h) const;
//   template <typename T> VectorX<T> DoReset(const VectorX<T>& x, const VectorX<T>& u) const;
//   template <typename T> T DoPhase(const VectorX<T>& x) const;
//   template <typename T> T DoGuardActivation(const VectorX<T>& x) const;
// each instantiated for double and the Jets of capacity Cap (>= num_states + num_inputs).
template <class Derived, int Cap>
class AutoDiffModel : public HybridModel {
 public:
  using HybridModel::HybridModel;
  static constexpr int kJetCapacity = Cap;

  Eigen::VectorXd Flow(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const override {
    return self().template DoFlow<double>(x, u);
  }
  double Guard(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h) const override {
    return self().template DoGuard<double>(x, u, h);
  }
  Eigen::VectorXd Reset(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const override {
    return self().template DoReset<double>(x, u);
  }
  double Phase(const Eigen::VectorXd& x) const override {
    return self().template DoPhase<double>(x);
  }
  double GuardActivation(const Eigen::VectorXd& x) const override {
    return self().template DoGuardActivation<double>(x);
  }

  Derivatives FlowDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                              int order) const override {
    return Differentiate<Cap>(Stack(x, u), order, [this](const auto& z) {
      return self().DoFlow(StateOf(z), InputOf(z));
    });
  }
  Eigen::MatrixXd FlowCurvature(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                const Eigen::VectorXd& m, const Eigen::MatrixXd& K) const override {
    return WeightedCurvature<Cap>(Stack(x, u), m, K, [this](const auto& z) {
      return self().DoFlow(StateOf(z), InputOf(z));
    });
  }
  Derivatives GuardDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h,
                               int order) const override {
    return Differentiate<Cap>(Stack(x, u), order, [this, h](const auto& z) {
      return One(self().DoGuard(StateOf(z), InputOf(z), h));
    });
  }
  Derivatives ResetDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                               int order) const override {
    return Differentiate<Cap>(Stack(x, u), order, [this](const auto& z) {
      return self().DoReset(StateOf(z), InputOf(z));
    });
  }
  // Functions of the state alone are differentiated in z = [x; u] as well (zero in u), so that
  // every Derivatives has the same columns.
  Derivatives GuardActivationDerivatives(const Eigen::VectorXd& x, int order) const override {
    return Differentiate<Cap>(Stack(x, Eigen::VectorXd::Zero(num_inputs())), order,
                              [this](const auto& z) { return One(self().DoGuardActivation(StateOf(z))); });
  }
  Derivatives PhaseDerivatives(const Eigen::VectorXd& x, int order) const override {
    return Differentiate<Cap>(Stack(x, Eigen::VectorXd::Zero(num_inputs())), order,
                              [this](const auto& z) { return One(self().DoPhase(StateOf(z))); });
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
  static Eigen::VectorXd Stack(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    Eigen::VectorXd z(x.size() + u.size());
    z << x, u;
    return z;
  }
  template <typename T>
  VectorX<T> StateOf(const VectorX<T>& z) const {
    return z.head(num_states());
  }
  template <typename T>
  VectorX<T> InputOf(const VectorX<T>& z) const {
    return z.tail(num_inputs());
  }
  template <typename T>
  static VectorX<T> One(const T& value) {
    VectorX<T> y(1);
    y[0] = value;
    return y;
  }
};

}  // namespace rlc
