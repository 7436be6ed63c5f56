jolt_add_test(NAME test_collision SOURCES test_collision.cc LIBS jolt::collision LABELS unit
              TIMEOUT 60)
