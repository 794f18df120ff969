//! The conventions, written once: quaternion component order, Euler sequences, frames, angle units.
//!
//! - Hamilton product (`i² = j² = k² = ijk = −1`), active rotations: `v_r = r ⊗ v ⊗ r*`.
//! - Quaternions are stored x, y, z, w (glam, scipy); [`QuatOrder::Wxyz`] reads and writes
//!   scalar-first data on request.
//! - Euler sequences are named as scipy names them: uppercase is intrinsic (`"ZYX"` is
//!   z-y'-x''), lowercase is extrinsic (`"xyz"`); angles are given in sequence order.
//! - A chain `r = r_n ⊗ … ⊗ r_1` applies `r_1` first.

use std::fmt;
use std::str::FromStr;

use crate::error::Error;

/// The order of the four components of a quaternion in a file or a flat array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QuatOrder {
    /// Vector part first, scalar last: x, y, z, w (glam, scipy). The default.
    #[default]
    Xyzw,
    /// Scalar first: w, x, y, z (`q0 + q1·i + q2·j + q3·k`).
    Wxyz,
}

impl QuatOrder {
    /// Reorders one row stored in this order into x, y, z, w.
    pub fn to_xyzw<T: Copy>(self, row: [T; 4]) -> [T; 4] {
        match self {
            QuatOrder::Xyzw => row,
            QuatOrder::Wxyz => [row[1], row[2], row[3], row[0]],
        }
    }

    /// Reorders one x, y, z, w row into this order.
    pub fn from_xyzw<T: Copy>(self, row: [T; 4]) -> [T; 4] {
        match self {
            QuatOrder::Xyzw => row,
            QuatOrder::Wxyz => [row[3], row[0], row[1], row[2]],
        }
    }
}

/// How increments are chained when integrating an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frame {
    /// Increments measured in the moving (body, sensor) frame: `q_k = q_{k−1} ⊗ dq_k`. The default.
    #[default]
    Body,
    /// Increments expressed in the fixed (world) frame: `q_k = dq_k ⊗ q_{k−1}`.
    World,
}

/// The unit of the angles a conversion reads or writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Radians. The default.
    #[default]
    Radians,
    /// Degrees.
    Degrees,
}

/// A coordinate axis: 0 = x, 1 = y, 2 = z.
pub type Axis = usize;

/// One of the 24 Euler/Tait–Bryan sequences, named as scipy names them.
///
/// Uppercase letters are intrinsic (each rotation about an axis moved by the previous ones):
/// `"ZYX"` is yaw–pitch–roll z-y'-x''. Lowercase letters are extrinsic (fixed axes):
/// `"xyz"` rotates about x, then the fixed y, then the fixed z. Intrinsic `"ZYX"`(a, b, c) is the
/// same rotation as extrinsic `"xyz"`(c, b, a).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EulerSeq {
    axes: [Axis; 3],
    intrinsic: bool,
}

impl EulerSeq {
    /// The sequence with these axes (0 = x, 1 = y, 2 = z) in the order the angles are given.
    ///
    /// # Errors
    /// [`Error::InvalidEulerSeq`] when an axis is above 2 or two consecutive axes are equal.
    pub fn new(axes: [Axis; 3], intrinsic: bool) -> Result<Self, Error> {
        if axes.iter().any(|&a| a > 2) || axes[0] == axes[1] || axes[1] == axes[2] {
            return Err(Error::InvalidEulerSeq(format!("{axes:?}")));
        }
        Ok(EulerSeq { axes, intrinsic })
    }

    /// All 24 sequences: the 12 intrinsic ones, then the 12 extrinsic ones.
    pub fn all() -> Vec<EulerSeq> {
        let mut seqs = Vec::with_capacity(24);
        for intrinsic in [true, false] {
            for a in 0..3 {
                for b in 0..3 {
                    for c in 0..3 {
                        if let Ok(s) = EulerSeq::new([a, b, c], intrinsic) {
                            seqs.push(s);
                        }
                    }
                }
            }
        }
        seqs
    }

    /// The axes in the order the angles are given.
    pub fn axes(self) -> [Axis; 3] {
        self.axes
    }

    /// True for intrinsic (uppercase) sequences.
    pub fn is_intrinsic(self) -> bool {
        self.intrinsic
    }

    /// True for proper Euler sequences (first axis = third axis, e.g. `"ZXZ"`), false for Tait–Bryan.
    pub fn is_proper_euler(self) -> bool {
        self.axes[0] == self.axes[2]
    }
}

impl FromStr for EulerSeq {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = || Error::InvalidEulerSeq(s.to_string());
        let chars: Vec<char> = s.chars().collect();
        if chars.len() != 3 {
            return Err(bad());
        }
        let intrinsic = chars.iter().all(|c| c.is_ascii_uppercase());
        let extrinsic = chars.iter().all(|c| c.is_ascii_lowercase());
        if !intrinsic && !extrinsic {
            return Err(bad());
        }
        let mut axes = [0; 3];
        for (axis, c) in axes.iter_mut().zip(&chars) {
            *axis = match c.to_ascii_lowercase() {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => return Err(bad()),
            };
        }
        EulerSeq::new(axes, intrinsic).map_err(|_| bad())
    }
}

impl fmt::Display for EulerSeq {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for &a in &self.axes {
            let c = [b'x', b'y', b'z'][a] as char;
            let c = if self.intrinsic {
                c.to_ascii_uppercase()
            } else {
                c
            };
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_scipy_names_and_refuses_others() {
        let zyx: EulerSeq = "ZYX".parse().unwrap();
        assert_eq!(zyx.axes(), [2, 1, 0]);
        assert!(zyx.is_intrinsic());
        let xyz: EulerSeq = "xyz".parse().unwrap();
        assert!(!xyz.is_intrinsic());
        assert!("ZXZ".parse::<EulerSeq>().unwrap().is_proper_euler());
        for bad in ["", "ZY", "ZYXX", "Zyx", "ZZX", "XYY", "abc", "ZYW"] {
            assert!(
                bad.parse::<EulerSeq>().is_err(),
                "{bad:?} should be refused"
            );
        }
    }

    #[test]
    fn there_are_24_sequences_that_print_back_as_parsed() {
        let all = EulerSeq::all();
        assert_eq!(all.len(), 24);
        assert_eq!(all.iter().filter(|s| s.is_intrinsic()).count(), 12);
        assert_eq!(all.iter().filter(|s| s.is_proper_euler()).count(), 12);
        for s in all {
            assert_eq!(s.to_string().parse::<EulerSeq>().unwrap(), s);
        }
    }

    #[test]
    fn scalar_first_round_trips() {
        let wxyz = [4, 1, 2, 3];
        assert_eq!(QuatOrder::Wxyz.to_xyzw(wxyz), [1, 2, 3, 4]);
        assert_eq!(QuatOrder::Wxyz.from_xyzw([1, 2, 3, 4]), wxyz);
        assert_eq!(QuatOrder::Xyzw.to_xyzw(wxyz), wxyz);
    }
}
