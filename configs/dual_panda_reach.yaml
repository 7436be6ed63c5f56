# Two Pandas facing each other (robot: dual_panda, one tree of 14 joints; issue 16) under ONE
# task-space QP controller: each hand reaches its own pose beside the 0.3 m box, then the hands
# move past each other over the box, then back to the first poses. Joint, velocity,
# acceleration, torque and torque-rate limits of both arms, the table and the box as obstacles,
# each arm's self-collision pairs and the 120 pairs between the arms (configs/robots/
# dual_panda.yaml) are constraints of the one QP.
#   tools/launch configs/dual_panda_reach.yaml [--lockstep|--realtime] [--duration S]
scenario:
  name: dual_panda_reach
  description: Two Pandas, one QP controller, one pose target per hand

robot: dual_panda   # configs/robots/dual_panda.yaml: two configs/robots/panda.yaml, prefixed

processes:
  - name: logger
    command: ${JOLT_BUILD_DIR}/bin/jolt-logger
    args: [--config, '${CONFIG}', --output, '${RUN_DIR}/lcmlog']
    ready: {heartbeat: logger}
    start_order: 0
    stop_timeout_s: 3
  - name: controller
    command: ${JOLT_BUILD_DIR}/bin/jolt-controller
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}']
    ready: {heartbeat: controller}
    realtime: {priority: 81, cpus: [1]}
    start_order: 1
    restart: {max: 2, backoff_initial_s: 0.5, backoff_max_s: 2}
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-10}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}
    start_order: 2
    ends_run: true

expect:
  phases: [reach, cross_over, back]
  max_phase_timeouts: 0
  final_errors:
    - {error: left_pose.position_m, max: 0.002}
    - {error: right_pose.position_m, max: 0.002}
    - {error: left_pose.orientation_deg, max: 1.0}
    - {error: right_pose.orientation_deg, max: 1.0}
  clearance: {min: 0.0}            # capsules to the box and the table (collision.safety 20 mm)
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

logger:
  max_file_mb: 256

lcm:
  url: ""

scene:
  include: scenes/dual_panda_scene.yaml

sim:
  mode: lockstep
  timestep: 0.001
  duration: 0
  # Both arms at the profile's home_q (the ready posture); drive bounds: the profile's.
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  brake_damping: 1000
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000

controller:
  law: qp
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2, 20, 20, 20, 20, 5, 5, 2]
  stale_state_ms: 20
  cycle_budget_us: 1000
  target_timeout_ms: 200
  workspace: {min: [-0.9, -0.9, 0.0], max: [0.9, 0.9, 1.2]}
  qp:
    period_s: 0.001
    tasks:
      left_pose:
        type: ee_pose
        frame: left_panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]
        weight: 1000
      right_pose:
        type: ee_pose
        frame: right_panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]
        weight: 1000
      posture:
        type: posture
        stiffness: 10
        weight: 1
      regularisation:
        type: joint_regularisation
        weight: 0.001
        damping: 1.0
    constraints:
      joint_acceleration: {}     # the robot profile's limits, both arms
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.9}
      torque: {scale: 0.95}
      torque_rate: {relaxable: true}
      collision:
        influence: 0.15
        safety: 0.02
        gain_distance: 100
        gain_velocity: 20
        obstacles: [{name: box}, {name: table}]
        # The bases sit on the table.
        ignore: [[left_panda_link1, table], [right_panda_link1, table]]
      # Each arm's pairs and the 120 pairs between the arms. Stiffer, wider and with more margin
      # than the single Panda's (0.1 m, 5 mm, 25/10 in panda_reach): two hands close at twice one
      # hand's speed, and a critically damped CBF entered at distance h0 with rate h0_dot stays
      # >= 0 only when h0_dot > -sqrt(k2) h0 (0.47 m/s for 25 and 0.095 m: with those gains the
      # hands of tests/scenarios/data/dual_panda_reach_same_target.yaml met at 0.17 m/s and the
      # capsules overlapped 9 mm). Measured with these: the closest pair (hand-hand) still comes
      # 14 mm inside `safety` (16 mm apart; the four nearly parallel rows between two hands hold
      # less well than one alone), so safety is 30 mm.
      self_collision:
        influence: 0.15
        safety: 0.03
        gain_distance: 100
        gain_velocity: 20

  # Targets [x, y, z, qw, qx, qy, qz] of each pad's contact frame (world), pads facing down,
  # each hand turned like its base (left_ faces -y, right_ faces +y).
  sequence:
    - name: reach
      tasks:
        left_pose: {target: [0.15, 0.22, 0.42, 0, 0.70710678, -0.70710678, 0]}
        right_pose: {target: [-0.15, -0.22, 0.42, 0, 0.70710678, 0.70710678, 0]}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
              pose_tasks: [left_pose, right_pose], settle_s: 0.3, timeout_s: 5}
    - name: cross_over
      tasks:
        left_pose: {target: [-0.15, 0.12, 0.48, 0, 0.70710678, -0.70710678, 0], duration_s: 2.0}
        right_pose: {target: [0.18, -0.12, 0.56, 0, 0.70710678, 0.70710678, 0], duration_s: 2.0}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
              pose_tasks: [left_pose, right_pose], settle_s: 0.3, timeout_s: 5}
    - name: back
      tasks:
        left_pose: {target: [0.15, 0.22, 0.42, 0, 0.70710678, -0.70710678, 0], duration_s: 2.0}
        right_pose: {target: [-0.15, -0.22, 0.42, 0, 0.70710678, 0.70710678, 0], duration_s: 2.0}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
              pose_tasks: [left_pose, right_pose], settle_s: 0.3, timeout_s: 5}
