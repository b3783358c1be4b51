#!/usr/bin/env python3
"""Plan the Panda across the table (the shipped request): path, simplified path,
time-optimal trajectory.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/motion.py
"""
import numpy as np

import pickplan

panda = pickplan.Robot("data/robots/panda/panda.urdf", "data/robots/panda/panda.srdf")
scene = "data/scenes/panda_table.yaml"
# The shipped request's start and goal (data/scenes/panda_table_request.yaml): reach across the table.
start = np.array([-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04])
goal = np.array([0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04])
r = pickplan.plan_motion(panda, start, goal, scene=scene, seed=0)
print(f"{r['status']} in {r['plan_s'] * 1e3:.2f} ms: {len(r['path'])} waypoints, length "
      f"{r['path_length']:.2f} -> {r['simplified_length']:.2f} rad simplified, trajectory "
      f"{r['duration_s']:.2f} s with {len(r['trajectory']['points'])} points")
