#include "solver/nlp.h"

#include <cassert>
#include <chrono>
#include <cmath>
#include <set>

namespace rlc {

NlpBlock::NlpBlock(std::string description, std::vector<int> variables, int num_rows)
    : description_(std::move(description)),
      variables_(std::move(variables)),
      num_rows_(num_rows),
      lower_(Eigen::VectorXd::Zero(num_rows)),
      upper_(Eigen::VectorXd::Zero(num_rows)) {
  assert(std::set<int>(variables_.begin(), variables_.end()).size() == variables_.size());
}

void NlpBlock::SetBounds(double lower, double upper) {
  lower_.setConstant(lower);
  upper_.setConstant(upper);
}

VariableSet NlpProblem::AddVariables(const std::string& name, int size, const Eigen::VectorXd& lower,
                                     const Eigen::VectorXd& upper, const Eigen::VectorXd& initial) {
  assert(lower.size() == size && upper.size() == size && initial.size() == size);
  VariableSet set{name, num_variables(), size};
  const auto append = [size](Eigen::VectorXd& to, const Eigen::VectorXd& from) {
    to.conservativeResize(to.size() + size);
    to.tail(size) = from;
  };
  append(x_lower_, lower);
  append(x_upper_, upper);
  append(x_initial_, initial);
  sets_.push_back(set);
  return set;
}

void NlpProblem::AddConstraint(std::unique_ptr<NlpBlock> block) {
  Placed placed{std::move(block), num_rows_, static_cast<int>(jacobian_rows_.size()), 0.0};
  const NlpBlock& b = *placed.block;
  for (int r = 0; r < b.num_rows(); ++r) {
    for (int v : b.variables()) {
      jacobian_rows_.push_back(num_rows_ + r);
      jacobian_cols_.push_back(v);
    }
  }
  num_rows_ += b.num_rows();
  constraints_.push_back(std::move(placed));
  last_x_.resize(0);
}

void NlpProblem::AddCost(std::unique_ptr<NlpBlock> block, double weight) {
  assert(block->num_rows() == 1);
  costs_.push_back(Placed{std::move(block), 0, 0, weight});
  last_x_.resize(0);
}

Eigen::VectorXd NlpProblem::ConstraintLower() const {
  Eigen::VectorXd out(num_rows_);
  for (const Placed& p : constraints_) out.segment(p.row_offset, p.block->num_rows()) = p.block->lower();
  return out;
}

Eigen::VectorXd NlpProblem::ConstraintUpper() const {
  Eigen::VectorXd out(num_rows_);
  for (const Placed& p : constraints_) out.segment(p.row_offset, p.block->num_rows()) = p.block->upper();
  return out;
}

void NlpProblem::EvaluateBlock(const NlpBlock& block, const double* x, VectorX<AD1>* out) const {
  const std::vector<int>& vars = block.variables();
  const int n = static_cast<int>(vars.size());
  VectorX<AD1> local(n);
  for (int k = 0; k < n; ++k) local[k] = AD1(x[vars[k]], n, k);
  out->resize(block.num_rows());
  block.Evaluate(local, out);
}

void NlpProblem::Evaluate(const double* x) {
  const int n = num_variables();
  if (last_x_.size() == n && std::equal(x, x + n, last_x_.data())) return;
  last_x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  const auto start = std::chrono::steady_clock::now();
  g_.resize(num_rows_);
  jacobian_values_.resize(num_jacobian_entries());
  VectorX<AD1> out;
  for (const Placed& p : constraints_) {
    EvaluateBlock(*p.block, x, &out);
    const int width = static_cast<int>(p.block->variables().size());
    for (int r = 0; r < p.block->num_rows(); ++r) {
      g_[p.row_offset + r] = out[r].value();
      const Eigen::VectorXd& d = out[r].derivatives();
      for (int k = 0; k < width; ++k) {
        jacobian_values_[p.entry_offset + r * width + k] = d.size() == width ? d[k] : 0.0;
      }
    }
  }
  objective_ = 0.0;
  gradient_ = Eigen::VectorXd::Zero(n);
  cost_values_.assign(costs_.size(), 0.0);
  for (std::size_t c = 0; c < costs_.size(); ++c) {
    const Placed& p = costs_[c];
    EvaluateBlock(*p.block, x, &out);
    cost_values_[c] = out[0].value();
    objective_ += p.weight * out[0].value();
    const Eigen::VectorXd& d = out[0].derivatives();
    const std::vector<int>& vars = p.block->variables();
    if (d.size() == static_cast<Eigen::Index>(vars.size())) {
      for (std::size_t k = 0; k < vars.size(); ++k) gradient_[vars[k]] += p.weight * d[k];
    }
  }
  evaluation_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++evaluations_;
}

std::vector<double> NlpProblem::CostValues() const { return cost_values_; }

std::string NlpProblem::DescribeRow(int row) const {
  for (const Placed& p : constraints_) {
    if (row >= p.row_offset && row < p.row_offset + p.block->num_rows()) {
      std::string out = p.block->description();
      if (p.block->num_rows() > 1) out += ", row " + std::to_string(row - p.row_offset);
      return out;
    }
  }
  return "row " + std::to_string(row);
}

std::string NlpProblem::DescribeVariable(int index) const {
  for (const VariableSet& s : sets_) {
    if (index >= s.offset && index < s.offset + s.size) {
      return s.name + "[" + std::to_string(index - s.offset) + "]";
    }
  }
  return "variable " + std::to_string(index);
}

NlpProblem::Violation NlpProblem::LargestViolation() const {
  Violation worst;
  const Eigen::VectorXd lo = ConstraintLower(), hi = ConstraintUpper();
  for (const Placed& p : constraints_) {
    for (int k = 0; k < p.block->num_rows(); ++k) {
      const int r = p.row_offset + k;
      const double v = std::max({lo[r] - g_[r], g_[r] - hi[r], 0.0});
      const double relative = v / p.block->scale();
      if (relative > worst.relative || (std::isnan(g_[r]) && worst.row < 0)) {
        worst.amount = std::isnan(g_[r]) ? INFINITY : v;
        worst.relative = std::isnan(g_[r]) ? INFINITY : relative;
        worst.row = r;
      }
    }
  }
  if (worst.row >= 0) worst.description = DescribeRow(worst.row);
  return worst;
}

}  // namespace rlc
