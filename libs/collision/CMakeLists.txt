# jolt::collision — signed distances between robot capsules and scene obstacles: closed form for
# sphere/capsule/half-space pairs, libccd (GJK + EPA on margin-inflated shapes) for boxes.
pkg_check_modules(JOLT_CCD REQUIRED IMPORTED_TARGET ccd)

add_library(jolt_collision src/distance.cc)
add_library(jolt::collision ALIAS jolt_collision)
target_include_directories(jolt_collision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_collision PUBLIC Eigen3::Eigen PRIVATE PkgConfig::JOLT_CCD)
