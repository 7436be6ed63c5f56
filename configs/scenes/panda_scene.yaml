# The Panda on its table: the scene of every scenario in configs/ (schema: libs/scene/include/
# jolt/scene/scene.h; README "Add an object to a scene"). A scenario includes it and overrides
# fields by object name:
#   scene: {include: scenes/panda_scene.yaml, objects: {wall: {obstacle: false}}}
# jolt-sim generates the MuJoCo model from it (sim/scene; `build/bin/jolt-scene FILE` prints
# it), the controller's collision constraint avoids the objects marked `obstacle: true` (or the
# ones it names), vision takes the tagged box from it. The build writes the same MJCF to
# build/assets/panda_scene.xml for the tests and benches that load a scene file.
#
# The robot is the scenario's (`robot: panda`: configs/robots/panda.yaml, its `mujoco:` section
# names the MJCF and the excluded contacts); a scene declares no robot of its own.
# World frame = robot base frame (panda_link0); the table top is the plane z = 0.
# Contact model (docs/model.md): every geom defaults to solref "0.004 1" (time constant 4 ms,
# critically damped, no bounce); the impact partners (`impact: true`: the box, the wall, and the
# robot's impact_pad, whose class the robot MJCF names) use solref "0.004 0.5": damping ratio
# 0.5, i.e. restitution ~ exp(-pi*0.5/sqrt(1-0.25)) = 0.16 in the linear spring-damper
# idealisation. MuJoCo averages the two geoms' solref, so box-table gets "0.004 0.75".
name: panda_scene

physics:
  njmax: 2000
  nconmax: 400
  contact: {solref: [0.004, 1], solimp: [0.9, 0.95, 0.001], friction: [0.8, 0.005, 0.0001]}
  impact_contact: {solref: [0.004, 0.5], solimp: [0.9, 0.95, 0.001]}

render:
  offscreen: [1280, 720]
  shadow_size: 2048
  # Lights sum to < 1 on the box's top face: with headlight 0.4 + 0.6 and the key light at its
  # default 0.7, white clipped to 255 there and shifted the tag edges inward (cam_top depth bias
  # +2.2 mm at 0.6 m, +6.5 mm at 1.2 m; 0.0-0.05 mm now).
  headlight: {ambient: [0.3, 0.3, 0.3], diffuse: [0.4, 0.4, 0.4]}

floor: {height: -0.75, size: [3, 3]}

lights:
  key: {position: [0.5, -0.5, 2.0], direction: [0, 0.25, -1], directional: false,
        cast_shadow: true, diffuse: [0.25, 0.25, 0.25]}

objects:
  # Top surface at z = 0, x in [-0.35, 1.05], y in [-0.8, 0.8], legs to the floor. friction 0.5
  # (the box's too): MuJoCo takes the larger of two geoms' coefficients, so the box slides on the
  # table at 0.5 and does not tip when pushed below 0.12 m (0.06 / 0.5).
  table:
    type: table
    position: [0.35, 0, 0]
    size: [1.4, 1.6, 0.75]
    friction: [0.5, 0.005, 0.0001]
    rgba: [0.55, 0.42, 0.3, 1]
  # Static wall, face towards the robot at x = 0.73, spanning y in [0.1, 0.6] (impact_wall).
  wall:
    type: wall
    position: [0.75, 0.35, 0.25]
    size: [0.04, 0.5, 0.5]
    impact: true
    rgba: [0.7, 0.7, 0.75, 1]
  # Obstacle sphere: NON-colliding (drawn only), so that a violation shows up as a measured
  # penetration instead of being hidden by contact; the controller avoids it.
  obstacle:
    type: sphere
    position: [0.45, -0.1, 0.45]
    radius: 0.08
    collides: false
    rgba: [1, 0.3, 0.2, 0.3]
  # 0.12 m cube, 1 kg (I = m s^2 / 6), one tag36h11 tag per face (ids 0..5).
  box:
    type: box
    position: [0.55, -0.1, 0.06]
    size: [0.12, 0.12, 0.12]
    mass: 1
    impact: true
    friction: [0.5, 0.005, 0.0001]
    tags: {family: tag36h11}

# Both look at the box area: cam_front from 1.05 m (pointing along -x, tilted down), cam_top
# from 1.24 m straight down (image up = +x).
cameras:
  cam_front: {position: [1.5, -0.1, 0.5], xyaxes: [0, 1, 0, -0.4281, 0, 0.9037], fovy: 45}
  cam_top: {position: [0.55, -0.1, 1.3], xyaxes: [0, -1, 0, 1, 0, 0], fovy: 45}
