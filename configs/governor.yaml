# Governor scenario (seed 000 section 3, Fig. 3; docs/mpc.md): the Panda end-effector goes to a
# Cartesian target behind the obstacle sphere while its centre of mass stays behind a vertical
# plane. The same task-space QP controller (obstacle CBF and CoM half-plane rows inserted only
# inside their margins: the reactive scheme) runs twice in tests/scenario_governor:
#   planner.mode: passthrough  -> the goal goes straight to the QP tasks (reactive baseline)
#   planner.mode: governor     -> the MPC reference governor sends constraint-compatible targets
#   tools/launch configs/governor.yaml [--lockstep|--realtime] [--duration S]
# Lock-step: the planner ticks on state seq multiples (every 50 states from 0.2 s) and paces the
# simulator over SIM_CONTROL, so the targets computed from state k apply from state k + 1
# (deterministic; docs/mpc.md, "Lock-step protocol").
scenario:
  name: governor
  description: MPC reference governor vs reactive QP, target behind a sphere, CoM behind a plane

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
  - name: planner
    command: ${JOLT_BUILD_DIR}/bin/jolt-planner
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}']
    ready: {heartbeat: planner}
    realtime: {priority: 70}   # below the 1 kHz loop; ~1 ms MPC ticks (docs/procman.md)
    start_order: 1
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-6}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}   # --realtime runs; the controller's CPU
    start_order: 2
    ends_run: true

# What the run must show (tools/launch prints each check PASS/FAIL with the measured value and
# exits 3 when one fails; the checks: procs/logtool/include/jolt/logtool/verdicts.h, README
# "Read the verdicts").
expect:
  final_positions:                             # the goal behind the sphere (planner.goal), reached
    - {frame: panda_contact, target: [0.62, -0.10, 0.40], max: 0.01}
  final_errors:
    - {error: ee_pose.position_m, max: 0.01}   # the QP tracks the governor's last reference
  clearance: {min: 0.0}                        # capsules to the sphere and the table
  com: {min_margin: 0.0}                       # the controller's com_half_plane (x_com <= 0.22)
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

logger:
  max_file_mb: 256

lcm:
  url: ""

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
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2]
  stale_state_ms: 20
  cycle_budget_us: 1000
  target_timeout_ms: 200
  workspace: {min: [-0.9, -0.9, 0.0], max: [0.9, 0.9, 1.2]}
  qp:
    period_s: 0.001
    tasks:
      ee_pose:
        type: ee_pose
        frame: panda_contact
        stiffness: [100, 100, 100, 400, 400, 400]   # P_p [1/s^2]; damping 2 sqrt(P_p)
        weight: 1000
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
        obstacles: [{name: obstacle}, {name: table}]
        # The base link sits on the table.
        ignore: [[panda_link1, table]]
      # CoM half-plane of seed 000 Fig. 3 (x_com <= offset), inserted within `margin`.
      com_half_plane: {normal: [1, 0, 0], offset: 0.22, safety: 0.0, margin: 0.03,
                       gain_distance: 100, gain_velocity: 20}

planner:
  mode: governor            # governor | passthrough (the goal straight to the QP: reactive)
  rate_hz: 20               # ticks on ROBOT_STATE time; dt = 1 / rate_hz unless given
  lockstep_start_s: 0.2     # --lockstep: first tick; before it the QP holds the start pose
  lockstep_pace_sim: true   # --lockstep: pace the simulator (SIM_CONTROL pause / step)
  horizon: 10               # N
  pose_task: ee_pose        # controller tasks the prediction models (gains read from above)
  posture_task: posture
  regularisation_task: regularisation
  goal:                     # panda_contact behind the sphere; orientation held
    position: [0.62, -0.10, 0.40]
    orientation: [0, 1, 0, 0]
    posture: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  weights: {target_position: 2000, target_posture: 200, state_position: 500, state_posture: 0,
            velocity_jump: 30, terminal_position: 200, terminal_velocity: 20,
            slack_quadratic: 2.0e7, slack_linear: 1.0e5}
  # Acceleration limits: the robot profile's.
  joints: {acceleration_scale: 0.9, velocity_scale: 0.8, torque_scale: 0.9, position_margin: 0.05,
           position_gain: 5}
  distance: {gain: 5, safety: 0.02, influence: 0.35, obstacles: [obstacle]}
  com: {normal: [1, 0, 0], offset: 0.22, safety: 0.001, gain: 5}
