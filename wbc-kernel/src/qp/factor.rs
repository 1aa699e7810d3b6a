//! Dense factorisation kernels: the Cholesky start of the dual method and the Givens
//! rotations that keep `J'N = [R; 0]` when the working set changes.
//!
//! nalgebra's fixed-size `Cholesky` cannot work on the leading `n x n` block of an `N x N`
//! storage, report *where* it failed, or update a factor in place, so these few loops are
//! written by hand. Every loop runs over runtime sizes `<= N` and allocates nothing.

use nalgebra::SMatrix;

use crate::Real;

/// Result of factorising `H + shift I`.
pub(crate) enum Factor {
    /// `J = L^{-T}` was written: `H + shift I = L L'`.
    Ok,
    /// A pivot was tiny: `H + shift I` is (numerically) singular.
    Singular,
    /// A pivot was clearly negative: `H` is indefinite.
    Indefinite,
}

/// Factorises the leading `n x n` block of `h + shift I` (lower triangle read) as `L L'` into
/// `work` and writes `J = L^{-T}` (upper triangular) into `j`.
///
/// A pivot `<= tiny` gives [`Factor::Singular`], one `< -neg` gives [`Factor::Indefinite`].
pub(crate) fn cholesky_inverse<T: Real, const N: usize>(
    h: &SMatrix<T, N, N>,
    shift: T,
    n: usize,
    tiny: T,
    neg: T,
    work: &mut SMatrix<T, N, N>,
    j: &mut SMatrix<T, N, N>,
) -> Factor {
    // Column-oriented Cholesky: L stored in the lower triangle of `work`.
    for k in 0..n {
        let mut d = h[(k, k)] + shift;
        for p in 0..k {
            d -= work[(k, p)] * work[(k, p)];
        }
        if d < -neg {
            return Factor::Indefinite;
        }
        if d <= tiny {
            return Factor::Singular;
        }
        let lkk = d.sqrt();
        work[(k, k)] = lkk;
        let inv = T::one() / lkk;
        for i in k + 1..n {
            let mut s = h[(i, k)];
            for p in 0..k {
                s -= work[(i, p)] * work[(k, p)];
            }
            work[(i, k)] = s * inv;
        }
    }
    // J = L^{-T}: column c of L^{-1} solves L v = e_c (v is zero above c); J's row c is v'.
    j.fill(T::zero());
    for c in 0..n {
        for i in c..n {
            let mut s = if i == c { T::one() } else { T::zero() };
            for p in c..i {
                s -= work[(i, p)] * j[(c, p)];
            }
            j[(c, i)] = s / work[(i, i)];
        }
    }
    Factor::Ok
}

/// A Givens rotation `(c, s)` with `c a + s b = h >= 0` and `-s a + c b = 0`; returns `h`.
#[inline]
pub(crate) fn givens<T: Real>(a: T, b: T) -> (T, T, T) {
    let h = (a * a + b * b).sqrt();
    if h == T::zero() {
        (T::one(), T::zero(), T::zero())
    } else {
        (a / h, b / h, h)
    }
}

/// Applies the rotation to columns `p` and `p + 1` of the leading `n` rows of `m`:
/// `m_p <- c m_p + s m_{p+1}`, `m_{p+1} <- -s m_p + c m_{p+1}`.
#[inline]
pub(crate) fn rotate_columns<T: Real, const N: usize>(
    m: &mut SMatrix<T, N, N>,
    p: usize,
    n: usize,
    c: T,
    s: T,
) {
    for i in 0..n {
        let a = m[(i, p)];
        let b = m[(i, p + 1)];
        m[(i, p)] = c * a + s * b;
        m[(i, p + 1)] = c * b - s * a;
    }
}
