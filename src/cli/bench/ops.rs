//! The operations `quatflux bench` times: their inputs, f64 references and timed runs.

use anyhow::{Result, bail};
use glam::{DMat3, DQuat, DVec3, DVec4, Mat3, Quat, Vec3, Vec4};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::{Gpu, Kernel};
use quatflux::imu::{ImuConfig, Orientation};

use super::generated::TABLE;
use quatflux::{AngleUnit, Frame};

/// An operation that `quatflux bench` times: one of the library's table, its entry generated
/// (`generated.rs`), or one whose entry is written here (several kernel passes, or a parameter
/// the generated entries do not draw).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operation {
    /// The entry at this index of `generated::TABLE`.
    Table(usize),
    RotateAll,
    Chain,
    Integrate,
    Imu,
    /// The entry at this index of `hand::EXTRA` (the hand-written entries).
    Extra(usize),
}

impl Operation {
    /// Every operation: the table's generated entries in table order, then the hand-written.
    pub fn all() -> Vec<Operation> {
        let table = TABLE
            .iter()
            .enumerate()
            .filter(|(_, e)| e.is_some())
            .map(|(i, _)| Operation::Table(i));
        table
            .chain([
                Operation::RotateAll,
                Operation::Chain,
                Operation::Integrate,
                Operation::Imu,
            ])
            .chain((0..super::hand::EXTRA.len()).map(Operation::Extra))
            .collect()
    }

    /// Its name in `--ops`, the table and the JSON records.
    pub fn name(self) -> &'static str {
        match self {
            Operation::Table(i) => TABLE[i].as_ref().expect("a generated entry").name,
            Operation::RotateAll => "rotate_all",
            Operation::Chain => "chain",
            Operation::Integrate => "integrate",
            Operation::Imu => "imu",
            Operation::Extra(i) => super::hand::EXTRA[i].0,
        }
    }

    /// The operation of a name.
    pub fn from_name(name: &str) -> Result<Operation> {
        match Operation::all().into_iter().find(|op| op.name() == name) {
            Some(op) => Ok(op),
            None => {
                let names: Vec<&str> = Operation::all().into_iter().map(Operation::name).collect();
                bail!(
                    "unknown operation {name:?}: expected some of {}",
                    names.join(",")
                )
            }
        }
    }
}

/// The inputs of every operation at one size, drawn once from a fixed seed.
pub struct Inputs {
    pub(super) q: Vec<Quat>,
    pub(super) q64: Vec<DQuat>,
    pub(super) b: Vec<Quat>,
    pub(super) b64: Vec<DQuat>,
    pub(super) v: Vec<Vec3>,
    pub(super) v64: Vec<DVec3>,
    /// Small rates for integration (rad/s).
    pub(super) w: Vec<Vec3>,
    pub(super) w64: Vec<DVec3>,
    /// Axis–angle rows (unit axis, angle in [0, π]) and rotation matrices of `q`.
    pub(super) aa: Vec<Vec4>,
    pub(super) aa64: Vec<DVec4>,
    pub(super) m: Vec<Mat3>,
    pub(super) m64: Vec<DMat3>,
}

/// The inputs at `n` rows, from a seed that depends on `n` only.
pub fn random_inputs(n: usize) -> Inputs {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(n as u64 ^ 0x9e37_79b9);
    let mut g = || rng.sample::<f64, _>(StandardNormal);
    let q64: Vec<DQuat> = (0..n)
        .map(|_| DQuat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect();
    let b64: Vec<DQuat> = (0..n)
        .map(|_| DQuat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect();
    let v64: Vec<DVec3> = (0..n).map(|_| DVec3::new(g(), g(), g())).collect();
    let w64: Vec<DVec3> = (0..n).map(|_| DVec3::new(g(), g(), g()) * 0.5).collect();
    let mut aa64 = vec![DVec4::ZERO; n];
    c64::quat_to_axis_angle(&q64, AngleUnit::Radians, &mut aa64).expect("unit quaternions");
    let mut m64 = vec![DMat3::IDENTITY; n];
    c64::quat_to_matrix(&q64, &mut m64).expect("unit quaternions");
    Inputs {
        aa: aa64.iter().map(|x| x.as_vec4()).collect(),
        m: m64.iter().map(|x| x.as_mat3()).collect(),
        aa64,
        m64,
        q: q64.iter().map(|x| x.as_quat()).collect(),
        b: b64.iter().map(|x| x.as_quat()).collect(),
        v: v64.iter().map(|x| x.as_vec3()).collect(),
        w: w64.iter().map(|x| x.as_vec3()).collect(),
        q64,
        b64,
        v64,
        w64,
    }
}

/// Largest difference between two flat outputs (quaternions compared up to sign).
pub fn max_diff(got: &[f32], want: &[f64], quats: bool) -> f64 {
    if quats {
        got.chunks(4)
            .zip(want.chunks(4))
            .map(|(g, w)| {
                let plus = g
                    .iter()
                    .zip(w)
                    .map(|(a, b)| (*a as f64 - b).abs())
                    .fold(0.0, f64::max);
                let minus = g
                    .iter()
                    .zip(w)
                    .map(|(a, b)| (*a as f64 + b).abs())
                    .fold(0.0, f64::max);
                plus.min(minus)
            })
            .fold(0.0, f64::max)
    } else {
        got.iter()
            .zip(want)
            .map(|(a, b)| (*a as f64 - b).abs())
            .fold(0.0, f64::max)
    }
}

/// One operation: its bytes per element, the f64 reference (flat), a run on a backend into an
/// output allocated once (so the timing holds no allocation or first-touch page faults), and the
/// last output, flat, for the check (outside the timing).
pub struct Op<'a> {
    /// Bytes read and written per element.
    pub bytes: (usize, usize),
    /// The GPU kernel that does the work, for the kernel-only time (elementwise ones).
    pub kernel: Option<(quatflux::gpu::Kernel, usize)>,
    /// Whether the output is quaternions (compared up to sign).
    pub quats: bool,
    /// The largest difference from the reference that passes the check.
    pub tolerance: f64,
    pub reference: Vec<f64>,
    pub run: Run<'a>,
    /// The last run's output, flat.
    pub output: Box<dyn Fn() -> Vec<f32> + 'a>,
}

/// One timed call of an operation on a backend (`None`: the CPU engine).
pub type Run<'a> = Box<dyn Fn(Option<&Gpu>) -> quatflux::Result<()> + 'a>;

/// An output buffer shared by an operation's `run` and `output`.
pub type SharedOutput<T> = std::rc::Rc<std::cell::RefCell<Vec<T>>>;

/// A shared output of `n` elements, filled with `fill`.
pub(super) fn shared_output<T: Clone>(n: usize, fill: T) -> SharedOutput<T> {
    std::rc::Rc::new(std::cell::RefCell::new(vec![fill; n]))
}

/// The reader of a shared output, as flat f32 (the `output` of an `Op`).
pub(super) fn flat_reader<'a, T: bytemuck::Pod + 'a>(
    o: &SharedOutput<T>,
) -> Box<dyn Fn() -> Vec<f32> + 'a> {
    let o = o.clone();
    Box::new(move || flat_f32(&o.borrow()))
}

/// The f32 components of f32 values (vectors, quaternions, matrices), in memory order.
fn flat_f32<T: bytemuck::Pod>(x: &[T]) -> Vec<f32> {
    bytemuck::cast_slice(x).to_vec()
}

/// The f64 components of f64 values, in memory order.
pub(super) fn flat_f64<T: bytemuck::Pod>(x: &[T]) -> Vec<f64> {
    bytemuck::cast_slice(x).to_vec()
}

/// Prepares an operation at the inputs' size: its f64 reference computed, its output allocated.
pub fn prepare(op: Operation, input: &Inputs) -> Result<Op<'_>> {
    let n = input.q.len();
    let imu_cfg = ImuConfig {
        dt: 0.005,
        ..Default::default()
    };
    Ok(match op {
        Operation::Table(i) => (TABLE[i].as_ref().expect("a generated entry").prepare)(input)?,
        Operation::Extra(i) => (super::hand::EXTRA[i].1)(input)?,
        Operation::RotateAll => {
            let mut r = vec![DVec3::ZERO; n];
            c64::rotate_all(DQuat::from_rotation_y(0.7), &input.v64, &mut r)?;
            let buffer = shared_output(n, Vec3::ZERO);
            let output = flat_reader(&buffer);
            Op {
                bytes: (12, 12),
                kernel: Some((Kernel::RotateAll, 1)),
                quats: false,
                tolerance: 1e-5,
                reference: flat_f64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = buffer.borrow_mut();
                    let q = Quat::from_rotation_y(0.7);
                    match gpu {
                        Some(g) => g.rotate_all(q, &input.v, &mut o[..])?,
                        None => c32::rotate_all(q, &input.v, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        Operation::Chain => {
            // Rows of 4: n/4 chains of the first n quaternions.
            let rows = n / 4;
            let mut r = vec![DQuat::IDENTITY; rows];
            c64::chain(&input.q64[..rows * 4], 4, &mut r)?;
            let buffer = shared_output(rows, Quat::IDENTITY);
            let output = flat_reader(&buffer);
            Op {
                bytes: (16, 4),
                kernel: Some((Kernel::Chain, 4)),
                quats: true,
                tolerance: 1e-5,
                reference: flat_f64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = buffer.borrow_mut();
                    match gpu {
                        Some(g) => g.chain(&input.q[..rows * 4], 4, &mut o[..])?,
                        None => c32::chain(&input.q[..rows * 4], 4, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        Operation::Integrate => {
            let mut dq = vec![DQuat::IDENTITY; n];
            c64::gyro_to_delta(&input.w64, 0.005, &mut dq)?;
            let mut r = vec![DQuat::IDENTITY; n];
            c64::prefix_product_sequential(&dq, DQuat::IDENTITY, Frame::Body, &mut r)?;
            let buffer = shared_output(n, Quat::IDENTITY);
            let output = flat_reader(&buffer);
            Op {
                bytes: (12, 16),
                kernel: None,
                quats: true,
                tolerance: 2e-2, // f32 drift over up to millions of steps of random rates
                reference: flat_f64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = buffer.borrow_mut();
                    match gpu {
                        Some(g) => g.integrate_gyro(
                            &input.w,
                            0.005,
                            Quat::IDENTITY,
                            Frame::Body,
                            &mut o[..],
                        )?,
                        None => {
                            // Increments into the output, then the scan in place.
                            c32::gyro_to_delta(&input.w, 0.005, &mut o[..])?;
                            c32::prefix_product_in_place(&mut o[..], Quat::IDENTITY, Frame::Body)?;
                        }
                    }
                    Ok(())
                }),
            }
        }
        Operation::Imu => {
            // Orientation from the gyro, accelerometer = the vectors (m/s²); checked on the
            // orientation column (the double integral of random input is not a useful check).
            let r = quatflux::imu::process_f64(
                Orientation::Gyro,
                &input.w64,
                &input.v64,
                None,
                &imu_cfg,
            )?;
            // The CPU path writes into a track allocated outside the timing (`process_into`), as
            // every other op writes into its preallocated output; the GPU path returns its track.
            let last = shared_output(0, Quat::IDENTITY);
            let track =
                std::rc::Rc::new(std::cell::RefCell::new(quatflux::imu::ImuTrack::default()));
            // The latest run's orientations: the GPU's copied into `last`, the CPU's read in place.
            let output: Box<dyn Fn() -> Vec<f32>> = {
                let (last, track) = (last.clone(), track.clone());
                Box::new(move || {
                    let l = last.borrow();
                    if l.is_empty() {
                        flat_f32(&track.borrow().orientation)
                    } else {
                        flat_f32(&l)
                    }
                })
            };
            Op {
                bytes: (24, 40),
                kernel: None,
                quats: true,
                tolerance: 2e-2,
                reference: flat_f64(&r.orientation),
                output,
                run: Box::new(move |gpu| {
                    match gpu {
                        Some(g) => {
                            let t = g.imu(Orientation::Gyro, &input.w, &input.v, None, &imu_cfg)?;
                            *last.borrow_mut() = t.orientation;
                        }
                        None => {
                            let mut t = track.borrow_mut();
                            quatflux::imu::process_into(
                                Orientation::Gyro,
                                &input.w,
                                &input.v,
                                None,
                                &imu_cfg,
                                &mut t,
                            )?;
                            last.borrow_mut().clear();
                        }
                    }
                    Ok(())
                }),
            }
        }
    })
}
