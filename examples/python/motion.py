#!/usr/bin/env python3
"""Plan the Panda from one free configuration to another at the table: path, simplified path,
time-optimal trajectory.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/motion.py
"""
import numpy as np

import pickplan

panda = pickplan.Robot("data/robots/panda/panda.urdf", "data/robots/panda/panda.srdf")
scene = "data/scenes/panda_table.yaml"
exact = pickplan.CollisionChecker(panda, scene, kind="fcl")
rng = np.random.default_rng(1)
lo, hi = np.array(panda.lower), np.array(panda.upper)
qs = lo + rng.random((100, panda.dof)) * (hi - lo)
start, goal = qs[~exact.in_collision_batch(qs)][:2]
r = pickplan.plan_motion(panda, start, goal, scene=scene, seed=0)
print(f"{r['status']} in {r['plan_s'] * 1e3:.2f} ms: {len(r['path'])} waypoints, length "
      f"{r['path_length']:.2f} -> {r['simplified_length']:.2f} rad simplified, trajectory "
      f"{r['duration_s']:.2f} s with {len(r['trajectory']['points'])} points")
