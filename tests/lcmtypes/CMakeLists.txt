string(REPLACE ";" "," type_list "${JOLT_LCM_TYPE_NAMES}")
jolt_add_test(NAME test_lcmtypes SOURCES test_lcmtypes.cc LIBS jolt::lcmtypes LABELS unit
              TIMEOUT 60)
add_dependencies(test_lcmtypes jolt_lcmtypes_jar)
target_compile_definitions(test_lcmtypes PRIVATE JOLT_LCM_TYPES="${type_list}"
                                                 JOLT_LCM_JAR="${JOLT_LCM_JAR}"
                                                 JAR_EXECUTABLE="${Java_JAR_EXECUTABLE}")
