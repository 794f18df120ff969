//! The operation table: every kernel with its file, layout and bindings, and every elementwise
//! operation of the engines with its signature, kernel and parameters, in one place.
//!
//! Two lists, read by macros elsewhere:
//! - the kernel list defines [`crate::gpu::Kernel`]: file under `shaders/`, bind-group layout,
//!   shared WGSL prelude, and each binding's slot, name, row type and access (the row types give
//!   the bytes a row takes; a naga test checks every kernel's WGSL against them, and the GPU's
//!   elementwise dispatch checks the Rust slices against them);
//! - the operation list (`elementwise_ops!`) gives each operation's doc and signature, from
//!   which the engine's f32 and f64 facades are generated (`crate::engine`), and, for the
//!   operations that map straight onto one kernel, the kernel, its parameters and any check to
//!   run first, from which the GPU method is generated (`crate::gpu`); the others' GPU methods
//!   are written by hand in `src/gpu/ops.rs`. The CPU twin of every operation is the
//!   `cpu::f32` / `cpu::f64` function of the same name.
//!
//! Adding an elementwise operation: its CPU formula (a file of `src/cpu/batch/`), its kernel
//! (`shaders/`), its two lines here, and its tests.

use crate::gpu::kernels::{
    Binding, Layout, Prelude, RECORD_BINDINGS, Row, SCAN_BINDINGS, SUM_BINDINGS, kernels, read,
    write,
};

kernels! {
    RotateEach => "rotate_each.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), read(2, "vectors", Row::Vec3), write(3, "out", Row::Vec3)];
    RotateAll => "rotate_all.wgsl", Elementwise, Common,
        &[read(1, "vectors", Row::Vec3), write(3, "out", Row::Vec3)];
    ComposeEach => "compose_each.wgsl", Elementwise, Common,
        &[read(1, "left", Row::Quat), read(2, "right", Row::Quat), write(3, "out", Row::Quat)];
    Chain => "chain.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quats), write(3, "out", Row::Quat)];
    GyroToDelta => "gyro_to_delta.wgsl", Elementwise, Common,
        &[read(1, "rates", Row::Vec3), write(3, "out", Row::Quat)];
    Normalize => "normalize.wgsl", Elementwise, Reduce,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Quat)];
    QuatToMatrix => "quat_to_matrix.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Mat3)];
    MatrixToQuat => "matrix_to_quat.wgsl", Elementwise, Reduce,
        &[read(1, "matrices", Row::Mat3), write(3, "out", Row::Quat)];
    QuatToRotvec => "quat_to_rotvec.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Vec3)];
    RotvecToQuat => "rotvec_to_quat.wgsl", Elementwise, Common,
        &[read(1, "rotvecs", Row::Vec3), write(3, "out", Row::Quat)];
    QuatToAxisAngle => "quat_to_axis_angle.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Vec4)];
    AxisAngleToQuat => "axis_angle_to_quat.wgsl", Elementwise, Common,
        &[read(1, "axis_angle", Row::Vec4), write(3, "out", Row::Quat)];
    EulerToQuat => "euler_to_quat.wgsl", Elementwise, Common,
        &[read(1, "angles", Row::Vec3), write(3, "out", Row::Quat)];
    QuatToEuler => "quat_to_euler.wgsl", Elementwise, Reduce,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Vec4)];
    // Inverse, relative rotations, angles, signs, broadcasting, rigid transforms.
    Inverse => "inverse.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Quat)];
    Canonical => "canonical.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Quat)];
    Relative => "relative.wgsl", Elementwise, Common,
        &[read(1, "left", Row::Quat), read(2, "right", Row::Quat), write(3, "out", Row::Quat)];
    Angle => "angle.wgsl", Elementwise, Common,
        &[read(1, "left", Row::Quat), read(2, "right", Row::Quat), write(3, "out", Row::Scalar)];
    RotateVector => "rotate_vector.wgsl", Elementwise, Common,
        &[read(1, "quats", Row::Quat), write(3, "out", Row::Vec3)];
    Transform => "transform.wgsl", Elementwise, Common,
        &[read(1, "poses", Row::Pose), read(2, "points", Row::Vec3), write(3, "out", Row::Vec3)];
    TransformAll => "transform_all.wgsl", Elementwise, Common,
        &[read(1, "points", Row::Vec3), write(3, "out", Row::Vec3)];
    ScanReduce => "scan_reduce.wgsl", Scan, Scan, SCAN_BINDINGS;
    ScanPartials => "scan_partials.wgsl", Scan, Scan, SCAN_BINDINGS;
    ScanDownsweep => "scan_downsweep.wgsl", Scan, Scan, SCAN_BINDINGS;
    ImuEarth => "imu_earth.wgsl", Elementwise, Df32,
        &[read(1, "vectors", Row::Vec3), read(2, "orientations", Row::Quat), write(3, "out", Row::Vec3)];
    SumReduce => "sum_reduce.wgsl", Scan, Sum, SUM_BINDINGS;
    SumPartials => "sum_partials.wgsl", Scan, Sum, SUM_BINDINGS;
    SumDownsweep => "sum_downsweep.wgsl", Scan, Sum, SUM_BINDINGS;
    Filter => "filter.wgsl", Scan, Common, RECORD_BINDINGS;
    ImuBatch => "imu_batch.wgsl", Scan, Common, &[
        read(1, "samples", Row::Opaque("f32")),
        write(2, "bases", Row::Opaque("u32")),
        write(3, "out", Row::Opaque("f32")),
        write(5, "states", Row::Opaque("vec4<f32>")),
    ];
    // VQF: driven by src/gpu/vqf.rs; its coefficients in binding 6.
    Vqf => "vqf.wgsl", Scan, Df32, &[
        read(1, "samples", Row::Opaque("f32")),
        write(2, "bases", Row::Opaque("u32")),
        write(3, "out", Row::Opaque("vec4<f32>")),
        write(5, "states", Row::Opaque("vec4<f32>")),
        read(6, "coef", Row::Opaque("f32")),
    ];
    // Interpolation: driven by src/gpu/interp.rs; a key table, not rows, in binding 6.
    Slerp => "slerp.wgsl", Scan, Common, &[
        read(1, "at", Row::Opaque("vec2<f32>")),
        write(3, "out", Row::Opaque("vec4<f32>")),
        read(6, "keys", Row::Opaque("vec4<f32>")),
    ];
    // The per-group reductions' sums: driven by src/gpu/groups.rs; tiles of rows in, one
    // partial per tile out.
    MeanPartials => "mean_partials.wgsl", Scan, Df32, &[
        read(1, "quats", Row::Opaque("vec4<f32>")),
        write(2, "tiles", Row::Opaque("u32")),
        write(3, "out", Row::Opaque("f32")),
        read(6, "weights", Row::Opaque("f32")),
    ];
    AlignPartials => "align_partials.wgsl", Scan, Df32, &[
        read(1, "vectors", Row::Opaque("f32")),
        write(2, "tiles", Row::Opaque("u32")),
        write(3, "out", Row::Opaque("f32")),
        read(6, "weights", Row::Opaque("f32")),
    ];
}

/// The elementwise operations of the engines, handed to `$emit` all at once, each in braces.
/// Exported (hidden) so that the command's bench generates its entries from the same list.
///
/// Each entry: doc, `fn name(inputs; outputs) -> returned value`, written with the precision's
/// type names (`Quat`, `Vec3`, `Vec4`, `Mat3`, `Real`); then, for an operation that is one
/// kernel over one or two inputs, `=> Kernel(input, [input]), parameters[, checking check]`.
#[macro_export]
#[doc(hidden)]
macro_rules! elementwise_ops {
    ($emit:ident) => {
        $emit! {
        {
            /// Rotates each vector by its own quaternion: `out[i] = q[i] ⊗ v[i] ⊗ q[i]*`.
            fn rotate_each(quats: &[Quat], vectors: &[Vec3]; out: &mut [Vec3]) -> ()
                => RotateEach(quats, vectors), Params::rotate_each(false)
        }
        {
            /// Rotates each vector by the inverse of its quaternion: `out[i] = q[i]* ⊗ v[i] ⊗ q[i]`.
            fn rotate_each_inverse(quats: &[Quat], vectors: &[Vec3]; out: &mut [Vec3]) -> ()
                => RotateEach(quats, vectors), Params::rotate_each(true)
        }
        {
            /// Rotates every vector by one quaternion (turned once into a matrix).
            fn rotate_all(quat: Quat, vectors: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Rotates every vector by the inverse of one quaternion.
            fn rotate_all_inverse(quat: Quat, vectors: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Change of basis B → B_R (`v_BR = r* ⊗ v_B ⊗ r`): `orientation[i]` is r_BR→B.
            fn to_rotated_basis(orientation: &[Quat], v_fixed: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Change of basis B_R → B (`v_B = r ⊗ v_BR ⊗ r*`): `orientation[i]` is r_BR→B.
            fn to_fixed_basis(orientation: &[Quat], v_rotated: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// The raw Hamilton product of each pair: `out[i] = left[i] ⊗ right[i]` (`right[i]`
            /// applied first).
            fn compose_each(left: &[Quat], right: &[Quat]; out: &mut [Quat]) -> ()
                => ComposeEach(left, right), Params::default()
        }
        {
            /// Chains each row of `k` quaternions, the first applied first.
            fn chain(quats: &[Quat], k: usize; out: &mut [Quat]) -> ()
        }
        {
            /// Turns angular rates (rad/s) into increments: the rotation of |ω|·dt about ω.
            fn gyro_to_delta(gyro: &[Vec3], dt: Real; out: &mut [Quat]) -> ()
                => GyroToDelta(gyro), Params::gyro_to_delta(dt), checking check_positive("dt", dt)
        }
        {
            /// Normalizes each quaternion; returns the largest |‖q‖ − 1| corrected.
            fn normalize(quats: &[Quat]; out: &mut [Quat]) -> Real
        }
        {
            /// Converts quaternions to rotation matrices (glam's column-major `Mat3`).
            fn quat_to_matrix(quats: &[Quat]; out: &mut [Mat3]) -> ()
                => QuatToMatrix(quats), Params::default()
        }
        {
            /// Converts matrices to quaternions (projecting non-orthogonal ones onto the nearest
            /// rotation); returns how many were projected.
            fn matrix_to_quat(matrices: &[Mat3]; out: &mut [Quat]) -> usize
        }
        {
            /// Converts quaternions to rotation vectors (angle in [0, π]).
            fn quat_to_rotvec(quats: &[Quat], unit: AngleUnit; out: &mut [Vec3]) -> ()
                => QuatToRotvec(quats), Params::angle_factor(from_radians_factor(unit))
        }
        {
            /// Converts rotation vectors to unit quaternions, exact for tiny angles.
            fn rotvec_to_quat(rotvecs: &[Vec3], unit: AngleUnit; out: &mut [Quat]) -> ()
                => RotvecToQuat(rotvecs), Params::angle_factor(to_radians_factor(unit))
        }
        {
            /// Converts quaternions to axis–angle rows `(ux, uy, uz, angle)`.
            fn quat_to_axis_angle(quats: &[Quat], unit: AngleUnit; out: &mut [Vec4]) -> ()
                => QuatToAxisAngle(quats), Params::angle_factor(from_radians_factor(unit))
        }
        {
            /// Converts axis–angle rows `(ux, uy, uz, angle)` to unit quaternions.
            fn axis_angle_to_quat(axis_angle: &[Vec4], unit: AngleUnit; out: &mut [Quat]) -> ()
                => AxisAngleToQuat(axis_angle), Params::angle_factor(to_radians_factor(unit))
        }
        {
            /// Converts Euler angles (sequence order) to unit quaternions.
            fn euler_to_quat(angles: &[Vec3], seq: EulerSeq, unit: AngleUnit; out: &mut [Quat]) -> ()
                => EulerToQuat(angles), Params::euler(seq, to_radians_factor(unit), 0.0)
        }
        {
            /// Converts quaternions to Euler angles in scipy's ranges; returns the rows at gimbal
            /// lock (flagged per row in `locked`, when given).
            fn quat_to_euler(quats: &[Quat], seq: EulerSeq, unit: AngleUnit; out: &mut [Vec3], locked: Option<&mut [bool]>) -> usize
        }
        {
            /// Orientations from increments: `q_k = q_{k−1} ⊗ dq_k` (body) or `dq_k ⊗ q_{k−1}`
            /// (world) from `q_{−1} = initial`, renormalized; row k is the orientation after
            /// sample k.
            fn prefix_product(dq: &[Quat], initial: Quat, frame: Frame; out: &mut [Quat]) -> ()
        }

        // Inverse, relative rotations, angles, signs, broadcasting, rigid transforms,
        // random rotations.
        {
            /// The inverse rotation of each quaternion: `out[i] = q[i]* / |q[i]|` (unit).
            fn inverse(quats: &[Quat]; out: &mut [Quat]) -> ()
                => Inverse(quats), Params::default()
        }
        {
            /// Normalizes each quaternion with scipy's canonical sign (w > 0, or with w = 0 the
            /// first non-zero of x, y, z positive).
            fn canonical(quats: &[Quat]; out: &mut [Quat]) -> ()
                => Canonical(quats), Params::default()
        }
        {
            /// The rotation angle of each quaternion, in [0, π] (scipy `magnitude()`).
            fn magnitude(quats: &[Quat], unit: AngleUnit; out: &mut [Real]) -> ()
                => Angle(quats), Params::angle_factor(from_radians_factor(unit))
        }
        {
            /// Normalizes each quaternion, flipping signs so that consecutive rows have a
            /// non-negative dot product.
            fn continuous(quats: &[Quat]; out: &mut [Quat]) -> ()
        }
        {
            /// The rotation of each `to` relative to its `from`: `from⁻¹ ⊗ to` (body) or
            /// `to ⊗ from⁻¹` (world), unit; one row of either stands for all rows of the other.
            fn relative(from: &[Quat], to: &[Quat], frame: Frame; out: &mut [Quat]) -> ()
        }
        {
            /// The angle of `left⁻¹ ⊗ right` for each pair, in [0, π]; one row of either stands
            /// for all rows of the other.
            fn angle_between(left: &[Quat], right: &[Quat], unit: AngleUnit; out: &mut [Real]) -> ()
        }
        {
            /// The raw product `left[i] ⊗ right[i]`, one row of either standing for all rows of
            /// the other.
            fn compose(left: &[Quat], right: &[Quat]; out: &mut [Quat]) -> ()
        }
        {
            /// Rotates vectors by quaternions, one row of either standing for all rows of the
            /// other.
            fn rotate(quats: &[Quat], vectors: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Rotates one vector by each quaternion: `out[i] = q[i] ⊗ v ⊗ q[i]*`.
            fn rotate_vector(quats: &[Quat], vector: Vec3; out: &mut [Vec3]) -> ()
        }
        {
            /// Rotates one vector by the inverse of each quaternion: `out[i] = q[i]* ⊗ v ⊗ q[i]`.
            fn rotate_vector_inverse(quats: &[Quat], vector: Vec3; out: &mut [Vec3]) -> ()
        }
        {
            /// Applies each pose to its point, `R(q)·p + t`; one pose may stand for all points,
            /// or one point for all poses.
            fn transform(quats: &[Quat], translations: &[Vec3], points: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Applies the inverse of each pose, `R(q)⁻¹·(p − t)`, broadcasting as `transform`.
            fn transform_inverse(quats: &[Quat], translations: &[Vec3], points: &[Vec3]; out: &mut [Vec3]) -> ()
        }
        {
            /// Composes each pair of poses, `right` applied first; one pose of either side
            /// stands for all poses of the other.
            fn pose_compose(left_quats: &[Quat], left_translations: &[Vec3], right_quats: &[Quat], right_translations: &[Vec3]; out_quats: &mut [Quat], out_translations: &mut [Vec3]) -> ()
        }
        {
            /// The inverse of each pose: `(q*/|q|, −R(q)⁻¹·t)`.
            fn pose_invert(quats: &[Quat], translations: &[Vec3]; out_quats: &mut [Quat], out_translations: &mut [Vec3]) -> ()
        }
        {
            /// Chains each row of `k` poses, the first applied first.
            fn pose_chain(quats: &[Quat], translations: &[Vec3], k: usize; out_quats: &mut [Quat], out_translations: &mut [Vec3]) -> ()
        }
        {
            /// Uniform random rotations: rows `first ..` of the documented stream of `seed`,
            /// the same on every machine and thread count.
            fn random_rotations(seed: u64, first: u64; out: &mut [Quat]) -> ()
        }
        }
    };
}
