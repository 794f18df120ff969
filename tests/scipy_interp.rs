//! slerp, mean and align against scipy 1.17.1 (fixtures made by
//! `tests/data/make_scipy_interp_fixtures.py`), in f64 (≤ 1e-12) and f32 (2e-6), with the edge
//! cases: antipodal keys and means, one vector pair, groups of one row, empty and 1-row inputs.

mod common;

use common::quat_diff_up_to_sign;
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use std::collections::BTreeMap;

/// The numeric rows of a fixture (header skipped).
fn rows(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|line| line.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn dquat(v: &[f64]) -> DQuat {
    DQuat::from_xyzw(v[0], v[1], v[2], v[3])
}

fn narrow(q: DQuat) -> Quat {
    q.as_quat()
}

/// Largest component difference, with the sign kept (slerp reproduces scipy's own sign).
fn quat_diff(a: DQuat, b: DQuat) -> f64 {
    (a - b).to_array().iter().fold(0.0, |m, x| m.max(x.abs()))
}

type SlerpCase = (Vec<f64>, Vec<DQuat>, Vec<f64>, Vec<DQuat>);

fn slerp_cases() -> BTreeMap<i64, SlerpCase> {
    let mut cases: BTreeMap<i64, SlerpCase> = BTreeMap::new();
    for r in rows("scipy_slerp_keys.csv") {
        let c = cases.entry(r[0] as i64).or_default();
        c.0.push(r[1]);
        c.1.push(dquat(&r[2..]));
    }
    for r in rows("scipy_slerp_at.csv") {
        let c = cases.get_mut(&(r[0] as i64)).unwrap();
        c.2.push(r[1]);
        c.3.push(dquat(&r[2..]));
    }
    cases
}

#[test]
fn slerp_matches_scipy_in_f64_and_f32_with_its_sign() {
    let cases = slerp_cases();
    assert_eq!(cases.len(), 3);
    for (case, (times, keys, at, want)) in &cases {
        let mut out = vec![DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0); at.len()];
        c64::slerp(times, keys, at, false, &mut out).unwrap();
        let f32_keys: Vec<Quat> = keys.iter().map(|q| narrow(*q)).collect();
        let mut out32 = vec![Quat::from_xyzw(f32::NAN, 0.0, 0.0, 0.0); at.len()];
        c32::slerp(times, &f32_keys, at, false, &mut out32).unwrap();
        for i in 0..at.len() {
            let d = quat_diff(out[i], want[i]);
            assert!(
                d <= 1e-12,
                "case {case} t={}: {} vs scipy {} ({d:e})",
                at[i],
                out[i],
                want[i]
            );
            let d32 = quat_diff_up_to_sign(out32[i].as_dquat(), want[i]);
            assert!(
                d32 <= 2e-6,
                "case {case} f32 t={}: {} vs {} ({d32:e})",
                at[i],
                out32[i],
                want[i]
            );
        }
        // Exact at a key: the key itself made unit, or its negation (the arc's end).
        let mut at_key = [DQuat::IDENTITY];
        c64::slerp(times, keys, &times[1..2], false, &mut at_key).unwrap();
        let key = keys[1].normalize();
        assert!(
            at_key[0] == key || at_key[0] == -key,
            "case {case}: {} vs {key}",
            at_key[0]
        );
    }
}

#[test]
fn slerp_of_a_key_and_its_negation_stays_put() {
    // Keys q and −q are one rotation: every time between them is q (up to sign), not a turn.
    let q = DQuat::from_rotation_y(1.1);
    let mut out = [DQuat::IDENTITY; 5];
    c64::slerp(
        &[0.0, 1.0],
        &[q, -q],
        &[0.0, 0.25, 0.5, 0.75, 1.0],
        false,
        &mut out,
    )
    .unwrap();
    for o in out {
        assert!(quat_diff_up_to_sign(o, q) < 1e-15, "{o}");
    }
}

#[test]
fn slerp_refuses_bad_times_and_clamps_when_asked() {
    let keys = [
        DQuat::IDENTITY,
        DQuat::from_rotation_z(1.0),
        DQuat::from_rotation_z(2.0),
    ];
    let mut out = [DQuat::IDENTITY; 2];
    let err = c64::slerp(&[0.0, 1.0, 1.0], &keys, &[0.5, 0.6], false, &mut out).unwrap_err();
    assert!(err.to_string().contains("row 2"), "{err}");
    let err = c64::slerp(&[0.0, 1.0, 2.0], &keys, &[0.5, 2.5], false, &mut out).unwrap_err();
    assert!(
        err.to_string().contains("row 1") && err.to_string().contains("outside"),
        "{err}"
    );
    c64::slerp(&[0.0, 1.0, 2.0], &keys, &[-3.0, 2.5], true, &mut out).unwrap();
    assert!(quat_diff(out[0], keys[0]) == 0.0);
    assert!(quat_diff_up_to_sign(out[1], keys[2]) < 1e-15);
    let err = c64::slerp(&[0.0], &keys[..1], &[0.0], false, &mut out[..1]).unwrap_err();
    assert!(err.to_string().contains("at least 2"), "{err}");
    // No query: nothing to do.
    c64::slerp(&[0.0, 1.0], &keys[..2], &[], false, &mut []).unwrap();
    let err = c64::slerp(&[0.0, 1.0], &keys[..2], &[f64::NAN], false, &mut out[..1]).unwrap_err();
    assert!(err.to_string().contains("at"), "{err}");
}

#[test]
fn slerp_unsorted_and_sorted_queries_agree_over_many_chunks() {
    let n = 100_000;
    let times: Vec<f64> = (0..50).map(|k| k as f64 * 0.37).collect();
    let keys: Vec<DQuat> = common::uniform_dquats(11, 50);
    let sorted: Vec<f64> = (0..n)
        .map(|i| 49.0 * 0.37 * i as f64 / (n - 1) as f64)
        .collect();
    let mut shuffled = sorted.clone();
    let mut rng = common::rng(3);
    use rand::seq::SliceRandom;
    shuffled.shuffle(&mut rng);
    let (mut a, mut b) = (vec![DQuat::IDENTITY; n], vec![DQuat::IDENTITY; n]);
    c64::slerp(&times, &keys, &sorted, false, &mut a).unwrap();
    c64::slerp(&times, &keys, &shuffled, false, &mut b).unwrap();
    let at: BTreeMap<u64, DQuat> = sorted.iter().map(|t| t.to_bits()).zip(a).collect();
    for (t, q) in shuffled.iter().zip(&b) {
        assert_eq!(at[&t.to_bits()], *q);
    }
}

type MeanGroup = (Vec<DQuat>, Option<Vec<f64>>);

#[allow(clippy::type_complexity)]
fn mean_fixture() -> (
    Vec<i64>,
    Vec<DQuat>,
    Vec<f64>,
    BTreeMap<i64, MeanGroup>,
    Vec<(i64, DQuat)>,
) {
    let (mut labels, mut quats, mut weights) = (Vec::new(), Vec::new(), Vec::new());
    let mut groups: BTreeMap<i64, MeanGroup> = BTreeMap::new();
    for r in rows("scipy_mean_in.csv") {
        labels.push(r[0] as i64);
        quats.push(dquat(&r[2..]));
        weights.push(if r[1] < 0.0 { 1.0 } else { r[1] });
        let g = groups.entry(r[0] as i64).or_default();
        g.0.push(dquat(&r[2..]));
        if r[1] >= 0.0 {
            g.1.get_or_insert_with(Vec::new).push(r[1]);
        }
    }
    let want = rows("scipy_mean_out.csv")
        .iter()
        .map(|r| (r[0] as i64, dquat(&r[1..])))
        .collect();
    (labels, quats, weights, groups, want)
}

#[test]
fn mean_matches_scipy_per_group_and_alone() {
    let (labels, quats, weights, groups, want) = mean_fixture();
    // One call for every group: the weights of unweighted groups are 1.
    let (got_labels, got) = c64::mean_groups(&quats, Some(&weights), &labels).unwrap();
    assert_eq!(got_labels, want.iter().map(|w| w.0).collect::<Vec<_>>());
    let q32: Vec<Quat> = quats.iter().map(|q| narrow(*q)).collect();
    let w32: Vec<f32> = weights.iter().map(|w| *w as f32).collect();
    let (labels32, got32) = c32::mean_groups(&q32, Some(&w32), &labels).unwrap();
    assert_eq!(labels32, got_labels);
    for (k, (label, w)) in want.iter().enumerate() {
        let d = quat_diff_up_to_sign(got[k], *w);
        assert!(d <= 1e-12, "group {label}: {} vs scipy {w} ({d:e})", got[k]);
        assert!(got[k].w >= 0.0);
        let d32 = quat_diff_up_to_sign(got32[k].as_dquat(), *w);
        assert!(
            d32 <= 2e-6,
            "group {label} f32: {} vs {w} ({d32:e})",
            got32[k]
        );
        // Each group alone, with its own (or no) weights.
        let (qs, ws) = &groups[label];
        let alone = c64::mean(qs, ws.as_deref()).unwrap();
        assert!(
            quat_diff_up_to_sign(alone, *w) <= 1e-12,
            "group {label} alone"
        );
    }
}

#[test]
fn mean_edges() {
    let q = DQuat::from_rotation_x(0.7);
    // Antipodal pair: the rotation itself, not the zero a plain average gives.
    let m = c64::mean(&[q, -q], None).unwrap();
    assert!(quat_diff_up_to_sign(m, q) < 1e-15, "{m}");
    // One row: itself, unit, w ≥ 0.
    let m = c64::mean(&[-q * 3.0], None).unwrap();
    assert!(quat_diff(m, q) < 1e-15, "{m}");
    assert!(c64::mean(&[], None).is_err());
    assert!(
        c64::mean(&[q], Some(&[0.0]))
            .unwrap_err()
            .to_string()
            .contains("sum to 0")
    );
    assert!(c64::mean(&[q], Some(&[-1.0])).is_err());
    let err = c64::mean_groups(&[q, q], Some(&[1.0, 0.0]), &[1, 2]).unwrap_err();
    assert!(err.to_string().contains("group 2"), "{err}");
    let (labels, means) = c64::mean_groups(&[], None, &[]).unwrap();
    assert!(labels.is_empty() && means.is_empty());
    assert!(c64::mean(&[DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0)], None).is_err());
}

struct AlignGroup {
    a: Vec<DVec3>,
    b: Vec<DVec3>,
    w: Option<Vec<f64>>,
}

#[allow(clippy::type_complexity)]
fn align_fixture() -> (BTreeMap<i64, AlignGroup>, Vec<(i64, DQuat, f64)>) {
    let mut groups: BTreeMap<i64, AlignGroup> = BTreeMap::new();
    for r in rows("scipy_align_in.csv") {
        let g = groups.entry(r[0] as i64).or_insert(AlignGroup {
            a: Vec::new(),
            b: Vec::new(),
            w: None,
        });
        g.a.push(DVec3::new(r[2], r[3], r[4]));
        g.b.push(DVec3::new(r[5], r[6], r[7]));
        if r[1] >= 0.0 {
            g.w.get_or_insert_with(Vec::new).push(r[1]);
        }
    }
    let want = rows("scipy_align_out.csv")
        .iter()
        .map(|r| (r[0] as i64, dquat(&r[1..5]), r[5]))
        .collect();
    (groups, want)
}

/// rssd within rounding: scipy's own is `√max(Σw(|a|²+|b|²) − 2Σs, 0)`, whose cancellation leaves
/// ~√ε·|a| for a perfect fit; compared through the squares.
fn rssd_close(got: f64, want: f64, scale: f64) -> bool {
    (got - want).abs() <= 1e-12 || (got * got - want * want).abs() <= 1e-14 * scale
}

#[test]
fn align_matches_scipy_per_group_and_alone() {
    let (groups, want) = align_fixture();
    assert_eq!(groups.len(), want.len());
    // All groups in one call (unweighted groups at weight 1), rows in the file's order.
    let (mut labels, mut a, mut b, mut w) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in rows("scipy_align_in.csv") {
        labels.push(r[0] as i64);
        a.push(DVec3::new(r[2], r[3], r[4]));
        b.push(DVec3::new(r[5], r[6], r[7]));
        w.push(if r[1] < 0.0 { 1.0 } else { r[1] });
    }
    let (got_labels, got, rssd) = c64::align_groups(&a, &b, Some(&w), &labels).unwrap();
    let a32: Vec<Vec3> = a.iter().map(|v| v.as_vec3()).collect();
    let b32: Vec<Vec3> = b.iter().map(|v| v.as_vec3()).collect();
    let w32: Vec<f32> = w.iter().map(|x| *x as f32).collect();
    let (_, got32, rssd32) = c32::align_groups(&a32, &b32, Some(&w32), &labels).unwrap();
    assert_eq!(got_labels, want.iter().map(|w| w.0).collect::<Vec<_>>());
    for (k, (label, wq, wr)) in want.iter().enumerate() {
        let g = &groups[label];
        let scale: f64 =
            g.a.iter()
                .zip(&g.b)
                .map(|(a, b)| a.length_squared() + b.length_squared())
                .sum();
        let d = quat_diff_up_to_sign(got[k], *wq);
        assert!(
            d <= 1e-12,
            "group {label}: {} vs scipy {wq} ({d:e})",
            got[k]
        );
        assert!(
            rssd_close(rssd[k], *wr, scale),
            "group {label}: rssd {} vs scipy {wr}",
            rssd[k]
        );
        let d32 = quat_diff_up_to_sign(got32[k].as_dquat(), *wq);
        assert!(
            d32 <= 2e-6,
            "group {label} f32: {} vs {wq} ({d32:e})",
            got32[k]
        );
        assert!(
            (rssd32[k] as f64 - wr).abs() <= 2e-6 * scale.sqrt().max(1.0),
            "group {label} f32 rssd"
        );
        let (alone, r) = c64::align(&g.a, &g.b, g.w.as_deref()).unwrap();
        assert!(
            quat_diff_up_to_sign(alone, *wq) <= 1e-12,
            "group {label} alone"
        );
        assert!(
            rssd_close(r, *wr, scale),
            "group {label} alone: rssd {r} vs {wr}"
        );
    }
}

#[test]
fn align_edges() {
    let x = DVec3::X;
    // One pair: the shortest rotation, here 90° about z.
    let (q, rssd) = c64::align(&[DVec3::Y], &[x], None).unwrap();
    assert!(quat_diff_up_to_sign(q, DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2)) < 1e-15);
    assert!(rssd < 1e-15);
    // Degenerate: every pair on one line; the rotation still maps b's line onto a's.
    let b = [x, x * 2.0, -x];
    let a = b.map(|v| DQuat::from_rotation_y(0.5) * v);
    let (q, rssd) = c64::align(&a, &b, None).unwrap();
    assert!((q * x - a[0]).length() < 1e-12, "{q}");
    assert!(rssd < 1e-6);
    assert!(c64::align(&[], &[], None).is_err());
    let two_inf = c64::align(&a[..2], &b[..2], Some(&[f64::INFINITY, f64::INFINITY]));
    assert!(two_inf.unwrap_err().to_string().contains("one infinite"));
    assert!(
        c64::align(&[DVec3::ZERO], &[x], None)
            .unwrap_err()
            .to_string()
            .contains("zero length")
    );
    assert!(c64::align(&a, &b, Some(&[1.0, -1.0, 1.0])).is_err());
    // Groups of one row each.
    let (labels, qs, _) = c64::align_groups(&[DVec3::Y, DVec3::Z], &[x, x], None, &[5, 1]).unwrap();
    assert_eq!(labels, [1, 5]);
    assert!((qs[0] * x - DVec3::Z).length() < 1e-15);
    assert!((qs[1] * x - DVec3::Y).length() < 1e-15);
}
