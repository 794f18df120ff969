//! The kernel table: every WGSL kernel with its source, and the structs shared with WGSL.

pub(crate) use crate::ops::Kernel;

/// Kernel parameters, one uniform block per dispatch. Keep in sync with `Params` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Params {
    pub n: u32,
    pub flags: u32,
    pub k: u32,
    /// Always 0: df32.wgsl's `opaque` XORs with it, a zero no shader compiler can see through.
    pub pad0: u32,
    pub s0: f32,
    pub s1: f32,
    pub pad1: [u32; 2],
    /// rotate_all: the matrix, three columns padded to four floats.
    pub m: [[f32; 4]; 3],
}

/// `x` as a df32 pair: its f32 rounding and the f32 rounding of the remainder.
pub(crate) fn split_f64(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

impl Params {
    /// `rotate_each`: `flags` bit 0 = apply the inverse rotation.
    pub fn rotate_each(inverse: bool) -> Params {
        Params {
            flags: inverse as u32,
            ..Default::default()
        }
    }

    /// `rotate_all`: `m` = the rotation matrix, its columns padded to four floats.
    pub fn rotate_all(m: glam::Mat3) -> Params {
        let col = |c: glam::Vec3| [c.x, c.y, c.z, 0.0];
        Params {
            m: [col(m.x_axis), col(m.y_axis), col(m.z_axis)],
            ..Default::default()
        }
    }

    /// The broadcasting two-input kernels (`relative`, `angle`, `transform`): `flags` as the
    /// kernel says, `m0` = the one row standing for every row (a quaternion, or a vector's xyz),
    /// `m1` = a translation's xyz, `s0` = the angle-unit factor.
    pub fn broadcast(flags: u32, one: [f32; 4], translation: [f32; 4], factor: f32) -> Params {
        Params {
            flags,
            s0: factor,
            m: [one, translation, [0.0; 4]],
            ..Default::default()
        }
    }

    /// `chain`: `k` = quaternions per row.
    pub fn chain(k: usize) -> Params {
        Params {
            k: k as u32,
            ..Default::default()
        }
    }

    /// `gyro_to_delta`: `s0` = the time step, seconds.
    pub fn gyro_to_delta(dt: f32) -> Params {
        Params {
            s0: dt,
            ..Default::default()
        }
    }

    /// `matrix_to_quat`: `s1` = the largest entry of `mᵀm − I` taken as orthogonal.
    pub fn matrix_to_quat(orthogonal_tol: f32) -> Params {
        Params {
            s1: orthogonal_tol,
            ..Default::default()
        }
    }

    /// The rotation-vector and axis–angle conversions: `s0` = the factor from the input's angle
    /// unit to the output's (1, π/180 or 180/π).
    pub fn angle_factor(factor: f32) -> Params {
        Params {
            s0: factor,
            ..Default::default()
        }
    }

    /// The prefix-product passes (`scan_*`): `n` rows in `blocks` blocks; `flags` bit 0 = the
    /// input is angular rates turned into increments with time step `dt` (`s0`) as they are
    /// read (`None`: increments), bit 1 = world frame.
    pub fn scan(rows: usize, blocks: usize, rates_dt: Option<f32>, world: bool) -> Params {
        Params {
            n: rows as u32,
            flags: rates_dt.is_some() as u32 | (world as u32) << 1,
            k: blocks as u32,
            s0: rates_dt.unwrap_or(0.0),
            ..Default::default()
        }
    }

    /// [`Params::scan`] over rates, each with its own step (binding 6): `flags` bit 2.
    pub fn scan_steps(rows: usize, blocks: usize, world: bool) -> Params {
        let mut p = Params::scan(rows, blocks, Some(0.0), world);
        p.flags |= 4;
        p
    }

    /// The prefix-product passes inside the IMU pipeline: rates with the step `dt` as a df32
    /// pair (`s0`, `s1`; `None`: each row's own, binding 6), and the orientations written as
    /// df32 pairs (`flags` bit 3) for `imu_earth`.
    pub fn imu_scan(rows: usize, blocks: usize, dt: Option<f64>) -> Params {
        let mut p = match dt {
            Some(dt) => {
                let (hi, lo) = split_f64(dt);
                let mut p = Params::scan(rows, blocks, Some(hi), false);
                p.s1 = lo;
                p
            }
            None => Params::scan_steps(rows, blocks, false),
        };
        p.flags |= 8;
        p
    }

    /// `imu_earth`: `n` rows rotated into the earth frame, `offset` subtracted (the gravity
    /// reading for the accelerometer, zero for the magnetometer) as a df32 vector: `m0` the
    /// f32 roundings, `m1` the remainders.
    pub fn imu_earth(rows: usize, offset: glam::DVec3) -> Params {
        let (x, y, z) = (
            split_f64(offset.x),
            split_f64(offset.y),
            split_f64(offset.z),
        );
        Params {
            n: rows as u32,
            m: [[x.0, y.0, z.0, 0.0], [x.1, y.1, z.1, 0.0], [0.0; 4]],
            ..Default::default()
        }
    }

    /// The trapezoid-sum passes (`sum_*`): `n` rows in `blocks` blocks, `s0`, `s1` = dt/2 as a
    /// df32 pair (`None`: each row's own step, from binding 6); `flags` bit 0 = the chunk starts the recording,
    /// bit 1 = `stage` (0 velocity from acceleration, 1 position from velocity), bit 2 = the
    /// bank of carries read, bit 3 = per-row steps.
    pub fn sum(
        rows: usize,
        blocks: usize,
        half_dt: Option<f64>,
        first: bool,
        stage: u32,
        bank: u32,
    ) -> Params {
        let (s0, s1) = half_dt.map_or((0.0, 0.0), split_f64);
        Params {
            n: rows as u32,
            flags: first as u32 | (stage << 1) | (bank << 2) | (half_dt.is_none() as u32) << 3,
            k: blocks as u32,
            s0,
            s1,
            ..Default::default()
        }
    }

    /// `filter`: `flags` bit 0 = Mahony (else Madgwick), bit 1 = use the magnetometer, bit 2 =
    /// each sample's own step, the 10th value of its row (`dt` `None`); `s0` = dt,
    /// `s1` = β (Madgwick) or Kp (Mahony), `m0.x` = Ki, `m1` = what a level accelerometer reads
    /// (unit), `m2` = north (unit); `n` (the recordings of a window) is set per dispatch.
    pub fn filter(
        mahony: bool,
        with_mag: bool,
        dt: Option<f32>,
        gain: f32,
        ki: f32,
        up: glam::Vec3,
        north: glam::Vec3,
    ) -> Params {
        Params {
            flags: mahony as u32 | (with_mag as u32) << 1 | (dt.is_none() as u32) << 2,
            s0: dt.unwrap_or(0.0),
            s1: gain,
            m: [
                [ki, 0.0, 0.0, 0.0],
                [up.x, up.y, up.z, 0.0],
                [north.x, north.y, north.z, 0.0],
            ],
            ..Default::default()
        }
    }

    /// `vqf`: `flags` as shaders/vqf.wgsl says (9D, bias written, the estimations and the
    /// rejection on); its coefficients travel in binding 6.
    pub fn vqf(flags: u32) -> Params {
        Params {
            flags,
            ..Default::default()
        }
    }

    /// The Euler conversions: `flags` = the sequence (bits 0–1, 2–3, 4–5 the axes, bit 6
    /// intrinsic), `s0` = the angle-unit factor, `s1` = the gimbal-lock half-width (rad).
    pub fn euler(seq: crate::EulerSeq, factor: f32, gimbal_eps: f32) -> Params {
        let [a, b, c] = seq.axes();
        Params {
            flags: (a as u32)
                | ((b as u32) << 2)
                | ((c as u32) << 4)
                | ((seq.is_intrinsic() as u32) << 6),
            s0: factor,
            s1: gimbal_eps,
            ..Default::default()
        }
    }
}

/// What a dispatch reports back. Keep in sync with `Status` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Status {
    pub first_bad: u32,
    pub max_bits: u32,
    pub count: u32,
    pub pad: u32,
}

impl Status {
    pub const INITIAL: Status = Status {
        first_bad: u32::MAX,
        max_bits: 0,
        count: 0,
        pad: 0,
    };
}

/// The WGSL helpers every kernel is built with.
pub(crate) const COMMON: &str = include_str!("../../shaders/common.wgsl");

/// The square root, quotient, sine, cosine and arctangent of our own every kernel is built with,
/// whose error WGSL's guarantees bound whatever the driver's builtins do.
pub(crate) const TRIG: &str = include_str!("../../shaders/trig.wgsl");

/// The workgroup reductions (a count or a maximum, one atomic per workgroup).
pub(crate) const REDUCE: &str = include_str!("../../shaders/reduce.wgsl");

/// Double-f32 arithmetic (error-free sums and products, kept from contraction): the carries of the
/// scans and sums, the earth-frame rotation.
pub(crate) const DF32: &str = include_str!("../../shaders/df32.wgsl");

/// The monoid, bindings and workgroup scan the three prefix-product passes share.
pub(crate) const SCAN_COMMON: &str = include_str!("../../shaders/scan_common.wgsl");

/// The prefix-product passes' block step without subgroup operations (scan_common's Brent–Kung).
pub(crate) const SCAN_PORTABLE: &str = include_str!("../../shaders/scan_portable.wgsl");

/// The prefix-product passes' block step on subgroup operations (`wgpu::Features::SUBGROUP`).
pub(crate) const SCAN_SUBGROUP: &str = include_str!("../../shaders/scan_subgroup.wgsl");

/// The bindings and workgroup sum the three trapezoid-sum passes share.
pub(crate) const SUM_COMMON: &str = include_str!("../../shaders/sum_common.wgsl");

/// What one row of a binding holds, and so how WGSL declares it and how many bytes it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    /// A quaternion x, y, z, w: `array<vec4<f32>>`, 16 bytes (glam's `Quat`).
    Quat,
    /// A packed vector x, y, z: `array<f32>`, 12 bytes (glam's `Vec3`).
    Vec3,
    /// Four floats (axis–angle; Euler angles and their lock flag): `array<vec4<f32>>`, 16 bytes.
    Vec4,
    /// A column-major 3×3 matrix: `array<f32>`, 36 bytes (glam's `Mat3`).
    Mat3,
    /// `k` quaternions (a chain; `k` from the call): `array<vec4<f32>>`, 16·k bytes.
    Quats,
    /// One float (an angle): `array<f32>`, 4 bytes.
    Scalar,
    /// A rigid transform: its quaternion, then its translation padded to four floats:
    /// `array<vec4<f32>>`, two per row, 32 bytes.
    Pose,
    /// Not a per-row binding (a scan's samples, partials, carries; a batch's states): the WGSL
    /// element type is given as it is declared.
    Opaque(&'static str),
}

impl Row {
    /// The WGSL element type of the binding's `array<…>`.
    pub fn wgsl(self) -> &'static str {
        match self {
            Row::Quat | Row::Vec4 | Row::Quats | Row::Pose => "vec4<f32>",
            Row::Vec3 | Row::Mat3 | Row::Scalar => "f32",
            Row::Opaque(t) => t,
        }
    }

    /// Bytes per row (`k` quaternions per row for [`Row::Quats`]); `None` for [`Row::Opaque`].
    pub fn bytes(self, k: usize) -> Option<usize> {
        match self {
            Row::Quat | Row::Vec4 => Some(16),
            Row::Vec3 => Some(12),
            Row::Mat3 => Some(36),
            Row::Quats => Some(16 * k),
            Row::Scalar => Some(4),
            Row::Pose => Some(32),
            Row::Opaque(_) => None,
        }
    }
}

/// One storage binding a kernel declares (besides the shared 0 = params, 4 = status).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    /// Its `@binding(…)` index.
    pub slot: u32,
    /// The variable's name in the WGSL.
    pub name: &'static str,
    /// What a row holds.
    pub row: Row,
    /// Whether the kernel may write it (`read_write`).
    pub writable: bool,
}

/// The bind-group layout a kernel is built against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// 0 params, 1 and 2 read-only inputs, 3 output, 4 status: one row in, one row out.
    Elementwise,
    /// 0 params, 1 and 6 read-only inputs (6: per-row time steps), 2, 3 and 5 read-write, 4
    /// status: the scan and sum passes and the one-recording-per-thread kernels.
    Scan,
}

/// The shared WGSL a kernel's module is built from, besides `common.wgsl` and `trig.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prelude {
    /// `common.wgsl` and `trig.wgsl` only.
    Common,
    /// Then `reduce.wgsl` (the kernels that report a count or a maximum).
    Reduce,
    /// Then `df32.wgsl` (double-f32 arithmetic: the earth-frame rotation).
    Df32,
    /// Then `df32.wgsl` and `scan_common.wgsl` (the prefix-product passes).
    Scan,
    /// Then `df32.wgsl` and `sum_common.wgsl` (the trapezoid-sum passes).
    Sum,
}

pub(crate) const fn read(slot: u32, name: &'static str, row: Row) -> Binding {
    Binding {
        slot,
        name,
        row,
        writable: false,
    }
}

pub(crate) const fn write(slot: u32, name: &'static str, row: Row) -> Binding {
    Binding {
        slot,
        name,
        row,
        writable: true,
    }
}

/// The bindings of `scan_common.wgsl`, shared by the three prefix-product passes.
pub(crate) const SCAN_BINDINGS: &[Binding] = &[
    read(1, "input", Row::Opaque("f32")),
    write(2, "partials", Row::Opaque("vec4<f32>")),
    write(3, "out", Row::Opaque("vec4<f32>")),
    write(5, "carry", Row::Opaque("vec4<f32>")),
    read(6, "steps", Row::Opaque("f32")),
];

/// The bindings of `sum_common.wgsl`, shared by the three trapezoid-sum passes.
pub(crate) const SUM_BINDINGS: &[Binding] = &[
    read(1, "input", Row::Opaque("f32")),
    write(2, "partials", Row::Opaque("vec4<f32>")),
    write(3, "out", Row::Opaque("f32")),
    write(5, "carry", Row::Opaque("vec4<f32>")),
    read(6, "steps", Row::Opaque("f32")),
];

/// The bindings of the one-recording-per-thread kernels (filters, batched IMU).
pub(crate) const RECORD_BINDINGS: &[Binding] = &[
    read(1, "samples", Row::Opaque("f32")),
    write(2, "bases", Row::Opaque("u32")),
    write(3, "out", Row::Opaque("vec4<f32>")),
    write(5, "states", Row::Opaque("vec4<f32>")),
];

/// Defines [`Kernel`] from the table in `src/ops.rs`.
macro_rules! kernels {
    ($($name:ident => $file:literal, $layout:ident, $prelude:ident, $bindings:expr;)*) => {
        /// Every WGSL kernel: one per data-parallel operation of the CPU engine, plus the passes
        /// of the scans and the per-recording kernels.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Kernel {
            $(
                #[doc = concat!("`shaders/", $file, "`")]
                $name,
            )*
        }

        impl Kernel {
            /// Every kernel, in table order.
            pub const ALL: &'static [Kernel] = &[$(Kernel::$name),*];

            /// The kernel's own WGSL (without the shared helpers).
            pub fn source(self) -> &'static str {
                match self {
                    $(Kernel::$name => include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/", $file)),)*
                }
            }

            /// The file the kernel lives in, under `shaders/`.
            pub fn file(self) -> &'static str {
                match self {
                    $(Kernel::$name => $file,)*
                }
            }

            /// The bind-group layout it is built against.
            pub fn layout(self) -> Layout {
                match self {
                    $(Kernel::$name => Layout::$layout,)*
                }
            }

            /// The shared WGSL its module starts with.
            pub fn prelude(self) -> Prelude {
                match self {
                    $(Kernel::$name => Prelude::$prelude,)*
                }
            }

            /// The storage bindings its module declares besides 0 (params) and 4 (status), in
            /// slot order; a test checks them against the WGSL through naga.
            pub fn bindings(self) -> &'static [Binding] {
                match self {
                    $(Kernel::$name => {
                        const BINDINGS: &[Binding] = $bindings;
                        BINDINGS
                    })*
                }
            }
        }
    };
}

pub(crate) use kernels;

impl Kernel {
    /// The kernels whose pipeline a context builds on first use rather than when it starts:
    /// VQF's takes about 40 times filter.wgsl's to build (1 s on lavapipe), which every context
    /// would otherwise pay. They use the scan layout.
    pub const LAZY: &'static [Kernel] = &[Kernel::Vqf];

    /// The complete WGSL module: the shared helpers, then the kernel.
    pub fn module_source(self) -> String {
        self.module_source_for(false)
    }

    /// [`Kernel::module_source`] for a device with subgroup operations or without: with them,
    /// the prefix-product passes scan each block on subgroups (naga takes them without an
    /// `enable` directive, which it does not parse yet, where the device has the feature).
    pub fn module_source_for(self, subgroups: bool) -> String {
        let subgroups = subgroups && self.prelude() == Prelude::Scan;
        let own = match self.prelude() {
            Prelude::Common => String::new(),
            Prelude::Reduce => REDUCE.to_string(),
            Prelude::Df32 => DF32.to_string(),
            Prelude::Scan if subgroups => format!("{DF32}\n{SCAN_COMMON}\n{SCAN_SUBGROUP}"),
            Prelude::Scan => format!("{DF32}\n{SCAN_COMMON}\n{SCAN_PORTABLE}"),
            Prelude::Sum => format!("{DF32}\n{SUM_COMMON}"),
        };
        format!("{COMMON}\n{TRIG}\n{own}\n{}", self.source())
    }
}
