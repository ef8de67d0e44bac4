<?xml version="1.0"?>
<!-- pathreel's Husky: a model of the Clearpath Husky A200 with the dimensions, masses and inertias
     of Clearpath's published description (BSD), written for pathreel. The visual meshes are made by
     cargo run (example make_husky). -->
<robot name="pathreel_husky">
  <material name="black"><color rgba="0.08 0.08 0.08 1.0"/></material>
  <material name="yellow"><color rgba="0.95 0.78 0.05 1.0"/></material>
  <material name="dark_grey"><color rgba="0.22 0.22 0.22 1.0"/></material>
  <material name="light_grey"><color rgba="0.6 0.6 0.6 1.0"/></material>

  <!-- The footprint is on the ground under the robot; the chassis frame is 0.14493 m above it. -->
  <link name="base_footprint"/>
  <joint name="chassis_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.14493"/>
    <parent link="base_footprint"/>
    <child link="base_link"/>
  </joint>

  <link name="base_link">
    <inertial>
      <mass value="33.455"/>
      <origin xyz="-0.08748 -0.00085 0.09947"/>
      <inertia ixx="0.6022" ixy="-0.02364" ixz="-0.1197" iyy="1.7386" iyz="-0.001544" izz="2.0296"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/chassis.obj"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0.12498"/>
      <geometry><box size="1.0074 0.5709 0.2675"/></geometry>
    </collision>
  </link>

  <link name="front_left_wheel_link">
    <inertial>
      <mass value="2.637"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="0.02467" ixy="0" ixz="0" iyy="0.02467" iyz="0" izz="0.04411"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/wheel.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <geometry><mesh filename="meshes/hub.obj"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <!-- URDF cylinders lie along z: rolled by 90° about x, the wheel's axle is along y. -->
      <origin rpy="1.570795 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.1143" radius="0.17775"/></geometry>
    </collision>
  </link>
  <joint name="front_left_wheel" type="continuous">
    <parent link="base_link"/>
    <child link="front_left_wheel_link"/>
    <origin rpy="0 0 0" xyz="0.256 0.2854 0.03282"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="front_right_wheel_link">
    <inertial>
      <mass value="2.637"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="0.02467" ixy="0" ixz="0" iyy="0.02467" iyz="0" izz="0.04411"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/wheel.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <geometry><mesh filename="meshes/hub.obj"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <!-- URDF cylinders lie along z: rolled by 90° about x, the wheel's axle is along y. -->
      <origin rpy="1.570795 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.1143" radius="0.17775"/></geometry>
    </collision>
  </link>
  <joint name="front_right_wheel" type="continuous">
    <parent link="base_link"/>
    <child link="front_right_wheel_link"/>
    <origin rpy="0 0 0" xyz="0.256 -0.2854 0.03282"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="rear_left_wheel_link">
    <inertial>
      <mass value="2.637"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="0.02467" ixy="0" ixz="0" iyy="0.02467" iyz="0" izz="0.04411"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/wheel.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <geometry><mesh filename="meshes/hub.obj"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <!-- URDF cylinders lie along z: rolled by 90° about x, the wheel's axle is along y. -->
      <origin rpy="1.570795 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.1143" radius="0.17775"/></geometry>
    </collision>
  </link>
  <joint name="rear_left_wheel" type="continuous">
    <parent link="base_link"/>
    <child link="rear_left_wheel_link"/>
    <origin rpy="0 0 0" xyz="-0.256 0.2854 0.03282"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="rear_right_wheel_link">
    <inertial>
      <mass value="2.637"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="0.02467" ixy="0" ixz="0" iyy="0.02467" iyz="0" izz="0.04411"/>
    </inertial>
    <visual>
      <geometry><mesh filename="meshes/wheel.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <geometry><mesh filename="meshes/hub.obj"/></geometry>
      <material name="light_grey"/>
    </visual>
    <collision>
      <!-- URDF cylinders lie along z: rolled by 90° about x, the wheel's axle is along y. -->
      <origin rpy="1.570795 0 0" xyz="0 0 0"/>
      <geometry><cylinder length="0.1143" radius="0.17775"/></geometry>
    </collision>
  </link>
  <joint name="rear_right_wheel" type="continuous">
    <parent link="base_link"/>
    <child link="rear_right_wheel_link"/>
    <origin rpy="0 0 0" xyz="-0.256 -0.2854 0.03282"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="top_plate_link">
    <visual>
      <geometry><mesh filename="meshes/top_plate.obj"/></geometry>
      <material name="yellow"/>
    </visual>
  </link>
  <joint name="top_plate" type="fixed">
    <parent link="base_link"/>
    <child link="top_plate_link"/>
  </joint>

  <link name="user_rail_link">
    <visual>
      <geometry><mesh filename="meshes/user_rail.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
  </link>
  <joint name="user_rail" type="fixed">
    <origin rpy="0 0 0" xyz="0.272 0 0.245"/>
    <parent link="base_link"/>
    <child link="user_rail_link"/>
  </joint>

  <link name="front_bumper_link">
    <visual>
      <geometry><mesh filename="meshes/bumper.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
  </link>
  <joint name="front_bumper" type="fixed">
    <origin rpy="0 0 0" xyz="0.48 0 0.091"/>
    <parent link="base_link"/>
    <child link="front_bumper_link"/>
  </joint>

  <link name="rear_bumper_link">
    <visual>
      <geometry><mesh filename="meshes/bumper.obj"/></geometry>
      <material name="dark_grey"/>
    </visual>
  </link>
  <joint name="rear_bumper" type="fixed">
    <origin rpy="0 0 3.14159" xyz="-0.48 0 0.091"/>
    <parent link="base_link"/>
    <child link="rear_bumper_link"/>
  </joint>
</robot>
