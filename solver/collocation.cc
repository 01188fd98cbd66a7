#include "solver/collocation.h"

#include <functional>

#include "solver/lifted_model.h"

namespace rlc {
namespace {

AD1 LiftActivation(const HybridModel& model, const VectorX<AD1>& x, int num_local) {
  const Derivatives d = model.GuardActivationDerivatives(Values(x), 1);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(num_local);
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    if (x[k].derivatives().size() == num_local) grad += d.jacobian(0, k) * x[k].derivatives();
  }
  return AD1(d.value[0], grad);
}

using Rows = std::function<void(const VectorX<AD1>& local, VectorX<AD1>* out)>;

// A block defined by a function of its local variables, with one pair of bounds for all rows.
class FunctionBlock final : public NlpBlock {
 public:
  FunctionBlock(std::string description, std::vector<int> variables, int num_rows, Rows rows,
                double lower = 0.0, double upper = 0.0)
      : NlpBlock(std::move(description), std::move(variables), num_rows), rows_(std::move(rows)) {
    SetBounds(lower, upper);
  }
  void Evaluate(const VectorX<AD1>& local, VectorX<AD1>* out) const override { rows_(local, out); }

 private:
  Rows rows_;
};

std::unique_ptr<NlpBlock> Make(std::string description, std::vector<int> vars, int rows, Rows fn,
                               double lower = 0.0, double upper = 0.0) {
  return std::make_unique<FunctionBlock>(std::move(description), std::move(vars), rows,
                                         std::move(fn), lower, upper);
}

// The segment's variables, sliced out of a local vector that starts with [x_i, u_i, x_i+1, u_i+1, dt].
struct Segment {
  VectorX<AD1> x0, u0, x1, u1;
  AD1 dt;
};
Segment SliceSegment(const VectorX<AD1>& local, int nx, int nu) {
  return {local.segment(0, nx), local.segment(nx, nu), local.segment(nx + nu, nx),
          local.segment(2 * nx + nu, nu), local[2 * (nx + nu)]};
}

// The midpoint from knot values and rates (eqs. 8-10).
HermiteSimpsonPoint MidpointFrom(const Segment& s, const VectorX<AD1>& f0, const VectorX<AD1>& f1) {
  HermiteSimpsonPoint p;
  const Eigen::Index nx = s.x0.size(), nu = s.u0.size();
  p.x.resize(nx);
  p.xdot.resize(nx);
  p.u.resize(nu);
  for (Eigen::Index k = 0; k < nx; ++k) {
    p.x[k] = 0.5 * (s.x0[k] + s.x1[k]) + s.dt * (f0[k] - f1[k]) / 8.0;
    p.xdot[k] = -1.5 * (s.x0[k] - s.x1[k]) / s.dt - 0.25 * (f0[k] + f1[k]);
  }
  for (Eigen::Index k = 0; k < nu; ++k) p.u[k] = 0.5 * (s.u0[k] + s.u1[k]);
  return p;
}

MatrixX<AD1> StateColumns(const MatrixX<AD1>& jacobian, int nx) { return jacobian.leftCols(nx); }
MatrixX<AD1> InputColumns(const MatrixX<AD1>& jacobian, int nx) {
  return jacobian.rightCols(jacobian.cols() - nx);
}

void CopyInto(const VectorX<AD1>& from, VectorX<AD1>* out) {
  for (Eigen::Index k = 0; k < from.size(); ++k) (*out)[k] = from[k];
}

}  // namespace

HermiteSimpsonPoint Midpoint(const HybridModel& model, const VectorX<AD1>& local, int num_local) {
  const Segment s = SliceSegment(local, model.num_states(), model.num_inputs());
  return MidpointFrom(s, LiftFlow(model, s.x0, s.u0, num_local, false).value,
                      LiftFlow(model, s.x1, s.u1, num_local, false).value);
}

MatrixX<AD1> RiccatiRate(const MatrixX<AD1>& A, const MatrixX<AD1>& B, const MatrixX<AD1>& S,
                         const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R_inverse) {
  const int n = static_cast<int>(S(0, 0).derivatives().size());
  const MatrixX<AD1> AtS = A.transpose() * S;
  const MatrixX<AD1> SB = S * B;
  const MatrixX<AD1> quadratic = SB * Constant(R_inverse, n) * SB.transpose();
  return -(AtS + AtS.transpose() - quadratic + Constant(Q, n));
}

std::unique_ptr<NlpBlock> StateDefect(const HybridModel& model, int segment, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  return Make("state defect, segment " + std::to_string(segment), std::move(vars), model.num_states(),
              [&model, n](const VectorX<AD1>& local, VectorX<AD1>* out) {
                const HermiteSimpsonPoint c = Midpoint(model, local, n);
                const VectorX<AD1> f = LiftFlow(model, c.x, c.u, n, false).value;
                for (Eigen::Index k = 0; k < f.size(); ++k) (*out)[k] = c.xdot[k] - f[k];
              });
}

std::unique_ptr<NlpBlock> RiccatiDefect(const HybridModel& model, const Eigen::MatrixXd& Q,
                                        const Eigen::MatrixXd& R, int segment, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states(), nu = model.num_inputs(), ns = SymmetricSize(nx);
  const Eigen::MatrixXd R_inverse = R.inverse();
  return Make(
      "riccati defect, segment " + std::to_string(segment), std::move(vars), ns,
      [&model, Q, R_inverse, n, nx, nu, ns](const VectorX<AD1>& local, VectorX<AD1>* out) {
        const Segment s = SliceSegment(local, nx, nu);
        const int s_offset = 2 * (nx + nu) + 1;
        const MatrixX<AD1> S0 = UnpackSymmetric<AD1>(local.segment(s_offset, ns), nx);
        const MatrixX<AD1> S1 = UnpackSymmetric<AD1>(local.segment(s_offset + ns, ns), nx);
        const Lifted l0 = LiftFlow(model, s.x0, s.u0, n, true);
        const Lifted l1 = LiftFlow(model, s.x1, s.u1, n, true);
        const HermiteSimpsonPoint c = MidpointFrom(s, l0.value, l1.value);
        const Lifted lc = LiftFlow(model, c.x, c.u, n, true);
        const MatrixX<AD1> Sd0 =
            RiccatiRate(StateColumns(l0.jacobian, nx), InputColumns(l0.jacobian, nx), S0, Q, R_inverse);
        const MatrixX<AD1> Sd1 =
            RiccatiRate(StateColumns(l1.jacobian, nx), InputColumns(l1.jacobian, nx), S1, Q, R_inverse);
        MatrixX<AD1> Sc(nx, nx), Sdot_c(nx, nx);
        for (int i = 0; i < nx; ++i) {
          for (int j = 0; j < nx; ++j) {
            Sc(i, j) = 0.5 * (S0(i, j) + S1(i, j)) + s.dt * (Sd0(i, j) - Sd1(i, j)) / 8.0;
            Sdot_c(i, j) = -1.5 * (S0(i, j) - S1(i, j)) / s.dt - 0.25 * (Sd0(i, j) + Sd1(i, j));
          }
        }
        const MatrixX<AD1> rate_c =
            RiccatiRate(StateColumns(lc.jacobian, nx), InputColumns(lc.jacobian, nx), Sc, Q, R_inverse);
        CopyInto(PackUpper(MatrixX<AD1>(Sdot_c - rate_c)), out);
      });
}

std::unique_ptr<NlpBlock> HoldCostToGo(int num_states, int segment, std::vector<int> vars) {
  const int ns = SymmetricSize(num_states);
  return Make("cost-to-go hold after the nominal impact, segment " + std::to_string(segment),
              std::move(vars), ns, [ns](const VectorX<AD1>& local, VectorX<AD1>* out) {
                for (int k = 0; k < ns; ++k) (*out)[k] = local[ns + k] - local[k];
              });
}

std::unique_ptr<NlpBlock> ImpactGuard(const HybridModel& model, double terrain, std::string name,
                                      std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states(), nu = model.num_inputs();
  return Make("guard, " + name, std::move(vars), 1,
              [&model, terrain, n, nx, nu](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = LiftGuard(model, local.segment(0, nx), local.segment(nx, nu), terrain, n, false).value[0];
              });
}

std::unique_ptr<NlpBlock> ImpactReset(const HybridModel& model, std::string name, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states(), nu = model.num_inputs();
  return Make("reset, " + name, std::move(vars), nx,
              [&model, n, nx, nu](const VectorX<AD1>& local, VectorX<AD1>* out) {
                const VectorX<AD1> post =
                    LiftReset(model, local.segment(nx, nx), local.segment(2 * nx, nu), n, false).value;
                for (int k = 0; k < nx; ++k) (*out)[k] = local[k] - post[k];
              });
}

std::unique_ptr<NlpBlock> Projection(const HybridModel& model, std::string name, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states();
  return Make("projection, " + name, std::move(vars), 1,
              [&model, n, nx](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = LiftPhase(model, local.segment(0, nx), n, false).value[0] -
                            LiftPhase(model, local.segment(nx, nx), n, false).value[0];
              });
}

std::unique_ptr<NlpBlock> Periodicity(int num_states, std::vector<int> components, std::vector<int> vars) {
  const int rows = static_cast<int>(components.size());
  return Make("periodicity of the nominal post-impact state", std::move(vars), rows,
              [num_states, components](const VectorX<AD1>& local, VectorX<AD1>* out) {
                for (std::size_t r = 0; r < components.size(); ++r) {
                  const int k = components[r];
                  (*out)[r] = local[k] - local[num_states + k];
                }
              });
}

std::unique_ptr<NlpBlock> JumpRiccati(const HybridModel& model, double nominal_terrain, double discount,
                                      std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states(), nu = model.num_inputs(), ns = SymmetricSize(nx);
  return Make(
      "jump riccati periodicity", std::move(vars), ns,
      [&model, nominal_terrain, discount, n, nx, nu, ns](const VectorX<AD1>& local, VectorX<AD1>* out) {
        int o = 0;
        const VectorX<AD1> x_c = local.segment(o, nx);
        o += nx;
        const VectorX<AD1> u_c = local.segment(o, nu);
        o += nu;
        const VectorX<AD1> u_prev = local.segment(o, nu);
        o += nu;
        const AD1 dt_prev = local[o++];
        const VectorX<AD1> x_p = local.segment(o, nx);
        o += nx;
        const VectorX<AD1> u_p = local.segment(o, nu);
        o += nu;
        const MatrixX<AD1> S_c = UnpackSymmetric<AD1>(local.segment(o, ns), nx);
        o += ns;
        const MatrixX<AD1> S_p = UnpackSymmetric<AD1>(local.segment(o, ns), nx);

        const VectorX<AD1> f_minus = LiftFlow(model, x_c, u_c, n, false).value;
        VectorX<AD1> udot(nu);
        for (int k = 0; k < nu; ++k) udot[k] = (u_c[k] - u_prev[k]) / dt_prev;
        const Lifted guard = LiftGuard(model, x_c, u_c, nominal_terrain, n, true);
        AD1 guard_rate = Constant(0.0, n);
        for (int k = 0; k < nx; ++k) guard_rate += guard.jacobian(0, k) * f_minus[k];
        for (int k = 0; k < nu; ++k) guard_rate += guard.jacobian(0, nx + k) * udot[k];
        MatrixX<AD1> dt_dx(1, nx);
        for (int k = 0; k < nx; ++k) dt_dx(0, k) = -guard.jacobian(0, k) / guard_rate;
        const Lifted reset = LiftReset(model, x_c, u_c, n, true);
        MatrixX<AD1> moved = Constant(Eigen::MatrixXd::Identity(nx, nx), n);
        moved += f_minus * dt_dx;
        MatrixX<AD1> post = StateColumns(reset.jacobian, nx) * moved;
        post += InputColumns(reset.jacobian, nx) * udot * dt_dx;

        const Lifted phase = LiftPhase(model, x_p, n, true);
        const VectorX<AD1> f_plus = LiftFlow(model, x_p, u_p, n, false).value;
        AD1 phase_rate = Constant(0.0, n);
        for (int k = 0; k < nx; ++k) phase_rate += phase.jacobian(0, k) * f_plus[k];
        MatrixX<AD1> project = Constant(Eigen::MatrixXd::Identity(nx, nx), n);
        for (int i = 0; i < nx; ++i) {
          for (int j = 0; j < nx; ++j) project(i, j) -= f_plus[i] * phase.jacobian(0, j) / phase_rate;
        }
        const MatrixX<AD1> T = project * post;
        const MatrixX<AD1> defect = S_c - (T.transpose() * S_p * T) * Constant(discount, n);
        CopyInto(PackUpper(defect), out);
      });
}

std::unique_ptr<NlpBlock> KnotClearance(const HybridModel& model, double terrain, double margin,
                                        std::string name, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states(), nu = model.num_inputs();
  return Make("clearance, " + name, std::move(vars), 1,
              [&model, terrain, n, nx, nu](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = LiftGuard(model, local.segment(0, nx), local.segment(nx, nu), terrain, n, false).value[0];
              },
              margin, kInfinity);
}

std::unique_ptr<NlpBlock> MidpointClearance(const HybridModel& model, double terrain, double margin,
                                            std::string name, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  return Make("clearance, " + name, std::move(vars), 1,
              [&model, terrain, n](const VectorX<AD1>& local, VectorX<AD1>* out) {
                const HermiteSimpsonPoint c = Midpoint(model, local, n);
                (*out)[0] = LiftGuard(model, c.x, c.u, terrain, n, false).value[0];
              },
              margin, kInfinity);
}

std::unique_ptr<NlpBlock> ActivationKnot(const HybridModel& model, int knot, std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  return Make("guard activation at knot " + std::to_string(knot), std::move(vars), 1,
              [&model, n](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = LiftActivation(model, local, n);
              });
}

std::unique_ptr<NlpBlock> PhaseAdvance(const HybridModel& model, double min_advance, int segment,
                                       std::vector<int> vars) {
  const int n = static_cast<int>(vars.size());
  const int nx = model.num_states();
  return Make("phase advance, segment " + std::to_string(segment), std::move(vars), 1,
              [&model, n, nx](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = LiftPhase(model, local.segment(nx, nx), n, false).value[0] -
                            LiftPhase(model, local.segment(0, nx), n, false).value[0];
              },
              min_advance, kInfinity);
}

std::unique_ptr<NlpBlock> DurationRatio(double ratio, int segment, std::vector<int> vars) {
  return Make("duration ratio, segments " + std::to_string(segment) + "-" + std::to_string(segment + 1),
              std::move(vars), 2,
              [ratio](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = ratio * local[0] - local[1];
                (*out)[1] = ratio * local[1] - local[0];
              },
              0.0, kInfinity);
}

namespace {
AD1 QuadraticCost(const VectorX<AD1>& local, int nx) {
  // `local` may be a tail of the block's variables (the epigraph bound): size the constant by the
  // derivatives it will meet, not by the vector's length.
  const int n = static_cast<int>(local[0].derivatives().size());
  const MatrixX<AD1> S = UnpackSymmetric<AD1>(local.segment(2 * nx, SymmetricSize(nx)), nx);
  VectorX<AD1> e(nx);
  for (int k = 0; k < nx; ++k) e[k] = local[k] - local[nx + k];
  AD1 cost = Constant(0.0, n);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nx; ++j) cost += e[i] * S(i, j) * e[j];
  }
  return cost;
}
}  // namespace

std::unique_ptr<NlpBlock> SampleCost(int num_states, std::string name, std::vector<int> vars) {
  return Make("cost-to-go, " + name, std::move(vars), 1,
              [num_states](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = QuadraticCost(local, num_states);
              });
}

std::unique_ptr<NlpBlock> EpigraphBound(int num_states, std::string name, std::vector<int> vars) {
  return Make("worst-case bound, " + name, std::move(vars), 1,
              [num_states](const VectorX<AD1>& local, VectorX<AD1>* out) {
                (*out)[0] = local[0] - QuadraticCost(local.tail(local.size() - 1), num_states);
              },
              0.0, kInfinity);
}

std::unique_ptr<NlpBlock> LinearCost(std::string name, int variable) {
  return Make(std::move(name), {variable}, 1,
              [](const VectorX<AD1>& local, VectorX<AD1>* out) { (*out)[0] = local[0]; });
}

std::unique_ptr<NlpBlock> Effort(int num_inputs, int segment, std::vector<int> vars) {
  return Make("effort, segment " + std::to_string(segment), std::move(vars), 1,
              [num_inputs](const VectorX<AD1>& local, VectorX<AD1>* out) {
                const int n = static_cast<int>(local.size());
                AD1 sum = Constant(0.0, n);
                for (int k = 0; k < num_inputs; ++k) {
                  const AD1& a = local[k];
                  const AD1& b = local[num_inputs + k];
                  sum += a * a + a * b + b * b;
                }
                (*out)[0] = local[2 * num_inputs] * sum / 3.0;
              });
}

double SampleCostValue(const Eigen::VectorXd& x_plus, const Eigen::VectorXd& x_p, const Eigen::MatrixXd& S) {
  const Eigen::VectorXd e = x_plus - x_p;
  return e.dot(S * e);
}

}  // namespace rlc
