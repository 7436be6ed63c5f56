# Robot profile: the Panda carrying a tray on its hand (issue 19, seed 003 §3; docs/tray.md
# "Simulator: tray, sensor, contact tuning"). A scenario says `robot: panda_tray`.
# Everything but the tool is configs/robots/panda.yaml's (included): limits, capsules,
# self-collision pairs, the excluded contacts. The URDF is panda.urdf with the tray's links
# appended at build time (sim/models/urdf/tray_on_panda.urdf.part): the F/T sensor frame
# tray_ft_sensor on the hand's pad face, the 0.2 x 0.2 x 0.01 m, 1.08 kg plate `tray`, and
# `tray_frame` at the centre of its top face (the controller's CombinedDynamics frame). The MJCF
# has the MuJoCo force/torque sensor pair at the site tray_ft_sensor (ROBOT_STATE ft_sensors).
# Not yet: a collision capsule for the plate (the controller's collision constraint ignores it).
include: panda.yaml
name: panda_tray
urdf: panda_tray.urdf
mujoco:
  model: panda_tray_robot.xml
# The start posture: the tray level and facing up (tray_frame z = world z, its x = world -x) at
# (0.2866, 0, 0.4101) m; q6 = q2 - q4 - pi/2 levels the plate, 0.55 rad above joint 6's lower
# limit (the flange points forward, horizontally).
home_q: [0, 0.5, 0, -1.6, 0, 0.52920367320510344, 0.78539816339744831]  # [rad]
