//! VQF on the GPU: one recording per thread (`shaders/vqf.wgsl`), run by the per-recording
//! driver (`records.rs`: short recordings together, long ones in windows with their states
//! carried on the device). The coefficients are the CPU's own ([`Coeffs::of`], in f64), split
//! into df32 pairs where the kernel filters in df32, and uploaded once per call; the state
//! travels as [`VqfState`] (the f32 CPU path's), its f64 filter values as df32 pairs, so that
//! a recording can go on from either engine.

use glam::{Quat, Vec3};

use super::Gpu;
use super::kernels::{Kernel, Params, split_f64};
use super::records::PerRecording;
use crate::error::{Error, Result};
use crate::filter::Batch;
use crate::filter::vqf::f32::VqfState;
use crate::filter::vqf::f64::{Coeffs, Filter};
use crate::filter::vqf::{LowPass, VqfConfig};

/// f32 values of one recording's state on the device (`SW` in shaders/vqf.wgsl).
const STATE_WORDS: usize = 188;
/// f32 values of the coefficients (the `C_*` offsets of shaders/vqf.wgsl, then the frame).
const COEF_WORDS: usize = 92;

impl Gpu {
    /// [`crate::filter::vqf::f32::run`] on the GPU, with the same contract: every recording of
    /// `batch` filtered from its state in `states` (updated), the orientation after each sample
    /// written to `out` (9D with `batch.mag`, else 6D), the bias estimate (rad/s) to `bias` if
    /// given. The inputs are checked before anything runs: on an error no state changes.
    ///
    /// # Errors
    /// As [`crate::filter::vqf::f32::run`], plus [`Error::Gpu`].
    pub fn vqf(
        &self,
        cfg: &VqfConfig,
        batch: &Batch<'_, Vec3>,
        states: &mut [VqfState],
        out: &mut [Quat],
        bias: Option<&mut [Vec3]>,
    ) -> Result<()> {
        // The checks the CPU path makes, in the same order.
        cfg.check()?;
        batch.check_layout(states.len(), out.len())?;
        if let Some(b) = &bias {
            crate::error::check_len("bias", b.len(), "accel", batch.accel.len())?;
        }
        if let Some(r) = states.iter().position(|s| !s.is_finite()) {
            return Err(Error::in_recording(
                r,
                Error::InvalidParameter {
                    name: "state",
                    reason: "every value of a VQF state must be finite".into(),
                },
            ));
        }
        // The first non-finite sample in packed order, its sensors in the CPU's order.
        let n = batch.accel.len();
        let bad = (0..n).find_map(|i| {
            crate::filter::non_finite(
                batch.gyro[i].is_finite(),
                batch.accel[i].is_finite(),
                batch.mag.map(|m| m[i].is_finite()),
            )
            .map(|field| (field, i))
        });
        if let Some((field, i)) = bad {
            return Err(crate::filter::bad_sample(batch.offsets, field, i));
        }
        let p = &cfg.params;
        let flags = batch.mag.is_some() as u32
            | (bias.is_some() as u32) << 1
            | (p.motion_bias_est_enabled as u32) << 2
            | (p.rest_bias_est_enabled as u32) << 3
            | (p.mag_dist_rejection_enabled as u32) << 4
            | ((p.mag_current_tau > 0.0) as u32) << 5;
        let constants = coefficients(cfg);
        let out_width = if bias.is_some() { 8 } else { 4 };
        let job = PerRecording {
            kernel: Kernel::Vqf,
            params: Params::vqf(flags),
            offsets: batch.offsets,
            in_width: 9,
            out_width,
            state_width: STATE_WORDS,
            constants: &constants,
        };
        let mut words: Vec<f32> = states.iter().flat_map(state_words).collect();
        let fill = |r: usize, k: usize, row: &mut [f32]| {
            let i = batch.offsets[r] + k;
            row[..3].copy_from_slice(&batch.gyro[i].to_array());
            row[3..6].copy_from_slice(&batch.accel[i].to_array());
            let m = batch.mag.map_or(Vec3::ZERO, |m| m[i]);
            row[6..9].copy_from_slice(&m.to_array());
        };
        match bias {
            None => {
                self.per_recording(&job, fill, &mut words, bytemuck::cast_slice_mut(&mut *out))?
            }
            Some(bias) => {
                // Two vec4 per sample: the orientation, then the bias.
                let mut rows = vec![0.0f32; 8 * n];
                self.per_recording(&job, fill, &mut words, &mut rows)?;
                for ((row, q), b) in rows.chunks_exact(8).zip(out.iter_mut()).zip(bias) {
                    *q = Quat::from_xyzw(row[0], row[1], row[2], row[3]);
                    *b = Vec3::new(row[4], row[5], row[6]);
                }
            }
        }
        // Checked before the states are taken: on an error no state changes.
        if out.iter().any(|q| !q.is_finite()) {
            return Err(Error::Gpu(format!(
                "{}: VQF returned non-finite orientations",
                self.report.name
            )));
        }
        for (state, w) in states.iter_mut().zip(words.chunks_exact(STATE_WORDS)) {
            *state = state_from_words(w);
        }
        Ok(())
    }
}

/// The samples a filter averages before it starts: the first count N with N·ts ≥ τ (the CPU's
/// test, in f64).
fn start_count(f: &Filter) -> f64 {
    let mut n = (f.tau / f.ts).ceil().max(1.0);
    while n > 1.0 && (n - 1.0) * f.ts >= f.tau {
        n -= 1.0;
    }
    while n * f.ts < f.tau {
        n += 1.0;
    }
    n
}

/// A filter's 16 coefficients: b0, b1, b2, a1, a2, 1 − b0, b2 − a2 as df32 pairs, then its
/// start count.
fn filter_words(f: &Filter) -> [f32; 16] {
    let [b0, b1, b2] = f.b;
    let [a1, a2] = f.a;
    let mut w = [0.0; 16];
    for (k, x) in [b0, b1, b2, a1, a2, 1.0 - b0, b2 - a2]
        .into_iter()
        .enumerate()
    {
        (w[2 * k], w[2 * k + 1]) = split_f64(x);
    }
    w[14] = start_count(f) as f32;
    w
}

/// The kernel's coefficients (the `C_*` layout of shaders/vqf.wgsl), from the CPU's f64
/// [`Coeffs`].
fn coefficients(cfg: &VqfConfig) -> Vec<f32> {
    let c = Coeffs::of(cfg);
    let p = &c.p;
    let deg = std::f64::consts::PI / 180.0;
    let mut w = Vec::with_capacity(COEF_WORDS);
    w.extend(filter_words(&c.acc_lp));
    w.extend(filter_words(&c.rest_gyr_lp));
    w.extend(filter_words(&c.rest_acc_lp));
    w.extend(c.mag_norm_dip_lp.as_ref().map_or([0.0; 16], filter_words));
    let scalars = [
        c.gyr_ts,
        c.acc_ts,
        c.mag_ts,
        c.k_mag,
        c.k_mag_ref,
        c.bias_p0,
        c.bias_v,
        c.bias_motion_w,
        c.bias_vertical_w,
        c.bias_rest_w,
        c.bias_clip,
        p.rest_th_gyr * deg,
        p.rest_th_acc,
        p.rest_min_t,
        p.mag_norm_th,
        p.mag_dip_th * deg,
        p.mag_new_time,
        p.mag_new_first_time,
        p.mag_new_min_gyr * deg,
        p.mag_min_undisturbed_time,
        p.mag_max_rejection_time,
        p.mag_rejection_factor,
        p.tau_mag,
        0.0,
    ];
    w.extend(scalars.map(|x| x as f32));
    w.extend(c.frame.as_quat().to_array());
    debug_assert_eq!(w.len(), COEF_WORDS);
    w
}

/// A low-pass filter's state in the kernel's layout: count, started, the sums and the delay
/// lines as df32 pairs.
fn push_low_pass<const N: usize>(w: &mut Vec<f32>, lp: &LowPass<N>) {
    w.push(lp.count as f32);
    w.push(lp.started as u32 as f32);
    for &s in &lp.sum {
        let (hi, lo) = split_f64(s);
        w.extend([hi, lo]);
    }
    for z in &lp.z {
        for &v in z {
            let (hi, lo) = split_f64(v);
            w.extend([hi, lo]);
        }
    }
}

fn read_low_pass<const N: usize>(w: &[f32]) -> LowPass<N> {
    let pair = |i: usize| f64::from(w[i]) + f64::from(w[i + 1]);
    LowPass {
        count: f64::from(w[0]),
        started: w[1] != 0.0,
        sum: std::array::from_fn(|i| pair(2 + 2 * i)),
        z: std::array::from_fn(|i| {
            let at = 2 + 2 * N + 4 * i;
            [pair(at), pair(at + 2)]
        }),
    }
}

/// One recording's state in the kernel's layout (the `S_*` offsets of shaders/vqf.wgsl).
fn state_words(s: &VqfState) -> Vec<f32> {
    let flag = |b: bool| b as u32 as f32;
    let mut w = Vec::with_capacity(STATE_WORDS);
    w.extend(s.gyr_quat.to_array());
    w.extend(s.acc_quat.to_array());
    w.extend([
        s.delta,
        flag(s.rest_detected),
        flag(s.mag_dist_detected),
        s.k_mag_init,
    ]);
    w.extend(s.bias.to_array());
    w.extend(s.bias_p.to_cols_array());
    w.extend(s.last_acc_lp.to_array());
    w.extend(s.rest_last_gyr_lp.to_array());
    w.extend(s.rest_last_acc_lp.to_array());
    w.extend([
        s.rest_t,
        s.mag_ref_norm,
        s.mag_ref_dip,
        s.mag_undisturbed_t,
        s.mag_reject_t,
        s.mag_candidate_norm,
        s.mag_candidate_dip,
        s.mag_candidate_t,
        s.mag_norm_dip[0],
        s.mag_norm_dip[1],
        0.0,
    ]);
    debug_assert_eq!(w.len(), 44);
    push_low_pass(&mut w, &s.acc_lp);
    push_low_pass(&mut w, &s.rest_gyr_lp);
    push_low_pass(&mut w, &s.rest_acc_lp);
    push_low_pass(&mut w, &s.motion_bias_lp);
    push_low_pass(&mut w, &s.mag_norm_dip_lp);
    push_low_pass(&mut w, &s.motion_r_lp);
    debug_assert_eq!(w.len(), STATE_WORDS);
    w
}

/// The state back from the kernel's layout.
fn state_from_words(w: &[f32]) -> VqfState {
    let v3 = |i: usize| Vec3::new(w[i], w[i + 1], w[i + 2]);
    let q = |i: usize| Quat::from_xyzw(w[i], w[i + 1], w[i + 2], w[i + 3]);
    VqfState {
        gyr_quat: q(0),
        acc_quat: q(4),
        delta: w[8],
        rest_detected: w[9] != 0.0,
        mag_dist_detected: w[10] != 0.0,
        k_mag_init: w[11],
        bias: v3(12),
        bias_p: glam::Mat3::from_cols_slice(&w[15..24]),
        last_acc_lp: v3(24),
        rest_last_gyr_lp: v3(27),
        rest_last_acc_lp: v3(30),
        rest_t: w[33],
        mag_ref_norm: w[34],
        mag_ref_dip: w[35],
        mag_undisturbed_t: w[36],
        mag_reject_t: w[37],
        mag_candidate_norm: w[38],
        mag_candidate_dip: w[39],
        mag_candidate_t: w[40],
        mag_norm_dip: [w[41], w[42]],
        acc_lp: read_low_pass(&w[44..64]),
        rest_gyr_lp: read_low_pass(&w[64..84]),
        rest_acc_lp: read_low_pass(&w[84..104]),
        motion_bias_lp: read_low_pass(&w[104..118]),
        mag_norm_dip_lp: read_low_pass(&w[118..132]),
        motion_r_lp: read_low_pass(&w[132..188]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::vqf::VqfParams;
    use crate::imu::EarthFrame;

    /// A state goes to the kernel's words and back unchanged, its f64 filter values exactly
    /// (a df32 pair holds 48 bits; these have fewer).
    #[test]
    fn a_state_survives_its_trip_through_the_kernel_layout() {
        let cfg = VqfConfig::new(VqfParams::default(), 0.01, EarthFrame::Enu);
        let mut s = VqfState::new(&cfg);
        s.gyr_quat = Quat::from_xyzw(0.1, 0.2, 0.3, 0.9);
        s.delta = 0.7;
        s.rest_detected = true;
        s.bias = Vec3::new(1e-3, -2e-3, 3e-3);
        s.mag_norm_dip = [48.0, 0.9];
        s.acc_lp.count = 300.0;
        s.acc_lp.started = true;
        s.acc_lp.z[2] = [9.80665 + 1.0 / 3.0 * 1e-9, -1.25];
        s.motion_r_lp.z[8][1] = 0.5 + 2f64.powi(-40);
        s.mag_norm_dip_lp.sum[1] = 17.25;
        let w = state_words(&s);
        assert_eq!(w.len(), STATE_WORDS);
        let back = state_from_words(&w);
        assert_eq!(back.motion_r_lp.z[8][1], s.motion_r_lp.z[8][1]);
        assert!((back.acc_lp.z[2][0] - s.acc_lp.z[2][0]).abs() <= 2e-15 * 9.81);
        let mut exact = s;
        exact.acc_lp.z[2][0] = back.acc_lp.z[2][0];
        assert_eq!(back, exact);
    }

    #[test]
    fn the_start_count_is_the_first_that_spans_the_time_constant() {
        let f = |tau: f64, ts: f64| Filter {
            b: [0.0; 3],
            a: [0.0; 2],
            tau,
            ts,
        };
        assert_eq!(start_count(&f(3.0, 0.01)), 300.0);
        assert_eq!(start_count(&f(0.001, 0.01)), 1.0);
        let odd = f(0.5, 1.0 / 285.7);
        let n = start_count(&odd);
        assert!(n * odd.ts >= odd.tau && (n - 1.0) * odd.ts < odd.tau);
        assert_eq!(
            coefficients(&VqfConfig::new(VqfParams::default(), 0.01, EarthFrame::Ned)).len(),
            COEF_WORDS
        );
    }
}
