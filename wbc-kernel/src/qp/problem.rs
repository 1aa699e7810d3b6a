//! The fixed-capacity problem container.

use nalgebra::{SMatrix, SVector};

use super::factor::{at, at_mut, col, dot_cap};
use super::status::{InputError, InputErrorKind};
use super::Settings;
use crate::scalar::zero_matrix;
use crate::Real;

/// A dense convex QP with compile-time capacity `N` variables and `M` general rows and runtime
/// sizes `n <= N`, `m <= M`:
///
/// ```text
/// minimise    1/2 x'Hx + f'x
/// subject to  lb <= x <= ub,   bl <= A x <= bu
/// ```
///
/// A row with `bl == bu` is an equality. An unbounded side is `-inf` / `+inf` (the only
/// non-finite values accepted). Only the leading `n x n`, `n` and `m` entries are read; the
/// rest of the storage is ignored. `A` is stored transposed (`N x M`, one column per row of
/// `A`) so that each constraint normal is contiguous.
#[derive(Clone, Debug)]
pub struct QpProblem<T: Real, const N: usize, const M: usize> {
    n: usize,
    m: usize,
    pub(crate) h: SMatrix<T, N, N>,
    pub(crate) f: SVector<T, N>,
    pub(crate) at: SMatrix<T, N, M>,
    pub(crate) bl: SVector<T, M>,
    pub(crate) bu: SVector<T, M>,
    pub(crate) lb: SVector<T, N>,
    pub(crate) ub: SVector<T, N>,
}

impl<T: Real, const N: usize, const M: usize> QpProblem<T, N, M> {
    /// An empty problem of size `n x m`: `H = 0`, `f = 0`, `A = 0`, every bound unbounded.
    /// Fails with [`InputErrorKind::Capacity`] when `n > N` or `m > M`, and
    /// [`InputErrorKind::Length`] when `n == 0`.
    pub fn new(n: usize, m: usize) -> Result<Self, InputError> {
        let mut p = Self::empty();
        p.reset(n, m)?;
        Ok(p)
    }

    /// A problem of size `0 x 0` (storage for a later [`QpProblem::reset`], which sets every
    /// entry it uses); infallible and `const`: all zero, fit for a `static` in `.bss`.
    pub const fn empty() -> Self {
        Self {
            n: 0,
            m: 0,
            h: zero_matrix(),
            f: zero_matrix(),
            at: zero_matrix(),
            bl: zero_matrix(),
            bu: zero_matrix(),
            lb: zero_matrix(),
            ub: zero_matrix(),
        }
    }

    /// Sets the sizes to `n x m` and clears the used part to the state of [`QpProblem::new`]
    /// (only the leading blocks are touched, so a large-capacity problem resets cheaply).
    /// On error the problem is left unchanged.
    pub fn reset(&mut self, n: usize, m: usize) -> Result<(), InputError> {
        self.resize(n, m, true)
    }

    /// [`QpProblem::reset`] without clearing `H` and `A` (`clear = false`): for a caller that
    /// then writes the leading `n x n` block of `H` and the leading `n` entries of each of
    /// the `m` rows itself (the formulations' reduced QPs), so that nothing is written twice.
    pub(crate) fn resize(&mut self, n: usize, m: usize, clear: bool) -> Result<(), InputError> {
        if n == 0 {
            return Err(InputError::new("n", 0, InputErrorKind::Length));
        }
        if n > N {
            return Err(InputError::new("n", n, InputErrorKind::Capacity));
        }
        if m > M {
            return Err(InputError::new("m", m, InputErrorKind::Capacity));
        }
        self.n = n;
        self.m = m;
        if clear && N <= 16 {
            // Small capacity (a controller's QP): clear whole columns of the compile-time
            // length, unrolled, instead of runtime-length fills (a memset call each).
            for c in self.h.data.0.iter_mut().take(n) {
                *c = [T::zero(); N];
            }
            for c in self.at.data.0.iter_mut().take(m) {
                *c = [T::zero(); N];
            }
        } else if clear {
            for j in 0..n {
                self.h.as_mut_slice()[j * N..j * N + n].fill(T::zero());
            }
            for i in 0..m {
                self.at.as_mut_slice()[i * N..i * N + n].fill(T::zero());
            }
        }
        for v in self.f.data.0[0].iter_mut().take(n) {
            *v = T::zero();
        }
        for v in self.lb.data.0[0].iter_mut().take(n) {
            *v = -T::INFINITY;
        }
        for v in self.ub.data.0[0].iter_mut().take(n) {
            *v = T::INFINITY;
        }
        for v in self.bl.data.0[0].iter_mut().take(m) {
            *v = -T::INFINITY;
        }
        for v in self.bu.data.0[0].iter_mut().take(m) {
            *v = T::INFINITY;
        }
        Ok(())
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of general constraint rows.
    pub fn m(&self) -> usize {
        self.m
    }

    /// The Hessian storage (`N x N`; the leading `n x n` block is used).
    pub fn hessian(&self) -> &SMatrix<T, N, N> {
        &self.h
    }

    /// Mutable Hessian storage. The solver reads the lower triangle after checking symmetry.
    pub fn hessian_mut(&mut self) -> &mut SMatrix<T, N, N> {
        &mut self.h
    }

    /// Sets `H[i][j]` and `H[j][i]` to `v`. Out-of-range indices are an error.
    pub fn set_hessian_sym(&mut self, i: usize, j: usize, v: T) -> Result<(), InputError> {
        if i >= self.n || j >= self.n {
            return Err(InputError::new("H", i * self.n + j, InputErrorKind::Length));
        }
        self.h[(i, j)] = v;
        self.h[(j, i)] = v;
        Ok(())
    }

    /// The linear term (length `N`; the leading `n` entries are used).
    pub fn linear(&self) -> &SVector<T, N> {
        &self.f
    }

    /// Mutable linear term.
    pub fn linear_mut(&mut self) -> &mut SVector<T, N> {
        &mut self.f
    }

    /// Sets row `i` of `A` (`a.len() == n`) and its bounds `bl[i] = lo`, `bu[i] = hi`.
    /// Errors name `"A"` with kind [`InputErrorKind::Length`]: for `i >= m` the index is the
    /// flat (row-major) index `i * n` of the row's first entry; for `a.len() != n` it is the
    /// offending length `a.len()`.
    pub fn set_row(&mut self, i: usize, a: &[T], lo: T, hi: T) -> Result<(), InputError> {
        if i >= self.m {
            return Err(InputError::new("A", i * self.n, InputErrorKind::Length));
        }
        if a.len() != self.n {
            return Err(InputError::new("A", a.len(), InputErrorKind::Length));
        }
        for (j, &v) in a.iter().enumerate() {
            self.at[(j, i)] = v;
        }
        self.bl[i] = lo;
        self.bu[i] = hi;
        Ok(())
    }

    /// Sets entry `A[i][j]`; out of range (`i >= m` or `j >= n`) is an error naming `"A"` at
    /// the flat index `i * n + j`.
    pub fn set_a(&mut self, i: usize, j: usize, v: T) -> Result<(), InputError> {
        // `n <= N`, `m <= M` (reset); clamped so that the compiler sees it.
        if i >= self.m.min(M) || j >= self.n.min(N) {
            return Err(InputError::new("A", i * self.n + j, InputErrorKind::Length));
        }
        *at_mut(&mut self.at, j, i) = v;
        Ok(())
    }

    /// Entry `A[i][j]`; out of range (`i >= m` or `j >= n`) is an error naming `"A"` at the
    /// flat index `i * n + j`, as [`QpProblem::set_a`].
    pub fn a(&self, i: usize, j: usize) -> Result<T, InputError> {
        if i < self.m.min(M) && j < self.n.min(N) {
            Ok(at(&self.at, j, i))
        } else {
            Err(InputError::new("A", i * self.n + j, InputErrorKind::Length))
        }
    }

    /// Row `i` of `A` as a slice of length `n` (empty when `i >= m`).
    pub fn row(&self, i: usize) -> &[T] {
        if i >= self.m {
            return &[];
        }
        let s = self.at.as_slice();
        &s[i * N..i * N + self.n]
    }

    /// Row `i` of `A` for writing (length `n`; empty when `i >= m`).
    pub fn row_mut(&mut self, i: usize) -> &mut [T] {
        let n = self.n;
        match self.at.as_mut_slice().chunks_exact_mut(N).nth(i) {
            Some(r) if i < self.m => &mut r[..n.min(N)],
            _ => &mut [],
        }
    }

    /// Sets the bounds of row `i`: `lo <= A_i x <= hi`.
    pub fn set_row_bounds(&mut self, i: usize, lo: T, hi: T) -> Result<(), InputError> {
        // `m <= M` (reset); clamped so that the compiler sees it.
        if i >= self.m.min(M) {
            return Err(InputError::new("bl", i, InputErrorKind::Length));
        }
        self.bl[i] = lo;
        self.bu[i] = hi;
        Ok(())
    }

    /// Sets the simple bounds of variable `j`: `lo <= x_j <= hi`.
    pub fn set_var_bounds(&mut self, j: usize, lo: T, hi: T) -> Result<(), InputError> {
        if j >= self.n {
            return Err(InputError::new("lb", j, InputErrorKind::Length));
        }
        self.lb[j] = lo;
        self.ub[j] = hi;
        Ok(())
    }

    /// Row bounds `(bl[i], bu[i])`; `i >= m` is an error naming `"bl"` at index `i`.
    pub fn row_bounds(&self, i: usize) -> Result<(T, T), InputError> {
        match (self.bl.get(i), self.bu.get(i)) {
            (Some(&lo), Some(&hi)) if i < self.m => Ok((lo, hi)),
            _ => Err(InputError::new("bl", i, InputErrorKind::Length)),
        }
    }

    /// Variable bounds `(lb[j], ub[j])`; `j >= n` is an error naming `"lb"` at index `j`.
    pub fn var_bounds(&self, j: usize) -> Result<(T, T), InputError> {
        match (self.lb.get(j), self.ub.get(j)) {
            (Some(&lo), Some(&hi)) if j < self.n => Ok((lo, hi)),
            _ => Err(InputError::new("lb", j, InputErrorKind::Length)),
        }
    }

    /// `1/2 x'Hx + f'x` over the leading `n` entries of `x` (missing entries count as zero).
    pub fn objective(&self, x: &[T]) -> T {
        // x'Hx = sum_j x_j (H' x)_j: columns of H (contiguous) give the same value.
        let n = self.n.min(x.len()).min(N);
        let x = &x[..n];
        let mut v = T::zero();
        for ((c, &xj), &fj) in self.h.data.0.iter().zip(x).zip(self.f.iter()) {
            v += xj * (T::c(0.5) * dot_cap::<T, N>(&c[..n], x) + fj);
        }
        v
    }

    /// Largest violation of any bound or row at `x` (0 when feasible), in the units of the
    /// constraint.
    pub fn max_violation(&self, x: &[T]) -> T {
        let n = self.n.min(x.len());
        let mut worst = T::zero();
        for j in 0..n {
            worst = worst.larger(self.lb[j] - x[j]).larger(x[j] - self.ub[j]);
        }
        let x = &x[..n.min(N)];
        let rows = self.at.data.0.iter().take(self.m.min(M));
        for ((c, &lo), &hi) in rows.zip(self.bl.iter()).zip(self.bu.iter()) {
            let ax = dot_cap::<T, N>(c, x);
            worst = worst.larger(lo - ax).larger(ax - hi);
        }
        worst
    }

    /// Checks the used part: finite `H`, `f`, `A`, no NaN bound, `H` symmetric within
    /// `settings.symmetry_tol`, `lb <= ub`, `bl <= bu`, magnitudes below
    /// `settings.max_abs_input`. Convexity is checked by the solver's factorisation.
    pub fn validate(&self, settings: &Settings<T>) -> Result<(), InputError> {
        if self.quick_check(settings, true) {
            Ok(())
        } else {
            self.validate_named(settings)
        }
    }

    /// [`QpProblem::validate`] for a QP whose `H` the caller wrote symmetric (the
    /// formulations mirror its lower triangle, `reduced.rs`): the same checks without the
    /// symmetry pass, which cannot fail there; a failure names the entry as `validate` does.
    pub(crate) fn validate_mirrored(&self, settings: &Settings<T>) -> Result<(), InputError> {
        if self.quick_check(settings, false) {
            Ok(())
        } else {
            self.validate_named(settings)
        }
    }

    /// `true` exactly when [`QpProblem::validate`] accepts: the same conditions in one pass
    /// over whole fixed-length columns, without naming an offender (`|v| <= big` is false
    /// for NaN and infinities; `lo <= hi` is false for NaN).
    /// (`symmetry`: also the symmetry test, off only for a mirrored `H`.)
    fn quick_check(&self, settings: &Settings<T>, symmetry: bool) -> bool {
        let (n, m) = (self.n.min(N), self.m.min(M));
        let big = settings.max_abs_input;
        let mut ok = true;
        let mut hmax = T::zero();
        for c in self.h.data.0.iter().take(n) {
            for v in c.iter().take(n) {
                let a = v.abs();
                ok &= a <= big;
                hmax = hmax.larger(a);
            }
        }
        for v in self.f.data.0[0].iter().take(n) {
            ok &= v.abs() <= big;
        }
        for c in self.at.data.0.iter().take(m) {
            for v in c.iter().take(n) {
                ok &= v.abs() <= big;
            }
        }
        if !ok {
            return false;
        }
        let stol = settings.symmetry_tol * (T::one() + hmax);
        let cols = &self.h.data.0;
        for (j, cj) in cols.iter().enumerate().take(if symmetry { n } else { 0 }) {
            for (i, ci) in cols.iter().enumerate().take(j) {
                // H[i][j] (column j, row i) against H[j][i] (column i, row j).
                if let (Some(&a), Some(&b)) = (cj.get(i), ci.get(j)) {
                    ok &= (a - b).abs() <= stol;
                }
            }
        }
        ok && self.intervals_ok(settings)
    }

    /// The interval conditions of [`QpProblem::validate`] on `lb, ub` and `bl, bu`, in one
    /// pass, without naming an offender.
    fn intervals_ok(&self, settings: &Settings<T>) -> bool {
        let (n, m) = (self.n.min(N), self.m.min(M));
        let big = settings.max_abs_input;
        // `lo <= hi`, neither NaN, `lo != +inf`, `hi != -inf`, the finite sides within `big`:
        // with `big` finite (a validated setting), a side within `big` is finite, and of the
        // infinite ones only `lo = -inf` and `hi = +inf` pass.
        let interval = |lo: T, hi: T| {
            lo <= hi
                && (lo.abs() <= big || lo == -T::INFINITY)
                && (hi.abs() <= big || hi == T::INFINITY)
        };
        let mut ok = true;
        let lb = self.lb.data.0[0].iter().take(n);
        for (&lo, &hi) in lb.zip(self.ub.data.0[0].iter()) {
            ok &= interval(lo, hi);
        }
        let bl = self.bl.data.0[0].iter().take(m);
        for (&lo, &hi) in bl.zip(self.bu.data.0[0].iter()) {
            ok &= interval(lo, hi);
        }
        ok
    }

    /// [`QpProblem::validate_mirrored`] for a QP whose writer bounded the magnitude of every
    /// entry of `H`, `f` and `A` (their leading blocks) by `entry_bound` as it wrote them
    /// (NaN or infinite when it could not). Within `max_abs_input / 2` (the half absorbs the
    /// round-off of computing the bound) every entry is finite and in range without a pass
    /// of its own, and only the intervals are checked; otherwise, or when an interval fails,
    /// this is `validate_mirrored`. So it accepts exactly what `validate_mirrored` accepts
    /// and names the same offender.
    pub(crate) fn validate_bounded(
        &self,
        settings: &Settings<T>,
        entry_bound: T,
    ) -> Result<(), InputError> {
        if entry_bound <= settings.max_abs_input * T::c(0.5) && self.intervals_ok(settings) {
            Ok(())
        } else {
            self.validate_mirrored(settings)
        }
    }

    /// The entry-by-entry checks of [`QpProblem::validate`], naming the first offender.
    fn validate_named(&self, settings: &Settings<T>) -> Result<(), InputError> {
        // `n <= N`, `m <= M` (reset); clamped so that the compiler sees it.
        let (n, m) = (self.n.min(N), self.m.min(M));
        let big = settings.max_abs_input;
        let check = |field: &'static str, idx: usize, v: T| -> Result<(), InputError> {
            if !v.finite() {
                Err(InputError::new(field, idx, InputErrorKind::NonFinite))
            } else if v.abs() > big {
                Err(InputError::new(field, idx, InputErrorKind::OutOfRange))
            } else {
                Ok(())
            }
        };
        // Fast path: one comparison per entry (`|v| <= big` is false for NaN and infinity);
        // the entry-by-entry pass that names the offender runs only when it fails.
        let in_range = |s: &[T]| s.iter().all(|v| v.abs() <= big);
        let mut hmax = T::zero();
        let mut ok = true;
        for j in 0..n {
            let c = col(&self.h, j, n);
            ok &= in_range(c);
            hmax = c.iter().fold(hmax, |a, v| a.larger(v.abs()));
        }
        if !ok {
            for i in 0..n {
                for j in 0..n {
                    check("H", i * n + j, at(&self.h, i, j))?;
                }
            }
        }
        let stol = settings.symmetry_tol * (T::one() + hmax);
        for i in 0..n {
            for j in 0..i {
                if (at(&self.h, i, j) - at(&self.h, j, i)).abs() > stol {
                    return Err(InputError::new(
                        "H",
                        i * n + j,
                        InputErrorKind::NotSymmetric,
                    ));
                }
            }
        }
        if !in_range(&self.f.as_slice()[..n]) {
            for j in 0..n {
                check("f", j, self.f[j])?;
            }
        }
        for i in 0..m {
            if !in_range(col(&self.at, i, n)) {
                for j in 0..n {
                    check("A", i * n + j, at(&self.at, j, i))?;
                }
            }
        }
        let bound = |field: &'static str, idx: usize, v: T| -> Result<(), InputError> {
            if v.nan() {
                Err(InputError::new(field, idx, InputErrorKind::NonFinite))
            } else if v.finite() && v.abs() > big {
                Err(InputError::new(field, idx, InputErrorKind::OutOfRange))
            } else {
                Ok(())
            }
        };
        for j in 0..n {
            bound("lb", j, self.lb[j])?;
            bound("ub", j, self.ub[j])?;
            if self.lb[j] > self.ub[j] || self.lb[j] == T::INFINITY || self.ub[j] == -T::INFINITY {
                return Err(InputError::new("lb", j, InputErrorKind::EmptyInterval));
            }
        }
        for i in 0..m {
            bound("bl", i, self.bl[i])?;
            bound("bu", i, self.bu[i])?;
            if self.bl[i] > self.bu[i] || self.bl[i] == T::INFINITY || self.bu[i] == -T::INFINITY {
                return Err(InputError::new("bl", i, InputErrorKind::EmptyInterval));
            }
        }
        Ok(())
    }
}
