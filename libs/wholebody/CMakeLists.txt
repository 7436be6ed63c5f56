# jolt::wholebody — compliant whole-body control of seed 003 section 2: null-space torque
# hierarchies (static / dynamic consistency), joint impedance with base/upper-body decoupling,
# the admittance interface of a velocity-controlled base, and the whole-body IK that arranges the
# controller's task and constraint kinds (jolt::control) in priority levels solved by jolt::qp's
# HierarchicalSolver. No LCM, no simulator inside.
add_library(jolt_wholebody src/null_space.cc src/null_space_potentials.cc src/joint_impedance.cc
                           src/base_admittance.cc src/whole_body_ik.cc src/whole_body_controller.cc)
add_library(jolt::wholebody ALIAS jolt_wholebody)
target_include_directories(jolt_wholebody PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# jolt::control_kinds: the null-space potentials reuse the manipulability and self_collision
# kinds' geometry (null_space_potentials.h).
target_link_libraries(jolt_wholebody PUBLIC jolt::control jolt::control_kinds jolt::model jolt::qp
                                             jolt::config_archive Eigen3::Eigen)

# Benchmark: the whole-body cycle beside the Panda task-space QP cycle (docs/wholebody.md).
add_executable(bench_wholebody bench/bench_wholebody.cc)
target_link_libraries(bench_wholebody PRIVATE jolt::wholebody jolt::control_yaml jolt::cli)
target_compile_definitions(bench_wholebody PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}"
                                                   JOLT_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets")
add_dependencies(bench_wholebody jolt_assets)  # defined in sim/models (resolved at generate time)
