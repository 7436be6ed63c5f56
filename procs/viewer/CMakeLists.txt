# jolt-viewer: live / replay 3D view of a run and its MP4 renderer (docs/viewer.md).
# jolt_viewer holds the logic (tests drive it offscreen through OSMesa); the executable adds the
# GLFW window (Debian libglfw3-dev).
find_package(glfw3 3.3 REQUIRED)
find_library(JOLT_VIEWER_OSMESA_LIBRARY OSMesa REQUIRED)
find_path(JOLT_VIEWER_OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)

add_library(jolt_viewer
  src/offscreen.cc
  src/scene_view.cc
  src/timeline.cc
  src/view_state.cc
  src/viewer.cc)
add_library(jolt::viewer ALIAS jolt_viewer)
target_include_directories(jolt_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${JOLT_VIEWER_OSMESA_INCLUDE_DIR})
target_link_libraries(jolt_viewer PUBLIC jolt_sim_node jolt::logtool jolt::control_yaml jolt::lcmio
                                         jolt::config jolt::lcmtypes Eigen3::Eigen
                                  PRIVATE ${JOLT_VIEWER_OSMESA_LIBRARY})

add_executable(jolt-viewer src/main.cc)
target_link_libraries(jolt-viewer PRIVATE jolt_viewer glfw)
if(TARGET jolt_assets)
  add_dependencies(jolt-viewer jolt_assets)
endif()

# Google Benchmark: one viewer frame offscreen (docs/viewer.md "Frame rate").
add_executable(bench_viewer bench/bench_viewer.cc)
target_link_libraries(bench_viewer PRIVATE jolt_viewer benchmark::benchmark)
target_compile_definitions(bench_viewer PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}")
