<?xml version="1.0"?>
<!-- Parallel-jaw gripper with Robotiq 2F-85 dimensions (published facts: 85 mm stroke,
     22 mm wide pads), the linkage simplified to parallel prismatic pads; box collision
     geometry written for pickplan. z toward the fingertips, fingers move along ±y. -->
<robot name="robotiq_2f85">
  <link name="base">
    <collision><origin xyz="0 0 0.045"/><geometry><box size="0.075 0.14 0.09"/></geometry></collision>
  </link>
  <link name="left_pad">
    <collision><origin xyz="0 0.004 0.027"/><geometry><box size="0.022 0.008 0.054"/></geometry></collision>
  </link>
  <link name="right_pad">
    <collision><origin xyz="0 -0.004 0.027"/><geometry><box size="0.022 0.008 0.054"/></geometry></collision>
  </link>
  <joint name="pad_joint_left" type="prismatic">
    <parent link="base"/><child link="left_pad"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0425" velocity="0.15" effort="235"/>
  </joint>
  <joint name="pad_joint_right" type="prismatic">
    <parent link="base"/><child link="right_pad"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0425" velocity="0.15" effort="235"/>
    <mimic joint="pad_joint_left"/>
  </joint>
</robot>
