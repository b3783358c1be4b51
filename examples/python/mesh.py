#!/usr/bin/env python3
"""Load a mesh, report what is wrong with it, sample its surface and cast rays at it.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/mesh.py data/objects/bracket.stl
"""
import sys

import numpy as np

import pickplan

mesh, load = pickplan.load_mesh(sys.argv[1] if len(sys.argv) > 1 else "data/objects/bracket.stl")
info = pickplan.mesh_info(mesh)
print(f"{load['file']}: {info['triangles']} triangles, read as {load['unit']}"
      f"{' (guessed)' if load['unit_guessed'] else ''}, solid: {info['solid']}, "
      f"volume {info['volume_m3']} m^3")
for issue in info["issues"]:
    print("  issue:", issue)
points, normals, _ = pickplan.sample_surface(mesh, 1000, seed=0)
t, hit = pickplan.RayCaster(mesh).intersect(points + 0.01 * normals, -normals)
print(f"1000 surface samples; rays back from 10 mm outside hit at {np.median(t) * 1e3:.3f} mm (median)")
