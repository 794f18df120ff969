//! The streaming drivers: chunks in flight several at a time, host copies on several threads,
//! pooled buffers, the filter's states read mid-call.

use crate::common::{angle_between, gaussian_dvec3s, uniform_dquats};
use crate::{devices, f32q, f32v};
use glam::{Quat, Vec3};
use quatflux::gpu::{Gpu, GpuOptions};

/// Rows per chunk of the test's own contexts: 1.12 MB of quaternions per chunk (over the 1 MiB
/// above which host copies are split over threads) and 0.84 MB of vectors (under it), so both
/// copy paths run.
const CHUNK: usize = 70_000;

/// One fresh context per adapter with `chunk_rows` (fresh: the shared ones are used by other
/// tests at the same time, which would move the pool's counter).
fn fresh(chunk_rows: Option<usize>) -> Vec<Gpu> {
    let options = GpuOptions {
        poison_outputs: true,
        chunk_rows,
        ..Default::default()
    };
    Gpu::adapters(&options)
        .into_iter()
        .map(|a| Gpu::from_adapter(a, options.clone()).unwrap())
        .collect()
}

/// Elementwise results do not depend on how the rows are chunked: six chunks, three in flight
/// at once, give the bytes one chunk gives (the kernel computes each row alone, so any other
/// result is a chunk landing in the wrong place or a copy cut short); rotate_each and
/// compose_each, outputs poisoned first.
#[test]
fn chunks_in_flight_three_at_a_time_give_the_single_chunk_results_bit_for_bit() {
    let n = 5 * CHUNK + 11;
    let q = f32q(&uniform_dquats(31, n));
    let b = f32q(&uniform_dquats(32, n));
    let v = f32v(&gaussian_dvec3s(33, n));
    let chunked = fresh(Some(CHUNK));
    for (gpu, d) in chunked.iter().zip(devices()) {
        let whole = &d.full;
        let bits = |x: &[Vec3]| {
            x.iter()
                .flat_map(|v| v.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        let (mut got, mut want) = (vec![Vec3::NAN; n], vec![Vec3::NAN; n]);
        gpu.rotate_each(&q, &v, &mut got).unwrap();
        whole.rotate_each(&q, &v, &mut want).unwrap();
        assert!(
            bits(&got) == bits(&want),
            "{}: rotate_each differs across chunks",
            gpu.adapter()
        );
        let qbits = |x: &[Quat]| {
            x.iter()
                .flat_map(|q| q.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        let (mut got, mut want) = (vec![Quat::NAN; n], vec![Quat::NAN; n]);
        gpu.compose_each(&q, &b, &mut got).unwrap();
        whole.compose_each(&q, &b, &mut want).unwrap();
        assert!(
            qbits(&got) == qbits(&want),
            "{}: compose_each differs across chunks",
            gpu.adapter()
        );
        // One, two (the driver before) or three chunks in flight: the same bytes.
        for depth in [1, 2, 3] {
            gpu.set_chunks_in_flight(depth);
            let mut got = vec![Vec3::NAN; n];
            gpu.rotate_each(&q, &v, &mut got).unwrap();
            assert!(
                bits(&got) == bits(&want_rotated(whole, &q, &v)),
                "{}: {depth} in flight",
                gpu.adapter()
            );
        }
        // Fewer chunks than sets (one, two), then many again: no chunk of a call left behind.
        for m in [1, CHUNK, CHUNK + 1, 3 * CHUNK] {
            let mut got = vec![Vec3::NAN; m];
            gpu.rotate_each(&q[..m], &v[..m], &mut got).unwrap();
            assert!(
                bits(&got) == bits(&want_rotated(whole, &q[..m], &v[..m])),
                "{}: n = {m}",
                gpu.adapter()
            );
        }
    }
}

fn want_rotated(gpu: &Gpu, q: &[Quat], v: &[Vec3]) -> Vec<Vec3> {
    let mut out = vec![Vec3::NAN; q.len()];
    gpu.rotate_each(q, v, &mut out).unwrap();
    out
}

/// A repeated call of the same size builds no buffers (elementwise and IMU pipeline), a larger
/// one grows the pool once, and a smaller one after it reuses the grown buffers.
#[test]
fn repeated_calls_reuse_the_pooled_buffers() {
    use quatflux::imu::{ImuConfig, Orientation};
    for gpu in fresh(Some(CHUNK)) {
        let n = 2 * CHUNK + 5;
        let q = f32q(&uniform_dquats(41, n));
        let v = f32v(&gaussian_dvec3s(42, n));
        let mut out = vec![Vec3::NAN; n];
        gpu.rotate_each(&q, &v, &mut out).unwrap();
        let after_first = gpu.pooled_builds();
        assert!(after_first > 0, "the first call builds its sets");
        gpu.rotate_each(&q, &v, &mut out).unwrap();
        gpu.rotate_each(&q[..10], &v[..10], &mut out[..10]).unwrap();
        assert_eq!(
            gpu.pooled_builds(),
            after_first,
            "{}: elementwise",
            gpu.adapter()
        );

        let cfg = ImuConfig {
            dt: 0.01,
            ..Default::default()
        };
        let accel = vec![Vec3::new(0.1, 0.2, 9.8); n];
        let run = |m: usize| {
            gpu.imu(Orientation::Gyro, &v[..m], &accel[..m], None, &cfg)
                .unwrap()
        };
        let first = run(n);
        let built = gpu.pooled_builds();
        assert_eq!(
            built,
            after_first + 1,
            "{}: the IMU pipeline builds one set",
            gpu.adapter()
        );
        let second = run(n);
        assert_eq!(
            gpu.pooled_builds(),
            built,
            "{}: a second IMU call of the same size",
            gpu.adapter()
        );
        // The same call twice gives the same bytes (no chunk read from a stale readback).
        assert!(first.velocity == second.velocity && first.orientation == second.orientation);
        run(100);
        assert_eq!(
            gpu.pooled_builds(),
            built,
            "{}: a smaller IMU call",
            gpu.adapter()
        );
    }
    // The default chunk (larger than CHUNK) on a context that has run small calls: grown once.
    let gpu = &fresh(None)[0];
    let cfg = ImuConfig::default();
    let small = vec![Vec3::new(0.0, 0.0, 9.8); 1000];
    gpu.imu(Orientation::Gyro, &small, &small, None, &cfg)
        .unwrap();
    let before = gpu.pooled_builds();
    let big = vec![Vec3::new(0.0, 0.0, 9.8); 3000];
    gpu.imu(Orientation::Gyro, &big, &big, None, &cfg).unwrap();
    assert_eq!(
        gpu.pooled_builds(),
        before + 1,
        "a larger call grows the pool once"
    );
    gpu.imu(Orientation::Gyro, &small, &small, None, &cfg)
        .unwrap();
    assert_eq!(gpu.pooled_builds(), before + 1);
}

/// The filter's states read mid-call: after every window, each running recording's state
/// equals the CPU filter's state after the same number of samples (run alone on those samples)
/// within the filter tests' bound between the two f32 paths (1e-5 rad; the Mahony integral
/// within 1e-5 of its size plus 1e-6, the same relative rounding); the counts increase, end at
/// each recording's length, and the last state is what the call leaves in `states`.
#[test]
fn the_filter_states_read_mid_call_match_the_cpu_after_the_same_samples() {
    use crate::common::filter_recording;
    use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState, f32 as cpu32};
    use quatflux::imu::EarthFrame;
    let dt = 0.01;
    let long = filter_recording(
        3000,
        dt,
        0.3,
        glam::DVec3::new(0.004, -0.003, 0.002),
        (0.01, 0.05, 0.5),
        7,
    );
    let (g, a, m) = (f32v(&long.gyro), f32v(&long.accel), f32v(&long.mag));
    let lengths = [3000usize, 1000, 257, 0, 5];
    let mut offsets = vec![0];
    for l in lengths {
        offsets.push(offsets.last().unwrap() + l);
    }
    let pick =
        |v: &[Vec3]| -> Vec<Vec3> { lengths.iter().flat_map(|&l| v[..l].to_vec()).collect() };
    let (gi, ai, mi) = (pick(&g), pick(&a), pick(&m));
    let batch = Batch {
        offsets: &offsets,
        gyro: &gi,
        accel: &ai,
        mag: Some(&mi),
    };
    let cfg = FilterConfig::new(FilterKind::Mahony { kp: 0.5, ki: 0.1 }, dt, EarthFrame::Enu);
    let init: Vec<FilterState<Quat, Vec3>> = (0..lengths.len())
        .map(|i| FilterState::<Quat, Vec3>::new(Quat::from_rotation_z(0.1 * i as f32)))
        .collect();
    for d in devices() {
        // The small-chunk context: windows of 256 steps, so the long recording has twelve.
        let gpu = &d.small;
        let mut seen: Vec<Vec<(usize, FilterState<Quat, Vec3>)>> = vec![Vec::new(); lengths.len()];
        let mut states = init.clone();
        let mut out = vec![Quat::NAN; gi.len()];
        gpu.filter_observed(&cfg, &batch, None, &mut states, &mut out, |r, k, s| {
            seen[r].push((k, *s))
        })
        .unwrap();
        for (r, views) in seen.iter().enumerate() {
            let counts: Vec<usize> = views.iter().map(|v| v.0).collect();
            assert!(
                counts.windows(2).all(|w| w[0] < w[1]),
                "{}: recording {r}: {counts:?}",
                gpu.adapter()
            );
            if lengths[r] == 0 {
                assert!(views.is_empty());
                continue;
            }
            assert_eq!(counts.last(), Some(&lengths[r]));
            if lengths[r] == 3000 {
                assert!(counts.len() >= 3, "{}: only {counts:?}", gpu.adapter());
            }
            let last = views.last().unwrap().1;
            assert_eq!((last.q, last.integral), (states[r].q, states[r].integral));
            for &(k, got) in views {
                let at = offsets[r];
                let one = Batch {
                    offsets: &[0, k],
                    gyro: &gi[at..at + k],
                    accel: &ai[at..at + k],
                    mag: Some(&mi[at..at + k]),
                };
                let mut want = [init[r]];
                cpu32::run(&cfg, &one, &mut want, &mut vec![Quat::NAN; k]).unwrap();
                let angle = angle_between(got.q.as_dquat(), want[0].q.as_dquat());
                let drift = (got.integral - want[0].integral).length();
                assert!(
                    angle < 1e-5 && drift < 1e-5 * want[0].integral.length() + 1e-6,
                    "{}: recording {r} after {k} samples: {angle:.2e} rad, integral off by {drift:.2e}",
                    gpu.adapter()
                );
            }
        }
        // Observing changes nothing: the outputs and states of the plain call, bit for bit.
        let mut plain_states = init.clone();
        let mut plain = vec![Quat::NAN; gi.len()];
        gpu.filter(&cfg, &batch, &mut plain_states, &mut plain)
            .unwrap();
        assert!(plain == out);
        assert!(
            plain_states
                .iter()
                .zip(&states)
                .all(|(x, y)| x.q == y.q && x.integral == y.integral)
        );
    }
}
