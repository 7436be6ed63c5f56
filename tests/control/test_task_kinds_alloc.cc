// The allocation guarantee of relative_pose_task.h and manipulability_task.h: update() does not
// touch the heap once the task is built. Eigen allocates with std::malloc, not operator new, so
// jolt/test_assets/counting_allocator.h (operator new only) would not see an Eigen temporary:
// this binary interposes malloc itself (glibc: the executable's malloc wins, __libc_* forward).
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <string>

#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/relative_pose_task.h"
#include "jolt/model/algorithms.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_count_allocations.load(std::memory_order_relaxed)) ++g_allocations;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t count_, std::size_t size) {
  count();
  return __libc_calloc(count_, size);
}
void* realloc(void* p, std::size_t size) {
  count();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

namespace jolt::control {
namespace {

TEST(TaskKindsAllocation, UpdatesDoNotAllocate) {
  const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/mobile_yumi.urdf");
  model::Data data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(model.nv(), 0.3);
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(model.nv(), 0.2);
  model::forwardKinematics(model, data, q, qd);
  ControlContext context;
  context.model = &model;
  context.data = &data;
  RelativePoseTask relative("rel", model, model.frameId("yumi_contact_l"),
                            model.frameId("yumi_contact_r"));
  ManipulabilityTask position("m3", model, model.frameId("yumi_contact_r"), 3);
  ManipulabilityTask pose("m6", model, model.frameId("yumi_contact_r"), 6);
  for (Task* task :
       {static_cast<Task*>(&relative), static_cast<Task*>(&position), static_cast<Task*>(&pose)}) {
    task->update(context);  // the first update latches the relative reference
    g_allocations = 0;
    g_count_allocations = true;
    for (int k = 0; k < 100; ++k) task->update(context);
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0) << task->name();
  }
  // The counter sees Eigen's heap (a vacuous zero would pass the loop above).
  g_allocations = 0;
  g_count_allocations = true;
  const Eigen::MatrixXd copy = relative.jacobian();
  g_count_allocations = false;
  EXPECT_GT(g_allocations.load(), 0);
  EXPECT_EQ(copy.rows(), 6);
  EXPECT_GT(position.value(), ManipulabilityTask::kMinManipulability);  // not the singular path
  EXPECT_GT(pose.value(), ManipulabilityTask::kMinManipulability);
}

}  // namespace
}  // namespace jolt::control
