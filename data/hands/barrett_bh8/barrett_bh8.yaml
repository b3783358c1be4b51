# Barrett BH8-282-like 3-finger hand. Format: docs/hands.md
# Fingers 1 and 2 spread together (f2_spread mimics f1_spread); each finger's distal joint is
# driven with its proximal one at 1/3 of the rate and keeps closing after the proximal link
# stops (the BarrettHand's breakaway clutch, as GraspIt's auto-grasp models it).
name: barrett_bh8
urdf: barrett_bh8.urdf
tcp:                       # z = approach (palm normal), y = from finger 3 toward fingers 1-2
  parent: palm
  position: {x: 0, y: 0, z: 0.13}
  orientation: {x: 0, y: 0, z: 0, w: 1}
approach: [0, 0, 1]
closing:
  - {joint: f1_prox, direction: 1}
  - {joint: f1_dist, direction: 1, ratio: 0.333333}
  - {joint: f2_prox, direction: 1}
  - {joint: f2_dist, direction: 1, ratio: 0.333333}
  - {joint: f3_prox, direction: 1}
  - {joint: f3_dist, direction: 1, ratio: 0.333333}
preshapes:
  open: {f1_spread: 0, f1_prox: 0, f1_dist: 0, f2_prox: 0, f2_dist: 0, f3_prox: 0, f3_dist: 0}
  wide: {f1_spread: 0, f1_prox: -0.3, f1_dist: 0, f2_prox: -0.3, f2_dist: 0, f3_prox: -0.3, f3_dist: 0}
  power_cylindrical:
    joints: {f1_spread: 0, f1_prox: -0.3, f1_dist: 0, f2_prox: -0.3, f2_dist: 0, f3_prox: -0.3, f3_dist: 0}
    grip: power
    type: power_cylindrical
  power_spherical:
    joints: {f1_spread: 1.0472, f1_prox: -0.3, f1_dist: 0, f2_prox: -0.3, f2_dist: 0, f3_prox: -0.3, f3_dist: 0}
    grip: power
    type: power_spherical
  precision_tripod:
    joints: {f1_spread: 1.0472, f1_prox: 0.3, f1_dist: 0, f2_prox: 0.3, f2_dist: 0, f3_prox: 0.3, f3_dist: 0}
    grip: precision
    type: precision_tripod
  precision_pinch:        # fingers 1 and 2 face each other; finger 3 stays open
    joints: {f1_spread: 1.5708, f1_prox: 0.2, f1_dist: 0, f2_prox: 0.2, f2_dist: 0, f3_prox: -0.3, f3_dist: 0}
    close: [f1_prox, f1_dist, f2_prox, f2_dist]
    grip: precision
    type: precision_pinch
default_preshape: power_cylindrical   # when no --preshape is given: finds grasps far sooner than open
max_aperture: 0.18
contact: {material: rubber, friction: 0.5, model: soft_finger, torsional_friction: 0.003}
grasp_types: [power_cylindrical, power_spherical, precision_tripod, precision_pinch]
