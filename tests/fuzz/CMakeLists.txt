# Fuzzing the one decode path (issue 22).
# - test_decode_smoke (every build): the fuzz oracles on a deterministic campaign per type.
# - with -DJOLT_FUZZ=ON and clang: a libFuzzer target per message type, fuzz_<type>, with
#   decode.cc compiled in with coverage, ASan and UBSan. tools/fuzz builds and runs them for a
#   bounded time; ctest runs each for JOLT_FUZZ_SECONDS (label fuzz).
jolt_add_test(NAME test_decode_smoke SOURCES test_decode_smoke.cc LIBS jolt::lcmio_decode
              LABELS unit TIMEOUT 120)
target_include_directories(test_decode_smoke PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

option(JOLT_FUZZ "Build libFuzzer targets per message type (clang)" OFF)
set(JOLT_FUZZ_SECONDS 3 CACHE STRING "Seconds per fuzz target in ctest (label fuzz)")
if(JOLT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "JOLT_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang; got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                 -fno-omit-frame-pointer -g)
  foreach(type ${JOLT_LCM_TYPE_NAMES})
    add_executable(fuzz_${type} fuzz_decode.cc ${JOLT_SOURCE_DIR}/libs/lcmio/src/decode.cc)
    target_compile_definitions(fuzz_${type} PRIVATE JOLT_FUZZ_TYPE=${type})
    target_include_directories(fuzz_${type} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${JOLT_SOURCE_DIR}/libs/lcmio/include)
    target_link_libraries(fuzz_${type} PRIVATE jolt::lcmtypes)
    target_compile_options(fuzz_${type} PRIVATE ${fuzz_flags})
    target_link_options(fuzz_${type} PRIVATE ${fuzz_flags})
    list(APPEND fuzz_targets fuzz_${type})
    set(corpus ${CMAKE_BINARY_DIR}/fuzz-corpus/${type})
    file(MAKE_DIRECTORY ${corpus})
    add_test(NAME fuzz_${type}
             COMMAND ${CMAKE_COMMAND} -E env UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
                     $<TARGET_FILE:fuzz_${type}> -max_total_time=${JOLT_FUZZ_SECONDS}
                     -malloc_limit_mb=64 -rss_limit_mb=1024 -max_len=4096 -print_final_stats=1
                     ${corpus})
    set_tests_properties(fuzz_${type} PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
  add_custom_target(fuzz_all DEPENDS ${fuzz_targets})
endif()

# The fuzz campaign against a running real-time group (vision_strike: procman, logger, vision,
# controller, sim) over UDP multicast inside a private network namespace; ~1 min. Not in the
# fuzz-only build of tools/fuzz (no processes there).
if(TARGET jolt-sim AND TARGET jolt-procman)
jolt_add_test(NAME test_fuzz_campaign
  SOURCES test_fuzz_campaign.cc
  LIBS jolt::lcmio jolt::config yaml-cpp
  LABELS integration
  TIMEOUT 300
  NETNS)
add_dependencies(test_fuzz_campaign jolt-sim jolt-controller jolt-vision jolt-logger
                 jolt-procman jolt-log)
if(TARGET jolt_assets)
  add_dependencies(test_fuzz_campaign jolt_assets)
endif()
endif()
