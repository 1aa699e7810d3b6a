//! Priority matrices of the transition-capable formulations: GHC's `Psi` (eq. 19, task by
//! task) and RHP's `Psi` (eq. 23, level by task), their validation and their interpolation
//! (eqs. 36-37).
//!
//! A [`Psi`] is plain fixed-capacity storage with runtime sizes. The formulations take the
//! validated forms [`GhcPriority`] and [`RhpPriority`], which can only be made by checking
//! every entry, so a solve never sees a matrix the paper does not allow:
//!
//! * every entry is finite and in `[0, 1]`;
//! * GHC: square, and `alpha_ij + alpha_ji = 1` for `i != j` (the consistency of a pair of
//!   tasks, below eq. 19), within [`WbcSettings::priority_tol`](wbc_kernel::report::WbcSettings);
//! * RHP: every column is non-decreasing down the levels, `alpha_mj <= alpha_nj` for `m < n`
//!   (a task's freedom never shrinks at a lower level, below eq. 23), within the same tolerance.
//!
//! Nothing here allocates; a new matrix can be built and checked every control cycle.

use core::fmt;

use wbc_kernel::Real;

/// A priority matrix of `rows x cols <= R x C` entries, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Psi<T, const R: usize, const C: usize> {
    rows: usize,
    cols: usize,
    a: [[T; C]; R],
}

/// Why a priority matrix was refused: names the entry (rows and columns counted from 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PriorityError {
    /// The matrix does not fit its capacity, or is not the shape the formulation needs.
    Shape {
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
        /// Rows expected (or the capacity).
        want_rows: usize,
        /// Columns expected (or the capacity).
        want_cols: usize,
    },
    /// `Psi[row][col]` is NaN or infinite.
    NotFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// `Psi[row][col]` is outside `[0, 1]`.
    OutOfRange {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The value found.
        value: f64,
    },
    /// GHC: `Psi[row][col] + Psi[col][row]` is not 1.
    NotComplementary {
        /// Row of the first entry.
        row: usize,
        /// Column of the first entry.
        col: usize,
        /// The sum found.
        sum: f64,
    },
    /// RHP: `Psi[row][col]` is smaller than the entry above it, `Psi[row - 1][col]`.
    Decreasing {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry above.
        above: f64,
        /// The entry.
        value: f64,
    },
}

impl fmt::Display for PriorityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PriorityError::Shape {
                rows,
                cols,
                want_rows,
                want_cols,
            } => write!(
                f,
                "Psi is {rows} x {cols}, but {want_rows} x {want_cols} is needed (or the capacity)"
            ),
            PriorityError::NotFinite { row, col } => {
                write!(f, "Psi[{row}][{col}] is not a finite number")
            }
            PriorityError::OutOfRange { row, col, value } => {
                write!(f, "Psi[{row}][{col}] = {value} is outside [0, 1]")
            }
            PriorityError::NotComplementary { row, col, sum } => write!(
                f,
                "Psi[{row}][{col}] + Psi[{col}][{row}] = {sum}, but GHC needs 1 (eq. 19)"
            ),
            PriorityError::Decreasing {
                row,
                col,
                above,
                value,
            } => write!(
                f,
                "Psi[{row}][{col}] = {value} is below Psi[{}][{col}] = {above}, but RHP needs \
                 every column non-decreasing (eq. 23)",
                row - 1
            ),
        }
    }
}

impl std::error::Error for PriorityError {}

impl<T: Real, const R: usize, const C: usize> Psi<T, R, C> {
    /// A `rows x cols` matrix of zeros; fails when it exceeds the capacity `R x C`.
    pub fn zeros(rows: usize, cols: usize) -> Result<Self, PriorityError> {
        if rows > R || cols > C {
            return Err(PriorityError::Shape {
                rows,
                cols,
                want_rows: R,
                want_cols: C,
            });
        }
        Ok(Self {
            rows,
            cols,
            a: [[T::zero(); C]; R],
        })
    }

    /// The matrix with entry `(i, j)` equal to `f(i, j)`.
    pub fn from_fn(
        rows: usize,
        cols: usize,
        mut f: impl FnMut(usize, usize) -> T,
    ) -> Result<Self, PriorityError> {
        let mut p = Self::zeros(rows, cols)?;
        for i in 0..rows {
            for j in 0..cols {
                p.a[i][j] = f(i, j);
            }
        }
        Ok(p)
    }

    /// The matrix of the given rows (each `K` long), converted from `f64`; as written in the
    /// paper, e.g. `Psi::from_rows(&[[0.0, 0.0], [1.0, 0.0]])`.
    pub fn from_rows<const K: usize>(rows: &[[f64; K]]) -> Result<Self, PriorityError> {
        Self::from_fn(rows.len(), K, |i, j| T::c(rows[i][j]))
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)` (zero outside the matrix).
    pub fn get(&self, i: usize, j: usize) -> T {
        if i < self.rows && j < self.cols {
            self.a[i][j]
        } else {
            T::zero()
        }
    }

    /// Row `i` (`cols` entries; empty outside the matrix).
    pub fn row(&self, i: usize) -> &[T] {
        match self.a.get(i) {
            Some(r) if i < self.rows => &r[..self.cols],
            _ => &[],
        }
    }

    /// Sets entry `(i, j)`; fails outside the matrix.
    pub fn set(&mut self, i: usize, j: usize, v: T) -> Result<(), PriorityError> {
        if i >= self.rows || j >= self.cols {
            return Err(PriorityError::Shape {
                rows: i + 1,
                cols: j + 1,
                want_rows: self.rows,
                want_cols: self.cols,
            });
        }
        self.a[i][j] = v;
        Ok(())
    }

    /// The transition `self + alpha (to - self)` of eqs. 36-37 (`self` is `Psi_0`, `to` is
    /// `Psi_1`). Entries equal in both stay exactly what they are, whatever `alpha`, so a
    /// strict 0/1 part of the hierarchy stays strict. Fails when the shapes differ.
    pub fn lerp(&self, to: &Self, alpha: T) -> Result<Self, PriorityError> {
        if self.rows != to.rows || self.cols != to.cols {
            return Err(PriorityError::Shape {
                rows: to.rows,
                cols: to.cols,
                want_rows: self.rows,
                want_cols: self.cols,
            });
        }
        Self::from_fn(self.rows, self.cols, |i, j| {
            let (a, b) = (self.a[i][j], to.a[i][j]);
            if a == b {
                a
            } else {
                a + alpha * (b - a)
            }
        })
    }

    /// Every entry finite and in `[0, 1]`.
    fn check_entries(&self) -> Result<(), PriorityError> {
        for i in 0..self.rows {
            for j in 0..self.cols {
                let v = self.a[i][j];
                if !v.finite() {
                    return Err(PriorityError::NotFinite { row: i, col: j });
                }
                if v < T::zero() || v > T::one() {
                    return Err(PriorityError::OutOfRange {
                        row: i,
                        col: j,
                        value: v.to_f64(),
                    });
                }
            }
        }
        Ok(())
    }
}

/// A GHC priority matrix (eq. 19), checked: square, entries in `[0, 1]`,
/// `alpha_ij + alpha_ji = 1` for `i != j`. `alpha_ij` is how far task `i` is projected into
/// the nullspace of task `j` (1: `j` has priority over `i`); `alpha_ii = 1` deletes task `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GhcPriority<T, const N: usize>(Psi<T, N, N>);

impl<T: Real, const N: usize> GhcPriority<T, N> {
    /// Checks `psi`; `tol` is the allowed miss of `alpha_ij + alpha_ji = 1`
    /// ([`WbcSettings::priority_tol`](wbc_kernel::report::WbcSettings)).
    pub fn new(psi: Psi<T, N, N>, tol: T) -> Result<Self, PriorityError> {
        if psi.rows != psi.cols {
            return Err(PriorityError::Shape {
                rows: psi.rows,
                cols: psi.cols,
                want_rows: psi.cols,
                want_cols: psi.cols,
            });
        }
        psi.check_entries()?;
        for i in 0..psi.rows {
            for j in (i + 1)..psi.cols {
                let sum = psi.a[i][j] + psi.a[j][i];
                if !((sum - T::one()).abs() <= tol) {
                    return Err(PriorityError::NotComplementary {
                        row: i,
                        col: j,
                        sum: sum.to_f64(),
                    });
                }
            }
        }
        Ok(Self(psi))
    }

    /// The strict hierarchy of `r` tasks in index order (task 0 highest): `alpha_ij = 1` for
    /// `j < i`, else 0 (scenario A).
    pub fn strict(r: usize) -> Result<Self, PriorityError> {
        let psi = Psi::from_fn(r, r, |i, j| if j < i { T::one() } else { T::zero() })?;
        Self::new(psi, T::zero())
    }

    /// The checked matrix.
    pub fn psi(&self) -> &Psi<T, N, N> {
        &self.0
    }

    /// Number of tasks.
    pub fn tasks(&self) -> usize {
        self.0.rows
    }
}

/// An RHP priority matrix (eq. 23), checked: `levels x tasks`, entries in `[0, 1]`, every
/// column non-decreasing down the levels. `alpha_kj` is the freedom task `j` has on level
/// `k` (0: none, the task is below `k`; 1: its priority is `k` or higher).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhpPriority<T, const K: usize, const N: usize>(Psi<T, K, N>);

impl<T: Real, const K: usize, const N: usize> RhpPriority<T, K, N> {
    /// Checks `psi`; `tol` is how much an entry may fall below the one above it
    /// ([`WbcSettings::priority_tol`](wbc_kernel::report::WbcSettings)).
    pub fn new(psi: Psi<T, K, N>, tol: T) -> Result<Self, PriorityError> {
        psi.check_entries()?;
        for i in 1..psi.rows {
            for j in 0..psi.cols {
                let (above, v) = (psi.a[i - 1][j], psi.a[i][j]);
                if !(v >= above - tol) {
                    return Err(PriorityError::Decreasing {
                        row: i,
                        col: j,
                        above: above.to_f64(),
                        value: v.to_f64(),
                    });
                }
            }
        }
        Ok(Self(psi))
    }

    /// The strict hierarchy of `r` tasks on `r` levels, task `k` on level `k`:
    /// `alpha_kj = 1` for `j <= k`, else 0 (scenario A).
    pub fn strict(r: usize) -> Result<Self, PriorityError> {
        let psi = Psi::from_fn(r, r, |k, j| if j <= k { T::one() } else { T::zero() })?;
        Self::new(psi, T::zero())
    }

    /// The checked matrix.
    pub fn psi(&self) -> &Psi<T, K, N> {
        &self.0
    }

    /// Number of levels (rows).
    pub fn levels(&self) -> usize {
        self.0.rows
    }

    /// Number of tasks (columns).
    pub fn tasks(&self) -> usize {
        self.0.cols
    }
}

/// The indices `j` of `row` with `keep(j)`, sorted by descending `row[j]`, ties by lower
/// index (the order of eq. 20's step 1 and eq. 24), written into `out`; returns how many.
pub(crate) fn descending<T: Real, const N: usize>(
    row: &[T],
    mut keep: impl FnMut(usize) -> bool,
    out: &mut [usize; N],
) -> usize {
    let mut n = 0;
    for j in 0..row.len().min(N) {
        if !keep(j) {
            continue;
        }
        // Insertion: after every earlier index whose entry is >= this one (stable).
        let mut pos = n;
        while pos > 0 && row[out[pos - 1]] < row[j] {
            out[pos] = out[pos - 1];
            pos -= 1;
        }
        out[pos] = j;
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descending_is_stable_by_index() {
        let row = [0.5, 1.0, 0.5, 0.0, 1.0];
        let mut out = [0usize; 5];
        let n = descending(&row, |_| true, &mut out);
        assert_eq!(&out[..n], &[1, 4, 0, 2, 3]);
        let n = descending(&row, |j| row[j] > 0.0, &mut out);
        assert_eq!(&out[..n], &[1, 4, 0, 2]);
    }

    #[test]
    fn lerp_keeps_equal_entries_exact() {
        let a = Psi::<f64, 2, 2>::from_rows(&[[0.0, 0.3], [1.0, 0.7]]).unwrap();
        let b = Psi::<f64, 2, 2>::from_rows(&[[1.0, 0.3], [1.0, 0.2]]).unwrap();
        let m = a.lerp(&b, 0.123_456_789).unwrap();
        assert_eq!(m.get(0, 1), 0.3);
        assert_eq!(m.get(1, 0), 1.0);
        assert!((m.get(0, 0) - 0.123_456_789).abs() < 1e-16);
    }
}
