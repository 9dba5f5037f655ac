"""Rigid-body terms: closed form (numba) vs Pinocchio (CRBA + RNEA), the evidence for the
README's choice. Prints the agreement and the per-call and per-sampling-period costs.

    python benchmarks/bench_dynamics.py        (needs `pip install pin`)
"""

import time

import numpy as np
import pinocchio as pin

from flexbase_env import dynamics as dyn
from flexbase_env.maneuver import named_maneuver
from flexbase_env.model import FlexBaseModel

man = named_maneuver("T")  # heaviest payload
fm = FlexBaseModel(payload_mass=man.payload_mass)
cfg = fm.config
model = pin.Model()
parent = 0
placement = pin.SE3.Identity()
for i, lk in enumerate(cfg.links):
    jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i}")
    c = lk.com_fraction * lk.length
    inertia = pin.Inertia(lk.mass, np.array([c, 0, 0]), np.diag([1e-9, 1e-9, lk.inertia]))
    # Inertia about COM: rotational inertia matrix about COM
    model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    if i == 4:
        model.appendBodyToJoint(
            jid,
            pin.Inertia(man.payload_mass, np.array([lk.length, 0, 0]), np.zeros((3, 3))),
            pin.SE3.Identity(),
        )
    placement = pin.SE3(np.eye(3), np.array([lk.length, 0, 0]))
    parent = jid
model.gravity = pin.Motion.Zero()
data = model.createData()
rng = np.random.default_rng(0)
q = rng.uniform(-1, 1, 5)
qd = rng.uniform(-1, 1, 5)
M = pin.crba(model, data, q)
M = np.triu(M) + np.triu(M, 1).T
h = pin.rnea(model, data, q, qd, np.zeros(5))
print(
    "max |M_pin - M|",
    np.abs(M - fm.mass_matrix(q)).max(),
    "rel",
    np.abs(M - fm.mass_matrix(q)).max() / np.abs(M).max(),
)
print(
    "max |h_pin - h|",
    np.abs(h - fm.bias_forces(q, qd)).max(),
    "rel",
    np.abs(h - fm.bias_forces(q, qd)).max() / np.abs(h).max(),
)
n = 20000
t = time.perf_counter()
for _ in range(n):
    pin.crba(model, data, q)
    pin.rnea(model, data, q, qd, np.zeros(5))
el = (time.perf_counter() - t) / n * 1e6
print(f"pinocchio crba+rnea per call from Python: {el:.2f} us")
Mb = np.empty((5, 5))
hb = np.empty(5)
gb = np.empty(5)
dyn.chain_terms(fm.prm, q, qd, Mb, hb, gb)
t = time.perf_counter()
for _ in range(n):
    dyn.chain_terms(fm.prm, q, qd, Mb, hb, gb)
el2 = (time.perf_counter() - t) / n * 1e6
print(f"closed-form chain_terms per call from Python: {el2:.2f} us")


# one RK4 step with 4 substeps via pinocchio in python
def rhs(x, thdd):
    q = x[:5]
    qd = x[5:]
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    hh = pin.rnea(model, data, q, qd, np.zeros(5))
    p = q[:2] - fm.base_nominal
    f = -(fm.D @ qd[:2] + fm.stiffness * p + M[:2, 2:] @ thdd + hh[:2])
    pdd = np.linalg.solve(M[:2, :2], f)
    return np.concatenate([qd, pdd, thdd])


x = np.concatenate([q, qd])
thdd = np.ones(3) * 0.1
t = time.perf_counter()
m = 2000
for _ in range(m):
    hs = 0.0025
    for _ in range(4):
        k1 = rhs(x, thdd)
        k2 = rhs(x + hs / 2 * k1, thdd)
        k3 = rhs(x + hs / 2 * k2, thdd)
        k4 = rhs(x + hs * k3, thdd)
        x = x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
el3 = (time.perf_counter() - t) / m * 1e6
print(f"python RK4 (4 substeps) with pinocchio terms, per sampling period: {el3:.1f} us")
x2 = np.concatenate([q, qd])
dyn.integrate(fm.prm, x2, thdd, 0.01, 4)
t = time.perf_counter()
for _ in range(m * 10):
    dyn.integrate(fm.prm, x2, thdd, 0.01, 4)
el4 = (time.perf_counter() - t) / (m * 10) * 1e6
print(f"compiled RK4 (4 substeps) closed form, per sampling period: {el4:.2f} us")
