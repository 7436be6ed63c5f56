jolt_add_test(NAME test_planner SOURCES test_planner.cc LIBS jolt_planner_node LABELS unit
              TIMEOUT 60)
add_dependencies(test_planner jolt_assets)
