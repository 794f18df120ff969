//! `random_rotations`: the documented stream (golden values, the same bits for any thread count
//! and any split into calls) and its distribution on SO(3) (the angle's CDF (θ − sin θ)/π by a
//! Kolmogorov–Smirnov bound, its first two moments, and a chi-square of a rotated axis).

use glam::{DQuat, DVec3};
use quatflux::cpu::{f32 as c32, f64 as c64};

fn draw(seed: u64, n: usize) -> Vec<DQuat> {
    let mut out = vec![DQuat::IDENTITY; n];
    c64::random_rotations(seed, 0, &mut out).unwrap();
    out
}

#[test]
fn the_stream_is_pinned_by_golden_values() {
    let q = draw(0, 3);
    let bits: Vec<[u64; 4]> = q.iter().map(|q| q.to_array().map(f64::to_bits)).collect();
    let want: [[u64; 4]; 3] = GOLDEN;
    assert_eq!(bits, want, "seed 0, rows 0..3: {q:?}");
    for (got, py) in q.iter().zip(PYTHON) {
        assert!(
            (*got - DQuat::from_array(py)).length() < 1e-15,
            "{got} against Python's {py:?}"
        );
    }
    // f32 is the f64 row rounded once.
    let mut f = [glam::Quat::IDENTITY; 3];
    c32::random_rotations(0, 0, &mut f).unwrap();
    for (a, b) in f.iter().zip(&q) {
        assert_eq!(*a, b.as_quat());
    }
}

/// Seed 0, rows 0..3, as bits. The same rows from Python's `math.sin`/`math.cos` on the documented
/// stream agree to 1e-16: (0.1424712467759032, -0.31046921848788345, 0.15538076042371954,
/// 0.9269129557319766), (0.10572360733745068, 0.13394230361513149, 0.8713080577251817,
/// -0.46011329767460507), (-0.9006014925302994, 0.12267471496813907, 0.4168216981866037,
/// 0.011293267043628529).
const PYTHON: [[f64; 4]; 3] = [
    [
        0.1424712467759032,
        -0.31046921848788345,
        0.15538076042371954,
        0.9269129557319766,
    ],
    [
        0.10572360733745068,
        0.13394230361513149,
        0.8713080577251817,
        -0.46011329767460507,
    ],
    [
        -0.9006014925302994,
        0.12267471496813907,
        0.4168216981866037,
        0.011293267043628529,
    ],
];

const GOLDEN: [[u64; 4]; 3] = [
    [
        4594301087921663165,
        13822636572999449891,
        4594766202168493885,
        4606524109229355246,
    ],
    [
        4592282609440912248,
        4593993800359737440,
        4606023264833468494,
        13825332321076503977,
    ],
    [
        13829659153492389762,
        4593504065473057606,
        4601180412096438424,
        4577663746996986959,
    ],
];

#[test]
fn the_same_bits_for_any_thread_count_and_any_split() {
    let n = 100_000;
    let whole = draw(12345, n);
    for threads in [1, 3, 8] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let got = pool.install(|| draw(12345, n));
        assert!(
            got.iter()
                .zip(&whole)
                .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)),
            "{threads} threads"
        );
    }
    // Rows first.. of a later call continue the stream.
    let mut parts = vec![DQuat::IDENTITY; n];
    let (a, b) = parts.split_at_mut(33_333);
    c64::random_rotations(12345, 0, a).unwrap();
    c64::random_rotations(12345, 33_333, b).unwrap();
    assert_eq!(parts, whole);
    assert_ne!(draw(12346, 10), whole[..10], "another seed, another stream");
    for q in &whole {
        assert!((q.length() - 1.0).abs() < 4.0 * f64::EPSILON, "unit: {q}");
    }
    // Past the stream's end: refused.
    assert!(c64::random_rotations(1, u64::MAX / 3, &mut [DQuat::IDENTITY; 2]).is_err());
}

#[test]
fn the_angles_follow_the_haar_distribution() {
    let n = 200_000;
    let q = draw(2026, n);
    let mut theta: Vec<f64> = q
        .iter()
        .map(|q| 2.0 * DVec3::new(q.x, q.y, q.z).length().atan2(q.w.abs()))
        .collect();
    // Moments: E[θ] = π/2 + 2/π, E[θ²] = π²/3 + 2 (sd of θ ≈ 0.646), each within 5 standard errors.
    let pi = std::f64::consts::PI;
    let mean = theta.iter().sum::<f64>() / n as f64;
    let mean2 = theta.iter().map(|t| t * t).sum::<f64>() / n as f64;
    let se = 0.646 / (n as f64).sqrt();
    assert!(
        (mean - (pi / 2.0 + 2.0 / pi)).abs() < 5.0 * se,
        "E[θ] = {mean}"
    );
    assert!(
        (mean2 - (pi * pi / 3.0 + 2.0)).abs() < 5.0 * 2.0 * se * 2.2,
        "E[θ²] = {mean2}"
    );
    // Kolmogorov–Smirnov against F(θ) = (θ − sin θ)/π: D below the 0.1 % critical value
    // 1.95/√n. A uniform angle, or quaternions normalized from a cube, give D > 0.05.
    theta.sort_by(f64::total_cmp);
    let d = theta
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let f = (t - t.sin()) / pi;
            (f - i as f64 / n as f64)
                .abs()
                .max(((i + 1) as f64 / n as f64 - f).abs())
        })
        .fold(0.0, f64::max);
    assert!(d < 1.95 / (n as f64).sqrt(), "KS D = {d}");
    // The image of the x axis is uniform on the sphere: its z uniform on [−1, 1]; chi-square of
    // 20 bins below the 0.1 % critical value of 19 degrees of freedom (43.8).
    let mut bins = [0usize; 20];
    for q in &q {
        let z = (*q * DVec3::X).z;
        bins[(((z + 1.0) / 2.0 * 20.0) as usize).min(19)] += 1;
    }
    let e = n as f64 / 20.0;
    let chi2: f64 = bins.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    assert!(chi2 < 43.8, "chi-square {chi2}: {bins:?}");
}

#[test]
fn a_wrong_generator_fails_the_ks_bound() {
    // The same bound on quaternions normalized from a uniform cube (a classic mistake) fails:
    // the bound has the power to catch a wrong distribution.
    let n = 200_000;
    let mut s = 99u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let pi = std::f64::consts::PI;
    let mut theta: Vec<f64> = (0..n)
        .map(|_| {
            let q = DQuat::from_xyzw(next(), next(), next(), next()).normalize();
            2.0 * DVec3::new(q.x, q.y, q.z).length().atan2(q.w.abs())
        })
        .collect();
    theta.sort_by(f64::total_cmp);
    let d = theta
        .iter()
        .enumerate()
        .map(|(i, &t)| ((t - t.sin()) / pi - i as f64 / n as f64).abs())
        .fold(0.0, f64::max);
    assert!(d > 1.95 / (n as f64).sqrt(), "KS D = {d}");
}
