// Tests of the counting allocator (jolt/test_assets/counting_allocator.h), the oracle of every
// "does not allocate after construction" test: it must count Eigen's temporaries (malloc), the
// rest of the malloc family and operator new, and nothing outside its window or from
// preallocated Eigen objects.
#include <gtest/gtest.h>
#include <malloc.h>

#include <Eigen/Core>
#include <cstdlib>
#include <memory>
#include <vector>

#include "jolt/test_assets/counting_allocator.h"

namespace {

constexpr int kSize = 64;  // dynamic, and above any small-buffer threshold
constexpr std::size_t kAlignment = 64;

// Keeps the compiler from eliding an allocation whose result is otherwise unused (GCC removes
// malloc/free and new/delete pairs it can see through).
template <typename T>
void escape(T* pointer) {
  asm volatile("" : : "g"(pointer) : "memory");
}

class CountingAllocator : public ::testing::Test {
 protected:
  void SetUp() override {
    g_allocations = 0;
    g_largest_allocation = 0;
  }
  void TearDown() override { g_count_allocations = false; }
  static void start() { g_count_allocations = true; }
  static long stop() {
    g_count_allocations = false;
    return g_allocations.load();
  }
};

// Defect: the counter replaced only operator new; Eigen allocates through
// aligned_malloc -> std::malloc, so `a = b + c` into a new VectorXd was counted as 0 and every
// allocation test was blind to Eigen temporaries.
TEST_F(CountingAllocator, SeesEigenMallocAllocations_RegressionBlindToMalloc) {
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(kSize, 0.0, 1.0);
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(kSize, 2.0);
  start();
  Eigen::VectorXd a = b + c;
  escape(a.data());
  const long allocations = stop();
  EXPECT_GE(allocations, 1) << kCountingScheme;
  EXPECT_GE(g_largest_allocation.load(), kSize * sizeof(double)) << kCountingScheme;
  EXPECT_DOUBLE_EQ(a[kSize - 1], 3.0);
}

// The usual hot-path culprit: a product assigned to a new matrix allocates the result (and the
// product's temporary); the same product into a preallocated matrix with noalias() does not.
TEST_F(CountingAllocator, SeesAProductTemporaryAndNotANoaliasProduct) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(kSize, kSize);
  Eigen::MatrixXd preallocated(kSize, kSize);
  start();
  Eigen::MatrixXd fresh = A.transpose() * A;
  escape(fresh.data());
  EXPECT_GE(stop(), 1) << kCountingScheme;
  g_allocations = 0;
  start();
  preallocated.noalias() = A.transpose() * A;
  escape(preallocated.data());
  EXPECT_EQ(stop(), 0) << kCountingScheme;
  EXPECT_TRUE(preallocated.isApprox(fresh));
}

TEST_F(CountingAllocator, SeesOperatorNew) {
  start();
  auto vector = std::make_unique<std::vector<int>>(kSize, 1);
  escape(vector->data());
  EXPECT_GE(stop(), 2);  // the vector object and its buffer
}

// Each function of the malloc family counts once and reports its size.
TEST_F(CountingAllocator, SeesEachMallocFamilyFunction) {
  start();
  void* m = std::malloc(10);
  escape(m);
  void* c = std::calloc(kSize, 8);
  escape(c);
  void* r = std::realloc(m, 1000);  // may move: an allocation
  escape(r);
  void* p = nullptr;
  const int status = posix_memalign(&p, kAlignment, 24);
  escape(p);
  void* a = std::aligned_alloc(kAlignment, 2 * kAlignment);
  escape(a);
  void* g = memalign(kAlignment, 32);
  escape(g);
  const long allocations = stop();
  EXPECT_EQ(status, 0);
  EXPECT_EQ(allocations, 6) << kCountingScheme;
  EXPECT_EQ(g_largest_allocation.load(), 1000u) << kCountingScheme;
  for (void* pointer : {c, r, p, a, g}) {
    ASSERT_NE(pointer, nullptr);
    // The pointers belong to the process's real allocator (glibc or the sanitizer's).
    EXPECT_GE(malloc_usable_size(pointer), 24u);
  }
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kAlignment, 0u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % kAlignment, 0u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(g) % kAlignment, 0u);
  for (void* pointer : {c, r, p, a, g}) std::free(pointer);
}

TEST_F(CountingAllocator, CountsNothingOutsideItsWindow) {
  Eigen::VectorXd outside = Eigen::VectorXd::Ones(kSize);
  escape(outside.data());
  void* m = std::malloc(100);
  escape(m);
  std::free(m);
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(g_largest_allocation.load(), 0u);
}

}  // namespace
