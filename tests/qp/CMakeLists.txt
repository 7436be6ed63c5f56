jolt_add_test(NAME test_qp SOURCES test_qp.cc test_hierarchical.cc LIBS jolt::qp LABELS unit)
