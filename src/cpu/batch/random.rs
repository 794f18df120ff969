//! Uniform random rotations from a documented counter-based stream, the same bits for a seed on
//! every machine and thread count.
//!
//! The stream: word j of seed s is SplitMix64's output at position j of the state started at
//! `mix(s)`, `mix(mix(s) + (j + 1)·γ)` with γ = 0x9E3779B97F4A7C15 and `mix` SplitMix64's
//! finalizer; so any word is computed from its index alone, and rows split across threads in
//! any way give the same values. Row i takes words 3i, 3i+1, 3i+2 as uniforms in [0, 1) (the top
//! 53 bits), turned into a quaternion by Shoemake's method (Graphics Gems III, 1992):
//! `(√(1−u₁)·sin 2πu₂, √(1−u₁)·cos 2πu₂, √u₁·sin 2πu₃, √u₁·cos 2πu₃)`. The sines and cosines are
//! our own polynomials (IEEE arithmetic only, no platform libm), computed in f64 and rounded to
//! the precision once at the end.

use rayon::prelude::*;

use super::check::CHUNK;
use super::{Quat, narrow_quat};
use crate::error::{Error, Result};

const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function (Steele, Lea, Flood 2014).
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Word `j` of the stream of `seed`.
#[inline(always)]
fn word(key: u64, j: u64) -> u64 {
    mix(key.wrapping_add(j.wrapping_add(1).wrapping_mul(GAMMA)))
}

/// A uniform in [0, 1) from the top 53 bits of a word.
#[inline(always)]
fn unit(w: u64) -> f64 {
    (w >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// sin and cos of 2πu for u in [0, 1): the quadrant from 4u (exact), then Taylor polynomials on
/// [0, π/2), whose truncation error (x²³/23! < 2e-18) is below f64 rounding.
fn sin_cos_turn(u: f64) -> (f64, f64) {
    let t = 4.0 * u;
    let quadrant = t.floor();
    let x = (t - quadrant) * std::f64::consts::FRAC_PI_2;
    let x2 = x * x;
    let mut s = 0.0;
    let mut c = 0.0;
    // Horner from the highest term: sin = x·Σ (−x²)ⁿ/(2n+1)!, cos = Σ (−x²)ⁿ/(2n)!.
    for n in (0..=11).rev() {
        s = 1.0 / FACT[2 * n + 1] - x2 * s;
        c = 1.0 / FACT[2 * n] - x2 * c;
    }
    let (sin, cos) = (x * s, c);
    match quadrant as u32 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// n! for n ≤ 23, exact in f64 up to 22! and rounded once for 23!.
const FACT: [f64; 24] = {
    let mut f = [1.0; 24];
    let mut i = 1;
    while i < 24 {
        f[i] = f[i - 1] * i as f64;
        i += 1;
    }
    f
};

/// Row `i` of the stream keyed by `key`, in f64.
fn row(key: u64, i: u64) -> glam::DQuat {
    let j = i.wrapping_mul(3);
    let u1 = unit(word(key, j));
    let (s2, c2) = sin_cos_turn(unit(word(key, j + 1)));
    let (s3, c3) = sin_cos_turn(unit(word(key, j + 2)));
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    glam::DQuat::from_xyzw(a * s2, a * c2, b * s3, b * c3)
}

/// Unit quaternions uniform on SO(3), rows `first .. first + out.len()` of the stream of
/// `seed` (see the module's documentation): the same values for a seed whatever the machine,
/// the thread count or how the rows are split into calls.
///
/// # Errors
/// Rows past 2⁶⁴/3 (the stream's end).
pub fn random_rotations(seed: u64, first: u64, out: &mut [Quat]) -> Result<()> {
    if (first as u128 + out.len() as u128) * 3 > u64::MAX as u128 {
        return Err(Error::InvalidParameter {
            name: "random rows",
            reason: format!("rows {first}.. pass the stream's end (2^64/3 rows)"),
        });
    }
    let key = mix(seed);
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
        let start = first + (c * CHUNK) as u64;
        for (k, q) in o.iter_mut().enumerate() {
            *q = narrow_quat(row(key, start + k as u64));
        }
    });
    Ok(())
}
