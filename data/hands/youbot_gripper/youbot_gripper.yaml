# KUKA youBot rigid parallel gripper (2 x 11.5 mm stroke). Format: docs/hands.md
name: youbot_gripper
urdf: youbot_gripper.urdf
tcp:                       # z = approach, y = closing; between the fingertips
  parent: palm
  position: {x: 0, y: 0, z: 0.07}
  orientation: {x: 0, y: 0, z: 0, w: 1}
approach: [0, 0, 1]
closing:
  - {joint: finger_joint_l, direction: -1}
preshapes:
  open: {finger_joint_l: 0.0115}
  half: {finger_joint_l: 0.006}
  closed: {finger_joint_l: 0.0}
max_aperture: 0.0394
contact: {material: plastic, friction: 0.5, model: soft_finger, torsional_friction: 0.002}
grasp_types: [precision_pinch, power_parallel]
mount:                     # on the KUKA youBot arm (data/robots/youbot): for MoveIt exports
  parent_link: arm_link_5  # the palm sits 30 mm along the flange's z axis
  pose: {position: {x: 0, y: 0, z: -0.03}}
  joints: {finger_joint_l: gripper_finger_joint_l, finger_joint_r: gripper_finger_joint_r}
