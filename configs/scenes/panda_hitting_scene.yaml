# The hitting scene (issue 20, seed 000 §6; docs/hitting.md): the Panda strikes a free 0.5 kg,
# 0.12 m box that slides on a low-friction table (mu 0.1, the hitting_sim setting) towards a
# goal (schema: libs/scene/include/jolt/scene/scene.h). configs/hitting.yaml includes it:
#   scene: {include: scenes/panda_hitting_scene.yaml}
# The robot is the scenario's (`robot: panda`: configs/robots/panda.yaml, its `mujoco:` section).
# World frame = robot base frame; the table top is the plane z = 0. No wall, no obstacle, no
# floor: the box slides up to 1.3 m from the base. Contact model as in panda_scene.yaml: the
# impact partners (pad, box: `impact: true`) use solref "0.004 0.5" (restitution ~0.16 in the
# spring-damper idealisation); MuJoCo takes the larger friction coefficient of two geoms, so
# table and box both say 0.1. tests/scene: this declaration compiles to the mjModel of the
# former hand-written panda_hitting_scene.xml bit for bit.
name: panda_hitting_scene

physics:
  njmax: 2000
  nconmax: 400
  contact: {solref: [0.004, 1], solimp: [0.9, 0.95, 0.001], friction: [0.8, 0.005, 0.0001]}
  impact_contact: {solref: [0.004, 0.5], solimp: [0.9, 0.95, 0.001]}

render:
  offscreen: [1280, 720]
  shadow_size: 4096          # MuJoCo 2.2's default (the hand-written file set none)
  headlight: {ambient: [0.3, 0.3, 0.3], diffuse: [0.4, 0.4, 0.4]}

lights:
  key: {position: [0.5, -0.5, 2.0], direction: [0, 0.25, -1], directional: false,
        cast_shadow: true, diffuse: [0.25, 0.25, 0.25]}

objects:
  # Top surface at z = 0, x in [-0.5, 1.5], y in [-1, 1]; no legs (`leg: 0`): nothing is drawn
  # below the top.
  table:
    type: table
    position: [0.5, 0, 0]
    size: [2.0, 2.0, 0.75]
    leg: 0
    friction: [0.1, 0.005, 0.0001]
    rgba: [0.55, 0.42, 0.3, 1]
  # 0.12 m cube, 0.5 kg (I = m s^2 / 6), one tag36h11 tag per face (ids 0..5). The experiment
  # places it at hitting.box_centre, yawed to face the goal.
  box:
    type: box
    position: [0.45, 0, 0.06]
    size: [0.12, 0.12, 0.12]
    mass: 0.5
    impact: true
    friction: [0.1, 0.005, 0.0001]
    tags: {family: tag36h11}

# Straight down from 1.6 m above the table top at x = 0.8 (image up = +x), fovy 60 deg.
cameras:
  cam_top: {position: [0.8, 0, 1.6], xyaxes: [0, -1, 0, 1, 0, 0], fovy: 60}
