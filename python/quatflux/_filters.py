"""Orientation filters over one recording or many at once: Madgwick, Mahony and VQF."""

from __future__ import annotations

import inspect
from typing import NamedTuple

import numpy as np

from ._common import native, precision, quats_in, quats_out, real, rows
from ._imu import (
    ACCEL_UNITS,
    EVEN,
    FRAMES,
    GYRO_UNITS,
    exactly_one_time_base,
    scaled,
    seconds,
    unit,
)


class VqfResult(NamedTuple):
    """What :func:`vqf` returns: the orientation after each sample (N,4) and the gyro bias
    estimate after each sample (N,3, rad/s, sensor frame: subtract it from the rates)."""

    q: np.ndarray
    bias: np.ndarray


def _recordings(offsets, n: int) -> list:
    """`offsets` (each recording's first row) as the library's R+1 offsets from 0 to `n`."""
    if offsets is None:
        return [0, n]
    o = np.asarray(offsets)
    if o.ndim != 1 or (len(o) and o.dtype.kind not in "iu"):
        raise TypeError(
            f"offsets: expected a 1-D array of integer rows, got shape {o.shape}, dtype {o.dtype}"
        )
    o = [int(x) for x in o]
    if not o or o[0] != 0 or any(b < a for a, b in zip(o, o[1:])) or o[-1] > n:
        raise ValueError(
            f"invalid offsets: each recording's first row, from 0 and never decreasing, "
            f"within the {n} samples (got {o[:5]}{'…' if len(o) > 5 else ''})"
        )
    return o + [n]


def _steps(times, time_unit: str, bounds: list, n: int) -> tuple[float | None, np.ndarray | None]:
    """The even step of `times` (the mean within 1e-6) and None, or its mean and each sample's
    own step (`t_k − t_{k−1}` within its recording; a recording's first: `t_1 − t_0`)."""
    _, t, _ = seconds(times, time_unit, n)
    if n == 0:
        return 1.0, None
    steps = np.empty(n)
    steps[1:] = np.diff(t)
    spans = []
    for r, (a, b) in enumerate(zip(bounds, bounds[1:])):
        if b - a == 1:
            raise ValueError(f"times: recording {r} has one timestamp, which gives no time step")
        if b - a >= 2:
            steps[a] = steps[a + 1]
            bad = np.flatnonzero(~(steps[a + 1 : b] > 0))
            if len(bad):
                k = a + 1 + int(bad[0])
                raise ValueError(
                    f"times at row {k}: t {t[k]} s does not increase (the row before has "
                    f"{t[k - 1]} s); timestamps must increase"
                )
            spans.append((t[b - 1] - t[a], b - a - 1))
    dt = float(sum(s for s, _ in spans) / sum(c for _, c in spans))
    even = bool(np.all(np.abs(steps - dt) <= EVEN * dt))
    return dt, None if even else steps


def _inputs(gyro, accel, mag, gyro_unit, accel_unit):
    """The sensors as C-contiguous rows of one dtype, in rad/s (and accel_unit's factor)."""
    g, a = real(gyro, "gyro"), real(accel, "accel")
    m = None if mag is None else real(mag, "mag")
    dtype = precision(*(x for x in (g, a, m) if x is not None))
    g, _ = rows(g, "gyro", 3, dtype)
    a, _ = rows(a, "accel", 3, dtype)
    if m is not None:
        m, _ = rows(m, "mag", 3, dtype)
    for name, x in (("gyro", g), ("mag", m)):
        if x is not None and len(x) != len(a):
            raise ValueError(f"length mismatch: {name} has {len(x)} rows but accel has {len(a)}")
    g = scaled(g, unit(GYRO_UNITS, gyro_unit, "gyro_unit"))
    a = scaled(a, unit(ACCEL_UNITS, accel_unit, "accel_unit"))
    return g, a, m, dtype


def _filter(
    kind,
    gyro,
    accel,
    mag,
    dt,
    times,
    initial,
    frame,
    offsets,
    scalar_first,
    gyro_unit,
    accel_unit,
    time_unit,
    backend,
    beta=0.1,
    kp=0.5,
    ki=0.0,
):
    exactly_one_time_base(dt, times)
    if frame not in FRAMES:
        raise ValueError(f'frame={frame!r}: expected "enu", "nwu" or "ned"')
    g, a, m, dtype = _inputs(gyro, accel, mag, gyro_unit, accel_unit)
    mod = native(dtype, backend)
    n = len(a)
    bounds = _recordings(offsets, n)
    steps = None
    if times is not None:
        dt, steps = _steps(times, time_unit, bounds, n)
    init = np.asarray([0.0, 0.0, 0.0, 1.0] if initial is None else real(initial, "initial"))
    init, one = rows(init, "initial", 4, dtype)
    init = quats_in(init, scalar_first)
    r = len(bounds) - 1
    if one:
        init = np.ascontiguousarray(np.broadcast_to(init, (r, 4)))
    elif len(init) != r:
        raise ValueError(
            f"length mismatch: initial has {len(init)} rows but offsets name {r} "
            "recordings (one row for all, or one per recording)"
        )
    out = np.empty((n, 4), dtype)
    mod.filter(
        kind,
        float(beta),
        float(kp),
        float(ki),
        g,
        a,
        m,
        bounds,
        float(dt),
        steps,
        frame,
        init,
        out,
        backend,
    )
    return quats_out(out, scalar_first)


def madgwick(
    gyro,
    accel,
    mag=None,
    *,
    dt: float | None = None,
    times=None,
    beta: float = 0.1,
    initial=None,
    frame: str = "enu",
    offsets=None,
    scalar_first: bool = False,
    gyro_unit: str = "rad/s",
    accel_unit: str = "m/s2",
    time_unit: str = "s",
    backend: str = "auto",
) -> np.ndarray:
    """Madgwick's gradient-descent filter (gyro + accelerometer, + magnetometer for heading):
    the orientation (N,4), sensor → earth ``frame`` ("enu", "nwu", "ned"), after each sample.

    ``beta`` (rad/s) weighs the accelerometer and magnetometer; ``initial`` is the orientation
    before the first sample (identity by default; (4,) for every recording or (R,4), one per
    recording). ``offsets``: the first row of each recording (from 0, increasing) when the
    arrays hold many recordings one after another; each is filtered from its own initial
    orientation (in parallel across recordings). Exactly one of ``dt`` (seconds) and ``times``
    (N,) in ``time_unit``: evenly spaced timestamps run on their mean step, others on each
    sample's own step. float32 sensors give float32 (on the engine ``backend`` picks).

    >>> import numpy as np, quatflux as qf
    >>> q = qf.madgwick(np.zeros((100, 3)), [[0.0, 0.0, 9.81]] * 100, dt=0.01)
    >>> q[-1].round(12)
    array([0., 0., 0., 1.])
    """
    return _filter(
        "madgwick",
        gyro,
        accel,
        mag,
        dt,
        times,
        initial,
        frame,
        offsets,
        scalar_first,
        gyro_unit,
        accel_unit,
        time_unit,
        backend,
        beta=beta,
    )


def mahony(
    gyro,
    accel,
    mag=None,
    *,
    dt: float | None = None,
    times=None,
    kp: float = 0.5,
    ki: float = 0.0,
    initial=None,
    frame: str = "enu",
    offsets=None,
    scalar_first: bool = False,
    gyro_unit: str = "rad/s",
    accel_unit: str = "m/s2",
    time_unit: str = "s",
    backend: str = "auto",
) -> np.ndarray:
    """Mahony's complementary filter with proportional (``kp``) and integral (``ki``, which
    estimates the gyro bias) feedback: the orientation (N,4) after each sample. The other
    keywords are :func:`madgwick`'s.

    >>> import numpy as np, quatflux as qf
    >>> q = qf.mahony(np.zeros((100, 3)), [[0.0, 0.0, 9.81]] * 100, dt=0.01)
    >>> q[-1].round(12)
    array([0., 0., 0., 1.])
    """
    return _filter(
        "mahony",
        gyro,
        accel,
        mag,
        dt,
        times,
        initial,
        frame,
        offsets,
        scalar_first,
        gyro_unit,
        accel_unit,
        time_unit,
        backend,
        kp=kp,
        ki=ki,
    )


def vqf(
    gyro,
    accel,
    mag=None,
    *,
    dt: float | None = None,
    times=None,
    frame: str = "enu",
    offsets=None,
    scalar_first: bool = False,
    gyro_unit: str = "rad/s",
    accel_unit: str = "m/s2",
    time_unit: str = "s",
    backend: str = "auto",
    tau_acc: float = 3.0,
    tau_mag: float = 9.0,
    motion_bias_est_enabled: bool = True,
    rest_bias_est_enabled: bool = True,
    mag_dist_rejection_enabled: bool = True,
    bias_sigma_init: float = 0.5,
    bias_forgetting_time: float = 100.0,
    bias_clip: float = 2.0,
    bias_sigma_motion: float = 0.1,
    bias_vertical_forgetting_factor: float = 0.0001,
    bias_sigma_rest: float = 0.03,
    rest_min_t: float = 1.5,
    rest_filter_tau: float = 0.5,
    rest_th_gyr: float = 2.0,
    rest_th_acc: float = 0.5,
    mag_current_tau: float = 0.05,
    mag_ref_tau: float = 20.0,
    mag_norm_th: float = 0.1,
    mag_dip_th: float = 10.0,
    mag_new_time: float = 20.0,
    mag_new_first_time: float = 5.0,
    mag_new_min_gyr: float = 20.0,
    mag_min_undisturbed_time: float = 0.5,
    mag_max_rejection_time: float = 60.0,
    mag_rejection_factor: float = 2.0,
) -> VqfResult:
    """VQF (Laidig & Seel 2023): orientation with gyro bias estimation and magnetic
    disturbance rejection, as the ``vqf`` package's online output. Returns
    ``VqfResult(q, bias)``: the orientation (N,4) sensor → earth ``frame`` and the bias
    estimate (N,3, rad/s) after each sample. Without ``mag``, 6D (heading from the gyro).

    The parameters are the package's (``VQFParams``, snake_case; °/s and s as there), with its
    defaults; each recording starts at the identity, as the package does. VQF runs at a fixed
    rate: ``dt`` (seconds), or ``times`` evenly spaced (their mean step). ``offsets``: each
    recording's first row, for many recordings in one call (in parallel). float32 sensors give
    float32; float32 runs on the GPU where ``backend`` picks it (one recording per thread), float64
    on the CPU engine.

    >>> import numpy as np, quatflux as qf
    >>> r = qf.vqf(np.zeros((100, 3)), [[0.0, 0.0, 9.81]] * 100, dt=0.01)
    >>> r.q.shape, r.bias.shape
    ((100, 4), (100, 3))
    """
    params = {k: v for k, v in locals().items() if k in _VQF_PARAMS}
    exactly_one_time_base(dt, times)
    if frame not in FRAMES:
        raise ValueError(f'frame={frame!r}: expected "enu", "nwu" or "ned"')
    g, a, m, dtype = _inputs(gyro, accel, mag, gyro_unit, accel_unit)
    mod = native(dtype, backend)
    n = len(a)
    bounds = _recordings(offsets, n)
    if times is not None:
        dt, steps = _steps(times, time_unit, bounds, n)
        if steps is not None:
            raise ValueError(
                "VQF runs at a fixed rate and these timestamps are not evenly spaced: "
                "resample first"
            )
    q = np.empty((n, 4), dtype)
    bias = np.empty((n, 3), dtype)
    mod.vqf(params, g, a, m, bounds, float(dt), frame, q, bias, backend)
    return VqfResult(quats_out(q, scalar_first), bias)


# VQF's parameters: the keywords after backend=, handed to the library by name.
_names = list(inspect.signature(vqf).parameters)
_VQF_PARAMS = frozenset(_names[_names.index("backend") + 1 :])
