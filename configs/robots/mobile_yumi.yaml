# Robot profile: the mobile YuMi of seed 003 §2 (HARMONY; issue 16), q in R^18 (a scenario says
# `robot: mobile_yumi`; jolt/model/robot_profile.h). The URDF (sim/models/urdf/mobile_yumi.urdf)
# holds the kinematics, inertias and limits and says which values are yumi_description's and
# which are estimated. Joint order (depth first, urdfdom's child order): base_x, base_y,
# base_yaw, torso, the left arm's 7 (yumi_joint_1_l .. 6_l in chain order 1 2 7 3 4 5 6), the
# right arm's 7.
name: mobile_yumi
urdf: mobile_yumi.urdf
mujoco:
  model: mobile_yumi_robot.xml   # generated from the URDF at build time (sim/models)
  exclude_contacts:
    # The wrist's short links: their estimated capsules overlap at every joint angle; the real
    # wrist cannot touch itself (yumi_description's SRDF lists the neighbouring pairs "Never").
    - [yumi_link_5_l, yumi_link_7_l]
    - [yumi_link_5_r, yumi_link_7_r]
    - [yumi_link_6_l, yumi_flange_l]
    - [yumi_link_6_r, yumi_flange_r]
    # The upper arm and forearm around the elbow (joint 3 between them): their estimated
    # capsules are within 2 cm at every joint angle (4 mm at home_q) and touched under a 100 N
    # sideways push on the hand; the real links cannot (self_collision_pairs leaves them out too).
    - [yumi_link_2_l, yumi_link_4_l]
    - [yumi_link_2_r, yumi_link_4_r]
# The base is velocity-controlled (seed 003 §2: "the mobile base is kinematically controlled":
# a desired base velocity is sent and tracked). ESTIMATED platform figures: a 2 Hz velocity
# loop, 1 m/s^2 and 1.5 rad/s^2.
# A collision-free start (found by sampling, tests/sim test_velocity_servo), in the model's joint
# order: base x, y, yaw, torso, left arm, right arm (each in chain order 1 2 7 3 4 5 6) [m, rad].
home_q: [0, 0, 0, 0,
         0.051, -1.014, 0.157, 0.658, -2.752, 0.385, 1.396,
         0.305, -1.069, -0.333, 0.504, -0.236, -0.383, 1.640]
velocity_servo:
  joints: [base_x_joint, base_y_joint, base_yaw_joint]
  bandwidth: 2.0
  acceleration_limits: [1.0, 1.0, 1.5]
# Collision capsules (the URDF's *_capsule collision geometry, ESTIMATED there: link frame to
# the next joint's origin), frame coordinates [m]; yumi_pad_<r|l> covers the 8 x 8 x 1 cm wrist
# pad (a box in the URDF).
capsules:
  - {name: yumi_body, frame: yumi_body, a: [0, 0, 0.08], b: [0, 0, 0.28], radius: 0.12}
  - {name: yumi_link_1_l, frame: yumi_link_1_l, a: [0, 0, 0], b: [0.03, 0, 0.1], radius: 0.05}
  - {name: yumi_link_2_l, frame: yumi_link_2_l, a: [0, 0, 0], b: [-0.03, 0.17283, 0], radius: 0.045}
  - {name: yumi_link_3_l, frame: yumi_link_3_l, a: [0, 0, 0], b: [-0.04188, 0, 0.07873], radius: 0.045}
  - {name: yumi_link_4_l, frame: yumi_link_4_l, a: [0, 0, 0], b: [0.0405, 0.16461, 0], radius: 0.04}
  - {name: yumi_link_5_l, frame: yumi_link_5_l, a: [0, 0, 0], b: [-0.027, 0, 0.10039], radius: 0.04}
  - {name: yumi_link_6_l, frame: yumi_link_6_l, a: [0, 0, 0], b: [0.027, 0.029, 0], radius: 0.035}
  - {name: yumi_link_7_l, frame: yumi_link_7_l, a: [0, 0, 0], b: [0, 0, 0.036], radius: 0.035}
  - {name: yumi_pad_l, frame: yumi_flange_l, a: [-0.03, 0, 0.005], b: [0.03, 0, 0.005], radius: 0.045}
  - {name: yumi_link_1_r, frame: yumi_link_1_r, a: [0, 0, 0], b: [0.03, 0, 0.1], radius: 0.05}
  - {name: yumi_link_2_r, frame: yumi_link_2_r, a: [0, 0, 0], b: [-0.03, 0.17283, 0], radius: 0.045}
  - {name: yumi_link_3_r, frame: yumi_link_3_r, a: [0, 0, 0], b: [-0.04188, 0, 0.07873], radius: 0.045}
  - {name: yumi_link_4_r, frame: yumi_link_4_r, a: [0, 0, 0], b: [0.0405, 0.16461, 0], radius: 0.04}
  - {name: yumi_link_5_r, frame: yumi_link_5_r, a: [0, 0, 0], b: [-0.027, 0, 0.10039], radius: 0.04}
  - {name: yumi_link_6_r, frame: yumi_link_6_r, a: [0, 0, 0], b: [0.027, 0.029, 0], radius: 0.035}
  - {name: yumi_link_7_r, frame: yumi_link_7_r, a: [0, 0, 0], b: [0, 0, 0.036], radius: 0.035}
  - {name: yumi_pad_r, frame: yumi_flange_r, a: [-0.03, 0, 0.005], b: [0.03, 0, 0.005], radius: 0.045}
# Capsule pairs for self and arm-arm collision: every pair of the capsules above, not
# overlapping at every sample (neighbours at a joint), that comes closer than 2 cm somewhere in
# the joint range (2e5 uniform samples of torso and arms; 101 of the 136). None is closer than
# 2 cm at home_q. Not covered: the platform's box (the arms work above it).
self_collision_pairs:
  - [yumi_body, yumi_link_2_r]
  - [yumi_body, yumi_link_3_r]
  - [yumi_body, yumi_link_4_r]
  - [yumi_body, yumi_link_5_r]
  - [yumi_body, yumi_link_6_r]
  - [yumi_body, yumi_link_7_r]
  - [yumi_body, yumi_pad_r]
  - [yumi_body, yumi_link_2_l]
  - [yumi_body, yumi_link_3_l]
  - [yumi_body, yumi_link_4_l]
  - [yumi_body, yumi_link_5_l]
  - [yumi_body, yumi_link_6_l]
  - [yumi_body, yumi_link_7_l]
  - [yumi_body, yumi_pad_l]
  - [yumi_link_1_r, yumi_link_4_r]
  - [yumi_link_1_r, yumi_link_5_r]
  - [yumi_link_1_r, yumi_link_6_r]
  - [yumi_link_1_r, yumi_link_7_r]
  - [yumi_link_1_r, yumi_pad_r]
  - [yumi_link_1_r, yumi_link_2_l]
  - [yumi_link_1_r, yumi_link_3_l]
  - [yumi_link_1_r, yumi_link_4_l]
  - [yumi_link_1_r, yumi_link_5_l]
  - [yumi_link_1_r, yumi_link_6_l]
  - [yumi_link_1_r, yumi_link_7_l]
  - [yumi_link_1_r, yumi_pad_l]
  - [yumi_link_2_r, yumi_link_5_r]
  - [yumi_link_2_r, yumi_link_6_r]
  - [yumi_link_2_r, yumi_link_7_r]
  - [yumi_link_2_r, yumi_pad_r]
  - [yumi_link_2_r, yumi_link_1_l]
  - [yumi_link_2_r, yumi_link_2_l]
  - [yumi_link_2_r, yumi_link_3_l]
  - [yumi_link_2_r, yumi_link_4_l]
  - [yumi_link_2_r, yumi_link_5_l]
  - [yumi_link_2_r, yumi_link_6_l]
  - [yumi_link_2_r, yumi_link_7_l]
  - [yumi_link_2_r, yumi_pad_l]
  - [yumi_link_3_r, yumi_link_1_l]
  - [yumi_link_3_r, yumi_link_2_l]
  - [yumi_link_3_r, yumi_link_3_l]
  - [yumi_link_3_r, yumi_link_4_l]
  - [yumi_link_3_r, yumi_link_5_l]
  - [yumi_link_3_r, yumi_link_6_l]
  - [yumi_link_3_r, yumi_link_7_l]
  - [yumi_link_3_r, yumi_pad_l]
  - [yumi_link_4_r, yumi_link_6_r]
  - [yumi_link_4_r, yumi_link_7_r]
  - [yumi_link_4_r, yumi_pad_r]
  - [yumi_link_4_r, yumi_link_1_l]
  - [yumi_link_4_r, yumi_link_2_l]
  - [yumi_link_4_r, yumi_link_3_l]
  - [yumi_link_4_r, yumi_link_4_l]
  - [yumi_link_4_r, yumi_link_5_l]
  - [yumi_link_4_r, yumi_link_6_l]
  - [yumi_link_4_r, yumi_link_7_l]
  - [yumi_link_4_r, yumi_pad_l]
  - [yumi_link_5_r, yumi_link_1_l]
  - [yumi_link_5_r, yumi_link_2_l]
  - [yumi_link_5_r, yumi_link_3_l]
  - [yumi_link_5_r, yumi_link_4_l]
  - [yumi_link_5_r, yumi_link_5_l]
  - [yumi_link_5_r, yumi_link_6_l]
  - [yumi_link_5_r, yumi_link_7_l]
  - [yumi_link_5_r, yumi_pad_l]
  - [yumi_link_6_r, yumi_link_1_l]
  - [yumi_link_6_r, yumi_link_2_l]
  - [yumi_link_6_r, yumi_link_3_l]
  - [yumi_link_6_r, yumi_link_4_l]
  - [yumi_link_6_r, yumi_link_5_l]
  - [yumi_link_6_r, yumi_link_6_l]
  - [yumi_link_6_r, yumi_link_7_l]
  - [yumi_link_6_r, yumi_pad_l]
  - [yumi_link_7_r, yumi_link_1_l]
  - [yumi_link_7_r, yumi_link_2_l]
  - [yumi_link_7_r, yumi_link_3_l]
  - [yumi_link_7_r, yumi_link_4_l]
  - [yumi_link_7_r, yumi_link_5_l]
  - [yumi_link_7_r, yumi_link_6_l]
  - [yumi_link_7_r, yumi_link_7_l]
  - [yumi_link_7_r, yumi_pad_l]
  - [yumi_pad_r, yumi_link_1_l]
  - [yumi_pad_r, yumi_link_2_l]
  - [yumi_pad_r, yumi_link_3_l]
  - [yumi_pad_r, yumi_link_4_l]
  - [yumi_pad_r, yumi_link_5_l]
  - [yumi_pad_r, yumi_link_6_l]
  - [yumi_pad_r, yumi_link_7_l]
  - [yumi_pad_r, yumi_pad_l]
  - [yumi_link_1_l, yumi_link_4_l]
  - [yumi_link_1_l, yumi_link_5_l]
  - [yumi_link_1_l, yumi_link_6_l]
  - [yumi_link_1_l, yumi_link_7_l]
  - [yumi_link_1_l, yumi_pad_l]
  - [yumi_link_2_l, yumi_link_5_l]
  - [yumi_link_2_l, yumi_link_6_l]
  - [yumi_link_2_l, yumi_link_7_l]
  - [yumi_link_2_l, yumi_pad_l]
  - [yumi_link_4_l, yumi_link_6_l]
  - [yumi_link_4_l, yumi_link_7_l]
  - [yumi_link_4_l, yumi_pad_l]
