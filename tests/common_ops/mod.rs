//! The scipy fixtures of the inverse, relative, angle, sign and transform operations (`tests/data/make_scipy_ops_fixtures.py`), read
//! by column name, and the tolerance they are checked at.
#![allow(dead_code)]

use glam::{DQuat, DVec3};

/// A fixture table: its header and rows of numbers.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `tests/data/{name}`.
    pub fn read(name: &str) -> Table {
        let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        Table { header, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Column `name` of every row.
    pub fn scalars(&self, name: &str) -> Vec<f64> {
        let c = self.col(name);
        self.rows.iter().map(|r| r[c]).collect()
    }

    /// The quaternions in columns `{p}x, {p}y, {p}z, {p}w` (or `names`, four of them).
    pub fn quats(&self, names: [&str; 4]) -> Vec<DQuat> {
        let c = names.map(|n| self.col(n));
        self.rows
            .iter()
            .map(|r| DQuat::from_xyzw(r[c[0]], r[c[1]], r[c[2]], r[c[3]]))
            .collect()
    }

    /// The vectors in columns `names`.
    pub fn vecs(&self, names: [&str; 3]) -> Vec<DVec3> {
        let c = names.map(|n| self.col(n));
        self.rows
            .iter()
            .map(|r| DVec3::new(r[c[0]], r[c[1]], r[c[2]]))
            .collect()
    }
}

/// Four column names with a prefix: `q` → qx, qy, qz, qw.
pub fn q4(p: &str) -> [String; 4] {
    ["x", "y", "z", "w"].map(|c| format!("{p}{c}"))
}

/// Three column names with a prefix: `t` → tx, ty, tz.
pub fn v3(p: &str) -> [String; 3] {
    ["x", "y", "z"].map(|c| format!("{p}{c}"))
}

/// The quaternion columns with prefix `p`.
pub fn quats(t: &Table, p: &str) -> Vec<DQuat> {
    let n = q4(p);
    t.quats([&n[0], &n[1], &n[2], &n[3]])
}

/// The vector columns with prefix `p`.
pub fn vecs(t: &Table, p: &str) -> Vec<DVec3> {
    let n = v3(p);
    t.vecs([&n[0], &n[1], &n[2]])
}

/// The f64 bound: 1e-12 relative to the value's size (at least 1).
pub const F64_TOL: f64 = 1e-12;
/// The f32 bound: 2e-6 relative to the value's size (at least 1).
pub const F32_TOL: f64 = 2e-6;

/// `|got − want| ≤ tol · max(1, |want|)`, components of a quaternion up to its sign when `up_to_sign`.
pub fn check_quats(got: &[DQuat], want: &[DQuat], tol: f64, up_to_sign: bool, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let d = (*g - *w).length();
        let d = if up_to_sign {
            d.min((*g + *w).length())
        } else {
            d
        };
        assert!(
            d <= tol * w.length().max(1.0),
            "{what} row {i}: got {g}, want {w} (diff {d:e}, bound {tol:e})"
        );
    }
}

/// As [`check_quats`] for vectors.
pub fn check_vecs(got: &[DVec3], want: &[DVec3], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let d = (*g - *w).length();
        assert!(
            d <= tol * w.length().max(1.0),
            "{what} row {i}: got {g}, want {w} (diff {d:e}, bound {tol:e})"
        );
    }
}

/// As [`check_quats`] for angles (radians, relative to max(1, angle)).
pub fn check_angles(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let d = (g - w).abs();
        assert!(
            d <= tol * w.abs().max(1.0),
            "{what} row {i}: got {g}, want {w} (diff {d:e}, bound {tol:e})"
        );
    }
}
