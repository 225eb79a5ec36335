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
    ///
    /// The whole matrix (`n == K`, the crank trains' usual case) takes a copy of the same
    /// loops with the size a constant, so that the compiler unrolls and vectorises them and
    /// drops the bounds checks: the same operations on every entry in the same order (an
    /// elimination's entries are independent of each other), so the same bits.
    pub fn factor(a: &MatK<K>, n: usize) -> Result<LuK<K>, Singular> {
        if n == K {
            Self::factor_leading(a, K)
        } else {
            Self::factor_leading(a, n)
        }
    }

    #[inline(always)]
    fn factor_leading(a: &MatK<K>, n: usize) -> Result<LuK<K>, Singular> {
        let n = n.min(K);
        let mut lu = *a;
        let mut perm = [0usize; K];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        // the largest magnitude, entry by entry in row order (what a fold of `f64::max` over
        // the flattened block gives: a NaN entry is passed over, as `max` passes it over,
        // and the running value is never a NaN; plain loops, which the compiler keeps free of
        // calls)
        let mut scale = 0.0_f64;
        for row in &a[..n] {
            for x in &row[..n] {
                let m = x.abs();
                if m > scale {
                    scale = m;
                }
            }
        }
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(Singular);
        }
        let tiny = 1e-300_f64.max(scale * 1e-15);
        for k in 0..n {
            let mut p = k;
            let mut best = lu[k][k].abs();
            for (i, row) in lu.iter().enumerate().take(n).skip(k + 1) {
                if row[k].abs() > best {
                    p = i;
                    best = row[k].abs();
                }
            }
            if best <= tiny {
                return Err(Singular);
            }
            if p != k {
                lu.swap(p, k);
                perm.swap(p, k);
            }
            let (upper, lower) = lu.split_at_mut(k + 1);
            let pivot_row = &upper[k];
            let pivot = pivot_row[k];
            for row in &mut lower[..n - k - 1] {
                let f = row[k] / pivot;
                row[k] = f;
                for (x, y) in row[k + 1..n].iter_mut().zip(&pivot_row[k + 1..n]) {
                    *x -= f * y;
                }
            }
        }
        Ok(LuK { n, lu, perm })
    }

    /// Solve `A x = b` for the leading `n` entries of `b` (each row's sum in the order of
    /// its columns; the whole matrix with the size a constant, as [`LuK::factor`]).
    pub fn solve(&self, b: &VecK<K>) -> VecK<K> {
        if self.n == K {
            self.solve_leading(b, K)
        } else {
            self.solve_leading(b, self.n)
        }
    }

    #[inline(always)]
    fn solve_leading(&self, b: &VecK<K>, n: usize) -> VecK<K> {
        let n = n.min(K);
        let mut x = [0.0; K];
        for i in 0..n {
            x[i] = b[self.perm[i]];
        }
        for i in 0..n {
            let (done, rest) = x.split_at_mut(i);
            let mut s = rest[0];
            for (l, xj) in self.lu[i][..i].iter().zip(done.iter()) {
                s -= l * xj;
            }
            rest[0] = s;
        }
        for i in (0..n).rev() {
            let (head, done) = x.split_at_mut(i + 1);
            let mut s = head[i];
            for (u, xj) in self.lu[i][i + 1..n].iter().zip(done.iter()) {
                s -= u * xj;
            }
            head[i] = s / self.lu[i][i];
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
