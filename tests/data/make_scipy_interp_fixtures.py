"""Writes the scipy fixtures that tests/scipy_interp.rs checks slerp, mean and align against.

Run from the project root: /tmp/pyenv/bin/python tests/data/make_scipy_interp_fixtures.py
(scipy 1.17.1 made the committed files). The values are scipy's, computed here independently
of quatflux. Files (CSV, a header, one case or group label per row):
- scipy_slerp_keys.csv   case,t,qx,qy,qz,qw        the key rotations of each case
- scipy_slerp_at.csv     case,t,qx,qy,qz,qw        Slerp(keys)(t), scipy's own quaternion
- scipy_mean_in.csv      group,weight,qx,qy,qz,qw  (weight -1: the group is unweighted)
- scipy_mean_out.csv     group,qx,qy,qz,qw         Rotation.mean of each group
- scipy_align_in.csv     group,weight,ax,ay,az,bx,by,bz   (weight -1: unweighted; inf allowed)
- scipy_align_out.csv    group,qx,qy,qz,qw,rssd    Rotation.align_vectors(a, b, weights)
"""
import warnings

import numpy as np
import scipy
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

rng = np.random.default_rng(20261215)


def fmt(xs):
    return ",".join(repr(float(x)) for x in xs)


def uniform_quats(n):
    q = rng.standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


# --- slerp ---------------------------------------------------------------------------------
slerp_cases = []
# Random keys at uneven times, queried at random times, at every key, and at both ends.
t = np.cumsum(rng.uniform(0.01, 1.0, 20))
keys = uniform_quats(20) * rng.uniform(0.5, 2.0, (20, 1))  # not unit: scipy normalizes
at = np.concatenate([rng.uniform(t[0], t[-1], 300), t, [t[0], t[-1]]])
slerp_cases.append((t, keys, at))
# A key and its negation (the same rotation), then a key more than 90° away given with w < 0:
# the relative rotation is taken on its shorter arc.
q0 = R.from_rotvec([0.2, -0.1, 0.3]).as_quat()
q1 = -R.from_rotvec([0.2, -0.1, 0.3]).as_quat()
q2 = -R.from_rotvec([2.9, 0.4, -0.2]).as_quat()
q3 = R.from_rotvec([-1.0, 2.5, 0.5]).as_quat()
slerp_cases.append(
    (np.array([0.0, 1.0, 2.5, 4.0]), np.array([q0, q1, q2, q3]), np.linspace(0.0, 4.0, 81))
)
# Two keys about 179.9° apart, and integer-like epoch times.
slerp_cases.append(
    (
        np.array([1.7e9, 1.7e9 + 2.0]),
        np.array([[0, 0, 0, 1.0], R.from_rotvec([0, 0, np.pi - 1e-3]).as_quat()]),
        np.linspace(1.7e9, 1.7e9 + 2.0, 17),
    )
)
with open("tests/data/scipy_slerp_keys.csv", "w") as fk, open(
    "tests/data/scipy_slerp_at.csv", "w"
) as fa:
    fk.write("case,t,qx,qy,qz,qw\n")
    fa.write("case,t,qx,qy,qz,qw\n")
    for c, (t, keys, at) in enumerate(slerp_cases):
        for ti, q in zip(t, keys):
            fk.write(f"{c},{fmt([ti])},{fmt(q)}\n")
        out = Slerp(t, R.from_quat(keys))(at).as_quat(canonical=False)
        for ti, q in zip(at, out):
            fa.write(f"{c},{fmt([ti])},{fmt(q)}\n")

# --- mean ----------------------------------------------------------------------------------
mean_groups = []
mean_groups.append((uniform_quats(1), None))  # one row
q = uniform_quats(1)[0]
mean_groups.append((np.array([q, -q]), None))  # antipodal: the same rotation
mean_groups.append((uniform_quats(5), rng.uniform(0.1, 3.0, 5)))
centre = R.from_rotvec([0.3, 1.0, -0.4])
cluster = (centre * R.from_rotvec(rng.normal(0, 0.2, (100, 3)))).as_quat()
cluster[::3] *= -1  # signs mixed: the chordal mean does not care
mean_groups.append((cluster, None))
mean_groups.append((uniform_quats(30) * 3.0, rng.uniform(0.0, 1.0, 30)))
mean_groups.append((np.array([[0, 0, 0, 1.0], [0, 0, 0, 1.0], q]), np.array([1.0, 0.0, 2.0])))
labels = [7, -2, 0, 3, 12, 5]  # written unsorted: the output is in ascending label order
with open("tests/data/scipy_mean_in.csv", "w") as fi, open(
    "tests/data/scipy_mean_out.csv", "w"
) as fo:
    fi.write("group,weight,qx,qy,qz,qw\n")
    fo.write("group,qx,qy,qz,qw\n")
    for label, (quats, w) in zip(labels, mean_groups):
        for i, qi in enumerate(quats):
            fi.write(f"{label},{fmt([-1.0 if w is None else w[i]])},{fmt(qi)}\n")
    for label, (quats, w) in sorted(zip(labels, mean_groups), key=lambda x: x[0]):
        m = R.from_quat(quats).mean(weights=w).as_quat(canonical=True)
        fo.write(f"{label},{fmt(m)}\n")

# --- align ---------------------------------------------------------------------------------
align_groups = []
truth = R.from_rotvec([0.4, -1.2, 0.8])
b = rng.standard_normal((12, 3))
a = truth.apply(b) + rng.normal(0, 0.05, (12, 3))
align_groups.append((a, b, None))  # Kabsch, noisy
align_groups.append((a[:7], b[:7], rng.uniform(0.2, 4.0, 7)))  # weighted
align_groups.append((np.array([[1.0, 2.0, -0.5]]), np.array([[-0.3, 0.2, 0.9]]), None))  # one pair
align_groups.append((np.array([[0.0, 0.0, 2.0]]), np.array([[0.0, 0.0, -1.0]]), None))  # antiparallel
align_groups.append((np.array([[0.3, 0.1, 0.9]]), np.array([[0.3, 0.1, 0.9 + 1e-9]]), None))  # tiny angle
align_groups.append((a[:2], b[:2], None))  # two pairs
w = np.array([np.inf, 1.0, 2.0, 0.5])
align_groups.append((a[3:7], b[3:7], w))  # primary vector (infinite weight)
w = np.array([1.0, np.inf])
align_groups.append((a[8:10], b[8:10], w))  # primary second, one secondary (align-constrain)
r180 = R.from_rotvec([0, np.pi, 0])
b5 = rng.standard_normal((5, 3))
align_groups.append((r180.apply(b5), b5, None))  # a 180° rotation, exact fit
align_groups.append((np.array([[0.5, -0.5, 1.0]]), np.array([[1.0, 0.0, 0.0]]), np.array([3.0])))
labels = [4, 1, 9, 2, 11, 0, 6, 3, 8, 10]
with open("tests/data/scipy_align_in.csv", "w") as fi, open(
    "tests/data/scipy_align_out.csv", "w"
) as fo:
    fi.write("group,weight,ax,ay,az,bx,by,bz\n")
    fo.write("group,qx,qy,qz,qw,rssd\n")
    for label, (a, b, w) in zip(labels, align_groups):
        for i in range(len(a)):
            fi.write(f"{label},{fmt([-1.0 if w is None else w[i]])},{fmt(a[i])},{fmt(b[i])}\n")
    for label, (a, b, w) in sorted(zip(labels, align_groups), key=lambda x: x[0]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rot, rssd = R.align_vectors(a, b, weights=w)
        fo.write(f"{label},{fmt(rot.as_quat(canonical=False))},{fmt([rssd])}\n")

print("scipy", scipy.__version__)
