# configs/hitting.yaml with the posture phase (issue 20, seed 000 §6 figure 9; docs/hitting.md
# "Posture phase"): before the approach the pad holds its start pose for 1 s while the
# null-space option has the arm's spare DoF to itself (the roll about h free: 2 DoF), then the
# DS strikes with the option still acting. Measured with the 20-goal sweep:
#   build/bin/jolt-hitting-sweep --config configs/hitting_posture.yaml
#   tools/experiment hitting-posture
# Not the CI config: the inertia-shaped postures strike slower at the 0.6 m, 20 deg goal
# (contact speed down to 0.5 of the DS speed against the `expect:` 0.75), see the doc.
include: hitting.yaml

hitting:
  posture_time: 1.0          # [s]
  free_roll: true
  # track at 30: holds lambda* through the approach (the approach alone raises lambda_h by
  # ~1 kg; at 1 only 12 of 20 runs end within 10%, at 10 18 of 20).
  null_space_weights: [1, 30, 1]

controller:
  qp:
    tasks:
      # The gains that reach the optimum within the 1 s phase (at beta2 2, 0.8 rad/s maximise
      # climbs ~0.3 kg/s).
      max_inertia: {beta2: 10.0, max_joint_speed: 2.0}
      # lambda* 6.5 kg: reachable from every start posture of the grid (the baseline's 5.0-5.4
      # kg at the start, 5.5-6.3 kg at impact; maximise reaches 6.4-9.0 kg).
      track_inertia: {lambda_star: 6.5, beta2: 10.0, max_joint_speed: 2.0}
      # grad g is ~0.004 per rad at the start postures: k1 50 for a reference of ~0.2 rad/s.
      stein: {k1: 50.0}
