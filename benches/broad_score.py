"""The BROAD benchmark's score for `quatflux imu` with Madgwick, Mahony and VQF (docs/accuracy.md).

Converts the shipped trials (data/broad/*.hdf5) to CSV logs, runs the command on each with each
filter, and scores the orientation as the benchmark does: e = q_est * inv(q_opt) (earth frame);
total 2*acos(|e_w|), heading 2*atan(|e_z/e_w|), inclination 2*acos(sqrt(e_w^2 + e_z^2)), each the
RMS over the samples marked `movement` (NaN reference samples ignored), in degrees.
Madgwick and Mahony start, as in the benchmark, from the first accelerometer and magnetometer
sample; VQF starts at the identity, as the `vqf` package does. If the `vqf` package is installed,
its own online output is scored beside ours.

Needs numpy and h5py. Usage, from the repository root:
    cargo build --release && python benches/broad_score.py [--bin target/release/quatflux]
    python benches/broad_score.py --csv-only DIR     # just write the CSV logs (t,gx..mz)
Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial
Orientation Estimation", Data 6(7), 2021, CC BY 4.0.
"""

import argparse
import glob
import os
import subprocess
import tempfile

import h5py
import numpy as np


def qmul(a, b):
    """Hamilton product of (N, 4) w,x,y,z arrays."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=1)


def score(q_est, q_opt, movement):
    """Total, heading and inclination RMSE (degrees) over the movement phase; wxyz inputs."""
    e = qmul(q_est, q_opt * np.array([1, -1, -1, -1]))
    ew, ez = np.abs(e[:, 0]), e[:, 3]
    total = 2 * np.arccos(np.clip(ew, 0, 1))
    heading = 2 * np.arctan(np.abs(ez / ew))
    incl = 2 * np.arccos(np.clip(np.sqrt(ew ** 2 + ez ** 2), 0, 1))
    keep = movement & ~np.isnan(total)
    return [float(np.degrees(np.sqrt(np.mean(x[keep] ** 2)))) for x in (total, heading, incl)]


def initial_enu(acc, mag):
    """The benchmark's start: z along the accelerometer, x along the field's horizontal part
    (north-west-up), turned into ENU; as x,y,z,w."""
    z = acc / np.linalg.norm(acc)
    x = mag - np.dot(mag, z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.stack([x, y, z], axis=0)  # sensor -> NWU: the NWU axes are its rows
    r = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ r  # NWU -> ENU: 90 deg about z
    w = np.sqrt(max(0.0, 1 + np.trace(r))) / 2
    q = np.array([(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
                  (r[1, 0] - r[0, 1]) / (4 * w), w])
    return q / np.linalg.norm(q)


def write_csv(path, gyr, acc, mag, fs):
    t = np.arange(len(gyr)) / fs
    rows = np.hstack([t[:, None], gyr, acc, mag])
    np.savetxt(path, rows, delimiter=",", fmt="%.17g",
               header="t,gx,gy,gz,ax,ay,az,mx,my,mz", comments="")


def load(path):
    with h5py.File(path) as f:
        return (f["imu_gyr"][:], f["imu_acc"][:], f["imu_mag"][:], f["opt_quat"][:],
                f["movement"][:].astype(bool), float(f.attrs["sampling_rate"]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/quatflux")
    ap.add_argument("--csv-only", metavar="DIR")
    args = ap.parse_args()
    trials = sorted(glob.glob("data/broad/*.hdf5"))
    if args.csv_only:
        os.makedirs(args.csv_only, exist_ok=True)
        for p in trials:
            gyr, acc, mag, _, _, fs = load(p)
            write_csv(os.path.join(args.csv_only, os.path.basename(p)[:-5] + ".csv"), gyr, acc, mag, fs)
        return
    try:
        import vqf
    except ImportError:
        vqf = None
    print("| trial | filter | total ° | heading ° | inclination ° |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for p in trials:
            name = os.path.basename(p)[:-5]
            gyr, acc, mag, opt, movement, fs = load(p)
            log = os.path.join(tmp, name + ".csv")
            write_csv(log, gyr, acc, mag, fs)
            init = ",".join(f"{v:.17g}" for v in initial_enu(acc[0], mag[0]))
            runs = [("Madgwick (β 0.1)", ["--orientation", "madgwick", f"--initial={init}"]),
                    ("Mahony (Kp 0.5, Ki 0)", ["--orientation", "mahony", f"--initial={init}"]),
                    ("VQF", ["--orientation", "vqf"])]
            for label, opts in runs:
                out = os.path.join(tmp, "out.csv")
                subprocess.run([args.bin, "--precision", "f64", "imu", "--input", log, "--out", out,
                                "--frame", "enu", "--dt", repr(1 / fs), "--force-dt", *opts],
                               check=True, capture_output=True)
                q = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(1, 2, 3, 4))
                s = score(q[:, [3, 0, 1, 2]], opt, movement)
                print(f"| {name} | {label} | {s[0]:.2f} | {s[1]:.2f} | {s[2]:.2f} |", flush=True)
            if vqf is not None:
                o = vqf.VQF(1 / fs).updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc),
                                               np.ascontiguousarray(mag))
                s = score(o["quat9D"], opt, movement)
                print(f"| {name} | `vqf` package | {s[0]:.2f} | {s[1]:.2f} | {s[2]:.2f} |")


if __name__ == "__main__":
    main()
