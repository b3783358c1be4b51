#!/usr/bin/env python3
"""Plan grasps into a grasp database, plan again (found, not repeated), query the best ones
and export them as moveit_msgs/Grasp JSON.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/database.py [DB]

DB: a SQLite file (default: a temporary one) or a postgresql:// URL (docs/database.md).
"""
import os
import sys
import tempfile

import pickplan

db = sys.argv[1] if len(sys.argv) > 1 else os.path.join(tempfile.mkdtemp(), "grasps.db")
bracket, _ = pickplan.load_mesh("data/objects/bracket.stl", unit="mm")
franka = pickplan.Hand("franka_hand")
for attempt in (1, 2):
    r = pickplan.plan_grasps(bracket, franka, "antipodal", n=20, seed=7, db=db,
                             object_name="bracket", source_path="data/objects/bracket.stl", unit="mm")
    print(f"plan {attempt}: run {r['run_id']} {r['run_state']}, {len(r['grasps'])} grasps")
database = pickplan.GraspDatabase(db)
for g in database.grasps(object="bracket", fc_only=True, limit=3):
    print(f"  grasp {g['id']}: epsilon {g['epsilon']:.4f}, {len(g['contacts'])} contacts")
out = pickplan.export_grasps(database, format="json", object="bracket", limit=5)
print(f"exported {out['count']} grasps as moveit_msgs/Grasp JSON ({len(out['text'])} bytes)")
