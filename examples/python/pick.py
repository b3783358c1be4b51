#!/usr/bin/env python3
"""Plan a pick in the shipped Panda scenario (grasp, reach, motion) and verify it in physics.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/pick.py [SCENARIO]
"""
import sys

import pickplan

scenario = sys.argv[1] if len(sys.argv) > 1 else "data/scenarios/panda_table_pick.yaml"
r = pickplan.pick(scenario, seed=2, budget_s=20)
print(f"{r['status']}: {r['message']}")
if "grasp" in r:
    print(f"grasp rank {r['grasp']['rank']}, epsilon {r['grasp']['epsilon']:.4f}")
if "simulation" in r:
    print(f"simulation: success {r['simulation']['success']}")
print(f"approach: {len(r['approach']['points'])} points, lift: {len(r['lift']['points'])} points")
