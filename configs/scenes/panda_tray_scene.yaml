# The tray scene (issue 19, seed 003 §3; docs/tray.md "Simulator: tray, sensor, contact tuning"):
# the Panda with the tray on its hand (robot profile configs/robots/panda_tray.yaml) holds it
# facing up at its start posture (home_q there), the seed's steel cuboid resting at the tray's
# centre (schema: libs/scene/include/jolt/scene/scene.h). The build writes its MJCF to
# build/assets/panda_tray_scene.xml (jolt-scene ... --robot panda_tray) for the tests.
# World frame = robot base frame; the table top is the plane z = 0.
#
# Contact model: the cuboid's friction is the seed's mu = 0.2 and the default class says 0.2 too
# (MuJoCo takes the larger coefficient of a pair: the tray plate has the default class). The
# friction model is tuned on the tilting and accelerated tray (tests/sim test_tray_contact.cc):
# elliptic cone, impratio 10, 10 noslip iterations; the onset is then atan(mu) = 11.310 deg and
# mu g = 1.962 m/s^2 within 0.001 deg / 0.001 m/s^2, and the object creeps < 0.01 mm below it.
# With MuJoCo's defaults (pyramidal, impratio 1) it creeps 0.6 mm and slides from 9.8 deg.
name: panda_tray_scene

physics:
  njmax: 2000
  nconmax: 400
  contact: {solref: [0.004, 1], solimp: [0.9, 0.95, 0.001], friction: [0.2, 0.005, 0.0001]}
  impact_contact: {solref: [0.004, 0.5], solimp: [0.9, 0.95, 0.001]}
  friction_model: {cone: elliptic, impratio: 10, noslip_iterations: 10}

render:
  offscreen: [1280, 720]
  shadow_size: 2048
  headlight: {ambient: [0.3, 0.3, 0.3], diffuse: [0.4, 0.4, 0.4]}

floor: {height: -0.75, size: [3, 3]}

lights:
  key: {position: [0.5, -0.5, 2.0], direction: [0, 0.25, -1], directional: false,
        cast_shadow: true, diffuse: [0.25, 0.25, 0.25]}

objects:
  table:
    type: table
    position: [0.35, 0, 0]
    size: [1.4, 1.6, 0.75]
    friction: [0.5, 0.005, 0.0001]
    rgba: [0.55, 0.42, 0.3, 1]
  # The seed's cuboid (libs/tray ObjectConfig defaults): 60 x 60 x 70 mm, 0.236 kg,
  # I = diag(4.5375e-5) kg m^2 (the seed's value, not the solid shape's), mu 0.2,
  # resting at the tray frame at home_q, (0.286621, 0, 0.410117) m, its centre 35 mm above.
  cuboid:
    type: box
    position: [0.286621232, 0, 0.445117351]
    size: [0.06, 0.06, 0.07]
    mass: 0.236
    inertia: [4.5375e-5, 4.5375e-5, 4.5375e-5]
    friction: [0.2, 0.005, 0.0001]
    rgba: [0.6, 0.6, 0.65, 1]

cameras:
  cam_front: {position: [1.3, 0, 0.8], look_at: [0.29, 0, 0.42], fovy: 45}
  cam_top: {position: [0.29, 0, 1.2], xyaxes: [0, -1, 0, 1, 0, 0], fovy: 45}
