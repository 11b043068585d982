<?xml version="1.0"?>
<robot name="three_finger_hand">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.5832"/>
      <inertia ixx="0.00113724" ixy="0" ixz="0" iyy="0.00074358" iyz="0" izz="0.00179334"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.12 0.15 0.03"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.12 0.15 0.03"/></geometry>
    </collision>
  </link>
  <link name="f1_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <mass value="0.0183218"/>
      <inertia ixx="1.00312e-06" ixy="0" ixz="0" iyy="1.00312e-06" iyz="0" izz="1.31917e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
      <material name="rgba_0.3_0.3_0.35_1"><color rgba="0.3 0.3 0.35 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="f1_spread_joint" type="revolute">
    <parent link="palm"/>
    <child link="f1_knuckle"/>
    <origin xyz="0.03 0.06 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="2.0" velocity="2.0"/>
  </joint>
  <link name="f1_proximal">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.0508938"/>
      <inertia ixx="1.65405e-05" ixy="0" ixz="0" iyy="1.65405e-05" iyz="0" izz="2.54469e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="f1_proximal_joint" type="revolute">
    <parent link="f1_knuckle"/>
    <child link="f1_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="1.8" effort="3.0" velocity="2.0"/>
  </joint>
  <link name="f1_distal">
    <inertial>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <mass value="0.030918"/>
      <inertia ixx="5.8435e-06" ixy="0" ixz="0" iyy="5.8435e-06" iyz="0" izz="1.25218e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="f1_distal_joint" type="revolute">
    <parent link="f1_proximal"/>
    <child link="f1_distal"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.6" effort="2.0" velocity="2.0"/>
  </joint>
  <link name="f1_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00669034"/>
      <inertia ixx="3.23812e-07" ixy="0" ixz="0" iyy="3.23812e-07" iyz="0" izz="3.23812e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
      <material name="rgba_0.9_0.5_0.2_1"><color rgba="0.9 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_distal"/>
    <child link="f1_tip"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <link name="f2_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <mass value="0.0183218"/>
      <inertia ixx="1.00312e-06" ixy="0" ixz="0" iyy="1.00312e-06" iyz="0" izz="1.31917e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
      <material name="rgba_0.3_0.3_0.35_1"><color rgba="0.3 0.3 0.35 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="f2_spread_joint" type="revolute">
    <parent link="palm"/>
    <child link="f2_knuckle"/>
    <origin xyz="-0.03 0.06 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="2.0" velocity="2.0"/>
  </joint>
  <link name="f2_proximal">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.0508938"/>
      <inertia ixx="1.65405e-05" ixy="0" ixz="0" iyy="1.65405e-05" iyz="0" izz="2.54469e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="f2_proximal_joint" type="revolute">
    <parent link="f2_knuckle"/>
    <child link="f2_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="1.8" effort="3.0" velocity="2.0"/>
  </joint>
  <link name="f2_distal">
    <inertial>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <mass value="0.030918"/>
      <inertia ixx="5.8435e-06" ixy="0" ixz="0" iyy="5.8435e-06" iyz="0" izz="1.25218e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="f2_distal_joint" type="revolute">
    <parent link="f2_proximal"/>
    <child link="f2_distal"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.6" effort="2.0" velocity="2.0"/>
  </joint>
  <link name="f2_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00669034"/>
      <inertia ixx="3.23812e-07" ixy="0" ixz="0" iyy="3.23812e-07" iyz="0" izz="3.23812e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
      <material name="rgba_0.9_0.5_0.2_1"><color rgba="0.9 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_distal"/>
    <child link="f2_tip"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <link name="thumb_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <mass value="0.0183218"/>
      <inertia ixx="1.00312e-06" ixy="0" ixz="0" iyy="1.00312e-06" iyz="0" izz="1.31917e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
      <material name="rgba_0.3_0.3_0.35_1"><color rgba="0.3 0.3 0.35 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="thumb_base_joint" type="fixed">
    <parent link="palm"/>
    <child link="thumb_knuckle"/>
    <origin xyz="0 -0.06 0" rpy="0 0 3.14159265"/>
  </joint>
  <link name="thumb_proximal">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.0508938"/>
      <inertia ixx="1.65405e-05" ixy="0" ixz="0" iyy="1.65405e-05" iyz="0" izz="2.54469e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="thumb_proximal_joint" type="revolute">
    <parent link="thumb_knuckle"/>
    <child link="thumb_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="1.8" effort="3.0" velocity="2.0"/>
  </joint>
  <link name="thumb_distal">
    <inertial>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <mass value="0.030918"/>
      <inertia ixx="5.8435e-06" ixy="0" ixz="0" iyy="5.8435e-06" iyz="0" izz="1.25218e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="thumb_distal_joint" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_distal"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.6" effort="2.0" velocity="2.0"/>
  </joint>
  <link name="thumb_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.00669034"/>
      <inertia ixx="3.23812e-07" ixy="0" ixz="0" iyy="3.23812e-07" iyz="0" izz="3.23812e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
      <material name="rgba_0.9_0.5_0.2_1"><color rgba="0.9 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_distal"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
