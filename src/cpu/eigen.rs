//! The largest eigenpair of a symmetric 4×4 matrix in f64, by cyclic Jacobi rotations: the
//! solver under `mean` (Σ wᵢ qᵢ qᵢᵀ) and `align` (Davenport's matrix), small enough to need no
//! linear-algebra crate and accurate to rounding (Jacobi keeps small eigenvalues' relative
//! accuracy, and 4×4 converges in a handful of sweeps).

// Matrix indices read as the formulas do.
#![allow(clippy::needless_range_loop)]

/// The eigenvalues and the eigenvectors (as columns: `vectors[row][k]` is component `row` of
/// eigenvector `k`) of the symmetric matrix `a` (its upper triangle is read).
pub(crate) fn symmetric_eigen4(mut a: [[f64; 4]; 4]) -> ([f64; 4], [[f64; 4]; 4]) {
    for p in 0..4 {
        for q in 0..p {
            a[p][q] = a[q][p];
        }
    }
    let mut v = [[0.0; 4]; 4];
    for (k, row) in v.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum();
    // Quadratic convergence: 4×4 needs 4–6 sweeps; the bound only guards against NaN input.
    for _ in 0..32 {
        let off: f64 = (0..4)
            .flat_map(|p| (p + 1..4).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        // Written so that NaN stops too.
        if off.is_nan() || off <= scale * 1e-36 {
            break;
        }
        for p in 0..3 {
            for q in p + 1..4 {
                let apq = a[p][q];
                if apq == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q] (Numerical Recipes' stable form).
                let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (x, y) = (a[k][p], a[k][q]);
                    a[k][p] = c * x - s * y;
                    a[k][q] = s * x + c * y;
                }
                for k in 0..4 {
                    let (x, y) = (a[p][k], a[q][k]);
                    a[p][k] = c * x - s * y;
                    a[q][k] = s * x + c * y;
                }
                a[p][q] = 0.0;
                a[q][p] = 0.0;
                for row in v.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    row[p] = c * x - s * y;
                    row[q] = s * x + c * y;
                }
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2], a[3][3]], v)
}

/// The eigenvector of the largest eigenvalue of the symmetric matrix `a`, unit length, and that
/// eigenvalue.
pub(crate) fn largest_eigenvector4(a: [[f64; 4]; 4]) -> ([f64; 4], f64) {
    let (values, vectors) = symmetric_eigen4(a);
    let mut best = 0;
    for k in 1..4 {
        if values[k] > values[best] {
            best = k;
        }
    }
    let e = [
        vectors[0][best],
        vectors[1][best],
        vectors[2][best],
        vectors[3][best],
    ];
    (e, values[best])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_and_rank_one() {
        let (e, l) = largest_eigenvector4([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 3.0, 0.0, 0.0],
            [0.0, 0.0, 2.0, 0.0],
            [0.0, 0.0, 0.0, -5.0],
        ]);
        assert_eq!(l, 3.0);
        assert_eq!(e.map(f64::abs), [0.0, 1.0, 0.0, 0.0]);
        // u uᵀ has eigenvector u, eigenvalue |u|².
        let u = [0.5, -0.5, 0.5, 0.5];
        let mut m = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] = u[i] * u[j] * 2.0;
            }
        }
        let (e, l) = largest_eigenvector4(m);
        assert!((l - 2.0).abs() < 1e-15);
        let dot: f64 = (0..4).map(|i| e[i] * u[i]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-15, "{e:?}");
    }

    #[test]
    fn reconstructs_a_dense_matrix() {
        let a = [
            [4.0, 1.0, -2.0, 0.5],
            [1.0, 2.0, 0.0, 1.0],
            [-2.0, 0.0, 3.0, -1.5],
            [0.5, 1.0, -1.5, -1.0],
        ];
        let (values, v) = symmetric_eigen4(a);
        for i in 0..4 {
            for j in 0..4 {
                let r: f64 = (0..4).map(|k| v[i][k] * values[k] * v[j][k]).sum();
                assert!((r - a[i][j]).abs() < 1e-14, "{i},{j}: {r} vs {}", a[i][j]);
            }
        }
    }
}
