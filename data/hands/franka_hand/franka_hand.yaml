# Franka Hand-like parallel jaw. Format: docs/hands.md
name: franka_hand
urdf: franka_hand.urdf
tcp:                       # z = approach, y = closing; origin between the fingertips
  parent: hand
  position: {x: 0, y: 0, z: 0.1034}
  orientation: {x: 0, y: 0, z: 0, w: 1}
approach: [0, 0, 1]
closing:
  - {joint: finger_joint1, direction: -1}   # closing decreases the finger opening
preshapes:
  open: {finger_joint1: 0.04}
  half: {finger_joint1: 0.02}
  closed: {finger_joint1: 0.0}
max_aperture: 0.08
contact: {material: plastic, friction: 0.5, model: soft_finger, torsional_friction: 0.004}
grasp_types: [precision_pinch, power_parallel]
mount:                     # on the Franka Panda (data/robots/panda): for MoveIt exports
  parent_link: panda_link8 # the flange; panda_hand_joint turns the hand -45° about z
  pose: {position: {x: 0, y: 0, z: 0}, orientation: {x: 0, y: 0, z: 0.3826834323650898, w: 0.9238795325112867}}
  joints: {finger_joint1: panda_finger_joint1, finger_joint2: panda_finger_joint2}
