# The dual-arm swift grab of seed 000 section 5.2 (issue 18): the two Pandas of
# configs/robots/dual_panda.yaml close their pads on the 0.3 m, 2 kg box from both sides at speed
# (nominally simultaneous impacts), squeeze it, lift it 10 cm and hold it 2 s. Four controllers
# on identical conditions (seed 000 Fig. 8; jolt/control/reference_spreading.h): no reference
# spreading, spreading without the interim mode, velocity feedback off around the nominal
# impact time, spreading with the interim mode; contact speeds 0.2-0.6 m/s, the right arm 0, 10
# and 30 ms late. Run in lock-step in one process (MuJoCo + the QP controller, no LCM) by
# tests/grab (docs/grab.md):
#   tools/experiment grab            (every speed and lateness; the Fig. 8 report)
#   build/bin/test_grab_experiment   (the CI grid: 0.4 m/s, 0/10/30 ms late)

scenario:
  name: grab
  description: Dual-arm swift grab of a 2 kg box, four reference spreading controllers

robot: dual_panda   # configs/robots/dual_panda.yaml: two Pandas, one tree of 14 joints

scene:
  include: scenes/dual_panda_scene.yaml

sim:
  timestep: 0.001
  # Drive bounds qd_max, tau_max: the robot profile's. No torque-rate limit in the simulator
  # (as configs/hitting.yaml): the input peaks the controllers command are what is compared.
  tau_rate_max: []

# The task-space QP of configs/dual_panda_reach.yaml without its torque-rate row (it would cap
# the very input peaks the four controllers are compared on) and with the box no obstacle (the
# pads must reach it).
controller:
  joint_hold:
    stiffness: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    damping: [20, 20, 20, 20, 5, 5, 2, 20, 20, 20, 20, 5, 5, 2]
  qp:
    period_s: 0.001
    tasks:
      # Each pad's contact frame (the pad centre; z the pad normal), world-aligned rows:
      # desired = a* + Kd (v* - v) + Kp (p* - p), Kd = 2 sqrt(Kp) = 60 /s on the position rows.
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
      # No joint_acceleration rows: squeezing the box, the free-arm qdd the QP computes is not
      # the realised one (the box stops the pads), and the rows cap the squeeze unevenly (with
      # them the right arm gave way 13 cm and the box slid; docs/grab.md).
      joint_position: {margin: 0.05, gain: 3}
      joint_velocity: {scale: 0.9}
      torque: {scale: 0.95}
      collision:
        influence: 0.15
        safety: 0.02
        gain_distance: 100
        gain_velocity: 20
        obstacles: [{name: table}]
        ignore: [[left_panda_link1, table], [right_panda_link1, table]]
      self_collision:
        influence: 0.15
        safety: 0.03
        gain_distance: 100
        gain_velocity: 20

grab:
  box_position: [0.35, 0, 0.15]   # centre on the table top [m] (SIM_TRUTH placement)
  box_half_width: 0.15            # [m] along y: the faces the pads meet
  contact_height: 0.22            # [m] pad centre height on the faces (box top at 0.3)
  approach_gap: 0.08              # [m] pad face to box face at the start
  hold_s: 0.3                     # [s] at rest before the approach
  squeeze_depth: 0.0              # [m] the post reference ends this far inside each face
  squeeze_force: 40               # [N] per pad: 2 x the 2 kg box's weight over friction 0.5
  squeeze_s: 0.4                  # [s] post reference: impact -> squeeze depth
  settle_s: 0.3                   # [s] squeezed before the lift
  lift_height: 0.10               # [m]
  lift_s: 1.0                     # [s]
  hold_lifted_s: 2.0              # [s]
  report_window_s: 0.2            # [s] after the last impact: tracking RMS (vibration)
  observer_gain: 200              # [1/s] momentum observer K
  detection_threshold: 3.0        # [Nm] on ||r_arm|| (GroupImpactDetector)
  ik_seed: [0.4, -0.6, 1.0, -2.8, -1.4, 1.8, 0.0, -0.4, -0.6, -1.0, -2.8, 1.4, 1.8, 1.5]
  speeds: [0.2, 0.4, 0.6]         # [m/s] normal contact speeds (the report's grid)
  lateness_ms: [0, 10, 30]        # the right arm this much behind the left
  # The box this far off its nominal place along y, unknown to the controller [m] (+: nearer
  # the left pad: left early, right late by shift / v); tools/experiment grab runs them all.
  box_shifts: [0, -0.01, 0.01]
  spreading:                      # ReferenceSpreadingConfig; the policy is set per run
    nominal_impact_time_s: 0.0    # set per run: hold_s + the approach duration
    extension_s: 0.1
    interim_settle_s: 0.01         # >= the pads' impulsive phase (7-8 ms on SIM_TRUTH); docs/grab.md: 0 / 5 / 20 ms are worse
    interim_max_s: 0.1
    feedback_window_s: 0.04
    num_contacts: 2
