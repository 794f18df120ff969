//! The kernel table: every WGSL kernel with its source, and the structs shared with WGSL.

/// Kernel parameters, one uniform block per dispatch. Keep in sync with `Params` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Params {
    pub n: u32,
    pub flags: u32,
    pub k: u32,
    pub pad0: u32,
    pub s0: f32,
    pub s1: f32,
    pub pad1: [u32; 2],
    /// rotate_all: the matrix, three columns padded to four floats.
    pub m: [[f32; 4]; 3],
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

/// The monoid, bindings and workgroup scan the three prefix-product passes share.
pub(crate) const SCAN_COMMON: &str = include_str!("../../shaders/scan_common.wgsl");

/// The bindings and workgroup sum the three trapezoid-sum passes share.
pub(crate) const SUM_COMMON: &str = include_str!("../../shaders/sum_common.wgsl");

macro_rules! kernels {
    ($($name:ident => $file:literal,)*) => {
        /// One compute kernel per data-parallel operation of the CPU engine.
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
                    $(Kernel::$name => include_str!(concat!("../../shaders/", $file)),)*
                }
            }

            /// The file the kernel lives in, under `shaders/`.
            pub fn file(self) -> &'static str {
                match self {
                    $(Kernel::$name => $file,)*
                }
            }
        }
    };
}

kernels! {
    RotateEach => "rotate_each.wgsl",
    RotateAll => "rotate_all.wgsl",
    ComposeEach => "compose_each.wgsl",
    Chain => "chain.wgsl",
    GyroToDelta => "gyro_to_delta.wgsl",
    Normalize => "normalize.wgsl",
    QuatToMatrix => "quat_to_matrix.wgsl",
    MatrixToQuat => "matrix_to_quat.wgsl",
    QuatToRotvec => "quat_to_rotvec.wgsl",
    RotvecToQuat => "rotvec_to_quat.wgsl",
    QuatToAxisAngle => "quat_to_axis_angle.wgsl",
    AxisAngleToQuat => "axis_angle_to_quat.wgsl",
    EulerToQuat => "euler_to_quat.wgsl",
    QuatToEuler => "quat_to_euler.wgsl",
    ScanReduce => "scan_reduce.wgsl",
    ScanPartials => "scan_partials.wgsl",
    ScanDownsweep => "scan_downsweep.wgsl",
    ImuEarth => "imu_earth.wgsl",
    SumReduce => "sum_reduce.wgsl",
    SumPartials => "sum_partials.wgsl",
    SumDownsweep => "sum_downsweep.wgsl",
    Filter => "filter.wgsl",
    ImuBatch => "imu_batch.wgsl",
}

impl Kernel {
    /// True for the kernels that use the scan bind-group layout (binding 5, and binding 2
    /// read-write) instead of the elementwise one: the passes of the prefix product and of the
    /// trapezoid sums, and the per-recording kernels (their states in binding 5).
    pub fn is_scan(self) -> bool {
        self.is_sum()
            || matches!(
                self,
                Kernel::ScanReduce
                    | Kernel::ScanPartials
                    | Kernel::ScanDownsweep
                    | Kernel::Filter
                    | Kernel::ImuBatch
            )
    }

    fn is_sum(self) -> bool {
        matches!(
            self,
            Kernel::SumReduce | Kernel::SumPartials | Kernel::SumDownsweep
        )
    }

    /// The complete WGSL module: the shared helpers, then the kernel.
    pub fn module_source(self) -> String {
        if self.is_sum() {
            format!("{COMMON}\n{SUM_COMMON}\n{}", self.source())
        } else if self.is_scan() && !matches!(self, Kernel::Filter | Kernel::ImuBatch) {
            format!("{COMMON}\n{SCAN_COMMON}\n{}", self.source())
        } else {
            format!("{COMMON}\n{}", self.source())
        }
    }
}
