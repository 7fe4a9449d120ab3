<?xml version="1.0"?>
<!--
  Franka Emika Panda arm (no hand) with its drive train, for drake_brake, written from Drake's model:
    RobotLocomotion/models (https://github.com/RobotLocomotion/models), commit
    4723170e1c8ee8bc59c342bb5c491ab8f263f1fb, franka_description/urdf/panda_arm.urdf (last changed
    in 11e0cc1384b32aa808ab8805153ec3432b472bbf) and franka_description/README.md.
  Licence: Apache-2.0 (franka_description/LICENSE; franka_description/LICENSE.TXT: the model comes
    from frankaemika/franka_ros, franka_description, SHA d7cd447344, Apache-2.0, its inertial
    properties from mkrizmancic/franka_gazebo, Apache-2.0). This file is a modified version of
    panda_arm.urdf: the changes are listed below.

  As in the source file, unchanged: link and joint names, joint origins and axes, every link's
  inertial (mass, centre of mass, inertia), position / velocity / effort limits and
  drake:acceleration, gear ratios and rotor inertias, the flange frame panda_link8 (0.107 m past
  joint 7's origin; the end-effector frame).
  - Limits: effort 87 N m (joints 1-4), 12 N m (5-7); velocity 2.175 rad/s (1-4), 2.61 rad/s (5-7);
    acceleration as the README's table (Franka's limits for the Panda FE-3). Joint 4's range is
    [-3.0718, -0.0698] rad and joint 6's [-0.0175, 3.7525] rad: q = 0 is outside the range.
  - Gear ratio 100 on every joint and rotor inertia 6.05721456e-5 (joints 1-2), 4.62474144e-5
    (3-4), 2.05544064e-5 (5-7) kg m^2, chosen in the source so that rho^2 I_r is the reflected
    inertia Franka gives for the FR3 (README, "Rotor Inertia and Gear Ratio"): 0.605721456 (1-2),
    0.462474144 (3-4), 0.205544064 (5-7) kg m^2, which Drake adds to M(q)'s diagonal.
  - No viscous joint damping: the source has no <dynamics> element and publishes no viscous
    coefficient, so none is assumed (0).
  Changed or left out, and why:
  - Collision geometry, spheres as in the source (same centres), links 1-8 with each sphere's
    radius grown so that the spheres hold every vertex of the link's visual mesh
    (franka_description/meshes/visual/linkN.gltf; each vertex assigned to the sphere whose surface
    is nearest, link 8's sphere counted with link 7's; radii rounded up to the millimetre): by at
    most 7, 6, 3, 0, 13, 37, 2 mm on links 1-7 and 2 mm on link 8 (the source's spheres left up to
    36 mm of link 6's mesh outside). Link 0 (the base, welded) keeps the source's spheres; its
    mesh's connector lies outside them.
  - Visual geometry: the collision spheres (the source's visual glTF meshes are not shipped).
  - Not kept: the collision filter groups (drake_brake filters every robot-robot pair), the
    PositionJointInterface (effort here: the safety layer commands torques). The Panda's rated
    payload (3 kg) is in panda_drive.robot.yaml.
  No Coulomb friction: none is published with the source, and Drake's URDF parser ignores
  <dynamics friction>.
-->
<robot name="panda_drive" xmlns:drake="http://drake.mit.edu">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.025566 -2.88e-05 0.057332" rpy="0 0 0"/>
      <mass value="2.92"/>
      <inertia ixx="0.00782229414331" ixy="-1.56191622996e-05" ixz="-0.00126005738123" iyy="0.0109027971813" iyz="1.08233858202e-05" izz="0.0102355503949"/>
    </inertial>
    <visual name="panda_link0_visual_0">
      <origin xyz="0.02 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_1">
      <origin xyz="0.01 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_2">
      <origin xyz="0.01 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_3">
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_4">
      <origin xyz="-0.06 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_5">
      <origin xyz="-0.03 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_6">
      <origin xyz="-0.03 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_7">
      <origin xyz="-0.06 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_8">
      <origin xyz="-0.09 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_9">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_10">
      <origin xyz="-0.09 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_11">
      <origin xyz="-0.12 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_12">
      <origin xyz="0 0 0.113" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link0_visual_13">
      <origin xyz="0 0 0.083" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link0_collision_0">
      <origin xyz="0.02 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_1">
      <origin xyz="0.01 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_2">
      <origin xyz="0.01 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_3">
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_4">
      <origin xyz="-0.06 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_5">
      <origin xyz="-0.03 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_6">
      <origin xyz="-0.03 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_7">
      <origin xyz="-0.06 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_8">
      <origin xyz="-0.09 -0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_9">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_10">
      <origin xyz="-0.09 0.05 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_11">
      <origin xyz="-0.12 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_12">
      <origin xyz="0 0 0.113" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link0_collision_13">
      <origin xyz="0 0 0.083" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87" drake:acceleration="15.0"/>
  </joint>
  <transmission name="panda_joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor1"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000605721456"/></actuator>
  </transmission>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0 -0.0324958 -0.0675818" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.0180416958283" ixy="0.0" ixz="0.0" iyy="0.0159136071891" iyz="0.0046758424612" izz="0.00620690827127"/>
    </inertial>
    <visual name="panda_link1_visual_0">
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><sphere radius="0.067"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link1_visual_1">
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link1_visual_2">
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link1_visual_3">
      <origin xyz="0 -0.04 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link1_visual_4">
      <origin xyz="0 -0.075 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link1_visual_5">
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link1_collision_0">
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><sphere radius="0.067"/></geometry>
    </collision>
    <collision name="panda_link1_collision_1">
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link1_collision_2">
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link1_collision_3">
      <origin xyz="0 -0.04 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
    <collision name="panda_link1_collision_4">
      <origin xyz="0 -0.075 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry>
    </collision>
    <collision name="panda_link1_collision_5">
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.1750" effort="87" drake:acceleration="7.5"/>
  </joint>
  <transmission name="panda_joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor2"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000605721456"/></actuator>
  </transmission>
  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.06861 0.0322285" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.0182856182281" ixy="0.0" ixz="0.0" iyy="0.00621358421175" iyz="-0.00472844221905" izz="0.0161514346309"/>
    </inertial>
    <visual name="panda_link2_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link2_visual_1">
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link2_visual_2">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link2_visual_3">
      <origin xyz="0 -0.171 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link2_visual_4">
      <origin xyz="0 -0.136 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link2_visual_5">
      <origin xyz="0 -0.07 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link2_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_collision_1">
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link2_collision_2">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link2_collision_3">
      <origin xyz="0 -0.171 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_collision_4">
      <origin xyz="0 -0.136 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
    <collision name="panda_link2_collision_5">
      <origin xyz="0 -0.07 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87" drake:acceleration="10.0"/>
  </joint>
  <transmission name="panda_joint3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor3"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000462474144"/></actuator>
  </transmission>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.0469893 0.0316374 -0.031704" rpy="0 0 0"/>
      <mass value="2.38"/>
      <inertia ixx="0.00771376630908" ixy="-0.00248490625138" ixz="-0.00332147581033" iyy="0.00989108008727" iyz="-0.00217796151484" izz="0.00811723558464"/>
    </inertial>
    <visual name="panda_link3_visual_0">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link3_visual_1">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link3_visual_2">
      <origin xyz="0.0825 0.03 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link3_visual_3">
      <origin xyz="0.0825 0.06 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link3_visual_4">
      <origin xyz="0.04 0.03 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.062"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link3_collision_0">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link3_collision_1">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry>
    </collision>
    <collision name="panda_link3_collision_2">
      <origin xyz="0.0825 0.03 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.063"/></geometry>
    </collision>
    <collision name="panda_link3_collision_3">
      <origin xyz="0.0825 0.06 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link3_collision_4">
      <origin xyz="0.04 0.03 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.062"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.1750" effort="87" drake:acceleration="12.5"/>
  </joint>
  <transmission name="panda_joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor4"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000462474144"/></actuator>
  </transmission>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.0360446 0.0336853 0.031882" rpy="0 0 0"/>
      <mass value="2.38"/>
      <inertia ixx="0.00799663881132" ixy="0.00347095570217" ixz="-0.00241222942995" iyy="0.00825390705278" iyz="0.00235774044121" izz="0.0102515004345"/>
    </inertial>
    <visual name="panda_link4_visual_0">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_1">
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_2">
      <origin xyz="-0.035 0.03 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_3">
      <origin xyz="-0.05 0.04 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_4">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_5">
      <origin xyz="-0.0825 0.064 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link4_visual_6">
      <origin xyz="-0.0825 0.104 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link4_collision_0">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link4_collision_1">
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link4_collision_2">
      <origin xyz="-0.035 0.03 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="panda_link4_collision_3">
      <origin xyz="-0.05 0.04 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link4_collision_4">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link4_collision_5">
      <origin xyz="-0.0825 0.064 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link4_collision_6">
      <origin xyz="-0.0825 0.104 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.610" effort="12" drake:acceleration="15.0"/>
  </joint>
  <transmission name="panda_joint5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor5"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000205544064"/></actuator>
  </transmission>
  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0.0610427 -0.104176" rpy="0 0 0"/>
      <mass value="2.74"/>
      <inertia ixx="0.030371374513" ixy="6.50283587108e-07" ixz="-1.05129179916e-05" iyy="0.0288752887402" iyz="-0.00775653445787" izz="0.00444134056164"/>
    </inertial>
    <visual name="panda_link5_visual_0">
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_1">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_2">
      <origin xyz="0 0.09 -0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.037"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_3">
      <origin xyz="0 0.085 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.037"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_4">
      <origin xyz="0 0.085 -0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_5">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_6">
      <origin xyz="0 0.08 -0.15" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_7">
      <origin xyz="0 0.07 -0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_8">
      <origin xyz="0 0.08 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.052"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_9">
      <origin xyz="0 0.08 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.056"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_10">
      <origin xyz="0 0.05 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link5_visual_11">
      <origin xyz="0 0.07 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.073"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link5_collision_0">
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_collision_1">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_collision_2">
      <origin xyz="0 0.09 -0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.037"/></geometry>
    </collision>
    <collision name="panda_link5_collision_3">
      <origin xyz="0 0.085 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.037"/></geometry>
    </collision>
    <collision name="panda_link5_collision_4">
      <origin xyz="0 0.085 -0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_link5_collision_5">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_link5_collision_6">
      <origin xyz="0 0.08 -0.15" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_link5_collision_7">
      <origin xyz="0 0.07 -0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="panda_link5_collision_8">
      <origin xyz="0 0.08 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.052"/></geometry>
    </collision>
    <collision name="panda_link5_collision_9">
      <origin xyz="0 0.08 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.056"/></geometry>
    </collision>
    <collision name="panda_link5_collision_10">
      <origin xyz="0 0.05 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link5_collision_11">
      <origin xyz="0 0.07 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.073"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.610" effort="12" drake:acceleration="20.0"/>
  </joint>
  <transmission name="panda_joint6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint6"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor6"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000205544064"/></actuator>
  </transmission>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.0510509 0.009108 0.0106343" rpy="0 0 0"/>
      <mass value="1.55"/>
      <inertia ixx="0.00303336450376" ixy="-0.000437276865508" ixz="0.000629257294877" iyy="0.00404479911567" iyz="0.000130472021025" izz="0.00558234286039"/>
    </inertial>
    <visual name="panda_link6_visual_0">
      <origin xyz="0.08 0.03 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.097"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link6_visual_1">
      <origin xyz="0.04 0.01 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link6_visual_2">
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.095"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link6_visual_3">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.061"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <visual name="panda_link6_visual_4">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry><material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
    </visual>
    <collision name="panda_link6_collision_0">
      <origin xyz="0.08 0.03 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.097"/></geometry>
    </collision>
    <collision name="panda_link6_collision_1">
      <origin xyz="0.04 0.01 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link6_collision_2">
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.095"/></geometry>
    </collision>
    <collision name="panda_link6_collision_3">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.061"/></geometry>
    </collision>
    <collision name="panda_link6_collision_4">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.610" effort="12" drake:acceleration="20.0"/>
  </joint>
  <transmission name="panda_joint7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint7"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor7"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0000205544064"/></actuator>
  </transmission>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.0109695 0.0107965 0.0650411" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.000888868887021" ixy="-0.00012239074652" ixz="3.98699829666e-05" iyy="0.000888001373233" iyz="-9.33825115206e-05" izz="0.0007176834609"/>
    </inertial>
    <visual name="panda_link7_visual_0">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.062"/></geometry><material name="dark"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <visual name="panda_link7_visual_1">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry><material name="dark"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision name="panda_link7_collision_0">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.062"/></geometry>
    </collision>
    <collision name="panda_link7_collision_1">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <link name="panda_link8">
    <visual name="panda_link8_visual_0">
      <origin xyz="0.042 0.042 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry><material name="dark"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision name="panda_link8_collision_0">
      <origin xyz="0.042 0.042 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
