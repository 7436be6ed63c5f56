# The mobile YuMi's workstation (issue 16; seed 003 §4's box experiments stand on such a table):
# a floor-standing table in front of the robot (schema: libs/scene/include/jolt/scene/scene.h).
# The robot is the scenario's (`robot: mobile_yumi`: configs/robots/mobile_yumi.yaml). World frame
# = the odometry origin on the floor, z up; the base starts there facing +x.
# The build writes its MJCF to build/assets/mobile_yumi_scene.xml (jolt-scene ... --robot
# mobile_yumi) for the tests.
name: mobile_yumi_scene

physics:
  njmax: 2000
  nconmax: 400
  contact: {solref: [0.004, 1], solimp: [0.9, 0.95, 0.001], friction: [0.8, 0.005, 0.0001]}
  impact_contact: {solref: [0.004, 0.5], solimp: [0.9, 0.95, 0.001]}

render:
  offscreen: [1280, 720]
  shadow_size: 2048
  headlight: {ambient: [0.3, 0.3, 0.3], diffuse: [0.4, 0.4, 0.4]}

floor: {height: 0, size: [4, 4]}

lights:
  key: {position: [1.0, -1.0, 3.0], direction: [0, 0.3, -1], directional: false,
        cast_shadow: true, diffuse: [0.25, 0.25, 0.25]}

objects:
  # Workstation top, 5 cm thick, its surface at z = 0.75 and its near edge 0.55 m in front of
  # the base. A static box, not `type: table`: a table's collision is a plane through its top
  # (scene.h), which would cut through the standing robot.
  workstation:
    type: wall
    position: [0.95, 0, 0.725]
    size: [0.8, 1.2, 0.05]
    friction: [0.5, 0.005, 0.0001]
    rgba: [0.55, 0.42, 0.3, 1]
