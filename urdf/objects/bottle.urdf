<?xml version="1.0"?>
<robot name="bottle">
  <link name="object">
    <inertial>
      <origin xyz="-0.00570755 2.17635e-12 -1.34607e-12" rpy="0 0 0"/>
      <mass value="0.357343"/>
      <inertia ixx="0.000145449" ixy="0" ixz="0" iyy="0.000456296" iyz="0" izz="0.000456296"/>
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
