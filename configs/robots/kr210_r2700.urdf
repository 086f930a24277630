<?xml version="1.0"?>
<!--
  KUKA-like heavy-payload 6-axis arm for fcctl (a "KR 210 R2700-class" robot, not KUKA's model).

  Kinematic numbers from KUKA's public data sheet of the KR 210 R2700 prime (KR QUANTEC prime
  series, "Technical data" / working-envelope drawing): A2 is 330 mm in front of A1 and 675 mm
  above the base, link arm A2-A3 1150 mm, arm offset A3-A4 115 mm, A3 to wrist point A5 1220 mm,
  wrist point to mounting flange 215 mm (reach 330 + 1150 + 1220 ≈ 2700 mm, the "R2700").
  Joint velocity limits are the data sheet's (A1 105, A2 101, A3 107, A4 136, A5 129, A6 206 °/s).

  Masses add up to the data sheet's ~1070 kg; inertias are those of simple solids (boxes and
  cylinders of the link's outer dimensions) about each link's centre of mass. They are plausible,
  not measured: fcctl needs the right order of magnitude for the servo and the reaction of the
  heavy tool, not a calibrated robot.

  Conventions: base z up, x forward. At q = 0 the link arm points up, the arm forward (+x), and
  the flange normal (the flange frame's z, REP-199 "tool0") points forward. With A5 = +90° the
  flange faces down, so that the tool hangs under it as in the paper's Fig. 1.
-->
<robot name="kr210_r2700_like">
  <material name="arm_orange"><color rgba="0.96 0.45 0.05 1"/></material>
  <material name="drive_grey"><color rgba="0.25 0.25 0.27 1"/></material>
  <material name="flange_steel"><color rgba="0.70 0.72 0.75 1"/></material>

  <link name="base">
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.40" length="0.35"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.90 0.90 0.04"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="300"/>
      <inertia ixx="19.06" ixy="0" ixz="0" iyy="19.06" iyz="0" izz="32.0"/>
    </inertial>
  </link>

  <!-- A1: rotating column, about the vertical axis -->
  <joint name="a1" type="revolute">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2289" upper="3.2289" effort="12000" velocity="1.8326"/>
  </joint>
  <link name="link_1">
    <visual>
      <origin xyz="0 0 0.50" rpy="0 0 0"/>
      <geometry><cylinder radius="0.34" length="0.30"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0.20 0 0.62" rpy="0 0 0"/>
      <geometry><box size="0.50 0.52 0.30"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0.330 0 0.675" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.22" length="0.60"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <inertial>
      <origin xyz="0.12 0 0.45" rpy="0 0 0"/>
      <mass value="320"/>
      <inertia ixx="16.47" ixy="0" ixz="0" iyy="16.47" iyz="0" izz="19.60"/>
    </inertial>
  </link>

  <!-- A2: link arm; 330 mm forward, 675 mm up -->
  <joint name="a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.330 0 0.675" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217" upper="1.9199" effort="16000" velocity="1.7628"/>
  </joint>
  <link name="link_2">
    <visual>
      <origin xyz="0 0 0.575" rpy="0 0 0"/>
      <geometry><box size="0.26 0.30 1.15"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 1.150" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.20" length="0.40"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.575" rpy="0 0 0"/>
      <mass value="190"/>
      <inertia ixx="28.70" ixy="0" ixz="0" iyy="27.75" iyz="0" izz="2.93"/>
    </inertial>
  </link>

  <!-- A3: arm; 1150 mm up the link arm -->
  <joint name="a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 1.150" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.6180" effort="9000" velocity="1.8675"/>
  </joint>
  <link name="link_3">
    <visual>
      <origin xyz="0.16 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.60 0.40 0.36"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0.50 0 0.115" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.16" length="0.14"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <inertial>
      <origin xyz="0.15 0 0.10" rpy="0 0 0"/>
      <mass value="180"/>
      <inertia ixx="4.80" ixy="0" ixz="0" iyy="9.75" iyz="0" izz="9.75"/>
    </inertial>
  </link>

  <!-- A4: arm roll; the arm axis runs 115 mm above A3 -->
  <joint name="a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.500 0 0.115" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.1087" upper="6.1087" effort="1500" velocity="2.3736"/>
  </joint>
  <link name="link_4">
    <visual>
      <origin xyz="0.30 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.13" length="0.56"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0.64 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.30 0.16"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.42" ixy="0" ixz="0" iyy="1.47" iyz="0" izz="1.47"/>
    </inertial>
  </link>

  <!-- A5: wrist bend; the wrist point lies 1220 mm in front of A3 -->
  <joint name="a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.720 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.1817" upper="2.1817" effort="1500" velocity="2.2515"/>
  </joint>
  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.10" length="0.30"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0.07 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="0.10"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="25"/>
      <inertia ixx="0.137" ixy="0" ixz="0" iyy="0.180" iyz="0" izz="0.137"/>
    </inertial>
  </link>

  <!-- A6: flange rotation -->
  <joint name="a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.150 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.1087" upper="6.1087" effort="800" velocity="3.5954"/>
  </joint>
  <link name="link_6">
    <visual>
      <origin xyz="0.0325 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.08" length="0.065"/></geometry>
      <material name="drive_grey"/>
    </visual>
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.020" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.011"/>
    </inertial>
  </link>

  <!-- Mounting flange, 215 mm from the wrist point; z out of the flange (REP-199 tool0) -->
  <joint name="a6_flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0.065 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="flange">
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0875" length="0.01"/></geometry>
      <material name="flange_steel"/>
    </visual>
  </link>
</robot>
