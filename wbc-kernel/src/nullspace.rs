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
//!
//! Hard equalities in which every row owns a pivot column (the dynamics `[M, -I]`) are taken
//! out all at once instead ([`NullspaceBasis::eliminate_pivoted`]): the same nullspace, for
//! less work.

use nalgebra::{SMatrix, SVector};

use crate::qp::{InputError, InputErrorKind};
use crate::scalar::zero_matrix;
use crate::Real;

/// An orthonormal basis of the freedom left, with its dimension.
///
/// The basis is the columns `first..nx` of `n` (so `r = nx - first`): eliminating a row drops
/// the basis' first column by moving `first`, without shifting the others. Columns are
/// `NX` long; rows `nx..NX` stay zero.
#[derive(Clone, Debug)]
pub struct NullspaceBasis<T: Real, const NX: usize> {
    n: SMatrix<T, NX, NX>,
    nx: usize,
    first: usize,
}

impl<T: Real, const NX: usize> NullspaceBasis<T, NX> {
    /// The full space: `N = I_nx`; `nx > NX` is an error naming `"nx"` (kind
    /// [`InputErrorKind::Capacity`]).
    pub fn identity(nx: usize) -> Result<Self, InputError> {
        let mut b = Self::zeroed();
        b.reset(nx)?;
        Ok(b)
    }

    /// The basis of a zero-dimensional space (`nx = 0`), all zero: `const` storage for a
    /// later [`NullspaceBasis::reset`].
    pub const fn zeroed() -> Self {
        Self {
            n: zero_matrix(),
            nx: 0,
            first: 0,
        }
    }

    /// Resets to `N = I_nx`; `nx > NX` is an error naming `"nx"` (kind
    /// [`InputErrorKind::Capacity`]) and leaves the basis unchanged.
    pub fn reset(&mut self, nx: usize) -> Result<(), InputError> {
        if nx > NX {
            return Err(InputError::new("nx", nx, InputErrorKind::Capacity));
        }
        self.reset_within(nx);
        Ok(())
    }

    /// [`NullspaceBasis::reset`] for a size the caller knows to be `<= NX` (a `TaskStack`'s
    /// `nx`); clamped to `NX` only so that the compiler sees it.
    pub(crate) fn reset_within(&mut self, nx: usize) {
        let nx = nx.min(NX);
        for (i, c) in self.n.data.0.iter_mut().enumerate() {
            *c = [T::zero(); NX];
            if i < nx {
                c[i] = T::one();
            }
        }
        self.nx = nx;
        self.first = 0;
    }

    /// Dimension `r` of the nullspace left.
    pub fn dim(&self) -> usize {
        self.nx - self.first
    }

    /// The basis columns (`NX` long, entries `nx..` zero). Every loop over a column runs over
    /// the compile-time length `NX`: fully unrolled, no bounds checks.
    fn columns(&self) -> &[[T; NX]] {
        self.n.data.0.get(self.first..self.nx).unwrap_or(&[])
    }

    fn columns_mut(&mut self) -> &mut [[T; NX]] {
        self.n
            .data
            .0
            .get_mut(self.first..self.nx)
            .unwrap_or(&mut [])
    }

    /// Entry `N[i][j]`; `None` outside `i < nx`, `j < r`.
    pub fn get(&self, i: usize, j: usize) -> Option<T> {
        match self.columns().get(j) {
            Some(c) if i < self.nx => c.get(i).copied(),
            _ => None,
        }
    }

    /// `out[..r] = N[i][..r]`, row `i` of the basis, and entries `r..` of `out` zero (as
    /// [`NullspaceBasis::project`]); `i >= nx` is an error naming `"row"` at index `i` (kind
    /// [`InputErrorKind::Length`]), `out` untouched.
    pub fn row(&self, i: usize, out: &mut SVector<T, NX>) -> Result<(), InputError> {
        if i >= self.nx {
            return Err(InputError::new("row", i, InputErrorKind::Length));
        }
        self.row_into(i, &mut out.data.0[0]);
        Ok(())
    }

    /// `dst[..r] = N[i][..r]` (row `i` of the basis), the rest of `dst` zero, and its squared
    /// norm; for `i >= nx` (no such row) `dst` is all zero.
    pub(crate) fn row_into<const K: usize>(&self, i: usize, dst: &mut [T; K]) -> T {
        let mut s = T::zero();
        // (Column `k` of the basis gives entry `k`; fixed-length loops, no iterator chain.)
        let cols = self.columns();
        let i = if i < self.nx { i } else { NX };
        for (k, d) in dst.iter_mut().enumerate() {
            *d = match cols.get(k) {
                Some(c) if i < NX => c[i],
                _ => T::zero(),
            };
            s += *d * *d;
        }
        s
    }

    /// `out[..r] = N' a` for a row `a` of length `nx`.
    /// Entries `r..` of `out` are set to zero.
    pub fn project(&self, a: &[T], out: &mut SVector<T, NX>) {
        let padded;
        let a: &[T; NX] = match <&[T; NX]>::try_from(a) {
            Ok(full) => full,
            Err(_) => {
                padded = self.pad(a);
                &padded
            }
        };
        // A row that is zero over entries `NX / 2..` (a task's row over `[qdd; tau]` is zero
        // over the torques) leaves those products out: they add exact zeros, so the sums are
        // the same.
        let half = upper_half_zero(a);
        let mut cols = self.columns().iter();
        for o in out.iter_mut() {
            *o = match cols.next() {
                Some(c) if half => dot_lower_half(c, a),
                Some(c) => dot_fixed(c, a),
                None => T::zero(),
            };
        }
    }

    /// `a` (its first `nx` entries) zero-padded to `NX`.
    fn pad(&self, a: &[T]) -> [T; NX] {
        // A fixed-length loop, not a copy of `a`'s runtime length (which would be a call to
        // a byte-wise memcpy on the target).
        let mut p = [T::zero(); NX];
        for (i, pi) in p.iter_mut().enumerate() {
            if i < self.nx {
                *pi = a.get(i).copied().unwrap_or(T::zero());
            }
        }
        p
    }

    /// `x += N u` for `u` of length `r`.
    pub fn add_image(&self, u: &[T], x: &mut SVector<T, NX>) {
        for (c, &uj) in self.columns().iter().zip(u) {
            axpy_fixed(&mut x.data.0[0], uj, c);
        }
    }

    /// Eliminates the row `a` (length `nx`) from the nullspace. With `target = Some(e)` it also
    /// moves `x` within the old nullspace so that `a'x` gains `e` (the minimum-norm step).
    /// Returns `true` when the row was independent (counts for the rank).
    pub fn eliminate(&mut self, a: &[T], tol: T, target: Option<(T, &mut SVector<T, NX>)>) -> bool {
        if self.dim() == 0 {
            return false;
        }
        let ap = match <&[T; NX]>::try_from(a) {
            Ok(full) => *full,
            Err(_) => self.pad(a),
        };
        let an = dot_fixed(&ap, &ap);
        // Nothing eliminated yet: N = I_nx, so N'a is `a` itself (and N v is v below).
        let identity = self.first == 0;
        let mut v = [T::zero(); NX];
        if identity {
            v = self.pad(a);
        } else {
            let half = upper_half_zero(&ap);
            for (vj, c) in v.iter_mut().zip(self.columns()) {
                *vj = if half {
                    dot_lower_half(c, &ap)
                } else {
                    dot_fixed(c, &ap)
                };
            }
        }
        let norm = dot_fixed(&v, &v).root();
        if !(norm > tol * an.root().larger(T::one())) {
            return false;
        }
        // H = I - beta v v', v = â - alpha e_1, alpha = -sign(â_1) ||â||, applied from the
        // right: N <- N - beta (N v) v'.
        let alpha = if v[0] >= T::zero() { -norm } else { norm };
        v[0] -= alpha;
        let vtv = -T::c(2.0) * alpha * v[0];
        if vtv > T::zero() {
            let beta = T::c(2.0) / vtv;
            let mut w = [T::zero(); NX];
            if identity {
                w = v;
            } else {
                for (c, &vj) in self.columns().iter().zip(v.iter()) {
                    axpy_fixed(&mut w, vj, c);
                }
            }
            for (c, &vj) in self.columns_mut().iter_mut().zip(v.iter()) {
                axpy_fixed(c, -beta * vj, &w);
            }
        }
        if let Some((e, x)) = target {
            if let Some(c) = self.columns().first() {
                axpy_fixed(&mut x.data.0[0], e / alpha, c);
            }
        }
        // Drop the first column: the rest span the new nullspace.
        self.first += 1;
        true
    }
}

impl<T: Real, const NX: usize> NullspaceBasis<T, NX> {
    /// [`NullspaceBasis::eliminate_pivoted`] from the full space of `nx` variables whatever
    /// the basis held, without writing `N = I_nx` first: the pivoted elimination writes every
    /// column it keeps, and only a refusal resets the basis to the identity (for the caller's
    /// row-by-row elimination). The formulations start every cycle this way.
    pub(crate) fn eliminate_pivoted_fresh<'a>(
        &mut self,
        nx: usize,
        m: usize,
        row: impl Fn(usize) -> Option<(&'a [T; NX], T)>,
        tol: T,
        x: &mut SVector<T, NX>,
    ) -> bool
    where
        T: 'a,
    {
        self.nx = nx.min(NX);
        self.first = 0;
        let done = self.eliminate_pivoted(m, row, tol, x);
        if !done {
            self.reset_within(nx);
        }
        done
    }

    /// Eliminates `m` equality rows at once when each owns a *pivot column*: row `k`
    /// (`row(k)` gives its coefficients, zero beyond `nx`, and right side `b_k`; `None`
    /// declines) has `d_k = c_k[p_k] != 0`
    /// in a column `p_k` where every other of the `m` rows is exactly zero, as the dynamics
    /// `[M, -S'] [qdd; tau] = -c` have in their torque columns. The constraints then say
    /// `x_P = D^-1 (b - E_F x_F)` outright, so `Z = [I; -D^-1 E_F]` (free columns `F` first)
    /// spans the nullspace, and `x0 = [0; D^-1 b]` solves them; modified Gram-Schmidt turns `Z`
    /// into the orthonormal `N` and `x = x0 - N N'x0` is the minimum-norm solution.
    ///
    /// This is the same subspace and the same `x` as `m` calls of [`NullspaceBasis::eliminate`]
    /// (a rotated basis of it), for about a third of the work: no Householder sweep over the
    /// whole basis per row. It applies, and returns `true`, only from the full space
    /// (`dim() == nx`, nothing eliminated) when (a) every row has a pivot column, (b) every
    /// pivot passes `eliminate`'s rank test, `|d_k| > tol * max(1, |c_k|)` (the row's
    /// projection onto the nullspace of the others is at least `|d_k|`, so `eliminate` would
    /// also take every row as independent, and the rows cannot be inconsistent), and (c) the
    /// Gram-Schmidt result is orthonormal to within `tol`: modified Gram-Schmidt loses
    /// orthogonality in proportion to `cond(Z) u` (`u` the unit round-off), and
    /// `cond(Z) <= sqrt(1 + |D^-1 E_F|_F^2)`, so that bound times `u` must stay below `tol`.
    /// Otherwise it returns `false` with the basis reset to `N = I_nx` and `x` untouched, and
    /// the caller eliminates the rows one at a time.
    ///
    /// (It reads no column of the basis and writes columns `m..nx`.)
    pub fn eliminate_pivoted<'a>(
        &mut self,
        m: usize,
        row: impl Fn(usize) -> Option<(&'a [T; NX], T)>,
        tol: T,
        x: &mut SVector<T, NX>,
    ) -> bool
    where
        T: 'a,
    {
        let nx = self.nx;
        // One machine word of column flags (the M4's is 32 bits): more variables take the
        // row-by-row path.
        if self.first != 0 || m > nx || nx > 32 {
            return false;
        }
        // Bit j of `mask[k]`: row k is nonzero in column j; `once`/`twice`: some/two rows are.
        let mut mask = [0u32; NX];
        let (mut once, mut twice) = (0u32, 0u32);
        for (k, mk) in mask.iter_mut().enumerate().take(m) {
            let Some((c, _)) = row(k) else {
                return false;
            };
            for (j, &v) in c.iter().enumerate().take(32) {
                if v != T::zero() {
                    *mk |= 1 << j;
                }
            }
            twice |= once & *mk;
            once |= *mk;
        }
        let mut piv = [0usize; NX];
        let mut inv_d = [T::zero(); NX];
        let mut pivots = 0u32;
        for (k, ((&mk, p), di)) in mask
            .iter()
            .zip(piv.iter_mut())
            .zip(inv_d.iter_mut())
            .enumerate()
            .take(m)
        {
            let Some((c, _)) = row(k) else {
                return false;
            };
            // The row's own columns, the largest entry among them.
            let mut own = mk & !twice;
            let (mut j_best, mut d) = (0, T::zero());
            while own != 0 {
                let j = own.trailing_zeros() as usize;
                own &= own - 1;
                let v = c.get(j).copied().unwrap_or(T::zero());
                if v.abs() > d.abs() {
                    (j_best, d) = (j, v);
                }
            }
            if !(d.abs() > tol * dot_fixed(c, c).root().larger(T::one())) {
                return false;
            }
            pivots |= 1 << j_best;
            *p = j_best;
            *di = T::one() / d;
        }
        // Z's columns, one per free column, into columns m..nx of the store.
        let mut g2 = T::zero();
        let all = if nx >= 32 { u32::MAX } else { (1u32 << nx) - 1 };
        let mut free = all & !pivots;
        for z in self.n.data.0.iter_mut().skip(m) {
            if free == 0 {
                break;
            }
            let j = free.trailing_zeros() as usize;
            free &= free - 1;
            for (i, v) in z.iter_mut().enumerate() {
                *v = if i == j { T::one() } else { T::zero() };
            }
            for (k, (&p, &di)) in piv.iter().zip(&inv_d).enumerate().take(m) {
                let g =
                    row(k).map_or(T::zero(), |(c, _)| c.get(j).copied().unwrap_or(T::zero())) * di;
                g2 += g * g;
                if let Some(zp) = z.get_mut(p) {
                    *zp = -g;
                }
            }
        }
        let u = T::EPSILON * T::c(0.5);
        if !((T::one() + g2).root() * u <= tol) {
            self.reset_within(nx);
            return false;
        }
        // Modified Gram-Schmidt over the columns m..nx.
        let cols = self.n.data.0.get_mut(m..nx).unwrap_or(&mut []);
        for j in 0..cols.len() {
            let (done, rest) = cols.split_at_mut(j);
            let Some(cj) = rest.first_mut() else {
                break;
            };
            for ci in done.iter() {
                let t = dot_fixed(ci, cj);
                axpy_fixed(cj, -t, ci);
            }
            // `|Z e_j| >= 1` and the earlier columns remove at most the part they span; the
            // norm stays above zero for the independent columns of Z.
            let s = T::one() / dot_fixed(cj, cj).root();
            for v in cj.iter_mut() {
                *v *= s;
            }
        }
        self.first = m;
        // x = x0 - N N'x0, one column at a time (as modified Gram-Schmidt projects).
        let xs = &mut x.data.0[0];
        for v in xs.iter_mut() {
            *v = T::zero();
        }
        for (k, (&p, &di)) in piv.iter().zip(&inv_d).enumerate().take(m) {
            if let Some(v) = xs.get_mut(p) {
                *v = row(k).map_or(T::zero(), |(_, b)| b) * di;
            }
        }
        for c in self.n.data.0.get(m..nx).unwrap_or(&[]) {
            let t = dot_fixed(c, xs);
            axpy_fixed(xs, -t, c);
        }
        true
    }
}

/// `a . b` over the compile-time length `K`.
#[inline(always)]
pub(crate) fn dot_fixed<T: Real, const K: usize>(a: &[T; K], b: &[T; K]) -> T {
    let mut s = T::zero();
    for i in 0..K {
        s += a[i] * b[i];
    }
    s
}

/// `true` when entries `K / 2..K` of `a` are all zero.
#[inline(always)]
fn upper_half_zero<T: Real, const K: usize>(a: &[T; K]) -> bool {
    let mut zero = true;
    for v in a.iter().skip(K / 2) {
        zero &= *v == T::zero();
    }
    zero
}

/// `a . b` over entries `0..K / 2` (a compile-time length: unrolled), for a `b` whose other
/// entries are zero ([`upper_half_zero`]).
#[inline(always)]
fn dot_lower_half<T: Real, const K: usize>(a: &[T; K], b: &[T; K]) -> T {
    let mut s = T::zero();
    for i in 0..K / 2 {
        s += a[i] * b[i];
    }
    s
}

/// `y += alpha x` over the compile-time length `K`.
#[inline(always)]
pub(crate) fn axpy_fixed<T: Real, const K: usize>(y: &mut [T; K], alpha: T, x: &[T; K]) {
    for i in 0..K {
        y[i] += alpha * x[i];
    }
}
