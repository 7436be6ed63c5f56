# configs/panda_reach.yaml broken on purpose (tests/scenarios test_scenario_verdicts): the first
# reach target is 0.2 m above the workspace (controller.workspace max z 1.2) and out of the arm's
# reach. The run must print FAIL with the measured values and tools/launch must exit 3.
include: ../../../configs/panda_reach.yaml
controller:
  sequence:
    - name: reach_left
      tasks:
        ee_pose: {target: [0.40, 0.30, 1.40, 0, 1, 0, 0]}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1, settle_s: 0.3,
              timeout_s: 8}
    - name: through_obstacle
      tasks:
        ee_pose: {target: [0.45, -0.10, 0.45, 0, 1, 0, 0], duration_s: 2.0}
      until: {elapsed_s: 3.0}
    - name: dash_beyond_limits
      tasks:
        ee_pose: {target: [0.30, 0.0, 1.15, 0, 1, 0, 0], duration_s: 0.3}
      until: {elapsed_s: 2.5}
    - name: reach_rotated
      tasks:
        ee_pose: {target: [0.35, -0.35, 0.50, 0, 0.968863, 0.247597, 0]}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1, settle_s: 0.3,
              timeout_s: 8}
