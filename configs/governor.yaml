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
    start_order: 1
  - name: planner
    command: ${JOLT_BUILD_DIR}/bin/jolt-planner
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}']
    ready: {heartbeat: planner}
    start_order: 1
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-6}']
    ready: {heartbeat: sim}
    start_order: 2
    ends_run: true

logger:
  max_file_mb: 256

lcm:
  url: ""

sim:
  scene: panda_scene.xml
  mode: lockstep
  timestep: 0.001
  duration: 0
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  qd_max: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
  tau_max: [87, 87, 87, 87, 12, 12, 12]
  tau_rate_max: [1000, 1000, 1000, 1000, 1000, 1000, 1000]   # [Nm/s] Panda datasheet
  brake_damping: 1000
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000

controller:
  robot_urdf: panda.urdf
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
      joint_acceleration: {limits: [15, 7.5, 10, 12.5, 15, 20, 20]}
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.9}
      torque: {scale: 0.95}
      torque_rate: {rate: 1000, relaxable: true}
      collision:
        influence: 0.15
        safety: 0.02
        gain_distance: 100
        gain_velocity: 20
        # franka_description capsules (panda.urdf collision geometry), frame coordinates.
        capsules:
          - {name: panda_link1, frame: panda_link1, a: [0, 0, -0.333], b: [0, 0, -0.05], radius: 0.06}
          - {name: panda_link2, frame: panda_link2, a: [0, -0.06, 0], b: [0, 0.06, 0], radius: 0.06}
          - {name: panda_link3, frame: panda_link3, a: [0, 0, -0.22], b: [0, 0, -0.07], radius: 0.06}
          - {name: panda_link4, frame: panda_link4, a: [0, -0.06, 0], b: [0, 0.06, 0], radius: 0.06}
          - {name: panda_link5, frame: panda_link5, a: [0, 0, -0.31], b: [0, 0, -0.21], radius: 0.06}
          - {name: panda_link5_1, frame: panda_link5, a: [0, 0.08, -0.2], b: [0, 0.08, -0.06], radius: 0.025}
          - {name: panda_link6, frame: panda_link6, a: [0, 0, -0.07], b: [0, 0, 0.01], radius: 0.05}
          - {name: panda_link7, frame: panda_link7, a: [0, 0, -0.06], b: [0, 0, 0.08], radius: 0.04}
          - {name: panda_hand, frame: panda_hand, a: [0, -0.05, 0.04], b: [0, 0.05, 0.04], radius: 0.04}
          # The 8 x 8 x 2 cm impact pad box, covered by a capsule.
          - {name: panda_pad, frame: panda_hand, a: [-0.03, 0, 0.0934], b: [0.03, 0, 0.0934], radius: 0.045}
        # The scene (sim/models/scene/panda_scene.xml).
        obstacles:
          - {name: obstacle, type: sphere, center: [0.45, -0.1, 0.45], radius: 0.08}
          - {name: table, type: half_space, normal: [0, 0, 1], offset: 0.0}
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
  joints: {acceleration_limits: [15, 7.5, 10, 12.5, 15, 20, 20], acceleration_scale: 0.9,
           velocity_scale: 0.8, torque_scale: 0.9, position_margin: 0.05, position_gain: 5}
  distance: {gain: 5, safety: 0.02, influence: 0.35, obstacles: [obstacle]}
  com: {normal: [1, 0, 0], offset: 0.22, safety: 0.001, gain: 5}
