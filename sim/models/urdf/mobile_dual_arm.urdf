<?xml version="1.0"?>
<!-- Test robot for libs/model: the shape of the mobile dual-arm robot of seed 003 (HARMONY).
     Planar base (x, y, yaw) as two prismatic joints and a continuous yaw joint through light
     intermediate links, a prismatic torso lift, and two 4-joint arms branching from the torso
     (a tree, not a chain). Inertias are plausible, deliberately non-diagonal and rotated, so
     that tests exercise the general case. Not a real robot. -->
<robot name="mobile_dual_arm">
  <mujoco>
    <compiler discardvisual="true" fusestatic="false" balanceinertia="false"/>
  </mujoco>
  <link name="odom">
  </link>
  <joint name="base_x_joint" type="prismatic">
    <parent link="odom"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" effort="400" velocity="1.0"/>
  </joint>
  <link name="base_x_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0.1 -0.2 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_y_joint" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="400" velocity="1.0"/>
  </joint>
  <link name="base_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0.1 -0.2 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_yaw_joint" type="continuous">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="200" velocity="1.5"/>
  </joint>
  <link name="base_link">
    <visual>
      <geometry><box size="0.6 0.5 0.3"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.02 -0.01 0.05" rpy="0.1 -0.2 0.3"/>
      <mass value="40.0"/>
      <inertia ixx="1.2" ixy="0.01" ixz="-0.02" iyy="1.5" iyz="0.015" izz="2.1"/>
    </inertial>
    <collision name="base_link_collision">
      <geometry><box size="0.6 0.5 0.3"/></geometry>
    </collision>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_link"/>
    <origin xyz="0.05 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.4" effort="500" velocity="0.2"/>
  </joint>
  <link name="torso_link">
    <visual>
      <geometry><box size="0.2 0.3 0.6"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0 0.01 0.25" rpy="0.1 -0.2 0.3"/>
      <mass value="12.0"/>
      <inertia ixx="0.4" ixy="0.005" ixz="0.002" iyy="0.35" iyz="-0.004" izz="0.12"/>
    </inertial>
    <collision name="torso_link_collision">
      <geometry><box size="0.2 0.3 0.6"/></geometry>
    </collision>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="torso_link"/>
    <child link="head_camera"/>
    <origin xyz="0.1 0 0.65" rpy="0 0.5 0"/>
  </joint>
  <link name="head_camera">
  </link>
  <joint name="left_joint1" type="revolute">
    <parent link="torso_link"/>
    <child link="left_link1"/>
    <origin xyz="0 0.2 0.5" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.0"/>
  </joint>
  <link name="left_link1">
    <visual>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0 -0.02 0.06" rpy="0.1 -0.2 0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.0005" iyy="0.018" iyz="0.0008" izz="0.008"/>
    </inertial>
    <collision name="left_link1_collision">
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="left_joint2" type="revolute">
    <parent link="left_link1"/>
    <child link="left_link2"/>
    <origin xyz="0 0 0.12" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8" upper="1.8" effort="80" velocity="2.0"/>
  </joint>
  <link name="left_link2">
    <visual>
      <geometry><box size="0.3 0.08 0.08"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.15 0.0 0.01" rpy="0.1 -0.2 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0008" ixz="0.0003" iyy="0.03" iyz="-0.0002" izz="0.029"/>
    </inertial>
    <collision name="left_link2_collision">
      <geometry><box size="0.3 0.08 0.08"/></geometry>
    </collision>
  </link>
  <joint name="left_joint3" type="revolute">
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="2.5"/>
  </joint>
  <link name="left_link3">
    <visual>
      <geometry><box size="0.25 0.06 0.06"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.12 0.01 0.0" rpy="0.1 -0.2 0.3"/>
      <mass value="1.5"/>
      <inertia ixx="0.003" ixy="0.0004" ixz="-0.0006" iyy="0.02" iyz="0.0001" izz="0.019"/>
    </inertial>
    <collision name="left_link3_collision">
      <geometry><box size="0.25 0.06 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_joint4" type="revolute">
    <parent link="left_link3"/>
    <child link="left_link4"/>
    <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.9" upper="2.9" effort="20" velocity="3.0"/>
  </joint>
  <link name="left_link4">
    <visual>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.1 -0.2 0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0.0002" iyy="0.002" iyz="-0.0001" izz="0.001"/>
    </inertial>
    <collision name="left_link4_collision">
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="left_ee_joint" type="fixed">
    <parent link="left_link4"/>
    <child link="left_ee"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
  </joint>
  <link name="left_ee">
  </link>
  <joint name="right_joint1" type="revolute">
    <parent link="torso_link"/>
    <child link="right_link1"/>
    <origin xyz="0 -0.2 0.5" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.0"/>
  </joint>
  <link name="right_link1">
    <visual>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0 -0.02 0.06" rpy="0.1 -0.2 0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.0005" iyy="0.018" iyz="0.0008" izz="0.008"/>
    </inertial>
    <collision name="right_link1_collision">
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="right_joint2" type="revolute">
    <parent link="right_link1"/>
    <child link="right_link2"/>
    <origin xyz="0 0 0.12" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8" upper="1.8" effort="80" velocity="2.0"/>
  </joint>
  <link name="right_link2">
    <visual>
      <geometry><box size="0.3 0.08 0.08"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.15 0.0 0.01" rpy="0.1 -0.2 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0008" ixz="0.0003" iyy="0.03" iyz="-0.0002" izz="0.029"/>
    </inertial>
    <collision name="right_link2_collision">
      <geometry><box size="0.3 0.08 0.08"/></geometry>
    </collision>
  </link>
  <joint name="right_joint3" type="revolute">
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="2.5"/>
  </joint>
  <link name="right_link3">
    <visual>
      <geometry><box size="0.25 0.06 0.06"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.12 0.01 0.0" rpy="0.1 -0.2 0.3"/>
      <mass value="1.5"/>
      <inertia ixx="0.003" ixy="0.0004" ixz="-0.0006" iyy="0.02" iyz="0.0001" izz="0.019"/>
    </inertial>
    <collision name="right_link3_collision">
      <geometry><box size="0.25 0.06 0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_joint4" type="revolute">
    <parent link="right_link3"/>
    <child link="right_link4"/>
    <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.9" upper="2.9" effort="20" velocity="3.0"/>
  </joint>
  <link name="right_link4">
    <visual>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.1 -0.2 0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0.0002" iyy="0.002" iyz="-0.0001" izz="0.001"/>
    </inertial>
    <collision name="right_link4_collision">
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="right_ee_joint" type="fixed">
    <parent link="right_link4"/>
    <child link="right_ee"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
  </joint>
  <link name="right_ee">
  </link>
</robot>
