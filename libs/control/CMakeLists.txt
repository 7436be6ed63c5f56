# Control (no LCM inside), three targets with explicit dependencies:
#   jolt::control        the core: the Task / Constraint interfaces, the kind registry, the QP
#                        controller that stacks them, the sequencer, trajectories, the JointHold
#                        law (also the QP fallback), the impact model and the momentum observer.
#                        No YAML in its headers or its link interface.
#   jolt::control_kinds  the task and constraint kinds, one file each (include/jolt/control/kinds,
#                        src/kinds), registered under their YAML `type:` at static
#                        initialisation; linked whole so no registration is dropped.
#   jolt::control_yaml   the YAML builder: QpController, Sequencer and robot profile from a
#                        scenario config (jolt/control/yaml/controller_config.h).
add_library(jolt_control
  src/joint_hold.cc
  src/task.cc
  src/constraint.cc
  src/kind.cc
  src/pose_reference.cc
  src/qp_controller.cc
  src/trajectory.cc
  src/sequencer.cc
  src/impact_model.cc
  src/simultaneous_impact.cc
  src/reference_spreading.cc
  src/group_impact_detector.cc
  src/hitting.cc
  src/momentum_observer.cc
  src/drive_friction_observer.cc
  src/impact_identifier.cc
  src/validation.cc)
add_library(jolt::control ALIAS jolt_control)
target_include_directories(jolt_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_control PUBLIC jolt::model jolt::qp jolt::collision jolt::scene
                                          jolt::config_archive Eigen3::Eigen)

file(GLOB JOLT_CONTROL_KIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/kinds/*.cc)
add_library(jolt_control_kinds_objects STATIC ${JOLT_CONTROL_KIND_SOURCES})
target_link_libraries(jolt_control_kinds_objects PUBLIC jolt::control)
set_target_properties(jolt_control_kinds_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Consumers link the kinds whole: each kind's registration is a static initialiser nothing
# refers to, which a plain static library would let the linker drop.
add_library(jolt_control_kinds INTERFACE)
add_library(jolt::control_kinds ALIAS jolt_control_kinds)
target_link_libraries(jolt_control_kinds
                      INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,jolt_control_kinds_objects>")

add_library(jolt_control_yaml yaml/src/controller_config.cc yaml/src/clearance_monitor.cc)
add_library(jolt::control_yaml ALIAS jolt_control_yaml)
target_include_directories(jolt_control_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/yaml/include)
target_link_libraries(jolt_control_yaml PUBLIC jolt::control jolt::control_kinds jolt::config
                                               jolt::scene_yaml)
