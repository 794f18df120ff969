"""scipy's figures for the `interp` criterion bench, on the same data sizes: Slerp of 10^6 sorted
query times over 1,000 keys, Rotation.mean of 10^6 rows in groups of 10 (one batched call, axis=1)
and of all rows at once, and Rotation.align_vectors per group of 10 pairs (a loop: it takes one
problem per call; timed over 10^4 groups and scaled to 10^5).

Run from the project root: /tmp/pyenv/bin/python benches/interp_scipy.py (prints elements/s).
"""
import time

import numpy as np
import scipy
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

N = 1_000_000
GROUP = 10
rng = np.random.default_rng(13)


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def report(name, seconds, elements):
    print(f"{name:32s} {seconds * 1e3:10.2f} ms  {elements / seconds / 1e6:8.2f} Melem/s")


print("scipy", scipy.__version__)
keys = R.random(1000, random_state=1)
times = np.arange(1000) * 0.01
at = np.linspace(0, times[-1], N)
s = Slerp(times, keys)
report("slerp (Slerp.__call__)", best(lambda: s(at)), N)

q = R.random(N, random_state=2).as_quat()
grouped = R.from_quat(q.reshape(N // GROUP, GROUP, 4))
report("mean_groups (mean axis=1)", best(lambda: grouped.mean(axis=1)), N)
whole = R.from_quat(q)
report("mean_one_group", best(lambda: whole.mean()), N)

groups = 10_000
b = rng.standard_normal((groups, GROUP, 3))
truth = R.random(groups, random_state=3)
a = np.stack([truth[g].apply(b[g]) for g in range(groups)]) + 0.01 * rng.standard_normal(b.shape)


def align_all():
    for g in range(groups):
        R.align_vectors(a[g], b[g])


seconds = best(align_all, repeat=1) * (N // GROUP) / groups
report("align_groups (loop, scaled)", seconds, N)
