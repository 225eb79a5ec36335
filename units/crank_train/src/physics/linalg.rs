//! Small dense linear algebra on fixed-size arrays (n <= N = 13): the systems of
//! the crank train are tiny, so a stack-allocated LU with partial pivoting
//! beats any general library call.
//!
//! Architecture invariant: no allocation, no panics on singular input
//! (a singular matrix is reported as `Err`).

use super::jet::N;

/// A square matrix of the maximal size; only the leading `n x n` block is used.
pub type Mat = MatK<N>;
/// A square matrix of size `K`; only the leading `n x n` block is used.
pub type MatK<const K: usize> = [[f64; K]; K];
/// A vector of the maximal size; only the leading `n` entries are used.
pub type Vec7 = [f64; N];
/// A vector of size `K`.
pub type VecK<const K: usize> = [f64; K];
/// LU factors of the crank train's size.
pub type Lu = LuK<N>;

/// LU factors with row permutation of the leading `n x n` block of a matrix.
#[derive(Clone, Debug)]
pub struct LuK<const K: usize> {
    n: usize,
    lu: MatK<K>,
    perm: [usize; K],
}

/// Why a factorisation failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Singular;

impl<const K: usize> LuK<K> {
    /// Factor `a` (leading `n x n` block) by Gaussian elimination with partial pivoting.
    pub fn factor(a: &MatK<K>, n: usize) -> Result<LuK<K>, Singular> {
        let mut lu = *a;
        let mut perm = [0usize; K];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        // the largest magnitude, entry by entry in row order (what a fold of `f64::max` over
        // the flattened block gives; plain loops, which the compiler keeps free of calls)
        let mut scale = 0.0_f64;
        for row in &a[..n] {
            for x in &row[..n] {
                scale = scale.max(x.abs());
            }
        }
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(Singular);
        }
        for k in 0..n {
            let mut p = k;
            for i in k + 1..n {
                if lu[i][k].abs() > lu[p][k].abs() {
                    p = i;
                }
            }
            if lu[p][k].abs() <= 1e-300_f64.max(scale * 1e-15) {
                return Err(Singular);
            }
            if p != k {
                lu.swap(p, k);
                perm.swap(p, k);
            }
            let pivot = lu[k][k];
            for i in k + 1..n {
                let f = lu[i][k] / pivot;
                lu[i][k] = f;
                for j in k + 1..n {
                    lu[i][j] -= f * lu[k][j];
                }
            }
        }
        Ok(LuK { n, lu, perm })
    }

    /// Solve `A x = b` for the leading `n` entries of `b`.
    pub fn solve(&self, b: &VecK<K>) -> VecK<K> {
        let n = self.n;
        let mut x = [0.0; K];
        for i in 0..n {
            x[i] = b[self.perm[i]];
        }
        for i in 0..n {
            for j in 0..i {
                x[i] -= self.lu[i][j] * x[j];
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                x[i] -= self.lu[i][j] * x[j];
            }
            x[i] /= self.lu[i][i];
        }
        x
    }
}

/// `y = A x` on the leading `n x n` block.
pub fn mat_vec<const K: usize>(a: &MatK<K>, x: &VecK<K>, n: usize) -> VecK<K> {
    let mut y = [0.0; K];
    for i in 0..n {
        let mut s = 0.0;
        for j in 0..n {
            s += a[i][j] * x[j];
        }
        y[i] = s;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_known_system() {
        // A x = b with x = (1, -2, 3) chosen, b computed by hand: rows
        // (0 2 1) -> -1, (4 1 0) -> 2, (1 1 5) -> 14 (zero leading pivot forces a row swap)
        let mut a = [[0.0; N]; N];
        a[0][..3].copy_from_slice(&[0.0, 2.0, 1.0]);
        a[1][..3].copy_from_slice(&[4.0, 1.0, 0.0]);
        a[2][..3].copy_from_slice(&[1.0, 1.0, 5.0]);
        let mut b = [0.0; N];
        b[..3].copy_from_slice(&[-1.0, 2.0, 14.0]);
        let x = Lu::factor(&a, 3).unwrap().solve(&b);
        for (xi, ei) in x.iter().zip([1.0, -2.0, 3.0]) {
            assert!((xi - ei).abs() < 1e-14);
        }
    }

    #[test]
    fn singular_matrix_is_an_error() {
        // rank-1 matrix: second row = 2 * first row
        let mut a = [[0.0; N]; N];
        a[0][..2].copy_from_slice(&[1.0, 2.0]);
        a[1][..2].copy_from_slice(&[2.0, 4.0]);
        assert_eq!(Lu::factor(&a, 2).unwrap_err(), Singular);
    }
}
