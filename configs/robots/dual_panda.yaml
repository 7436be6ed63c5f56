# Robot profile: two Pandas facing each other across the table, ONE kinematic tree of 14 joints
# (issue 16; a scenario says `robot: dual_panda`). Composed of configs/robots/panda.yaml
# (jolt/config/robot_composition.h): every name prefixed (left_panda_joint1 .. left_panda_joint7,
# then right_panda_joint1 .. 7: the model's joint order is the parts' order), the per-joint
# limits and home_q concatenated, capsules, self-collision pairs and excluded contacts prefixed.
# The build generates the URDF (a `world` root link, one fixed mount joint per arm) and the MJCF
# from this file (sim/models/CMakeLists.txt).
#
# Placement: the bases 0.95 m apart on the y axis, each arm's x axis (its front) pointing at the
# other: left_ at y = +0.475 turned -90 deg about z, right_ at y = -0.475 turned +90 deg. Seen
# from the table's front (-x, looking along +x) left_ is on the left. A 0.3 m box at the origin
# leaves each pad 0.2-0.3 m in front of its base, inside the Panda's comfortable workspace
# (ready pose: hand 0.31 m in front of the base), for the dual-arm grab (issue 18).
#
# Collision pairs between the arms (cross_collision left at its default): every capsule of one
# arm against every capsule of the other, the two bases' fixed capsules excepted (they never
# move): 120 pairs. At 0.95 m every link of one arm can meet every link of the other in the
# shared workspace (the Panda reaches 0.855 m from its shoulder), so none is left out.
name: dual_panda
urdf: dual_panda.urdf            # generated at build time (jolt_compose_urdf)
mujoco:
  model: dual_panda_robot.xml    # generated from dual_panda.urdf (jolt_urdf_to_mjcf)
compose:
  - profile: panda
    prefix: left_
    group: left_arm
    base: {position: [0, 0.475, 0], orientation: [0.70710678118654757, 0, 0, -0.70710678118654757]}
  - profile: panda
    prefix: right_
    group: right_arm
    base: {position: [0, -0.475, 0], orientation: [0.70710678118654757, 0, 0, 0.70710678118654757]}
