# The dual-arm swift grab (seed 000 section 5.2, issue 18, docs/grab.md): the four reference
# spreading controllers of seed 000 Fig. 8 in lock-step (MuJoCo + QP in one process). CI: the
# 0.4 m/s grid; tools/experiment grab: every speed and lateness of configs/grab.yaml.
add_library(jolt_grab_experiment STATIC grab_experiment.cc)
target_link_libraries(jolt_grab_experiment PUBLIC jolt::control_yaml jolt::sim jolt::scene_mjcf
                                                  jolt::config jolt::logtool)
target_include_directories(jolt_grab_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                      ${JOLT_SOURCE_DIR}/tests/common)

jolt_add_test(NAME test_grab_experiment SOURCES test_grab_experiment.cc
              LIBS jolt_grab_experiment LABELS integration TIMEOUT 600)
add_dependencies(test_grab_experiment jolt_assets)
