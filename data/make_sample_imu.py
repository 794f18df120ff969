"""Writes data/sample_imu.csv, an IMU log of a known motion, and data/sample_imu_truth.csv, the
motion itself, so that `quatflux imu --input data/sample_imu.csv --out track.csv` can be checked
against the truth. Run from the repository root: python3 data/make_sample_imu.py

The motion (ENU earth frame, t in s): yaw psi = 0.3 t, then pitch theta = 0.2 sin(0.5 t) about
the new y axis (intrinsic ZY), and the position p = (2 (1 - cos 0.5t), 1.5 sin^2(0.25 t),
0.3 (1 - cos 0.2 t)) m, at rest at the origin at t = 0, level and facing east: the command's
defaults (--initial, --v0, --p0). Sample k is at t_k = k dt, dt = 0.01 s; the gyro sample k >= 1
is the exact body-frame increment from t_{k-1} to t_k over dt (sample 0 reads 0: the orientation
before it is the identity, as at t = 0); the accelerometer reads the
specific force R(q)^T (a + g), g = 9.80665 m/s^2 up; the magnetometer R(q)^T (0, 22, -42) uT.
"""
import numpy as np
from scipy.spatial.transform import Rotation

dt, n, g = 0.01, 6000, 9.80665
t = np.arange(n) * dt


def orientation(s):
    return Rotation.from_euler("ZY", np.column_stack([0.3 * s, 0.2 * np.sin(0.5 * s)]))


def position(s):
    return np.column_stack([2 * (1 - np.cos(0.5 * s)), 1.5 * np.sin(0.25 * s) ** 2,
                            0.3 * (1 - np.cos(0.2 * s))])


def acceleration(s):
    return np.column_stack([0.5 * np.cos(0.5 * s), 1.5 * 0.125 * np.cos(0.5 * s),
                            0.3 * 0.04 * np.cos(0.2 * s)])


def velocity(s):
    return np.column_stack([np.sin(0.5 * s), 1.5 * 0.25 * np.sin(0.5 * s),
                            0.3 * 0.2 * np.sin(0.2 * s)])


rk = orientation(t)
step = rk[:-1].inv() * rk[1:]  # q_k = q_{k-1} * dq_k (body frame)
gyro = np.vstack([[0.0, 0.0, 0.0], step.as_rotvec() / dt])
accel = rk.inv().apply(acceleration(t) + [0, 0, g])
mag = rk.inv().apply(np.tile([0.0, 22.0, -42.0], (n, 1)))
log = np.column_stack([t, gyro, accel, mag])
np.savetxt("data/sample_imu.csv", log, delimiter=",", fmt="%.12g",
           header="t,gx,gy,gz,ax,ay,az,mx,my,mz", comments="")
truth = np.column_stack([t, rk.as_quat(), velocity(t), position(t)])
np.savetxt("data/sample_imu_truth.csv", truth, delimiter=",", fmt="%.12g",
           header="t,qx,qy,qz,qw,vx,vy,vz,px,py,pz", comments="")
