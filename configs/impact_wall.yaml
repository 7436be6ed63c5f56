# Impact experiment (design "Headline experiments" 1, docs/impact.md): the torque-controlled
# Panda hits the static wall of panda_scene.xml (face at x = 0.73) with its impact pad at a
# reference contact velocity, detects the impact from measured signals (momentum observer),
# and retreats. The impact-aware QP (seed 000 §2, seed 004) constrains the post-impact joint
# velocity, torque + torque jump and impulsive force of the one-step-ahead predicted impact.
#   tools/launch configs/impact_wall.yaml [--lockstep|--realtime] [--duration S] [--headless]
# tests/scenario_impact loads this file and varies the reference velocity and the constraints.
scenario:
  name: impact_wall
  description: Panda hits the wall at 0.8 m/s reference with the impact-aware QP, then retreats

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
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-6}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}   # --realtime runs; the controller's CPU
    start_order: 2
    ends_run: true

# What the run must show (tools/launch prints each check PASS/FAIL with the measured value and
# exits 3 when one fails; the checks: procs/logtool/include/jolt/logtool/verdicts.h, README
# "Read the verdicts").
expect:
  phases: [pre_position, approach, retreat]   # approach ends on the detected impact
  max_phase_timeouts: 0
  final_errors:
    - {error: ee_pose.position_m, max: 0.005}  # retreat's criterion
  clearance: {min: 0.0}                        # sphere and table (the wall is the target)
  bounds: {requested: 0, carried: 0, motion: 0}  # the impact-aware QP keeps them through the hit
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
  initial_q: [-0.5627, -1.1486, 1.4909, -2.6080, 1.2976, 3.2010, 1.5544]
  # Drive bounds qd_max, tau_max: the robot profile's (configs/robots/panda.yaml).
  tau_rate_max: []   # off (Panda: 1000 Nm/s): the impact-aware QP relaxes its torque-rate rows at
  # the impact (up to 17 Nm in one 1 ms step here), which a Panda's drives would not follow.
  brake_damping: 1000
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000
  impact: {min_normal_velocity: 0.01, velocity_tolerance: 0.001, max_duration: 0.1}

controller:
  law: qp
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2]
  stale_state_ms: 20
  cycle_budget_us: 1000
  target_timeout_ms: 200
  workspace: {min: [-0.9, -0.9, 0.0], max: [0.9, 0.9, 1.2]}
  # Generalized momentum observer on q, qd, tau_measured (docs/impact.md: free-motion residual
  # <= 0.11 Nm in these runs, a 0.3 m/s pad hit peaks at ~140 Nm; 2 Nm also catches the 0.05 m/s
  # creep of the conservative approach).
  impact_detection: {gain: 200, threshold: 2, rearm_fraction: 0.5}
  qp:
    period_s: 0.001
    sequencer_limits: {max_linear_speed: 1.0, max_angular_speed: 2.0, min_duration: 0.3}
    tasks:
      ee_pose:
        type: ee_pose
        frame: panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]
        weight: 1000
      # Holds y, z and the orientation while the velocity task drives x (approach phases).
      ee_hold:
        type: ee_pose
        frame: panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]
        selection: [0, 1, 1, 1, 1, 1]
        weight: 0
      ee_velocity:
        type: ee_velocity
        frame: panda_contact
        damping: 30
        weight: 0
      posture:
        type: posture
        stiffness: 10
        weight: 1
        target: [-0.5627, -1.1486, 1.4909, -2.6080, 1.2976, 3.2010, 1.5544]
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
        # The links that keep off the obstacles (of the robot profile's capsules; the pad is the
        # impact tool).
        capsule_names: [panda_link5, panda_link6, panda_link7, panda_hand]
        # Scene objects (geometry from scene.objects), in this row order. The wall is the
        # impact target: not an obstacle.
        obstacles: [{name: obstacle}, {name: table}]
      # Impact-aware constraints (docs/impact.md), one-step-ahead prediction inside the zone.
      impact:
        # 0.9 x the datasheet velocity limits (the SIM_TRUTH bounds): margin for the one-step lag.
        joint_velocity_bounds: [1.96, 1.96, 1.96, 1.96, 2.35, 2.35, 2.35]
        torque_resilience_fraction: 1.0   # x effort limits [87 x 4, 12 x 3] Nm
        contacts:
          - name: wall
            frame: panda_contact
            normal: [-1, 0, 0]              # wall face towards the robot
            surface_point: [0.73, 0.35, 0.25]
            # The pad points 15 deg down and is rolled 45 deg: its corner (+4, -4) cm (pad frame)
            # leads by 1.5 cm and touches first, a point contact (face-on, the hit also stops
            # the hand's rotation, which the point model misses: docs/impact.md).
            offset: [0.04, -0.04, 0.0]
            restitution: 0.2                # drop test / pad hits (docs/impact.md)
            impact_duration: 0.007          # [s] impulsive phase measured in MuJoCo
            zone_distance: 0.05
            # Outside the zone: brake at 5 m/s^2 at most so as to enter it at the affordable
            # contact speed (docs/impact.md "Braking envelope").
            approach_deceleration: 5.0
            max_impulsive_force: 2000       # [N]
            impulse_model: sticking
            # Prediction horizon 2 delta_t (docs/impact.md): braking lowers the torque rows.
            prediction_horizon: 0.014

  # Approach - contact - retreat. Pad pose targets [x, y, z, qw, qx, qy, qz] of panda_contact
  # (pad facing +x, pitched 15 deg down, rolled 45 deg so that one corner leads). The arm starts
  # at that pose (sim.initial_q, the posture target: an IK solution 0.46 rad inside every joint
  # limit; joint 6 is near its upper limit for a horizontal hand).
  sequence:
    - name: pre_position
      tasks:
        ee_pose: {target: [0.40, 0.30, 0.40, -0.2329629, 0.7329629, -0.3036032, 0.5624222],
                  duration_s: 0.3}
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1, settle_s: 0.2,
              timeout_s: 5}
    - name: approach
      tasks:
        ee_pose: {weight: 0}
        ee_hold: {target: [0.40, 0.30, 0.40, -0.2329629, 0.7329629, -0.3036032, 0.5624222], weight: 1000}
        ee_velocity: {target: [0.8, 0, 0], weight: 100}
        posture: {weight: 0.01}   # the ready posture must not hold the arm back
      until: {impact_detected: true, timeout_s: 3}
      on_timeout: fail
    - name: retreat
      tasks:
        ee_pose: {target: [0.40, 0.30, 0.40, -0.2329629, 0.7329629, -0.3036032, 0.5624222], weight: 1000}
        ee_hold: {weight: 0}
        ee_velocity: {target: [0, 0, 0], weight: 0}
        posture: {weight: 1}
      until: {ee_position_error_below: 0.005, settle_s: 0.1, timeout_s: 5}
