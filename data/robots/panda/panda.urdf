<?xml version="1.0"?>
<!-- Franka Emika Panda (7 DoF) with the Franka Hand, written for pickplan from published
     facts: Franka's kinematics (modified DH, Craig: a = 0 0 0 0.0825 -0.0825 0 0.088,
     d = 0.333 0 0.316 0 0.384 0 0, alpha = 0 -pi/2 pi/2 pi/2 -pi/2 pi/2 pi/2, flange d = 0.107),
     its joint position/velocity/torque limits, the hand mounted at -pi/4 about the flange z,
     80 mm finger stroke, fingers 58.4 mm from the flange. Collision geometry: simple
     cylinders and boxes roughly enclosing each link (no meshes). Link frames equal the DH
     frames, so panda_link8 is the flange and panda_tcp the point between the fingertips. -->
<robot name="panda">
  <link name="panda_link0">
    <collision><origin xyz="-0.04 0 0.07"/><geometry><cylinder radius="0.1" length="0.14"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <collision><origin xyz="0 0 -0.09"/><geometry><cylinder radius="0.075" length="0.26"/></geometry></collision>
  </link>
  <link name="panda_link2">
    <collision><origin xyz="0 -0.155 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.056" length="0.11"/></geometry></collision>
    <collision><origin xyz="0 -0.07 0.035" rpy="-0.8520 0 0"/><geometry><cylinder radius="0.056" length="0.106"/></geometry></collision>
    <collision><origin xyz="0 0.012 0.065"/><geometry><cylinder radius="0.056" length="0.13"/></geometry></collision>
  </link>
  <link name="panda_link3">
    <collision><origin xyz="0.04 0 -0.07"/><geometry><cylinder radius="0.075" length="0.24"/></geometry></collision>
  </link>
  <link name="panda_link4">
    <collision><origin xyz="0.006 -0.01 0.055"/><geometry><cylinder radius="0.056" length="0.112"/></geometry></collision>
    <collision><origin xyz="-0.083 0.075 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.056" length="0.11"/></geometry></collision>
    <collision><origin xyz="-0.03 0.02 0.015"/><geometry><box size="0.1 0.06 0.13"/></geometry></collision>
  </link>
  <link name="panda_link5">
    <collision><origin xyz="0 0.0365 -0.13" rpy="-0.3074 0 0"/><geometry><cylinder radius="0.06" length="0.28"/></geometry></collision>
    <collision><origin xyz="0 0.073 0.02"/><geometry><box size="0.102 0.114 0.064"/></geometry></collision>
  </link>
  <link name="panda_link6">
    <collision><origin xyz="0.045 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.065" length="0.19"/></geometry></collision>
  </link>
  <link name="panda_link7">
    <collision><origin xyz="0 0 0.0795"/><geometry><cylinder radius="0.05" length="0.055"/></geometry></collision>
    <collision><origin xyz="0.058 0.058 0.09"/><geometry><box size="0.046 0.046 0.04"/></geometry></collision>
  </link>
  <link name="panda_link8"/>
  <link name="panda_hand">
    <collision><origin xyz="0 0 0.029"/><geometry><box size="0.063 0.204 0.058"/></geometry></collision>
  </link>
  <link name="panda_leftfinger">
    <collision><origin xyz="0 0.006 0.027"/><geometry><box size="0.02 0.012 0.054"/></geometry></collision>
  </link>
  <link name="panda_rightfinger">
    <collision><origin xyz="0 -0.006 0.027"/><geometry><box size="0.02 0.012 0.054"/></geometry></collision>
  </link>
  <link name="panda_tcp"/>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/><child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/><child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.78539816339744828"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/><child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/><child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>
  <joint name="panda_tcp_joint" type="fixed">
    <parent link="panda_hand"/><child link="panda_tcp"/>
    <origin xyz="0 0 0.1034"/>
  </joint>
</robot>
