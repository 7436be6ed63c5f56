<!-- FROZEN reference (tests/scene): the hand-written Panda scene as it was before scenes were
     declared (configs/scenes/panda_scene.yaml); the generated one must compile to the same
     mjModel bit for bit. Do not edit. Panda impact scene (MuJoCo 2.2). Hand-written; the robot comes from panda_robot.xml, which
     the build generates from urdf/panda.urdf (one source of truth for kinematics/inertias).
     World frame = robot base frame (panda_link0); the table top is the plane z = 0.
     Contact model (see docs/model.md): every geom defaults to solref "0.004 1" (time constant
     4 ms, critically damped, no bounce); the impact partners (class "impact": the robot's
     impact_pad, box, wall) use solref "0.004 0.5": damping ratio 0.5, i.e. restitution
     ~ exp(-pi*0.5/sqrt(1-0.25)) = 0.16 in the linear spring-damper idealisation. MuJoCo averages
     the two geoms' solref, so box-table gets "0.004 0.75". Calibrate with a drop test before
     comparing impact predictions. -->
<mujoco model="panda_scene">
  <compiler angle="radian" inertiafromgeom="false" texturedir="textures"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <size njmax="2000" nconmax="400"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
    <!-- Lights sum to < 1 on the box's top face: with headlight 0.4 + 0.6 and the key light
         at its default 0.7, white clipped to 255 there and shifted the tag edges inward
         (cam_top depth bias +2.2 mm at 0.6 m, +6.5 mm at 1.2 m; 0.0-0.05 mm now). -->
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4"/>
  </visual>

  <default>
    <geom solref="0.004 1" solimp="0.9 0.95 0.001" friction="0.8 0.005 0.0001"/>
    <default class="impact">
      <geom solref="0.004 0.5" solimp="0.9 0.95 0.001"/>
    </default>
  </default>

  <asset>
    <!-- Cube texture faces: right/left/up/down/front/back = +x/-x/+y/-y/+z/-z, tag ids 0..5
         (textures/tags.yaml). -->
    <texture name="box_tags" type="cube" fileright="tag_px.png" fileleft="tag_nx.png"
             fileup="tag_py.png" filedown="tag_ny.png" filefront="tag_pz.png"
             fileback="tag_nz.png"/>
    <material name="box_tags" texture="box_tags" specular="0"/>
    <texture name="floor_grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35"
             rgb2="0.15 0.2 0.25" width="512" height="512"/>
    <material name="floor" texture="floor_grid" texrepeat="6 6"/>
    <material name="table" rgba="0.55 0.42 0.3 1"/>
    <material name="wall" rgba="0.7 0.7 0.75 1"/>
    <material name="obstacle" rgba="1 0.3 0.2 0.3"/>
  </asset>

  <include file="panda_robot.xml"/>

  <worldbody>
    <light name="key" pos="0.5 -0.5 2.0" dir="0 0.25 -1" directional="false" castshadow="true"
           diffuse="0.25 0.25 0.25"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor"/>
    <!-- Table: top surface at z = 0, x in [-0.35, 1.05], y in [-0.8, 0.8]. -->
    <!-- The table top collides as a plane at z = 0 (invisible; the box below is the visual;
         MuJoCo planes are unbounded for collision: nothing falls off the drawn edge):
         MuJoCo 2.2's box-box collider once reported a 0.75 m penetration between the pushed
         box and a table box, which threw the box into the arm. friction 0.5 (box too): MuJoCo
         takes the larger of two geoms' coefficients, so the box slides on the table at 0.5
         and does not tip when pushed below 0.12 m (0.06 / 0.5). -->
    <geom name="table" type="plane" pos="0.35 0 0" size="0.7 0.8 0.1" rgba="0 0 0 0"
          friction="0.5 0.005 0.0001"/>
    <geom name="table_top" type="box" pos="0.35 0 -0.025" size="0.7 0.8 0.025" material="table"
          contype="0" conaffinity="0"/>
    <geom name="table_leg_1" type="box" pos="-0.3 -0.75 -0.4" size="0.03 0.03 0.35"
          material="table" contype="0" conaffinity="0"/>
    <geom name="table_leg_2" type="box" pos="-0.3 0.75 -0.4" size="0.03 0.03 0.35"
          material="table" contype="0" conaffinity="0"/>
    <geom name="table_leg_3" type="box" pos="1.0 -0.75 -0.4" size="0.03 0.03 0.35"
          material="table" contype="0" conaffinity="0"/>
    <geom name="table_leg_4" type="box" pos="1.0 0.75 -0.4" size="0.03 0.03 0.35"
          material="table" contype="0" conaffinity="0"/>
    <!-- Static wall, face towards the robot at x = 0.73, spanning y in [0.1, 0.6]. -->
    <geom name="wall" class="impact" type="box" pos="0.75 0.35 0.25" size="0.02 0.25 0.25"
          material="wall"/>
    <!-- Obstacle sphere for the governor scenario: NON-colliding (visual only), so that a
         violation shows up as a measured penetration instead of being hidden by contact. -->
    <geom name="obstacle" type="sphere" pos="0.45 -0.1 0.45" size="0.08" material="obstacle"
          contype="0" conaffinity="0"/>
    <!-- 0.12 m cube, 1 kg (I = m s^2 / 6), one tag36h11 tag per face. -->
    <body name="box" pos="0.55 -0.1 0.06">
      <freejoint name="box_joint"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.0024 0.0024 0.0024"/>
      <geom name="box" class="impact" type="box" size="0.06 0.06 0.06" material="box_tags"
            friction="0.5 0.005 0.0001"/>
    </body>
    <!-- Cameras look at the box area: cam_front from 1.05 m (pointing along -x, tilted down),
         cam_top from 1.24 m straight down (image up = +x). -->
    <camera name="cam_front" pos="1.5 -0.1 0.5" xyaxes="0 1 0 -0.4281 0 0.9037" fovy="45"/>
    <camera name="cam_top" pos="0.55 -0.1 1.3" xyaxes="0 -1 0 1 0 0" fovy="45"/>
  </worldbody>

  <contact>
    <!-- The link1 capsule reaches below the mounting plane; the base is bolted to the table. -->
    <exclude body1="world" body2="panda_link1"/>
    <!-- MuJoCo's parent-child filter skips pairs whose parent is welded to the world. -->
    <exclude body1="panda_link0" body2="panda_link1"/>
    <!-- The link1 and link3 capsules (franka_description) intersect for |q2| > 1.287 rad and are
         16 mm apart at the ready pose; the real links cannot touch (link2 sits between them;
         the Panda SRDF disables the pair as "Never"). -->
    <exclude body1="panda_link1" body2="panda_link3"/>
  </contact>
</mujoco>
