#include "solver/nlp.h"

#include <cassert>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <unordered_map>

namespace rlc {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void RequireSize(const VariableGroup& group, int size, const char* what, const std::string& block) {
  if (group.size != size) {
    throw std::logic_error(block + ": " + what + " has " + std::to_string(group.size) + " variables, expected " +
                           std::to_string(size));
  }
}

std::vector<int> Concat(std::initializer_list<VariableGroup> groups) {
  std::vector<int> out;
  for (const VariableGroup& g : groups) {
    for (int k = 0; k < g.size; ++k) out.push_back(g[k]);
  }
  return out;
}

NlpBlock::NlpBlock(std::string description, std::vector<int> variables, int num_rows)
    : description_(std::move(description)),
      variables_(std::move(variables)),
      num_rows_(num_rows),
      lower_(Eigen::VectorXd::Zero(num_rows)),
      upper_(Eigen::VectorXd::Zero(num_rows)) {
  assert(std::set<int>(variables_.begin(), variables_.end()).size() == variables_.size());
  const int n = static_cast<int>(variables_.size());
  jacobian_pattern_.reserve(static_cast<std::size_t>(num_rows) * n);
  for (int r = 0; r < num_rows; ++r) {
    for (int c = 0; c < n; ++c) jacobian_pattern_.push_back({r, c});
  }
}

std::string NlpBlock::RowName(int row) const { return "row " + std::to_string(row); }

void NlpBlock::SetBounds(double lower, double upper) {
  lower_.setConstant(lower);
  upper_.setConstant(upper);
}

void NlpBlock::SetJacobianPattern(std::vector<SparseEntry> pattern) { jacobian_pattern_ = std::move(pattern); }

void NlpBlock::SetHessianPattern(std::vector<SparseEntry> pattern) {
  for ([[maybe_unused]] const SparseEntry& e : pattern) assert(e.row >= e.col);
  hessian_pattern_ = std::move(pattern);
}

std::vector<SparseEntry> NlpBlock::DenseLowerTriangle() const {
  std::vector<SparseEntry> out;
  const int n = static_cast<int>(variables_.size());
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b <= a; ++b) out.push_back({a, b});
  }
  return out;
}

void NlpBlock::ScatterJacobian(const Eigen::MatrixXd& dense, double* jacobian) const {
  for (std::size_t k = 0; k < jacobian_pattern_.size(); ++k) {
    jacobian[k] = dense(jacobian_pattern_[k].row, jacobian_pattern_[k].col);
  }
}

void NlpBlock::ScatterHessian(const Eigen::MatrixXd& dense, double* hessian) const {
  for (std::size_t k = 0; k < hessian_pattern_.size(); ++k) {
    hessian[k] += dense(hessian_pattern_[k].row, hessian_pattern_[k].col);
  }
}

VariableSet NlpProblem::AddVariables(const std::string& name, int size, const Eigen::VectorXd& lower,
                                     const Eigen::VectorXd& upper, double scale, int group_size) {
  assert(lower.size() == size && upper.size() == size && scale > 0.0 && !finalized_);
  VariableSet set{name, num_variables(), size, scale, group_size};
  const auto append = [size](Eigen::VectorXd& to, const Eigen::VectorXd& from) {
    to.conservativeResize(to.size() + size);
    to.tail(size) = from;
  };
  append(x_lower_, lower);
  append(x_upper_, upper);
  append(x_scale_, Eigen::VectorXd::Constant(size, scale));
  append(x_initial_, Eigen::VectorXd::Zero(size));
  sets_.push_back(set);
  Invalidate();
  return set;
}

void NlpProblem::AddConstraint(std::unique_ptr<NlpBlock> block) {
  assert(!finalized_);
  Placed placed;
  placed.block = std::move(block);
  placed.row_offset = num_rows_;
  placed.entry_offset = static_cast<int>(jacobian_rows_.size());
  const NlpBlock& b = *placed.block;
  for (const SparseEntry& e : b.jacobian_pattern()) {
    jacobian_rows_.push_back(num_rows_ + e.row);
    jacobian_cols_.push_back(b.variables()[e.col]);
  }
  num_rows_ += b.num_rows();
  constraints_.push_back(std::move(placed));
  Invalidate();
}

void NlpProblem::AddCost(std::unique_ptr<NlpBlock> block, double weight) {
  assert(block->num_rows() == 1 && !finalized_);
  Placed placed;
  placed.block = std::move(block);
  placed.weight = weight;
  costs_.push_back(std::move(placed));
  Invalidate();
}

void NlpProblem::Finalize() {
  assert(!finalized_);
  std::unordered_map<long long, int> slots;
  const auto slot = [&](int row, int col) {
    if (row < col) std::swap(row, col);
    const long long key = static_cast<long long>(row) * num_variables() + col;
    const auto [it, inserted] = slots.try_emplace(key, static_cast<int>(hessian_entries_.size()));
    if (inserted) hessian_entries_.push_back({row, col});
    return it->second;
  };
  const auto place = [&](Placed& p) {
    const std::vector<int>& vars = p.block->variables();
    for (const SparseEntry& e : p.block->hessian_pattern()) p.hessian_index.push_back(slot(vars[e.row], vars[e.col]));
  };
  for (Placed& p : constraints_) place(p);
  for (Placed& p : costs_) place(p);
  for (const auto& term : shared_) {
    std::vector<int> index;
    for (const SparseEntry& e : term->HessianPattern()) index.push_back(slot(e.row, e.col));
    shared_hessian_index_.push_back(std::move(index));
  }
  finalized_ = true;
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

Eigen::VectorXd NlpProblem::RowScale() const {
  Eigen::VectorXd out(num_rows_);
  for (const Placed& p : constraints_) out.segment(p.row_offset, p.block->num_rows()).setConstant(p.block->scale());
  return out;
}

void NlpProblem::Gather(const NlpBlock& block, const double* x, std::vector<double>* local) const {
  const std::vector<int>& vars = block.variables();
  local->resize(vars.size());
  for (std::size_t k = 0; k < vars.size(); ++k) (*local)[k] = x[vars[k]];
}

void NlpProblem::Evaluate(const double* x) {
  assert(finalized_);
  const int n = num_variables();
  if (last_x_.size() == n && std::equal(x, x + n, last_x_.data())) return;
  last_x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  const auto start = std::chrono::steady_clock::now();
  for (const auto& term : shared_) term->Update(x);
  g_.resize(num_rows_);
  jacobian_values_.resize(num_jacobian_entries());
  std::vector<double> local;
  for (const Placed& p : constraints_) {
    Gather(*p.block, x, &local);
    p.block->Evaluate(local.data(), g_.data() + p.row_offset, jacobian_values_.data() + p.entry_offset);
  }
  objective_ = 0.0;
  gradient_ = Eigen::VectorXd::Zero(n);
  cost_values_.assign(costs_.size(), 0.0);
  std::vector<double> gradient;
  for (std::size_t c = 0; c < costs_.size(); ++c) {
    const Placed& p = costs_[c];
    Gather(*p.block, x, &local);
    gradient.assign(p.block->jacobian_pattern().size(), 0.0);
    double value = 0.0;
    p.block->Evaluate(local.data(), &value, gradient.data());
    cost_values_[c] = value;
    objective_ += p.weight * value;
    const std::vector<int>& vars = p.block->variables();
    for (std::size_t k = 0; k < gradient.size(); ++k) {
      gradient_[vars[p.block->jacobian_pattern()[k].col]] += p.weight * gradient[k];
    }
  }
  evaluation_seconds_ += SecondsSince(start);
  ++evaluations_;
}

const Eigen::VectorXd& NlpProblem::EvaluateHessian(const double* x, double objective_factor,
                                                   const double* row_weights) {
  Evaluate(x);
  const auto start = std::chrono::steady_clock::now();
  hessian_values_ = Eigen::VectorXd::Zero(num_hessian_entries());
  for (const auto& term : shared_) term->ClearWeights();
  std::vector<double> local, block_hessian;
  const auto add = [&](const Placed& p, const double* weights) {
    Gather(*p.block, x, &local);
    block_hessian.assign(p.hessian_index.size(), 0.0);
    p.block->AddHessian(local.data(), weights, block_hessian.data());
    for (std::size_t k = 0; k < block_hessian.size(); ++k) hessian_values_[p.hessian_index[k]] += block_hessian[k];
  };
  for (const Placed& p : constraints_) add(p, row_weights + p.row_offset);
  for (const Placed& p : costs_) {
    const double weight = objective_factor * p.weight;
    add(p, &weight);
  }
  for (std::size_t t = 0; t < shared_.size(); ++t) {
    const std::vector<int>& index = shared_hessian_index_[t];
    block_hessian.assign(index.size(), 0.0);
    shared_[t]->AddHessian(block_hessian.data());
    for (std::size_t k = 0; k < index.size(); ++k) hessian_values_[index[k]] += block_hessian[k];
  }
  hessian_seconds_ += SecondsSince(start);
  ++hessian_evaluations_;
  return hessian_values_;
}

std::string NlpProblem::DescribeRow(int row) const {
  for (const Placed& p : constraints_) {
    if (row >= p.row_offset && row < p.row_offset + p.block->num_rows()) {
      std::string out = p.block->description();
      if (p.block->num_rows() > 1) out += ", " + p.block->RowName(row - p.row_offset);
      return out;
    }
  }
  return "row " + std::to_string(row);
}

std::string NlpProblem::DescribeVariable(int index) const {
  for (const VariableSet& s : sets_) {
    if (index >= s.offset && index < s.offset + s.size) {
      const int k = index - s.offset;
      if (s.group_size > 1) {
        return s.name + "[" + std::to_string(k / s.group_size) + "][" + std::to_string(k % s.group_size) + "]";
      }
      return s.name + "[" + std::to_string(k) + "]";
    }
  }
  return "variable " + std::to_string(index);
}

NlpProblem::Violation NlpProblem::LargestViolation() const {
  Violation worst;
  for (const Placed& p : constraints_) {
    const NlpBlock& b = *p.block;
    for (int k = 0; k < b.num_rows(); ++k) {
      const int r = p.row_offset + k;
      const double v = std::max({b.lower()[k] - g_[r], g_[r] - b.upper()[k], 0.0});
      const double relative = v / b.scale();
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
