<?xml version="1.0"?>
<!--
  Franka Emika Panda with its hand and fingers, written for this project (not copied from
  franka_description) from published parameters:
  * kinematics: the joint frames of Franka's documentation (modified Denavit-Hartenberg:
    d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = -0.0825, d5 = 0.384, a7 = 0.088, flange
    d = 0.107 m), joint limits, velocity and effort limits from the same documentation;
  * link inertia: the identified values of C. Gaz, M. Cognetti, A. Oliva, P. Robuffo
    Giordano and A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With
    Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019
    (Table: masses, centres of mass, inertias about the centre of mass in the link frames);
  * hand and fingers: the masses Franka publishes for the Franka Hand (0.73 kg, fingers
    0.015 kg), modelled as boxes; the TCP 0.1034 m beyond the flange along the hand's z.
  Meshes are named as vendor packages name them; this project never reads them.
-->
<robot name="panda">
  <link name="panda_link0">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link0.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://franka_description/meshes/collision/link0.stl"/></geometry></collision>
    <inertial><origin xyz="-0.041 0 0.05" rpy="0 0 0"/><mass value="2.9"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.012"/></inertial>
  </link>
  <link name="panda_link1">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link1.dae"/></geometry></visual>
    <inertial><origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/><mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/></inertial>
  </link>
  <link name="panda_link2">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link2.dae"/></geometry></visual>
    <inertial><origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/><mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/></inertial>
  </link>
  <link name="panda_link3">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link3.dae"/></geometry></visual>
    <inertial><origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/><mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/></inertial>
  </link>
  <link name="panda_link4">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link4.dae"/></geometry></visual>
    <inertial><origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/><mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/></inertial>
  </link>
  <link name="panda_link5">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link5.dae"/></geometry></visual>
    <inertial><origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/><mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/></inertial>
  </link>
  <link name="panda_link6">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link6.dae"/></geometry></visual>
    <inertial><origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/><mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/></inertial>
  </link>
  <link name="panda_link7">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/link7.dae"/></geometry></visual>
    <inertial><origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/><mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/></inertial>
  </link>
  <link name="panda_link8"/>
  <link name="panda_hand">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/hand.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.06 0.2 0.08"/></geometry></collision>
    <inertial><origin xyz="-0.01 0 0.03" rpy="0 0 0"/><mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/></inertial>
  </link>
  <link name="panda_leftfinger">
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/finger.dae"/></geometry></visual>
    <inertial><origin xyz="0 0.01 0.02" rpy="0 0 0"/><mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/></inertial>
  </link>
  <link name="panda_rightfinger">
    <visual><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/><geometry><mesh filename="package://franka_description/meshes/visual/finger.dae"/></geometry></visual>
    <inertial><origin xyz="0 -0.01 0.02" rpy="0 0 0"/><mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/></inertial>
  </link>
  <link name="panda_hand_tcp"/>

  <joint name="panda_joint1" type="revolute">
    <origin xyz="0 0 0.333" rpy="0 0 0"/><parent link="panda_link0"/><child link="panda_link1"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><parent link="panda_link1"/><child link="panda_link2"/>
    <axis xyz="0 0 1"/><limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><parent link="panda_link2"/><child link="panda_link3"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><parent link="panda_link3"/><child link="panda_link4"/>
    <axis xyz="0 0 1"/><limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><parent link="panda_link4"/><child link="panda_link5"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><parent link="panda_link5"/><child link="panda_link6"/>
    <axis xyz="0 0 1"/><limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><parent link="panda_link6"/><child link="panda_link7"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/><parent link="panda_link7"/><child link="panda_link8"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/><parent link="panda_link8"/><child link="panda_hand"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/><parent link="panda_hand"/><child link="panda_leftfinger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="100" velocity="0.2"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/><parent link="panda_hand"/><child link="panda_rightfinger"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="100" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <origin xyz="0 0 0.1034" rpy="0 0 0"/><parent link="panda_hand"/><child link="panda_hand_tcp"/>
  </joint>

  <transmission name="panda_tran_1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="panda_motor_1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
