<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820 with its drive train, for drake_brake, written from Drake's model:
    RobotLocomotion/models (https://github.com/RobotLocomotion/models), commit
    4723170e1c8ee8bc59c342bb5c491ab8f263f1fb, iiwa_description/urdf/iiwa14_primitive_collision.urdf
    (last changed in fe6543985266eb4b53123c58441a2a57605aa313) and iiwa_description/README.md.
  Licence: BSD-style. The files descend from SalvoVirga/iiwa_stack (SHA 2fa5bd5;
    Copyright (c) 2015, Robert Krug & Todor Stoyanov, AASS Research Center, Orebro University;
    Copyright (c) 2016, Salvatore Virga, Marco Esposito; BSD licence, the models repository's
    iiwa_description/iiwa_stack.LICENSE.txt), modified by Drake's developers under Drake's
    BSD-3-Clause licence (iiwa_description/LICENSE.TXT).

  As in the source file, unchanged: link and joint names, joint origins and axes, every link's
  inertial (mass, centre of mass, inertia), position / velocity / effort limits and
  drake:acceleration, gear ratios and rotor inertias, the viscous joint damping, the tool0 frame
  (here the end-effector frame iiwa_link_ee, on the flange 0.045 m past joint 7's origin).
  - Limits: velocity and effort from KUKA's LBR iiwa brochure (README, "Velocity and Effort Limits
    for IIWA 14"): 320, 320, 176, 176, 110, 40, 40 N m; 85, 85, 100, 75, 130, 135, 135 deg/s.
    Position limits +-170, 120, 170, 120, 170, 120, 175 deg.
  - Gear ratio and rotor inertia: ESTIMATES "based on the specifications of a similar robot,
    i.e. DLR LWR III" (README, "Rotor Inertia and Gear Ratios for IIWA 14"): rho = 160 (joint 5:
    100); I_r = 1.321e-4 kg m^2 (joints 1-5), 4.54e-5 (6-7); reflected rho^2 I_r = 3.382 (1-4),
    1.321 (5), 1.162 (6-7) kg m^2, which Drake adds to M(q)'s diagonal.
  - Viscous joint damping 0.5 N m s/rad on every joint: the source file's value; the README gives
    no origin for it (not an identified figure). At full speed it is at most 1.2 N m.
  Changed or left out, and why:
  - Collision geometry, one cylinder per link, every one holding the source's collision mesh of
    that link (iiwa_description/meshes/iiwa14/collision/link_N.obj, all its vertices): links 0-5
    are the source's cylinders (same axis), their radius and ends grown to the mesh's extent and
    rounded out to the millimetre (by at most 5 mm in radius, 9 mm at an end: the published
    cylinders left up to 8 mm of the meshes outside); links 6 and 7, which the source gives only as
    meshes, are cylinders bounding those meshes (link 6 along its y axis, towards joint 7).
    Cylinders, not meshes or capsules: the project measures robot-obstacle pairs in closed form or
    with coal, and ships no meshes.
  - Visual geometry: the collision cylinders (the source's visual glTF meshes are not shipped).
  - Not kept: the "base" link (iiwa_link_0 is the root, welded to the world by the defaults
    file), iiwa_link_ee_kuka and iiwa_frame_ee (other tool frames), the collision filter group
    (drake_brake filters every robot-robot pair), the <self_collision_checking> capsule and the
    Gazebo elements (not read by Drake), the PositionJointInterface (effort here: the safety layer
    commands torques).
  No Coulomb friction: none is published, and Drake's URDF parser ignores <dynamics friction>.
-->
<robot name="iiwa14_drive" xmlns:drake="http://drake.mit.edu">
  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="-0.1 0 0.07" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
    <visual name="iiwa_link_0_visual_0">
      <origin xyz="-0.015 0 0.0715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.139" length="0.173"/></geometry><material name="grey"><color rgba="0.4 0.4 0.4 1"/></material>
    </visual>
    <collision name="iiwa_link_0_collision_0">
      <origin xyz="-0.015 0 0.0715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.139" length="0.173"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" velocity="1.4835298641951802" effort="320" drake:acceleration="8.57"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_1"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0001321"/></actuator>
  </transmission>
  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="5.76"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.0123"/>
    </inertial>
    <visual name="iiwa_link_1_visual_0">
      <origin xyz="0 -0.014 0.139" rpy="0 0 0"/>
      <geometry><cylinder radius="0.102" length="0.298"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_1_collision_0">
      <origin xyz="0 -0.014 0.139" rpy="0 0 0"/>
      <geometry><cylinder radius="0.102" length="0.298"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.570796326794897 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" velocity="1.4835298641951802" effort="320" drake:acceleration="8.57"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_2"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0001321"/></actuator>
  </transmission>
  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/>
      <mass value="6.35"/>
      <inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.0304"/>
    </inertial>
    <visual name="iiwa_link_2_visual_0">
      <origin xyz="0 0.058 0.035" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.103" length="0.294"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_2_collision_0">
      <origin xyz="0 0.058 0.035" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.103" length="0.294"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.570796326794897 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" velocity="1.7453292519943295" effort="176" drake:acceleration="8.74"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_3"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0001321"/></actuator>
  </transmission>
  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
    <visual name="iiwa_link_3_visual_0">
      <origin xyz="0 0.025 0.137" rpy="0 0 0"/>
      <geometry><cylinder radius="0.094" length="0.294"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_3_collision_0">
      <origin xyz="0 0.025 0.137" rpy="0 0 0"/>
      <geometry><cylinder radius="0.094" length="0.294"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" velocity="1.3089969389957472" effort="176" drake:acceleration="11.36"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_4"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0001321"/></actuator>
  </transmission>
  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0164"/>
    </inertial>
    <visual name="iiwa_link_4_visual_0">
      <origin xyz="0 0.058 0.025" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.093" length="0.254"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_4_collision_0">
      <origin xyz="0 0.058 0.025" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.093" length="0.254"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.570796326794897 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" velocity="2.2689280275926285" effort="110" drake:acceleration="12.23"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_5"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="100"/><drake:rotor_inertia value="0.0001321"/></actuator>
  </transmission>
  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
    <visual name="iiwa_link_5_visual_0">
      <origin xyz="0 0.02867015907 0.1257009858" rpy="-0.3 0 0"/>
      <geometry><cylinder radius="0.075" length="0.299"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_5_collision_0">
      <origin xyz="0 0.02867015907 0.1257009858" rpy="-0.3 0 0"/>
      <geometry><cylinder radius="0.075" length="0.299"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" velocity="2.356194490192345" effort="40" drake:acceleration="15.72"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_6"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_6"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0000454"/></actuator>
  </transmission>
  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 0.0006 0.0004" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/>
    </inertial>
    <visual name="iiwa_link_6_visual_0">
      <origin xyz="0 -0.003 0" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.08" length="0.168"/></geometry><material name="orange"><color rgba="1.0 0.4235 0.0392 1"/></material>
    </visual>
    <collision name="iiwa_link_6_collision_0">
      <origin xyz="0 -0.003 0" rpy="1.570796326794897 0 0"/>
      <geometry><cylinder radius="0.08" length="0.168"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.570796326794897 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" velocity="2.356194490192345" effort="40" drake:acceleration="15.72"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="iiwa_joint_7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_7"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="iiwa_motor_7"><mechanicalReduction>1</mechanicalReduction><drake:gear_ratio value="160"/><drake:rotor_inertia value="0.0000454"/></actuator>
  </transmission>
  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual name="iiwa_link_7_visual_0">
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052" length="0.055"/></geometry><material name="grey"><color rgba="0.4 0.4 0.4 1"/></material>
    </visual>
    <collision name="iiwa_link_7_collision_0">
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052" length="0.055"/></geometry>
    </collision>
  </link>
  <link name="iiwa_link_ee"/>
  <joint name="tool0_joint" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 -1.570796326794897 0"/>
  </joint>
</robot>
