//! The recursive nullspace basis of Fig. 3, one row at a time.
//!
//! The basis `N` (`nx x r`, orthonormal columns) of the freedom left by the rows eliminated so
//! far is kept in the leading columns of an `NX x NX` matrix. Eliminating a row `a` projects it,
//! `â = N'a`; when `||â|| > tol * max(1, ||a||)` a Householder reflection `H` with
//! `H â = alpha e_1` is applied to `N` from the right. Then `N H e_1` is the one direction of
//! the old nullspace that `a` sees (`a' N H e_1 = alpha`), and the remaining columns `2..r` are
//! an orthonormal basis of the new nullspace `N_k = N_{k-1} null(A_k N_{k-1})`. Row by row,
//! this is rank-revealing modified Gram-Schmidt in orthogonal form: a row that depends on
//! earlier ones (within the tolerance) leaves `N` unchanged and does not count for the rank.
//! nalgebra's fixed-size decompositions cannot work on a runtime-sized leading block, hence
//! these loops.

use nalgebra::{SMatrix, SVector};

use crate::Real;

/// An orthonormal basis of the freedom left, with its dimension.
#[derive(Clone, Debug)]
pub struct NullspaceBasis<T: Real, const NX: usize> {
    n: SMatrix<T, NX, NX>,
    nx: usize,
    r: usize,
    ahat: SVector<T, NX>,
}

impl<T: Real, const NX: usize> NullspaceBasis<T, NX> {
    /// The full space: `N = I_nx` (`nx` is clamped to `NX`).
    pub fn identity(nx: usize) -> Self {
        let mut b = Self {
            n: SMatrix::zeros(),
            nx: 0,
            r: 0,
            ahat: SVector::zeros(),
        };
        b.reset(nx);
        b
    }

    /// Resets to `N = I_nx` (`nx` is clamped to `NX`).
    pub fn reset(&mut self, nx: usize) {
        let nx = nx.min(NX);
        self.n.fill(T::zero());
        for i in 0..nx {
            self.n[(i, i)] = T::one();
        }
        self.nx = nx;
        self.r = nx;
    }

    /// Dimension `r` of the nullspace left.
    pub fn dim(&self) -> usize {
        self.r
    }

    /// Entry `N[i][j]`, `i < nx`, `j < r` (zero outside).
    pub fn get(&self, i: usize, j: usize) -> T {
        if i < self.nx && j < self.r {
            self.n[(i, j)]
        } else {
            T::zero()
        }
    }

    /// `out[..r] = N' a` for a row `a` of length `nx`.
    pub fn project(&self, a: &[T], out: &mut SVector<T, NX>) {
        for j in 0..self.r {
            let col = &self.n.as_slice()[j * NX..j * NX + self.nx];
            let mut s = T::zero();
            for (c, v) in col.iter().zip(a) {
                s += *c * *v;
            }
            out[j] = s;
        }
    }

    /// `x += N u` for `u` of length `r`.
    pub fn add_image(&self, u: &[T], x: &mut SVector<T, NX>) {
        for j in 0..self.r.min(u.len()) {
            let uj = u[j];
            for i in 0..self.nx {
                x[i] += self.n[(i, j)] * uj;
            }
        }
    }

    /// Eliminates the row `a` (length `nx`) from the nullspace. With `target = Some(e)` it also
    /// moves `x` within the old nullspace so that `a'x` gains `e` (the minimum-norm step).
    /// Returns `true` when the row was independent (counts for the rank).
    pub fn eliminate(&mut self, a: &[T], tol: T, target: Option<(T, &mut SVector<T, NX>)>) -> bool {
        let r = self.r;
        if r == 0 {
            return false;
        }
        let mut an = T::zero();
        for v in a.iter().take(self.nx) {
            an += *v * *v;
        }
        let mut ahat = self.ahat;
        self.project(a, &mut ahat);
        let mut s = T::zero();
        for j in 0..r {
            s += ahat[j] * ahat[j];
        }
        let norm = s.sqrt();
        if !(norm > tol * an.sqrt().max(T::one())) {
            return false;
        }
        // H = I - beta v v', v = â - alpha e_1, alpha = -sign(â_1) ||â||.
        let alpha = if ahat[0] >= T::zero() { -norm } else { norm };
        ahat[0] -= alpha;
        let vtv = -T::c(2.0) * alpha * ahat[0];
        if vtv > T::zero() {
            let beta = T::c(2.0) / vtv;
            for i in 0..self.nx {
                let mut t = T::zero();
                for j in 0..r {
                    t += self.n[(i, j)] * ahat[j];
                }
                t *= beta;
                for j in 0..r {
                    self.n[(i, j)] -= t * ahat[j];
                }
            }
        }
        if let Some((e, x)) = target {
            let step = e / alpha;
            for i in 0..self.nx {
                x[i] += self.n[(i, 0)] * step;
            }
        }
        // Drop the first column: the rest span the new nullspace.
        for j in 0..r - 1 {
            for i in 0..self.nx {
                self.n[(i, j)] = self.n[(i, j + 1)];
            }
        }
        for i in 0..self.nx {
            self.n[(i, r - 1)] = T::zero();
        }
        self.r = r - 1;
        true
    }
}
