<?xml version="1.0"?>
<robot name="bottle">
  <link name="object">
    <inertial>
      <origin xyz="-0.00577553 -4.06499e-05 2.71804e-05" rpy="0 0 0"/>
      <mass value="0.357343"/>
      <inertia ixx="0.000145303" ixy="0" ixz="0" iyy="0.000456573" iyz="0" izz="0.000457102"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://meshes/bottle.stl"/></geometry>
      <material name="green"><color rgba="0.3 0.7 0.4 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://meshes/bottle.stl"/></geometry>
    </collision>
  </link>
</robot>
