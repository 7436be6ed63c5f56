# Whole-body reach beyond the arms (issue 16, seed 003 section 2): the mobile YuMi (planar
# velocity-servoed base, torso, two 7-DoF arms; configs/robots/mobile_yumi.yaml) brings both
# hands to targets 1.5 m to its right. The arms alone reach ~0.6 m: the whole-body IK (strict
# priority: hands, then a posture of the upper body) lets the base carry them. The law
# `whole_body` runs the IK on its reference state, the base admittance (its velocity is the base
# command, MODE_VELOCITY) and the joint impedance (M_d = M_qq: no tau_ext needed) in the
# controller; MuJoCo simulates the robot, its base servo and its drives (docs/wholebody.md).
#   tools/launch configs/mobile_yumi_reach.yaml [--lockstep|--realtime] [--headless]
scenario:
  name: mobile_yumi_reach
  description: Mobile YuMi whole-body IK + impedance + base admittance, both hands 1.5 m away

robot: mobile_yumi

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
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-16}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}
    start_order: 2
    ends_run: true

expect:
  phases: [settle, reach_right, stay]
  max_phase_timeouts: 0
  # Measured: the controller's task errors at the measured state, and the hands' frames from the
  # logged joint positions.
  final_errors:
    - {error: right_hand.position_m, max: 0.01}
    - {error: left_hand.position_m, max: 0.01}
  final_positions:
    - {frame: yumi_contact_r, target: [0.4965, -1.7856, 0.9523], max: 0.01}
    - {frame: yumi_contact_l, target: [0.4974, -1.2854, 0.9557], max: 0.01}
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

logger:
  max_file_mb: 256

lcm:
  url: ""

scene:
  include: scenes/mobile_yumi_scene.yaml

sim:
  mode: lockstep
  timestep: 0.001
  duration: 0
  # The controller's joint order (jolt::model: base, torso, left arm, right arm; each arm in
  # chain order 1 2 7 3 4 5 6).
  joints: [base_x_joint, base_y_joint, base_yaw_joint, torso_joint,
           yumi_joint_1_l, yumi_joint_2_l, yumi_joint_7_l, yumi_joint_3_l, yumi_joint_4_l,
           yumi_joint_5_l, yumi_joint_6_l,
           yumi_joint_1_r, yumi_joint_2_r, yumi_joint_7_r, yumi_joint_3_r, yumi_joint_4_r,
           yumi_joint_5_r, yumi_joint_6_r]
  # A collision-free start (tests/sim test_velocity_servo).
  initial_q: [0, 0, 0, 0,
              0.051, -1.014, 0.157, 0.658, -2.752, 0.385, 1.396,
              0.305, -1.069, -0.333, 0.504, -0.236, -0.383, 1.640]
  brake_damping: 100
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000

controller:
  law: whole_body
  # The fallback hold (the base joints are velocity servos: their entries are unused).
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    damping: [0, 0, 0, 20, 10, 10, 5, 5, 2, 1, 1, 10, 10, 5, 5, 2, 1, 1]
  stale_state_ms: 20
  cycle_budget_us: 1000
  target_timeout_ms: 200
  workspace: {min: [-3, -3, 0.0], max: [3, 3, 2.0]}
  qp:
    period_s: 0.001
    sequencer_limits: {max_linear_speed: 0.3, max_angular_speed: 1.0, max_joint_speed: 0.5,
                       min_duration: 0.5}
    # The tasks and constraints of the whole-body IK (levels: controller.whole_body).
    tasks:
      right_hand:
        type: ee_pose
        frame: yumi_contact_r
        stiffness: 100
      left_hand:
        type: ee_pose
        frame: yumi_contact_l
        stiffness: 100
      # The upper body's start posture, below the hands; the base rows weigh 0 (the base is
      # free to carry the hands).
      posture:
        type: posture
        stiffness: 25
        weight: [0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
        target: [0, 0, 0, 0,
                 0.051, -1.014, 0.157, 0.658, -2.752, 0.385, 1.396,
                 0.305, -1.069, -0.333, 0.504, -0.236, -0.383, 1.640]
    constraints:
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.8}
      # Self and arm-arm collision: the profile's 101 capsule pairs (configs/robots/mobile_yumi.yaml),
      # the distance CBF of the Panda's (docs/controller.md), in the IK's top level.
      self_collision: {influence: 0.1, safety: 0.01, gain_distance: 25, gain_velocity: 10}
  whole_body:
    levels:
      - {name: limits, constraints: [joint_position, joint_velocity, self_collision]}
      - {name: hands, tasks: [right_hand, left_hand]}
      - {name: posture, tasks: [posture]}
    # Upper body (torso, left arm, right arm): M_d = M_qq, so tau = M_qq qdd_d + D e_dot + K e + n.
    impedance:
      stiffness: [300, 200, 200, 100, 100, 40, 20, 20, 200, 200, 100, 100, 40, 20, 20]
      damping: [30, 20, 20, 10, 10, 4, 2, 2, 20, 20, 10, 10, 4, 2, 2]
      external_torque: inertia_shaping
    # The base (x, y, yaw) follows the IK's base reference as a mass-spring-damper.
    admittance:
      inertia: [40, 40, 8]
      damping: [160, 160, 20]
      stiffness: [160, 160, 20]
    observer_gain: 200
    base_external_from_observer: false

  # Targets are [x, y, z, qw, qx, qy, qz] of the contact frames (world); the start poses are
  # right (0.4965, -0.2856, 0.9523), left (0.4974, 0.2146, 0.9557).
  sequence:
    - name: settle
      until: {elapsed_s: 1.0}
    - name: reach_right
      tasks:
        right_hand: {target: [0.4965, -1.7856, 0.9523, 0.6754, -0.2551, 0.6621, -0.2008]}
        left_hand: {target: [0.4974, -1.2854, 0.9557, 0.6122, 0.4194, 0.6236, 0.2459]}
      until: {ee_position_error_below: 0.01, pose_task: right_hand, settle_s: 0.5,
              timeout_s: 12}
    - name: stay
      until: {elapsed_s: 2.0}
