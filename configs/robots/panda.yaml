# Robot profile: the Franka Emika Panda with the scene's impact pad on its hand (a scenario says
# `robot: panda`; jolt/model/robot_profile.h). What the URDF (sim/models/urdf/panda.urdf) does
# not hold, written once: datasheet limits, collision capsules, self-collision pairs.
name: panda
urdf: panda.urdf
# The simulated robot, read by every scene the scenario declares (jolt/scene/scene.h Robot):
# the MJCF sim/models generates from the URDF at build time, and the body pairs whose contacts
# MuJoCo ignores.
mujoco:
  model: panda_robot.xml
  exclude_contacts:
    # The link1 capsule reaches below the mounting plane; the base is bolted to the table.
    - [world, panda_link1]
    # MuJoCo's parent-child filter skips pairs whose parent is welded to the world.
    - [panda_link0, panda_link1]
    # The link1 and link3 capsules (franka_description) intersect for |q2| > 1.287 rad and are
    # 16 mm apart at the ready pose; the real links cannot touch (link2 sits between them; the
    # Panda SRDF disables the pair as "Never"). self_collision_pairs leaves it out too.
    - [panda_link1, panda_link3]
# Datasheet (Franka Control Interface limits; the URDF holds position, velocity and effort).
acceleration_limits: [15, 7.5, 10, 12.5, 15, 20, 20]       # [rad/s^2]
torque_rate_limits: [1000, 1000, 1000, 1000, 1000, 1000, 1000]  # [Nm/s]
velocity_limits: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]  # [rad/s] the drives' bounds
effort_limits: [87, 87, 87, 87, 12, 12, 12]                  # [Nm]
home_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]              # the "ready" posture [rad]
# franka_description capsules (panda.urdf collision geometry), frame coordinates [m].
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
# The base sits on the table and never moves: self collision only.
fixed_capsules:
  - {name: panda_link0, frame: panda_link0, a: [-0.09, 0, 0.06], b: [-0.06, 0, 0.06], radius: 0.06}
# Capsule pairs for self collision (the capsules above plus the fixed ones): every non-adjacent
# pair whose capsules come closer than the safety distance somewhere in the joint range (2e6
# uniform samples); adjacent links always overlap at their joint and are not listed.
# Not listed: panda_link1-panda_link3. Their capsules intersect for |q2| > 1.287 rad (16 mm apart
# at the ready pose) but the real links cannot touch (link2 sits between them; MoveIt's Panda
# SRDF marks the pair "Never"); the scene excludes the pair too. Listing it would cost a third of
# joint 2's range.
self_collision_pairs:
  - [panda_link0, panda_link5]
  - [panda_link0, panda_link5_1]
  - [panda_link0, panda_link6]
  - [panda_link0, panda_link7]
  - [panda_link0, panda_hand]
  - [panda_link0, panda_pad]
  - [panda_link1, panda_link5]
  - [panda_link1, panda_link5_1]
  - [panda_link1, panda_link6]
  - [panda_link1, panda_link7]
  - [panda_link1, panda_hand]
  - [panda_link1, panda_pad]
  - [panda_link2, panda_link7]
  - [panda_link2, panda_hand]
  - [panda_link2, panda_pad]
  - [panda_link3, panda_hand]
  - [panda_link3, panda_pad]
  - [panda_link5, panda_hand]
  - [panda_link5, panda_pad]
  - [panda_link5_1, panda_hand]
