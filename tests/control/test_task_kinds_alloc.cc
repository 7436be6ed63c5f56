// The allocation guarantee of relative_pose_task.h and manipulability_task.h: update() does not
// touch the heap once the task is built (the counting allocator replaces operator new in this
// binary only).
#include <gtest/gtest.h>

#include <string>

#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/relative_pose_task.h"
#include "jolt/model/algorithms.h"
#include "jolt/test_assets/counting_allocator.h"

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
  // The counter counts (a vacuous zero would pass the loop above).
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
