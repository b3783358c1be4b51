#!/usr/bin/env python3
"""Plan 100 grasps on the bracket and write the viewer's page (object, hand ghosts coloured by
epsilon) to OUT/view/, to open from a file manager; then the Panda at a configuration by the
table to OUT/view-panda/.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/view.py [OUT]
"""
import os
import sys

import numpy as np

import pickplan

bracket, _ = pickplan.load_mesh("data/objects/bracket.stl")
franka = pickplan.Hand("franka_hand")
plan = pickplan.plan_grasps(bracket, franka, "antipodal", n=100, seed=0)
folder = sys.argv[1] if len(sys.argv) > 1 else "."
out = pickplan.export_view(os.path.join(folder, "view"), bracket, "bracket", hand=franka, grasps=plan["grasps"])
print(f"{len(plan['grasps'])} grasps: open {out['index_html']} ({out['bytes']} bytes of GLB)")

panda = pickplan.Robot("data/robots/panda/panda.urdf", "data/robots/panda/panda.srdf")
q = np.array([0, -0.78, 0, -2.36, 0, 1.57, 0.78, 0.04])
out = pickplan.export_view(os.path.join(folder, "view-panda"), robot=panda, q=q, scene="data/scenes/panda_table.yaml")
print(f"the Panda by the table: open {out['index_html']}")
