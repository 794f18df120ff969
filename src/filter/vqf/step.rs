//! VQF's sample update and the batch runner, written once for both precisions: loaded as
//! `filter::vqf::f32::step` and `filter::vqf::f64::step` (their state: `state.rs`), each with its precision's `Real`,
//! `Q` (quaternion), `V` (vector) and `M` (3 × 3 matrix). The low-pass filters' coefficients
//! and delay lines are f64 in both, as in the package (their poles sit close to 1).

use rayon::prelude::*;

use super::state::{DEG, VqfState};
use super::{M, Q, Real, V, wide};
use crate::error::{Error, Result};
use crate::filter::Batch;
use crate::filter::vqf::{LowPass, VqfConfig, VqfParams, butterworth, gain_from_tau};
use crate::imu::EarthFrame;

const PI: Real = std::f64::consts::PI as Real;

/// A low-pass filter's coefficients and time constant at one sample time.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Filter {
    pub(crate) b: [f64; 3],
    pub(crate) a: [f64; 2],
    pub(crate) tau: Real,
    pub(crate) ts: Real,
}

impl Filter {
    fn new(tau: f64, ts: f64) -> Filter {
        let (b, a) = butterworth(tau, ts);
        Filter {
            b,
            a,
            tau: tau as Real,
            ts: ts as Real,
        }
    }

    /// Filters one sample of `N` channels. Until the samples seen span `tau`, the output is
    /// their mean, which then starts the filter in its steady state (no step from a single
    /// first sample).
    fn apply<const N: usize>(&self, lp: &mut LowPass<N>, x: [Real; N]) -> [Real; N] {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        if !lp.started {
            lp.count += 1.0;
            let count = lp.count;
            let out: [Real; N] = std::array::from_fn(|i| {
                lp.sum[i] += wide(x[i]);
                (lp.sum[i] / count) as Real
            });
            if count as Real * self.ts >= self.tau {
                for (z, &y) in lp.z.iter_mut().zip(&out) {
                    let y = wide(y);
                    *z = [y * (1.0 - b0), y * (b2 - a2)];
                }
                lp.started = true;
            }
            return out;
        }
        std::array::from_fn(|i| {
            let x = wide(x[i]);
            let z = &mut lp.z[i];
            let y = b0 * x + z[0];
            z[0] = b1 * x - a1 * y + z[1];
            z[1] = b2 * x - a2 * y;
            y as Real
        })
    }
}

/// Everything derived once per call from the configuration, in this precision.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coeffs {
    pub(crate) p: VqfParams,
    pub(crate) gyr_ts: Real,
    pub(crate) acc_ts: Real,
    pub(crate) mag_ts: Real,
    pub(crate) acc_lp: Filter,
    pub(crate) rest_gyr_lp: Filter,
    pub(crate) rest_acc_lp: Filter,
    pub(crate) mag_norm_dip_lp: Option<Filter>,
    pub(crate) k_mag: Real,
    pub(crate) k_mag_ref: Real,
    pub(crate) bias_p0: Real,
    pub(crate) bias_v: Real,
    pub(crate) bias_motion_w: Real,
    pub(crate) bias_vertical_w: Real,
    pub(crate) bias_rest_w: Real,
    pub(crate) bias_clip: Real,
    /// The output's turn from east-north-up into the configured frame.
    pub(crate) frame: Q,
}

impl Coeffs {
    pub(crate) fn of(cfg: &VqfConfig) -> Coeffs {
        let p = cfg.params;
        let bias_v = (0.1f64 * 100.0).powi(2) * cfg.acc_ts / p.bias_forgetting_time;
        let p_motion = (p.bias_sigma_motion * 100.0).powi(2);
        let bias_motion_w = p_motion * p_motion / bias_v + p_motion;
        let p_rest = (p.bias_sigma_rest * 100.0).powi(2);
        let h = std::f64::consts::FRAC_1_SQRT_2 as Real;
        let frame = match cfg.frame {
            EarthFrame::Enu => Q::IDENTITY,
            // North-west-up: east-north-up turned by −90° about z.
            EarthFrame::Nwu => Q::from_xyzw(0.0, 0.0, -h, h),
            // North-east-down: a half turn about the east-north diagonal.
            EarthFrame::Ned => Q::from_xyzw(h, h, 0.0, 0.0),
        };
        Coeffs {
            p,
            gyr_ts: cfg.gyr_ts as Real,
            acc_ts: cfg.acc_ts as Real,
            mag_ts: cfg.mag_ts as Real,
            acc_lp: Filter::new(p.tau_acc, cfg.acc_ts),
            rest_gyr_lp: Filter::new(p.rest_filter_tau, cfg.gyr_ts),
            rest_acc_lp: Filter::new(p.rest_filter_tau, cfg.acc_ts),
            mag_norm_dip_lp: (p.mag_current_tau > 0.0)
                .then(|| Filter::new(p.mag_current_tau, cfg.mag_ts)),
            k_mag: gain_from_tau(p.tau_mag, cfg.mag_ts) as Real,
            k_mag_ref: gain_from_tau(p.mag_ref_tau, cfg.mag_ts) as Real,
            bias_p0: (p.bias_sigma_init * 100.0).powi(2) as Real,
            bias_v: bias_v as Real,
            bias_motion_w: bias_motion_w as Real,
            bias_vertical_w: (bias_motion_w / p.bias_vertical_forgetting_factor.max(1e-10)) as Real,
            bias_rest_w: (p_rest * p_rest / bias_v + p_rest) as Real,
            bias_clip: p.bias_clip as Real * DEG,
            frame,
        }
    }
}

/// `q` normalized, or as it is where its norm is below the precision's epsilon.
fn normalized(q: Q) -> Q {
    let n = q.length();
    if n < Real::EPSILON { q } else { q / n }
}

/// An angle brought into [−π, π] (from at most one turn outside).
fn wrap(a: Real) -> Real {
    if a > PI {
        a - 2.0 * PI
    } else if a < -PI {
        a + 2.0 * PI
    } else {
        a
    }
}

/// The gyroscope update: rest detection's gyro part, then the integration of the rate less
/// the bias estimate.
fn update_gyr(c: &Coeffs, s: &mut VqfState, gyr: V) {
    let p = &c.p;
    if p.rest_bias_est_enabled || p.mag_dist_rejection_enabled {
        s.rest_last_gyr_lp = V::from_array(c.rest_gyr_lp.apply(&mut s.rest_gyr_lp, gyr.to_array()));
        let deviation = (gyr - s.rest_last_gyr_lp).length_squared();
        let th = p.rest_th_gyr as Real * DEG;
        if deviation >= th * th || s.rest_last_gyr_lp.abs().max_element() > c.bias_clip {
            s.rest_t = 0.0;
            s.rest_detected = false;
        }
    }
    let g = gyr - s.bias;
    let norm = g.length();
    if norm > Real::EPSILON {
        let (sin, cos) = (norm * c.gyr_ts / 2.0).sin_cos();
        let v = g * (sin / norm);
        s.gyr_quat = normalized(s.gyr_quat * Q::from_xyzw(v.x, v.y, v.z, cos));
    }
}

/// The accelerometer update: rest detection's accelerometer part, the inclination correction
/// from the low-pass accelerometer in the almost-inertial frame, then the bias estimate.
fn update_acc(c: &Coeffs, s: &mut VqfState, acc: V) {
    if acc == V::ZERO {
        return;
    }
    let p = &c.p;
    if p.rest_bias_est_enabled {
        s.rest_last_acc_lp = V::from_array(c.rest_acc_lp.apply(&mut s.rest_acc_lp, acc.to_array()));
        let deviation = (acc - s.rest_last_acc_lp).length_squared();
        let th = p.rest_th_acc as Real;
        if deviation >= th * th {
            s.rest_t = 0.0;
            s.rest_detected = false;
        } else {
            s.rest_t += c.acc_ts;
            if s.rest_t >= p.rest_min_t as Real {
                s.rest_detected = true;
            }
        }
    }
    let inertial = s.gyr_quat * acc;
    s.last_acc_lp = V::from_array(c.acc_lp.apply(&mut s.acc_lp, inertial.to_array()));
    let mut earth = s.acc_quat * s.last_acc_lp;
    let n = earth.length();
    if n >= Real::EPSILON {
        earth /= n;
    }
    // The shortest rotation taking the low-pass accelerometer to +z (where it is within
    // 1e-4° of −z, the half turn about x, which has no numerical trouble).
    let qw = ((earth.z + 1.0) / 2.0).sqrt();
    let correction = if qw > 1e-6 {
        Q::from_xyzw(0.5 * earth.y / qw, -0.5 * earth.x / qw, 0.0, qw)
    } else {
        Q::from_xyzw(1.0, 0.0, 0.0, 0.0)
    };
    s.acc_quat = normalized(correction * s.acc_quat);
    if p.motion_bias_est_enabled || p.rest_bias_est_enabled {
        update_bias(c, s, earth);
    }
}

/// The bias's Kalman filter: its covariance grows toward the initial one, then a measurement
/// at rest (the low-pass gyro) or in motion (the bias that would explain the inclination
/// correction, through the low-pass rotation matrix) updates it.
fn update_bias(c: &Coeffs, s: &mut VqfState, earth: V) {
    let p = &c.p;
    let rot = M::from_quat(s.quat_6d());
    let rb = rot * s.bias;
    let r = M::from_cols_array(&c.acc_lp.apply(&mut s.motion_r_lp, rot.to_cols_array()));
    let bias_lp = c.acc_lp.apply(&mut s.motion_bias_lp, [rb.x, rb.y]);
    let (r, e, w) = if s.rest_detected && p.rest_bias_est_enabled {
        let e = s.rest_last_gyr_lp - s.bias;
        (M::IDENTITY, e, Some(V::splat(c.bias_rest_w)))
    } else if p.motion_bias_est_enabled {
        let rb = r * s.bias;
        let e = V::new(
            -earth.y / c.acc_ts + bias_lp[0] - rb.x,
            earth.x / c.acc_ts + bias_lp[1] - rb.y,
            -rb.z,
        );
        let w = V::new(c.bias_motion_w, c.bias_motion_w, c.bias_vertical_w);
        (r, e, Some(w))
    } else {
        (r, V::ZERO, None)
    };
    // The covariance grows even without a measurement, up to its initial value.
    for k in 0..3 {
        if s.bias_p.col(k)[k] < c.bias_p0 {
            s.bias_p.col_mut(k)[k] += c.bias_v;
        }
    }
    let Some(w) = w else { return };
    // Clipping the error also bounds the harm of the first, large inclination corrections.
    let e = e.clamp(V::splat(-c.bias_clip), V::splat(c.bias_clip));
    let pt = s.bias_p * r.transpose();
    let innovation = r * pt + M::from_diagonal(w);
    let det = innovation.determinant();
    let inverse = if det.abs() <= Real::EPSILON {
        M::ZERO
    } else {
        innovation.inverse()
    };
    let k = pt * inverse;
    s.bias += k * e;
    s.bias_p -= k * r * s.bias_p;
    s.bias = s.bias.clamp(V::splat(-c.bias_clip), V::splat(c.bias_clip));
}

/// The magnetometer update: disturbance detection against the reference norm and dip angle,
/// acceptance of a new steady field, then the heading correction (rejected while disturbed).
fn update_mag(c: &Coeffs, s: &mut VqfState, mag: V) {
    if mag == V::ZERO {
        return;
    }
    let p = &c.p;
    let earth = s.quat_6d() * mag;
    if p.mag_dist_rejection_enabled {
        let norm = earth.length();
        s.mag_norm_dip = [norm, -(earth.z / norm).asin()];
        if let Some(f) = &c.mag_norm_dip_lp {
            s.mag_norm_dip = f.apply(&mut s.mag_norm_dip_lp, s.mag_norm_dip);
        }
        let [norm, dip] = s.mag_norm_dip;
        let (norm_th, dip_th) = (p.mag_norm_th as Real, p.mag_dip_th as Real * DEG);
        if (norm - s.mag_ref_norm).abs() < norm_th * s.mag_ref_norm
            && (dip - s.mag_ref_dip).abs() < dip_th
        {
            s.mag_undisturbed_t += c.mag_ts;
            if s.mag_undisturbed_t >= p.mag_min_undisturbed_time as Real {
                s.mag_dist_detected = false;
                s.mag_ref_norm += c.k_mag_ref * (norm - s.mag_ref_norm);
                s.mag_ref_dip += c.k_mag_ref * (dip - s.mag_ref_dip);
            }
        } else {
            s.mag_undisturbed_t = 0.0;
            s.mag_dist_detected = true;
        }
        if (norm - s.mag_candidate_norm).abs() < norm_th * s.mag_candidate_norm
            && (dip - s.mag_candidate_dip).abs() < dip_th
        {
            if s.rest_last_gyr_lp.length() >= p.mag_new_min_gyr as Real * DEG {
                s.mag_candidate_t += c.mag_ts;
            }
            s.mag_candidate_norm += c.k_mag_ref * (norm - s.mag_candidate_norm);
            s.mag_candidate_dip += c.k_mag_ref * (dip - s.mag_candidate_dip);
            let first = s.mag_ref_norm == 0.0 && s.mag_candidate_t >= p.mag_new_first_time as Real;
            if s.mag_dist_detected && (s.mag_candidate_t >= p.mag_new_time as Real || first) {
                s.mag_ref_norm = s.mag_candidate_norm;
                s.mag_ref_dip = s.mag_candidate_dip;
                s.mag_dist_detected = false;
                s.mag_undisturbed_t = p.mag_min_undisturbed_time as Real;
            }
        } else {
            s.mag_candidate_t = 0.0;
            s.mag_candidate_norm = norm;
            s.mag_candidate_dip = dip;
        }
    }
    // The heading error: the horizontal field should point north (+y).
    let disagreement = wrap(earth.x.atan2(earth.y) - s.delta);
    let mut k = c.k_mag;
    if p.mag_dist_rejection_enabled {
        if s.mag_dist_detected {
            if s.mag_reject_t <= p.mag_max_rejection_time as Real {
                s.mag_reject_t += c.mag_ts;
                k = 0.0;
            } else {
                k /= p.mag_rejection_factor as Real;
            }
        } else {
            let back = p.mag_rejection_factor as Real * c.mag_ts;
            s.mag_reject_t = (s.mag_reject_t - back).max(0.0);
        }
    }
    // The gain is at least 1/N at the N-th sample, so that the heading converges at once.
    if s.k_mag_init != 0.0 {
        k = k.max(s.k_mag_init);
        s.k_mag_init /= s.k_mag_init + 1.0;
        if s.k_mag_init * (p.tau_mag as Real) < c.mag_ts {
            s.k_mag_init = 0.0;
        }
    }
    s.delta = wrap(s.delta + k * disagreement);
}

/// Runs VQF over every recording of `batch` from its state in `states` (updated to the state
/// after its last sample), writing the orientation after each sample to `out` (9D with a
/// magnetometer, else 6D) and, if given, the bias estimate (rad/s, sensor frame) to `bias`,
/// both packed as the inputs. Recordings run in parallel; each is sequential, so results do not
/// depend on the thread count. Calling again with the next samples continues each recording
/// exactly.
///
/// # Errors
/// Lengths or offsets that do not fit ([`Error::LengthMismatch`], [`Error::InvalidParameter`]);
/// a bad sample time or parameter; a non-finite sample or state, as [`Error::InRecording`]
/// naming the recording and its row (that recording's state is then left as it was).
pub fn run(
    cfg: &VqfConfig,
    batch: &Batch<'_, V>,
    states: &mut [VqfState],
    out: &mut [Q],
    bias: Option<&mut [V]>,
) -> Result<()> {
    cfg.check()?;
    batch.check_layout(states.len(), out.len())?;
    if let Some(b) = &bias {
        crate::error::check_len("bias", b.len(), "accel", batch.accel.len())?;
    }
    for (r, s) in states.iter().enumerate() {
        if !s.is_finite() {
            return Err(Error::in_recording(
                r,
                Error::InvalidParameter {
                    name: "state",
                    reason: "every value of a VQF state must be finite".into(),
                },
            ));
        }
    }
    let c = Coeffs::of(cfg);
    // Each recording's output slices, split off in order.
    let mut slices = Vec::with_capacity(batch.recordings());
    let mut rest = out;
    let mut bias_rest = bias;
    for w in batch.offsets.windows(2) {
        let (head, tail) = rest.split_at_mut(w[1] - w[0]);
        rest = tail;
        let bias_head = match bias_rest.take() {
            Some(b) => {
                let (h, t) = b.split_at_mut(w[1] - w[0]);
                bias_rest = Some(t);
                Some(h)
            }
            None => None,
        };
        slices.push((head, bias_head));
    }
    slices
        .into_par_iter()
        .zip(states.par_iter_mut())
        .enumerate()
        .try_for_each(|(r, ((out, mut bias_out), state))| {
            let start = batch.offsets[r];
            // Work on a copy: a recording that fails leaves its state as it was.
            let mut s = *state;
            for (k, o) in out.iter_mut().enumerate() {
                let i = start + k;
                let (g, a) = (batch.gyro[i], batch.accel[i]);
                let m = batch.mag.map(|m| m[i]);
                let field = crate::filter::non_finite(
                    g.is_finite(),
                    a.is_finite(),
                    m.map(|m| m.is_finite()),
                );
                if let Some(field) = field {
                    return Err(Error::in_recording(r, Error::NonFinite { field, row: k }));
                }
                update_gyr(&c, &mut s, g);
                update_acc(&c, &mut s, a);
                let q = match m {
                    Some(m) => {
                        update_mag(&c, &mut s, m);
                        s.quat_9d()
                    }
                    None => s.quat_6d(),
                };
                *o = c.frame * q;
                if let Some(b) = bias_out.as_deref_mut() {
                    b[k] = s.bias;
                }
            }
            *state = s;
            Ok(())
        })
}
