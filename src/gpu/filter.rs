//! The orientation filters on the GPU: one recording per thread (`shaders/filter.wgsl`), run by
//! the per-recording driver (`records.rs`: short recordings together, long ones in windows with
//! their states carried).

use glam::{Quat, Vec3};

use super::Gpu;
use super::kernels::{Kernel, Params};
use super::records::PerRecording;
use crate::error::{Error, Result};
use crate::filter::{Batch, FilterConfig, FilterKind, FilterState};

impl Gpu {
    /// [`crate::filter::f32::run`] on the GPU, with the same contract: every recording of
    /// `batch` filtered from its state in `states` (updated), the orientation after each sample
    /// written to `out`.
    ///
    /// # Errors
    /// As [`crate::filter::f32::run`], plus [`Error::Gpu`].
    pub fn filter(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, Vec3>,
        states: &mut [FilterState<Quat, Vec3>],
        out: &mut [Quat],
    ) -> Result<()> {
        self.filter_with(cfg, batch, None, states, out, None)
    }

    /// [`Gpu::filter`] (or, with `steps`, [`Gpu::filter_steps`]) that also hands each
    /// recording's state to `observe` mid-call: after every window the driver streams (at least
    /// 256 samples, about 32 MiB of samples for all recordings running), as (recording, samples
    /// of it consumed so far in this call, the state after them). A recording's states arrive
    /// in order, the last after its last sample (equal to what `states` holds at the end), so
    /// a caller streaming a long recording can checkpoint it (resume with that state on the
    /// samples after it) or watch it converge. Each window then also reads the states back,
    /// 32 bytes per running recording.
    ///
    /// # Errors
    /// As [`Gpu::filter`] or [`Gpu::filter_steps`].
    pub fn filter_observed(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, Vec3>,
        steps: Option<&[f64]>,
        states: &mut [FilterState<Quat, Vec3>],
        out: &mut [Quat],
        mut observe: impl FnMut(usize, usize, &FilterState<Quat, Vec3>),
    ) -> Result<()> {
        if let Some(s) = steps {
            crate::imu::check_steps(s, batch.accel.len())?;
        }
        let mut words = |r: usize, done: usize, w: &[f32]| observe(r, done, &state_of(w));
        self.filter_with(cfg, batch, steps, states, out, Some(&mut words))
    }

    /// [`crate::filter::f32::run_steps`] on the GPU, with the same contract: [`Gpu::filter`]
    /// with each sample's own time step (`steps` packed as the inputs; `cfg.dt` not used),
    /// carried to the device as f32 in the sample's row.
    ///
    /// # Errors
    /// As [`crate::filter::f32::run_steps`], plus [`Error::Gpu`].
    pub fn filter_steps(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, Vec3>,
        steps: &[f64],
        states: &mut [FilterState<Quat, Vec3>],
        out: &mut [Quat],
    ) -> Result<()> {
        crate::imu::check_steps(steps, batch.accel.len())?;
        self.filter_with(cfg, batch, Some(steps), states, out, None)
    }

    /// The filter with `cfg.dt` (`steps` None) or each sample's own step.
    fn filter_with(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, Vec3>,
        steps: Option<&[f64]>,
        states: &mut [FilterState<Quat, Vec3>],
        out: &mut [Quat],
        observe: Option<super::records::Observer<'_>>,
    ) -> Result<()> {
        // The checks the CPU path makes, in the same order.
        cfg.check()?;
        batch.check_layout(states.len(), out.len())?;
        crate::filter::f32::check_states(states)?;
        for (field, data) in [
            ("gyro", Some(batch.gyro)),
            ("accel", Some(batch.accel)),
            ("mag", batch.mag),
        ] {
            if let Some(i) = data.and_then(|d| d.iter().position(|v| !v.is_finite())) {
                return Err(crate::filter::bad_sample(batch.offsets, field, i));
            }
        }
        let (mahony, gain, ki) = match cfg.kind {
            FilterKind::Madgwick { beta } => (false, beta, 0.0),
            FilterKind::Mahony { kp, ki } => (true, kp, ki),
        };
        let up = cfg.frame.gravity_reading(1.0).as_vec3();
        let north = match cfg.frame {
            crate::imu::EarthFrame::Enu => Vec3::Y,
            _ => Vec3::X,
        };
        let params = Params::filter(
            mahony,
            batch.mag.is_some(),
            steps.is_none().then_some(cfg.dt as f32),
            gain as f32,
            ki as f32,
            up,
            north,
        );
        let job = PerRecording {
            kernel: Kernel::Filter,
            params,
            offsets: batch.offsets,
            // The sample's own step, when given, as a tenth value of its row.
            in_width: if steps.is_some() { 10 } else { 9 },
            out_width: 4,
            state_width: 8,
            constants: &[],
        };
        let mut words: Vec<f32> = states
            .iter()
            .flat_map(|s| {
                // As the CPU's `run` starts (a caller's initial normalized, a carried state as
                // it is), once per call, not per window.
                let q = crate::filter::f32::resumed(s.q).to_array();
                let e = s.integral.to_array();
                [q[0], q[1], q[2], q[3], e[0], e[1], e[2], 0.0]
            })
            .collect();
        self.per_recording_observed(
            &job,
            |r, k, row| {
                let i = batch.offsets[r] + k;
                let m = batch.mag.map_or(Vec3::ZERO, |m| m[i]);
                row[..3].copy_from_slice(&batch.gyro[i].to_array());
                row[3..6].copy_from_slice(&batch.accel[i].to_array());
                row[6..9].copy_from_slice(&m.to_array());
                if let Some(s) = steps {
                    row[9] = s[i] as f32;
                }
            },
            &mut words,
            bytemuck::cast_slice_mut(out),
            observe,
        )?;
        for (state, w) in states.iter_mut().zip(words.chunks_exact(8)) {
            *state = state_of(w);
        }
        if out.iter().any(|q| !q.is_finite()) {
            return Err(Error::Gpu(format!(
                "{}: the filter returned non-finite orientations",
                self.report.name
            )));
        }
        Ok(())
    }
}

/// A filter state from its eight words on the device (q as xyzw, the integral, a pad).
fn state_of(w: &[f32]) -> FilterState<Quat, Vec3> {
    FilterState {
        q: Quat::from_xyzw(w[0], w[1], w[2], w[3]),
        integral: Vec3::new(w[4], w[5], w[6]),
    }
}
