//! Orientation filters over many recordings at once (the library's batch filters): Madgwick and
//! Mahony (`filter`, on the engine `backend=` picks) and VQF (`vqf`, with the gyro bias).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use quatflux::filter::vqf::VqfParams;
use quatflux::imu::EarthFrame;

/// `frame=` of the results, as the command's `--frame enu|nwu|ned`.
pub fn earth_frame(name: &str) -> PyResult<EarthFrame> {
    match name {
        "enu" => Ok(EarthFrame::Enu),
        "nwu" => Ok(EarthFrame::Nwu),
        "ned" => Ok(EarthFrame::Ned),
        _ => Err(PyValueError::new_err(format!(
            "frame={name:?}: expected \"enu\", \"nwu\" or \"ned\""
        ))),
    }
}

/// VQF's parameters from a dict of the library's (and the `vqf` package's snake_case) names,
/// the defaults for those not given; an unknown name is a `TypeError`.
pub fn vqf_params(d: Option<&Bound<'_, PyDict>>) -> PyResult<VqfParams> {
    let mut p = VqfParams::default();
    let Some(d) = d else { return Ok(p) };
    macro_rules! fields {
        ($key:ident, $value:ident; $($float:ident),*; $($flag:ident),*) => {
            match $key.as_str() {
                $(stringify!($float) => p.$float = $value.extract()?,)*
                $(stringify!($flag) => p.$flag = $value.extract()?,)*
                other => {
                    return Err(PyTypeError::new_err(format!(
                        "unknown VQF parameter {other:?}"
                    )))
                }
            }
        };
    }
    for (key, value) in d.iter() {
        let key: String = key.extract()?;
        fields!(key, value;
            tau_acc, tau_mag, bias_sigma_init, bias_forgetting_time, bias_clip,
            bias_sigma_motion, bias_vertical_forgetting_factor, bias_sigma_rest, rest_min_t,
            rest_filter_tau, rest_th_gyr, rest_th_acc, mag_current_tau, mag_ref_tau,
            mag_norm_th, mag_dip_th, mag_new_time, mag_new_first_time, mag_new_min_gyr,
            mag_min_undisturbed_time, mag_max_rejection_time, mag_rejection_factor;
            motion_bias_est_enabled, rest_bias_est_enabled, mag_dist_rejection_enabled);
    }
    Ok(p)
}

/// The error of a batch of one recording without the recording's index.
fn batch_error(e: quatflux::Error, recordings: usize) -> quatflux::Error {
    match recordings {
        1 => crate::imu::sole_recording(e),
        _ => e,
    }
}

macro_rules! bindings {
    () => {
        use crate::common::{input, output, rows, scalars, to_py, with_rows_mut};
        use crate::filters::{batch_error, earth_frame, vqf_params};
        use crate::imu::Precision;
        use pyo3::prelude::*;
        use pyo3::types::PyDict;
        use quatflux::filter::vqf::VqfConfig;
        use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState};

        /// Madgwick ("madgwick", `beta`) or Mahony ("mahony", `kp`, `ki`) over the recordings
        /// starting at `offsets` (R+1 offsets, 0 to N), each from its row of `initial` (R,4),
        /// on the even step `dt` or each sample's `steps` (N,) float64; orientations into
        /// `out` (N,4).
        #[pyfunction]
        #[allow(clippy::too_many_arguments)]
        #[pyo3(signature = (kind, beta, kp, ki, gyro, accel, mag, offsets, dt, steps, frame, initial, out, backend))]
        pub fn filter(
            py: Python<'_>,
            kind: &str,
            beta: f64,
            kp: f64,
            ki: f64,
            gyro: &Bound<'_, PyAny>,
            accel: &Bound<'_, PyAny>,
            mag: Option<&Bound<'_, PyAny>>,
            offsets: Vec<usize>,
            dt: f64,
            steps: Option<&Bound<'_, PyAny>>,
            frame: &str,
            initial: &Bound<'_, PyAny>,
            out: &Bound<'_, PyAny>,
            backend: &str,
        ) -> PyResult<()> {
            let kind = match kind {
                "madgwick" => FilterKind::Madgwick { beta },
                "mahony" => FilterKind::Mahony { kp, ki },
                _ => {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!(
                        "filter {kind:?}: expected \"madgwick\" or \"mahony\""
                    )));
                }
            };
            let cfg = FilterConfig::new(kind, dt, earth_frame(frame)?);
            let g = input::<Real>(gyro, "gyro")?;
            let a = input::<Real>(accel, "accel")?;
            let m = mag.map(|m| input::<Real>(m, "mag")).transpose()?;
            let s = steps.map(|s| input::<f64>(s, "times")).transpose()?;
            let init = input::<Real>(initial, "initial")?;
            let mut o = output::<Real>(out, "out")?;
            let o = o.as_slice_mut()?;
            let recordings = offsets.len().saturating_sub(1);
            // The GPU runs one recording per thread: worth it for many recordings, so `auto`
            // weighs their count, not the samples.
            let f = facade(backend, recordings)?;
            let g = rows::<Real, Vec3>(scalars(&g));
            let a = rows::<Real, Vec3>(scalars(&a));
            let m = m.as_ref().map(|m| rows::<Real, Vec3>(scalars(m)));
            let s = s.as_ref().map(|s| scalars(s));
            let mut states: Vec<FilterState<Quat, Vec3>> = rows::<Real, Quat>(scalars(&init))
                .iter()
                .map(|&q| FilterState::<Quat, Vec3>::new(q))
                .collect();
            py.detach(|| {
                let batch = Batch {
                    offsets: &offsets,
                    gyro: &g,
                    accel: &a,
                    mag: m.as_deref(),
                };
                with_rows_mut(o, |o: &mut [Quat]| match s {
                    Some(s) => f.filter_steps(&cfg, &batch, s, &mut states, o),
                    None => f.filter(&cfg, &batch, &mut states, o),
                })
            })
            .map_err(|e| to_py(batch_error(e, recordings)))
        }

        /// VQF (`params`: a dict of its parameters) over the recordings starting at `offsets`
        /// (R+1 offsets, 0 to N) at sample time `dt`: orientations into `out` (N,4), the gyro
        /// bias estimates (rad/s) into `bias` (N,3). 6D when `mag` is None.
        #[pyfunction]
        #[allow(clippy::too_many_arguments)]
        #[pyo3(signature = (params, gyro, accel, mag, offsets, dt, frame, out, bias, backend))]
        pub fn vqf(
            py: Python<'_>,
            params: Option<&Bound<'_, PyDict>>,
            gyro: &Bound<'_, PyAny>,
            accel: &Bound<'_, PyAny>,
            mag: Option<&Bound<'_, PyAny>>,
            offsets: Vec<usize>,
            dt: f64,
            frame: &str,
            out: &Bound<'_, PyAny>,
            bias: &Bound<'_, PyAny>,
            backend: &str,
        ) -> PyResult<()> {
            let cfg = VqfConfig::new(vqf_params(params)?, dt, earth_frame(frame)?);
            let g = input::<Real>(gyro, "gyro")?;
            let a = input::<Real>(accel, "accel")?;
            let m = mag.map(|m| input::<Real>(m, "mag")).transpose()?;
            let mut o = output::<Real>(out, "out")?;
            let o = o.as_slice_mut()?;
            let mut b = output::<Real>(bias, "bias")?;
            let b = b.as_slice_mut()?;
            let g = rows::<Real, Vec3>(scalars(&g));
            let a = rows::<Real, Vec3>(scalars(&a));
            let m = m.as_ref().map(|m| rows::<Real, Vec3>(scalars(m)));
            let recordings = offsets.len().saturating_sub(1);
            // One recording per GPU thread, as `filter`: `auto` weighs the recordings.
            let f = facade(backend, recordings)?;
            let mut states = vec![<Real as Precision>::vqf_state(&cfg); recordings];
            py.detach(|| {
                let batch = Batch {
                    offsets: &offsets,
                    gyro: &g,
                    accel: &a,
                    mag: m.as_deref(),
                };
                with_rows_mut(o, |o: &mut [Quat]| {
                    with_rows_mut(b, |b: &mut [Vec3]| {
                        f.vqf(&cfg, &batch, &mut states, o, Some(b))
                    })
                })
            })
            .map_err(|e| to_py(batch_error(e, recordings)))
        }

        /// Adds this module's functions to `m`.
        pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
            m.add_function(wrap_pyfunction!(filter, m)?)?;
            m.add_function(wrap_pyfunction!(vqf, m)?)?;
            Ok(())
        }
    };
}

crate::precision!(f32, bindings, f32);
crate::precision!(f64, bindings, f64);
