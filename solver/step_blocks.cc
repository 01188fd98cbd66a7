#include "solver/step_blocks.h"

#include <set>
#include <stdexcept>
#include <unordered_map>

#include "models/autodiff.h"
#include "solver/collocation_point.h"

namespace rlc {
namespace {

// ---------------------------------------------------------------------------------------------
// Blocks whose rows are linear in the block's variables plus model functions evaluated at points
// that are linear maps of them: rows = L local + sum_terms coefficient * y_term(z_term(local)).

enum class ModelFunction { kGuard, kReset, kPhase, kActivation };

struct ModelTerm {
  ModelFunction function = ModelFunction::kGuard;
  double terrain = 0.0;  // for the guard
  int first_row = 0;
  double coefficient = 1.0;
  // Per entry of z = [x; u]: (local variable, coefficient) pairs (none for the input of a
  // function of the state alone).
  std::vector<std::vector<std::pair<int, double>>> z;
};

// z's entries for the groups x and (averaged) us, as local variables starting at `x_local` and the
// `u_locals`.
std::vector<std::vector<std::pair<int, double>>> ZMap(int nx, int nu, int x_local, const std::vector<int>& u_locals) {
  std::vector<std::vector<std::pair<int, double>>> z(nx + nu);
  for (int k = 0; k < nx; ++k) z[k].emplace_back(x_local + k, 1.0);
  for (int u_local : u_locals) {
    for (int k = 0; k < nu; ++k) z[nx + k].emplace_back(u_local + k, 1.0 / static_cast<double>(u_locals.size()));
  }
  return z;
}

class ModelTermsBlock final : public NlpBlock {
 public:
  ModelTermsBlock(const HybridModel& model, std::string description, std::vector<int> variables, int rows,
                  std::vector<ModelTerm> terms, Eigen::MatrixXd linear, double lower, double upper)
      : NlpBlock(std::move(description), std::move(variables), rows),
        model_(model),
        terms_(std::move(terms)),
        linear_(std::move(linear)) {
    SetBounds(lower, upper);
    std::set<int> used;
    for (const ModelTerm& t : terms_) {
      for (const auto& entry : t.z) {
        for (const auto& [local, coefficient] : entry) used.insert(local);
      }
    }
    std::vector<SparseEntry> pattern;
    for (int a : used) {
      for (int b : used) {
        if (b <= a) pattern.push_back({a, b});
      }
    }
    SetHessianPattern(std::move(pattern));
  }

  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    const int n = static_cast<int>(variables().size());
    const Eigen::Map<const Eigen::VectorXd> v(local, n);
    Eigen::Map<Eigen::VectorXd> out(rows, num_rows());
    out = linear_ * v;
    Eigen::MatrixXd dense = linear_;
    for (const ModelTerm& t : terms_) {
      const Derivatives d = Call(t, local, 1);
      out.segment(t.first_row, d.value.size()) += t.coefficient * d.value;
      for (std::size_t c = 0; c < t.z.size(); ++c) {
        for (const auto& [column, coefficient] : t.z[c]) {
          dense.block(t.first_row, column, d.value.size(), 1) += (t.coefficient * coefficient) * d.jacobian.col(c);
        }
      }
    }
    ScatterJacobian(dense, jacobian);
  }

  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    const int n = static_cast<int>(variables().size());
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    for (const ModelTerm& t : terms_) {
      const Derivatives d = Call(t, local, 2);
      const int nz = static_cast<int>(t.z.size());
      Eigen::MatrixXd weighted = Eigen::MatrixXd::Zero(nz, nz);
      for (std::size_t i = 0; i < d.hessian.size(); ++i) {
        const double w = weights[t.first_row + static_cast<int>(i)] * t.coefficient;
        if (w != 0.0) weighted += w * d.hessian[i];
      }
      for (int a = 0; a < nz; ++a) {
        for (int b = 0; b < nz; ++b) {
          for (const auto& [la, ca] : t.z[a]) {
            for (const auto& [lb, cb] : t.z[b]) dense(la, lb) += ca * cb * weighted(a, b);
          }
        }
      }
    }
    ScatterHessian(dense, hessian);
  }

 private:
  Derivatives Call(const ModelTerm& t, const double* local, int order) const {
    const int nx = model_.num_states(), nu = model_.num_inputs();
    Eigen::VectorXd x = Eigen::VectorXd::Zero(nx), u = Eigen::VectorXd::Zero(nu);
    for (int k = 0; k < nx + nu; ++k) {
      double value = 0.0;
      for (const auto& [column, coefficient] : t.z[k]) value += coefficient * local[column];
      (k < nx ? x[k] : u[k - nx]) = value;
    }
    switch (t.function) {
      case ModelFunction::kGuard: return model_.GuardDerivatives(x, u, t.terrain, order);
      case ModelFunction::kReset: return model_.ResetDerivatives(x, u, order);
      case ModelFunction::kPhase: return model_.PhaseDerivatives(x, order);
      case ModelFunction::kActivation: return model_.GuardActivationDerivatives(x, order);
    }
    throw std::logic_error("unknown model function");
  }

  const HybridModel& model_;
  std::vector<ModelTerm> terms_;
  Eigen::MatrixXd linear_;  // rows x variables
};

// A block of rows linear in its variables: rows = L local.
class LinearBlock final : public NlpBlock {
 public:
  LinearBlock(std::string description, std::vector<int> variables, Eigen::MatrixXd linear, double lower, double upper)
      : NlpBlock(std::move(description), std::move(variables), static_cast<int>(linear.rows())),
        linear_(std::move(linear)) {
    SetBounds(lower, upper);
    std::vector<SparseEntry> pattern;
    for (int r = 0; r < linear_.rows(); ++r) {
      for (int c = 0; c < linear_.cols(); ++c) {
        if (linear_(r, c) != 0.0) pattern.push_back({r, c});
      }
    }
    SetJacobianPattern(std::move(pattern));
  }
  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    Eigen::Map<Eigen::VectorXd>(rows, num_rows()) =
        linear_ * Eigen::Map<const Eigen::VectorXd>(local, static_cast<Eigen::Index>(variables().size()));
    ScatterJacobian(linear_, jacobian);
  }

 private:
  Eigen::MatrixXd linear_;
};

// ---------------------------------------------------------------------------------------------
// The jump condition. T is computed from the model's derivatives at c0 and p0, lifted into jets
// over the block's variables w = [x_c, u_c, u_before, dt_before, x_p, u_p]: first-order jets for
// the Jacobian, second-order ones (from the model's third derivatives) for the Hessian.

constexpr int kJumpCapacity = 48;

template <typename J>
J Variable(double value, int nw, int k) {
  if constexpr (JetOrder<J>::value == 1) {
    return J(value, nw, k);
  } else {
    return autodiff_detail::Seed2<kJumpCapacity>(value, nw, k);
  }
}

// A function of z (at positions `pos` in w; -1: not a variable of w) with its gradient and, for
// second order, its Hessian in z.
template <typename J>
J Lift(double value, const Eigen::VectorXd& gradient, const Eigen::MatrixXd* hessian, const std::vector<int>& pos,
       int nw) {
  Jet1<kJumpCapacity> first(value);
  first.n = nw;
  for (int k = 0; k < nw; ++k) first.d[k] = 0.0;
  for (std::size_t a = 0; a < pos.size(); ++a) {
    if (pos[a] >= 0) first.d[pos[a]] += gradient[a];
  }
  if constexpr (JetOrder<J>::value == 1) {
    return first;
  } else {
    J out(first);
    out.n = nw;
    for (int k = 0; k < nw; ++k) out.d[k] = Jet1<kJumpCapacity>(0.0);
    for (std::size_t a = 0; a < pos.size(); ++a) {
      if (pos[a] < 0) continue;
      Jet1<kJumpCapacity>& row = out.d[pos[a]];
      row.v += gradient[a];
      row.n = nw;
      for (int k = 0; k < nw; ++k) row.d[k] = 0.0;
      for (std::size_t b = 0; b < pos.size(); ++b) {
        if (pos[b] >= 0) row.d[pos[b]] += (*hessian)(a, b);
      }
    }
    return out;
  }
}

// The outputs of a model function as jets: order(J) needs derivatives of that order.
template <typename J>
VectorX<J> LiftValues(const Derivatives& d, const std::vector<int>& pos, int nw) {
  VectorX<J> out(d.value.size());
  for (Eigen::Index i = 0; i < d.value.size(); ++i) {
    out[i] = Lift<J>(d.value[i], d.jacobian.row(i).transpose(), d.hessian.empty() ? nullptr : &d.hessian[i], pos, nw);
  }
  return out;
}

// The model function's Jacobian (outputs x z) as jets: order(J) needs one order more.
template <typename J>
MatrixX<J> LiftJacobian(const Derivatives& d, const std::vector<int>& pos, int nw) {
  const Eigen::Index ny = d.value.size(), nz = d.jacobian.cols();
  MatrixX<J> out(ny, nz);
  for (Eigen::Index i = 0; i < ny; ++i) {
    for (Eigen::Index c = 0; c < nz; ++c) {
      out(i, c) = Lift<J>(d.jacobian(i, c), d.hessian[i].row(c).transpose(),
                          d.third.empty() ? nullptr : &d.third[i][c], pos, nw);
    }
  }
  return out;
}

template <typename J>
MatrixX<J> Product(const MatrixX<J>& a, const MatrixX<J>& b) {
  MatrixX<J> out(a.rows(), b.cols());
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < b.cols(); ++j) {
      J sum(0.0);
      for (Eigen::Index k = 0; k < a.cols(); ++k) sum += a(i, k) * b(k, j);
      out(i, j) = sum;
    }
  }
  return out;
}

class JumpRiccatiBlock final : public NlpBlock {
 public:
  JumpRiccatiBlock(const HybridModel& model, double nominal_terrain, double discount, const JumpVariables& v)
      : NlpBlock("jump riccati periodicity", Concat({v.x_c, v.u_c, v.u_before, v.dt_before, v.x_p, v.u_p, v.S_c, v.S_p}),
                 SymmetricSize(model.num_states())),
        model_(model),
        terrain_(nominal_terrain),
        discount_(discount),
        nx_(model.num_states()),
        nu_(model.num_inputs()),
        ns_(SymmetricSize(model.num_states())),
        nw_(2 * model.num_states() + 3 * model.num_inputs() + 1) {
    // The Hessian: every pair within w, and S_p with w (the rows are linear in S_c, and in S_p
    // for fixed w).
    std::vector<SparseEntry> pattern;
    for (int a = 0; a < nw_; ++a) {
      for (int b = 0; b <= a; ++b) pattern.push_back({a, b});
    }
    for (int e = 0; e < ns_; ++e) {
      for (int a = 0; a < nw_; ++a) pattern.push_back({SpLocal() + e, a});
    }
    SetHessianPattern(std::move(pattern));
  }

  void Evaluate(const double* local, double* rows, double* jacobian) const override {
    using J = Jet1<kJumpCapacity>;
    const MatrixX<J> T = Saltation<J>(local);
    const Eigen::MatrixXd Sp = SOf(local, SpLocal());
    const Eigen::MatrixXd Sc = SOf(local, ScLocal());
    MatrixX<J> TSpT = Product<J>(Product<J>(MatrixX<J>(T.transpose()), Sp.cast<J>()), T);
    const VectorX<J> packed = PackUpper(TSpT);
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(ns_, static_cast<Eigen::Index>(variables().size()));
    const Eigen::VectorXd sc = PackUpper(Sc);
    Eigen::MatrixXd Tv(nx_, nx_);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nx_; ++j) Tv(i, j) = T(i, j).v;
    }
    for (int e = 0; e < ns_; ++e) {
      rows[e] = sc[e] - discount_ * packed[e].v;
      for (int k = 0; k < packed[e].n; ++k) dense(e, k) = -discount_ * packed[e].d[k];
      dense(e, ScLocal() + e) = 1.0;
    }
    for (int f = 0; f < ns_; ++f) {
      Eigen::VectorXd unit = Eigen::VectorXd::Zero(ns_);
      unit[f] = 1.0;
      const Eigen::MatrixXd E = UnpackSymmetric<double>(unit, nx_);
      dense.col(SpLocal() + f) = -discount_ * PackUpper(Eigen::MatrixXd(Tv.transpose() * E * Tv));
    }
    ScatterJacobian(dense, jacobian);
  }

  void AddHessian(const double* local, const double* weights, double* hessian) const override {
    using J = Jet2<kJumpCapacity>;
    const MatrixX<J> T = Saltation<J>(local);
    const Eigen::MatrixXd Lambda = WeightMatrixOfPacked(Eigen::Map<const Eigen::VectorXd>(weights, ns_), nx_);
    // <Lambda, S_c - discount T' S_p T> = <Lambda, S_c> - discount <W, S_p>, W = T Lambda T'.
    const MatrixX<J> W = Product<J>(Product<J>(T, Lambda.cast<J>()), MatrixX<J>(T.transpose()));
    const Eigen::MatrixXd Sp = SOf(local, SpLocal());
    J weighted(0.0);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nx_; ++j) weighted += W(i, j) * Sp(i, j);
    }
    const int n = static_cast<int>(variables().size());
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    for (int a = 0; a < weighted.n; ++a) {
      for (int b = 0; b < weighted.d[a].n; ++b) dense(a, b) -= discount_ * weighted.d[a].d[b];
    }
    int e = 0;
    for (int i = 0; i < nx_; ++i) {
      for (int j = i; j < nx_; ++j, ++e) {
        // d <W, S_p> / d s_e = W_ii, or W_ij + W_ji off the diagonal; its gradient in w.
        const J inner = i == j ? W(i, i) : W(i, j) + W(j, i);
        for (int a = 0; a < inner.v.n; ++a) dense(SpLocal() + e, a) -= discount_ * inner.v.d[a];
      }
    }
    ScatterHessian(dense, hessian);
  }

 private:
  int XcLocal() const { return 0; }
  int UcLocal() const { return nx_; }
  int UbLocal() const { return nx_ + nu_; }
  int DtLocal() const { return nx_ + 2 * nu_; }
  int XpLocal() const { return nx_ + 2 * nu_ + 1; }
  int UpLocal() const { return 2 * nx_ + 2 * nu_ + 1; }
  int ScLocal() const { return nw_; }
  int SpLocal() const { return nw_ + ns_; }

  Eigen::MatrixXd SOf(const double* local, int first) const {
    return UnpackSymmetric<double>(Eigen::Map<const Eigen::VectorXd>(local + first, ns_), nx_);
  }

  // T = (I - f_p phi_x / (phi_x f_p)) (Delta_x (I + f_c t_x) + Delta_u udot t_x),
  // t_x = -g_x / (g_x f_c + g_u udot), udot = (u_c - u_before) / dt_before.
  template <typename J>
  MatrixX<J> Saltation(const double* local) const {
    const int nx = nx_, nu = nu_, nw = nw_;
    const int order = JetOrder<J>::value;
    const Eigen::Map<const Eigen::VectorXd> x_c(local + XcLocal(), nx), u_c(local + UcLocal(), nu),
        x_p(local + XpLocal(), nx), u_p(local + UpLocal(), nu);
    std::vector<int> at_c(nx + nu), at_p(nx + nu), at_p_state(nx + nu, -1);
    for (int k = 0; k < nx; ++k) {
      at_c[k] = XcLocal() + k;
      at_p[k] = XpLocal() + k;
      at_p_state[k] = XpLocal() + k;
    }
    for (int k = 0; k < nu; ++k) {
      at_c[nx + k] = UcLocal() + k;
      at_p[nx + k] = UpLocal() + k;
    }
    const VectorX<J> f_c = LiftValues<J>(model_.FlowDerivatives(x_c, u_c, order), at_c, nw);
    const VectorX<J> f_p = LiftValues<J>(model_.FlowDerivatives(x_p, u_p, order), at_p, nw);
    const MatrixX<J> g = LiftJacobian<J>(model_.GuardDerivatives(x_c, u_c, terrain_, order + 1), at_c, nw);
    const MatrixX<J> reset = LiftJacobian<J>(model_.ResetDerivatives(x_c, u_c, order + 1), at_c, nw);
    const MatrixX<J> phase = LiftJacobian<J>(model_.PhaseDerivatives(x_p, order + 1), at_p_state, nw);

    const J dt_before = Variable<J>(local[DtLocal()], nw, DtLocal());
    VectorX<J> udot(nu);
    for (int k = 0; k < nu; ++k) {
      udot[k] = (Variable<J>(u_c[k], nw, UcLocal() + k) - Variable<J>(local[UbLocal() + k], nw, UbLocal() + k)) /
                dt_before;
    }
    J guard_rate(0.0);
    for (int k = 0; k < nx; ++k) guard_rate += g(0, k) * f_c[k];
    for (int k = 0; k < nu; ++k) guard_rate += g(0, nx + k) * udot[k];
    MatrixX<J> moved = MatrixX<J>::Identity(nx, nx), timing(nu, nx);
    for (int j = 0; j < nx; ++j) {
      const J t_x = -g(0, j) / guard_rate;
      for (int i = 0; i < nx; ++i) moved(i, j) += f_c[i] * t_x;
      for (int k = 0; k < nu; ++k) timing(k, j) = udot[k] * t_x;
    }
    MatrixX<J> post = Product<J>(MatrixX<J>(reset.leftCols(nx)), moved);
    if (nu > 0) post += Product<J>(MatrixX<J>(reset.rightCols(nu)), timing);
    J phase_rate(0.0);
    for (int k = 0; k < nx; ++k) phase_rate += phase(0, k) * f_p[k];
    MatrixX<J> project = MatrixX<J>::Identity(nx, nx);
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < nx; ++j) project(i, j) -= f_p[i] * phase(0, j) / phase_rate;
    }
    return Product<J>(project, post);
  }

  const HybridModel& model_;
  double terrain_, discount_;
  int nx_, nu_, ns_, nw_;
};

}  // namespace

std::unique_ptr<NlpBlock> ImpactGuard(const HybridModel& model, double terrain, const std::string& name,
                                      VariableGroup x_c, VariableGroup u_c) {
  const std::string what = "guard, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x_c, nx, "x_c", what);
  RequireSize(u_c, nu, "u_c", what);
  ModelTerm guard{ModelFunction::kGuard, terrain, 0, 1.0, ZMap(nx, nu, 0, {nx})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x_c, u_c}), 1, std::vector<ModelTerm>{guard},
                                           Eigen::MatrixXd::Zero(1, nx + nu), 0.0, 0.0);
}

std::unique_ptr<NlpBlock> ImpactReset(const HybridModel& model, const std::string& name, VariableGroup x_plus,
                                      VariableGroup x_c, VariableGroup u_c) {
  const std::string what = "reset, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x_plus, nx, "x+", what);
  RequireSize(x_c, nx, "x_c", what);
  RequireSize(u_c, nu, "u_c", what);
  ModelTerm reset{ModelFunction::kReset, 0.0, 0, -1.0, ZMap(nx, nu, nx, {2 * nx})};
  Eigen::MatrixXd linear = Eigen::MatrixXd::Zero(nx, 2 * nx + nu);
  linear.leftCols(nx).setIdentity();
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x_plus, x_c, u_c}), nx, std::vector<ModelTerm>{reset},
                                           linear, 0.0, 0.0);
}

std::unique_ptr<NlpBlock> Projection(const HybridModel& model, const std::string& name, VariableGroup x_plus,
                                     VariableGroup x_p) {
  const std::string what = "projection, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x_plus, nx, "x+", what);
  RequireSize(x_p, nx, "x_p", what);
  const ModelTerm after{ModelFunction::kPhase, 0.0, 0, 1.0, ZMap(nx, nu, 0, {})};
  const ModelTerm on_tape{ModelFunction::kPhase, 0.0, 0, -1.0, ZMap(nx, nu, nx, {})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x_plus, x_p}), 1, std::vector<ModelTerm>{after, on_tape},
                                           Eigen::MatrixXd::Zero(1, 2 * nx), 0.0, 0.0);
}

std::unique_ptr<NlpBlock> PhaseAt(const HybridModel& model, double value, const std::string& name, VariableGroup x) {
  const std::string what = "phase, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x, nx, "x", what);
  const ModelTerm phase{ModelFunction::kPhase, 0.0, 0, 1.0, ZMap(nx, nu, 0, {})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x}), 1, std::vector<ModelTerm>{phase},
                                           Eigen::MatrixXd::Zero(1, nx), value, value);
}

std::unique_ptr<NlpBlock> Periodicity(const HybridModel& model, VariableGroup x_plus, VariableGroup x_p) {
  const std::string what = "periodicity of the nominal post-impact state";
  const int nx = model.num_states();
  RequireSize(x_plus, nx, "x+", what);
  RequireSize(x_p, nx, "x_p", what);
  const std::vector<int> components = model.PeriodicStates();
  Eigen::MatrixXd linear = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(components.size()), 2 * nx);
  for (std::size_t r = 0; r < components.size(); ++r) {
    linear(static_cast<Eigen::Index>(r), components[r]) = 1.0;
    linear(static_cast<Eigen::Index>(r), nx + components[r]) = -1.0;
  }
  return std::make_unique<LinearBlock>(what, Concat({x_plus, x_p}), linear, 0.0, 0.0);
}

std::unique_ptr<NlpBlock> JumpRiccati(const HybridModel& model, double nominal_terrain, double discount,
                                      const JumpVariables& v) {
  const std::string what = "jump riccati periodicity";
  const int nx = model.num_states(), nu = model.num_inputs(), ns = SymmetricSize(nx);
  RequireSize(v.x_c, nx, "x_c0", what);
  RequireSize(v.u_c, nu, "u_c0", what);
  RequireSize(v.u_before, nu, "u_c0-1", what);
  RequireSize(v.dt_before, 1, "dt_c0-1", what);
  RequireSize(v.x_p, nx, "x_p0", what);
  RequireSize(v.u_p, nu, "u_p0", what);
  RequireSize(v.S_c, ns, "S_c0", what);
  RequireSize(v.S_p, ns, "S_p0", what);
  if (2 * nx + 3 * nu + 1 > kJumpCapacity) {
    throw std::invalid_argument("the jump condition supports models with 2 states + 3 inputs + 1 <= " +
                                std::to_string(kJumpCapacity) + " (this one has " + std::to_string(nx) +
                                " states and " + std::to_string(nu) + " inputs)");
  }
  return std::make_unique<JumpRiccatiBlock>(model, nominal_terrain, discount, v);
}

std::unique_ptr<NlpBlock> KnotClearance(const HybridModel& model, double terrain, double margin,
                                        const std::string& name, VariableGroup x, VariableGroup u) {
  const std::string what = "clearance, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x, nx, "x", what);
  RequireSize(u, nu, "u", what);
  ModelTerm guard{ModelFunction::kGuard, terrain, 0, 1.0, ZMap(nx, nu, 0, {nx})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x, u}), 1, std::vector<ModelTerm>{guard},
                                           Eigen::MatrixXd::Zero(1, nx + nu), margin, kInfinity);
}

std::unique_ptr<NlpBlock> MidpointClearance(const HybridModel& model, double terrain, double margin,
                                            const std::string& name, VariableGroup x_m, VariableGroup u0,
                                            VariableGroup u1) {
  const std::string what = "clearance, " + name;
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x_m, nx, "x_m", what);
  RequireSize(u0, nu, "u_i", what);
  RequireSize(u1, nu, "u_i+1", what);
  ModelTerm guard{ModelFunction::kGuard, terrain, 0, 1.0, ZMap(nx, nu, 0, {nx, nx + nu})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x_m, u0, u1}), 1, std::vector<ModelTerm>{guard},
                                           Eigen::MatrixXd::Zero(1, nx + 2 * nu), margin, kInfinity);
}

std::unique_ptr<NlpBlock> ActivationKnot(const HybridModel& model, int knot, VariableGroup x) {
  const std::string what = "guard activation at knot " + std::to_string(knot);
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x, nx, "x", what);
  ModelTerm activation{ModelFunction::kActivation, 0.0, 0, 1.0, ZMap(nx, nu, 0, {})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x}), 1, std::vector<ModelTerm>{activation},
                                           Eigen::MatrixXd::Zero(1, nx), 0.0, 0.0);
}

std::unique_ptr<NlpBlock> PhaseAdvance(const HybridModel& model, double min_advance, int segment,
                                       VariableGroup x0, VariableGroup x1) {
  const std::string what = "phase advance, segment " + std::to_string(segment);
  const int nx = model.num_states(), nu = model.num_inputs();
  RequireSize(x0, nx, "x_i", what);
  RequireSize(x1, nx, "x_i+1", what);
  const ModelTerm later{ModelFunction::kPhase, 0.0, 0, 1.0, ZMap(nx, nu, nx, {})};
  const ModelTerm earlier{ModelFunction::kPhase, 0.0, 0, -1.0, ZMap(nx, nu, 0, {})};
  return std::make_unique<ModelTermsBlock>(model, what, Concat({x0, x1}), 1, std::vector<ModelTerm>{later, earlier},
                                           Eigen::MatrixXd::Zero(1, 2 * nx), min_advance, kInfinity);
}

std::unique_ptr<NlpBlock> DurationRatio(double ratio, int segment, VariableGroup dt0, VariableGroup dt1,
                                        double expected) {
  const std::string what =
      "duration ratio, segments " + std::to_string(segment) + "-" + std::to_string(segment + 1);
  RequireSize(dt0, 1, "dt_i", what);
  RequireSize(dt1, 1, "dt_i+1", what);
  Eigen::MatrixXd linear(2, 2);
  linear << ratio * expected, -1.0, -1.0, ratio / expected;
  return std::make_unique<LinearBlock>(what, Concat({dt0, dt1}), linear, 0.0, kInfinity);
}

}  // namespace rlc
