<?xml version="1.0"?>
<!-- Mobile YuMi-class robot of seed 003 §2 (HARMONY), q in R^18: a planar base (base_x, base_y:
     prismatic, base_yaw: continuous, through light intermediate links; velocity-servoed in the
     simulator), a 1-DoF torso (torso_joint: yaw of the YuMi body on the platform; seed 003 gives
     1 DoF, not its kind: CHOSEN), two 7-DoF ABB YuMi (IRB 14000) arms.
     FROM yumi_description (OrebroUniversity/yumi, yumi_description/urdf/yumi.urdf): every arm
     joint origin (xyz, rpy), axis, position limit and velocity limit (180 deg/s joints 1, 2, 7, 3;
     400 deg/s joints 4, 5, 6), the joint names (yumi_joint_<n>_<r|l>, n in chain order
     1 2 7 3 4 5 6: ABB numbers the elbow roll 7), and the body's 15 kg / diag(0.5, 0.6, 0.3).
     ESTIMATED (the description holds 2 kg / 0.1 kg m^2 placeholders, 300 Nm efforts and STL
     meshes only): link masses 2.0 1.8 1.5 1.3 0.8 0.6 0.4 kg per arm (8.4 kg; IRB 14000: 38 kg
     with the body), their inertias as solid cylinders of the link capsules, joint torque limits
     42 42 24 24 12 6 6 Nm (scaled to the arm's own gravity load), the capsules (link frame to the
     next joint's origin, radii 50-35 mm), the flange 36 mm beyond joint 6's frame with an
     8 x 8 x 1 cm flat wrist pad (yumi_pad_<r|l>; contact frame yumi_contact_<r|l> on its face),
     the 60 kg 0.6 x 0.5 x 0.35 m platform (its collision box 5 cm above the floor: the
     wheels carry it; the velocity servo, not floor contact, moves it), the 5 kg torso link, the base's bounds (1 m/s,
     1.5 rad/s; effort = the velocity servo's force bound).
     Collision capsules follow sim/models/tools/urdf_to_mjcf.cc's convention (a cylinder named
     *_capsule with spheres *_capsule_end*). -->
<robot name="mobile_yumi">
  <mujoco>
    <compiler discardvisual="true" fusestatic="false" balanceinertia="false"/>
  </mujoco>
  <material name="yumi_grey"><color rgba="0.82 0.82 0.8 1"/></material>
  <material name="yumi_dark"><color rgba="0.3 0.3 0.32 1"/></material>
  <material name="base_blue"><color rgba="0.2 0.3 0.5 1"/></material>
  <link name="odom"/>
  <joint name="base_x_joint" type="prismatic">
    <parent link="odom"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="2000" velocity="1"/>
  </joint>
  <link name="base_x_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="base_y_joint" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="2000" velocity="1"/>
  </joint>
  <link name="base_y_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="base_yaw_joint" type="continuous">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="800" velocity="1.5"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.175"/><mass value="60"/>
      <inertia ixx="1.8625" ixy="0" ixz="0" iyy="2.4125" iyz="0" izz="3.05"/></inertial>
    <visual name="base_visual"><origin xyz="0 0 0.175"/><geometry><box size="0.6 0.5 0.35"/></geometry><material name="base_blue"/></visual>
    <collision name="base_collision"><origin xyz="0 0 0.2"/><geometry><box size="0.6 0.5 0.3"/></geometry></collision>
  </link>
  <joint name="torso_joint" type="revolute">
    <parent link="base_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="120" velocity="1"/>
  </joint>
  <link name="torso_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0190416666667" ixy="0" ixz="0" iyy="0.0190416666667" iyz="0" izz="0.036"/>
    </inertial>
  </link>
  <joint name="torso_to_body" type="fixed">
    <parent link="torso_link"/>
    <child link="yumi_body"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="yumi_body">
    <inertial><origin xyz="0 0 0"/><mass value="15"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.3"/></inertial>
    <visual name="yumi_body_visual">
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.2"/></geometry>
      <material name="yumi_dark"/>
    </visual>
    <collision name="yumi_body_capsule">
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.2"/></geometry>
    </collision>
    <collision name="yumi_body_capsule_end0">
      <origin xyz="0 0 0.08"/>
      <geometry><sphere radius="0.12"/></geometry>
    </collision>
    <collision name="yumi_body_capsule_end1">
      <origin xyz="0 0 0.28"/>
      <geometry><sphere radius="0.12"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_1_r" type="revolute">
    <parent link="yumi_body"/>
    <child link="yumi_link_1_r"/>
    <origin xyz="0.05355 -0.0725 0.41492" rpy="-0.9795 -0.5682 -2.3155"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="42" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_1_r">
    <inertial>
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <mass value="2"/>
      <inertia ixx="0.00306666666667" ixy="0" ixz="0" iyy="0.00306666666667" iyz="0" izz="0.0025"/>
    </inertial>
    <visual name="yumi_link_1_r_visual">
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <geometry><cylinder radius="0.05" length="0.104403065089"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_1_r_capsule">
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <geometry><cylinder radius="0.05" length="0.104403065089"/></geometry>
    </collision>
    <collision name="yumi_link_1_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="yumi_link_1_r_capsule_end1">
      <origin xyz="0.03 0 0.1"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_2_r" type="revolute">
    <parent link="yumi_link_1_r"/>
    <child link="yumi_link_2_r"/>
    <origin xyz="0.03 0 0.1" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.50454747661" upper="0.759218224618" effort="42" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_2_r">
    <inertial>
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <mass value="1.8"/>
      <inertia ixx="0.005526781335" ixy="0" ixz="0" iyy="0.005526781335" iyz="0" izz="0.0018225"/>
    </inertial>
    <visual name="yumi_link_2_r_visual">
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <geometry><cylinder radius="0.045" length="0.175414391941"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_2_r_capsule">
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <geometry><cylinder radius="0.045" length="0.175414391941"/></geometry>
    </collision>
    <collision name="yumi_link_2_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="yumi_link_2_r_capsule_end1">
      <origin xyz="-0.03 0.17283 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_7_r" type="revolute">
    <parent link="yumi_link_2_r"/>
    <child link="yumi_link_3_r"/>
    <origin xyz="-0.03 0.17283 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="24" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_3_r">
    <inertial>
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0017534184125" ixy="0" ixz="0" iyy="0.0017534184125" iyz="0" izz="0.00151875"/>
    </inertial>
    <visual name="yumi_link_3_r_visual">
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <geometry><cylinder radius="0.045" length="0.0891759345339"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_3_r_capsule">
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <geometry><cylinder radius="0.045" length="0.0891759345339"/></geometry>
    </collision>
    <collision name="yumi_link_3_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="yumi_link_3_r_capsule_end1">
      <origin xyz="-0.04188 0 0.07873"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_3_r" type="revolute">
    <parent link="yumi_link_3_r"/>
    <child link="yumi_link_4_r"/>
    <origin xyz="-0.04188 0 0.07873" rpy="1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.15548162621" upper="1.3962634016" effort="24" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_4_r">
    <inertial>
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <mass value="1.3"/>
      <inertia ixx="0.0036331427275" ixy="0" ixz="0" iyy="0.0036331427275" iyz="0" izz="0.00104"/>
    </inertial>
    <visual name="yumi_link_4_r_visual">
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <geometry><cylinder radius="0.04" length="0.169519031675"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_4_r_capsule">
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <geometry><cylinder radius="0.04" length="0.169519031675"/></geometry>
    </collision>
    <collision name="yumi_link_4_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="yumi_link_4_r_capsule_end1">
      <origin xyz="0.0405 0.16461 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_4_r" type="revolute">
    <parent link="yumi_link_4_r"/>
    <child link="yumi_link_5_r"/>
    <origin xyz="0.0405 0.16461 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-5.06145483078" upper="5.06145483078" effort="12" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_5_r">
    <inertial>
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00104047680667" ixy="0" ixz="0" iyy="0.00104047680667" iyz="0" izz="0.00064"/>
    </inertial>
    <visual name="yumi_link_5_r_visual">
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <geometry><cylinder radius="0.04" length="0.103957453316"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_5_r_capsule">
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <geometry><cylinder radius="0.04" length="0.103957453316"/></geometry>
    </collision>
    <collision name="yumi_link_5_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="yumi_link_5_r_capsule_end1">
      <origin xyz="-0.027 0 0.10039"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_5_r" type="revolute">
    <parent link="yumi_link_5_r"/>
    <child link="yumi_link_6_r"/>
    <origin xyz="-0.027 0 0.10039" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53588974176" upper="2.40855436775" effort="6" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_6_r">
    <inertial>
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <mass value="0.6"/>
      <inertia ixx="0.00026225" ixy="0" ixz="0" iyy="0.00026225" iyz="0" izz="0.0003675"/>
    </inertial>
    <visual name="yumi_link_6_r_visual">
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <geometry><cylinder radius="0.035" length="0.0396232255123"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_6_r_capsule">
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <geometry><cylinder radius="0.035" length="0.0396232255123"/></geometry>
    </collision>
    <collision name="yumi_link_6_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="yumi_link_6_r_capsule_end1">
      <origin xyz="0.027 0.029 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_6_r" type="revolute">
    <parent link="yumi_link_6_r"/>
    <child link="yumi_link_7_r"/>
    <origin xyz="0.027 0.029 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.99680398707" upper="3.99680398707" effort="6" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_7_r">
    <inertial>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0001657" ixy="0" ixz="0" iyy="0.0001657" iyz="0" izz="0.000245"/>
    </inertial>
    <visual name="yumi_link_7_r_visual">
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.036"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_7_r_capsule">
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.036"/></geometry>
    </collision>
    <collision name="yumi_link_7_r_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="yumi_link_7_r_capsule_end1">
      <origin xyz="0 0 0.036"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="yumi_flange_r_joint" type="fixed">
    <parent link="yumi_link_7_r"/>
    <child link="yumi_flange_r"/>
    <origin xyz="0 0 0.036" rpy="0 0 0"/>
  </joint>
  <link name="yumi_flange_r">
    <inertial><origin xyz="0 0 0.005"/><mass value="0.05"/>
      <inertia ixx="2.7e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="5.3e-05"/></inertial>
    <visual name="yumi_pad_r_visual"><origin xyz="0 0 0.005"/><geometry><box size="0.08 0.08 0.01"/></geometry><material name="yumi_dark"/></visual>
    <collision name="yumi_pad_r"><origin xyz="0 0 0.005"/><geometry><box size="0.08 0.08 0.01"/></geometry></collision>
  </link>
  <joint name="yumi_contact_r_joint" type="fixed">
    <parent link="yumi_flange_r"/>
    <child link="yumi_contact_r"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
  </joint>
  <link name="yumi_contact_r"/>
  <joint name="yumi_joint_1_l" type="revolute">
    <parent link="yumi_body"/>
    <child link="yumi_link_1_l"/>
    <origin xyz="0.05355 0.0725 0.41492" rpy="0.9781 -0.5716 2.318"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="42" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_1_l">
    <inertial>
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <mass value="2"/>
      <inertia ixx="0.00306666666667" ixy="0" ixz="0" iyy="0.00306666666667" iyz="0" izz="0.0025"/>
    </inertial>
    <visual name="yumi_link_1_l_visual">
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <geometry><cylinder radius="0.05" length="0.104403065089"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_1_l_capsule">
      <origin xyz="0.015 0 0.05" rpy="0 0.291456794478 0"/>
      <geometry><cylinder radius="0.05" length="0.104403065089"/></geometry>
    </collision>
    <collision name="yumi_link_1_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="yumi_link_1_l_capsule_end1">
      <origin xyz="0.03 0 0.1"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_2_l" type="revolute">
    <parent link="yumi_link_1_l"/>
    <child link="yumi_link_2_l"/>
    <origin xyz="0.03 0 0.1" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.50454747661" upper="0.759218224618" effort="42" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_2_l">
    <inertial>
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <mass value="1.8"/>
      <inertia ixx="0.005526781335" ixy="0" ixz="0" iyy="0.005526781335" iyz="0" izz="0.0018225"/>
    </inertial>
    <visual name="yumi_link_2_l_visual">
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <geometry><cylinder radius="0.045" length="0.175414391941"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_2_l_capsule">
      <origin xyz="-0.015 0.086415 0" rpy="-1.57079632679 -0.171868477296 0.171868477296"/>
      <geometry><cylinder radius="0.045" length="0.175414391941"/></geometry>
    </collision>
    <collision name="yumi_link_2_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="yumi_link_2_l_capsule_end1">
      <origin xyz="-0.03 0.17283 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_7_l" type="revolute">
    <parent link="yumi_link_2_l"/>
    <child link="yumi_link_3_l"/>
    <origin xyz="-0.03 0.17283 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="24" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_3_l">
    <inertial>
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0017534184125" ixy="0" ixz="0" iyy="0.0017534184125" iyz="0" izz="0.00151875"/>
    </inertial>
    <visual name="yumi_link_3_l_visual">
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <geometry><cylinder radius="0.045" length="0.0891759345339"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_3_l_capsule">
      <origin xyz="-0.02094 0 0.039365" rpy="0 -0.488875525345 0"/>
      <geometry><cylinder radius="0.045" length="0.0891759345339"/></geometry>
    </collision>
    <collision name="yumi_link_3_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="yumi_link_3_l_capsule_end1">
      <origin xyz="-0.04188 0 0.07873"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_3_l" type="revolute">
    <parent link="yumi_link_3_l"/>
    <child link="yumi_link_4_l"/>
    <origin xyz="-0.04188 0 0.07873" rpy="1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.15548162621" upper="1.3962634016" effort="24" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_4_l">
    <inertial>
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <mass value="1.3"/>
      <inertia ixx="0.0036331427275" ixy="0" ixz="0" iyy="0.0036331427275" iyz="0" izz="0.00104"/>
    </inertial>
    <visual name="yumi_link_4_l_visual">
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <geometry><cylinder radius="0.04" length="0.169519031675"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_4_l_capsule">
      <origin xyz="0.02025 0.082305 0" rpy="-1.57079632679 0.24124445437 -0.24124445437"/>
      <geometry><cylinder radius="0.04" length="0.169519031675"/></geometry>
    </collision>
    <collision name="yumi_link_4_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="yumi_link_4_l_capsule_end1">
      <origin xyz="0.0405 0.16461 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_4_l" type="revolute">
    <parent link="yumi_link_4_l"/>
    <child link="yumi_link_5_l"/>
    <origin xyz="0.0405 0.16461 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-5.06145483078" upper="5.06145483078" effort="12" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_5_l">
    <inertial>
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00104047680667" ixy="0" ixz="0" iyy="0.00104047680667" iyz="0" izz="0.00064"/>
    </inertial>
    <visual name="yumi_link_5_l_visual">
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <geometry><cylinder radius="0.04" length="0.103957453316"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_5_l_capsule">
      <origin xyz="-0.0135 0 0.050195" rpy="0 -0.2627339373 0"/>
      <geometry><cylinder radius="0.04" length="0.103957453316"/></geometry>
    </collision>
    <collision name="yumi_link_5_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="yumi_link_5_l_capsule_end1">
      <origin xyz="-0.027 0 0.10039"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_5_l" type="revolute">
    <parent link="yumi_link_5_l"/>
    <child link="yumi_link_6_l"/>
    <origin xyz="-0.027 0 0.10039" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53588974176" upper="2.40855436775" effort="6" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_6_l">
    <inertial>
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <mass value="0.6"/>
      <inertia ixx="0.00026225" ixy="0" ixz="0" iyy="0.00026225" iyz="0" izz="0.0003675"/>
    </inertial>
    <visual name="yumi_link_6_l_visual">
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <geometry><cylinder radius="0.035" length="0.0396232255123"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_6_l_capsule">
      <origin xyz="0.0135 0.0145 0" rpy="-1.57079632679 0.749699050718 -0.749699050718"/>
      <geometry><cylinder radius="0.035" length="0.0396232255123"/></geometry>
    </collision>
    <collision name="yumi_link_6_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="yumi_link_6_l_capsule_end1">
      <origin xyz="0.027 0.029 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="yumi_joint_6_l" type="revolute">
    <parent link="yumi_link_6_l"/>
    <child link="yumi_link_7_l"/>
    <origin xyz="0.027 0.029 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.99680398707" upper="3.99680398707" effort="6" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_7_l">
    <inertial>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0001657" ixy="0" ixz="0" iyy="0.0001657" iyz="0" izz="0.000245"/>
    </inertial>
    <visual name="yumi_link_7_l_visual">
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.036"/></geometry>
      <material name="yumi_grey"/>
    </visual>
    <collision name="yumi_link_7_l_capsule">
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.036"/></geometry>
    </collision>
    <collision name="yumi_link_7_l_capsule_end0">
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="yumi_link_7_l_capsule_end1">
      <origin xyz="0 0 0.036"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="yumi_flange_l_joint" type="fixed">
    <parent link="yumi_link_7_l"/>
    <child link="yumi_flange_l"/>
    <origin xyz="0 0 0.036" rpy="0 0 0"/>
  </joint>
  <link name="yumi_flange_l">
    <inertial><origin xyz="0 0 0.005"/><mass value="0.05"/>
      <inertia ixx="2.7e-05" ixy="0" ixz="0" iyy="2.7e-05" iyz="0" izz="5.3e-05"/></inertial>
    <visual name="yumi_pad_l_visual"><origin xyz="0 0 0.005"/><geometry><box size="0.08 0.08 0.01"/></geometry><material name="yumi_dark"/></visual>
    <collision name="yumi_pad_l"><origin xyz="0 0 0.005"/><geometry><box size="0.08 0.08 0.01"/></geometry></collision>
  </link>
  <joint name="yumi_contact_l_joint" type="fixed">
    <parent link="yumi_flange_l"/>
    <child link="yumi_contact_l"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
  </joint>
  <link name="yumi_contact_l"/>
</robot>
