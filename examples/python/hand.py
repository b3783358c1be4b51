#!/usr/bin/env python3
"""List the shipped hands and what each one is: degrees of freedom, aperture, friction,
preshapes and the grasp types it was given.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/hand.py
"""
import numpy as np

import pickplan

for name in pickplan.hand_names():
    h = pickplan.Hand(name)
    print(f"{h.name}: {h.dof} dof, opens {h.max_aperture * 1e3:.0f} mm, friction {h.friction}, "
          f"default preshape {h.default_preshape}")
    print(f"  preshapes: {', '.join(h.preshapes)}; grasp types: {', '.join(h.grasp_types) or '-'}")
    print(f"  TCP in the palm: {np.round(h.tcp[:3, 3] * 1e3, 1)} mm")
