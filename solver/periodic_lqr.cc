#include "solver/periodic_lqr.h"

#include <cmath>
#include <stdexcept>

#include "common/json_reader.h"

namespace rlc {
namespace {

Eigen::VectorXd Flatten(const Eigen::MatrixXd& S) {
  return Eigen::Map<const Eigen::VectorXd>(S.data(), S.size());
}
Eigen::MatrixXd Unflatten(const Eigen::VectorXd& v, int n) {
  Eigen::MatrixXd S = Eigen::Map<const Eigen::MatrixXd>(v.data(), n, n);
  return 0.5 * (S + S.transpose());
}

}  // namespace

Eigen::MatrixXd ImpactLinearization(const HybridModel& model, const Eigen::VectorXd& x_minus,
                                    const Eigen::VectorXd& u_minus,
                                    const Eigen::VectorXd& udot_minus, double terrain,
                                    const Eigen::VectorXd& x_plus_on_tape,
                                    const Eigen::VectorXd& xdot_plus_on_tape) {
  return LinearizeImpact(model, x_minus, u_minus, udot_minus, terrain, x_plus_on_tape, xdot_plus_on_tape).state;
}

ImpactJacobians LinearizeImpact(const HybridModel& model, const Eigen::VectorXd& x_minus,
                                const Eigen::VectorXd& u_minus, const Eigen::VectorXd& udot_minus,
                                double terrain, const Eigen::VectorXd& x_plus_on_tape,
                                const Eigen::VectorXd& xdot_plus_on_tape) {
  const int nx = model.num_states();
  const Eigen::VectorXd f_minus = model.Flow(x_minus, u_minus);
  // Time to the perturbed impact: guard(x + dx + f dt, u + udot dt) = 0.
  const Derivatives guard = model.GuardDerivatives(x_minus, u_minus, terrain, 1);
  const Eigen::RowVectorXd dg_dx = guard.jacobian.leftCols(nx);
  const Eigen::RowVectorXd dg_du = guard.jacobian.rightCols(model.num_inputs());
  const double guard_rate = (dg_dx * f_minus + dg_du * udot_minus)(0);
  if (std::fabs(guard_rate) < 1e-12) {
    throw std::runtime_error("the nominal trajectory meets the guard tangentially");
  }
  const Eigen::RowVectorXd dt_dx = -dg_dx / guard_rate;
  const Derivatives reset = model.ResetDerivatives(x_minus, u_minus, 1);
  const Eigen::MatrixXd dreset_dx = reset.jacobian.leftCols(nx);
  const Eigen::MatrixXd dreset_du = reset.jacobian.rightCols(model.num_inputs());
  // Saltation: the post-impact deviation of the perturbed impact.
  const Eigen::MatrixXd post = dreset_dx * (Eigen::MatrixXd::Identity(nx, nx) + f_minus * dt_dx) +
                               dreset_du * udot_minus * dt_dx;
  // Projection onto the tape point of equal phase: e = dx+ - xdot* dtau, dphase(e) = 0.
  const Derivatives phase = model.PhaseDerivatives(x_plus_on_tape, 1);
  const Eigen::RowVectorXd dphi = phase.jacobian.leftCols(nx);
  const double phase_rate = (dphi * xdot_plus_on_tape)(0);
  if (std::fabs(phase_rate) < 1e-12) {
    throw std::runtime_error("the phase coordinate does not advance at the post-impact knot");
  }
  const Eigen::MatrixXd project =
      Eigen::MatrixXd::Identity(nx, nx) - xdot_plus_on_tape * dphi / phase_rate;
  // An input held off by du moves the impact by dt = -dg_du du / guard_rate, along the flow and
  // the input's own rate.
  const Eigen::MatrixXd dt_du = -dg_du / guard_rate;
  const Eigen::MatrixXd post_input =
      dreset_dx * f_minus * dt_du +
      dreset_du * (Eigen::MatrixXd::Identity(model.num_inputs(), model.num_inputs()) + udot_minus * dt_du);
  return {project * post, project * post_input};
}

Eigen::MatrixXd RiccatiRate(const HybridModel& model, const Eigen::VectorXd& x,
                            const Eigen::VectorXd& u, const Eigen::MatrixXd& S,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R_inverse) {
  Eigen::MatrixXd A, B;
  model.Linearize(x, u, &A, &B);
  const Eigen::MatrixXd SB = S * B;
  return -(A.transpose() * S + S * A - SB * R_inverse * SB.transpose() + Q);
}

void AttachRiccatiRates(const HybridModel& model, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        Tape* tape) {
  const int nx = model.num_states();
  const Eigen::MatrixXd R_inverse = R.inverse();
  tape->Sdot.assign(tape->size(), Eigen::MatrixXd::Zero(nx, nx));
  for (int k = 0; k <= tape->pre_impact_knot; ++k) {
    tape->Sdot[k] = RiccatiRate(model, tape->x[k], tape->u[k], tape->S[k], Q, R_inverse);
  }
}

Eigen::MatrixXd NominalImpactLinearization(const HybridModel& model, double nominal_terrain,
                                           const Tape& tape) {
  const int c0 = tape.pre_impact_knot;
  const int p0 = tape.post_impact_knot;
  Eigen::VectorXd udot = Eigen::VectorXd::Zero(model.num_inputs());
  if (c0 > 0) udot = (tape.u[c0] - tape.u[c0 - 1]) / (tape.t[c0] - tape.t[c0 - 1]);
  return ImpactLinearization(model, tape.x[c0], tape.u[c0], udot, nominal_terrain, tape.x[p0],
                             tape.xdot[p0]);
}

PeriodicLqrReport SolvePeriodicLqr(const HybridModel& model, double nominal_terrain,
                                   const LqrWeights& weights, Tape* tape,
                                   const PeriodicLqrOptions& options) {
  const Eigen::MatrixXd& Q = weights.Q;
  const Eigen::MatrixXd& R = weights.R;
  const int nx = model.num_states();
  const int p0 = tape->post_impact_knot;
  const int c0 = tape->pre_impact_knot;
  const Eigen::MatrixXd R_inverse = R.inverse();
  const Eigen::MatrixXd T = NominalImpactLinearization(model, nominal_terrain, *tape);

  const OdeRhs rhs = [&](double t, const Eigen::VectorXd& s) {
    return Flatten(RiccatiRate(model, tape->State(t), tape->Input(t), Unflatten(s, nx), Q, R_inverse));
  };
  Dopri5Integrator integrator(rhs, options.ode);

  // Sweep backward over the cycle from S(c0) = discount T' S(p0) T until S(p0) converges.
  if (options.start.size() && (options.start.rows() != nx || options.start.cols() != nx)) {
    throw std::invalid_argument("PeriodicLqrOptions::start must be " + std::to_string(nx) + " x " + std::to_string(nx));
  }
  Eigen::MatrixXd S_p0 = options.start.size() ? options.start : Q;
  PeriodicLqrReport report;
  for (report.sweeps = 1; report.sweeps <= options.max_sweeps; ++report.sweeps) {
    integrator.Reset(tape->t[c0], Flatten(weights.discount * T.transpose() * S_p0 * T));
    const Eigen::MatrixXd next = Unflatten(integrator.IntegrateTo(tape->t[p0]), nx);
    report.relative_change = (next - S_p0).norm() / std::max(1e-300, next.norm());
    S_p0 = next;
    if (!S_p0.allFinite()) break;
    if (report.relative_change < options.tolerance) break;
  }
  if (!(report.relative_change < options.tolerance) || !S_p0.allFinite()) {
    throw std::runtime_error("periodic LQR did not converge in " +
                             std::to_string(std::min(report.sweeps, options.max_sweeps)) +
                             " sweeps (relative change " + FormatNumber(report.relative_change) + ")");
  }

  // Record the converged sweep at every knot, continuing backward past p0 to the tape's start.
  tape->S.assign(tape->size(), Eigen::MatrixXd::Zero(nx, nx));
  tape->Sdot.assign(tape->size(), Eigen::MatrixXd::Zero(nx, nx));
  integrator.Reset(tape->t[c0], Flatten(weights.discount * T.transpose() * S_p0 * T));
  for (int i = c0; i >= 0; --i) {
    const Eigen::MatrixXd S = Unflatten(integrator.IntegrateTo(tape->t[i]), nx);
    tape->S[i] = S;
    tape->Sdot[i] = RiccatiRate(model, tape->x[i], tape->u[i], S, Q, R_inverse);
  }
  for (int i = c0 + 1; i < tape->size(); ++i) tape->S[i] = tape->S[c0];
  // At c0 the held continuation has zero rate on its right; Hermite uses the left rate inside the
  // cycle, so only the intervals after c0 see the zero.
  return report;
}

}  // namespace rlc
