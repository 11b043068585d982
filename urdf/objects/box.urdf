<?xml version="1.0"?>
<robot name="box">
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.24"/>
      <inertia ixx="8.2e-05" ixy="0" ixz="0" iyy="0.000232" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.05 0.04"/></geometry>
      <material name="rgba_0.2_0.5_0.8_1"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.05 0.04"/></geometry>
    </collision>
  </link>
</robot>
