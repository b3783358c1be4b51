# Robotiq 2F-85-like parallel jaw (linkage simplified to parallel pads). Format: docs/hands.md
name: robotiq_2f85
urdf: robotiq_2f85.urdf
tcp:
  parent: base
  position: {x: 0, y: 0, z: 0.145}
approach: [0, 0, 1]
closing:
  - {joint: pad_joint_left, direction: -1}
preshapes:
  open: {pad_joint_left: 0.0425}
  closed: {pad_joint_left: 0.0}
max_aperture: 0.085
contact: {material: silicone, friction: 0.8, model: soft_finger, torsional_friction: 0.005}
grasp_types: [precision_pinch, power_parallel]
