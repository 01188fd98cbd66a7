#include "solver/second_order.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <dmumps_c.h>

namespace rlc {
namespace {

constexpr int kFortranCommWorld = -987654;  // MUMPS's sequential "communicator"

// A symmetric matrix in coordinates (1-based, duplicates summed): what MUMPS reads.
struct Triplets {
  std::vector<MUMPS_INT> rows, cols;
  std::vector<double> values;
  void Add(int row, int col, double value) {
    rows.push_back(row + 1);
    cols.push_back(col + 1);
    values.push_back(value);
  }
};

struct Inertia {
  int negative = 0;
  int null = 0;
};

// MUMPS's symmetric indefinite factorisation of one pattern, refactorised with other values, for
// its pivots' signs. One instance of this class at a time in the process: a sequential MUMPS is
// not documented to be safe beside another. (Ipopt's own MUMPS calls are not behind this lock;
// the service solves in worker processes, one solve each.)
class InertiaCounter {
 public:
  InertiaCounter(int dimension, Triplets& m) : lock_(Mutex()) {
    id_.comm_fortran = kFortranCommWorld;
    id_.par = 1;
    id_.sym = 2;  // symmetric, not necessarily definite
    id_.job = -1;
    dmumps_c(&id_);
    if (id_.infog[0] < 0) throw std::runtime_error("MUMPS did not start (INFOG(1) " + std::to_string(id_.infog[0]) + ")");
    id_.icntl[0] = id_.icntl[1] = id_.icntl[2] = -1;  // no output
    id_.icntl[3] = 0;
    id_.icntl[23] = 1;  // ICNTL(24): count null pivots instead of failing on them
    // AMF ordering (rlc's for Ipopt) without the maximum-transversal permutation: the paper's
    // example's check takes 8 ms instead of 13 and the five-link biped's 1.4 s instead of 2.6,
    // with the same counts (BENCHMARKS, "Minimum or saddle"). The scaling stays: without it the
    // pivots' signs here are wrong (1,261 fewer negative ones than constraint rows).
    id_.icntl[5] = 0;  // ICNTL(6)
    id_.icntl[6] = 2;  // ICNTL(7)
    id_.n = dimension;
    id_.nnz = static_cast<MUMPS_INT8>(m.values.size());
    id_.irn = m.rows.data();
    id_.jcn = m.cols.data();
    id_.a = m.values.data();
    id_.job = 1;  // analyse the pattern once
    dmumps_c(&id_);
    if (id_.infog[0] < 0) {
      const std::string failure = Failure("analyse");
      End();
      throw std::runtime_error(failure);
    }
  }
  ~InertiaCounter() { End(); }
  InertiaCounter(const InertiaCounter&) = delete;
  InertiaCounter& operator=(const InertiaCounter&) = delete;

  // Factorises the matrix's current values.
  Inertia Count() {
    for (;; workspace_percent_ *= 2) {
      id_.icntl[13] = workspace_percent_;  // ICNTL(14): workspace beyond the analysis's estimate
      id_.job = 2;
      dmumps_c(&id_);
      const bool too_small = id_.infog[0] == -8 || id_.infog[0] == -9;
      if (!too_small || workspace_percent_ >= 1600) break;
    }
    if (id_.infog[0] < 0) throw std::runtime_error(Failure("factorise"));
    return {id_.infog[11], id_.infog[27]};  // INFOG(12), INFOG(28)
  }

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
  std::string Failure(const char* what) const {
    return std::string("MUMPS could not ") + what + " the KKT matrix (INFOG(1) " + std::to_string(id_.infog[0]) + ")";
  }
  void End() {
    id_.job = -2;
    dmumps_c(&id_);
  }

  std::lock_guard<std::mutex> lock_;
  DMUMPS_STRUC_C id_{};
  int workspace_percent_ = 100;
};

}  // namespace

SecondOrderCheck CheckSecondOrder(NlpProblem& nlp, const Eigen::VectorXd& x, const Multipliers& multipliers,
                                  const BoundRelaxation& relaxation) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  if (x.size() != n || multipliers.constraints.size() != m || multipliers.lower_bounds.size() != n ||
      multipliers.upper_bounds.size() != n) {
    throw std::invalid_argument("CheckSecondOrder: the solution and multipliers do not match the program");
  }
  const Eigen::VectorXd& xs = nlp.variable_scale();
  const Eigen::VectorXd rs = nlp.RowScale();
  const Eigen::VectorXd scaled = x.cwiseQuotient(xs);
  // Gaps to the bounds as Ipopt relaxed them (a solution may sit just past a bound as given);
  // a gap at or past zero is floored, which holds its variable.
  const auto gap_below = [&](double value, double bound) { return std::max(value - relaxation.Relaxed(bound, -1.0), 1e-20); };
  const auto gap_above = [&](double value, double bound) { return std::max(relaxation.Relaxed(bound, 1.0) - value, 1e-20); };

  // The free variables, and each one's barrier term.
  std::vector<int> column(n, -1);
  std::vector<double> sigma;
  int num_free = 0;
  for (int i = 0; i < n; ++i) {
    const double lower = nlp.variable_lower()[i], upper = nlp.variable_upper()[i];
    if (lower == upper) continue;  // Ipopt takes a fixed variable out of the program
    column[i] = num_free++;
    double s = 0.0;
    if (IsBound(lower)) s += multipliers.lower_bounds[i] / gap_below(scaled[i], lower / xs[i]);
    if (IsBound(upper)) s += multipliers.upper_bounds[i] / gap_above(scaled[i], upper / xs[i]);
    sigma.push_back(s);
  }

  // The rows: equalities, and inequalities with their slack eliminated (-gap / |lambda|: an
  // inactive row's multiplier is tiny, so it adds a large negative diagonal and next to nothing
  // else). A row whose multiplier is exactly 0 is left out.
  nlp.Evaluate(x.data());
  const Eigen::VectorXd row_lower = nlp.ConstraintLower(), row_upper = nlp.ConstraintUpper();
  std::vector<int> place(m, -1);
  Triplets kkt;
  int kept = 0;
  for (int r = 0; r < m; ++r) {
    const double lambda = multipliers.constraints[r];
    if (row_lower[r] == row_upper[r]) {
      place[r] = num_free + kept++;
      kkt.Add(place[r], place[r], 0.0);
      continue;
    }
    if (lambda == 0.0) continue;
    // Ipopt's sign: lambda > 0 pushes the row against its upper bound, < 0 against its lower.
    const double g = nlp.constraints()[r] / rs[r];
    const double gap = lambda > 0 ? gap_above(g, row_upper[r] / rs[r]) : gap_below(g, row_lower[r] / rs[r]);
    place[r] = num_free + kept++;
    kkt.Add(place[r], place[r], -gap / std::fabs(lambda));
  }

  // H + Sigma (lower triangle, the scaled program's: H_ij s_i s_j, weights lambda_r / s_r, as
  // NlpAdapter::eval_h).
  std::vector<double> weights(m);
  for (int r = 0; r < m; ++r) weights[r] = multipliers.constraints[r] / rs[r];
  const Eigen::VectorXd& hessian = nlp.EvaluateHessian(x.data(), 1.0, weights.data());
  const std::vector<SparseEntry>& entries = nlp.hessian_entries();
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const int i = column[entries[k].row], j = column[entries[k].col];
    if (i < 0 || j < 0) continue;
    kkt.Add(i, j, hessian[k] * xs[entries[k].row] * xs[entries[k].col]);
  }
  const std::size_t diagonal = kkt.values.size();  // the variables' diagonal, shifted below
  for (int i = 0; i < num_free; ++i) kkt.Add(i, i, sigma[i]);
  // J (below the diagonal: the rows come after the variables; as NlpAdapter::eval_jac_g).
  const std::vector<int>& jr = nlp.jacobian_rows();
  const std::vector<int>& jc = nlp.jacobian_cols();
  const Eigen::VectorXd& jacobian = nlp.jacobian_values();
  for (std::size_t k = 0; k < jr.size(); ++k) {
    const int row = place[jr[k]], col = column[jc[k]];
    if (row < 0 || col < 0) continue;
    kkt.Add(row, col, jacobian[k] * xs[jc[k]] / rs[jr[k]]);
  }

  SecondOrderCheck check;
  check.variables = num_free;
  check.constraint_rows = kept;
  InertiaCounter counter(num_free + kept, kkt);
  const Inertia inertia = counter.Count();
  check.negative_eigenvalues = inertia.negative;
  check.null_pivots = inertia.null;
  if (check.NegativeCurvature() <= 0) return check;

  // How negative: the smallest shift delta of H that leaves no negative curvature (Ipopt's
  // delta_w at the solution), by bisection over log2(delta) in [-47, 20] (7e-15 to 1e6) to an
  // eighth (9 %). Null pivots count with the negative ones: a constraint row that lost its rank
  // hides one negative eigenvalue, and a shift of H does not bring it back.
  const auto remaining = [&](double log2_delta) {
    const double delta = std::exp2(log2_delta);
    for (int i = 0; i < num_free; ++i) kkt.values[diagonal + i] = sigma[i] + delta;
    const Inertia shifted = counter.Count();
    return shifted.negative + shifted.null - kept;
  };
  double low = -47.0, high = 20.0;
  if (remaining(high) > 0) {
    check.most_negative_curvature = -std::exp2(high);
    return check;
  }
  while (high - low > 0.125) {
    const double mid = 0.5 * (low + high);
    (remaining(mid) > 0 ? low : high) = mid;
  }
  check.most_negative_curvature = -std::exp2(high);
  return check;
}

}  // namespace rlc
