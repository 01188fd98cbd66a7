#pragma once
// The hybrid model of the paper's eqs. (1)-(4): one continuous mode with flow f(x, u), a guard
// phi(x, u, h) that reaches zero at impact on terrain of parameter h (positive before it), a reset
// Delta(x-, u-) to the post-impact state, and a scalar phase coordinate used by the projection Pi
// (post-impact states are matched to the nominal tape point of equal phase).
//
// The solver needs first and second derivatives of f, phi, Delta and the phase. Models that can be
// written in closed form derive from AutoDiffModel (below) and get all of them from automatic
// differentiation; a model whose reset is itself an integration (SLIP) supplies them directly.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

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

// The given parameters completed with the specs' defaults, each checked against its open interval
// (InputError naming "/model/parameters/<name>", also for a name that is not a parameter of
// `model_name`).
std::map<std::string, double> ParametersWithDefaults(const std::vector<ParameterSpec>& specs,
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

// A vector function y(z) of z = [x; u], with its Jacobian and (when asked) Hessians.
struct Derivatives {
  Eigen::VectorXd value;
  Eigen::MatrixXd jacobian;              // rows: outputs, columns: z = [x; u]
  std::vector<Eigen::MatrixXd> hessian;  // one (nz x nz) matrix per output; empty below order 2
};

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
  virtual TerrainSpec Terrain() const = 0;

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

  // Derivatives with respect to z = [x; u]; `order` is 1 or 2.
  virtual Derivatives FlowDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                      int order) const = 0;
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

// Derives every derivative of HybridModel from templated closed forms in Derived:
//   template <typename T> VectorX<T> DoFlow(const VectorX<T>& x, const VectorX<T>& u) const;
//   template <typename T> T DoGuard(const VectorX<T>& x, const VectorX<T>& u, double h) const;
//   template <typename T> VectorX<T> DoReset(const VectorX<T>& x, const VectorX<T>& u) const;
//   template <typename T> T DoPhase(const VectorX<T>& x) const;
//   template <typename T> T DoGuardActivation(const VectorX<T>& x) const;
template <class Derived>
class AutoDiffModel : public HybridModel {
 public:
  using HybridModel::HybridModel;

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

  Derivatives FlowDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                              int order) const override {
    return Differentiate(x, u, order, [this](const auto& xs, const auto& us) {
      return self().DoFlow(xs, us);
    });
  }
  Derivatives GuardDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h,
                               int order) const override {
    return Differentiate(x, u, order, [this, h](const auto& xs, const auto& us) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      VectorX<T> y(1);
      y[0] = self().DoGuard(xs, us, h);
      return y;
    });
  }
  Derivatives ResetDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                               int order) const override {
    return Differentiate(x, u, order, [this](const auto& xs, const auto& us) {
      return self().DoReset(xs, us);
    });
  }
  double GuardActivation(const Eigen::VectorXd& x) const override {
    return self().template DoGuardActivation<double>(x);
  }
  Derivatives GuardActivationDerivatives(const Eigen::VectorXd& x, int order) const override {
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(num_inputs());
    return Differentiate(x, u, order, [this](const auto& xs, const auto& /*us*/) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      VectorX<T> y(1);
      y[0] = self().DoGuardActivation(xs);
      return y;
    });
  }
  Derivatives PhaseDerivatives(const Eigen::VectorXd& x, int order) const override {
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(num_inputs());
    return Differentiate(x, u, order, [this](const auto& xs, const auto& /*us*/) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      VectorX<T> y(1);
      y[0] = self().DoPhase(xs);
      return y;
    });
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }

  // Evaluates fn(x, u) with AD of the requested order, z = [x; u] as the variables.
  template <typename Fn>
  Derivatives Differentiate(const Eigen::VectorXd& x, const Eigen::VectorXd& u, int order,
                            const Fn& fn) const {
    const int nx = num_states();
    const int nz = nx + num_inputs();
    Eigen::VectorXd z(nz);
    z << x, u;
    Derivatives out;
    if (order <= 1) {
      const VectorX<AD1> zs = SeedAD1(z);
      const VectorX<AD1> y = fn(VectorX<AD1>(zs.head(nx)), VectorX<AD1>(zs.tail(nz - nx)));
      out.value = ValuesOf(y);
      out.jacobian = JacobianOf(y, nz);
      return out;
    }
    const VectorX<AD2> zs = SeedAD2(z);
    const VectorX<AD2> y = fn(VectorX<AD2>(zs.head(nx)), VectorX<AD2>(zs.tail(nz - nx)));
    out.value.resize(y.size());
    out.jacobian.resize(y.size(), nz);
    out.hessian.resize(y.size());
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      SecondOrder s = SecondOrderOf(y[i], nz);
      out.value[i] = s.value;
      out.jacobian.row(i) = s.gradient.transpose();
      out.hessian[i] = std::move(s.hessian);
    }
    return out;
  }
};

}  // namespace rlc
