# The allocation counter itself (tests/common/jolt/test_assets/counting_allocator.h): it must see
# Eigen's malloc-backed temporaries, or every "does not allocate" test is blind to them.
jolt_add_test(NAME test_counting_allocator SOURCES test_counting_allocator.cc LIBS Eigen3::Eigen
              LABELS unit TIMEOUT 30)
