"""Writes the VQF fixtures of tests/vqf.rs: BROAD inputs and the `vqf` package's online outputs.

Needs numpy, h5py and the `vqf` package (pip install vqf h5py); the tests then need neither.
Run from the repository root: python tests/data/make_vqf_fixtures.py

Each fixture is one float64 NPY array of shape (N, 21), one row per sample:
  ts (the sample time, s, repeated), gx gy gz (rad/s), ax ay az (m/s^2), mx my mz (uT),
  the package's 9D quaternion w x y z, its 6D quaternion w x y z, its bias bx by bz (rad/s).
Chosen to keep them small (about 3 MB each) yet cover every part of the filter:
  broad07_head.npy   trial 07 (fast rotation), its first 20,000 samples at the full 285.7 Hz
                     (rest and motion bias estimation, the first magnetic reference at 42 s);
  broad30_dec3.npy   trial 30 (a magnet near the sensor), every 3rd sample of the whole trial
                     at 95.2 Hz (the disturbances at 56 s, 85 s and 127 s are detected and
                     rejected).
  broad03_params.npy trial 03 (slow rotation), its first 6,000 samples, run with other sample
                     times and parameters: VQF(ts, 2 ts, 3 ts, tauAcc=1.5, tauMag=5,
                     magCurrentTau=0, biasSigmaInit=1, restThGyr=3, magNormTh=0.2) (ts: its
                     column 0, the gyro's).
Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial
Orientation Estimation", Data 6(7), 2021, CC BY 4.0 (data/broad/).
"""

import h5py
import numpy as np
import vqf

CASES = [
    ("broad07_head", "07_undisturbed_fast_rotation_B", slice(0, 20000)),
    ("broad30_dec3", "30_disturbed_stationary_magnet_C", slice(None, None, 3)),
]

PARAMS = dict(tauAcc=1.5, tauMag=5.0, magCurrentTau=0.0, biasSigmaInit=1.0, restThGyr=3.0,
              magNormTh=0.2)
CASES.append(("broad03_params", "03_undisturbed_slow_rotation_C", slice(0, 6000)))

for name, trial, window in CASES:
    with h5py.File(f"data/broad/{trial}.hdf5") as f:
        step = window.step or 1
        ts = step / float(f.attrs["sampling_rate"])
        gyr, acc, mag = (np.ascontiguousarray(f[k][window], dtype=np.float64)
                         for k in ("imu_gyr", "imu_acc", "imu_mag"))
    if name == "broad03_params":
        out = vqf.VQF(ts, 2 * ts, 3 * ts, **PARAMS).updateBatch(gyr, acc, mag)
    else:
        out = vqf.VQF(ts).updateBatch(gyr, acc, mag)
    rows = np.hstack([np.full((len(gyr), 1), ts), gyr, acc, mag,
                      out["quat9D"], out["quat6D"], out["bias"]])
    np.save(f"tests/data/vqf/{name}.npy", rows)
    print(name, rows.shape, "final bias deg/s", np.degrees(out["bias"][-1]).round(4))
