# Hitting a box to a goal (issue 20, seed 000 §6, docs/hitting.md): the torque-controlled Panda
# strikes the free 0.5 kg box of its scene (table mu 0.1) so that it slides to a
# goal. Run in lock-step in one process (MuJoCo and the QP at 1 kHz, no LCM) by the hitting
# experiment: tests/hitting (2 goals per option, CI) and build/bin/jolt-hitting-sweep (the
# 20-goal sweep). The experiment sets the phase weights below per null-space option.
scenario:
  name: hitting
  description: Panda hits a box to 20 goals with the directional-inertia null-space options

robot: panda       # configs/robots/panda.yaml: URDF, limits, capsules, self-collision pairs

# The Panda, a table top (mu 0.1) and the 0.5 kg tagged box (configs/scenes/
# panda_hitting_scene.yaml): the experiment generates the MuJoCo model from it.
scene:
  include: scenes/panda_hitting_scene.yaml
  # The aim and result camera: high to the robot's right, looking over the box's place and the
  # slide area, so the box shows its top and one or two side tags (straight down from cam_top
  # only the top tag is seen and the single-tag pose tilts by up to 15 deg).
  cameras:
    cam_side: {position: [0.9, -1.3, 1.0], look_at: [0.9, 0.0, 0.06], fovy: 60}

sim:
  timestep: 0.001
  # Drive bounds qd_max, tau_max: the robot profile's (configs/robots/panda.yaml).
  tau_rate_max: []   # off (Panda: 1000 Nm/s), as in the impact scenarios: the strike's torque steps
  # cam_side (the `scene:` above): the aim and result images.
  cameras:
    - {name: cam_side, width: 1280, height: 720}

# jolt-vision's pipeline on the cam_top images: the box and its six tags come from the scene
# declaration (scene::taggedObjects); detector and estimator at their defaults (docs/vision.md).
vision:
  cameras: [cam_side]

hitting:
  box_centre: [0.65, 0.0, 0.06]   # initial box pose (yawed to face the hitting direction)
  box_half_size: 0.06             # [m]
  approach_distance: 0.2          # [m] pad start behind the box face, on the line
  lateral_offset: 0.02            # [m] start off the line (the DS pulls it onto the line)
  goal_distances: [0.2, 0.8]      # [m] sweep range from the box centre
  goal_angles_deg: [-30, 30]      # sweep range about the robot's forward (+x) direction
  sweep_distances: 5              # the sweep's grid: 5 distances x 4 angles = 20 goals
  sweep_angles: 4
  settle_speed: 0.002             # [m/s] the box has stopped below this
  max_slide_time: 8.0             # [s] after the impact
  max_approach_time: 3.0          # [s]
  # The posture phase before the approach (docs/hitting.md "Posture phase"): the pad holds its
  # start pose for posture_time [s] while the null-space option shapes the arm's inertia (0:
  # none, the DS starts at once); free_roll frees the pad's roll about h in it and in the
  # approach; null_space_weights: the option's weight (maximise, track, stein) against the
  # DS's 100. Off here: the option's posture costs the CI goals' contact speed (the variant
  # configs/hitting_posture.yaml has it on).
  posture_time: 0.0
  free_roll: false
  null_space_weights: [1, 1, 1]
  # Where the box really stands: box_centre and the goal direction off by up to these (uniform,
  # drawn per goal index from placement_seed; every option meets the same box), which nobody
  # tells the controller. box_pose_source: vision finds it in one cam_side image before the
  # approach (the aim: the hitting line and the impact-aware constraints start from the
  # estimate) and one after the box stopped (the result); when the box is not seen the arm holds
  # and the run says so. truth: SIM_TRUTH's pose every cycle, no image (docs/hitting.md "Vision").
  # The yaw error stays 0 here: the method hits along the line through the centre onto the
  # face normal to it, and a frictionless face sends the box along its own normal, so a box
  # turned by 5 deg leaves 16-21 deg off the line (measured; docs/hitting.md "Vision").
  box_pose_source: vision
  placement_error: [0.02, 0.02]   # [m] x, y
  placement_yaw_error_deg: 0.0
  placement_seed: 1

# What the experiment must show (procs/logtool/include/jolt/logtool/verdicts.h `hitting`,
# `bounds`, `max_fallbacks`): judged by the experiment itself over every option x goal below
# (build/bin/test_hitting_experiment prints each check PASS/FAIL with the measured value; the
# 20-goal sweep is a measurement, not judged). Measured 2026-12 (lock-step, deterministic) over
# the 8 hits: worst goal error 210.2 mm (stein, 0.6 m at 20 deg: the box stops ~0.16 m short,
# 0.14 m beside the line), lowest contact speed 0.761 of the DS speed (stein, same goal),
# worst launch-speed prediction 3.0% (maximise, same goal), no bound flag, no fallback.
# Margins (set at 202.9 mm, 0.780, 4.2% before the table rows of `collision` bounded the pad's
# descent): 10 mm on the error, 0.011 on the speed fraction, 3 points on the prediction: room
# for a harmless change of the QP or the IK start, not for a worse hit (the wrong-box-mass
# variant, tests/hitting/data, FAILs the speed checks).
expect:
  hitting:
    goals: [{distance: 0.4, angle_deg: 0}, {distance: 0.6, angle_deg: 20}]
    max_goal_error: 0.22            # [m] measured 0.210
    min_contact_speed_fraction: 0.75  # measured 0.761
    max_box_speed_error: 0.10       # measured 0.083 (0.030 with the box where the robot is told)
  # The aim and result estimates against SIM_TRUTH (the box at rest in both images): measured
  # worst XX mm / YY deg over the 16 looks.
  vision: {objects: [box], max_position_error: 0.008, max_orientation_error_deg: 2,
           min_estimates: 16}
  bounds: {requested: 0, carried: 0, motion: 0}   # the impact-aware rows keep them
  max_fallbacks: 0

controller:
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2]
  qp:
    period_s: 0.001
    tasks:
      # Seed 000 §6 hitting DS at the pad centre; the prediction values (mass, friction,
      # restitution) are the config's, not the simulator's.
      hit:
        type: hitting_ds
        frame: panda_contact
        object: box
        gain: 2.0
        sigma: 0.1
        constant_speed: true
        damping: 30
        object_mass: 0.5
        friction: 0.1
        restitution: 0.08   # calibrated: box / pad speed 1.003 at lambda_h 6.4 kg (docs/hitting.md)
        max_speed: 1.5
        weight: 0
      # Orientation of the pad (normal along h, pad x down) while hitting; position free.
      orientation:
        type: ee_pose
        frame: panda_contact
        stiffness: [0, 0, 0, 900, 900, 900]
        selection: [0, 0, 0, 1, 1, 1]
        weight: 0
      # The posture phase (hitting.posture_time): the pad holds its start pose (rows in the
      # pad's axes, z = h; the roll row off with hitting.free_roll).
      pad_hold:
        type: ee_pose
        frame: panda_contact
        stiffness: 400
        weight: 0
      # After the hit: brake the pad to rest.
      brake:
        type: ee_velocity
        frame: panda_contact
        damping: 30
        weight: 0
      # The null-space options (one active per run).
      max_inertia:
        type: directional_inertia
        frame: panda_contact
        object: box
        mode: maximise
        beta2: 2.0
        damping: 10
        max_joint_speed: 0.8
        weight: 0
      track_inertia:
        type: directional_inertia
        frame: panda_contact
        object: box
        mode: track
        lambda_star: 2.0
        beta2: 2.0
        damping: 10
        max_joint_speed: 0.8
        weight: 0
      stein:
        type: inertia_stein
        frame: panda_contact
        target: [4.0, 4.0, 4.0]
        k1: 1.0
        k2: 0.5
        damping: 10
        max_joint_speed: 0.8
        weight: 0
      posture:
        type: posture
        stiffness: 10
        weight: 0.01
      regularisation: {type: joint_regularisation, weight: 0.001, damping: 1.0}
    constraints:
      joint_acceleration: {}     # the robot profile's limits (configs/robots/panda.yaml)
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.9}
      torque: {scale: 0.95}
      # Table clearance: the hitting posture carries link7 and the hand 2 cm above the table
      # (flange horizontal at the box centre's 6 cm); the pad sinks ~1 cm during the approach
      # (near the line the DS's pull back onto it, (1 - alpha) A (x - x_v), is weak) and more
      # while braking (the brake damps velocity, holds no height): without these rows link7
      # and the hand hit the table after the strike (95 / 115 Nm on joint 2 against 87: the
      # sweep's former `bounds` FAIL, docs/hitting.md). The influence covers the whole strike (rows on from the
      # start: no step when they switch on); the pad is the impact tool, not a capsule here
      # (the profile's pad capsule over-covers the 8 cm pad and would reach below the table).
      collision:
        influence: 0.05
        safety: 0.005
        gain_distance: 100
        gain_velocity: 20
        capsule_names: [panda_link5, panda_link6, panda_link7, panda_hand]
        obstacles: [{name: table}]
      # Impact-aware constraints on the box face the pad strikes (the box's -x face: the
      # experiment yaws the box to face the hitting direction); the box pose is given each
      # cycle. object_mass: the two-body impact with the free box (a rigid-surface model
      # would cap the pad at ~0.18 m/s: it predicts the Panda stopping against a wall).
      impact:
        # 0.9 of qd_max on joints 1-4, 0.84 on 5-7 (docs/hitting.md "Vision"): with the box
        # 2 cm off its nominal place the fastest goal's hit (0.8 m at -30 deg, 1.14 m/s) took
        # joint 5 from -1.83 to -2.9 rad/s (bound 2.61) where the pad-centre row predicted a
        # jump of -0.02: the pad's edge struck first (pad tilt ~1.6 deg) and spun the wrist.
        # The edge contacts below predict that; 2.35 (0.9) on 5-7 still left 3 of 80 runs
        # flagged, 2.2 none (aimed from vision or from SIM_TRUTH).
        joint_velocity_bounds: [1.96, 1.96, 1.96, 1.96, 2.2, 2.2, 2.2]
        torque_resilience_fraction: 1.0
        contacts:
          - name: box_face
            frame: panda_contact
            object: box
            offset: [0, 0, 0]         # the pad centre
            normal: [-1, 0, 0]
            surface_point: [-0.06, 0, 0]
            restitution: 0.08   # calibrated: box / pad speed 1.003 at lambda_h 6.4 kg (docs/hitting.md)
            impact_duration: 0.007
            zone_distance: 0.05
            max_impulsive_force: 2000
            impulse_model: frictionless
            object_mass: 0.5
          # The pad's two vertical edges (the pad is 8 x 8 cm; y of panda_contact is horizontal
          # in the hitting posture): a pad turned by a degree or two about the vertical strikes
          # with one of them first, and the impulse there turns the wrist (the centre row cannot
          # see that).
          - name: box_face_left
            frame: panda_contact
            object: box
            offset: [0, 0.04, 0]
            normal: [-1, 0, 0]
            surface_point: [-0.06, 0, 0]
            restitution: 0.08
            impact_duration: 0.007
            zone_distance: 0.05
            max_impulsive_force: 2000
            impulse_model: frictionless
            object_mass: 0.5
          - name: box_face_right
            frame: panda_contact
            object: box
            offset: [0, -0.04, 0]
            normal: [-1, 0, 0]
            surface_point: [-0.06, 0, 0]
            restitution: 0.08
            impact_duration: 0.007
            zone_distance: 0.05
            max_impulsive_force: 2000
            impulse_model: frictionless
            object_mass: 0.5
