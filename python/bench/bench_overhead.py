#!/usr/bin/env python3
"""Cost of calling pickplan from Python: 10,000 Panda configurations checked as one batch, and
one configuration per call, each against the same work timed inside C++ in this process.

    PYTHONPATH=build/release/python /usr/bin/python3 python/bench/bench_overhead.py
"""
import pathlib
import sys
import time

import numpy as np

import pickplan

SRC = pathlib.Path(__file__).resolve().parents[2]


def best(f, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    panda = pickplan.Robot(str(SRC / "data/robots/panda/panda.urdf"), str(SRC / "data/robots/panda/panda.srdf"))
    checker = pickplan.CollisionChecker(panda, str(SRC / "data/scenes/panda_table.yaml"))
    rng = np.random.default_rng(0)
    lo, hi = np.array(panda.lower), np.array(panda.upper)
    qs = lo + rng.random((10000, panda.dof)) * (hi - lo)
    native = checker.native_batch_seconds(qs, repeats=20)
    py_batch = best(lambda: checker.in_collision_batch(qs), 20)
    print(f"batch of 10,000: C++ {native * 1e3:.3f} ms, Python {py_batch * 1e3:.3f} ms, "
          f"overhead {100 * (py_batch / native - 1):+.1f} % (floor <= 5 %)")
    few = qs[:5000]
    native_one = checker.native_single_seconds(few, repeats=5)
    py_one = best(lambda: [checker.in_collision(q) for q in few], 5) / len(few)
    print(f"one configuration per call: C++ {native_one * 1e6:.3f} us, Python {py_one * 1e6:.3f} us, "
          f"overhead {(py_one - native_one) * 1e6:.3f} us per call (floor <= 2 us)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
