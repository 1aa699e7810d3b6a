//! Generalized projectors from rows with a priority each: modified Gram-Schmidt, then
//! `P = I - B' Lambda B` (GHC, eq. 20) or `P <- P (I - B' Lambda B)` (RHP, eq. 28).

use nalgebra::SMatrix;
use wbc_kernel::Real;

/// Orthonormal rows `B` (at most `NX`, each `n` long) with one priority `lambda` per row.
#[derive(Clone, Debug)]
pub(crate) struct RowBasis<T, const NX: usize> {
    n: usize,
    b: [[T; NX]; NX],
    lam: [T; NX],
    count: usize,
}

impl<T: Real, const NX: usize> RowBasis<T, NX> {
    /// No rows, over `n` entries (clamped to `NX`).
    pub fn new(n: usize) -> Self {
        Self {
            n: n.min(NX),
            b: [[T::zero(); NX]; NX],
            lam: [T::zero(); NX],
            count: 0,
        }
    }

    /// Forgets the rows; rows are `n` long from now on.
    pub fn reset(&mut self, n: usize) {
        self.n = n.min(NX);
        self.count = 0;
    }

    /// Rows kept so far.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `true` when the rows span the whole space with priority 1 each, i.e. the projector
    /// `I - B'B` is exactly zero.
    pub fn spans_all_strictly(&self) -> bool {
        self.count == self.n && self.lam[..self.count].iter().all(|l| *l == T::one())
    }

    /// Rows with priority exactly 1.
    pub fn strict_count(&self) -> usize {
        self.lam[..self.count]
            .iter()
            .filter(|l| **l == T::one())
            .count()
    }

    /// Orthogonalises `a` (its first `n` entries) against the rows kept so far (modified
    /// Gram-Schmidt, with a second pass against round-off) and keeps it with priority `lam`
    /// when the residual norm exceeds `tol * max(1, scale)` (`scale`: the norm of the row the
    /// caller derived `a` from). Returns whether the row was kept.
    pub fn push(&mut self, a: &[T; NX], scale: T, lam: T, tol: T) -> bool {
        if self.count >= self.n {
            return false;
        }
        let mut v = [T::zero(); NX];
        v[..self.n].copy_from_slice(&a[..self.n]);
        for _pass in 0..2 {
            for b in &self.b[..self.count] {
                let d = dot(b, &v);
                for i in 0..NX {
                    v[i] -= d * b[i];
                }
            }
        }
        let norm = dot(&v, &v).root();
        if !(norm > tol * scale.larger(T::one())) {
            return false;
        }
        for vi in v.iter_mut() {
            *vi /= norm;
        }
        self.b[self.count] = v;
        self.lam[self.count] = lam;
        self.count += 1;
        true
    }

    /// `out = I_n - B' Lambda B` (zero outside the leading `n x n` block).
    pub fn write_projector(&self, out: &mut SMatrix<T, NX, NX>) {
        out.fill(T::zero());
        for i in 0..self.n {
            out[(i, i)] = T::one();
        }
        for (b, &l) in self.b.iter().zip(&self.lam).take(self.count) {
            for i in 0..self.n {
                let li = l * b[i];
                for j in 0..self.n {
                    out[(i, j)] -= li * b[j];
                }
            }
        }
    }

    /// `p <- p (I - B' Lambda B) = p - (p B') Lambda B` on the leading `n x n` block.
    pub fn apply_right(&self, p: &mut SMatrix<T, NX, NX>) {
        for (b, &l) in self.b.iter().zip(&self.lam).take(self.count) {
            for i in 0..self.n {
                let mut pb = T::zero();
                for k in 0..self.n {
                    pb += p[(i, k)] * b[k];
                }
                let f = l * pb;
                for j in 0..self.n {
                    p[(i, j)] -= f * b[j];
                }
            }
        }
    }
}

/// `a . b` over the compile-time length.
pub(crate) fn dot<T: Real, const K: usize>(a: &[T; K], b: &[T; K]) -> T {
    let mut s = T::zero();
    for i in 0..K {
        s += a[i] * b[i];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_projector_is_the_orthogonal_complement() {
        let mut rb = RowBasis::<f64, 3>::new(3);
        assert!(rb.push(&[1.0, 1.0, 0.0], 2f64.sqrt(), 1.0, 1e-9));
        // Dependent on the first: dropped.
        assert!(!rb.push(&[2.0, 2.0, 0.0], 8f64.sqrt(), 1.0, 1e-9));
        let mut p = SMatrix::<f64, 3, 3>::zeros();
        rb.write_projector(&mut p);
        let a = nalgebra::Vector3::new(1.0, 1.0, 0.0);
        assert!((p * a).norm() < 1e-15);
        assert!((p * p - p).norm() < 1e-15);
        assert!((p[(2, 2)] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn partial_priority_scales_the_direction() {
        let mut rb = RowBasis::<f64, 2>::new(2);
        rb.push(&[1.0, 0.0], 1.0, 0.25, 1e-9);
        let mut p = SMatrix::<f64, 2, 2>::identity();
        rb.apply_right(&mut p);
        assert_eq!(p[(0, 0)], 0.75);
        assert_eq!(p[(1, 1)], 1.0);
    }
}
