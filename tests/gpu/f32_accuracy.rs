//! f32 results limited by the data on the GPU (docs/accuracy.md): the IMU pipeline and gyro
//! integration, in double-f32 on the device, against the f64 pipeline run on the same inputs
//! rounded to f32, on the 5,000 s gyro-only dead-reckoning case, on every adapter.

#[path = "../common/dead_reckoning.rs"]
mod dead_reckoning;

use dead_reckoning::{DT, dead_reckoning, limits, widen, worst_angle, worst_position};
use glam::{DQuat, Quat};
use quatflux::Frame;
use quatflux::gpu::Gpu;
use quatflux::imu::Orientation;

use crate::{devices, say};

/// How far the f32 result may be from the truth, in multiples of what the f32 data allows.
const RATIO: f64 = 3.0;

/// The context to run a long job on: GL serializes every call through one context lock, which
/// other tests' threads may wait on for at most a second, so there the job goes in 1,000-row
/// chunks (each submission short); elsewhere in one chunk.
fn context(d: &crate::Device) -> &Gpu {
    match d.full.adapter().backend {
        wgpu::Backend::Gl => &d.small,
        _ => &d.full,
    }
}

#[test]
fn the_gpu_imu_pipeline_is_as_accurate_as_its_f32_inputs_allow() {
    // The whole case, uniform and jittered steps, then a shorter one across 1,000-row chunks
    // everywhere (the df32 carries of orientation, velocity and position between chunks).
    for (n, stepped, small) in [
        (1_000_000, false, false),
        (1_000_000, true, false),
        (100_000, false, true),
    ] {
        let case = dead_reckoning(n, stepped);
        let lim = limits(&case);
        assert!(lim.data > 1e3 * lim.exact, "{} vs {}", lim.data, lim.exact);
        let (g, a, cfg) = (&case.gyro32, &case.accel32, &case.cfg);
        for d in devices() {
            let gpu = if small { &d.small } else { context(d) };
            let track = match &case.steps {
                None => gpu.imu(Orientation::Gyro, g, a, None, cfg),
                Some(s) => gpu.imu_steps(Orientation::Gyro, g, a, None, cfg, s),
            }
            .unwrap();
            let got = worst_position(&widen(&track.position), &lim.truth);
            say(&format!(
                "{}: dead reckoning {:.0} s{}: f64 on f32 inputs {:.3e} m, GPU f32 {:.3e} m ({:.2}×)",
                gpu.adapter(),
                case.times[n - 1],
                if stepped { ", jittered steps" } else { "" },
                lim.data,
                got,
                got / lim.data
            ));
            assert!(
                got <= RATIO * lim.data,
                "{} n {n} stepped {stepped}: {got} m vs {} m",
                gpu.adapter(),
                lim.data
            );
        }
    }
}

#[test]
fn gpu_gyro_integration_is_as_accurate_as_its_f32_inputs_allow() {
    let n = 1_000_000;
    let case = dead_reckoning(n, false);
    let q0 = case.cfg.initial.as_quat();
    let dt32 = DT as f32;
    let mut truth = vec![DQuat::IDENTITY; n];
    quatflux::cpu::f64::integrate_gyro(&case.gyro, DT, case.cfg.initial, Frame::Body, &mut truth)
        .unwrap();
    let mut data = vec![DQuat::IDENTITY; n];
    quatflux::cpu::f64::integrate_gyro(
        &widen(&case.gyro32),
        dt32 as f64,
        q0.as_dquat(),
        Frame::Body,
        &mut data,
    )
    .unwrap();
    let data: Vec<Quat> = data.iter().map(|q| q.as_quat()).collect();
    let allowed = worst_angle(&data, &truth);
    for d in devices() {
        let mut got = vec![Quat::NAN; n];
        context(d)
            .integrate_gyro(&case.gyro32, dt32, q0, Frame::Body, &mut got)
            .unwrap();
        let err = worst_angle(&got, &truth);
        say(&format!(
            "{}: gyro integration over 5,000 s: f64 on f32 inputs {allowed:.2e} rad, GPU {err:.2e} rad",
            d.full.adapter()
        ));
        assert!(
            err <= RATIO * allowed,
            "{}: {err} vs {allowed}",
            d.full.adapter()
        );
    }
}
