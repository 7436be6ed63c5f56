# Hitting (seed 000 §6, docs/hitting.md): the core math of jolt/control/hitting.h (analytic
# gradients against finite differences, Stein divergence, DS convergence), the task kinds
# hitting_ds, directional_inertia, inertia_stein, and the lock-step hitting experiment
# (MuJoCo + QP in one process; CI: two goals per option; jolt-hitting-sweep: the 20 goals).
jolt_add_test(NAME test_hitting SOURCES test_hitting.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_hitting jolt_assets)

add_library(jolt_hitting_experiment STATIC hitting_experiment.cc)
target_link_libraries(jolt_hitting_experiment PUBLIC jolt::control_yaml jolt::sim jolt::scene_mjcf
                                                     jolt::logtool jolt::config)
target_include_directories(jolt_hitting_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                         ${JOLT_SOURCE_DIR}/tests/common)
target_compile_definitions(jolt_hitting_experiment PRIVATE JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")

jolt_add_test(NAME test_hitting_experiment SOURCES test_hitting_experiment.cc
              LIBS jolt_hitting_experiment LABELS integration TIMEOUT 600)
add_dependencies(test_hitting_experiment jolt_assets)

add_executable(jolt-hitting-sweep hitting_sweep.cc)
target_link_libraries(jolt-hitting-sweep PRIVATE jolt_hitting_experiment jolt::lcmio)
target_compile_definitions(jolt-hitting-sweep PRIVATE JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")

jolt_add_test(NAME test_hitting_kinds SOURCES test_hitting_kinds.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_hitting_kinds jolt_assets)
