#include "solver/second_order.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <dmumps_c.h>

namespace rlc {
namespace {

// Ipopt relaxes every bound by this much (its bound_relax_factor) and may stop just past the
// bound as given; the gaps are measured to the relaxed bounds, as Ipopt's own.
constexpr double kBoundRelaxation = 1e-8;
constexpr int kFortranCommWorld = -987654;  // MUMPS's sequential "communicator"

double Relaxed(double bound, double direction) {
  return bound + direction * kBoundRelaxation * std::max(1.0, std::fabs(bound));
}

// The barrier term of a gap whose multiplier is `z` (a gap at or past zero holds its variable).
double BarrierTerm(double z, double gap) {
  return std::fabs(z) / std::max(gap, std::numeric_limits<double>::min());
}

bool Finite(double bound) { return std::fabs(bound) < 1e19; }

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

// MUMPS's symmetric indefinite factorisation of one pattern, refactorised with other values, for
// its pivots' signs. One instance at a time in the process: a sequential MUMPS is not documented
// to be safe beside another.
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
    Require("analyse");
  }
  ~InertiaCounter() {
    id_.job = -2;
    dmumps_c(&id_);
  }
  InertiaCounter(const InertiaCounter&) = delete;
  InertiaCounter& operator=(const InertiaCounter&) = delete;

  // Factorises the matrix's current values; returns {negative pivots, null pivots}.
  std::pair<int, int> Count() {
    for (int percent = 100;; percent *= 2) {
      id_.icntl[13] = percent;  // ICNTL(14): workspace beyond the analysis's estimate
      id_.job = 2;
      dmumps_c(&id_);
      const bool too_small = id_.infog[0] == -8 || id_.infog[0] == -9;
      if (!too_small || percent >= 1600) break;
    }
    Require("factorise");
    return {id_.infog[11], id_.infog[27]};  // INFOG(12), INFOG(28)
  }

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
  void Require(const char* what) const {
    if (id_.infog[0] < 0) {
      throw std::runtime_error(std::string("MUMPS could not ") + what + " the KKT matrix (INFOG(1) " +
                               std::to_string(id_.infog[0]) + ")");
    }
  }

  std::lock_guard<std::mutex> lock_;
  DMUMPS_STRUC_C id_{};
};

}  // namespace

SecondOrderCheck CheckSecondOrder(NlpProblem& nlp, const Eigen::VectorXd& x, const Multipliers& multipliers) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  if (x.size() != n || multipliers.constraints.size() != m || multipliers.lower_bounds.size() != n ||
      multipliers.upper_bounds.size() != n) {
    throw std::invalid_argument("CheckSecondOrder: the solution and multipliers do not match the program");
  }
  const Eigen::VectorXd& xs = nlp.variable_scale();
  const Eigen::VectorXd rs = nlp.RowScale();
  const Eigen::VectorXd scaled = x.cwiseQuotient(xs);

  // The free variables, and each one's barrier term.
  std::vector<int> column(n, -1);
  std::vector<double> sigma;
  int free = 0;
  for (int i = 0; i < n; ++i) {
    const double lower = nlp.variable_lower()[i], upper = nlp.variable_upper()[i];
    if (lower == upper) continue;
    column[i] = free++;
    double s = 0.0;
    if (Finite(lower)) s += BarrierTerm(multipliers.lower_bounds[i], scaled[i] - Relaxed(lower / xs[i], -1.0));
    if (Finite(upper)) s += BarrierTerm(multipliers.upper_bounds[i], Relaxed(upper / xs[i], 1.0) - scaled[i]);
    sigma.push_back(s);
  }

  // The rows kept: equalities, and inequalities with a multiplier (their slack eliminated).
  nlp.Evaluate(x.data());
  const Eigen::VectorXd row_lower = nlp.ConstraintLower(), row_upper = nlp.ConstraintUpper();
  std::vector<int> place(m, -1);
  Triplets kkt;
  int kept = 0;
  for (int r = 0; r < m; ++r) {
    const double lambda = multipliers.constraints[r];
    if (row_lower[r] == row_upper[r]) {
      place[r] = free + kept++;
      kkt.Add(place[r], place[r], 0.0);
      continue;
    }
    if (lambda == 0.0) continue;
    // Ipopt's sign: lambda > 0 pushes the row against its upper bound, < 0 against its lower.
    const double g = nlp.constraints()[r] / rs[r];
    const double gap = lambda > 0 ? Relaxed(row_upper[r] / rs[r], 1.0) - g : g - Relaxed(row_lower[r] / rs[r], -1.0);
    place[r] = free + kept++;
    kkt.Add(place[r], place[r], -1.0 / BarrierTerm(lambda, gap));
  }

  // H + Sigma (lower triangle, the scaled program's: H_ij s_i s_j, weights lambda_r / s_r).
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
  for (int i = 0; i < free; ++i) kkt.Add(i, i, sigma[i]);
  // J (below the diagonal: the rows come after the variables).
  const std::vector<int>& jr = nlp.jacobian_rows();
  const std::vector<int>& jc = nlp.jacobian_cols();
  const Eigen::VectorXd& jacobian = nlp.jacobian_values();
  for (std::size_t k = 0; k < jr.size(); ++k) {
    const int row = place[jr[k]], col = column[jc[k]];
    if (row < 0 || col < 0) continue;
    kkt.Add(row, col, jacobian[k] * xs[jc[k]] / rs[jr[k]]);
  }

  SecondOrderCheck check;
  check.variables = free;
  check.constraint_rows = kept;
  InertiaCounter counter(free + kept, kkt);
  std::tie(check.negative_eigenvalues, check.null_pivots) = counter.Count();
  if (check.NegativeCurvature() <= 0) return check;

  // How negative: the smallest shift delta of H for which the tangent space has no negative
  // curvature left (Ipopt's delta_w at the solution), to a factor of two, between 1e-14 and 1e6.
  const auto remaining = [&](double delta) {
    for (int i = 0; i < free; ++i) kkt.values[diagonal + i] = sigma[i] + delta;
    return counter.Count().first - kept;
  };
  int low = -47, high = 20;  // log2 of the shift: 2^-47 ~ 7e-15, 2^20 ~ 1e6
  if (remaining(std::ldexp(1.0, high)) > 0) {
    check.most_negative_curvature = -std::ldexp(1.0, high);
    return check;
  }
  while (high - low > 1) {
    const int mid = (low + high) / 2;
    (remaining(std::ldexp(1.0, mid)) > 0 ? low : high) = mid;
  }
  check.most_negative_curvature = -std::ldexp(1.0, high);
  return check;
}

}  // namespace rlc
