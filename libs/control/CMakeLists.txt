# Control laws, tasks and constraints over jolt::model (no LCM inside): the JointHold law (also
# the QP fallback), the task-space QP controller, its tasks/constraints, the sequencer and the
# YAML builder.
add_library(jolt_control
  src/joint_hold.cc
  src/task.cc
  src/tasks.cc
  src/constraints.cc
  src/com_constraint.cc
  src/qp_controller.cc
  src/trajectory.cc
  src/sequencer.cc
  src/impact.cc src/momentum_observer.cc
  src/controller_config.cc
  src/validation.cc)
add_library(jolt::control ALIAS jolt_control)
target_include_directories(jolt_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_control PUBLIC jolt::model jolt::qp jolt::collision jolt::config
                                          Eigen3::Eigen)
