# Vision-guided strike (design "Headline experiments" 3, docs/vision.md "Closed loop"): the box
# stands at a random pose on the table that no process is told; jolt-vision finds it in the
# rendered cam_front images (AprilTags, OBJECT_POSE); the controller aims its impact pad at the
# centre of the box face turned towards the robot (-x of the box frame), strikes along the face
# normal with the impact-aware QP (the expected-contact surface follows OBJECT_POSE), detects
# the impact from measured signals, pushes the box on along the table and retreats.
#   tools/launch configs/vision_strike.yaml [--lockstep|--realtime] [--headless]
# tests/scenario_vision runs it in-process for several seeds and judges it against SIM_TRUTH.
scenario:
  name: vision_strike
  description: Panda strikes and pushes a box at a random pose found by AprilTag vision

robot: panda       # configs/robots/panda.yaml: URDF, limits, capsules, self-collision pairs

processes:
  - name: logger
    command: ${JOLT_BUILD_DIR}/bin/jolt-logger
    args: [--config, '${CONFIG}', --output, '${RUN_DIR}/lcmlog']
    ready: {heartbeat: logger}
    start_order: 0
    stop_timeout_s: 3
  - name: vision
    command: ${JOLT_BUILD_DIR}/bin/jolt-vision
    args: [--config, '${CONFIG}']
    ready: {heartbeat: vision}
    start_order: 1
    restart: {max: 2, backoff_initial_s: 0.5, backoff_max_s: 2}
  - name: controller
    command: ${JOLT_BUILD_DIR}/bin/jolt-controller
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}']
    ready: {heartbeat: controller}
    realtime: {priority: 81, cpus: [1]}   # --realtime runs; above the sim on its CPU
    start_order: 1
    restart: {max: 2, backoff_initial_s: 0.5, backoff_max_s: 2}
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-10}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}   # its camera renderer drops to SCHED_OTHER, any CPU
    start_order: 2
    ends_run: true

# What the run must show (tools/launch prints each check PASS/FAIL with the measured value and
# exits 3 when one fails; the checks: procs/logtool/include/jolt/logtool/verdicts.h, README
# "Read the verdicts").
expect:
  phases: [look, get_ready, aim, strike, push, retreat]
  max_phase_timeouts: 0
  # OBJECT_POSE against the box's SIM_TRUTH pose at the image time, static and while pushed
  # (docs/vision.md "Closed loop").
  vision: {objects: [box], max_position_error: 0.005, max_orientation_error_deg: 2,
           min_estimates: 20}
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

logger:
  max_file_mb: 256

lcm:
  url: ""            # empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0

# The Panda on its table (configs/scenes/panda_scene.yaml), the tagged box at its nominal pose
# (sim.object_poses draws the real one around it): jolt-sim generates the MuJoCo model from
# it, the controller avoids the obstacles it names from it, jolt-vision takes the box's tags
# (family, size, layout) from it.
scene:
  include: scenes/panda_scene.yaml
  objects:
    box: {position: [0.69, -0.10, 0.06]}

sim:
  mode: lockstep
  timestep: 0.001
  duration: 0
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  # Drive bounds qd_max, tau_max: the robot profile's (configs/robots/panda.yaml).
  tau_rate_max: []   # off (Panda: 1000 Nm/s): the impact-aware QP relaxes its torque-rate rows at
  # the impact (17 Nm in one 1 ms step in impact_wall), which a Panda's drives would not follow.
  brake_damping: 1000
  command_timeout_ms: 5
  lockstep_timeout_ms: 1000
  lockstep_republish_ms: 100
  publish_truth: true
  heartbeat_period_ms: 1000
  impact: {min_normal_velocity: 0.01, velocity_tolerance: 0.001, max_duration: 0.1}
  cameras:
    - {name: cam_front, width: 640, height: 480, rate_hz: 10}
  # The box: 14 cm further out than in the scene (the wrist needs room behind the pad), shifted
  # by up to +-3 cm / +-6 cm and turned by up to +-15 deg: the envelope the get_ready posture
  # below reaches (docs/vision.md). seed: an integer (reproducible) or "random" (jolt-sim prints
  # the pose it drew).
  object_poses:
    - object: box
      position: [0.69, -0.10, 0.06]
      yaw_deg: 0
      random: {seed: random, position_range: [0.03, 0.06, 0.0], yaw_range_deg: 15}

controller:
  law: qp
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2]
  stale_state_ms: 20
  cycle_budget_us: 1000
  target_timeout_ms: 200
  workspace: {min: [-0.9, -0.9, 0.0], max: [0.9, 0.9, 1.2]}
  # Generalized momentum observer on q, qd, tau_measured (docs/impact.md).
  impact_detection: {gain: 200, threshold: 2, rearm_fraction: 0.5}
  qp:
    period_s: 0.001
    sequencer_limits: {max_linear_speed: 1.0, max_angular_speed: 2.0, min_duration: 0.3}
    # The joints' friction as identified on the simulated arm (sim/models: damping 0.2 Nm s/rad,
    # frictionloss 0.1 Nm), compensated feed-forward: without it the wrist lags the joint-space
    # move (joint 7's acceleration limit is only ~0.16 Nm on the hand's inertia).
    joint_friction: {viscous: 0.2, coulomb: 0.1, coulomb_velocity: 0.01}
    tasks:
      ee_pose:
        type: ee_pose
        frame: panda_contact
        stiffness: [900, 900, 900, 2500, 2500, 2500]
        weight: 1000
      # Holds y, z and the orientation (box axes in the strike) while the velocity task drives x.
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
      # Stiff enough to track get_ready's joint-space move: at k = 10 (and without joint_friction)
      # the wrist's PD torque stayed below its 0.1 Nm dry friction and lagged by 1 rad.
      posture:
        type: posture
        stiffness: 100
        weight: 1
        target: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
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
        safety: 0.01            # the hand flies low over the table
        gain_distance: 100
        gain_velocity: 20
        # The links that keep off the obstacles (of the robot profile's capsules; the pad is the
        # impact tool).
        capsule_names: [panda_link5, panda_link6, panda_link7, panda_hand]
        # The box is an obstacle for the arm links (its pose follows OBJECT_POSE; the nominal
        # pose until vision sees it) but not for the hand, which carries the pad: the impact
        # target.
        obstacles: [{name: table}, {name: box}]
        ignore: [[panda_hand, box]]
      # Impact-aware constraints (docs/impact.md), one-step-ahead prediction inside the zone.
      impact:
        # 0.9 x the datasheet velocity limits (the SIM_TRUTH bounds): margin for the one-step lag.
        joint_velocity_bounds: [1.96, 1.96, 1.96, 1.96, 2.35, 2.35, 2.35]
        torque_resilience_fraction: 1.0   # x effort limits [87 x 4, 12 x 3] Nm
        contacts:
          - name: box_face
            frame: panda_contact
            # The -x face of the box, in the box frame: the surface follows OBJECT_POSE (vision)
            # and no row is active before the box has been seen.
            object: box
            normal: [-1, 0, 0]
            surface_point: [-0.06, 0, 0]
            # The leading lower pad corner (see the sequence): a point contact.
            offset: [0.04, -0.04, 0.0]
            # Drop test / pad hits on the wall (docs/impact.md). The box is free (1 kg): the
            # wall model over-predicts its impulse, which keeps the rows conservative.
            restitution: 0.2
            impact_duration: 0.007          # [s] impulsive phase measured in MuJoCo
            zone_distance: 0.05
            # Outside the zone: brake at 5 m/s^2 at most so as to enter it at the affordable
            # contact speed (docs/impact.md "Braking envelope").
            approach_deceleration: 5.0
            max_impulsive_force: 2000       # [N] (not binding here: the rows predict <= 360 N)
            impulse_model: sticking
            # Prediction horizon 2 delta_t (docs/impact.md): braking lowers the torque rows.
            prediction_horizon: 0.014

  # Look - get ready - aim - strike - push - retreat. Targets relative_to the box are in the box
  # frame (as vision last saw it when the phase began); the rows of those tasks are in the box
  # axes, so ee_hold's selection frees the motion along the box x axis (the strike direction).
  # Pad orientation in the box frame: pad normal along +x pitched 15 deg up, rolled 45 deg so
  # that its lower corner (+4, -4) cm (pad frame) leads by 1.5 cm and hits first; the corner
  # sits 5.5 cm below the pad centre. Aim: that corner on the -x face, 3 cm above the face
  # centre (high enough for the wrist to clear the table; pushed below 0.12 m the box slides
  # instead of tipping: box-table friction 0.5).
  # get_ready moves in joint space to an IK solution of the aim pose (the nominal box's is 0.46
  # rad inside every joint limit); from the ready posture a Cartesian move would run the wrist
  # into its limits, and from the nominal solution one to a box turned by +15 deg ends on the
  # joint-2 limit.
  sequence:
    - name: look
      until: {object_seen: box, settle_s: 0.3, timeout_s: 5}
      on_timeout: fail
    - name: get_ready
      tasks:
        ee_pose: {weight: 0}
        # Joint-space move to the inverse kinematics of the aim pose for the box as seen now,
        # seeded with (and preferring) the solution for the nominal box.
        posture: {ik: {task: ee_pose, relative_to: box,
                       target: [-0.1746, 0.0, 0.0846, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                       seed: [-1.1693, 0.7149, 0.6355, -2.6066, 2.4361, 1.5061, 1.2101]},
                  duration_s: 2.5, weight: 1}
      until: {elapsed_s: 2.7}
    - name: aim
      tasks:
        ee_pose: {target: [-0.1746, 0.0, 0.0846, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                  relative_to: box, weight: 1000, duration_s: 1.0}
        posture: {weight: 10}   # stay on the IK branch of get_ready
      # 1.2 s (the 1 s trajectory + settle) in every tested placement with joint_friction; up to
      # 3.7 s without it, for a box turned +15 deg (the wrist lagged get_ready).
      until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1, settle_s: 0.2,
              timeout_s: 4}
      on_timeout: fail
    - name: strike
      tasks:
        ee_pose: {weight: 0}
        ee_hold: {target: [-0.1746, 0.0, 0.0846, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                  relative_to: box, weight: 1000}
        ee_velocity: {target: [0.5, 0, 0], relative_to: box, weight: 100}
        posture: {weight: 0.01}
      until: {impact_detected: true, timeout_s: 2}
      on_timeout: fail
    - name: push
      tasks:
        # Both re-latched to the box as vision sees it after the hit (it may have turned).
        ee_hold: {target: [-0.1746, 0.0, 0.0846, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                  relative_to: box}
        ee_velocity: {target: [0.15, 0, 0], relative_to: box, weight: 100}
      until: {elapsed_s: 0.6}
    - name: retreat
      tasks:
        ee_pose: {target: [-0.30, 0.0, 0.13, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                  relative_to: box, weight: 1000, duration_s: 1.0}
        ee_hold: {weight: 0}
        ee_velocity: {target: [0, 0, 0], weight: 0}
        posture: {weight: 1}
      # Clear of the box is enough: near the pushed box the arm can end up on a joint limit
      # ~2 cm short of this pose.
      until: {ee_position_error_below: 0.02, settle_s: 0.1, timeout_s: 3}

vision:
  cameras: [cam_front]            # subscribes CAMERA_cam_front
  heartbeat_period_ms: 1000
  detector:
    families: [tag36h11]
    decimate: 1.0                 # quad_decimate (2.0: ~2x faster, coarser corners)
    threads: 1
    sharpening: 0.25              # decode_sharpening
    blur: 0.0                     # quad_sigma [px]
    refine_edges: true
    max_hamming: 1
    min_decision_margin: 20
    corner_subpix_window: 0       # OpenCV cornerSubPix half window [px], 0: off
    edge_offset_px: 0.0           # move tag edges outward [px] (detector bias compensation), 0: off
    edge_refinement: true         # re-fit border lines through mid-intensity crossings
  estimator:
    refine: true                  # solvePnP over all corners of all visible tags
    max_reprojection_error_px: 2.0
    ambiguity_factor: 1.5         # ties: rms <= factor * best + margin
    ambiguity_margin_px: 0.5
    consistency_window_s: 1.0
    max_view_angle_deg: 60        # more oblique tags are left out when others are seen
  # objects: the tagged box of the scene declaration (tag36h11 ids 0..5, 0.78125 x its edge
  # between the outer border corners, the cube texture's layout: jolt/scene/scene.h).
