//! The CPU engine's vectorized trigonometry (`src/cpu/batch/trig.rs`) against std's f64 functions
//! over dense grids and at the edges (0, ±π, multiples of π/2, subnormals, the reduction limit,
//! huge arguments), in ulps of the correctly rounded result. The bounds written here are the ones
//! docs/accuracy.md states.

use quatflux::cpu::{f32 as c32, f64 as c64};
use std::f64::consts::PI;

/// |got − want| in ulps of `want` rounded to f32 (an f32 ulp at least the smallest normal's).
fn ulps32(got: f32, want: f64) -> f64 {
    let w = want as f32;
    let ulp =
        (f32::from_bits(w.abs().to_bits() + 1) - w.abs()).max(f32::MIN_POSITIVE * f32::EPSILON);
    (got as f64 - want).abs() / ulp as f64
}

/// |got − want| in ulps of `want` (an f64 ulp, at least the subnormal step).
fn ulps64(got: f64, want: f64) -> f64 {
    let ulp = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
    (got - want).abs() / ulp.max(f64::MIN_POSITIVE * f64::EPSILON)
}

/// Arguments for the sines: a dense grid, the doubles next to multiples of π/2, and the edges.
fn sin_args(limit: f64, dense: usize) -> Vec<f64> {
    let mut xs = Vec::new();
    for i in 0..=dense {
        let t = i as f64 / dense as f64;
        xs.push(-4.0 * PI + 8.0 * PI * t);
        xs.push(limit * (2.0 * t - 1.0));
    }
    for k in -2000i32..=2000 {
        let m = k as f64 * PI / 2.0;
        xs.extend([m, m.next_up(), m.next_down()]);
    }
    xs.extend([
        0.0,
        -0.0,
        1e-300,
        -1e-310,
        f64::MIN_POSITIVE,
        PI,
        -PI,
        PI / 4.0,
        limit,
        -limit,
        limit * 1.0001,
        1e10,
        -1e22,
        1e300,
    ]);
    xs
}

#[test]
fn f64_sin_cos_is_within_2_ulp_or_2e_16_absolute_of_std() {
    let (mut worst_ulp, mut worst_abs) = (0.0f64, 0.0f64);
    for x in sin_args(1e6, 400_000) {
        let (s, c) = c64::trig_sin_cos(x);
        let (ws, wc) = x.sin_cos();
        for (got, want, what) in [(s, ws, "sin"), (c, wc, "cos")] {
            // Relative where |want| ≥ 1/2 (2 ulp), absolute (2e-16) below: the reduction's
            // error is absolute, like the rounding of x itself.
            if want.abs() >= 0.5 {
                let err = ulps64(got, want);
                assert!(
                    err <= 2.0,
                    "{what}({x:e}) = {got:e}, std {want:e} ({err:.2} ulp)"
                );
                worst_ulp = worst_ulp.max(err);
            } else {
                let err = (got - want).abs();
                assert!(
                    err <= 2.2e-16,
                    "{what}({x:e}) = {got:e}, std {want:e} ({err:e})"
                );
                worst_abs = worst_abs.max(err);
            }
        }
        if x == 0.0 {
            assert_eq!(s.to_bits(), x.to_bits(), "sin(±0) keeps the sign");
            assert_eq!(c, 1.0);
        }
    }
    eprintln!("f64 sin/cos: worst {worst_ulp:.3} ulp above 1/2, {worst_abs:e} absolute below");
}

#[test]
fn f32_sin_cos_is_within_2_ulp_of_the_rounded_truth() {
    let mut worst = 0.0f64;
    for x in sin_args(8192.0, 400_000) {
        let x = x as f32;
        if !x.is_finite() {
            continue;
        }
        let (s, c) = c32::trig_sin_cos(x);
        let (ws, wc) = (x as f64).sin_cos();
        for (got, want, what) in [(s, ws, "sin"), (c, wc, "cos")] {
            // ulps where |want| ≥ 1/2; below it, ulps of 1/2 (absolute 3e-8): the argument's own
            // rounding is that large.
            let err = ulps32(got, want).min((got as f64 - want).abs() / 2.98e-8);
            assert!(
                err <= 2.0,
                "{what}({x:e}) = {got:e}, f64 {want:e} ({err:.2} ulp)"
            );
            worst = worst.max(err);
        }
    }
    eprintln!("f32 sin/cos: worst {worst:.3} ulp");
}

fn atan2_args(dense: usize) -> Vec<(f64, f64)> {
    let mut args = Vec::new();
    for i in 0..dense {
        let a = -PI + 2.0 * PI * (i as f64 + 0.5) / dense as f64;
        let r = 10f64.powf(-20.0 + 40.0 * ((i * 7919) % dense) as f64 / dense as f64);
        args.push((r * a.sin(), r * a.cos()));
        args.push((a.sin(), a.cos()));
    }
    // Ratios next to tan(π/8) and 1 (the reduction's switch points), axes and zeros.
    for k in 0..2000 {
        let t = 0.414 + 0.0003 * k as f64 / 2000.0;
        args.extend([(t, 1.0), (1.0, t), (-t, -1.0), (1.0 - 1e-9 * k as f64, 1.0)]);
    }
    for (y, x) in [
        (0.0, 0.0),
        (-0.0, 0.0),
        (0.0, -0.0),
        (-0.0, -0.0),
        (0.0, 1.0),
        (0.0, -1.0),
        (-0.0, -1.0),
        (1.0, 0.0),
        (-1.0, 0.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (1e-310, 1.0),
        (1.0, 1e-310),
        (1e-310, -1e-310),
        (1e300, 1e-300),
        (1e-300, -1e300),
    ] {
        args.push((y, x));
    }
    args
}

#[test]
fn f64_atan2_is_within_2_ulp_of_std_with_its_signed_zeros() {
    let mut worst = 0.0f64;
    for (y, x) in atan2_args(400_000) {
        let got = c64::trig_atan2(y, x);
        let want = y.atan2(x);
        let err = ulps64(got, want);
        assert!(
            err <= 2.0,
            "atan2({y:e}, {x:e}) = {got:e}, std {want:e} ({err:.2} ulp)"
        );
        assert_eq!(
            got.is_sign_negative(),
            want.is_sign_negative(),
            "atan2({y:e}, {x:e}) sign"
        );
        worst = worst.max(err);
    }
    eprintln!("f64 atan2: worst {worst:.3} ulp");
}

#[test]
fn f32_atan2_is_within_2_ulp_of_the_rounded_truth() {
    let mut worst = 0.0f64;
    for (y, x) in atan2_args(400_000) {
        let (y, x) = (y as f32, x as f32);
        let got = c32::trig_atan2(y, x);
        let want = (y as f64).atan2(x as f64);
        let err = ulps32(got, want);
        assert!(
            err <= 2.0,
            "atan2({y:e}, {x:e}) = {got:e}, f64 {want:e} ({err:.2} ulp)"
        );
        assert_eq!(
            got.is_sign_negative(),
            want.is_sign_negative(),
            "atan2({y:e}, {x:e}) sign"
        );
        worst = worst.max(err);
    }
    eprintln!("f32 atan2: worst {worst:.3} ulp");
}
