//! Eigen-decomposition of small symmetric matrices of a size known at compile time:
//! Householder tridiagonalization then the implicit QL algorithm (the EISPACK routines
//! tred2 and tql2, in the form of the public-domain JAMA library).
//! On this project's machines it decomposes EPnP's 12 × 12 MᵀM in about 10 µs, like
//! nalgebra's generic `symmetric_eigen`, without allocating; computing only the 4 smallest
//! pairs by inverse iteration (LAPACK's `dsyevx` approach) was measured slower at this size.

// A transcription of index-based numerical routines: indices read clearer than iterators here.
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

/// Eigenvalues in ascending order and the matching unit eigenvectors as the columns of
/// `vectors` (`vectors[row][column]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricEigen<const N: usize> {
    pub values: [f64; N],
    pub vectors: [[f64; N]; N],
}

impl<const N: usize> SymmetricEigen<N> {
    /// The eigenvector of the `k`-th smallest eigenvalue.
    pub fn vector(&self, k: usize) -> [f64; N] {
        std::array::from_fn(|row| self.vectors[row][k])
    }
}

/// Decomposes the symmetric matrix `a` (only its lower triangle is read); `None` when `a` is
/// not finite or the iteration does not converge.
pub fn symmetric_eigen<const N: usize>(a: &[[f64; N]; N]) -> Option<SymmetricEigen<N>> {
    if N == 0 || !a.iter().flatten().all(|v| v.is_finite()) {
        return None;
    }
    let mut v = *a;
    for i in 0..N {
        for j in i + 1..N {
            v[i][j] = v[j][i];
        }
    }
    let mut d = [0.0; N];
    let mut e = [0.0; N];
    tridiagonalize(&mut v, &mut d, &mut e);
    // The QL sweeps rotate pairs of eigenvectors: keep them as rows, contiguous in memory.
    let mut vectors_as_rows = [[0.0; N]; N];
    for (i, row) in v.iter().enumerate() {
        for (j, value) in row.iter().enumerate() {
            vectors_as_rows[j][i] = *value;
        }
    }
    diagonalize_values(&mut d, &mut e, &mut vectors_as_rows)?;
    // Sort ascending (selection sort: N is small).
    for i in 0..N.saturating_sub(1) {
        let mut k = i;
        for j in i + 1..N {
            if d[j] < d[k] {
                k = j;
            }
        }
        if k != i {
            d.swap(i, k);
            vectors_as_rows.swap(i, k);
        }
    }
    let mut vectors = [[0.0; N]; N];
    for (k, row) in vectors_as_rows.iter().enumerate() {
        for (i, value) in row.iter().enumerate() {
            vectors[i][k] = *value;
        }
    }
    Some(SymmetricEigen { values: d, vectors })
}

/// Householder reduction to tridiagonal form (tred2): on return `d` is the diagonal, `e` the
/// sub-diagonal (in e[1..]) and `v` the accumulated orthogonal transformation.
fn tridiagonalize<const N: usize>(v: &mut [[f64; N]; N], d: &mut [f64; N], e: &mut [f64; N]) {
    let n = N;
    for j in 0..n {
        d[j] = v[n - 1][j];
    }
    for i in (1..n).rev() {
        let mut scale = 0.0;
        let mut h = 0.0;
        for k in 0..i {
            scale += d[k].abs();
        }
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
                v[j][i] = 0.0;
            }
        } else {
            for k in 0..i {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            let mut f = d[i - 1];
            let mut g = h.sqrt();
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for item in e.iter_mut().take(i) {
                *item = 0.0;
            }
            for j in 0..i {
                f = d[j];
                v[j][i] = f;
                g = e[j] + v[j][j] * f;
                for k in j + 1..i {
                    g += v[k][j] * d[k];
                    e[k] += v[k][j] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[k][j] -= f * e[k] + g * d[k];
                }
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
            }
        }
        d[i] = h;
    }
    for i in 0..n - 1 {
        v[n - 1][i] = v[i][i];
        v[i][i] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            for k in 0..=i {
                d[k] = v[k][i + 1] / h;
            }
            for j in 0..=i {
                let mut g = 0.0;
                for k in 0..=i {
                    g += v[k][i + 1] * v[k][j];
                }
                for k in 0..=i {
                    v[k][j] -= g * d[k];
                }
            }
        }
        for k in 0..=i {
            v[k][i + 1] = 0.0;
        }
    }
    for j in 0..n {
        d[j] = v[n - 1][j];
        v[n - 1][j] = 0.0;
    }
    v[n - 1][n - 1] = 1.0;
    e[0] = 0.0;
}

/// √(a² + b²) without overflow or underflow, cheaper than libm's correctly rounded `hypot`.
fn hypot(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    let (large, small) = if a > b { (a, b) } else { (b, a) };
    if large == 0.0 {
        return 0.0;
    }
    let ratio = small / large;
    large * (1.0 + ratio * ratio).sqrt()
}

/// Implicit QL on the tridiagonal form (tql2), accumulating into the eigenvectors, which
/// `vectors` holds as rows.
fn diagonalize_values<const N: usize>(
    d: &mut [f64; N],
    e: &mut [f64; N],
    vectors: &mut [[f64; N]; N],
) -> Option<()> {
    let n = N;
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1: f64 = 0.0;
    let eps = f64::EPSILON;
    for l in 0..n {
        tst1 = tst1.max(d[l].abs() + e[l].abs());
        let mut m = l;
        while m < n {
            if e[m].abs() <= eps * tst1 {
                break;
            }
            m += 1;
        }
        if m == n {
            m = n - 1;
        }
        if m > l {
            let mut iterations = 0;
            loop {
                iterations += 1;
                if iterations > 60 {
                    return None;
                }
                let mut g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = hypot(p, 1.0);
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for item in d.iter_mut().skip(l + 2) {
                    *item -= h;
                }
                f += h;
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = hypot(p, e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    let (head, tail) = vectors.split_at_mut(i + 1);
                    for (a, b) in head[i].iter_mut().zip(tail[0].iter_mut()) {
                        let old = *b;
                        *b = s * *a + c * old;
                        *a = c * *a - s * old;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                if e[l].is_nan() || e[l].abs() <= eps * tst1 {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
    d.iter().all(|x| x.is_finite()).then_some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check<const N: usize>(a: &[[f64; N]; N]) {
        let eigen = symmetric_eigen(a).unwrap();
        let scale = a.iter().flatten().map(|v| v.abs()).fold(1e-300, f64::max);
        for k in 0..N {
            let x = eigen.vector(k);
            let norm: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-10);
            for i in 0..N {
                let ax: f64 = (0..N).map(|j| a[i][j] * x[j]).sum();
                assert!(
                    (ax - eigen.values[k] * x[i]).abs() < 1e-9 * scale,
                    "A x ≠ λ x"
                );
            }
            if k > 0 {
                assert!(eigen.values[k] >= eigen.values[k - 1]);
            }
        }
        for p in 0..N {
            for q in p + 1..N {
                let dot: f64 = (0..N)
                    .map(|i| eigen.vectors[i][p] * eigen.vectors[i][q])
                    .sum();
                assert!(dot.abs() < 1e-9, "eigenvectors not orthogonal");
            }
        }
    }

    #[test]
    fn diagonal_repeated_and_zero_matrices() {
        check(&[[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        check(&[[1.0, 0.0], [0.0, 1.0]]);
        check(&[[0.0; 4]; 4]);
        check(&[[5.0]]);
        assert!(symmetric_eigen(&[[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]
        /// Random symmetric 12 × 12 matrices (positive semi-definite ones, like MᵀM, with a
        /// spread of scales): A·x = λ·x, orthonormal vectors, ascending values.
        #[test]
        fn random_12_by_12(entries in proptest::collection::vec(-1.0..1.0f64, 144), rank in 1usize..13, scale_power in -6i32..6) {
            let b: Vec<f64> = entries;
            let mut a = [[0.0; 12]; 12];
            for i in 0..12 {
                for j in 0..12 {
                    a[i][j] = (0..rank).map(|k| b[i * 12 + k] * b[j * 12 + k] * 10f64.powi(scale_power * k as i32 / 4)).sum();
                }
            }
            check(&a);
        }
    }
}
