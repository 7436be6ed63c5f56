jolt_add_test(NAME test_control
  SOURCES test_joint_hold.cc test_task_axes.cc test_sequencer_objects.cc test_impact_object.cc
          test_drive_friction_observer.cc test_task_kinds.cc
          test_reference_spreading.cc test_group_impact_detector.cc
  LIBS jolt::control_yaml LABELS unit TIMEOUT 60)
add_dependencies(test_control jolt_assets)
jolt_add_test(NAME test_qp_controller SOURCES test_qp_controller.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 120)
add_dependencies(test_qp_controller jolt_assets)
jolt_add_test(NAME test_self_collision SOURCES test_self_collision.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_self_collision jolt_assets)
# Allocation guarantees (the counting allocator replaces global allocation functions: its own
# binary).
jolt_add_test(NAME test_control_allocation SOURCES test_control_allocation.cc
              LIBS jolt::control_yaml LABELS unit TIMEOUT 60)
add_dependencies(test_control_allocation jolt_assets)
