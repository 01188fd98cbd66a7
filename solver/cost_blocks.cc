#include "solver/cost_blocks.h"

#include <stdexcept>

#include "solver/collocation_point.h"

namespace rlc {
namespace {

// q = e' S e with e = x+ - x_p, over local variables [x+, x_p, S] starting at `first`: its value,
// gradient and Hessian (scaled by `sign`) added into the block's dense arrays.
struct Quadratic {
  int nx;
  int first;

  double Value(const double* local) const {
    const Eigen::VectorXd e = Error(local);
    return e.dot(S(local) * e);
  }
  void AddGradient(const double* local, double sign, double* gradient) const {
    const Eigen::VectorXd e = Error(local);
    const Eigen::VectorXd Se = S(local) * e;
    for (int k = 0; k < nx; ++k) {
      gradient[first + k] += sign * 2.0 * Se[k];
      gradient[first + nx + k] -= sign * 2.0 * Se[k];
    }
    const Eigen::VectorXd ee = PackedInnerProducts(e * e.transpose());
    for (int k = 0; k < ee.size(); ++k) gradient[first + 2 * nx + k] += sign * ee[k];
  }
  void AddHessian(const double* local, double weight, Eigen::MatrixXd* h) const {
    const Eigen::VectorXd e = Error(local);
    const Eigen::MatrixXd Sm = S(local);
    // d^2 q / de^2 = 2 S, with e = x+ - x_p.
    h->block(first, first, nx, nx) += 2.0 * weight * Sm;
    h->block(first + nx, first + nx, nx, nx) += 2.0 * weight * Sm;
    h->block(first + nx, first, nx, nx) -= 2.0 * weight * Sm;
    h->block(first, first + nx, nx, nx) -= 2.0 * weight * Sm;
    // d^2 q / ds_ab de_c = kappa_ab (delta_ac e_b + e_a delta_bc), kappa 1 on the diagonal, 2 off it.
    int s = first + 2 * nx;
    for (int a = 0; a < nx; ++a) {
      for (int b = a; b < nx; ++b, ++s) {
        const double kappa = a == b ? 1.0 : 2.0;
        for (int c = 0; c < nx; ++c) {
          const double d = weight * kappa * ((a == c ? e[b] : 0.0) + (b == c ? e[a] : 0.0));
          (*h)(s, first + c) += d;
          (*h)(first + c, s) += d;
          (*h)(s, first + nx + c) -= d;
          (*h)(first + nx + c, s) -= d;
        }
      }
    }
  }
  Eigen::VectorXd Error(const double* local) const {
    return Eigen::Map<const Eigen::VectorXd>(local + first, nx) - Eigen::Map<const Eigen::VectorXd>(local + first + nx, nx);
  }
  Eigen::MatrixXd S(const double* local) const {
    return UnpackSymmetric<double>(Eigen::Map<const Eigen::VectorXd>(local + first + 2 * nx, SymmetricSize(nx)), nx);
  }
};

class QuadraticBlock final : public NlpBlock {
 public:
  // rows[0] = offset_coefficient * local[0] (when with_offset) + sign * q.
  QuadraticBlock(std::string description, std::vector<int> variables, int nx, bool with_offset, double sign,
                 double lower, double upper)
      : NlpBlock(std::move(description), std::move(variables), 1),
        quadratic_{nx, with_offset ? 1 : 0},
        with_offset_(with_offset),
        sign_(sign) {
    SetBounds(lower, upper);
    std::vector<SparseEntry> pattern;
    const int n = static_cast<int>(this->variables().size());
    for (int a = quadratic_.first; a < n; ++a) {
      for (int b = quadratic_.first; b <= a; ++b) pattern.push_back({a, b});
    }
    SetHessianPattern(std::move(pattern));
  }
  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    const int n = static_cast<int>(variables().size());
    for (int k = 0; k < n; ++k) jacobian[k] = 0.0;
    rows[0] = sign_ * quadratic_.Value(local);
    if (with_offset_) {
      rows[0] += local[0];
      jacobian[0] = 1.0;
    }
    quadratic_.AddGradient(local, sign_, jacobian);
  }
  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    const int n = static_cast<int>(variables().size());
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    quadratic_.AddHessian(local, sign_ * weights[0], &dense);
    ScatterHessian(dense, hessian);
  }

 private:
  Quadratic quadratic_;
  bool with_offset_;
  double sign_;
};

class LinearCostBlock final : public NlpBlock {
 public:
  LinearCostBlock(std::string description, int variable) : NlpBlock(std::move(description), {variable}, 1) {}
  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    rows[0] = local[0];
    jacobian[0] = 1.0;
  }
};

class EffortBlock final : public NlpBlock {
 public:
  EffortBlock(std::string description, std::vector<int> variables, int nu)
      : NlpBlock(std::move(description), std::move(variables), 1), nu_(nu) {
    SetHessianPattern(DenseLowerTriangle());
  }
  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    const double dt = local[2 * nu_];
    double sum = 0.0;
    for (int k = 0; k < nu_; ++k) {
      const double a = local[k], b = local[nu_ + k];
      sum += a * a + a * b + b * b;
      jacobian[k] = dt * (2.0 * a + b) / 3.0;
      jacobian[nu_ + k] = dt * (a + 2.0 * b) / 3.0;
    }
    rows[0] = dt * sum / 3.0;
    jacobian[2 * nu_] = sum / 3.0;
  }
  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    const int n = 2 * nu_ + 1;
    const double dt = local[2 * nu_], w = weights[0];
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    for (int k = 0; k < nu_; ++k) {
      const double a = local[k], b = local[nu_ + k];
      dense(k, k) += w * 2.0 * dt / 3.0;
      dense(nu_ + k, nu_ + k) += w * 2.0 * dt / 3.0;
      dense(nu_ + k, k) += w * dt / 3.0;
      dense(k, nu_ + k) += w * dt / 3.0;
      dense(2 * nu_, k) += w * (2.0 * a + b) / 3.0;
      dense(k, 2 * nu_) += w * (2.0 * a + b) / 3.0;
      dense(2 * nu_, nu_ + k) += w * (a + 2.0 * b) / 3.0;
      dense(nu_ + k, 2 * nu_) += w * (a + 2.0 * b) / 3.0;
    }
    ScatterHessian(dense, hessian);
  }

 private:
  int nu_;
};

}  // namespace

std::unique_ptr<NlpBlock> SampleCost(int num_states, const std::string& name, VariableGroup x_plus,
                                     VariableGroup x_p, VariableGroup S_p) {
  const std::string what = "cost-to-go, " + name;
  RequireSize(x_plus, num_states, "x+", what);
  RequireSize(x_p, num_states, "x_p", what);
  RequireSize(S_p, SymmetricSize(num_states), "S_p", what);
  return std::make_unique<QuadraticBlock>(what, Concat({x_plus, x_p, S_p}), num_states, false, 1.0, 0.0, 0.0);
}

std::unique_ptr<NlpBlock> EpigraphBound(int num_states, const std::string& name, VariableGroup t,
                                        VariableGroup x_plus, VariableGroup x_p, VariableGroup S_p) {
  const std::string what = "worst-case bound, " + name;
  RequireSize(t, 1, "t", what);
  RequireSize(x_plus, num_states, "x+", what);
  RequireSize(x_p, num_states, "x_p", what);
  RequireSize(S_p, SymmetricSize(num_states), "S_p", what);
  return std::make_unique<QuadraticBlock>(what, Concat({t, x_plus, x_p, S_p}), num_states, true, -1.0, 0.0, kInfinity);
}

std::unique_ptr<NlpBlock> LinearCost(const std::string& name, VariableGroup t) {
  RequireSize(t, 1, "t", name);
  return std::make_unique<LinearCostBlock>(name, t[0]);
}

std::unique_ptr<NlpBlock> Effort(int num_inputs, int segment, VariableGroup u0, VariableGroup u1, VariableGroup dt) {
  const std::string what = "effort, segment " + std::to_string(segment);
  RequireSize(u0, num_inputs, "u_i", what);
  RequireSize(u1, num_inputs, "u_i+1", what);
  RequireSize(dt, 1, "dt_i", what);
  return std::make_unique<EffortBlock>(what, Concat({u0, u1, dt}), num_inputs);
}

double SampleCostValue(const Eigen::VectorXd& x_plus, const Eigen::VectorXd& x_p, const Eigen::MatrixXd& S) {
  const Eigen::VectorXd e = x_plus - x_p;
  return e.dot(S * e);
}

}  // namespace rlc
