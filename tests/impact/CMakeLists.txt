# Impact model, impact-aware constraints and momentum observer (docs/impact.md).
jolt_add_test(NAME test_impact SOURCES test_impact_model.cc test_simultaneous_impact.cc
              LIBS jolt::control_yaml LABELS unit
              TIMEOUT 120)
add_dependencies(test_impact jolt_assets)
jolt_add_test(NAME test_impact_sim SOURCES test_impact_sim.cc test_simultaneous_impact_sim.cc
              LIBS jolt::control_yaml jolt::sim
              LABELS unit TIMEOUT 300)
add_dependencies(test_impact_sim jolt_assets)
jolt_add_test(NAME test_impact_config SOURCES test_impact_config.cc test_simultaneous_impact_config.cc
              LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_impact_config jolt_assets)
