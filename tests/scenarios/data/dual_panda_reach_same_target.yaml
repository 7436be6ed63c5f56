# configs/dual_panda_reach.yaml broken on purpose (tests/scenarios test_scenario_verdicts): the
# cross_over phase sends both pads to the same point above the box. The collision pairs between
# the arms (configs/robots/dual_panda.yaml) keep the pads apart, so neither reaches its target:
# the phase times out and the run must FAIL with the measured errors (tools/launch exits 3),
# with no bound violated and no impact between the arms.
include: ../../../configs/dual_panda_reach.yaml
controller:
  sequence:
    - name: reach
      tasks:
        left_pose: {target: [0.15, 0.22, 0.42, 0, 0.70710678, -0.70710678, 0]}
        right_pose: {target: [-0.15, -0.22, 0.42, 0, 0.70710678, 0.70710678, 0]}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
              pose_tasks: [left_pose, right_pose], settle_s: 0.3, timeout_s: 5}
    - name: cross_over
      tasks:
        left_pose: {target: [0, 0, 0.50, 0, 0.70710678, -0.70710678, 0], duration_s: 2.0}
        right_pose: {target: [0, 0, 0.50, 0, 0.70710678, 0.70710678, 0], duration_s: 2.0}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
              pose_tasks: [left_pose, right_pose], settle_s: 0.3, timeout_s: 5}
