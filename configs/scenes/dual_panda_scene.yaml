# Two Pandas facing each other across one table (robot profile configs/robots/dual_panda.yaml,
# bases at y = +-0.475 m; schema: libs/scene/include/jolt/scene/scene.h), a 0.3 m box between
# their pads for the dual-arm grab (issue 18). The build writes build/assets/dual_panda_scene.xml
# from it (`jolt-scene configs/scenes/dual_panda_scene.yaml --robot dual_panda`).
# World frame = the composed robot's `world` link: the table top is the plane z = 0, the box
# stands at the origin, half way between the bases. Contact model as configs/scenes/
# panda_scene.yaml (the pads' impact class is named by the robot MJCF).
name: dual_panda_scene

physics:
  njmax: 2000
  nconmax: 400
  contact: {solref: [0.004, 1], solimp: [0.9, 0.95, 0.001], friction: [0.8, 0.005, 0.0001]}
  impact_contact: {solref: [0.004, 0.5], solimp: [0.9, 0.95, 0.001]}

render:
  offscreen: [1280, 720]
  shadow_size: 2048
  headlight: {ambient: [0.3, 0.3, 0.3], diffuse: [0.4, 0.4, 0.4]}

floor: {height: -0.75, size: [3, 3]}

lights:
  key: {position: [0.8, 0, 2.0], direction: [-0.25, 0, -1], directional: false,
        cast_shadow: true, diffuse: [0.25, 0.25, 0.25]}

objects:
  # Top at z = 0, x in [-0.4, 0.6], y in [-0.8, 0.8]: both bases (and their link0 capsules
  # 0.06-0.09 m behind them) stand on it.
  table:
    type: table
    position: [0.1, 0, 0]
    size: [1.0, 1.6, 0.75]
    friction: [0.5, 0.005, 0.0001]
    rgba: [0.55, 0.42, 0.3, 1]
  # 0.3 m cube, 2 kg (I = m s^2 / 6), its +-y faces towards the pads.
  box:
    type: box
    position: [0, 0, 0.15]
    size: [0.3, 0.3, 0.3]
    mass: 2
    impact: true
    friction: [0.5, 0.005, 0.0001]
    rgba: [0.8, 0.6, 0.2, 1]

# From +x looking at the box (left_ appears on the image's right), and from above.
cameras:
  cam_front: {position: [1.6, 0, 0.7], look_at: [0, 0, 0.25], fovy: 45}
  cam_top: {position: [0, 0, 1.8], xyaxes: [0, -1, 0, 1, 0, 0], fovy: 50}
