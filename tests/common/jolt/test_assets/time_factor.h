// Wall-clock slack for tests that bound how long something takes (a launch that must not wait
// for its guard, a stop that must escalate in time): 1 in ordinary builds, 4 in sanitizer builds
// (JOLT_TEST_TIME_FACTOR, set by jolt_add_test in CMakeLists.txt, which also scales the ctest
// timeouts). Lower bounds (at least this long) are not scaled.
#pragma once

namespace jolt::test_assets {

#ifndef JOLT_TEST_TIME_FACTOR
#define JOLT_TEST_TIME_FACTOR 1
#endif
inline constexpr int kTestTimeFactor = JOLT_TEST_TIME_FACTOR;

}  // namespace jolt::test_assets
