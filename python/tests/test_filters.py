"""qf.madgwick, qf.mahony and qf.vqf: against the filters' published equations written with
numpy (Madgwick's Jacobians, Mahony's cross products), the `vqf` package, the `quatflux`
command, and many recordings in one call against one call each."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pytest
from conftest import require_gpu
from scipy.spatial.transform import Rotation
from test_imu import ROOT, SAMPLE, assert_close, run_command, sample

import quatflux as qf

VQF_DATA = ROOT / "tests" / "data" / "vqf"


def noisy(n=2000, seed=1):
    """The sample's first n samples with sensor noise (a filter's fit is then well defined)."""
    _, g, a, m = sample()
    r = np.random.default_rng(seed)
    return (
        g[:n] + r.normal(size=(n, 3)) * 0.01,
        a[:n] + r.normal(size=(n, 3)) * 0.05,
        m[:n] + r.normal(size=(n, 3)) * 0.5,
    )


def angle_deg(q, ref):
    """The angle between rotations, degrees, row by row."""
    d = np.abs(np.sum(q * ref, axis=1)) / np.linalg.norm(q, axis=1) / np.linalg.norm(ref, axis=1)
    return np.degrees(2 * np.arccos(np.clip(d, 0, 1)))


# --- the published equations, in numpy (north-west-up: the authors' frame) ------------------


def madgwick_reference(gyro, accel, mag, dt, beta, q0):
    """Madgwick (2010), eqs. (25)-(34): the objective f(q) = q* ⊗ d ⊗ q − s for gravity (and
    the field's reference b = (|h_horizontal|, 0, h_z)), its gradient Jᵀf with the Jacobian
    taken by the product rule (q = w x y z), the gyro step the exact rotation q ⊗ exp(ω·dt/2),
    the correction −β·∇/|∇|·dt. (The paper's printed Jacobian differentiates the objective's
    unit-norm polynomial instead; off the unit sphere the two differ by a radial term, which
    moves the normalized step by ~0.3%; the library documents the form used here.)"""
    q = np.array([q0[3], *q0[:3]], float)  # w, x, y, z
    out = []
    for w, a, m in zip(gyro, accel, mag if mag is not None else [None] * len(gyro)):
        a = a / np.linalg.norm(a)
        grad = objective_gradient(q, np.array([0, 0, 1.0]), a)
        if m is not None:
            m = m / np.linalg.norm(m)
            h = sandwich(q, m)
            grad = grad + objective_gradient(q, np.array([np.hypot(h[0], h[1]), 0, h[2]]), m)
        angle = np.linalg.norm(w) * dt
        axis = w / np.linalg.norm(w) if angle > 0 else np.zeros(3)
        nxt = quat_mul(q, np.array([np.cos(angle / 2), *(axis * np.sin(angle / 2))]))
        nxt = nxt - beta * dt * grad / np.linalg.norm(grad)
        q = nxt / np.linalg.norm(nxt)
        out.append([q[1], q[2], q[3], q[0]])
    return np.array(out)


def conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def sandwich(q, v):
    """q ⊗ v ⊗ q* (w x y z quaternion, vector v)."""
    return quat_mul(quat_mul(q, np.array([0, *v])), conj(q))[1:]


def objective_gradient(q, d, s):
    """Jᵀ f for f(q) = q* ⊗ d ⊗ q − s, J's columns ∂f/∂q_i = e_i* ⊗ d ⊗ q + q* ⊗ d ⊗ e_i."""
    D = np.array([0, *d])
    f = quat_mul(quat_mul(conj(q), D), q)[1:] - s
    J = np.empty((3, 4))
    for i in range(4):
        e = np.eye(4)[i]
        J[:, i] = (quat_mul(quat_mul(conj(e), D), q) + quat_mul(quat_mul(conj(q), D), e))[1:]
    return J.T @ f


def quat_mul(p, q):
    """Hamilton product of w, x, y, z quaternions."""
    pw, pv, qw, qv = p[0], p[1:], q[0], q[1:]
    return np.array([pw * qw - pv @ qv, *(pw * qv + qw * pv + np.cross(pv, qv))])


def mahony_reference(gyro, accel, mag, dt, kp, ki, q0):
    """Mahony et al. (2008) as x-io's MahonyAHRS: e = â × v̂ (+ m̂ × ŵ), the integral Ki·e·dt,
    ω + Kp·e + integral turned by the exact rotation of its dt."""
    r = Rotation.from_quat(q0)
    integral = np.zeros(3)
    out = []
    for w, a, m in zip(gyro, accel, mag if mag is not None else [None] * len(gyro)):
        a = a / np.linalg.norm(a)
        e = np.cross(a, r.inv().apply([0, 0, 1.0]))
        if m is not None:
            m = m / np.linalg.norm(m)
            h = r.apply(m)
            b = [np.hypot(h[0], h[1]), 0, h[2]]
            e = e + np.cross(m, r.inv().apply(b))
        integral = integral + ki * e * dt if ki > 0 else np.zeros(3)
        r = r * Rotation.from_rotvec((w + kp * e + integral) * dt)
        out.append(r.as_quat())
    return np.array(out)


def up_to_sign(q, ref):
    s = np.sign(np.sum(q * ref, axis=1, keepdims=True))
    return q * np.where(s == 0, 1, s)


@pytest.mark.parametrize("with_mag", [False, True])
def test_madgwick_is_the_papers_filter(with_mag):
    g, a, m = noisy(1500)
    q0 = Rotation.from_euler("xyz", [5, -3, 20], degrees=True).as_quat()
    want = madgwick_reference(g, a, m if with_mag else None, 0.01, 0.1, q0)
    got = qf.madgwick(g, a, m if with_mag else None, dt=0.01, initial=q0, frame="nwu")
    assert got.dtype == np.float64 and got.shape == (1500, 4)
    assert_close(up_to_sign(got, want), want, 1e-10, "madgwick")
    got32 = qf.madgwick(
        *(x.astype(np.float32) for x in (g, a)),
        m.astype(np.float32) if with_mag else None,
        dt=0.01,
        initial=q0,
        frame="nwu",
    )
    assert got32.dtype == np.float32
    assert_close(up_to_sign(got32, want), want, 1e-4, "madgwick f32")


@pytest.mark.parametrize("with_mag", [False, True])
def test_mahony_is_the_papers_filter(with_mag):
    g, a, m = noisy(1500)
    q0 = Rotation.from_euler("xyz", [5, -3, 20], degrees=True).as_quat()
    want = mahony_reference(g, a, m if with_mag else None, 0.01, 0.8, 0.05, q0)
    got = qf.mahony(
        g, a, m if with_mag else None, dt=0.01, kp=0.8, ki=0.05, initial=q0, frame="nwu"
    )
    assert_close(up_to_sign(got, want), want, 1e-10, "mahony")


def test_filters_match_the_command(tmp_path):
    t, g, a, m = sample()
    for name, fn, kw, args in (
        ("madgwick", qf.madgwick, {"beta": 0.3}, ["--beta", 0.3]),
        ("mahony", qf.mahony, {"kp": 1.0, "ki": 0.1}, ["--kp", 1.0, "--ki", 0.1]),
    ):
        run_command(
            "imu",
            "--input",
            SAMPLE,
            "--out",
            tmp_path / "x.csv",
            "--orientation",
            name,
            "--frame",
            "ned",
            *args,
        )
        want = pd.read_csv(tmp_path / "x.csv")[["qx", "qy", "qz", "qw"]].to_numpy()
        got = fn(g, a, m, times=t, frame="ned", **kw)
        assert_close(got, want, 1e-12, name)


def test_filters_with_uneven_timestamps_take_each_samples_step(rng):
    g, a, _ = noisy(800)
    times = np.cumsum(rng.uniform(0.005, 0.015, 800))
    steps = np.diff(times, prepend=np.nan)
    steps[0] = steps[1]
    # Mahony's equations with each sample's own step.
    r, out = Rotation.identity(), []
    for w, acc, dt in zip(g, a, steps):
        e = np.cross(acc / np.linalg.norm(acc), r.inv().apply([0, 0, 1.0]))
        r = r * Rotation.from_rotvec((w + 0.5 * e) * dt)
        out.append(r.as_quat())
    want = np.array(out)
    got = qf.mahony(g, a, times=times)
    assert_close(up_to_sign(got, want), want, 1e-10, "mahony, uneven")


# --- VQF against the vqf package --------------------------------------------------------------


def vqf_package():
    """The vqf package (the oracle); under CI (`CI` set, requirements-test.txt installs it) a
    missing one fails instead of skipping."""
    if os.environ.get("CI"):
        import vqf

        return vqf
    return pytest.importorskip("vqf", reason="the vqf package (pip install vqf)")


def vqf_case(name, rows=None):
    f = np.load(VQF_DATA / f"{name}.npy")[:rows]
    return float(f[0, 0]), *(np.ascontiguousarray(f[:, k : k + 3]) for k in (1, 4, 7))


@pytest.mark.parametrize("name", ["broad07_head", "broad30_dec3"])
def test_vqf_follows_the_vqf_package(name):
    vqf = vqf_package()
    ts, gyr, acc, mag = vqf_case(name, 12000)
    ref = vqf.VQF(ts).updateBatch(gyr, acc, mag)
    got = qf.vqf(gyr, acc, mag, dt=ts, scalar_first=True)
    assert isinstance(got, qf.VqfResult) and got.q.shape == (len(gyr), 4)
    # The Rust tests' bounds against the same package: 0.1° and 0.01 °/s (f64), twice in f32.
    assert angle_deg(got.q, ref["quat9D"]).max() < 0.1
    assert np.degrees(np.abs(got.bias - ref["bias"])).max() < 0.01
    six = qf.vqf(gyr, acc, dt=ts, scalar_first=True)
    assert angle_deg(six.q, ref["quat6D"]).max() < 0.1
    f32 = qf.vqf(*(x.astype(np.float32) for x in (gyr, acc, mag)), dt=ts, scalar_first=True)
    assert f32.q.dtype == np.float32 and f32.bias.dtype == np.float32
    assert angle_deg(f32.q.astype(float), ref["quat9D"]).max() < 0.2
    assert np.degrees(np.abs(f32.bias - ref["bias"])).max() < 0.02


def test_vqf_on_the_gpu_follows_the_package_and_the_cpu_engine():
    require_gpu()
    vqf = vqf_package()
    ts, gyr, acc, mag = vqf_case("broad07_head", 6000)
    ref = vqf.VQF(ts).updateBatch(gyr, acc, mag)
    f32 = [x.astype(np.float32) for x in (gyr, acc, mag)]
    gpu = qf.vqf(*f32, dt=ts, scalar_first=True, backend="gpu")
    cpu = qf.vqf(*f32, dt=ts, scalar_first=True, backend="cpu")
    # The issue's bound for f32 and the GPU against the package: 0.2°; the bias as f32 above.
    assert angle_deg(gpu.q.astype(float), ref["quat9D"]).max() < 0.2
    assert np.degrees(np.abs(gpu.bias - ref["bias"])).max() < 0.02
    # The Rust GPU tests' bound against the CPU engine (measured 5e-4°).
    assert angle_deg(gpu.q.astype(float), cpu.q.astype(float)).max() < 0.01
    assert not np.array_equal(gpu.q, cpu.q), "the GPU ran (its rounding differs)"


def test_vqf_parameters_are_the_packages():
    vqf = vqf_package()
    ts, gyr, acc, mag = vqf_case("broad03_params", 6000)
    params = {
        "tauAcc": 1.5,
        "tauMag": 5.0,
        "magCurrentTau": 0.0,
        "biasSigmaInit": 1.0,
        "restThGyr": 3.0,
        "magNormTh": 0.2,
        "motionBiasEstEnabled": False,
    }
    ref = vqf.VQF(ts, **params).updateBatch(gyr, acc, mag)
    got = qf.vqf(
        gyr,
        acc,
        mag,
        dt=ts,
        scalar_first=True,
        tau_acc=1.5,
        tau_mag=5.0,
        mag_current_tau=0.0,
        bias_sigma_init=1.0,
        rest_th_gyr=3.0,
        mag_norm_th=0.2,
        motion_bias_est_enabled=False,
    )
    assert angle_deg(got.q, ref["quat9D"]).max() < 0.1
    assert np.degrees(np.abs(got.bias - ref["bias"])).max() < 0.01
    default = qf.vqf(gyr, acc, mag, dt=ts, scalar_first=True)
    assert angle_deg(default.q, ref["quat9D"]).max() > 0.1, "the parameters were used"


def test_vqf_in_the_imu_pipeline_is_qf_vqf():
    t, g, a, m = sample()
    r = qf.vqf(g, a, m, times=t, frame="nwu", tau_acc=2.0)
    imu = qf.imu(g, a, mag=m, times=t, orientation="vqf", frame="nwu", vqf={"tau_acc": 2.0})
    assert_close(imu["q"], r.q, 1e-12, "q")
    assert_close(imu["bias"], r.bias, 0, "bias")
    with pytest.raises(TypeError, match='unknown VQF parameter "tauAcc"'):
        qf.imu(g, a, mag=m, dt=0.01, orientation="vqf", vqf={"tauAcc": 2.0})


# --- many recordings in one call ----------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_offsets_give_each_recordings_own_call(dtype, rng):
    g, a, m = (x.astype(dtype) for x in noisy(1800))
    starts = [0, 500, 500, 1300]  # an empty recording included
    bounds = starts + [1800]
    initial = Rotation.random(4, random_state=4).as_quat()
    times = np.concatenate(
        [
            np.cumsum(rng.uniform(0.005, 0.015, b - s)) + 100 * k
            for k, (s, b) in enumerate(zip(bounds, bounds[1:]))
        ]
    )
    calls = [
        (qf.madgwick, {"beta": 0.2}, True),
        (qf.mahony, {"kp": 0.7, "ki": 0.05}, True),
    ]
    for fn, kw, _ in calls:
        for time_kw in ({"dt": 0.01}, {"times": times}):
            many = fn(g, a, m, offsets=starts, initial=initial, **time_kw, **kw)
            for k, (s, b) in enumerate(zip(bounds, bounds[1:])):
                tk = {"dt": 0.01} if "dt" in time_kw else {"times": times[s:b]}
                if b - s == 0:
                    continue
                one = fn(g[s:b], a[s:b], m[s:b], initial=initial[k], **tk, **kw)
                np.testing.assert_array_equal(many[s:b], one, err_msg=f"{fn.__name__} {k}")
    many = qf.vqf(g, a, m, dt=0.01, offsets=starts)
    for s, b in zip(bounds, bounds[1:]):
        one = qf.vqf(g[s:b], a[s:b], m[s:b], dt=0.01)
        np.testing.assert_array_equal(many.q[s:b], one.q)
        np.testing.assert_array_equal(many.bias[s:b], one.bias)
    # One initial orientation for every recording.
    same = qf.madgwick(g, a, offsets=starts, dt=0.01, initial=initial[1])
    np.testing.assert_array_equal(
        same[1300:], qf.madgwick(g[1300:], a[1300:], dt=0.01, initial=initial[1])
    )


# --- bad inputs ----------------------------------------------------------------------------


def test_filters_refuse_bad_inputs():
    g, a, m = noisy(50)
    for fn in (qf.madgwick, qf.mahony, qf.vqf):
        for kw in ({}, {"dt": 0.01, "times": np.arange(50.0)}):
            with pytest.raises(ValueError, match="exactly one of dt="):
                fn(g, a, **kw)
        bad = g.copy()
        bad[7, 0] = np.nan
        with pytest.raises(ValueError, match="^gyro at row 7 is not finite"):
            fn(bad, a, dt=0.01)
        bad = a.copy()
        bad[30, 0] = np.inf
        with pytest.raises(ValueError, match="^recording 1: accel at row 10 is not finite"):
            fn(g, bad, dt=0.01, offsets=[0, 20])
        bad = m.copy()
        bad[3, 2] = np.nan
        with pytest.raises(ValueError, match="mag at row 3 is not finite"):
            fn(g, a, bad, dt=0.01)
        with pytest.raises(ValueError, match="invalid offsets"):
            fn(g, a, dt=0.01, offsets=[5, 20])
        with pytest.raises(ValueError, match="invalid offsets"):
            fn(g, a, dt=0.01, offsets=[0, 30, 20])
        with pytest.raises(TypeError, match="offsets"):
            fn(g, a, dt=0.01, offsets=[0.0, 20.5])
        with pytest.raises(ValueError, match="length mismatch: gyro has 49 rows"):
            fn(g[:49], a, dt=0.01)
        with pytest.raises(ValueError, match=r"accel: expected shape \(N, 3\)"):
            fn(g, a[:, :2], dt=0.01)
        with pytest.raises(TypeError, match="complex"):
            fn(g.astype(complex), a, dt=0.01)
        with pytest.raises(ValueError, match="does not increase"):
            fn(g, a, times=np.r_[np.arange(25.0), np.arange(25.0)])
        with pytest.raises(ValueError, match="frame="):
            fn(g, a, dt=0.01, frame="xyz")
        with pytest.raises(ValueError, match="invalid dt|invalid gyr_ts"):
            fn(g, a, dt=0.0)
    with pytest.raises(ValueError, match="length mismatch: initial has 3 rows"):
        qf.madgwick(g, a, dt=0.01, offsets=[0, 20], initial=np.tile([0, 0, 0, 1.0], (3, 1)))
    with pytest.raises(ValueError, match="invalid beta"):
        qf.madgwick(g, a, dt=0.01, beta=-0.1)
    with pytest.raises(ValueError, match="not evenly spaced"):
        qf.vqf(g, a, times=np.arange(50.0) ** 1.2)
    with pytest.raises(ValueError, match="invalid tau_acc"):
        qf.vqf(g, a, dt=0.01, tau_acc=0.0)


def test_filters_accept_other_layouts_and_edges():
    g, a, m = noisy(300)
    want = qf.madgwick(g, a, m, dt=0.01)
    got = qf.madgwick(np.asfortranarray(g), np.hstack([a, a])[:, :3], np.asfortranarray(m), dt=0.01)
    np.testing.assert_array_equal(got, want)
    wxyz = qf.madgwick(g, a, m, dt=0.01, scalar_first=True, initial=[1.0, 0, 0, 0])
    np.testing.assert_array_equal(np.roll(wxyz, -1, axis=1), want)
    assert qf.mahony(np.zeros((0, 3)), np.zeros((0, 3)), dt=0.01).shape == (0, 4)
    empty = qf.vqf(np.zeros((0, 3)), np.zeros((0, 3)), dt=0.01)
    assert empty.q.shape == (0, 4) and empty.bias.shape == (0, 3)
    np.testing.assert_array_equal(qf.mahony(g[:1], a[:1], dt=0.01), qf.mahony(g, a, dt=0.01)[:1])
