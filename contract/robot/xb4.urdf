<?xml version="1.0"?>
<!--
  XB4-like 6-DoF arm: the nominal CAD model of the hardware-in-the-loop emulator.

  Kinematics: the published XB4 zero-pose joint table (see docs/arm.md) (facts). Every joint origin has
  rpy = 0, so at q = 0 all link frames are parallel to the base frame and each joint origin
  xyz is the difference of consecutive joint positions of that table.
  Limits: hil/arm.py (position, velocity; effort = peak joint torque = motor rated torque
  x gear ratio x 3). Friction and damping live in hil/arm.py, not here (zero below).
  Inertial data: [choice] plausible values for an IRB 120-sized arm (about 25 kg), each
  from one simple homogeneous solid fitted to the link, inertia about the COM in axes
  parallel to the link frame (rpy = 0). See docs/arm.md.
  Sign convention: J2 and J3 turn about +y, so positive J2 leans the upper arm forward
  (toward +x) and positive J3 tips the forearm down (closes the elbow).
-->
<robot name="xb4">
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="grey"><color rgba="0.45 0.45 0.48 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <!-- Base pedestal (J1 motor and gear inside): solid cylinder r = 0.09 m, length 0.176 m along z, 6.0 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0 0 0.088" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.027638" ixy="0" ixz="0" iyy="0.027638" iyz="0" izz="0.0243"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.088" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.176"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.176" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="308.61" velocity="5.41052068118"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link1">
    <!-- Shoulder housing (J2 motor and gear): solid box 0.17 x 0.15 x 0.2 m (x, y, z), 5.0 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0.015 -0.015 0.09" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0260416667" ixy="0" ixz="0" iyy="0.0287083333" iyz="0" izz="0.0214166667"/>
    </inertial>
    <visual>
      <origin xyz="0.015 -0.015 0.09" rpy="0 0 0"/>
      <geometry><box size="0.17 0.15 0.2"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.04 -0.0465 0.1535" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.46607657168" upper="2.26892802759" effort="308.61" velocity="4.18879020479"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link2">
    <!-- Upper arm, J2 to J3: solid box 0.09 x 0.08 x 0.36 m (x, y, z), 6.0 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0 0.0465 0.1375" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.068" ixy="0" ixz="0" iyy="0.06885" iyz="0" izz="0.00725"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0465 0.1375" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.36"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.0973 0.275" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.28121899375" upper="0.872664625997" effort="155.52" velocity="5.41052068118"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link3">
    <!-- Elbow housing (J3 gear, J4 motor behind the elbow): solid box 0.22 x 0.12 x 0.13 m (x, y, z), 4.0 kg, centred at the COM. -->
    <inertial>
      <origin xyz="-0.06 -0.0508 0.0155" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0104333333" ixy="0" ixz="0" iyy="0.0217666667" iyz="0" izz="0.0209333333"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 -0.0508 0.0155" rpy="0 0 0"/>
      <geometry><box size="0.22 0.12 0.13"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="-0.1633 -0.0508 0.025" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="69.94272" velocity="4.36332312999"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link4">
    <!-- Forearm tube, elbow to wrist fork (J5/J6 motors inside): solid cylinder r = 0.045 m, length 0.26 m along x, 2.5 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0.3133 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00253125" ixy="0" ixz="0" iyy="0.0153489583" iyz="0" izz="0.0153489583"/>
    </inertial>
    <visual>
      <origin xyz="0.3133 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.26"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.4433 -0.03235 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.04203522483" upper="2.04203522483" effort="77.76" velocity="5.14872129338"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link5">
    <!-- Wrist body on the J5 axis, centred on the J6 axis: solid cylinder r = 0.04 m, length 0.09 m along y, 1.2 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0.015 0.03235 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00129" ixy="0" ixz="0" iyy="0.00096" iyz="0" izz="0.00129"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0.03235 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.063 0.03235 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="24" velocity="8.72664625997"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="link6">
    <!-- Flange disc, J6 to the flange face: solid cylinder r = 0.04 m, length 0.015 m along x, 0.3 kg, centred at the COM. -->
    <inertial>
      <origin xyz="0.0075 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.000125625" iyz="0" izz="0.000125625"/>
    </inertial>
    <visual>
      <origin xyz="0.0075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.015"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Tool flange face, at (0.398, 0, 0.6295) in the base frame at q = 0. Massless:
       the explicit zero inertial keeps PyBullet from giving it its default 1 kg. -->
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
