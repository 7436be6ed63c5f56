# Hitting (seed 000 §6, docs/hitting.md): the core math of jolt/control/hitting.h (analytic
# gradients against finite differences, Stein divergence, DS convergence), the task kinds
# hitting_ds, directional_inertia, inertia_stein, and the lock-step hitting experiment
# (MuJoCo + QP in one process; CI: two goals per option; jolt-hitting-sweep: the 20 goals).
jolt_add_test(NAME test_hitting SOURCES test_hitting.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_hitting jolt_assets)

add_library(jolt_hitting_experiment STATIC hitting_experiment.cc)
# box_pose_source: vision renders the sim camera and runs jolt-vision's pipeline on it, the
# way jolt-sim and jolt-vision convert images (sim_node::toMessage, vision_node::toImageView).
target_link_libraries(jolt_hitting_experiment PUBLIC jolt::control_yaml jolt::sim jolt::scene_mjcf
                                                     jolt::logtool jolt::config jolt_sim_node
                                                     jolt_vision_node mujoco::mujoco)
target_include_directories(jolt_hitting_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                         ${JOLT_SOURCE_DIR}/tests/common)
target_compile_definitions(jolt_hitting_experiment PRIVATE JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")

jolt_add_test(NAME test_hitting_experiment SOURCES test_hitting_experiment.cc
              LIBS jolt_hitting_experiment LABELS integration TIMEOUT 600)
add_dependencies(test_hitting_experiment jolt_assets)

add_executable(jolt-hitting-sweep hitting_sweep.cc)
target_link_libraries(jolt-hitting-sweep PRIVATE jolt_hitting_experiment jolt::lcmio jolt::cli)
target_compile_definitions(jolt-hitting-sweep PRIVATE JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")

jolt_add_test(NAME test_hitting_kinds SOURCES test_hitting_kinds.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_hitting_kinds jolt_assets)

# tools/experiment hitting -- --goals 2 runs the sweep's code into a run folder: the per-run CSV
# (header + 4 options x 2 goals), the sweep's PASS verdict and the lambda_h curves (CSV, PNG)
# land there.
add_test(NAME test_experiment_hitting
         COMMAND bash -c
                 "dir=${CMAKE_BINARY_DIR}/test-runs/experiment_hitting; rm -rf $dir; mkdir -p $dir; \
                  JOLT_BUILD_DIR=${CMAKE_BINARY_DIR} ${JOLT_SOURCE_DIR}/tools/experiment hitting --run-dir $dir -- --goals 2 > $dir.out 2>&1 && \
                  test \$(wc -l < $dir/hitting_runs.csv) = 9 && \
                  grep -q '^option,goal_x_m,goal_y_m' $dir/hitting_runs.csv && \
                  grep -q 'verdict: PASS (2 checks)' $dir/output.txt && test -s $dir/versions.txt && \
                  grep -q '^option,t_s,lambda_h_kg' $dir/hitting_lambda_h.csv && \
                  test \$(grep -c '^stein,' $dir/hitting_lambda_h.csv) -gt 10 && \
                  test -s $dir/hitting_lambda_h.png")
set_tests_properties(test_experiment_hitting PROPERTIES LABELS integration TIMEOUT 120)
