"""Makes the NPY fixtures of tests/cli/formats.rs with NumPy (and the expected rotations with scipy),
so that the reader is checked against files NumPy itself wrote. Run from the repository root:
    python3 tests/data/make_npy_fixtures.py
"""
import io
import numpy as np
from scipy.spatial.transform import Rotation

rng = np.random.default_rng(20261213)
out = "tests/data/npy/"


def save(name, a):
    np.save(out + name, np.ascontiguousarray(a))


q = rng.normal(size=(5, 4))
q /= np.linalg.norm(q, axis=1, keepdims=True)
v = rng.normal(size=(5, 3)) * 10
save("quats_f64.npy", q)
save("vectors_f32.npy", v.astype(np.float32))
save("vectors_f64.npy", v)
save("quats_f32.npy", q.astype(np.float32))
save("rotated_f64.npy", Rotation.from_quat(q).apply(v))
save("quat_single_f64.npy", q[0])
save("rotated_single_f64.npy", Rotation.from_quat(q[0]).apply(v))
m = Rotation.from_quat(q[:2]).as_matrix()
save("matrices_f64.npy", m)
chain = rng.normal(size=(3, 2, 4)).astype(np.float32)
save("chain_f32.npy", chain)
total = Rotation.from_quat(chain[:, 1].astype(np.float64)) * Rotation.from_quat(chain[:, 0].astype(np.float64))
save("chain_expected_f64.npy", total.as_quat())
save("vectors_big_endian.npy", v.astype(">f8"))
np.save(out + "vectors_fortran.npy", np.asfortranarray(v))
save("vectors_int32.npy", (v * 100).astype(np.int32))
obj = np.empty(2, dtype=object)
obj[0], obj[1] = [1.0, 2.0, 3.0], "not numbers"
np.save(out + "object.npy", obj, allow_pickle=True)
with open(out + "vectors_v2.npy", "wb") as f:
    np.lib.format.write_array(f, v, version=(2, 0))
