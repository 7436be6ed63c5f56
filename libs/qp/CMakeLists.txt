add_library(jolt_qp
  src/hierarchical.cc
  src/solver.cc
  src/soft_constraints.cc
)
add_library(jolt::qp ALIAS jolt_qp)
target_include_directories(jolt_qp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_qp PUBLIC Eigen3::Eigen)

add_executable(bench_qp bench/bench_qp.cc)
target_link_libraries(bench_qp PRIVATE jolt::qp)
