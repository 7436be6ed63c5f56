# The governor experiment (seed 000 Fig. 3, configs/governor.yaml): jolt::sim + ControllerNode +
# PlannerNode in lock-step in one process, reactive QP (planner passthrough) vs MPC-governed.
jolt_add_test(NAME test_scenario_governor
  SOURCES test_scenario_governor.cc
  LIBS jolt_controller_node jolt_planner_node jolt_sim_node jolt::collision jolt::logtool
       mujoco::mujoco
  LABELS integration
  TIMEOUT 180)
add_dependencies(test_scenario_governor jolt_assets)

# The same governed loop as processes (logger, controller, planner, sim over LCM, lock-step)
# through tools/launch inside a private network namespace; checks the log, runs it twice.
jolt_add_test(NAME test_scenario_governor_launch
  SOURCES test_scenario_governor_launch.cc
  LIBS jolt_planner_node jolt_sim_node jolt::collision jolt::lcmtypes mujoco::mujoco
  LABELS integration
  TIMEOUT 300
  NETNS)
add_dependencies(test_scenario_governor_launch jolt-sim jolt-controller jolt-planner jolt-logger
                 jolt-procman jolt-log jolt_assets)

# tools/experiment governor runs this same binary into a run folder: the comparison table lands
# there (comparison.txt, output.txt, governor.png); an unknown experiment is a usage error (78).
add_test(NAME test_experiment_governor
         COMMAND bash -c
                 "dir=${CMAKE_BINARY_DIR}/test-runs/experiment_governor; rm -rf $dir; mkdir -p $dir; \
                  JOLT_BUILD_DIR=${CMAKE_BINARY_DIR} ${JOLT_SOURCE_DIR}/tools/experiment governor --run-dir $dir > $dir.out 2>&1 && \
                  grep -q '=== governor experiment' $dir/comparison.txt && \
                  grep -q '=== governor experiment' $dir/output.txt && test -s $dir/versions.txt && \
                  test -s $dir/governor.png && \
                  { ${JOLT_SOURCE_DIR}/tools/experiment nosuch > /dev/null 2>&1; test $? = 78; }")
set_tests_properties(test_experiment_governor PROPERTIES LABELS integration TIMEOUT 180)
