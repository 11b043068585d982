<?xml version="1.0"?>
<robot name="parallel_jaw_gripper">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.31104"/>
      <inertia ixx="0.00068688" ixy="0" ixz="0" iyy="0.00011664" iyz="0" izz="0.000756864"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.06 0.16 0.03"/></geometry>
      <material name="rgba_0.7_0.7_0.75_1"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.06 0.16 0.03"/></geometry>
    </collision>
  </link>
  <link name="left_jaw">
    <inertial>
      <origin xyz="0 0.006 0" rpy="0 0 0"/>
      <mass value="0.06804"/>
      <inertia ixx="2.85995e-05" ixy="0" ixz="0" iyy="3.2886e-05" iyz="0" izz="5.91948e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.012 0.07"/></geometry>
      <material name="rgba_0.9_0.5_0.2_1"><color rgba="0.9 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.012 0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_jaw_joint" type="prismatic">
    <parent link="palm"/>
    <child link="left_jaw"/>
    <origin xyz="0 0.05 0.045" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="0.0" upper="0.045" effort="50.0" velocity="0.1"/>
  </joint>
  <link name="right_jaw">
    <inertial>
      <origin xyz="0 -0.006 0" rpy="0 0 0"/>
      <mass value="0.06804"/>
      <inertia ixx="2.85995e-05" ixy="0" ixz="0" iyy="3.2886e-05" iyz="0" izz="5.91948e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.012 0.07"/></geometry>
      <material name="rgba_0.9_0.5_0.2_1"><color rgba="0.9 0.5 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.012 0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_jaw_joint" type="prismatic">
    <parent link="palm"/>
    <child link="right_jaw"/>
    <origin xyz="0 -0.05 0.045" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="0.0" upper="0.045" effort="50.0" velocity="0.1"/>
  </joint>
</robot>
