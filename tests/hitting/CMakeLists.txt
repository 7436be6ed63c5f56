# Hitting (seed 000 §6, docs/hitting.md): the core math of jolt/control/hitting.h (analytic
# gradients against finite differences, Stein divergence, DS convergence) and the task kinds
# hitting_ds, directional_inertia, inertia_stein on the Panda model.
jolt_add_test(NAME test_hitting SOURCES test_hitting.cc LIBS jolt::control_yaml
              LABELS unit TIMEOUT 60)
add_dependencies(test_hitting jolt_assets)
