cmake_minimum_required(VERSION 3.25)
project(jolt VERSION 0.1.0 LANGUAGES C CXX)

# Release by default; -DJOLT_SANITIZE=address (or undefined) for a sanitizer build,
# -DCMAKE_BUILD_TYPE=Debug for a debug build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Development aid: folders to leave out of the build, e.g. -DJOLT_SKIP_DIRS="libs/qp;tests/qp".
set(JOLT_SKIP_DIRS "" CACHE STRING "Component folders to skip")
set(JOLT_SANITIZE "" CACHE STRING "Sanitizer to enable: address, undefined, or empty")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O2 -march=x86-64-v2)
endif()
if(JOLT_SANITIZE)
  add_compile_options(-fsanitize=${JOLT_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${JOLT_SANITIZE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)

enable_testing()
include(GoogleTest)

# Source root, so tests and processes can find assets and configs.
set(JOLT_SOURCE_DIR ${CMAKE_SOURCE_DIR})

# Wall-clock slack of the tests (ctest timeouts, tests/common/jolt/test_assets/time_factor.h):
# sanitizer builds run the lock-step groups 2-4x slower (measured on the integration suite under
# address,undefined: test_scenario_demo, test_golden_streams and test_scenario_vision passed
# 300 s; a 5 s launch took 18 s instead of < 10 s).
if(JOLT_SANITIZE)
  set(JOLT_TEST_TIME_FACTOR 4)
else()
  set(JOLT_TEST_TIME_FACTOR 1)
endif()

# jolt_add_test(NAME name SOURCES ... LIBS ... LABELS unit|integration [TIMEOUT s] [NETNS])
# NETNS runs the test inside a private network namespace with multicast on loopback
# (tools/netns-run), for tests that use real UDP multicast LCM.
function(jolt_add_test)
  cmake_parse_arguments(T "NETNS" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  # Shared fixtures (tests/common/jolt/test_assets/*.h).
  target_include_directories(${T_NAME} PRIVATE ${JOLT_SOURCE_DIR}/tests/common)
  target_compile_definitions(${T_NAME} PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}"
                                               JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}"
                                               JOLT_TEST_TIME_FACTOR=${JOLT_TEST_TIME_FACTOR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${JOLT_TEST_TIME_FACTOR}")
  if(T_NETNS)
    add_test(NAME ${T_NAME} COMMAND ${JOLT_SOURCE_DIR}/tools/netns-run $<TARGET_FILE:${T_NAME}>)
  else()
    add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
  if(JOLT_SANITIZE)
    # The library's own leaks are suppressed (tools/sanitizers/lsan.supp, with the evidence);
    # undefined behaviour stops the test with a stack (the default only prints and goes on).
    # Child processes (jolt-sim, tools/launch groups) inherit the environment.
    set_tests_properties(${T_NAME} PROPERTIES ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${JOLT_SOURCE_DIR}/tools/sanitizers/lsan.supp:print_suppressions=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  endif()
  if("unit" IN_LIST T_LABELS)
    set_property(GLOBAL APPEND PROPERTY JOLT_UNIT_TESTS ${T_NAME})
  endif()
endfunction()

# Components are discovered by folder so that adding one does not touch this file.
# Order matters: message types, then libraries, then the simulator/vision libraries, then
# processes, then tests.
if(EXISTS ${CMAKE_SOURCE_DIR}/lcmtypes/CMakeLists.txt)
  add_subdirectory(lcmtypes)
endif()
foreach(group libs sim vision procs tests)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${group}/CMakeLists.txt)
    add_subdirectory(${group})
  else()
    file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_SOURCE_DIR}/${group}
         ${CMAKE_SOURCE_DIR}/${group}/*)
    list(SORT children)
    foreach(child ${children})
      if(EXISTS ${CMAKE_SOURCE_DIR}/${group}/${child}/CMakeLists.txt
         AND NOT "${group}/${child}" IN_LIST JOLT_SKIP_DIRS)
        add_subdirectory(${group}/${child})
      endif()
    endforeach()
  endif()
endforeach()

# `cmake --build <dir> --target jolt_unit_tests`: only the unit-labelled test binaries (the
# bounded sanitizer step of .ci/run builds and runs just these).
get_property(jolt_unit_tests GLOBAL PROPERTY JOLT_UNIT_TESTS)
add_custom_target(jolt_unit_tests DEPENDS ${jolt_unit_tests})
