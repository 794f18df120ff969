//! f32 results limited by the data (docs/accuracy.md): the CPU f32 pipeline and gyro integration
//! against the f64 pipeline run on the same inputs rounded to f32, on the 5,000 s gyro-only
//! dead-reckoning case (10⁶ samples at 200 Hz, within 9 m), uniform and jittered timestamps.

#[path = "common/dead_reckoning.rs"]
mod dead_reckoning;

use dead_reckoning::{DT, dead_reckoning, limits, widen, worst_angle, worst_position};
use glam::{DQuat, Quat};
use quatflux::Frame;
use quatflux::imu::{Orientation, f32 as imu32};

/// Samples of the case: 5,000 s at 200 Hz.
const N: usize = 1_000_000;

/// How far the f32 result may be from the truth, in multiples of what the f32 data allows.
const RATIO: f64 = 3.0;

fn say(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

#[test]
fn the_cpu_f32_pipeline_is_as_accurate_as_its_f32_inputs_allow() {
    for stepped in [false, true] {
        let case = dead_reckoning(N, stepped);
        let lim = limits(&case);
        let track = match &case.steps {
            None => imu32::process(
                Orientation::Gyro,
                &case.gyro32,
                &case.accel32,
                None,
                &case.cfg,
            ),
            Some(s) => imu32::process_steps(
                Orientation::Gyro,
                &case.gyro32,
                &case.accel32,
                None,
                &case.cfg,
                s,
            ),
        }
        .unwrap();
        let got = worst_position(&widen(&track.position), &lim.truth);
        say(&format!(
            "dead reckoning {} s{}: f64 exact {:.2e} m, f64 on f32 inputs {:.3} m, CPU f32 {:.3} m ({:.2}×)",
            case.times[N - 1].round(),
            if stepped { ", jittered steps" } else { "" },
            lim.exact,
            lim.data,
            got,
            got / lim.data
        ));
        // The case must be one where f32 matters: the data's own error far above f64's.
        assert!(lim.data > 1e3 * lim.exact, "{} vs {}", lim.data, lim.exact);
        assert!(
            got <= RATIO * lim.data,
            "stepped {stepped}: {got} m vs {} m",
            lim.data
        );
    }
}

#[test]
fn cpu_f32_gyro_integration_is_as_accurate_as_its_f32_inputs_allow() {
    let case = dead_reckoning(N, false);
    let initial = case.cfg.initial;
    let mut truth = vec![DQuat::IDENTITY; N];
    quatflux::cpu::f64::integrate_gyro(&case.gyro, DT, initial, Frame::Body, &mut truth).unwrap();
    // What the data allows: f32 rates (and dt, the API's f32), integrated in f64, rounded to f32.
    let mut data = vec![DQuat::IDENTITY; N];
    let dt32 = DT as f32;
    let (g64, q0) = (widen(&case.gyro32), initial.as_quat());
    quatflux::cpu::f64::integrate_gyro(&g64, dt32 as f64, q0.as_dquat(), Frame::Body, &mut data)
        .unwrap();
    let data: Vec<Quat> = data.iter().map(|q| q.as_quat()).collect();
    let allowed = worst_angle(&data, &truth);
    let mut got = vec![Quat::IDENTITY; N];
    quatflux::cpu::f32::integrate_gyro(&case.gyro32, dt32, q0, Frame::Body, &mut got).unwrap();
    let fused = worst_angle(&got, &truth);
    // The two-step form: f32 increments, then the f64-carried scan over them.
    let mut dq = vec![Quat::IDENTITY; N];
    quatflux::cpu::f32::gyro_to_delta(&case.gyro32, dt32, &mut dq).unwrap();
    quatflux::cpu::f32::prefix_product_in_place(&mut dq, q0, Frame::Body).unwrap();
    let two_step = worst_angle(&dq, &truth);
    say(&format!(
        "gyro integration over 5,000 s: f64 on f32 inputs {allowed:.2e} rad, CPU f32 integrate_gyro {fused:.2e} rad, gyro_to_delta + prefix_product {two_step:.2e} rad"
    ));
    assert!(fused <= RATIO * allowed, "{fused} vs {allowed}");
    assert!(two_step <= RATIO * allowed, "{two_step} vs {allowed}");
}
