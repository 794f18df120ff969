"""Writes the scipy fixtures that tests/scipy_fixtures.rs checks the CPU engine against.

Run from the project root: python3 tests/data/make_scipy_fixtures.py (scipy 1.17.1 made the
committed files). The values are scipy's, computed here independently of quatflux.
"""
import itertools
import warnings

import numpy as np
from scipy.spatial.transform import Rotation as R

rng = np.random.default_rng(20261213)
SEQS = [
    "".join(p)
    for case in (str.upper, str.lower)
    for p in itertools.product("xyz", repeat=3)
    if p[0] != p[1] and p[1] != p[2]
    for p in [tuple(case(c) for c in p)]
]
assert len(SEQS) == 24


def uniform_quats(n):
    q = rng.standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def fmt(xs):
    return ",".join(repr(float(x)) for x in xs)


special = np.array(
    [
        [0, 0, 0, 1],
        [1, 0, 0, 0],
        [0, 1, 0, 0],
        [0, 0, 1, 0],
        [0, 0, 0, -1],
        [np.sqrt(0.5), 0, 0, np.sqrt(0.5)],
        [0, np.sqrt(0.5), 0, -np.sqrt(0.5)],
        [0.5, 0.5, 0.5, 0.5],
        [0.5, 0.5, -0.5, 0.5],
    ]
)

with open("tests/data/scipy_euler_from_quat.csv", "w") as f:
    f.write("seq,qx,qy,qz,qw,a0,a1,a2,locked\n")
    for seq in SEQS:
        rows = list(uniform_quats(40)) + list(special)
        # Gimbal lock: a middle angle of exactly 0 / ±90° (Tait–Bryan) or 0 / 180° (proper Euler).
        proper = seq[0].lower() == seq[2].lower()
        for mid in ([0.0, np.pi] if proper else [np.pi / 2, -np.pi / 2]):
            for a, c in [(0.3, -1.1), (2.5, 0.7), (-3.0, 3.0)]:
                rows.append(R.from_euler(seq, [a, mid, c]).as_quat())
        for q in rows:
            with warnings.catch_warnings(record=True) as w:
                warnings.simplefilter("always")
                angles = R.from_quat(q).as_euler(seq)
            locked = int(any("Gimbal lock" in str(x.message) for x in w))
            f.write(f"{seq},{fmt(R.from_quat(q).as_quat(canonical=False))},{fmt(angles)},{locked}\n")

with open("tests/data/scipy_quat_from_euler.csv", "w") as f:
    f.write("seq,a0,a1,a2,qx,qy,qz,qw\n")
    for seq in SEQS:
        for angles in rng.uniform(-np.pi, np.pi, (20, 3)):
            f.write(f"{seq},{fmt(angles)},{fmt(R.from_euler(seq, angles).as_quat())}\n")

with open("tests/data/scipy_rotvec.csv", "w") as f:
    f.write("qx,qy,qz,qw,rx,ry,rz\n")
    qs = list(uniform_quats(60)) + list(special)
    for angle in [1e-8, 1e-5, 1e-3, 2e-3, np.pi - 1e-9, np.pi]:
        axis = rng.standard_normal(3)
        qs.append(R.from_rotvec(axis / np.linalg.norm(axis) * angle).as_quat())
    for q in qs:
        r = R.from_quat(q)
        f.write(f"{fmt(r.as_quat(canonical=False))},{fmt(r.as_rotvec())}\n")

with open("tests/data/scipy_matrix_projection.csv", "w") as f:
    f.write("m00,m01,m02,m10,m11,m12,m20,m21,m22,qx,qy,qz,qw\n")
    for q in uniform_quats(40):
        m = R.from_quat(q).as_matrix() + rng.normal(0, 0.05, (3, 3))
        if np.linalg.det(m) <= 0:
            continue
        f.write(f"{fmt(m.reshape(9))},{fmt(R.from_matrix(m).as_quat())}\n")
print("wrote tests/data/scipy_*.csv")
