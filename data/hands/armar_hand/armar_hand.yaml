# Five-finger hand in the spirit of the ARMAR-III hand: 8 independent joints; the outer
# phalanges of each finger follow their driving joint (mimic), ring and little finger share
# one joint. Preshapes for the five grasp types of the taxonomy. Format: docs/hands.md
name: armar_hand
urdf: armar_hand.urdf
tcp:                       # z = palm normal (approach); y = toward the fingertips
  parent: palm
  position: {x: 0.01, y: 0.0, z: 0.04}
  orientation: {x: 0, y: 0, z: 0, w: 1}
approach: [0, 0, 1]
closing:
  - {joint: thumb_prox, direction: 1}
  - {joint: thumb_dist, direction: 1, ratio: 0.8}
  - {joint: index_prox, direction: 1}
  - {joint: index_dist, direction: 1, ratio: 0.8}
  - {joint: middle_prox, direction: 1}
  - {joint: middle_dist, direction: 1, ratio: 0.8}
  - {joint: ring_little, direction: 1}
preshapes:
  open: {thumb_rot: 0, thumb_prox: 0, thumb_dist: 0, index_prox: 0, index_dist: 0, middle_prox: 0, middle_dist: 0, ring_little: 0}
  power_spherical:
    joints: {thumb_rot: 1.2, thumb_prox: 0, thumb_dist: 0, index_prox: 0, index_dist: 0, middle_prox: 0, middle_dist: 0, ring_little: 0}
    grip: power
    type: power_spherical
  power_cylindrical:
    joints: {thumb_rot: 1.5708, thumb_prox: 0, thumb_dist: 0, index_prox: 0, index_dist: 0, middle_prox: 0, middle_dist: 0, ring_little: 0}
    grip: power
    type: power_cylindrical
  hook:                    # fingers curl, the thumb stays in the palm plane
    joints: {thumb_rot: 0, thumb_prox: 0, thumb_dist: 0, index_prox: 0, index_dist: 0, middle_prox: 0, middle_dist: 0, ring_little: 0}
    close: [index_prox, index_dist, middle_prox, middle_dist, ring_little]
    grip: power
    type: hook
  precision_pinch:         # thumb tip against index tip
    joints: {thumb_rot: 1.5708, thumb_prox: 0, thumb_dist: 0, index_prox: 0.6, index_dist: 0.6, middle_prox: 0, middle_dist: 0, ring_little: 0}
    close: [thumb_prox, thumb_dist, index_prox, index_dist]
    grip: precision
    type: precision_pinch
  precision_tripod:        # thumb, index and middle tips
    joints: {thumb_rot: 1.5708, thumb_prox: 0, thumb_dist: 0, index_prox: 0.6, index_dist: 0.6, middle_prox: 0.6, middle_dist: 0.6, ring_little: 0}
    close: [thumb_prox, thumb_dist, index_prox, index_dist, middle_prox, middle_dist]
    grip: precision
    type: precision_tripod
default_preshape: power_cylindrical   # when no --preshape is given: finds grasps far sooner than open
max_aperture: 0.12
contact: {material: rubber, friction: 0.6, model: soft_finger, torsional_friction: 0.003}
grasp_types: [power_spherical, power_cylindrical, hook, precision_pinch, precision_tripod]
