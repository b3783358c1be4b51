# Soft two-finger gripper: wide silicone pads that conform 3 mm to the object, so a pad
# touching a curved surface gives a patch of contacts. Format: docs/hands.md
name: soft_gripper
urdf: soft_gripper.urdf
tcp:
  parent: base
  position: {x: 0, y: 0, z: 0.0725}
  orientation: {x: 0, y: 0, z: 0, w: 1}
approach: [0, 0, 1]
closing:
  - {joint: pad_joint, direction: -1}
preshapes:
  open: {pad_joint: 0.05}
  half: {pad_joint: 0.025}
  closed: {pad_joint: 0.0}
max_aperture: 0.1
contact: {material: silicone, friction: 1.0, model: soft_finger, torsional_friction: 0.005, pad_compliance: 0.003}
grasp_types: [precision_pinch, power_parallel]
