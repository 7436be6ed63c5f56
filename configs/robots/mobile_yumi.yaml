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
