<?xml version="1.0"?>
<!-- Parallel-jaw gripper with Franka Hand dimensions (published facts: 80 mm stroke, 40 mm per
     finger, TCP 103.4 mm from the flange), simple box collision geometry written for pickplan.
     Frame: z from the flange toward the fingertips, fingers move along ±y. -->
<robot name="franka_hand">
  <link name="hand">
    <collision><origin xyz="0 0 0.029"/><geometry><box size="0.063 0.204 0.058"/></geometry></collision>
  </link>
  <link name="left_finger">
    <collision><origin xyz="0 0.006 0.027"/><geometry><box size="0.02 0.012 0.054"/></geometry></collision>
  </link>
  <link name="right_finger">
    <collision><origin xyz="0 -0.006 0.027"/><geometry><box size="0.02 0.012 0.054"/></geometry></collision>
  </link>
  <joint name="finger_joint1" type="prismatic">
    <parent link="hand"/><child link="left_finger"/>
    <origin xyz="0 0 0.0584"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
  </joint>
  <joint name="finger_joint2" type="prismatic">
    <parent link="hand"/><child link="right_finger"/>
    <origin xyz="0 0 0.0584"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
    <mimic joint="finger_joint1"/>
  </joint>
</robot>
