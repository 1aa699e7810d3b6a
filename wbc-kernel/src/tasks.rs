//! The multi-task problem description of eq. (7): equality tasks, soft and hard constraints and
//! priority levels, in flat fixed-capacity storage.
//!
//! The API reads as levels of tasks: [`TaskStack::begin_level`] opens a priority level (levels
//! are numbered from 0, the highest priority), [`TaskStack::add_task`] adds an equality task
//! `min ||A x - b||^2_W` (6b) to it and [`TaskStack::add_soft_inequality`] a soft inequality
//! `l <= C x + v <= u`, `min ||v||^2_W` (6c). [`TaskStack::add_hard`] and
//! [`TaskStack::set_bounds`] add hard constraints (6d) that hold on every level. Inside, every
//! task row is one column of a stacked matrix with level break points (the DAQP layout), so a
//! stack is rebuilt every control cycle without allocating.

use nalgebra::{Dim, Matrix, SMatrix, SVector, Storage, U1};

pub(crate) use crate::qp::factor::dot_cap;
use crate::qp::{InputError, InputErrorKind};
use crate::scalar::zero_matrix;
use crate::Real;

/// What a stored task row is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RowKind {
    /// A row of an equality task: `w (a'x - b)^2` is minimised.
    #[default]
    Equality,
    /// A row of a soft inequality: `lo <= a'x + v <= hi`, `w v^2` is minimised.
    SoftInequality,
}

/// A multi-task problem over `nx <= NX` decision variables with at most `NR` task rows (equality
/// and soft), `NH` hard rows and `NL` levels.
#[derive(Clone, Debug)]
pub struct TaskStack<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize> {
    nx: usize,
    /// Task rows, one per column.
    pub(crate) a: SMatrix<T, NX, NR>,
    /// Equality rows: target `b`; soft rows: lower bound.
    pub(crate) lo: SVector<T, NR>,
    /// Equality rows: equal to `lo`; soft rows: upper bound.
    pub(crate) hi: SVector<T, NR>,
    pub(crate) w: SVector<T, NR>,
    pub(crate) kind: [RowKind; NR],
    pub(crate) rows: usize,
    /// How many of the rows are soft inequalities (counted as they are added).
    soft: usize,
    /// `level_end[k]` is one past the last row of level `k`.
    pub(crate) level_end: [usize; NL],
    pub(crate) levels: usize,
    /// Hard rows, one per column: `hl <= c'x <= hu` (equality when equal).
    pub(crate) c: SMatrix<T, NX, NH>,
    pub(crate) hl: SVector<T, NH>,
    pub(crate) hu: SVector<T, NH>,
    pub(crate) hard: usize,
    pub(crate) lb: SVector<T, NX>,
    pub(crate) ub: SVector<T, NX>,
}

impl<T: Real, const NX: usize, const NR: usize, const NH: usize, const NL: usize>
    TaskStack<T, NX, NR, NH, NL>
{
    /// An empty stack over `nx` variables (no levels, no constraints, unbounded variables).
    /// Fails when `nx` is 0 or above `NX`.
    pub fn new(nx: usize) -> Result<Self, InputError> {
        if nx == 0 || nx > NX {
            let kind = if nx == 0 {
                InputErrorKind::Length
            } else {
                InputErrorKind::Capacity
            };
            return Err(InputError::new("nx", nx, kind));
        }
        Ok(Self::blank(nx))
    }

    /// An empty stack over all `NX` variables; infallible.
    pub fn with_full_width() -> Self {
        Self::blank(NX)
    }

    fn blank(nx: usize) -> Self {
        Self {
            nx,
            a: SMatrix::zeros(),
            lo: SVector::zeros(),
            hi: SVector::zeros(),
            w: SVector::zeros(),
            kind: [RowKind::Equality; NR],
            rows: 0,
            soft: 0,
            level_end: [0; NL],
            levels: 0,
            c: SMatrix::zeros(),
            hl: SVector::zeros(),
            hu: SVector::zeros(),
            hard: 0,
            lb: SVector::repeat(-T::INFINITY),
            ub: SVector::repeat(T::INFINITY),
        }
    }

    /// An all-zero stack over no variables (`const`: storage for a `static` in `.bss`); make
    /// it usable with [`TaskStack::reset_full_width`].
    pub const fn zeroed() -> Self {
        Self {
            nx: 0,
            a: zero_matrix(),
            lo: zero_matrix(),
            hi: zero_matrix(),
            w: zero_matrix(),
            kind: [RowKind::Equality; NR],
            rows: 0,
            soft: 0,
            level_end: [0; NL],
            levels: 0,
            c: zero_matrix(),
            hl: zero_matrix(),
            hu: zero_matrix(),
            hard: 0,
            lb: zero_matrix(),
            ub: zero_matrix(),
        }
    }

    /// In place, the state of [`TaskStack::with_full_width`]: all `NX` variables, empty.
    pub fn reset_full_width(&mut self) {
        self.nx = NX;
        self.clear();
    }

    /// Removes every level, task and constraint (keeps `nx`), for the next control cycle.
    pub fn clear(&mut self) {
        self.rows = 0;
        self.soft = 0;
        self.levels = 0;
        self.hard = 0;
        self.lb.fill(-T::INFINITY);
        self.ub.fill(T::INFINITY);
    }

    /// Number of decision variables.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of levels opened so far.
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// Number of task rows (equality and soft) over all levels.
    pub fn task_rows(&self) -> usize {
        self.rows
    }

    /// Number of soft-inequality rows over all levels.
    pub fn soft_rows(&self) -> usize {
        self.soft
    }

    /// Number of hard rows.
    pub fn hard_rows(&self) -> usize {
        self.hard
    }

    /// Rows `start..end` of level `k` (empty when `k` is not a level).
    pub fn level_rows(&self, k: usize) -> core::ops::Range<usize> {
        // `levels <= NL` (begin_level): the clamp only lets the compiler see it.
        if k >= self.levels.min(NL) {
            return 0..0;
        }
        let start = if k == 0 { 0 } else { self.level_end[k - 1] };
        start..self.level_end[k]
    }

    /// Opens a new, lower-priority level; tasks added next belong to it.
    pub fn begin_level(&mut self) -> Result<(), InputError> {
        if self.levels >= NL {
            return Err(InputError::new(
                "levels",
                self.levels + 1,
                InputErrorKind::Capacity,
            ));
        }
        self.level_end[self.levels] = self.rows;
        self.levels += 1;
        Ok(())
    }

    /// Adds the equality task `min w ||A x - b||^2` to the current level. `A` may have fewer
    /// columns than `nx`: the missing trailing columns are zero (a task on `qdd` in
    /// `x = [qdd; tau]` passes `J` alone). The weight must be finite (else
    /// [`InputErrorKind::NonFinite`]) and `>= 0` (else [`InputErrorKind::NegativeWeight`]);
    /// either error names `"weight"` at the index of the task's first row.
    pub fn add_task<R: Dim, C: Dim, S: Storage<T, R, C>, R2: Dim, S2: Storage<T, R2, U1>>(
        &mut self,
        a: &Matrix<T, R, C, S>,
        b: &Matrix<T, R2, U1, S2>,
        weight: T,
    ) -> Result<(), InputError> {
        if b.nrows() != a.nrows() {
            return Err(InputError::new("b", b.nrows(), InputErrorKind::Length));
        }
        self.push_rows(a, |i| (b[i], b[i]), weight, RowKind::Equality, "A")
    }

    /// Adds the soft inequality `lo <= C x + v <= hi`, `min w ||v||^2` to the current level
    /// (`-inf` / `+inf` for a free side). The weight is checked as in
    /// [`TaskStack::add_task`].
    pub fn add_soft_inequality<
        R: Dim,
        C: Dim,
        S: Storage<T, R, C>,
        R2: Dim,
        S2: Storage<T, R2, U1>,
        S3: Storage<T, R2, U1>,
    >(
        &mut self,
        c: &Matrix<T, R, C, S>,
        lo: &Matrix<T, R2, U1, S2>,
        hi: &Matrix<T, R2, U1, S3>,
        weight: T,
    ) -> Result<(), InputError> {
        if lo.nrows() != c.nrows() || hi.nrows() != c.nrows() {
            return Err(InputError::new("lo", lo.nrows(), InputErrorKind::Length));
        }
        for i in 0..c.nrows() {
            check_interval("soft", i, lo[i], hi[i])?;
        }
        self.push_rows(c, |i| (lo[i], hi[i]), weight, RowKind::SoftInequality, "C")
    }

    fn push_rows<R: Dim, C: Dim, S: Storage<T, R, C>>(
        &mut self,
        a: &Matrix<T, R, C, S>,
        bounds: impl Fn(usize) -> (T, T),
        weight: T,
        kind: RowKind,
        field: &'static str,
    ) -> Result<(), InputError> {
        if self.levels == 0 {
            return Err(InputError::new("levels", 0, InputErrorKind::Length));
        }
        if a.ncols() > self.nx {
            return Err(InputError::new(field, a.ncols(), InputErrorKind::Length));
        }
        if self.rows + a.nrows() > NR {
            return Err(InputError::new(
                field,
                self.rows + a.nrows(),
                InputErrorKind::Capacity,
            ));
        }
        if !weight.finite() {
            return Err(InputError::new(
                "weight",
                self.rows,
                InputErrorKind::NonFinite,
            ));
        }
        if weight < T::zero() {
            return Err(InputError::new(
                "weight",
                self.rows,
                InputErrorKind::NegativeWeight,
            ));
        }
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                if !a.get((i, j)).is_some_and(|v| v.finite()) {
                    return Err(InputError::new(
                        field,
                        i * a.ncols() + j,
                        InputErrorKind::NonFinite,
                    ));
                }
            }
            let (lo, _) = bounds(i);
            if kind == RowKind::Equality && !lo.finite() {
                return Err(InputError::new("b", i, InputErrorKind::NonFinite));
            }
        }
        for i in 0..a.nrows() {
            let r = self.rows;
            // `r < NR` by the capacity check above.
            let Some(dst) = self.a.data.0.get_mut(r) else {
                break;
            };
            for (j, d) in dst.iter_mut().enumerate().take(self.nx) {
                // Every entry was read above: `get` only spares the index check.
                *d = a.get((i, j)).copied().unwrap_or(T::zero());
            }
            let (lo, hi) = bounds(i);
            self.lo[r] = lo;
            self.hi[r] = hi;
            self.w[r] = weight;
            self.kind[r] = kind;
            self.rows += 1;
            self.soft += usize::from(kind == RowKind::SoftInequality);
        }
        // `1 <= levels <= NL` (checked above, begin_level).
        if let Some(end) = self.level_end.get_mut(self.levels - 1) {
            *end = self.rows;
        }
        Ok(())
    }

    /// Adds hard rows `lo <= C x <= hi` (6d), which hold on every level; `lo == hi` makes a row
    /// an equality (the dynamics `[M, -I] x = -c`). Missing trailing columns are zero.
    pub fn add_hard<
        R: Dim,
        C: Dim,
        S: Storage<T, R, C>,
        R2: Dim,
        S2: Storage<T, R2, U1>,
        S3: Storage<T, R2, U1>,
    >(
        &mut self,
        c: &Matrix<T, R, C, S>,
        lo: &Matrix<T, R2, U1, S2>,
        hi: &Matrix<T, R2, U1, S3>,
    ) -> Result<(), InputError> {
        if lo.nrows() != c.nrows() || hi.nrows() != c.nrows() {
            return Err(InputError::new("hard", lo.nrows(), InputErrorKind::Length));
        }
        if c.ncols() > self.nx {
            return Err(InputError::new("hard", c.ncols(), InputErrorKind::Length));
        }
        if self.hard + c.nrows() > NH {
            return Err(InputError::new(
                "hard",
                self.hard + c.nrows(),
                InputErrorKind::Capacity,
            ));
        }
        for i in 0..c.nrows() {
            for j in 0..c.ncols() {
                if !c[(i, j)].finite() {
                    return Err(InputError::new(
                        "hard",
                        i * c.ncols() + j,
                        InputErrorKind::NonFinite,
                    ));
                }
            }
            check_interval("hard", i, lo[i], hi[i])?;
        }
        for i in 0..c.nrows() {
            let r = self.hard;
            // `r < NH` by the capacity check above.
            let Some(dst) = self.c.data.0.get_mut(r) else {
                break;
            };
            for (j, d) in dst.iter_mut().enumerate().take(self.nx) {
                *d = if j < c.ncols() { c[(i, j)] } else { T::zero() };
            }
            self.hl[r] = lo[i];
            self.hu[r] = hi[i];
            self.hard += 1;
        }
        Ok(())
    }

    /// Sets the hard simple bounds `lo <= x_j <= hi` (unbounded by default).
    pub fn set_bounds(&mut self, j: usize, lo: T, hi: T) -> Result<(), InputError> {
        if j >= self.nx {
            return Err(InputError::new("bounds", j, InputErrorKind::Length));
        }
        check_interval("bounds", j, lo, hi)?;
        self.lb[j] = lo;
        self.ub[j] = hi;
        Ok(())
    }

    /// Row `r` of the stacked task matrix (length `nx`).
    pub fn task_row(&self, r: usize) -> &[T] {
        match self.a.data.0.get(r) {
            Some(row) if r < self.rows => &row[..self.nx.min(NX)],
            _ => &[],
        }
    }

    /// Task row `r` over the whole storage width `NX` (entries `nx..` are zero, as for
    /// [`TaskStack::hard_row_full`]); `None` when `r` is not a task row.
    pub(crate) fn task_row_full(&self, r: usize) -> Option<&[T; NX]> {
        self.a.data.0.get(r).filter(|_| r < self.rows)
    }

    /// Kind of task row `r`; `None` when `r` is not a task row (`r >= task_rows()`).
    pub fn row_kind(&self, r: usize) -> Option<RowKind> {
        self.kind.get(r).copied().filter(|_| r < self.rows)
    }

    /// Kind, weight and `(lo, hi)` of task row `r` (`lo == hi == b` for an equality row);
    /// `r >= task_rows()` is an error naming `"task_rows"` at index `r`.
    pub fn task_row_info(&self, r: usize) -> Result<(RowKind, T, T, T), InputError> {
        match (
            self.kind.get(r),
            self.w.get(r),
            self.lo.get(r),
            self.hi.get(r),
        ) {
            (Some(&k), Some(&w), Some(&lo), Some(&hi)) if r < self.rows => Ok((k, w, lo, hi)),
            _ => Err(InputError::new("task_rows", r, InputErrorKind::Length)),
        }
    }

    /// Hard row `r` (length `nx`).
    pub fn hard_row(&self, r: usize) -> &[T] {
        match self.c.data.0.get(r) {
            Some(row) if r < self.hard => &row[..self.nx.min(NX)],
            _ => &[],
        }
    }

    /// Hard row `r` over the whole storage width `NX` (entries `nx..` are zero: they are never
    /// written, and `nx` only grows from 0 to `NX`) and its lower bound; `None` when `r` is
    /// not a hard row.
    pub(crate) fn hard_row_full(&self, r: usize) -> Option<(&[T; NX], T)> {
        match (self.c.data.0.get(r), self.hl.get(r)) {
            (Some(row), Some(&lo)) if r < self.hard => Some((row, lo)),
            _ => None,
        }
    }

    /// Bounds `(lo, hi)` of hard row `r`; `r >= hard_rows()` is an error naming `"hard"` at
    /// index `r`.
    pub fn hard_bounds(&self, r: usize) -> Result<(T, T), InputError> {
        match (self.hl.get(r), self.hu.get(r)) {
            (Some(&lo), Some(&hi)) if r < self.hard => Ok((lo, hi)),
            _ => Err(InputError::new("hard", r, InputErrorKind::Length)),
        }
    }

    /// `true` when hard row `r` is an equality (`lo == hi`); `false` for an inequality and
    /// when `r` is not a hard row.
    pub fn hard_is_equality(&self, r: usize) -> bool {
        self.hard_bounds(r).is_ok_and(|(lo, hi)| lo == hi)
    }

    /// Simple bounds `(lo, hi)` of variable `j`; `j >= nx` is an error naming `"bounds"` at
    /// index `j` (as [`TaskStack::set_bounds`]).
    pub fn bounds(&self, j: usize) -> Result<(T, T), InputError> {
        match (self.lb.get(j), self.ub.get(j)) {
            (Some(&lo), Some(&hi)) if j < self.nx => Ok((lo, hi)),
            _ => Err(InputError::new("bounds", j, InputErrorKind::Length)),
        }
    }

    /// `sum_rows w (a'x - b)^2` over the equality rows of level `k` plus `w d^2` over its soft
    /// rows, `d` the distance of `a'x` to `[lo, hi]`: the level's weighted squared residual.
    pub fn level_residual(&self, k: usize, x: &[T]) -> T {
        // At full width, `x` and the stored rows as arrays of the compile-time length (the
        // products unrolled; the same sum as over the `nx`-long slices).
        let full = <&[T; NX]>::try_from(x).ok().filter(|_| self.nx == NX);
        let mut acc = T::zero();
        for r in self.level_rows(k) {
            // Level rows are below `rows <= NR`.
            let (Some(&kind), Some(row)) = (self.kind.get(r), self.a.data.0.get(r)) else {
                break;
            };
            let ax = match full {
                Some(xf) => dot_cap::<T, NX>(row, xf),
                None => dot_cap::<T, NX>(self.task_row(r), x),
            };
            let e = match kind {
                RowKind::Equality => ax - self.lo[r],
                RowKind::SoftInequality => {
                    if ax < self.lo[r] {
                        self.lo[r] - ax
                    } else if ax > self.hi[r] {
                        ax - self.hi[r]
                    } else {
                        T::zero()
                    }
                }
            };
            acc += self.w[r] * e * e;
        }
        acc
    }
}

fn check_interval<T: Real>(field: &'static str, i: usize, lo: T, hi: T) -> Result<(), InputError> {
    if lo.nan() || hi.nan() || lo == T::INFINITY || hi == -T::INFINITY {
        return Err(InputError::new(field, i, InputErrorKind::NonFinite));
    }
    if lo > hi {
        return Err(InputError::new(field, i, InputErrorKind::EmptyInterval));
    }
    Ok(())
}
