# A motion request for panda_table.yaml: from the hand over the right half of the table to the
# left half (MoveIt MotionPlanRequest YAML: joint start state, joint goal constraints).
group_name: arm
allowed_planning_time: 1.0
start_state:
  joint_state:
    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7, panda_finger_joint1]
    position: [-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04]
goal_constraints:
  - joint_constraints:
      - {joint_name: panda_joint1, position: 0.6}
      - {joint_name: panda_joint2, position: 0.3}
      - {joint_name: panda_joint3, position: 0.0}
      - {joint_name: panda_joint4, position: -2.0}
      - {joint_name: panda_joint5, position: 0.0}
      - {joint_name: panda_joint6, position: 2.3}
      - {joint_name: panda_joint7, position: 0.785}
