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

/// Factorises the leading `n x n` block of `h + shift I` (lower triangle read) as `L L'` and
/// writes `U = L'` (upper triangular) into `work`; [`invert_factor`] turns it into
/// `J = L^{-T}`, [`solve_factored`] solves with it.
///
/// Each pivot `d_i` is judged against its own diagonal entry `g_i = h_ii + shift` (the part of
/// column `i` left after eliminating the columns before it, a scale-free measure of
/// dependence): `g_i < 0` or `d_i < -neg * g_i` gives [`Factor::Indefinite`],
/// `d_i <= tiny * g_i` gives [`Factor::Singular`].
pub(crate) fn cholesky<T: Real, const N: usize>(
    h: &SMatrix<T, N, N>,
    shift: T,
    n: usize,
    tiny: T,
    neg: T,
    work: &mut SMatrix<T, N, N>,
) -> Factor {
    // Only the leading block of the compile-time storage exists: `n <= N` (clamped once, so
    // that every index below is provably in range).
    let n = n.min(N);
    // U = L' in `work`: column i of U is row i of L, so every inner product below runs over
    // contiguous memory. Row-oriented: row i of L from rows 0..i.
    for i in 0..n {
        for k in 0..i {
            let s = {
                let ui = col(work, i, k);
                let uk = col(work, k, k);
                at(h, i, k) - dot_cap::<T, N>(ui, uk)
            };
            let lkk = at(work, k, k);
            *at_mut(work, k, i) = s / lkk;
        }
        let g = at(h, i, i) + shift;
        let d = g - {
            let ui = col(work, i, i);
            dot_cap::<T, N>(ui, ui)
        };
        if g < T::zero() || d < -neg * g {
            return Factor::Indefinite;
        }
        if !(d > tiny * g) {
            return Factor::Singular;
        }
        *at_mut(work, i, i) = d.root();
    }
    Factor::Ok
}

/// Writes `J = L^{-T}` (upper triangular, leading `n x n` block) into `j` from the factor
/// `U = L'` that [`cholesky`] left in `work`.
pub(crate) fn invert_factor<T: Real, const N: usize>(
    work: &SMatrix<T, N, N>,
    n: usize,
    j: &mut SMatrix<T, N, N>,
) {
    let n = n.min(N);
    // X = L^{-1}, column by column: column c solves L v = e_c (v is zero above c), built in
    // `j`'s column c so that the inner products are contiguous; transposed to J = X' below.
    // Nothing is cleared first: the products read only entries written before them (rows
    // `c..i` of column `c`), and the transposition writes every entry off the diagonal.
    for c in 0..n {
        for i in c..n {
            let s = {
                let ui = col(work, i, i).get(c..).unwrap_or(&[]);
                let v = col(j, c, i).get(c..).unwrap_or(&[]);
                let rhs = if i == c { T::one() } else { T::zero() };
                rhs - dot_cap::<T, N>(ui, v)
            };
            *at_mut(j, i, c) = s / at(work, i, i);
        }
    }
    // `j` now holds X = L^{-1} (lower); J = X' (upper).
    for c in 0..n {
        for i in c + 1..n {
            *at_mut(j, c, i) = at(j, i, c);
            *at_mut(j, i, c) = T::zero();
        }
    }
}

/// `x -= (L L')^{-1} g` with the factor `U = L'` that [`cholesky`] left in `work` (leading
/// `n` entries): two triangular solves, `n^2` multiply-adds, where forming `J` first costs
/// `n^3 / 3` more. `g` is used as scratch.
pub(crate) fn solve_factored<T: Real, const N: usize>(
    work: &SMatrix<T, N, N>,
    n: usize,
    g: &mut [T],
    x: &mut [T],
) {
    let n = n.min(N).min(g.len()).min(x.len());
    // L y = g: row i of L is column i of U (contiguous).
    for i in 0..n {
        let s = dot_cap::<T, N>(col(work, i, i), &g[..i]);
        g[i] = (g[i] - s) / at(work, i, i);
    }
    // U w = y, column by column: w_k, then its column removed from the entries above it.
    for k in (0..n).rev() {
        let w = g[k] / at(work, k, k);
        x[k] -= w;
        axpy(&mut g[..k], -w, col(work, k, k));
    }
}

/// A Givens rotation `(c, s)` with `c a + s b = h >= 0` and `-s a + c b = 0`; returns `h`.
#[inline]
pub(crate) fn givens<T: Real>(a: T, b: T) -> (T, T, T) {
    let h = (a * a + b * b).root();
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
    // Columns `p` and `p + 1` of the column arrays; nothing to rotate when `p + 1` is not a
    // column (callers rotate neighbouring columns of the leading block only).
    if let Some([a, b, ..]) = m.data.0.get_mut(p..) {
        for (x, y) in a.iter_mut().zip(b.iter_mut()).take(n) {
            let (u, v) = (*x, *y);
            *x = c * u + s * v;
            *y = c * v - s * u;
        }
    }
}

/// `a . b` over the shorter length, with four independent accumulators (no bounds checks in
/// the loop, no chain of dependent additions).
#[inline]
pub(crate) fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [T::zero(); 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        acc[0] += *x * *y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// `a . b` over the shorter length, for vectors of a container whose compile-time capacity
/// is `CAP`: up to 16 (a controller's QPs, task rows and states) one sequential sum, the
/// fewest instructions per term on a single-issue core (the arm's steps 5-6 % shorter on the
/// M4F); in larger containers the four-accumulator [`dot`] (7 % fewer instructions than the
/// sequential sum on x86-64 at n = 40, measured with callgrind). The choice is the
/// capacity's, not the target's, so a controller computes the same bits on the chip and on
/// the host.
#[inline(always)]
pub(crate) fn dot_cap<T: Real, const CAP: usize>(a: &[T], b: &[T]) -> T {
    if CAP <= 16 {
        let mut s = T::zero();
        for (x, y) in a.iter().zip(b) {
            s += *x * *y;
        }
        s
    } else {
        dot(a, b)
    }
}

/// `y += alpha x` over the shorter length.
#[inline]
pub(crate) fn axpy<T: Real>(y: &mut [T], alpha: T, x: &[T]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * *xi;
    }
}

/// Entry `(i, j)` of a column-major matrix, read through its column arrays. The column and
/// the row are checked separately, so that the optimiser drops each check it can prove
/// (nalgebra's `m[(i, j)]` tests `i < R && j < C` as one, often merged into `(i | j) < R`,
/// which it cannot relate to the loop bounds).
#[inline(always)]
pub(crate) fn at<T: Real, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
    i: usize,
    j: usize,
) -> T {
    m.data.0[j][i]
}

/// Mutable entry `(i, j)`, as [`at`].
#[inline(always)]
pub(crate) fn at_mut<T: Real, const R: usize, const C: usize>(
    m: &mut SMatrix<T, R, C>,
    i: usize,
    j: usize,
) -> &mut T {
    &mut m.data.0[j][i]
}

/// Column `k` (leading `n` entries) of a column-major `N x C` matrix.
#[inline]
pub(crate) fn col<T: Real, const N: usize, const C: usize>(
    m: &SMatrix<T, N, C>,
    k: usize,
    n: usize,
) -> &[T] {
    // Empty when `k` is not a column (callers pass `k < C`, `n <= N`).
    match m.data.0.get(k) {
        Some(c) => &c[..n.min(N)],
        None => &[],
    }
}
