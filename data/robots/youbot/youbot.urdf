<?xml version="1.0"?>
<!-- KUKA youBot arm (5 DoF) with its 2-finger parallel gripper, written for pickplan from the
     published youBot arm facts: link offsets 24 mm / 96 mm (arm base to joint 1), 33 mm / 19 mm
     (joint 1 to joint 2), 155 mm (joint 2 to 3), 135 mm (joint 3 to 4), 130 mm (joint 4 to 5),
     joint ranges A1 +-169 deg, A2 -65..+90 deg, A3 -151..+146 deg, A4 +-102.5 deg,
     A5 +-167.5 deg, joint speed 90 deg/s, gripper stroke 2 x 11.5 mm. Zero is the "candle"
     pose (arm straight up); KUKA's driver angles are these plus the offsets
     169, 65, -146, 102.5, 167.5 deg. Joints 2-4 turn about parallel axes, so the arm reaches
     a pose only when the gripper axis lies in the vertical plane through joint 1.
     Collision geometry: boxes and cylinders roughly enclosing each link (no meshes). -->
<robot name="youbot">
  <link name="arm_link_0">
    <collision><origin xyz="0.01 0 0.035"/><geometry><box size="0.17 0.14 0.07"/></geometry></collision>
  </link>
  <link name="arm_link_1">
    <collision><origin xyz="0.01 0 0.005"/><geometry><cylinder radius="0.06" length="0.07"/></geometry></collision>
  </link>
  <link name="arm_link_2">
    <collision><origin xyz="0 0 0.0775"/><geometry><box size="0.06 0.08 0.2"/></geometry></collision>
  </link>
  <link name="arm_link_3">
    <collision><origin xyz="0 0 0.0675"/><geometry><box size="0.05 0.07 0.17"/></geometry></collision>
  </link>
  <link name="arm_link_4">
    <collision><origin xyz="0 0 0.06"/><geometry><box size="0.05 0.07 0.14"/></geometry></collision>
  </link>
  <link name="arm_link_5">
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.03" length="0.03"/></geometry></collision>
  </link>
  <link name="gripper_palm_link">
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.04 0.09 0.04"/></geometry></collision>
  </link>
  <link name="gripper_finger_link_l">
    <collision><origin xyz="0 0.005 0.025"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision>
  </link>
  <link name="gripper_finger_link_r">
    <collision><origin xyz="0 -0.005 0.025"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision>
  </link>
  <link name="gripper_tcp"/>

  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096"/><axis xyz="0 0 1"/>
    <limit lower="-2.949606435870417" upper="2.949606435870417" velocity="1.5707963267948966" effort="9.5"/>
  </joint>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019"/><axis xyz="0 1 0"/>
    <limit lower="-1.1344640137963142" upper="1.5707963267948966" velocity="1.5707963267948966" effort="9.5"/>
  </joint>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155"/><axis xyz="0 1 0"/>
    <limit lower="-2.6354471705114375" upper="2.548180707911721" velocity="1.5707963267948966" effort="6"/>
  </joint>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135"/><axis xyz="0 1 0"/>
    <limit lower="-1.7889624832941877" upper="1.7889624832941877" velocity="1.5707963267948966" effort="2"/>
  </joint>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.13"/><axis xyz="0 0 1"/>
    <limit lower="-2.923426497090502" upper="2.923426497090502" velocity="1.5707963267948966" effort="1"/>
  </joint>
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/><child link="gripper_palm_link"/>
    <origin xyz="0 0 0.03"/>
  </joint>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_l"/>
    <origin xyz="0 0.0082 0.04"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0115" velocity="0.1" effort="1"/>
  </joint>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_r"/>
    <origin xyz="0 -0.0082 0.04"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0115" velocity="0.1" effort="1"/>
    <mimic joint="gripper_finger_joint_l"/>
  </joint>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_palm_link"/><child link="gripper_tcp"/>
    <origin xyz="0 0 0.07"/>
  </joint>
</robot>
