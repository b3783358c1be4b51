#!/usr/bin/env python3
"""Close the Franka hand on the bracket at a pose and score the grasp; then plan 100 grasps.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/grasp.py
"""
import numpy as np

import pickplan

bracket, _ = pickplan.load_mesh("data/objects/bracket.stl")
franka = pickplan.Hand("franka_hand")
pose = np.eye(4)
pose[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach along -z of the object, fingers along y
pose[:3, 3] = [0.002, 0.015, 0.0]
g = pickplan.evaluate_grasp(bracket, franka, pose)
print(f"{franka.name} on the bracket: {len(g['contacts'])} contacts, force closure "
      f"{g['force_closure']}, epsilon {g['epsilon']:.4f}")
for c in g["contacts"]:
    print(f"  {c['link']:>12} at {np.round(np.array(c['point_m']) * 1e3, 2)} mm")

plan = pickplan.plan_grasps(pickplan.GraspObject(bracket), franka, "medial-grid", n=100, seed=0)
print(f"medial-grid: {plan['distinct_fc']} distinct force-closure grasps from {plan['candidates']} "
      f"candidates in {plan['time_s']:.2f} s; best epsilon {plan['grasps'][0]['epsilon']:.4f}")
