#!/usr/bin/env python3
"""Forward kinematics and batched collision checks of the Panda at a table.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/collision.py
"""
import numpy as np

import pickplan

panda = pickplan.Robot("data/robots/panda/panda.urdf", "data/robots/panda/panda.srdf")
print(panda.name, panda.dof, "joints:", ", ".join(panda.joint_names))
print("flange at zero:", panda.link_pose(np.zeros(panda.dof), "panda_link8")[:3, 3])
checker = pickplan.CollisionChecker(panda, "data/scenes/panda_table.yaml")
rng = np.random.default_rng(0)
lo, hi = np.array(panda.lower), np.array(panda.upper)
qs = lo + rng.random((10000, panda.dof)) * (hi - lo)
colliding = checker.in_collision_batch(qs)
print(f"{colliding.sum()} of {len(qs)} random configurations collide with the table or the arm")
