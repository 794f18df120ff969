//! Accuracy of the IMU pipeline's double integration over a long recording: an analytic motion
//! (constant body rate; p(t) = (sin t, 2·cos(t/2) − 2, 0.1·t²)) sampled at 1 kHz, orientation given
//! per sample (so the figures measure the earth-frame rotation and the sums, not gyro drift), then
//! from the gyro. Largest position error against the analytic trajectory, beside what f32 data
//! allows: the f64 pipeline on the same inputs rounded to f32, its results rounded to f32.
//! Usage: cargo run --release --example imu_accuracy [N]   (default 1,000,000 = 1000 s)

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::imu::{EarthFrame, ImuConfig, Orientation, process, process_f64};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let dt = 0.001;
    let (q0, omega) = (
        DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
        DVec3::new(0.3, -0.2, 0.5),
    );
    let q = |t: f64| q0 * DQuat::from_scaled_axis(omega * t);
    let p = |t: f64| DVec3::new(t.sin(), 2.0 * (0.5 * t).cos() - 2.0, 0.1 * t * t);
    let v = |t: f64| DVec3::new(t.cos(), -(0.5 * t).sin(), 0.2 * t);
    let a = |t: f64| DVec3::new(-t.sin(), -0.5 * (0.5 * t).cos(), 0.2);
    let g = EarthFrame::Enu.gravity_reading(9.80665);
    let t = |k: usize| k as f64 * dt;
    let given: Vec<DQuat> = (0..n).map(|k| q(t(k))).collect();
    let accel: Vec<DVec3> = (0..n)
        .map(|k| given[k].conjugate() * (a(t(k)) + g))
        .collect();
    let gyro = vec![omega; n];
    let cfg = ImuConfig {
        dt,
        initial: q(-dt),
        v0: v(0.0),
        p0: p(0.0),
        ..Default::default()
    };
    let to32 = |x: &[DVec3]| x.iter().map(|y| y.as_vec3()).collect::<Vec<Vec3>>();
    let given32: Vec<Quat> = given.iter().map(|x| x.as_quat()).collect();
    let (accel32, gyro32) = (to32(&accel), to32(&gyro));
    let worst = |pos: &[DVec3]| {
        pos.iter()
            .enumerate()
            .map(|(k, x)| (*x - p(t(k))).length())
            .fold(0.0, f64::max)
    };
    let up = |x: &[Vec3]| x.iter().map(|y| y.as_dvec3()).collect::<Vec<DVec3>>();
    println!(
        "N = {n} samples at 1 kHz ({} s); final |p| = {:.0} m",
        n as f64 * dt,
        p(t(n - 1)).length()
    );
    let gpu = quatflux::gpu::Gpu::new(Default::default()).ok();
    for (label, mode) in [
        ("given orientation", true),
        ("orientation from the gyro", false),
    ] {
        println!("{label}: largest position error");
        let (o64, o32) = if mode {
            (
                Orientation::Given(&given[..]),
                Orientation::Given(&given32[..]),
            )
        } else {
            (Orientation::Gyro, Orientation::Gyro)
        };
        let r = process_f64(o64, &gyro, &accel, None, &cfg).unwrap();
        println!("  CPU f64 reference           {:.3e} m", worst(&r.position));
        // What the f32 data allows: f64 on the f32-rounded inputs, results rounded to f32.
        let given_up: Vec<DQuat> = given32.iter().map(|q| q.as_dquat()).collect();
        let o_up = if mode {
            Orientation::Given(&given_up[..])
        } else {
            Orientation::Gyro
        };
        let d = process_f64(o_up, &up(&gyro32), &up(&accel32), None, &cfg).unwrap();
        let through: Vec<DVec3> = d.position.iter().map(|p| p.as_vec3().as_dvec3()).collect();
        let allowed = worst(&through);
        println!("  f64 on f32 inputs (limit)   {allowed:.3e} m");
        let f = process(o32, &gyro32, &accel32, None, &cfg).unwrap();
        let e = worst(&up(&f.position));
        println!(
            "  CPU f32                     {e:.3e} m ({:.2}x)",
            e / allowed
        );
        if let Some(gpu) = &gpu {
            let o = gpu.imu(o32, &gyro32, &accel32, None, &cfg).unwrap();
            let e = worst(&up(&o.position));
            println!(
                "  GPU f32 (df32)              {e:.3e} m ({:.2}x)   [{}]",
                e / allowed,
                gpu.adapter().name
            );
        }
    }
}
