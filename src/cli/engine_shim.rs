//! Stand-ins the handlers call until the library offers one engine API for both precisions: the
//! f64 CPU engine under `Engine`'s method names, and `integrate_gyro` for the f32 engine. Kept in
//! this one file so that they can be deleted in one place.

use glam::{DMat3, DQuat, DVec3, DVec4};

use quatflux::{AngleUnit, EulerSeq, Frame};

/// The f64 CPU engine under the method names of `Engine`, so each handler is written once.
pub struct Cpu64;

macro_rules! cpu64 {
    ($(fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        impl Cpu64 {
            $(pub fn $name(&self, $($arg: $ty),*) -> quatflux::Result<$ret> {
                quatflux::cpu::f64::$name($($arg),*)
            })*
        }
    };
}

cpu64! {
    fn rotate_each(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_each_inverse(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all_inverse(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn compose_each(a: &[DQuat], b: &[DQuat], out: &mut [DQuat]) -> ();
    fn chain(quats: &[DQuat], k: usize, out: &mut [DQuat]) -> ();
    fn normalize(quats: &[DQuat], out: &mut [DQuat]) -> f64;
    fn quat_to_matrix(quats: &[DQuat], out: &mut [DMat3]) -> ();
    fn matrix_to_quat(matrices: &[DMat3], out: &mut [DQuat]) -> usize;
    fn quat_to_rotvec(quats: &[DQuat], unit: AngleUnit, out: &mut [DVec3]) -> ();
    fn rotvec_to_quat(rotvecs: &[DVec3], unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn quat_to_axis_angle(quats: &[DQuat], unit: AngleUnit, out: &mut [DVec4]) -> ();
    fn axis_angle_to_quat(axis_angle: &[DVec4], unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn euler_to_quat(angles: &[DVec3], seq: EulerSeq, unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn quat_to_euler(quats: &[DQuat], seq: EulerSeq, unit: AngleUnit, out: &mut [DVec3], locked: Option<&mut [bool]>) -> usize;
}

impl Cpu64 {
    pub fn integrate_gyro(
        &self,
        omega: &[DVec3],
        dt: f64,
        initial: DQuat,
        frame: Frame,
        out: &mut [DQuat],
    ) -> quatflux::Result<()> {
        // The increments into `out`, then the scan in place: no second buffer.
        quatflux::cpu::f64::gyro_to_delta(omega, dt, out)?;
        quatflux::cpu::f64::prefix_product_in_place(out, initial, frame)
    }
}

/// `Engine::integrate_gyro` for the f32 engine: the GPU scan or the CPU one.
pub trait Integrate {
    fn integrate_gyro(
        &self,
        omega: &[glam::Vec3],
        dt: f32,
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> quatflux::Result<()>;
}

impl Integrate for quatflux::Engine {
    fn integrate_gyro(
        &self,
        omega: &[glam::Vec3],
        dt: f32,
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> quatflux::Result<()> {
        match self.gpu() {
            Some(gpu) => gpu.integrate_gyro(omega, dt, initial, frame, out),
            None => {
                quatflux::cpu::f32::gyro_to_delta(omega, dt, out)?;
                quatflux::cpu::f32::prefix_product_in_place(out, initial, frame)
            }
        }
    }
}
