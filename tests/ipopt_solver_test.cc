// SolveNlp's handling of the process's memory: MUMPS's per-factorisation workspace stays in the
// heap during a solve (so that large factorisations do not map and fault in fresh pages each time)
// and is handed back to the system after it.

#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <gtest/gtest.h>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "common/sanitizers.h"
#include "solver/ipopt_solver.h"
#include "solver/nlp.h"

// glibc 2.36 (Debian 12's) or later, where a 1 GiB threshold is taken: the mallopt(3) manual gives
// 32 MiB as the limit on 64-bit systems, which an older glibc may keep (SolveNlp then changes
// nothing). Not under AddressSanitizer, which replaces the allocator.
#if defined(__GLIBC__)
#define RLC_HEAP_TEST (__GLIBC_PREREQ(2, 36) && !RLC_UNDER_ADDRESS_SANITIZER)
#else
#define RLC_HEAP_TEST 0
#endif

namespace rlc {
namespace {

// (x0 - 1)^2 + (x1 - 2)^2: the smallest program Ipopt solves.
class Paraboloid final : public NlpBlock {
 public:
  explicit Paraboloid(std::vector<int> variables) : NlpBlock("paraboloid", std::move(variables), 1) {
    SetHessianPattern(DenseLowerTriangle());
  }
  void Evaluate(const double* x, double* rows, double* jacobian) const override {
    rows[0] = (x[0] - 1.0) * (x[0] - 1.0) + (x[1] - 2.0) * (x[1] - 2.0);
    jacobian[0] = 2.0 * (x[0] - 1.0);
    jacobian[1] = 2.0 * (x[1] - 2.0);
  }
  void AddHessian(const double*, const double* weights, double* hessian) const override {
    ScatterHessian(2.0 * weights[0] * Eigen::Matrix2d::Identity(), hessian);
  }
};

IpoptOutcome SolveParaboloid(const IpoptOptions& options = {}) {
  NlpProblem nlp;
  const VariableSet x =
      nlp.AddVariables("x", 2, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0);
  nlp.AddCost(std::make_unique<Paraboloid>(std::vector<int>{x.offset, x.offset + 1}), 1.0);
  nlp.Finalize();
  return SolveNlp(nlp, options, [](const IterationProgress&) { return true; }, Multipliers{});
}

TEST(IpoptSolverTest, LargeBlocksStayInTheHeapDuringASolveAndGoBackToTheSystemAfterIt) {
#if !RLC_HEAP_TEST
  GTEST_SKIP() << "glibc 2.36 or later, without AddressSanitizer";
#else
  const IpoptOutcome first = SolveParaboloid();
  ASSERT_TRUE(first.converged);
  EXPECT_NEAR(first.x[0], 1.0, 1e-6);
  EXPECT_NEAR(first.x[1], 2.0, 1e-6);

  // Larger than the 32 MiB up to which glibc's own threshold adapts: by default an mmap.
  constexpr std::size_t kBlock = std::size_t{64} << 20;
  const struct mallinfo2 before = mallinfo2();
  char* block = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBlock);
  const struct mallinfo2 holding = mallinfo2();
  EXPECT_EQ(holding.hblkhd, before.hblkhd) << "the block was mapped, not taken from the heap";
  EXPECT_GE(holding.arena, before.arena + kBlock);
  std::free(block);
  const struct mallinfo2 freed = mallinfo2();
  EXPECT_GE(freed.arena, before.arena + kBlock) << "freed memory is kept until the solve ends";

  ASSERT_TRUE(SolveParaboloid().converged);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_LT(after.arena + kBlock / 2, freed.arena) << "the heap was not trimmed after the solve";

  // The same when the solve throws (an option Ipopt does not know).
  block = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBlock);
  std::free(block);
  const struct mallinfo2 freed_again = mallinfo2();
  IpoptOptions refused;
  refused.extra = {{"no_such_option", 1.0}};
  EXPECT_THROW(SolveParaboloid(refused), std::invalid_argument);
  EXPECT_LT(mallinfo2().arena + kBlock / 2, freed_again.arena) << "the heap was not trimmed after a throw";
#endif
}

}  // namespace
}  // namespace rlc
