#pragma once
// A sparse nonlinear program composed like ifopt: named variable sets, and blocks (constraints and
// cost terms) that each read a fixed list of variables and fill their own rows, Jacobian entries
// and Hessian-of-the-Lagrangian entries. Model evaluations that several blocks read (the flow at a
// collocation point) are shared terms, evaluated once per point; the blocks push the weights of
// their Lagrangian terms to them, and each shared term adds its own weighted Hessian.
//
// The Jacobian's and the Hessian's structures are declared once and never change (every structural
// entry is written, even when zero). Each block states its typical row magnitude and each variable
// set its typical value: the program Ipopt sees is scaled by them (rows / row scale, variables /
// variable scale), and violations are reported in the same scaled terms, so that Ipopt's
// termination test and rlc's own check measure the same thing.

#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace rlc {

constexpr double kInfinity = 2e19;  // Ipopt treats |bound| >= 1e19 as none
inline bool IsBound(double bound) { return bound < 1e19 && bound > -1e19; }

// A contiguous run of variables with one meaning (the state at knot 3): what blocks are given.
struct VariableGroup {
  int offset = -1;
  int size = 0;
  int operator[](int k) const { return offset + k; }
  bool empty() const { return size == 0; }
};

// Throws std::logic_error naming `block` and `what` unless the group has `size` variables: a
// block bound to the wrong variables fails when it is built.
void RequireSize(const VariableGroup& group, int size, const char* what, const std::string& block);
// The variables of the groups, in order: a block's variable list.
std::vector<int> Concat(std::initializer_list<VariableGroup> groups);

// A named set of variables (all states, all durations, ...).
struct VariableSet {
  std::string name;
  int offset = 0;
  int size = 0;
  double scale = 1.0;  // typical magnitude
  // Entries of `size` per group, for reports ("x[3][2]" is the third entry of group 3).
  int group_size = 1;
};

// (row, column) of a structural entry.
struct SparseEntry {
  int row = 0;
  int col = 0;
};

class NlpBlock {
 public:
  // `variables`: the global indices this block reads, in the order Evaluate receives them (no
  // repeats). `description` names the block in reports ("riccati collocation, segment 17").
  NlpBlock(std::string description, std::vector<int> variables, int num_rows);
  virtual ~NlpBlock() = default;
  NlpBlock(const NlpBlock&) = delete;
  NlpBlock& operator=(const NlpBlock&) = delete;

  const std::string& description() const { return description_; }
  // The name of one row in reports ("row 3" unless the block names its rows).
  virtual std::string RowName(int row) const;
  const std::vector<int>& variables() const { return variables_; }
  int num_rows() const { return num_rows_; }
  // Rows are equalities (0) unless a subclass sets other bounds.
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  // The typical magnitude of the block's rows (1 unless set).
  double scale() const { return scale_; }
  void SetScale(double scale) { scale_ = scale; }

  // The Jacobian's structural entries (row, local variable): dense unless the block declares fewer.
  const std::vector<SparseEntry>& jacobian_pattern() const { return jacobian_pattern_; }
  // The structural entries (local a >= local b) of the block's own part of the Hessian of its
  // weighted rows; empty for a block linear in its variables (and for what shared terms carry).
  const std::vector<SparseEntry>& hessian_pattern() const { return hessian_pattern_; }

  // The rows and, in jacobian_pattern order, the Jacobian at the block's variables `local`.
  virtual void Evaluate(const double* local, double* rows, double* jacobian) const = 0;
  // Adds sum_r weights[r] * (Hessian of row r) into `hessian` (hessian_pattern order), and the
  // weights of the block's shared terms to them. Called after Evaluate at the same point.
  virtual void AddHessian(const double* /*local*/, const double* /*weights*/, double* /*hessian*/) const {}

 protected:
  void SetBounds(double lower, double upper);
  void SetJacobianPattern(std::vector<SparseEntry> pattern);
  void SetHessianPattern(std::vector<SparseEntry> pattern);
  // Every lower-triangle pair of the local variables.
  std::vector<SparseEntry> DenseLowerTriangle() const;
  // A dense local Jacobian (rows x variables) written out in jacobian_pattern order.
  void ScatterJacobian(const Eigen::MatrixXd& dense, double* jacobian) const;
  // Adds a dense local Hessian (variables x variables) in hessian_pattern order.
  void ScatterHessian(const Eigen::MatrixXd& dense, double* hessian) const;

 private:
  std::string description_;
  std::vector<int> variables_;
  int num_rows_;
  Eigen::VectorXd lower_, upper_;
  double scale_ = 1.0;
  std::vector<SparseEntry> jacobian_pattern_, hessian_pattern_;
};

// A model evaluation read by several blocks (see the file comment).
class SharedTerm {
 public:
  virtual ~SharedTerm() = default;
  // Evaluates at the variables x (all of them), before any block reads it.
  virtual void Update(const double* x) = 0;
  // Forgets the weights pushed by the blocks (before each Hessian evaluation).
  virtual void ClearWeights() = 0;
  // Its Hessian's structural entries, in global variables (row >= col).
  virtual std::vector<SparseEntry> HessianPattern() const = 0;
  // Adds its weighted Hessian (HessianPattern order).
  virtual void AddHessian(double* values) const = 0;
};

class NlpProblem {
 public:
  VariableSet AddVariables(const std::string& name, int size, const Eigen::VectorXd& lower,
                           const Eigen::VectorXd& upper, double scale, int group_size = 1);
  // Shared terms are evaluated in the order added, before the blocks; the problem owns them.
  template <typename Term>
  Term* AddShared(std::unique_ptr<Term> term) {
    Term* raw = term.get();
    shared_.push_back(std::move(term));
    Invalidate();
    return raw;
  }
  void AddConstraint(std::unique_ptr<NlpBlock> block);
  // The objective is the sum of weight * cost over all cost blocks (each with one row).
  void AddCost(std::unique_ptr<NlpBlock> block, double weight);
  // Finishes the structure (the Hessian's is the union of every block's and shared term's).
  void Finalize();

  int num_variables() const { return static_cast<int>(x_lower_.size()); }
  int num_constraints() const { return num_rows_; }
  int num_jacobian_entries() const { return static_cast<int>(jacobian_rows_.size()); }
  int num_hessian_entries() const { return static_cast<int>(hessian_entries_.size()); }
  const Eigen::VectorXd& variable_lower() const { return x_lower_; }
  const Eigen::VectorXd& variable_upper() const { return x_upper_; }
  const Eigen::VectorXd& variable_scale() const { return x_scale_; }
  const Eigen::VectorXd& initial() const { return x_initial_; }
  void SetInitial(const Eigen::VectorXd& x) { x_initial_ = x; }
  Eigen::VectorXd ConstraintLower() const;
  Eigen::VectorXd ConstraintUpper() const;
  // Each row's typical magnitude (its block's scale).
  Eigen::VectorXd RowScale() const;
  const std::vector<int>& jacobian_rows() const { return jacobian_rows_; }
  const std::vector<int>& jacobian_cols() const { return jacobian_cols_; }
  const std::vector<SparseEntry>& hessian_entries() const { return hessian_entries_; }
  const std::vector<VariableSet>& variable_sets() const { return sets_; }

  // Evaluates the rows, Jacobian, objective and gradient at x (cached: a repeated x costs nothing).
  void Evaluate(const double* x);
  double objective() const { return objective_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  const Eigen::VectorXd& constraints() const { return g_; }
  const Eigen::VectorXd& jacobian_values() const { return jacobian_values_; }
  // The Hessian of objective_factor * objective + sum_r row_weights[r] * row_r at x, in
  // hessian_entries order (lower triangle).
  const Eigen::VectorXd& EvaluateHessian(const double* x, double objective_factor,
                                         const double* row_weights);

  // Time spent in Evaluate and EvaluateHessian, and how often each ran.
  double evaluation_seconds() const { return evaluation_seconds_; }
  int evaluations() const { return evaluations_; }
  double hessian_seconds() const { return hessian_seconds_; }
  int hessian_evaluations() const { return hessian_evaluations_; }

  // Each cost block's value at the last evaluation.
  std::vector<double> CostValues() const { return cost_values_; }

  // The constraint row farthest outside its bounds relative to its scale (as Ipopt sees it) at the
  // last evaluation.
  struct Violation {
    double amount = 0.0;    // absolute
    double relative = 0.0;  // amount / the row's scale; the largest is the one reported
    int row = -1;
    std::string description;
  };
  Violation LargestViolation() const;
  // The largest relative violation of a solution that holds its constraints: the robust cycle's
  // success, the nominal stage's and the verdict's (VerdictTolerances) threshold.
  static constexpr double kFeasibleViolation = 1e-5;
  std::string DescribeRow(int row) const;
  // The variable set and index within it of global variable `index` ("x[3][2]").
  std::string DescribeVariable(int index) const;

 private:
  struct Placed {
    std::unique_ptr<NlpBlock> block;
    int row_offset = 0;    // constraints only
    int entry_offset = 0;  // into the Jacobian (constraints) or the gradient pattern (costs)
    double weight = 0.0;   // costs only
    std::vector<int> hessian_index;  // per hessian_pattern entry: its place in hessian_entries_
  };
  void Invalidate() { last_x_.resize(0); }
  void Gather(const NlpBlock& block, const double* x, std::vector<double>* local) const;

  std::vector<VariableSet> sets_;
  Eigen::VectorXd x_lower_, x_upper_, x_scale_, x_initial_;
  std::vector<std::unique_ptr<SharedTerm>> shared_;
  std::vector<std::vector<int>> shared_hessian_index_;
  std::vector<Placed> constraints_, costs_;
  int num_rows_ = 0;
  std::vector<int> jacobian_rows_, jacobian_cols_;
  std::vector<SparseEntry> hessian_entries_;
  bool finalized_ = false;

  Eigen::VectorXd last_x_;
  double objective_ = 0.0;
  Eigen::VectorXd gradient_, g_, jacobian_values_, hessian_values_;
  std::vector<double> cost_values_;
  double evaluation_seconds_ = 0.0, hessian_seconds_ = 0.0;
  int evaluations_ = 0, hessian_evaluations_ = 0;
};

}  // namespace rlc
