#include "solver/lifted_model.h"

namespace rlc {
namespace {

// Derivatives of z's entries with respect to the block's local variables (rows: z).
Eigen::MatrixXd LocalJacobian(const VectorX<AD1>& z, int num_local) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(z.size(), num_local);
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    if (z[i].derivatives().size() == num_local) D.row(i) = z[i].derivatives().transpose();
  }
  return D;
}

Lifted LiftDerivatives(const Derivatives& d, const Eigen::MatrixXd& dz, bool with_jacobian) {
  const Eigen::Index ny = d.value.size();
  const Eigen::Index nz = d.jacobian.cols();
  Lifted out;
  out.value.resize(ny);
  const Eigen::MatrixXd dy = d.jacobian * dz;
  for (Eigen::Index i = 0; i < ny; ++i) out.value[i] = AD1(d.value[i], dy.row(i).transpose());
  if (with_jacobian) {
    out.jacobian.resize(ny, nz);
    for (Eigen::Index i = 0; i < ny; ++i) {
      const Eigen::MatrixXd dj = d.hessian[i] * dz;  // row j: d(dy_i/dz_j)/d local
      for (Eigen::Index j = 0; j < nz; ++j) {
        out.jacobian(i, j) = AD1(d.jacobian(i, j), dj.row(j).transpose());
      }
    }
  }
  return out;
}

Eigen::MatrixXd Stack(const VectorX<AD1>& x, const VectorX<AD1>& u, int num_local) {
  Eigen::MatrixXd dz(x.size() + u.size(), num_local);
  dz << LocalJacobian(x, num_local), LocalJacobian(u, num_local);
  return dz;
}

}  // namespace

Eigen::VectorXd Values(const VectorX<AD1>& v) {
  Eigen::VectorXd out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = v[i].value();
  return out;
}

MatrixX<AD1> Constant(const Eigen::MatrixXd& value, int num_local) {
  MatrixX<AD1> out(value.rows(), value.cols());
  for (Eigen::Index i = 0; i < value.rows(); ++i) {
    for (Eigen::Index j = 0; j < value.cols(); ++j) out(i, j) = Constant(value(i, j), num_local);
  }
  return out;
}

Lifted LiftFlow(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                int num_local, bool with_jacobian) {
  return LiftDerivatives(model.FlowDerivatives(Values(x), Values(u), with_jacobian ? 2 : 1),
                         Stack(x, u, num_local), with_jacobian);
}

Lifted LiftGuard(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                 double terrain, int num_local, bool with_jacobian) {
  return LiftDerivatives(
      model.GuardDerivatives(Values(x), Values(u), terrain, with_jacobian ? 2 : 1),
      Stack(x, u, num_local), with_jacobian);
}

Lifted LiftReset(const HybridModel& model, const VectorX<AD1>& x, const VectorX<AD1>& u,
                 int num_local, bool with_jacobian) {
  return LiftDerivatives(model.ResetDerivatives(Values(x), Values(u), with_jacobian ? 2 : 1),
                         Stack(x, u, num_local), with_jacobian);
}

Lifted LiftPhase(const HybridModel& model, const VectorX<AD1>& x, int num_local, bool with_jacobian) {
  VectorX<AD1> u(model.num_inputs());
  for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = Constant(0.0, num_local);
  return LiftDerivatives(model.PhaseDerivatives(Values(x), with_jacobian ? 2 : 1),
                         Stack(x, u, num_local), with_jacobian);
}

}  // namespace rlc
