<?xml version="1.0"?>
<!--
  Universal Robots UR5, written for this project (not copied from ur_description) from the
  parameters Universal Robots publishes for the UR5 (CB3):
  * kinematics: standard Denavit-Hartenberg d1 = 0.089159, a2 = -0.425, a3 = -0.39225,
    d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m, written as URDF joint frames (the shoulder and
    elbow offsets 0.13585 and -0.1197 m along the rotation axes, which sum with 0.093 to d4);
  * masses 3.7, 8.393, 2.275, 1.219, 1.219, 0.1879 kg from the same publication; each link
    modelled as a solid cylinder (radius and length noted at the link) with its centre of
    mass at the cylinder's middle, since Universal Robots publishes no inertia tensors;
  * limits: +-2 pi rad, 3.15 rad/s, efforts 150 (shoulder and elbow) and 28 N m (wrists).
-->
<robot name="ur5">
  <link name="base_link">
    <visual><geometry><mesh filename="package://ur_description/meshes/ur5/visual/base.dae"/></geometry></visual>
    <inertial><mass value="4.0"/><inertia ixx="0.00443" ixy="0" ixz="0" iyy="0.00443" iyz="0" izz="0.0072"/></inertial>
  </link>
  <!-- r 0.06, l 0.15 -->
  <link name="shoulder_link">
    <visual><geometry><mesh filename="package://ur_description/meshes/ur5/visual/shoulder.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://ur_description/meshes/ur5/collision/shoulder.stl"/></geometry></collision>
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="3.7"/>
      <inertia ixx="0.010268" ixy="0" ixz="0" iyy="0.010268" iyz="0" izz="0.00666"/></inertial>
  </link>
  <!-- r 0.06, l 0.425, along z of the link frame -->
  <link name="upper_arm_link">
    <visual><geometry><mesh filename="package://ur_description/meshes/ur5/visual/upperarm.dae"/></geometry></visual>
    <inertial><origin xyz="0 0 0.2125" rpy="0 0 0"/><mass value="8.393"/>
      <inertia ixx="0.133886" ixy="0" ixz="0" iyy="0.133886" iyz="0" izz="0.0151074"/></inertial>
  </link>
  <!-- r 0.05, l 0.39225 -->
  <link name="forearm_link">
    <visual><geometry><mesh filename="package://ur_description/meshes/ur5/visual/forearm.dae"/></geometry></visual>
    <inertial><origin xyz="0 0 0.196125" rpy="0 0 0"/><mass value="2.275"/>
      <inertia ixx="0.0305912" ixy="0" ixz="0" iyy="0.0305912" iyz="0" izz="0.00284375"/></inertial>
  </link>
  <!-- wrists: r 0.04, l 0.12 (wrist 1 along y, wrist 2 along z) -->
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0.0465 0" rpy="0 0 0"/><mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0009752" iyz="0" izz="0.0019504"/></inertial>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0.0473" rpy="0 0 0"/><mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/></inertial>
  </link>
  <!-- r 0.0375, l 0.0305 -->
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0.0668 0" rpy="0 0 0"/><mass value="0.1879"/>
      <inertia ixx="0.0000806" ixy="0" ixz="0" iyy="0.0001321" iyz="0" izz="0.0000806"/></inertial>
  </link>
  <link name="tool0"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <origin xyz="0 0 0.089159" rpy="0 0 0"/><parent link="base_link"/><child link="shoulder_link"/>
    <axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><parent link="shoulder_link"/><child link="upper_arm_link"/>
    <axis xyz="0 1 0"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><parent link="upper_arm_link"/><child link="forearm_link"/>
    <axis xyz="0 1 0"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.15"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><parent link="forearm_link"/><child link="wrist_1_link"/>
    <axis xyz="0 1 0"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <origin xyz="0 0.093 0" rpy="0 0 0"/><parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <origin xyz="0 0 0.09465" rpy="0 0 0"/><parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <axis xyz="0 1 0"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <joint name="ee_fixed_joint" type="fixed">
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/><parent link="wrist_3_link"/><child link="tool0"/>
  </joint>
</robot>
