<?xml version="1.0"?>
<robot name="cylinder">
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.554177"/>
      <inertia ixx="0.000339433" ixy="0" ixz="0" iyy="0.000834729" iyz="0" izz="0.000834729"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.12"/></geometry>
      <material name="blue"><color rgba="0.2 0.5 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.12"/></geometry>
    </collision>
  </link>
</robot>
