<!-- FROZEN reference (tests/scene): the hand-written hitting scene as it was before scenes were
     declared (configs/scenes/panda_hitting_scene.yaml); the generated one must compile to the
     same mjModel bit for bit. Do not edit. Hitting scene (issue 20, seed 000 §6; docs/hitting.md): the Panda of panda_robot.xml strikes
     a free 0.5 kg, 0.12 m box that slides on a low-friction table (mu 0.1, the hitting_sim
     setting) towards a goal. World frame = robot base frame; the table top is the plane z = 0.
     Contact model as in panda_scene.xml: the impact partners (pad, box) use solref
     "0.004 0.5" (restitution ~0.16 in the spring-damper idealisation); MuJoCo takes the larger
     friction coefficient of two geoms, so table and box both say 0.1. No wall or obstacle: the
     box slides up to 1.3 m from the base. -->
<mujoco model="panda_hitting_scene">
  <compiler angle="radian" inertiafromgeom="false" texturedir="textures"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <size njmax="2000" nconmax="400"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4"/>
  </visual>

  <default>
    <geom solref="0.004 1" solimp="0.9 0.95 0.001" friction="0.8 0.005 0.0001"/>
    <default class="impact">
      <geom solref="0.004 0.5" solimp="0.9 0.95 0.001"/>
    </default>
  </default>

  <asset>
    <texture name="box_tags" type="cube" fileright="tag_px.png" fileleft="tag_nx.png"
             fileup="tag_py.png" filedown="tag_ny.png" filefront="tag_pz.png"
             fileback="tag_nz.png"/>
    <material name="box_tags" texture="box_tags" specular="0"/>
    <material name="table" rgba="0.55 0.42 0.3 1"/>
  </asset>

  <include file="panda_robot.xml"/>

  <worldbody>
    <light name="key" pos="0.5 -0.5 2.0" dir="0 0.25 -1" directional="false" castshadow="true"
           diffuse="0.25 0.25 0.25"/>
    <!-- Table: top surface at z = 0 (collides as an unbounded plane; the box is the visual). -->
    <geom name="table" type="plane" pos="0.5 0 0" size="1.0 1.0 0.1" rgba="0 0 0 0"
          friction="0.1 0.005 0.0001"/>
    <geom name="table_top" type="box" pos="0.5 0 -0.025" size="1.0 1.0 0.025" material="table"
          contype="0" conaffinity="0"/>
    <!-- 0.12 m cube, 0.5 kg (I = m s^2 / 6), one tag36h11 tag per face. -->
    <body name="box" pos="0.45 0 0.06">
      <freejoint name="box_joint"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.0012 0.0012 0.0012"/>
      <geom name="box" class="impact" type="box" size="0.06 0.06 0.06" material="box_tags"
            friction="0.1 0.005 0.0001"/>
    </body>
    <camera name="cam_top" pos="0.8 0 1.6" xyaxes="0 -1 0 1 0 0" fovy="60"/>
  </worldbody>

  <contact>
    <exclude body1="world" body2="panda_link1"/>
    <exclude body1="panda_link0" body2="panda_link1"/>
    <exclude body1="panda_link1" body2="panda_link3"/>
  </contact>
</mujoco>
