#pragma once
// A sparse nonlinear program composed like ifopt: named variable sets, and blocks (constraints and
// cost terms) that each read a fixed list of local variables and return their rows with
// derivatives from AD. The Jacobian's structure is the union of the blocks' dense local blocks; it
// is declared once and never changes (every structural entry is written, even when zero).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "models/autodiff.h"

namespace rlc {

// A contiguous set of decision variables.
struct VariableSet {
  std::string name;
  int offset = 0;
  int size = 0;
  int operator[](int k) const { return offset + k; }
};

class NlpBlock {
 public:
  // `variables`: the global indices this block reads, in the order Evaluate receives them (no
  // repeats). `description` names the block in reports ("riccati defect, segment 17").
  NlpBlock(std::string description, std::vector<int> variables, int num_rows);
  virtual ~NlpBlock() = default;

  const std::string& description() const { return description_; }
  const std::vector<int>& variables() const { return variables_; }
  int num_rows() const { return num_rows_; }
  // Rows are equalities (0) unless a subclass sets other bounds.
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  // The typical magnitude of the block's terms (1 unless set): violations are judged relative to
  // it, so that the Riccati rows of a problem with Q = 1e4 are not held to the states' 1e-5.
  double scale() const { return scale_; }
  void SetScale(double scale) { scale_ = scale; }

  // `local` holds the block's variables, seeded so that derivatives are with respect to them;
  // `out` receives num_rows() values.
  virtual void Evaluate(const VectorX<AD1>& local, VectorX<AD1>* out) const = 0;

 protected:
  void SetBounds(double lower, double upper);

 private:
  std::string description_;
  std::vector<int> variables_;
  int num_rows_;
  Eigen::VectorXd lower_, upper_;
  double scale_ = 1.0;
};

class NlpProblem {
 public:
  VariableSet AddVariables(const std::string& name, int size, const Eigen::VectorXd& lower,
                           const Eigen::VectorXd& upper, const Eigen::VectorXd& initial);
  void AddConstraint(std::unique_ptr<NlpBlock> block);
  // The objective is the sum of weight * cost over all cost blocks (each with one row).
  void AddCost(std::unique_ptr<NlpBlock> block, double weight);

  int num_variables() const { return static_cast<int>(x_lower_.size()); }
  int num_constraints() const { return num_rows_; }
  int num_jacobian_entries() const { return static_cast<int>(jacobian_rows_.size()); }
  const Eigen::VectorXd& variable_lower() const { return x_lower_; }
  const Eigen::VectorXd& variable_upper() const { return x_upper_; }
  const Eigen::VectorXd& initial() const { return x_initial_; }
  void SetInitial(const Eigen::VectorXd& x) { x_initial_ = x; }
  Eigen::VectorXd ConstraintLower() const;
  Eigen::VectorXd ConstraintUpper() const;
  const std::vector<int>& jacobian_rows() const { return jacobian_rows_; }
  const std::vector<int>& jacobian_cols() const { return jacobian_cols_; }
  const std::vector<VariableSet>& variable_sets() const { return sets_; }

  // Evaluates everything at x (cached: a repeated x costs nothing).
  void Evaluate(const double* x);
  double objective() const { return objective_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  const Eigen::VectorXd& constraints() const { return g_; }
  const Eigen::VectorXd& jacobian_values() const { return jacobian_values_; }

  // Time spent in Evaluate (constraints, Jacobian, objective, gradient) and how often it ran.
  double evaluation_seconds() const { return evaluation_seconds_; }
  int evaluations() const { return evaluations_; }

  // Each cost block's value at the last evaluation.
  std::vector<double> CostValues() const;

  // The constraint row farthest outside its bounds, relative to its block's scale, at the last
  // evaluation.
  struct Violation {
    double amount = 0.0;    // absolute
    double relative = 0.0;  // amount / the block's scale; the largest is the one reported
    int row = -1;
    std::string description;
  };
  Violation LargestViolation() const;
  std::string DescribeRow(int row) const;
  // The variable set and index within it of global variable `index` ("x[3][2]").
  std::string DescribeVariable(int index) const;

 private:
  struct Placed {
    std::unique_ptr<NlpBlock> block;
    int row_offset;  // constraints only
    int entry_offset;
    double weight;   // costs only
  };
  void EvaluateBlock(const NlpBlock& block, const double* x, VectorX<AD1>* out) const;

  std::vector<VariableSet> sets_;
  Eigen::VectorXd x_lower_, x_upper_, x_initial_;
  std::vector<Placed> constraints_, costs_;
  int num_rows_ = 0;
  std::vector<int> jacobian_rows_, jacobian_cols_;

  Eigen::VectorXd last_x_;
  double objective_ = 0.0;
  Eigen::VectorXd gradient_, g_, jacobian_values_;
  std::vector<double> cost_values_;
  double evaluation_seconds_ = 0.0;
  int evaluations_ = 0;
};

}  // namespace rlc
