# A demo scene for the shipped Panda (data/robots/panda): a table in front of the arm with a
# box standing on it, which a reach from the right side of the table to the left must pass
# over or around. MoveIt PlanningScene YAML (only world.collision_objects is read), metres.
name: panda_table
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [0.6, 1.2, 0.04]
      primitive_poses:
        - position: [0.6, 0.0, 0.0]
          orientation: [0, 0, 0, 1]
    - id: crate
      primitives:
        - type: box
          dimensions: [0.2, 0.08, 0.3]
      primitive_poses:
        - position: [0.6, 0.0, 0.17]
          orientation: [0, 0, 0, 1]
