//! The hard equalities solved for the trailing variables, `x = x0 + E p`, which GHC and the
//! "no priority" baseline work over.
//!
//! GHC (eq. 18) gives every task its own copy of the joint-space variables and projects the
//! copies; the spec fixes it for the arm over `qdd` alone, with the dynamics eliminating `tau`
//! (`tau = M qdd + c`). In general terms: the first `np` variables `p` are the projected ones
//! and the hard equalities must determine the remaining `nx - np` (for the arm `[M, -I] x = -c`
//! determines `tau`). Gauss-Jordan elimination with partial pivoting on those trailing
//! columns gives
//!
//! ```text
//! x = x0 + E p,   E = [I; E_y],   x0 = [0; x0_y]
//! ```
//!
//! exactly `tau = M qdd + c` for the arm (the pivots are `-1`, so no rounding is introduced).
//! Equality rows left over after the elimination involve `p` alone (e.g. a contact
//! constraint `J_c qdd = -Jdot_c qd`): they stay as equality constraints on `p`. Hard
//! equalities that leave a trailing variable undetermined are refused
//! ([`InputErrorKind::RankDeficient`] naming the variable).

use nalgebra::SVector;
use wbc_kernel::qp::{InputError, InputErrorKind};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::Real;

/// `x = x0 + E p` for a task stack over `nx <= NX` variables with at most `NH` hard rows.
#[derive(Clone, Debug)]
pub struct JointSpace<T: Real, const NX: usize, const NH: usize> {
    nx: usize,
    np: usize,
    /// `E_y` row by row: `x_c = x0_c + e[c] . p` for `c >= np` (entries `np..` zero).
    e: [[T; NX]; NX],
    x0: SVector<T, NX>,
    /// Equality rows left on `p` (`np` entries each) and their right sides.
    prow: [[T; NX]; NH],
    prhs: [T; NH],
    nprow: usize,
    /// Working copy of the hard equality rows during the elimination.
    work: [[T; NX]; NH],
    wrhs: [T; NH],
}

impl<T: Real, const NX: usize, const NH: usize> Default for JointSpace<T, NX, NH> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const NX: usize, const NH: usize> JointSpace<T, NX, NH> {
    /// Empty (no variables).
    pub fn new() -> Self {
        Self {
            nx: 0,
            np: 0,
            e: [[T::zero(); NX]; NX],
            x0: SVector::zeros(),
            prow: [[T::zero(); NX]; NH],
            prhs: [T::zero(); NH],
            nprow: 0,
            work: [[T::zero(); NX]; NH],
            wrhs: [T::zero(); NH],
        }
    }

    /// Eliminates the hard equalities of `ts` for the variables `np..nx`. A pivot counts when
    /// it exceeds `rank_tol * max(1, |row|_inf)` ([`WbcSettings::rank_tol`]). Returns
    /// `Ok(false)` when a left-over row is inconsistent (zero on `p` but not on its right
    /// side, beyond the QP's `primal_tol` relative to the row); errors when `np` is 0 or above
    /// `nx`, or when a trailing variable is not determined.
    pub fn build<const NR: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        np: usize,
        s: &WbcSettings<T>,
    ) -> Result<bool, InputError> {
        let nx = ts.nx().min(NX);
        if np == 0 || np > nx {
            return Err(InputError::new("np", np, InputErrorKind::Length));
        }
        self.nx = nx;
        self.np = np;
        self.x0.fill(T::zero());
        self.nprow = 0;
        // The hard equality rows, copied.
        let mut neq = 0;
        for r in 0..ts.hard_rows() {
            let (lo, hi) = ts.hard_bounds(r)?;
            if lo != hi || neq >= NH {
                continue;
            }
            let row = ts.hard_row(r);
            self.work[neq] = [T::zero(); NX];
            self.work[neq][..row.len()].copy_from_slice(row);
            self.wrhs[neq] = lo;
            neq += 1;
        }
        let mut used = [false; NH];
        let mut pivot_of = [usize::MAX; NX];
        for c in np..nx {
            // Partial pivoting over the rows not used yet.
            let mut best: Option<(usize, T)> = None;
            for (r, row) in self.work.iter().enumerate().take(neq) {
                if used[r] {
                    continue;
                }
                let scale = row[..nx]
                    .iter()
                    .fold(T::one(), |a: T, v: &T| a.larger(v.abs()));
                let v = row[c].abs();
                if v > s.rank_tol * scale && best.is_none_or(|(_, b)| v > b) {
                    best = Some((r, v));
                }
            }
            let Some((r, _)) = best else {
                return Err(InputError::new("hard", c, InputErrorKind::RankDeficient));
            };
            used[r] = true;
            pivot_of[c] = r;
            let piv = self.work[r][c];
            for j in 0..nx {
                self.work[r][j] /= piv;
            }
            self.wrhs[r] /= piv;
            let pivot_row = self.work[r];
            let pivot_rhs = self.wrhs[r];
            for (q, row) in self.work.iter_mut().enumerate().take(neq) {
                if q == r || row[c] == T::zero() {
                    continue;
                }
                let f = row[c];
                for j in 0..nx {
                    row[j] -= f * pivot_row[j];
                }
                row[c] = T::zero();
                self.wrhs[q] -= f * pivot_rhs;
            }
        }
        // x_c = rhs_r - sum_{j < np} row_r[j] p_j for the pivot row r of column c (its other
        // trailing entries are zero after Gauss-Jordan).
        for c in 0..NX {
            self.e[c] = [T::zero(); NX];
        }
        for c in np..nx {
            let r = pivot_of[c];
            for j in 0..np {
                self.e[c][j] = -self.work[r][j];
            }
            self.x0[c] = self.wrhs[r];
        }
        let mut consistent = true;
        for r in 0..neq {
            if used[r] {
                continue;
            }
            let row = self.work[r];
            let norm = row[..np].iter().fold(T::zero(), |a, v| a + *v * *v).root();
            if norm <= s.rank_tol * T::one().larger(norm) {
                let tol = s.qp.primal_tol * (T::one() + self.wrhs[r].abs());
                consistent &= self.wrhs[r].abs() <= tol;
                continue;
            }
            if self.nprow < NH {
                self.prow[self.nprow] = [T::zero(); NX];
                self.prow[self.nprow][..np].copy_from_slice(&row[..np]);
                self.prhs[self.nprow] = self.wrhs[r];
                self.nprow += 1;
            }
        }
        Ok(consistent)
    }

    /// Number of variables `nx`.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of projected variables `np`.
    pub fn np(&self) -> usize {
        self.np
    }

    /// A row `a` over `x` (`nx` entries) as a row over `p`: `a'x = g'p + g0` with `g = E'a`
    /// (written into `g`, entries `np..` zero) and `g0 = a'x0` (returned).
    pub fn map_row(&self, a: &[T], g: &mut [T; NX]) -> T {
        *g = [T::zero(); NX];
        let np = self.np.min(NX);
        for (j, gj) in g.iter_mut().enumerate().take(np) {
            *gj = a.get(j).copied().unwrap_or(T::zero());
        }
        let mut g0 = T::zero();
        for c in np..self.nx.min(NX) {
            let ac = a.get(c).copied().unwrap_or(T::zero());
            if ac == T::zero() {
                continue;
            }
            for j in 0..np {
                g[j] += ac * self.e[c][j];
            }
            g0 += ac * self.x0[c];
        }
        g0
    }

    /// Row `j` of `x = x0 + E p` as a row over `p`: `x_j = g'p + g0`.
    pub fn variable_row(&self, j: usize, g: &mut [T; NX]) -> T {
        *g = [T::zero(); NX];
        if j < self.np {
            g[j] = T::one();
            T::zero()
        } else if j < self.nx.min(NX) {
            g[..self.np].copy_from_slice(&self.e[j][..self.np]);
            self.x0[j]
        } else {
            T::zero()
        }
    }

    /// `x = x0 + E p` (`p` has `np` entries; `x` gets `nx`).
    pub fn lift(&self, p: &[T], x: &mut SVector<T, NX>) {
        x.fill(T::zero());
        let np = self.np.min(NX);
        for j in 0..np {
            x[j] = p.get(j).copied().unwrap_or(T::zero());
        }
        for c in np..self.nx.min(NX) {
            let mut v = self.x0[c];
            for j in 0..np {
                v += self.e[c][j] * x[j];
            }
            x[c] = v;
        }
    }

    /// The equality rows left on `p`: `(row over p, right side)`.
    pub fn p_equalities(&self) -> impl Iterator<Item = (&[T; NX], T)> + '_ {
        self.prow
            .iter()
            .zip(self.prhs.iter().copied())
            .take(self.nprow)
    }
}
