# Bimanual carry with the whole-body IK (issue 16, seed 003 section 2.2.1 "relative pose of the
# hands"): the mobile YuMi's right hand goes 1 m to its right and turns 15 deg about the
# vertical; its left hand has no target of its own, it keeps its start pose RELATIVE TO THE RIGHT
# HAND (kind relative_pose), one priority level below the right hand and above the posture, as if
# both held one box. The base carries both. Everything else (robot, sim, impedance, admittance,
# limits): configs/mobile_yumi_reach.yaml.
#   tools/launch configs/mobile_yumi_bimanual.yaml [--lockstep|--realtime] [--headless]
include: mobile_yumi_reach.yaml

scenario:
  name: mobile_yumi_bimanual
  description: Mobile YuMi right-hand reach with the left hand held relative to the right

expect:
  phases: [settle, reach_right, stay]
  max_phase_timeouts: 0
  # left_hand is the relative pose (below): its error at the measured state, within the bound
  # tests/scenario_wholebody test_scenario_bimanual checks along the whole run (3e-4 m;
  # tools/launch measured 5e-8 m at the end).
  final_errors:
    - {error: right_hand.position_m, max: 0.01}
    - {error: left_hand.position_m, max: 0.0003}
  final_positions:
    - {frame: yumi_contact_r, target: [0.4965, -1.2856, 0.9523], max: 0.01}
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

controller:
  qp:
    tasks:
      # The included left_hand (an ee_pose) becomes the pose of the left contact frame in the
      # right one (keys merge: frame and stiffness stay), held at its start value
      # [x, y, z, qw, qx, qy, qz] of the first update (no target: the relative pose it sees).
      left_hand:
        type: relative_pose
        relative_to_frame: yumi_contact_r
  whole_body:
    levels:
      - {name: limits, constraints: [joint_position, joint_velocity, self_collision]}
      - {name: right_hand, tasks: [right_hand]}
      - {name: bimanual, tasks: [left_hand]}
      - {name: posture, tasks: [posture]}

  # Start pose of the right contact frame (world): (0.4965, -0.2856, 0.9523),
  # (0.6754, -0.2551, 0.6621, -0.2008); the target turns it 15 deg about world z.
  sequence:
    - name: settle
      until: {elapsed_s: 1.0}
    - name: reach_right
      tasks:
        right_hand: {target: [0.4965, -1.2856, 0.9523, 0.6959, -0.3393, 0.6232, -0.1109]}
      until: {ee_position_error_below: 0.01, pose_task: right_hand, settle_s: 0.5,
              timeout_s: 12}
    - name: stay
      until: {elapsed_s: 2.0}
