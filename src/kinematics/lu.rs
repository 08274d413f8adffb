//! Small dense linear algebra for 6×6 systems: LU with partial pivoting (Newton steps) and a
//! Cholesky positive-definiteness test (the σ guard). On the stack, no allocation.

use super::Matrix6;

/// Pivots smaller than this fraction of the largest matrix entry count as zero: the matrix is
/// singular to working precision and the step would be noise.
const RELATIVE_PIVOT_FLOOR: f64 = 1e-12;

/// Solves `a · x = b` by LU decomposition with partial (row) pivoting.
///
/// Returns `None` when a pivot falls below [`RELATIVE_PIVOT_FLOOR`] times the largest entry of
/// `a` (singular to working precision) or when any value is not finite.
pub(super) fn solve(a: &Matrix6, b: &[f64; 6]) -> Option<[f64; 6]> {
    let mut m = [[0.0; 6]; 6];
    let mut scale = 0.0_f64;
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = a[(r, c)];
            scale = scale.max(v.abs());
        }
    }
    if !scale.is_finite() || scale == 0.0 {
        return None;
    }
    let floor = RELATIVE_PIVOT_FLOOR * scale;
    let mut x = *b;
    for k in 0..6 {
        // Partial pivoting: the largest remaining entry of column k becomes the pivot.
        let mut p = k;
        for r in k + 1..6 {
            if m[r][k].abs() > m[p][k].abs() {
                p = r;
            }
        }
        if m[p][k].abs() <= floor {
            return None;
        }
        if p != k {
            m.swap(p, k);
            x.swap(p, k);
        }
        let pivot_row = m[k];
        for r in k + 1..6 {
            let f = m[r][k] / pivot_row[k];
            if f != 0.0 {
                for c in k + 1..6 {
                    m[r][c] -= f * pivot_row[c];
                }
                x[r] -= f * x[k];
            }
        }
    }
    for k in (0..6).rev() {
        let mut s = x[k];
        for c in k + 1..6 {
            s -= m[k][c] * x[c];
        }
        x[k] = s / m[k][k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// True when the smallest singular value of `j` is above `sigma`, tested without an SVD:
/// `jᵀj − σ²·I` is positive definite exactly when every eigenvalue of `jᵀj` (the squared
/// singular values of `j`) exceeds σ², and a Cholesky factorisation succeeds exactly then.
pub(super) fn smallest_singular_value_above(j: &Matrix6, sigma: f64) -> bool {
    let mut g = j.tr_mul(j);
    for k in 0..6 {
        g[(k, k)] -= sigma * sigma;
    }
    // In-place Cholesky of the lower triangle; a non-positive pivot means not definite.
    for k in 0..6 {
        let mut d = g[(k, k)];
        for c in 0..k {
            d -= g[(k, c)] * g[(k, c)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        g[(k, k)] = d;
        for r in k + 1..6 {
            let mut s = g[(r, k)];
            for c in 0..k {
                s -= g[(r, c)] * g[(k, c)];
            }
            g[(r, k)] = s / d;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Matrix6 {
        // A fixed, well-conditioned but unsymmetric matrix whose first pivot is tiny, so that
        // solving without pivoting would lose accuracy.
        let mut a = Matrix6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 / 5.0 - 1.0);
        a[(0, 0)] = 1e-14;
        a += Matrix6::identity() * 3.0;
        a[(0, 0)] = 1e-14;
        a
    }

    #[test]
    fn solves_with_pivoting() {
        let a = sample();
        let x_true = [1.0, -2.0, 0.5, 3.0, -0.25, 2.0];
        let b_vec = a * nalgebra::Vector6::from_row_slice(&x_true);
        let b = [b_vec[0], b_vec[1], b_vec[2], b_vec[3], b_vec[4], b_vec[5]];
        let x = solve(&a, &b).unwrap();
        for (got, want) in x.iter().zip(x_true) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn refuses_singular_and_non_finite() {
        let mut a = sample();
        for c in 0..6 {
            a[(5, c)] = 2.0 * a[(4, c)];
        }
        assert_eq!(solve(&a, &[1.0; 6]), None);
        assert_eq!(solve(&Matrix6::zeros(), &[1.0; 6]), None);
        let mut a = sample();
        a[(2, 3)] = f64::NAN;
        assert_eq!(solve(&a, &[1.0; 6]), None);
    }

    #[test]
    fn singular_value_test_matches_svd() {
        let a = sample();
        let smin = a.singular_values().min();
        assert!(smallest_singular_value_above(&a, smin * 0.999));
        assert!(!smallest_singular_value_above(&a, smin * 1.001));
    }
}
