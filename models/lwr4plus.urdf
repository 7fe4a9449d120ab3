<?xml version="1.0"?>
<!--
  KUKA LWR 4+ (kinematics shared with the DLR LWR-III of the thesis), for drake_brake.

  Kinematics: standard DH with a = 0, d = (0.3105, 0, 0.40, 0, 0.39, 0, 0.078) m, written as joint
  origins along z (zero configuration = arm straight up), axes z, -y, z, +y, z, -y, z; offsets split
  as in kuka-isir rtt_lwr lwr_description/urdf/lwr.urdf.xacro (commit da09857, 2016).
    G. Gaz, F. Flacco, A. De Luca, "Identifying the dynamic model used by the KUKA LWR: a reverse
    engineering approach", ICRA 2014; P. Corke, Robotics Toolbox mdl_LWR; CentroEPiaggio kuka-lwr.
  Inertias: CAD export of kuka-isir rtt_lwr (commit da09857), about the CoM, axes parallel to the
    joint frame; ixy, ixz < 4e-5 dropped. Total arm mass 12.4 kg. (Not the later 10x/1000x-scaled
    commit, and not the Gaz 2016 identified set, which has non-physical tensors.)
  Limits: KUKA LWR 4+ data sheet: position +-170/120 deg, velocity 110/110/128/128/204/184/184 deg/s,
    torque 176/176/100/100/100/38/38 N m. One <transmission> per joint gives each joint an actuator,
    so the effort limits reach the MultibodyPlant.
  Geometry: cylinders and spheres (no meshes), visual = collision, sized to the LWR's ~0.12 m links.
  Frames: lwr_link_i sits on joint i; lwr_flange is the tool flange (0.078 m past joint 6).
  The data sheet's figures and these sources, in one place: docs/lwr_model.md.
-->
<robot name="lwr4plus">
  <link name="lwr_link_0">
    <inertial>
      <origin xyz="-0.0006 0 0.0482" rpy="0 0 0"/>
      <mass value="1.2103"/>
      <inertia ixx="0.002626" ixy="0" ixz="0" iyy="0.002807" iyz="0" izz="0.00307"/>
    </inertial>
    <visual name="lwr_link_0_visual_0">
      <origin xyz="0 0 0.051" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.102"/></geometry><material name="c0"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision name="lwr_link_0_collision_0">
      <origin xyz="0 0 0.051" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.102"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_1">
    <inertial>
      <origin xyz="0 0.0233 0.1181" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.015608" ixy="0" ixz="0" iyy="0.015347" iyz="0.003192" izz="0.004407"/>
    </inertial>
    <visual name="lwr_link_1_visual_0">
      <origin xyz="0 0 0.11425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1885"/></geometry><material name="c1"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <visual name="lwr_link_1_visual_1">
      <origin xyz="0 0 0.2085" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry><material name="c1"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <collision name="lwr_link_1_collision_0">
      <origin xyz="0 0 0.11425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1885"/></geometry>
    </collision>
    <collision name="lwr_link_1_collision_1">
      <origin xyz="0 0 0.2085" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_2">
    <inertial>
      <origin xyz="0 -0.0327 0.0737" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.014235" ixy="0" ixz="0" iyy="0.014132" iyz="0.002281" izz="0.004248"/>
    </inertial>
    <visual name="lwr_link_2_visual_0">
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1915"/></geometry><material name="c2"><color rgba="0.78 0.78 0.80 1"/></material>
    </visual>
    <collision name="lwr_link_2_collision_0">
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1915"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_3">
    <inertial>
      <origin xyz="0 -0.0233 0.1182" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.015348" iyz="-0.003192" izz="0.004407"/>
    </inertial>
    <visual name="lwr_link_3_visual_0">
      <origin xyz="0 0 0.11425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1885"/></geometry><material name="c3"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <visual name="lwr_link_3_visual_1">
      <origin xyz="0 0 0.2085" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry><material name="c3"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <collision name="lwr_link_3_collision_0">
      <origin xyz="0 0 0.11425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1885"/></geometry>
    </collision>
    <collision name="lwr_link_3_collision_1">
      <origin xyz="0 0 0.2085" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_4">
    <inertial>
      <origin xyz="0 0.0327 0.0737" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.014234" ixy="0" ixz="0" iyy="0.014132" iyz="-0.002281" izz="0.004248"/>
    </inertial>
    <visual name="lwr_link_4_visual_0">
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1915"/></geometry><material name="c4"><color rgba="0.78 0.78 0.80 1"/></material>
    </visual>
    <collision name="lwr_link_4_collision_0">
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.1915"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_5">
    <inertial>
      <origin xyz="0 0.0208 0.0862" rpy="0 0 0"/>
      <mass value="1.6006"/>
      <inertia ixx="0.008808" ixy="0" ixz="0" iyy="0.008135" iyz="0.002614" izz="0.003597"/>
    </inertial>
    <visual name="lwr_link_5_visual_0">
      <origin xyz="0 0 0.10925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.056" length="0.1785"/></geometry><material name="c5"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <visual name="lwr_link_5_visual_1">
      <origin xyz="0 0 0.1985" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry><material name="c5"><color rgba="0.96 0.47 0.0 1"/></material>
    </visual>
    <collision name="lwr_link_5_collision_0">
      <origin xyz="0 0 0.10925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.056" length="0.1785"/></geometry>
    </collision>
    <collision name="lwr_link_5_collision_1">
      <origin xyz="0 0 0.1985" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_6">
    <inertial>
      <origin xyz="0 -0.0045 -0.003" rpy="0 0 0"/>
      <mass value="1.493"/>
      <inertia ixx="0.002985" ixy="0" ixz="0" iyy="0.002998" iyz="-2.5e-05" izz="0.003236"/>
    </inertial>
    <visual name="lwr_link_6_visual_0">
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.075"/></geometry><material name="c6"><color rgba="0.78 0.78 0.80 1"/></material>
    </visual>
    <collision name="lwr_link_6_collision_0">
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.075"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_7">
    <inertial>
      <origin xyz="0 0 -0.0158" rpy="0 0 0"/>
      <mass value="0.1087"/>
      <inertia ixx="4.18e-05" ixy="0" ixz="0" iyy="4.18e-05" iyz="0" izz="7.01e-05"/>
    </inertial>
    <visual name="lwr_link_7_visual_0">
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry><material name="c7"><color rgba="0.25 0.25 0.27 1"/></material>
    </visual>
    <collision name="lwr_link_7_collision_0">
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a1" type="revolute">
    <parent link="lwr_link_0"/>
    <child link="lwr_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" velocity="1.9198621772" effort="176"/>
  </joint>
  <transmission name="lwr_a1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a2" type="revolute">
    <parent link="lwr_link_1"/>
    <child link="lwr_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" velocity="1.9198621772" effort="176"/>
  </joint>
  <transmission name="lwr_a2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a3" type="revolute">
    <parent link="lwr_link_2"/>
    <child link="lwr_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" velocity="2.2340214426" effort="100"/>
  </joint>
  <transmission name="lwr_a3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a3_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a4" type="revolute">
    <parent link="lwr_link_3"/>
    <child link="lwr_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" velocity="2.2340214426" effort="100"/>
  </joint>
  <transmission name="lwr_a4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a4_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a5" type="revolute">
    <parent link="lwr_link_4"/>
    <child link="lwr_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" velocity="3.5604716741" effort="100"/>
  </joint>
  <transmission name="lwr_a5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a5_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a6" type="revolute">
    <parent link="lwr_link_5"/>
    <child link="lwr_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" velocity="3.2114058237" effort="38"/>
  </joint>
  <transmission name="lwr_a6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a6"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a6_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <joint name="lwr_a7" type="revolute">
    <parent link="lwr_link_6"/>
    <child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" velocity="3.2114058237" effort="38"/>
  </joint>
  <transmission name="lwr_a7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lwr_a7"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="lwr_a7_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <link name="lwr_flange"/>
  <joint name="lwr_flange_joint" type="fixed">
    <parent link="lwr_link_7"/>
    <child link="lwr_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
