# Whole process groups launched through tools/launch (procman, logger, sim, controller) inside a
# private network namespace, in lock-step.
jolt_add_test(NAME test_scenario_demo SOURCES test_scenario_demo.cc LIBS jolt::lcmtypes yaml-cpp
              LABELS integration TIMEOUT 300 NETNS)
add_dependencies(test_scenario_demo jolt-sim jolt-controller jolt-logger jolt-procman jolt-log
                 jolt_assets)

# The verdicts of configs/impact_wall.yaml and of its broken variant (data/).
jolt_add_test(NAME test_scenario_verdicts SOURCES test_scenario_verdicts.cc
              LABELS integration TIMEOUT 300 NETNS)
add_dependencies(test_scenario_verdicts jolt-sim jolt-controller jolt-logger jolt-procman jolt-log
                 jolt_assets)
