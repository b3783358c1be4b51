<?xml version="1.0"?>
<!-- Universal Robots UR5 (6 DoF), written for pickplan from Universal Robots' published DH
     parameters (standard DH: d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915,
     d5 = 0.09465, d6 = 0.0823, alpha1 = pi/2, alpha4 = pi/2, alpha5 = -pi/2) and its joint
     ranges (+-360 deg) and speeds (180 deg/s). base_link is DH frame 0 and tool0 is DH frame
     6 (the tool flange); each link frame i is DH frame i-1 turned by q_i about its z.
     Collision geometry: simple cylinders roughly enclosing each link (no meshes). -->
<robot name="ur5">
  <link name="base_link">
    <collision><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <collision><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.06" length="0.13"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <collision><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
    <collision><origin xyz="-0.2125 0 0.136" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.054" length="0.42"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <collision><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.055" length="0.15"/></geometry></collision>
    <collision><origin xyz="-0.196 0 0.016" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.045" length="0.38"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.045" length="0.12"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.045" length="0.11"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <collision><origin xyz="0 0 0.065"/><geometry><cylinder radius="0.045" length="0.035"/></geometry></collision>
  </link>
  <link name="tool0"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="150"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="150"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="150"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="28"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="28"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
</robot>
