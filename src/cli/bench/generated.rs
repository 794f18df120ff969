//! The bench entries generated from the library's operation table (`quatflux::elementwise_ops!`):
//! one for every operation that is one kernel. Each draws its inputs by type from the shared
//! fixed-seed inputs, takes the f64 CPU engine's result as its reference, and times the f32 engine
//! (the CPU engine, or the GPU) into an output allocated once.

use glam::{DMat3, DQuat, DVec3, DVec4, Mat3, Quat, Vec3, Vec4};

use super::ops::{Inputs, Op, flat_f64, flat_reader, shared_output};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::Kernel;
use quatflux::{AngleUnit, EulerSeq};

/// The f32 scalar of the table's signatures.
type Real = f32;

/// A generated entry: the operation's name, and how to prepare it at a size.
pub struct Generated {
    pub name: &'static str,
    pub prepare: for<'a> fn(&'a Inputs) -> quatflux::Result<Op<'a>>,
}

/// An input of an operation: its f32 value and f64 twin, picked from the inputs by its name in
/// the table's signature.
pub trait Arg<'a>: Copy + 'a {
    /// The f64 twin's type.
    type Wide: Copy + 'a;
    /// Bytes a row of it takes (0 for a parameter).
    const BYTES: usize;
    /// The argument named `name`, f32 and f64.
    fn pick(input: &'a Inputs, name: &str) -> (Self, Self::Wide);
}

impl<'a> Arg<'a> for &'a [Quat] {
    type Wide = &'a [DQuat];
    const BYTES: usize = 16;
    fn pick(input: &'a Inputs, name: &str) -> (Self, Self::Wide) {
        // A second quaternion input (`right`) gets the second set.
        if name == "right" {
            (&input.b, &input.b64)
        } else {
            (&input.q, &input.q64)
        }
    }
}

impl<'a> Arg<'a> for &'a [Vec3] {
    type Wide = &'a [DVec3];
    const BYTES: usize = 12;
    fn pick(input: &'a Inputs, name: &str) -> (Self, Self::Wide) {
        // Rates get the small ones; vectors, angles and rotation vectors the Gaussian ones.
        if name == "gyro" {
            (&input.w, &input.w64)
        } else {
            (&input.v, &input.v64)
        }
    }
}

impl<'a> Arg<'a> for &'a [Vec4] {
    type Wide = &'a [DVec4];
    const BYTES: usize = 16;
    fn pick(input: &'a Inputs, _: &str) -> (Self, Self::Wide) {
        (&input.aa, &input.aa64)
    }
}

impl<'a> Arg<'a> for &'a [Mat3] {
    type Wide = &'a [DMat3];
    const BYTES: usize = 36;
    fn pick(input: &'a Inputs, _: &str) -> (Self, Self::Wide) {
        (&input.m, &input.m64)
    }
}

impl<'a> Arg<'a> for AngleUnit {
    type Wide = AngleUnit;
    const BYTES: usize = 0;
    fn pick(_: &'a Inputs, _: &str) -> (Self, Self::Wide) {
        (AngleUnit::Radians, AngleUnit::Radians)
    }
}

impl<'a> Arg<'a> for EulerSeq {
    type Wide = EulerSeq;
    const BYTES: usize = 0;
    fn pick(_: &'a Inputs, _: &str) -> (Self, Self::Wide) {
        let seq: EulerSeq = "ZYX".parse().expect("a valid sequence");
        (seq, seq)
    }
}

impl<'a> Arg<'a> for f32 {
    type Wide = f64;
    const BYTES: usize = 0;
    fn pick(_: &'a Inputs, _: &str) -> (Self, Self::Wide) {
        // The time step of a rate.
        (0.005, 0.005)
    }
}

/// An output row type and its f64 twin.
pub trait Out: bytemuck::Pod {
    type Wide: bytemuck::Pod;
    /// Quaternions are compared up to sign.
    const QUATS: bool;
    const ZERO: Self;
    const WIDE_ZERO: Self::Wide;
}

impl Out for Vec3 {
    type Wide = DVec3;
    const QUATS: bool = false;
    const ZERO: Self = Vec3::ZERO;
    const WIDE_ZERO: Self::Wide = DVec3::ZERO;
}

impl Out for Vec4 {
    type Wide = DVec4;
    const QUATS: bool = false;
    const ZERO: Self = Vec4::ZERO;
    const WIDE_ZERO: Self::Wide = DVec4::ZERO;
}

impl Out for Quat {
    type Wide = DQuat;
    const QUATS: bool = true;
    const ZERO: Self = Quat::IDENTITY;
    const WIDE_ZERO: Self::Wide = DQuat::IDENTITY;
}

impl Out for f32 {
    type Wide = f64;
    const QUATS: bool = false;
    const ZERO: Self = 0.0;
    const WIDE_ZERO: Self::Wide = 0.0;
}

impl Out for Mat3 {
    type Wide = DMat3;
    const QUATS: bool = false;
    const ZERO: Self = Mat3::IDENTITY;
    const WIDE_ZERO: Self::Wide = DMat3::IDENTITY;
}

/// The largest difference from the f64 reference a generated entry accepts: f32 rounding, and
/// WGSL's trigonometry on the GPU; the axis of an axis–angle row is ill-conditioned near the
/// identity (an axis error of about 1e-7 / angle).
fn tolerance(kernel: Kernel) -> f64 {
    match kernel {
        Kernel::QuatToAxisAngle => 1e-3,
        _ => 2e-5,
    }
}

/// An entry of the table: `None` for an operation whose GPU method is written by hand.
macro_rules! bench_entry {
    ($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; $($out:ident: $oty:ty),+) -> $ret:ty) => {
        None
    };
    ($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; out: &mut [$row:ty]) -> $ret:ty
        => $kernel:ident($($inputs:tt)*), $($params:tt)*) => {
        Some(Generated {
            name: stringify!($name),
            prepare: |input| {
                let n = input.q.len();
                $(let $arg = <$ty as Arg>::pick(input, stringify!($arg));)*
                let mut reference = vec![<$row as Out>::WIDE_ZERO; n];
                c64::$name($($arg.1,)* &mut reference)?;
                let buffer = shared_output(n, <$row as Out>::ZERO);
                let output = flat_reader(&buffer);
                Ok(Op {
                    bytes: (0 $(+ <$ty as Arg>::BYTES)*, std::mem::size_of::<$row>()),
                    kernel: Some((Kernel::$kernel, 1)),
                    quats: <$row as Out>::QUATS,
                    tolerance: tolerance(Kernel::$kernel),
                    reference: flat_f64(&reference),
                    output,
                    run: Box::new(move |gpu| {
                        let mut o = buffer.borrow_mut();
                        match gpu {
                            Some(g) => g.$name($($arg.0,)* &mut o[..]),
                            None => c32::$name($($arg.0,)* &mut o[..]),
                        }
                    }),
                })
            },
        })
    };
}

/// The table's entries, `None` where the GPU method is hand-written.
macro_rules! bench_entries {
    ($({ $($entry:tt)* })*) => {
        /// Every operation of the library's table, in table order: a generated entry for the
        /// one-kernel ones.
        pub const TABLE: &[Option<Generated>] = &[$(bench_entry! { $($entry)* }),*];
    };
}

quatflux::elementwise_ops!(bench_entries);
