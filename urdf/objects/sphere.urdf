<?xml version="1.0"?>
<robot name="sphere">
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.321699"/>
      <inertia ixx="0.000205887" ixy="0" ixz="0" iyy="0.000205887" iyz="0" izz="0.000205887"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="rgba_0.2_0.5_0.8_1"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
</robot>
