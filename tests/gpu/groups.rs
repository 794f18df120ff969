//! `mean`, `align` and their per-group forms on the GPU (the sums on the device, src/gpu/groups.rs):
//! against the scipy 1.17 fixtures of tests/scipy_interp.rs, compared as rotations (the angle
//! between result and oracle) within a bound derived per group; against the f64 CPU engine on
//! the same f32 inputs at sizes that cross tiles and chunks; the edge cases; bad rows refused
//! with the CPU engine's own error. Every valid call is checked to have run on the GPU
//! (`reductions_on_cpu`, counted per thread, unchanged), so a silent hand-over to the CPU engine cannot pass.

use std::collections::BTreeMap;

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::{Gpu, reductions_on_cpu};
use rand::RngExt;

use super::common::{angle_between, gaussian_dvec3, rng, uniform_dquat};
use super::devices;

/// One fixture group of `align`: its a and b vectors and weights.
type AlignGroup = (Vec<DVec3>, Vec<DVec3>, Vec<f64>);

/// f32's unit roundoff.
pub(super) const U: f64 = 1.0 / (1u64 << 24) as f64;

/// The numeric rows of a fixture (header skipped).
fn rows(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|line| line.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// The eigenvalues of a symmetric 4×4 matrix, descending (cyclic Jacobi, written here apart from
/// the crate's solver: it only sizes the bounds).
// Matrix indices read as the formulas do.
#[allow(clippy::needless_range_loop)]
fn eigenvalues4(mut a: [[f64; 4]; 4]) -> [f64; 4] {
    for _ in 0..50 {
        for p in 0..3 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for row in a.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    (row[p], row[q]) = (c * x - s * y, s * x + c * y);
                }
                for k in 0..4 {
                    let (x, y) = (a[p][k], a[q][k]);
                    (a[p][k], a[q][k]) = (c * x - s * y, s * x + c * y);
                }
            }
        }
    }
    let mut l = [a[0][0], a[1][1], a[2][2], a[3][3]];
    l.sort_by(|x, y| y.total_cmp(x));
    l
}

/// The bound on the angle between the GPU's mean of f32-rounded rows and the f64 oracle's of
/// the exact rows. Each row's rounding turns q̂q̂ᵀ by at most 2·(2u) (q̂ moves by ≤ 2u after
/// normalization) and its weight by u: ‖δM‖ ≤ 5u·Σw. Davis–Kahan: the top eigenvector turns by
/// sin∠ ≤ ‖δM‖/(gap − ‖δM‖), the rotation by twice that; the output's f32 rounding adds 2u, the
/// df32 sums (2^-44 of Σw) nothing visible. `None` when the gap does not bound it.
fn mean_bound(quats: &[DQuat], weights: &[f64]) -> Option<f64> {
    let mut m = [[0.0; 4]; 4];
    for (q, w) in quats.iter().zip(weights) {
        let q = q.normalize().to_array();
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] += w * q[i] * q[j];
            }
        }
    }
    let l = eigenvalues4(m);
    let dm = 5.0 * U * weights.iter().sum::<f64>();
    (l[0] - l[1] > 2.0 * dm).then(|| 2.0 * dm / (l[0] - l[1] - dm) + 2.0 * U)
}

/// Davenport's matrix of B = Σ w a bᵀ (the CPU engine's, src/cpu/batch/align.rs).
fn davenport(a: &[DVec3], b: &[DVec3], w: &[f64]) -> [[f64; 4]; 4] {
    let mut m = [[0.0; 3]; 3];
    for ((a, b), w) in a.iter().zip(b).zip(w) {
        let (a, b) = (a.to_array(), b.to_array());
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += w * a[i] * b[j];
            }
        }
    }
    let sigma = m[0][0] + m[1][1] + m[2][2];
    let z = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]];
    let mut k = [[0.0; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            k[i][j] = m[i][j] + m[j][i] - if i == j { sigma } else { 0.0 };
        }
        k[i][3] = z[i];
        k[3][i] = z[i];
    }
    k[3][3] = sigma;
    k
}

/// The bound for `align` as [`mean_bound`]: rounding a and b moves B by at most
/// 3u·Σw|a||b| (u|a||b| from each vector, u from the weight), Davenport's K by 3‖δB‖ (it holds
/// B + Bᵀ, tr B and the antisymmetric part): ‖δK‖ ≤ 9u·Σw|a||b|.
fn align_bound(a: &[DVec3], b: &[DVec3], w: &[f64]) -> Option<f64> {
    let l = eigenvalues4(davenport(a, b, w));
    let scale: f64 = a
        .iter()
        .zip(b)
        .zip(w)
        .map(|((a, b), w)| w * a.length() * b.length())
        .sum();
    let dk = 9.0 * U * scale;
    (l[0] - l[1] > 2.0 * dk).then(|| 2.0 * dk / (l[0] - l[1] - dk) + 2.0 * U)
}

/// The rssd bound, through the squares (scipy's ssd is Σw(|a|²+|b|²) − 2λ, which cancels for
/// a close fit): the rounding of the inputs moves Σw(|a|²+|b|²) by 3u of itself and 2λ by
/// 2‖δK‖ ≤ 18u·Σw|a||b| ≤ 9u·Σw(|a|²+|b|²), the f32 output adds u·rssd².
fn rssd_close(got: f64, want: f64, norms: f64) -> bool {
    (got * got - want * want).abs() <= 14.0 * U * norms + 2.0 * U * want * want
}

/// Asserts the call ran on the GPU: the context handed nothing to the CPU engine.
pub(super) fn on_gpu<T>(gpu: &Gpu, call: impl FnOnce() -> T) -> T {
    let before = reductions_on_cpu();
    let out = call();
    assert_eq!(
        reductions_on_cpu(),
        before,
        "{}: ran on the CPU engine",
        gpu.adapter()
    );
    out
}

#[test]
fn mean_matches_scipy_as_rotations_within_the_derived_bound() {
    let (mut labels, mut quats, mut weights) = (Vec::new(), Vec::new(), Vec::new());
    let mut groups: BTreeMap<i64, (Vec<DQuat>, Vec<f64>)> = BTreeMap::new();
    for r in rows("scipy_mean_in.csv") {
        let q = DQuat::from_xyzw(r[2], r[3], r[4], r[5]);
        let w = if r[1] < 0.0 { 1.0 } else { r[1] };
        labels.push(r[0] as i64);
        quats.push(q.as_quat());
        weights.push(w as f32);
        let g = groups.entry(r[0] as i64).or_default();
        g.0.push(q);
        g.1.push(w);
    }
    let want: Vec<(i64, DQuat)> = rows("scipy_mean_out.csv")
        .iter()
        .map(|r| (r[0] as i64, DQuat::from_xyzw(r[1], r[2], r[3], r[4])))
        .collect();
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            let (got_labels, got) = on_gpu(gpu, || {
                gpu.mean_groups(&quats, Some(&weights), &labels).unwrap()
            });
            assert_eq!(got_labels, want.iter().map(|w| w.0).collect::<Vec<_>>());
            for (k, (label, oracle)) in want.iter().enumerate() {
                let (qs, ws) = &groups[label];
                let bound = mean_bound(qs, ws).expect("the fixture's groups have a gap");
                let angle = angle_between(got[k].as_dquat(), *oracle);
                assert!(
                    angle <= bound,
                    "{} group {label}: {angle:e} > {bound:e}",
                    gpu.adapter()
                );
                assert!(got[k].w >= 0.0);
                // The f32 bound: 2e-6 relative, as a rotation angle.
                assert!(angle <= 2e-6, "group {label}: {angle:e}");
                // Each group alone.
                let q32: Vec<Quat> = qs.iter().map(|q| q.as_quat()).collect();
                let w32: Vec<f32> = ws.iter().map(|w| *w as f32).collect();
                let alone = on_gpu(gpu, || gpu.mean(&q32, Some(&w32)).unwrap());
                assert!(
                    angle_between(alone.as_dquat(), *oracle) <= bound,
                    "group {label} alone"
                );
            }
        }
    }
}

#[test]
fn align_matches_scipy_as_rotations_within_the_derived_bound() {
    let (mut labels, mut a, mut b, mut w) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut groups: BTreeMap<i64, AlignGroup> = BTreeMap::new();
    for r in rows("scipy_align_in.csv") {
        let (va, vb) = (DVec3::new(r[2], r[3], r[4]), DVec3::new(r[5], r[6], r[7]));
        let weight = if r[1] < 0.0 { 1.0 } else { r[1] };
        labels.push(r[0] as i64);
        a.push(va.as_vec3());
        b.push(vb.as_vec3());
        w.push(weight as f32);
        let g = groups.entry(r[0] as i64).or_default();
        g.0.push(va);
        g.1.push(vb);
        g.2.push(weight);
    }
    let want: Vec<(i64, DQuat, f64)> = rows("scipy_align_out.csv")
        .iter()
        .map(|r| (r[0] as i64, DQuat::from_xyzw(r[1], r[2], r[3], r[4]), r[5]))
        .collect();
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            let (got_labels, got, rssd) =
                on_gpu(gpu, || gpu.align_groups(&a, &b, Some(&w), &labels).unwrap());
            assert_eq!(got_labels, want.iter().map(|w| w.0).collect::<Vec<_>>());
            for (k, (label, oracle, oracle_rssd)) in want.iter().enumerate() {
                let (ga, gb, gw) = &groups[label];
                let angle = angle_between(got[k].as_dquat(), *oracle);
                let norms: f64 = ga
                    .iter()
                    .zip(gb)
                    .zip(gw)
                    .filter(|(_, w)| w.is_finite())
                    .map(|((a, b), w)| w * (a.length_squared() + b.length_squared()))
                    .sum();
                let special = ga.len() == 1 || gw.iter().any(|w| w.is_infinite());
                if special {
                    // scipy's one pair / primary vector: the CPU engine's f64 steps on the
                    // group's rows, each an exact-direction construction from the f32 vectors
                    // (a rounded vector turns by ≤ 2u, the rotation by ≤ 2·2u each for the
                    // primary and the secondary angle), then the output's 2u.
                    assert!(angle <= 10.0 * U, "group {label} (special): {angle:e}");
                } else {
                    let bound = align_bound(ga, gb, gw).expect("a gap");
                    assert!(
                        angle <= bound,
                        "{} group {label}: {angle:e} > {bound:e}",
                        gpu.adapter()
                    );
                    assert!(got[k].w >= 0.0);
                }
                assert!(angle <= 2e-6, "group {label}: {angle:e}");
                assert!(
                    rssd_close(f64::from(rssd[k]), *oracle_rssd, norms.max(1e-300)),
                    "group {label}: rssd {} vs {oracle_rssd}",
                    rssd[k]
                );
            }
        }
    }
}

/// Quaternions within `spread` rad of a random centre (a mean with a clear gap), q or −q at
/// random (the chordal mean does not see the sign).
pub(super) fn clustered_quats(seed: u64, n: usize, spread: f64) -> Vec<Quat> {
    let mut r = rng(seed);
    let centre = uniform_dquat(&mut r);
    (0..n)
        .map(|_| {
            let v = gaussian_dvec3(&mut r) * (spread / 3.0);
            let q = centre * DQuat::from_scaled_axis(v);
            let sign = if r.random::<bool>() { 1.0 } else { -1.0 };
            (q * sign * r.random_range(0.5..2.0)).as_quat()
        })
        .collect()
}

/// Vector pairs a = R b + noise for one random R per call.
pub(super) fn pairs(seed: u64, n: usize, noise: f64) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut r = rng(seed);
    let rot = uniform_dquat(&mut r);
    let b: Vec<DVec3> = (0..n).map(|_| gaussian_dvec3(&mut r) * 2.0).collect();
    let a = b.iter().map(|v| rot * *v + gaussian_dvec3(&mut r) * noise);
    (
        a.map(|v| v.as_vec3()).collect(),
        b.iter().map(|v| v.as_vec3()).collect(),
    )
}

fn widen_q(q: &[Quat]) -> Vec<DQuat> {
    q.iter().map(|q| q.as_dquat()).collect()
}

fn widen_v(v: &[Vec3]) -> Vec<DVec3> {
    v.iter().map(|v| v.as_dvec3()).collect()
}

fn widen_f(w: &[f32]) -> Vec<f64> {
    w.iter().map(|&x| f64::from(x)).collect()
}

/// Against the f64 CPU engine on the same (f32) rows, the sums' rounding and the output's are
/// all that differ: for these clustered sets (gap ≥ Σw/2) the df32 sums' 2^-40·Σw turns the
/// eigenvector by 2^-39 at most, the f32 output by ≤ 2u as a rotation: 3u in all.
pub(super) const VS_F64: f64 = 3.0 * U;

/// Group labels for `n` rows: groups of 1..=`most` rows, labels shuffled (rows out of order).
fn labels(seed: u64, n: usize, most: usize) -> Vec<i64> {
    let mut r = rng(seed);
    let mut labels = Vec::with_capacity(n);
    let mut g = 0i64;
    while labels.len() < n {
        let len = r.random_range(1..=most).min(n - labels.len());
        labels.extend(std::iter::repeat_n(g * 7 - 1000, len));
        g += 1;
    }
    for i in (1..n).rev() {
        labels.swap(i, r.random_range(0..=i));
    }
    labels
}

#[test]
fn mean_matches_the_f64_cpu_on_large_and_many_groups() {
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            // 10^5 rows in one group, weighted, with and without labels.
            let n = 100_000;
            let q = clustered_quats(1, n, 0.8);
            let mut r = rng(2);
            let w: Vec<f32> = (0..n)
                .map(|i| {
                    if i % 9 == 0 {
                        0.0
                    } else {
                        r.random_range(0.0..3.0)
                    }
                })
                .collect();
            let want = c64::mean(&widen_q(&q), Some(&widen_f(&w))).unwrap();
            let got = on_gpu(gpu, || gpu.mean(&q, Some(&w)).unwrap());
            assert!(
                angle_between(got.as_dquat(), want) <= VS_F64,
                "{} one group",
                gpu.adapter()
            );
            let (l, got) = on_gpu(gpu, || gpu.mean_groups(&q, Some(&w), &vec![3; n]).unwrap());
            assert_eq!(l, [3]);
            assert!(angle_between(got[0].as_dquat(), want) <= VS_F64);
            // 10^4 groups of 1–20 rows, labels out of order, unweighted.
            let labels = labels(3, 110_000, 20);
            let q = clustered_quats(4, labels.len(), 0.8);
            let (wl, want) = c64::mean_groups(&widen_q(&q), None, &labels).unwrap();
            let (gl, got) = on_gpu(gpu, || gpu.mean_groups(&q, None, &labels).unwrap());
            assert_eq!(gl, wl);
            assert!(gl.len() >= 10_000, "{}", gl.len());
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                let angle = angle_between(g.as_dquat(), *w);
                assert!(
                    angle <= VS_F64,
                    "{} group {}: {angle:e}",
                    gpu.adapter(),
                    gl[k]
                );
                assert!(g.w >= 0.0);
            }
            // The CPU f32 engine sums the same rows in f64: the df32 sums (2^-44) change its
            // f32 answer only where a component lies within that of a rounding boundary, so
            // nearly every group is bit-identical (f32 sums, 2^-24, would change most).
            let (_, cpu32) = c32::mean_groups(&q, None, &labels).unwrap();
            let same = got.iter().zip(&cpu32).filter(|(g, c)| g == c).count();
            assert!(same * 100 >= got.len() * 99, "{same} of {}", got.len());
            // Groups of one row: the row's rotation itself, made unit with w ≥ 0.
            let q = clustered_quats(5, 3000, 3.0);
            let single: Vec<i64> = (0..3000).rev().collect();
            let (gl, got) = on_gpu(gpu, || gpu.mean_groups(&q, None, &single).unwrap());
            assert_eq!(gl, (0..3000).collect::<Vec<i64>>());
            for (k, g) in got.iter().enumerate() {
                let row = q[2999 - k].as_dquat();
                assert!(angle_between(g.as_dquat(), row) <= VS_F64, "row {k}");
            }
        }
    }
}

#[test]
fn align_matches_the_f64_cpu_on_large_and_many_groups() {
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            // 10^5 pairs in one group, weighted.
            let n = 100_000;
            let (a, b) = pairs(7, n, 0.05);
            let mut r = rng(8);
            let w: Vec<f32> = (0..n)
                .map(|i| {
                    if i % 11 == 0 {
                        0.0
                    } else {
                        r.random_range(0.0..2.0)
                    }
                })
                .collect();
            let (want, want_rssd) =
                c64::align(&widen_v(&a), &widen_v(&b), Some(&widen_f(&w))).unwrap();
            let (got, rssd) = on_gpu(gpu, || gpu.align(&a, &b, Some(&w)).unwrap());
            assert!(
                angle_between(got.as_dquat(), want) <= VS_F64,
                "{}",
                gpu.adapter()
            );
            // The sums' rounding moves ssd by 2^-40 of the norms; the f32 output adds u.
            let norms: f64 = a
                .iter()
                .zip(&b)
                .zip(&w)
                .map(|((a, b), w)| {
                    f64::from(*w) * f64::from(a.length_squared() + b.length_squared())
                })
                .sum();
            let dssd = (f64::from(rssd).powi(2) - want_rssd.powi(2)).abs();
            assert!(
                dssd <= 2.0 * U * want_rssd.powi(2) + norms * 2f64.powi(-40),
                "{rssd} vs {want_rssd}"
            );
            // 10^4 groups of 1–20 pairs, out of order: single pairs take scipy's special case.
            let labels = labels(9, 110_000, 20);
            let (a, b) = pairs(10, labels.len(), 0.1);
            let (wl, want, want_rssd) =
                c64::align_groups(&widen_v(&a), &widen_v(&b), None, &labels).unwrap();
            let (gl, got, rssd) = on_gpu(gpu, || gpu.align_groups(&a, &b, None, &labels).unwrap());
            assert_eq!(gl, wl);
            for k in 0..gl.len() {
                let angle = angle_between(got[k].as_dquat(), want[k]);
                // Two or three pairs may sit close to a line: the gap then sizes the bound.
                assert!(
                    angle <= 1e-5,
                    "{} group {}: {angle:e}",
                    gpu.adapter(),
                    gl[k]
                );
                assert!(
                    (f64::from(rssd[k]) - want_rssd[k]).abs() <= 1e-5 * (1.0 + want_rssd[k]),
                    "group {}",
                    gl[k]
                );
            }
            let close = (0..gl.len())
                .filter(|&k| angle_between(got[k].as_dquat(), want[k]) <= VS_F64)
                .count();
            assert!(close * 100 >= gl.len() * 99, "{close} of {}", gl.len());
        }
    }
}
