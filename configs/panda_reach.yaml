# Default scenario (tools/demo): the torque-controlled Panda in the MuJoCo scene reaches a
# sequence of end-effector poses with the task-space QP controller (docs/controller.md):
# reach, press towards the obstacle sphere (the collision CBF stops it at the surface), dash to a
# target beyond the joint limits far too fast (the joint position/velocity/acceleration and
# torque constraints clip it), then reach a rotated pose. Real processes over real LCM:
# simulator, controller, logger, started by jolt-procman; the report comes from the LCM log.
#   tools/launch configs/panda_reach.yaml [--lockstep|--realtime] [--duration S] [--headless]
# The controller tests and bench_controller load this file too (they ignore `processes`).
scenario:
  name: panda_reach
  description: Panda task-space QP pose sequence with joint, torque and collision constraints

robot: panda       # configs/robots/panda.yaml: URDF, limits, capsules, self-collision pairs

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
    realtime: {priority: 81, cpus: [1]}   # --realtime runs; above the sim on its CPU
    start_order: 1
    restart: {max: 2, backoff_initial_s: 0.5, backoff_max_s: 2}
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-15}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}   # --realtime runs; the controller's CPU
    start_order: 2
    ends_run: true

# What the run must show (tools/launch prints each check PASS/FAIL with the measured value and
# exits 3 when one fails; the checks: procs/logtool/include/jolt/logtool/verdicts.h, README
# "Read the verdicts").
expect:
  phases: [reach_left, through_obstacle, dash_beyond_limits, reach_rotated]
  max_phase_timeouts: 0
  final_errors:
    - {error: ee_pose.position_m, max: 0.002}
    - {error: ee_pose.orientation_deg, max: 1.0}
  clearance: {min: 0.0}            # the CBF keeps the capsules 20 mm off (collision.safety)
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

logger:
  max_file_mb: 256

lcm:
  url: ""            # empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0

# The Panda on its table (configs/scenes/panda_scene.yaml): jolt-sim generates the MuJoCo model
# from it, the controller avoids the obstacles it names from it.
scene:
  include: scenes/panda_scene.yaml

sim:
  mode: lockstep
  timestep: 0.001
  duration: 0
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  # Drive bounds (qd_max, tau_max, tau_rate_max): the robot profile's (configs/robots/panda.yaml).
  brake_damping: 1000
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000

controller:
  law: qp
  # Damped hold with gravity compensation: the joint_hold law and the QP fallback.
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2]
  stale_state_ms: 20        # real-time: a state older than this (wall clock) is rejected
  cycle_budget_us: 1000     # a cycle over this counts as a deadline miss
  target_timeout_ms: 200    # TASK_TARGETS older than this (state time) stop overriding
  workspace: {min: [-0.9, -0.9, 0.0], max: [0.9, 0.9, 1.2]}  # targets outside are rejected
  qp:
    period_s: 0.001
    tasks:
      ee_pose:
        type: ee_pose
        frame: panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]  # Kp [1/s^2]; damping: 2 sqrt(Kp)
        weight: 1000
      ee_velocity:
        type: ee_velocity
        frame: panda_contact
        damping: 30
        weight: 0             # enabled by the phases that set a contact velocity
      posture:
        type: posture
        stiffness: 10
        weight: 1
        target: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
      regularisation:
        type: joint_regularisation
        weight: 0.001
        damping: 1.0
    constraints:
      joint_acceleration: {}     # the robot profile's limits (configs/robots/panda.yaml)
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.9}
      torque: {scale: 0.95}
      torque_rate: {relaxable: true}  # the robot profile's rate
      collision:
        influence: 0.15
        safety: 0.02
        gain_distance: 100
        gain_velocity: 20
        # The robot profile's capsules.
        # Scene objects (geometry from scene.objects), in this row order.
        obstacles: [{name: obstacle}, {name: wall}, {name: table}]
        # The base link sits on the table.
        ignore: [[panda_link1, table]]
      # Robot capsule pairs (the robot profile's capsules and pairs), same CBF with both capsules
      # moving (docs/controller.md).
      self_collision:
        influence: 0.1
        safety: 0.005
        # Softer than the obstacles': some pairs move apart slowly per radian of the joint that
        # separates them (link1-link3: ~0.03 m/rad of q2, with joint 2 limited to 7.5 rad/s^2);
        # 100/20 asked for more than the acceleration limits in the bench's fast circle (46
        # fallbacks in 20000 cycles), 25/10 for none.
        gain_distance: 25
        gain_velocity: 10

  # The scenario: reach, press through the obstacle sphere (the CBF stops the arm at its
  # surface), dash to a target beyond the joint limits and far too fast (the limits clip it),
  # then reach a rotated pose. Targets are [x, y, z, qw, qx, qy, qz] of panda_contact (world).
  sequence:
    - name: reach_left
      tasks:
        ee_pose: {target: [0.40, 0.30, 0.35, 0, 1, 0, 0]}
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
