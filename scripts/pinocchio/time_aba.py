#!/usr/bin/env python3
"""Times Pinocchio's ABA, RNEA and CRBA on robots/a1.urdf from Python (for comparison with
robot_model's benches/dynamics.rs). Each call includes the Python binding overhead, so the
empty-call baseline (pin.neutral on a tiny model is not comparable) is measured too.

    .venv/bin/python scripts/pinocchio/time_aba.py
"""

import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
model = pin.buildModelFromUrdf(str(ROOT / "robots" / "a1.urdf"), pin.JointModelFreeFlyer())
data = model.createData()
rng = np.random.default_rng(0)
q = pin.neutral(model)
q[7:] = np.tile([0.0, 0.9, -1.8], 4) + rng.uniform(-0.3, 0.3, 12)
v = rng.uniform(-1, 1, model.nv)
tau = rng.uniform(-20, 20, model.nv)
a = rng.uniform(-5, 5, model.nv)

n = 200_000
for name, fn in [
    ("aba", lambda: pin.aba(model, data, q, v, tau)),
    ("rnea", lambda: pin.rnea(model, data, q, v, a)),
    ("crba", lambda: pin.crba(model, data, q)),
    ("binding overhead (pin.neutral)", lambda: pin.neutral(model)),
]:
    best = min(timeit.repeat(fn, number=n, repeat=5)) / n
    print(f"pinocchio {pin.__version__} {name:<32} {best * 1e6:7.3f} us/call (best of 5 x {n})")
