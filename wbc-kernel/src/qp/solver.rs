//! The dual active-set (Goldfarb-Idnani) iteration.
//!
//! # Method
//!
//! With `H = L L'` and `J = L^{-T} Q`, the working set's normals `N` (each constraint written
//! as `n'x >= b`) satisfy `J'N = [R; 0]` with `R` upper triangular. The iterate `x` always
//! minimises the objective subject to the working set held as equalities, with non-negative
//! multipliers `u` for its inequalities (dual feasibility). Each iteration picks the most
//! violated constraint `p` and moves along the primal direction `z = J_2 J_2' n_p` and the
//! dual direction `r = R^{-1} J_1' n_p`; a *full* step adds `p`, a *partial* step drops the
//! constraint whose multiplier reaches zero first. Both are `O(n^2)` updates of `J` and `R` by
//! Givens rotations. The dual objective never decreases, so the method terminates in exact
//! arithmetic; in floating point a cap on working-set changes and Bland's rule after a run
//! of zero-length steps bound it.
//!
//! A positive *semidefinite* `H` is handled by proximal-point rounds: each round solves the
//! strictly convex QP with `H + rho I` and linear term `f - rho x_k`, warm-started from the
//! previous round's working set (the factorisation is reused, only `x` and `u` are
//! recomputed); the fixed point solves the original problem.

use nalgebra::{SMatrix, SVector};

use super::factor::{
    at, at_mut, axpy, cholesky, col, dot_cap, givens, invert_factor, rotate_columns,
    solve_factored, Factor,
};
use super::status::{InputError, InputErrorKind};
use super::{QpProblem, Settings, Status};
use crate::scalar::zero_matrix;
use crate::Real;

/// One member of the working set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ActiveConstraint {
    /// `0..n` a simple bound on `x[id]`; `n..n+m` the general row `id - n`.
    pub id: u32,
    /// `true` when the upper side (`ub` or `bu`) is the active one.
    pub upper: bool,
}

/// Summary of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SolveInfo<T> {
    /// The outcome; see [`Status`] for what `x` guarantees in each case.
    pub status: Status,
    /// Working-set changes (constraint adds and drops) made, over all proximal rounds.
    /// Installing a warm-start working set is not counted; dropping its members is, and so is
    /// each equality row installed before the first scan
    /// ([`Settings::install_tol`](super::Settings::install_tol)) that the warm start did not
    /// hold.
    pub iterations: u32,
    /// Proximal rounds used (0 when H is positive definite).
    pub prox_rounds: u32,
    /// `1/2 x'Hx + f'x` at the returned `x` (0 when `x` is zeroed).
    pub objective: T,
    /// Largest constraint violation at the returned `x`, in constraint units.
    pub max_violation: T,
    /// Size of the final working set.
    pub active: u32,
}

/// Outcome of the inner loop.
enum Inner {
    Optimal,
    IterationLimit,
    Infeasible,
}

/// How much of a solve's input is validated before it starts.
#[derive(Clone, Copy)]
enum Check<T> {
    /// The settings and the whole problem ([`QpProblem::validate`]): the public solves.
    Full,
    /// The problem without the symmetry pass ([`QpProblem::validate_mirrored`]): settings
    /// validated and `H` written symmetric by the caller, or a repeat of a validated solve.
    Mirrored,
    /// As `Mirrored`, with the caller's bound on every entry's magnitude
    /// ([`QpProblem::validate_bounded`]): the formulations' reduced QPs.
    Bounded(T),
}

impl<T> Check<T> {
    /// The check for a second solve of the same problem: the settings and the symmetry of
    /// `H` held the first time.
    fn repeat(self) -> Self {
        match self {
            Check::Full => Check::Mirrored,
            other => other,
        }
    }
}

/// Dual active-set QP solver with capacity `N` variables and `M` general rows.
///
/// Holds only workspace and the last working set (for warm starts); the problem is passed to
/// each solve. Nothing is allocated, every loop is bounded by `n`, `m`,
/// `Settings::max_iterations` or `Settings::max_prox_rounds`.
#[derive(Clone, Debug)]
pub struct QpSolver<T: Real, const N: usize, const M: usize> {
    n: usize,
    m: usize,
    /// Current iterate.
    x: SVector<T, N>,
    /// Effective linear term: `f`, or in proximal mode the gradient `H x_k + f` at the centre.
    feff: SVector<T, N>,
    /// Centre of the proximal round (`x_k`), zero in strictly convex mode: the iterate is
    /// formed as a correction of the centre ([`QpSolver::equality_point`]), so round-off does
    /// not scale with `1/rho`.
    base: SVector<T, N>,
    /// `base` is zero (strictly convex mode): `N_A' base` needs no products.
    base_zero: bool,
    y_bounds: SVector<T, N>,
    y_rows: SVector<T, M>,
    /// Where `y_bounds`, `y_rows` may be non-zero (every other entry is zero): a bound `j`
    /// as `j`, a row `i` as `N + i`, independent of the sizes of the solve that wrote it.
    /// At most one entry per working-set member, so `N` of them.
    y_set: [u32; N],
    y_len: usize,
    /// `J = L^{-T} Q` (formed only once a constraint needs it: `j_pending`).
    j: SMatrix<T, N, N>,
    /// Upper-triangular `R` of the working set (leading `q x q`); while `j_pending`, the
    /// Cholesky factor `U = L'` of the last factorisation.
    r: SMatrix<T, N, N>,
    /// `J` is not formed yet from the factor `U` in `r` (the working set is empty): the
    /// unconstrained minimiser is two triangular solves with `U`, and most control-loop QPs
    /// end there, with no constraint ever entering. [`QpSolver::ensure_j`] forms `J` before
    /// the first use.
    j_pending: bool,
    /// Multipliers of the working set, in working-set order.
    u: SVector<T, N>,
    d: SVector<T, N>,
    z: SVector<T, N>,
    rv: SVector<T, N>,
    row_norm: SVector<T, M>,
    /// 1-norms of the rows: `||a||_1 ||x||_inf` bounds the size of the terms of `a'x`.
    /// Computed when a row is first needed in a solve (a candidate of the scan, `d` of a row
    /// about to enter the working set): negative until then (0 for a zero row).
    row_abs: SVector<T, M>,
    /// Floor of the proximal weight in this solve (`Settings::singular_tol` times the
    /// curvature scale).
    rho_min: T,
    /// The data's scale of `x` in this solve: the largest finite bound, and rows' sides over
    /// their norms.
    xref: T,
    /// The constraint (`id`) whose sides set `xref`, and `xref` without it: the scale of `x`
    /// that constraint's own round-off is measured at ([`QpSolver::xref_without`]).
    xref_id: u32,
    xref_second: T,
    act: [ActiveConstraint; N],
    act_eq: [bool; N],
    q: usize,
    /// Per bound and per row: [`FREE`], [`MEMBER`] of the working set, or [`ASIDE`] (a zero
    /// row, or a constraint found redundant within `redundancy_tol` during this solve, which
    /// never enters the working set). One byte each, so the scan tests one.
    bound_state: [u8; N],
    row_state: [u8; M],
    /// Largest violation (constraint units) of a bound or row outside the working set and
    /// not set aside, at the `x` of the last complete scan ([`QpSolver::most_violated`]):
    /// at an optimum that scan is at the returned `x`, so the summary's `max_violation`
    /// needs only the other constraints' values, which the certificate computes anyway.
    scan_worst: T,
    /// `J` and `R` are the factors of `H` and of the working set `act[..q]` of the last
    /// solve, which ended optimal in strictly convex mode (no proximal rounds): what
    /// [`QpSolver::solve_update`] reuses. Cleared by every other outcome and whenever the
    /// working set is changed from outside.
    factor_kept: bool,
    info: SolveInfo<T>,
}

impl<T: Real, const N: usize, const M: usize> Default for QpSolver<T, N, M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const N: usize, const M: usize> QpSolver<T, N, M> {
    /// A solver with an empty working set (`const`: fit for a `static`).
    pub const fn new() -> Self {
        Self {
            n: 0,
            m: 0,
            x: zero_matrix(),
            feff: zero_matrix(),
            base: zero_matrix(),
            // Set before every use (`run_inner`); `false` so that the initial state is all
            // zero bits (see `InputErrorKind`).
            base_zero: false,
            y_bounds: zero_matrix(),
            y_rows: zero_matrix(),
            y_set: [0; N],
            y_len: 0,
            j: zero_matrix(),
            r: zero_matrix(),
            j_pending: false,
            u: zero_matrix(),
            d: zero_matrix(),
            z: zero_matrix(),
            rv: zero_matrix(),
            row_norm: zero_matrix(),
            row_abs: zero_matrix(),
            rho_min: T::ZERO,
            xref: T::ZERO,
            // Set at the start of every solve; 0, not a sentinel, for the all-zero initial
            // state.
            xref_id: 0,
            xref_second: T::ZERO,
            act: [ActiveConstraint {
                id: 0,
                upper: false,
            }; N],
            act_eq: [false; N],
            q: 0,
            bound_state: [FREE; N],
            row_state: [FREE; M],
            scan_worst: T::ZERO,
            factor_kept: false,
            info: SolveInfo {
                status: Status::Unsolved,
                iterations: 0,
                prox_rounds: 0,
                objective: T::ZERO,
                max_violation: T::ZERO,
                active: 0,
            },
        }
    }

    /// [`QpSolver::new`] as a constant (for arrays of solvers in `const` initialisers).
    pub const BLANK: Self = Self::new();

    /// Cold solve: starts from the unconstrained minimiser with an empty working set.
    pub fn solve(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> SolveInfo<T> {
        self.q = 0;
        self.run(p, s, Check::Full, false)
    }

    /// Warm solve: starts from the working set the previous solve ended with, or the one
    /// given to [`QpSolver::set_working_set`] since. Entries that do not fit the new problem
    /// (index out of range, side now unbounded, normal dependent on the entries before it)
    /// are skipped; members whose multiplier comes out negative are dropped (counted as
    /// iterations). With an empty stored set this is [`QpSolver::solve`]. For a semidefinite
    /// `H` the proximal rounds start from the last solution when the last solve was optimal
    /// (from zero otherwise: the last point of an unbounded or failed solve is no centre).
    pub fn solve_warm(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> SolveInfo<T> {
        self.run(p, s, Check::Full, false)
    }

    /// Warm solve for a problem whose `H` and `A` (and sizes) are those of the last solve,
    /// only `f` and the bounds changed (a control loop's or an MPC's next step, DAQP's
    /// `update` without its matrix flags): when the last solve ended [`Status::Optimal`]
    /// without proximal rounds, its factors `J = L^{-T} Q` and `R` of the final working set
    /// are kept, so the solve skips the Cholesky factorisation and the re-installation of
    /// the working set that [`QpSolver::solve_warm`] does (`O(n^3)` and `O(q n^2)`), and goes
    /// straight to the working set's point and multipliers for the new vectors.
    ///
    /// The promise is checked, not trusted: the problem is validated as by every solve, a
    /// member whose side became infinite or changed between equality and inequality, or
    /// other sizes, make this a [`QpSolver::solve_warm`]; and the answer passes the KKT
    /// certificate on the problem's actual data before it is called optimal. Any other
    /// outcome of the kept factors (a broken promise shows up as a failed certificate) is
    /// solved again by [`QpSolver::solve_warm`] within what is left of `max_iterations`,
    /// so the statuses mean what they mean for `solve_warm`. `SolveInfo::iterations` counts
    /// both attempts. What the certificate cannot see is convexity, which the factorisation
    /// establishes: an `H` changed into an indefinite one is not refactored, and a KKT point
    /// of it could be returned as optimal. A caller that may change `H` calls `solve_warm`.
    pub fn solve_update(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> SolveInfo<T> {
        self.run(p, s, Check::Full, true)
    }

    /// [`QpSolver::solve_warm`] (`warm`) or [`QpSolver::solve`] with settings the caller has
    /// validated already ([`Settings::validate`]) and an `H` it wrote symmetric (the
    /// formulations check their `WbcSettings` once per control step instead of once per level
    /// QP, and mirror `H`'s lower triangle): the problem's other checks run as
    /// [`QpProblem::validate_mirrored`]'s, its pass over the entries replaced by the caller's
    /// bound when that bound is within range.
    ///
    /// `entry_bound`: a bound the caller computed while writing the problem on the magnitude
    /// of every entry of `H`, `f` and `A` (NaN or infinite: none); within half of
    /// `max_abs_input` the entries' own pass is skipped ([`QpProblem::validate_bounded`]).
    pub(crate) fn solve_prevalidated(
        &mut self,
        p: &QpProblem<T, N, M>,
        s: &Settings<T>,
        warm: bool,
        entry_bound: T,
    ) -> SolveInfo<T> {
        if !warm {
            self.q = 0;
        }
        self.run(p, s, Check::Bounded(entry_bound), false)
    }

    /// The solution of the last solve (length `n`); see [`Status`] for its guarantees.
    pub fn solution(&self) -> &[T] {
        &self.x.as_slice()[..self.n.min(N)]
    }

    /// Multipliers of the simple bounds (length `n`): with these `y_b` and the `y_r` of
    /// [`QpSolver::row_multipliers`], `H x + f + A' y_r + y_b = 0` at an optimum; positive at
    /// an active upper side, negative at an active lower side, zero when inactive.
    pub fn bound_multipliers(&self) -> &[T] {
        &self.y_bounds.as_slice()[..self.n.min(N)]
    }

    /// Multipliers of the general rows (length `m`), same sign convention.
    pub fn row_multipliers(&self) -> &[T] {
        &self.y_rows.as_slice()[..self.m.min(M)]
    }

    /// Summary of the last solve.
    pub fn info(&self) -> SolveInfo<T> {
        self.info
    }

    /// The working set the last solve ended with, or the seed given to
    /// [`QpSolver::set_working_set`] since (the warm start of the next `solve_warm`).
    pub fn working_set(&self) -> &[ActiveConstraint] {
        &self.act[..self.q.min(N)]
    }

    /// Empties the stored working set, so the next `solve_warm` is a cold solve.
    pub fn clear_working_set(&mut self) {
        self.q = 0;
        self.factor_kept = false;
    }

    /// Seeds the working set of the next [`QpSolver::solve_warm`] on `p` (as DAQP's `sense`
    /// flags do): `ws` lists constraints believed active at the solution, in any order, each
    /// with the side that is active (`upper` is ignored for an equality). The warm solve then
    /// installs them as it installs the previous solve's working set: it skips entries that
    /// do not fit (a side that is unbounded, a normal dependent on the entries before it, a
    /// second entry for the same constraint, entries beyond the `n`-th independent one) and
    /// drops members whose multiplier comes out negative, so any seed reaches the optimum;
    /// the optimal working set reaches it with no iteration.
    ///
    /// Errors, leaving the stored working set unchanged: an `id` outside `0..n + m`
    /// (`"working_set"` at the entry's index, [`InputErrorKind::Length`]) and more entries
    /// than the capacity `N` (`"working_set"` at the length, [`InputErrorKind::Capacity`]).
    /// The seed is for `p`'s sizes: a warm solve of a problem of other sizes starts cold.
    /// (Until that solve the stored set may hold more than `n` entries.)
    pub fn set_working_set(
        &mut self,
        p: &QpProblem<T, N, M>,
        ws: &[ActiveConstraint],
    ) -> Result<(), InputError> {
        if ws.len() > N {
            return Err(InputError::new(
                "working_set",
                ws.len(),
                InputErrorKind::Capacity,
            ));
        }
        let (n, m) = (p.n().min(N), p.m().min(M));
        if let Some(k) = ws.iter().position(|c| c.id as usize >= n + m) {
            return Err(InputError::new("working_set", k, InputErrorKind::Length));
        }
        for (dst, c) in self.act.iter_mut().zip(ws) {
            *dst = *c;
        }
        self.q = ws.len();
        self.factor_kept = false;
        self.n = n;
        self.m = m;
        Ok(())
    }

    /// Records `z` as the optimum of an `n = z.len()` by `m` QP that the caller solved in
    /// closed form and checked (the formulations' direct solves, `Reduced::conclude`):
    /// stationary within `kkt_tol` with the multipliers `mult` (each `>= 0`) of the
    /// constraints `held` at their sides, inside every other interval. The working set is
    /// then `held` and the multipliers those, as a solve ending there would have left them;
    /// `info` says `Optimal`, no iterations, the given objective and largest violation (of
    /// the held constraints, the others having none). Returns `false`, changing nothing,
    /// when `z`, `m` or `held` exceed the capacity, `mult` is not as long as `held`, or an
    /// `id` is outside `0..n + m`.
    pub(crate) fn set_direct(
        &mut self,
        z: &[T],
        m: usize,
        objective: T,
        held: &[ActiveConstraint],
        mult: &[T],
        max_violation: T,
    ) -> bool {
        let n = z.len();
        if n > N
            || m > M
            || held.len() > n
            || mult.len() != held.len()
            || held.iter().any(|c| c.id as usize >= n + m)
        {
            return false;
        }
        for (i, x) in self.x.iter_mut().enumerate() {
            *x = z.get(i).copied().unwrap_or(T::zero());
        }
        self.clear_multipliers();
        self.n = n;
        self.m = m;
        for (k, (c, &y)) in held.iter().zip(mult).enumerate() {
            if let (Some(a), Some(u), Some(e)) = (
                self.act.get_mut(k),
                self.u.get_mut(k),
                self.act_eq.get_mut(k),
            ) {
                *a = *c;
                *u = y;
                *e = false;
            }
        }
        self.q = held.len();
        self.set_multipliers();
        self.factor_kept = false;
        self.info = SolveInfo {
            status: Status::Optimal,
            iterations: 0,
            prox_rounds: 0,
            objective,
            max_violation,
            active: held.len() as u32,
        };
        true
    }

    // ----------------------------------------------------------------------------------------

    /// `(n, m, q)`, clamped to the capacities they never exceed (`n <= N`, `m <= M`,
    /// `q <= n <= N`): the clamps change nothing, they let the optimiser prove that indices
    /// bounded by these sizes are in range (no bounds-check panics on the solve path).
    #[inline(always)]
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n.min(N), self.m.min(M), self.q.min(N))
    }

    /// One solve; `keep` reuses the last solve's factors when they are kept
    /// ([`QpSolver::solve_update`]).
    fn run(
        &mut self,
        p: &QpProblem<T, N, M>,
        s: &Settings<T>,
        check: Check<T>,
        keep: bool,
    ) -> SolveInfo<T> {
        let kept = keep && self.factor_kept;
        self.factor_kept = false;
        let (status, mut spent, mut rounds) = self.run_inner(p, s, check, false, kept);
        self.certify(p, s, status, spent, rounds);
        // Working-set changes of a kept-factor attempt that was not certified optimal.
        let mut before = 0u32;
        if kept && !matches!(self.info.status, Status::Optimal) {
            // H or A changed after all, or the new vectors make the problem infeasible or
            // hard: solve as solve_warm does, from the working set that attempt ended with
            // (with its own `max_iterations`: at most twice that in all, both counted).
            before = spent;
            let (status, again, r) = self.run_inner(p, s, check, false, false);
            (spent, rounds) = (again, r);
            self.certify(p, s, status, before.saturating_add(spent), rounds);
        }
        let mut proximal = false;
        if matches!(self.info.status, Status::Inaccurate) && rounds == 0 && spent < s.max_iterations
        {
            // The factor of a nearly singular H (an f32-rounded rank-deficient one) passed its
            // pivot test but gave an inaccurate point: solve again with proximal rounds, which
            // need no inverse of H, within what is left of `max_iterations`.
            proximal = true;
            let rest = Settings {
                max_iterations: s.max_iterations - spent,
                ..*s
            };
            let (status, more, rounds) = self.run_inner(p, &rest, check.repeat(), true, false);
            self.certify(p, s, status, before.saturating_add(spent + more), rounds);
        }
        // What solve_update may reuse: the factors of H and of the final working set, from a
        // strictly convex solve that the certificate called optimal.
        self.factor_kept = !proximal && rounds == 0 && matches!(self.info.status, Status::Optimal);
        self.info
    }

    /// [`QpSolver::finish`], for an optimal status after the certificate of
    /// [`Settings::kkt_tol`]: a point that fails it (after its multipliers were recomputed
    /// from the gradient) is [`Status::Inaccurate`]. The certificate's pass over the data
    /// also gives the summary (objective and largest violation).
    fn certify(
        &mut self,
        p: &QpProblem<T, N, M>,
        s: &Settings<T>,
        status: Status,
        iterations: u32,
        rounds: u32,
    ) {
        if !matches!(status, Status::Optimal) {
            self.finish(p, status, iterations, rounds, None);
            return;
        }
        self.set_multipliers();
        let mut summary = self.kkt_holds(p, s);
        // Multipliers carry the round-off of the unconstrained minimiser they were formed
        // from; recomputed from the gradient at x they may hold.
        if summary.is_none() && self.refine_multipliers(p) {
            self.set_multipliers();
            summary = self.kkt_holds(p, s);
        }
        match summary {
            Some(sm) => self.finish(p, Status::Optimal, iterations, rounds, Some(sm)),
            None => self.finish(p, Status::Inaccurate, iterations, rounds, None),
        }
    }

    /// The certificate of [`Settings::kkt_tol`] at the returned point and multipliers:
    /// stationarity relative to the size of its terms, every bound and row within
    /// `primal_tol` of its terms (the ones set aside as redundant included), and the signs of
    /// the multipliers (each non-zero one at an active side of its own constraint). When it
    /// holds, `Some((objective, largest violation))` at `x`: the violation of the members and
    /// of the constraints set aside from this pass, of the others from the last scan
    /// (`scan_worst`, at this `x`).
    fn kkt_holds(&self, p: &QpProblem<T, N, M>, s: &Settings<T>) -> Option<(T, T)> {
        let (n, m, _) = self.sizes();
        let x = &self.x.as_slice()[..n];
        let (yb, yr) = (&self.y_bounds, &self.y_rows);
        // The quick residual's lower bound of the size of the terms (`|sum| <= sum |.|`):
        // passing against it passes the test against the exact size, which decides otherwise.
        let (res, lower, objective) = self.stationarity_quick(p);
        if !(res <= s.kkt_tol * lower) {
            let (res, size, _) = self.stationarity(p);
            if !(res <= s.kkt_tol * size) {
                return None;
            }
        }
        let mut worst = self.scan_worst;
        // Primal feasibility; a multiplier only at its own active side (complementarity).
        // A working-set member is held as an equality (`x` solves the members' equations, then
        // is refined): its residual is round-off, `n eps` times the larger of its own terms
        // `sum_j |a_j x_j|` and `||a||_1 xref` (a row at 0 whose variables are all 0 comes out
        // as `1e-78`, or as `8e-29` at an x of `1e-27` in a problem with bounds of `160`,
        // which no relative test can tell from a violation). Not `||a||_1 ||x||_inf`: in f32
        // an undetected dependent step left `x_4 = -1.4e9` on a variable in no row, and that
        // scale excused a violation of `2.0` of a member whose terms are `2.1`. Not the
        // unconstrained minimiser's scale either: a huge one would excuse anything.
        // Constraints outside the working set get no floor.
        let noise = noise_of::<T>(n);
        let others = self.others_scale();
        let side_ok = |v: T, lo: T, hi: T, terms: T, l1: T, floor: T, y: T, id: usize| {
            let xw = self.xref_without(id);
            let sides = sides_of(lo, hi);
            let tl = viol_tol(s, n, lo, sides, v, terms, l1, self.xref, xw) + floor;
            let th = viol_tol(s, n, hi, sides, v, terms, l1, self.xref, xw) + floor;
            let (ok_lo, ok_hi) = (lo - v <= tl, v - hi <= th);
            let (at_lo, at_hi) = (v - lo <= tl, hi - v <= th);
            let sign_ok = y == T::zero() || (y > T::zero() && at_hi) || (y < T::zero() && at_lo);
            ok_lo && ok_hi && sign_ok
        };
        // A constraint set aside as redundant holds to the tolerance that set it aside
        // ([`Settings::redundancy_tol`] of its sides, and their round-off at the data's scale).
        // The others the last scan of the iteration checked at this very `x`, with the same
        // tolerance ([`QpSolver::most_violated`] found none violated): not repeated.
        for jx in 0..n {
            // (`get`: at opt-level "s" the optimiser does not carry `jx < N` to this array.)
            let Some(&state) = self.bound_state.get(jx) else {
                continue;
            };
            // A member's floor at the scale of the others' data first; its own side, looked
            // up only if that fails, may raise it (every test is monotone in the floor).
            let floor = match state {
                MEMBER => noise * self.x[jx].abs().larger(others),
                ASIDE => self.aside_tol(s, n, jx, p.lb[jx], p.ub[jx], self.x[jx]),
                _ => continue,
            };
            let (xj, lo, hi, y) = (self.x[jx], p.lb[jx], p.ub[jx], yb[jx]);
            worst = worst.larger(lo - xj).larger(xj - hi);
            // A member refined onto its side holds it exactly (`refine` sets it): feasible
            // (`lo <= hi`) with zero violation, its multiplier at that side.
            let exact = (xj == hi && y >= T::zero()) || (xj == lo && y <= T::zero());
            let holds = (state == MEMBER && exact)
                || side_ok(xj, lo, hi, xj.abs(), T::one(), floor, y, jx)
                || (state == MEMBER && {
                    let floor = noise * xj.abs().larger(self.member_scale(p, jx, y));
                    side_ok(xj, lo, hi, xj.abs(), T::one(), floor, y, jx)
                });
            if !holds {
                return None;
            }
        }
        for i in 0..m {
            let state = self.row_state[i];
            if state == FREE {
                continue;
            }
            let a = col(&p.at, i, n);
            let v = dot_cap::<T, N>(a, x);
            // (`state` is MEMBER or ASIDE here.) A member's floor at the others' scale first;
            // its own side and terms, looked up only if that fails, may raise it (every test
            // is monotone in the floor).
            let floor = if state == MEMBER {
                noise * self.row_abs[i] * others
            } else {
                self.aside_tol(s, n, n + i, p.bl[i], p.bu[i], v)
            };
            // A member at its multiplier's side within `primal_tol` of that side plus the
            // floor, and inside the other, passes every test below (each tolerance is at least
            // that much); `|a'x|` is at most the size of the terms: holding with it, the side
            // holds with them (every test is monotone in the tolerance); otherwise they decide.
            let (lo, hi, l1, y) = (p.bl[i], p.bu[i], self.row_abs[i], yr[i]);
            worst = worst.larger(lo - v).larger(v - hi);
            let near = |b: T| (v - b).abs() <= s.primal_tol * b.abs() + floor;
            let quick = state == MEMBER
                && if y > T::zero() {
                    near(hi) && lo <= v
                } else if y < T::zero() {
                    near(lo) && v <= hi
                } else {
                    lo <= v && v <= hi
                };
            if quick || side_ok(v, lo, hi, v.abs(), l1, floor, y, n + i) {
                continue;
            }
            let terms = abs_dot(a, x);
            let floor = if state == MEMBER {
                let own = self.row_abs[i] * self.member_scale(p, n + i, y);
                floor.larger(noise * terms.larger(own))
            } else {
                floor
            };
            if !side_ok(v, lo, hi, terms, l1, floor, y, n + i) {
                return None;
            }
        }
        Some((objective, worst))
    }

    /// The multipliers of bounds and rows from the working set's `u`.
    fn set_multipliers(&mut self) {
        let (n, _, q) = self.sizes();
        self.clear_multipliers();
        for k in 0..q {
            let a = self.act[k];
            let y = if a.upper { self.u[k] } else { -self.u[k] };
            let id = a.id as usize;
            let at = if id < n {
                self.y_bounds.get_mut(id).map(|v| (v, id))
            } else {
                self.y_rows.get_mut(id - n).map(|v| (v, N + id - n))
            };
            if let (Some((v, key)), Some(slot)) = (at, self.y_set.get_mut(self.y_len)) {
                *v = y;
                *slot = key as u32;
                self.y_len += 1;
            }
        }
    }

    /// Every multiplier back to zero: only the entries `y_set` lists can be non-zero, so
    /// `O(q)` instead of `O(n + m)`.
    fn clear_multipliers(&mut self) {
        for &key in &self.y_set[..self.y_len.min(N)] {
            let key = key as usize;
            let v = if key < N {
                self.y_bounds.get_mut(key)
            } else {
                self.y_rows.get_mut(key - N)
            };
            if let Some(v) = v {
                *v = T::zero();
            }
        }
        self.y_len = 0;
    }

    /// Zeroes the output on refusal, checks finiteness, fills multipliers and the summary
    /// (`summary`: the objective and largest violation at `x` when the caller has them).
    fn finish(
        &mut self,
        p: &QpProblem<T, N, M>,
        mut status: Status,
        iterations: u32,
        prox_rounds: u32,
        summary: Option<(T, T)>,
    ) {
        let (n, _, q) = self.sizes();
        let finite = (0..n).all(|i| self.x[i].finite()) && (0..q).all(|k| self.u[k].finite());
        if !finite && !status.is_refused() {
            status = Status::NumericalFailure;
        }
        let zeroed = matches!(
            status,
            Status::InvalidInput(_) | Status::CapacityExceeded(_) | Status::NumericalFailure
        );
        if zeroed {
            self.clear_multipliers();
            self.x.fill(T::zero());
            self.q = 0;
        } else if summary.is_none() {
            self.set_multipliers();
        }
        let (objective, max_violation) = match summary {
            _ if zeroed => (T::zero(), T::zero()),
            Some(sm) => sm,
            None => {
                let xs = &self.x.as_slice()[..n];
                (p.objective(xs), p.max_violation(xs))
            }
        };
        // Huge but finite inputs can still overflow the summary: report, never propagate.
        let (objective, max_violation, status) = if objective.finite() && max_violation.finite() {
            (objective, max_violation, status)
        } else {
            self.x.fill(T::zero());
            self.q = 0;
            (T::zero(), T::zero(), Status::NumericalFailure)
        };
        self.info = SolveInfo {
            status,
            iterations,
            prox_rounds,
            objective,
            max_violation,
            active: self.q as u32,
        };
    }

    /// The solve; `check` says how much of the input is validated first ([`Check`]). `kept`: `J`, `R` and the working
    /// set are the last solve's and `H`, `A` are said to be unchanged
    /// ([`QpSolver::solve_update`]): no factorisation, no re-installation, when every member
    /// still fits.
    fn run_inner(
        &mut self,
        p: &QpProblem<T, N, M>,
        s: &Settings<T>,
        check: Check<T>,
        proximal: bool,
        kept: bool,
    ) -> (Status, u32, u32) {
        // `n <= N`, `m <= M` (QpProblem::reset); clamped so that the compiler sees it.
        let (n, m) = (p.n().min(N), p.m().min(M));
        // Keep the previous working set for a warm start only if it was for the same sizes.
        if n != self.n || m != self.m {
            self.q = 0;
        }
        let mut kept = kept && !proximal && n == self.n && m == self.m;
        let warm_len = self.q.min(N);
        let prev_x = self.x;
        // A proximal warm start is centred at the previous solution only when it was one.
        let prev_optimal = matches!(self.info.status, Status::Optimal);
        self.n = n;
        self.m = m;
        let valid = match check {
            Check::Full => s.validate().and_then(|()| p.validate(s)),
            Check::Mirrored => p.validate_mirrored(s),
            Check::Bounded(bound) => p.validate_bounded(s, bound),
        };
        if let Err(e) = valid {
            self.q = 0;
            return (e.into(), 0, 0);
        }

        // Row norms (2-norm: the unit of a row's violation; 1-norm: a cheap bound on the size
        // of the terms of `a'x`). A zero row is either always satisfied or infeasible.
        let mut xref = T::zero();
        // The constraint that set `xref` and the largest of the others' scales.
        let (mut xref_id, mut second) = (usize::MAX, T::zero());
        let mut offer = |v: T, id: usize, xref: &mut T| {
            if v > *xref {
                second = *xref;
                *xref = v;
                xref_id = id;
            } else {
                second = second.larger(v);
            }
        };
        // The first equality row (`m`: none).
        let mut first_eq = m;
        for i in 0..m {
            if first_eq == m && p.bl[i] == p.bu[i] {
                first_eq = i;
            }
            let a = col(&p.at, i, n);
            let nrm2 = a.iter().fold(T::zero(), |s2, &v| s2 + v * v);
            // A non-zero row so small that its squares lose precision (or vanish: `1e-300` in
            // f64) would be taken for a zero row and its sides ignored: refused, as entries
            // too large to square are ([`InputErrorKind::TooSmall`]).
            if nrm2 < T::MIN_POSITIVE / T::EPSILON {
                if let Some(j) = a.iter().position(|&v| v != T::zero()) {
                    self.q = 0;
                    let e = InputError::new("A", i * n + j, InputErrorKind::TooSmall);
                    return (e.into(), 0, 0);
                }
            }
            let nrm = nrm2.root();
            self.row_norm[i] = nrm;
            self.row_abs[i] = if nrm == T::zero() {
                T::zero()
            } else {
                -T::one()
            };
            self.row_state[i] = if nrm == T::zero() { ASIDE } else { FREE };
            if nrm == T::zero() {
                if p.bl[i] > T::zero() || p.bu[i] < T::zero() {
                    self.q = 0;
                    self.x.fill(T::zero());
                    return (Status::Infeasible, 0, 0);
                }
            } else {
                offer(sides_of(p.bl[i], p.bu[i]) / nrm, n + i, &mut xref);
            }
        }
        // `xref`: the data's own scale of `x` (finite bounds, and rows' sides over their norms),
        // but never beyond the box when every variable has both bounds: no feasible `x` lies
        // outside it (a row `1e-300 x in [0, 1.94]` would otherwise set a scale of `2e300`
        // next to `x in [-6.9, 0]`, and excuse its own violation at `x = -6.9`).
        let mut boxed = T::zero();
        for jx in 0..n {
            let (lo, hi) = (p.lb[jx], p.ub[jx]);
            offer(sides_of(lo, hi), jx, &mut xref);
            boxed = if lo.finite() && hi.finite() {
                boxed.larger(lo.abs()).larger(hi.abs())
            } else {
                T::INFINITY
            };
        }
        xref = xref.smaller(boxed);

        self.xref = xref;
        self.xref_id = xref_id as u32;
        self.xref_second = second.smaller(boxed);
        // The kept factors hold only while every member still fits: a side that became
        // infinite, an equality that is one no longer (or the reverse), a row that became
        // zero make this an ordinary warm start.
        if kept {
            let (_, _, q) = self.sizes();
            for k in 0..q {
                let c = self.act[k];
                let id = c.id as usize;
                let fits = id < n + m
                    && side(p, n, c).1.finite()
                    && is_equality(p, n, c) == self.act_eq[k]
                    && (id < n || self.row_state.get(id - n) == Some(&FREE));
                if !fits {
                    kept = false;
                }
            }
        }
        // Factorise H, each pivot against its own diagonal entry; a singular H switches to
        // proximal rounds with H + rho I.
        let neg = s.singular_tol.root();
        let mut rho = T::zero();
        let first = if proximal {
            Factor::Singular
        } else if kept {
            // J = L^{-T} Q of the last solve, for this H.
            Factor::Ok
        } else {
            self.factor(p, rho, s.singular_tol, neg)
        };
        match first {
            Factor::Ok => {}
            // A clearly negative pivot of a semidefinite H can be round-off (rank-deficient H
            // in f32): H counts as convex when H + rho I factors, and is refused otherwise.
            Factor::Indefinite | Factor::Singular => {
                let (mut hmax, mut fmax) = (T::zero(), T::zero());
                for i in 0..n {
                    hmax = hmax.larger(at(&p.h, i, i));
                    fmax = fmax.larger(p.f[i].abs());
                }
                // The curvature scale: H's largest diagonal entry, or for H = 0 the slope of
                // the objective over the data's scale of x.
                let curv = if hmax > T::zero() {
                    hmax
                } else if fmax > T::zero() {
                    fmax / if xref > T::zero() { xref } else { T::one() }
                } else {
                    T::one()
                };
                rho = s.prox_rho * curv;
                // Data with no finite non-zero side (a cone: every side 0 or infinite) have no
                // scale of x; the proximal rounds' own, the first step's `|f| / rho`, is the
                // scale their round-off is of (an f32 LP `min 2.25 x, -0.155 x <= 0` ends at
                // `x = 1e-13`, which no relative test at a scale of 0 can accept).
                if xref == T::zero() && fmax > T::zero() {
                    self.xref = fmax / rho;
                }
                // The floor of the adaptive weight: `singular_tol`, and for H != 0 far above
                // the round-off of H's eigenvalues (`n eps max H_ii`, which make a rounded
                // semidefinite H indefinite by that much).
                let floor = if hmax > T::zero() {
                    s.singular_tol.larger(T::c(100.0) * noise_of::<T>(n))
                } else {
                    s.singular_tol
                };
                self.rho_min = (floor * curv).smaller(rho);
                match self.factor(p, rho, T::zero(), neg) {
                    Factor::Ok => {}
                    _ => {
                        self.q = 0;
                        return (not_convex(), 0, 0);
                    }
                }
            }
        }

        // Install the warm-start working set (no iterations counted), then make it dual
        // feasible.
        // (Conditional stores: a call to the target's `memset` costs more at these sizes.)
        for st in &mut self.bound_state[..n] {
            if *st != FREE {
                *st = FREE;
            }
        }
        if kept {
            // J and R are the factors of `act[..q]` already: mark the members, and give each
            // member row the 1-norm the certificate's tests use (`compute_d` sets it for the
            // rows it installs).
            for k in 0..warm_len {
                let c = self.act[k];
                self.set_member(c, true);
                let id = c.id as usize;
                if id >= n && id - n < m {
                    self.row_abs[id - n] = abs_sum(col(&p.at, id - n, n));
                }
            }
        } else {
            // In place: entry `k` is read before anything is written to `act[q]`, `q <= k`.
            self.q = 0;
            for k in 0..warm_len {
                let c = self.act[k];
                let _ = self.try_install(p, s.dependency_tol, c);
            }
        }
        // The equalities every solution satisfies, before the first scan (each would
        // otherwise cost a scan of every constraint and a step); a nearly dependent one is left
        // to the iteration ([`Settings::install_tol`]). Each one installed is a working-set
        // change and counts against `max_iterations`, as it would in the iteration.
        let mut iterations = 0u32;
        for i in first_eq..m {
            if p.bl[i] == p.bu[i] && iterations < s.max_iterations {
                let c = ActiveConstraint {
                    id: (n + i) as u32,
                    upper: false,
                };
                if self.try_install(p, s.install_tol, c) {
                    iterations += 1;
                }
            }
        }
        if rho == T::zero() {
            self.feff.copy_from(&p.f);
            self.base.fill(T::zero());
            self.base_zero = true;
            let st = self.solve_strict(p, s, &mut iterations);
            return (st, iterations, 0);
        }

        // Proximal-point rounds.
        let mut xk: SVector<T, N> = if warm_len > 0 && prev_optimal {
            prev_x
        } else {
            SVector::zeros()
        };
        let mut prev_step: SVector<T, N> = SVector::zeros();
        let mut prev_res = T::INFINITY;
        let mut xdiv = xref;
        let mut rounds = 0u32;
        loop {
            rounds += 1;
            // Round k minimises 1/2 x'(H + rho I)x + (f - rho x_k)'x; its unconstrained
            // minimiser is x_k - (H + rho I)^-1 (H x_k + f).
            for i in 0..n {
                self.feff[i] = p.f[i] + dot_cap::<T, N>(col(&p.h, i, n), &xk.as_slice()[..n]);
            }
            self.base.copy_from(&xk);
            self.base_zero = false;
            let st = self.solve_strict(p, s, &mut iterations);
            if !matches!(st, Status::Optimal) {
                return (st, iterations, rounds);
            }
            let mut step: SVector<T, N> = SVector::zeros();
            let (mut dmax, mut xmax) = (T::zero(), T::zero());
            for i in 0..n {
                step[i] = self.x[i] - xk[i];
                dmax = dmax.larger(step[i].abs());
                xmax = xmax.larger(self.x[i].abs());
            }
            // The original problem's stationarity residual, on the data: `rho |step|` in exact
            // arithmetic (the round's KKT conditions: H x + f - N u = -rho (x - x_k)), and
            // also what round-off left; the next round, centred at x, corrects the latter.
            // A residual that stalls (not halved by a round) within `kkt_tol` is round-off of
            // the working set's solve (a Klee-Minty cube's `2^n` multipliers leave `1e-11`).
            let (mut res, size, _) = self.stationarity(p);
            if res > s.prox_tol * size && self.refine_multipliers(p) {
                res = self.stationarity(p).0;
            }
            let stalled = res > T::c(0.5) * prev_res && res <= s.kkt_tol * size;
            if res <= s.prox_tol * size || stalled {
                return (Status::Optimal, iterations, rounds);
            }
            if rounds == 1 {
                xdiv = xdiv.larger(xmax);
            }
            if xmax > s.divergence_limit * xdiv {
                return (Status::Unbounded, iterations, rounds);
            }
            if rounds >= s.max_prox_rounds {
                return (Status::IterationLimit, iterations, rounds);
            }
            xk.copy_from(&self.x);
            // Too slow a contraction: a smaller weight (a refactorisation, the working set
            // kept). A step is only comparable with steps of the same weight.
            if res > T::c(0.5) * prev_res && rho > self.rho_min {
                let next = (rho * T::c(0.1)).larger(self.rho_min);
                if self.refactor(p, s, next) {
                    rho = next;
                    prev_res = T::INFINITY;
                    prev_step.fill(T::zero());
                    continue;
                }
                // H + next I did not factor (round-off of a semidefinite H): keep rho.
                self.rho_min = rho;
                if !self.refactor(p, s, rho) {
                    return (Status::NumericalFailure, iterations, rounds);
                }
            }
            prev_res = res;
            // A repeated step is a ray of the proximal map: follow it to the first constraint
            // it meets, or certify unboundedness when nothing blocks it.
            // (Steps are differences of iterates: their round-off, `n eps ||x||_inf`, is no
            // difference; a step within a few times that is noise, not a direction.)
            let noise = noise_of::<T>(n) * xmax;
            let mut same = dmax > T::c(16.0) * noise;
            for i in 0..n {
                if (step[i] - prev_step[i]).abs() > s.ray_step_tol * dmax + noise {
                    same = false;
                }
            }
            if same {
                match self.ray_length(p, s, &step) {
                    None => return (Status::Unbounded, iterations, rounds),
                    Some(t) if t > T::one() => {
                        for i in 0..n {
                            xk[i] += (t - T::one()) * step[i];
                        }
                    }
                    Some(_) => {}
                }
            }
            prev_step = step;
        }
    }

    /// Factorises `H + rho I` afresh and reinstalls the working set on it (the members that
    /// stay independent, multipliers recomputed by the next round); `false` when it does not
    /// factor.
    fn refactor(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>, rho: T) -> bool {
        let (n, m, q) = self.sizes();
        let neg = s.singular_tol.root();
        if !matches!(self.factor(p, rho, T::zero(), neg), Factor::Ok) {
            self.q = 0;
            self.clear_members(n, m);
            return false;
        }
        // In place, as in `run_inner`: entry `k` is read before `act[q]`, `q <= k`, is written.
        self.q = 0;
        self.clear_members(n, m);
        for k in 0..q {
            let c = self.act[k];
            let _ = self.try_install(p, s.dependency_tol, c);
        }
        true
    }

    /// How far `x + t d` can go before a constraint is violated (every bound and row, the
    /// working set's included); `None` when no constraint blocks the ray, the objective
    /// decreases along it and it has zero curvature, i.e. the problem is unbounded below.
    fn ray_length(&self, p: &QpProblem<T, N, M>, s: &Settings<T>, d: &SVector<T, N>) -> Option<T> {
        let (n, m, _) = self.sizes();
        let mut dn = T::zero();
        for i in 0..n {
            dn = dn.larger(d[i].abs());
        }
        if dn == T::zero() {
            return Some(T::zero());
        }
        // `d` is a difference of iterates: slopes within its round-off, `2 n eps ||x||_inf`
        // per unit of `||a||_1`, are parallel too (the caller takes only steps far above it
        // for a ray).
        let xinf = (0..n).fold(T::zero(), |a, i| a.larger(self.x[i].abs()));
        let noise = T::c(2.0) * noise_of::<T>(n) * xinf;
        let mut t = T::INFINITY;
        let mut consider = |val: T, slope: T, lo: T, hi: T| {
            if slope > T::zero() && hi.finite() {
                t = t.smaller(((hi - val) / slope).larger(T::zero()));
            } else if slope < T::zero() && lo.finite() {
                t = t.smaller(((lo - val) / slope).larger(T::zero()));
            }
        };
        for jx in 0..n {
            if d[jx].abs() > s.ray_slope_tol * dn + noise {
                consider(self.x[jx], d[jx], p.lb[jx], p.ub[jx]);
            }
        }
        for i in 0..m {
            if self.row_norm[i] == T::zero() {
                continue;
            }
            let a = col(&p.at, i, n);
            let (mut ad, mut ax) = (T::zero(), T::zero());
            for ((&ak, &dk), &xk) in a.iter().zip(d.as_slice()).zip(self.x.as_slice()) {
                ad += ak * dk;
                ax += ak * xk;
            }
            let l1 = if self.row_abs[i] < T::zero() {
                abs_sum(a)
            } else {
                self.row_abs[i]
            };
            if ad.abs() > s.ray_slope_tol * dn * self.row_norm[i] + noise * l1 {
                consider(ax, ad, p.bl[i], p.bu[i]);
            }
        }
        if t.finite() {
            return Some(t);
        }
        // Unblocked ray: unbounded when it is a descent direction of zero curvature, measured
        // against H's own diagonal along d (scale-free; exactly zero for an LP).
        let (mut dhd, mut diag, mut gd) = (T::zero(), T::zero(), T::zero());
        for i in 0..n {
            let hd = dot_cap::<T, N>(col(&p.h, i, n), &d.as_slice()[..n]);
            let hx = dot_cap::<T, N>(col(&p.h, i, n), &self.x.as_slice()[..n]);
            dhd += d[i] * hd;
            diag += at(&p.h, i, i) * d[i] * d[i];
            gd += (hx + p.f[i]) * d[i];
        }
        if dhd <= s.singular_tol.root() * diag && gd < T::zero() {
            None
        } else {
            Some(s.ray_extrapolation)
        }
    }

    /// Runs the dual active-set loop for the strictly convex QP with the current factor and
    /// `feff`, from the installed working set.
    fn solve_strict(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>, it: &mut u32) -> Status {
        self.equality_point(p);
        if !self.restore_dual(p, s, it) {
            return Status::IterationLimit;
        }
        match self.dual_loop(p, s, it) {
            Inner::Optimal => Status::Optimal,
            Inner::IterationLimit => Status::IterationLimit,
            Inner::Infeasible => Status::Infeasible,
        }
    }

    /// From the point [`QpSolver::equality_point`] computed: drops working-set members with
    /// negative multipliers (counted as iterations) until dual feasible; `false` when
    /// `max_iterations` runs out first.
    fn restore_dual(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>, it: &mut u32) -> bool {
        loop {
            let mut worst = T::zero();
            let mut l = usize::MAX;
            let (_, _, q) = self.sizes();
            for k in 0..q {
                if !self.act_eq[k] && self.u[k] < worst {
                    worst = self.u[k];
                    l = k;
                }
            }
            if l == usize::MAX {
                return true;
            }
            if *it >= s.max_iterations {
                return false;
            }
            self.drop_constraint(l);
            *it += 1;
            self.equality_point(p);
        }
    }

    /// The minimiser with the working set held as equalities, and its multipliers. With
    /// `t = J' feff` and `R' v = b_A - N_A' base`: `x = base + J_1 v - J_2 t_2` and
    /// `u = R^{-1} (v + t_1)`. This is `x0 + J_1 R^{-T} (b_A - N_A' x0)` for the unconstrained
    /// minimiser `x0 = base - J t`, without forming `x0`: its part `J_1 t_1` along the
    /// members' normals cancels exactly, so a huge `x0` (`|f| = 1e43` over `|H| = 10`) leaves
    /// no round-off in `x` (it would leave `eps |x0| = 1e27` in a solution of size `1e2`).
    fn equality_point(&mut self, p: &QpProblem<T, N, M>) {
        let (n, _, q) = self.sizes();
        if self.j_pending {
            // No member (a member's `d` formed `J`): `x = base - H^{-1} feff` from the factor.
            self.x.copy_from(&self.base);
            let mut g = self.feff;
            solve_factored(&self.r, n, g.as_mut_slice(), self.x.as_mut_slice());
            return;
        }
        for k in 0..q {
            let c = self.act[k];
            let (_, b) = side(p, n, c);
            let e = if self.base_zero {
                b
            } else {
                b - ndot(p, n, c, &self.base)
            };
            let v = e - dot_cap::<T, N>(col(&self.r, k, k), &self.z.as_slice()[..k]);
            self.z[k] = v / at(&self.r, k, k);
        }
        self.x.copy_from(&self.base);
        let f = &self.feff.as_slice()[..n];
        for k in 0..n {
            let jk = col(&self.j, k, n);
            let t = dot_cap::<T, N>(jk, f);
            let w = if k < q {
                // `z` becomes `v + t_1`, the right side of `R u = w`.
                let v = self.z[k];
                self.z[k] = v + t;
                v
            } else {
                -t
            };
            axpy(&mut self.x.as_mut_slice()[..n], w, jk);
        }
        for k in (0..q).rev() {
            let mut v = self.z[k];
            for i in k + 1..q {
                v -= at(&self.r, k, i) * self.u[i];
            }
            self.u[k] = v / at(&self.r, k, k);
        }
    }

    /// One step of iterative refinement of the working set: `x += J_1 w` with
    /// `R' w = b_A - N_A' x`. The iterate carries the round-off of the steps that reached it
    /// (each of the size of the unconstrained minimiser's distance, `|H^-1 f|`, huge for a
    /// large `f` over a small curvature or `1 / rho`); the residual is small, so its
    /// correction is accurate.
    fn refine(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>) {
        let (n, _, q) = self.sizes();
        // Each pass shrinks the error by about eps |step| / |x|; a few passes reach round-off
        // of x itself even for steps of 1e18 in f32. The first pass always runs (it also
        // removes noise below the tolerance, which the proximal rounds' stopping test needs);
        // later ones only while the set does not hold yet.
        // Members are held as equalities: a residual within the round-off of x holds.
        let xinf = (0..n).fold(T::zero(), |a, i| a.larger(self.x[i].abs()));
        let floor = noise_of::<T>(n) * xinf;
        for pass in 0..s.refine_passes {
            let mut holds = true;
            for k in 0..q {
                let c = self.act[k];
                let (_, b) = side(p, n, c);
                let e = b - ndot(p, n, c, &self.x);
                let l1 = if (c.id as usize) < n {
                    T::one()
                } else {
                    self.row_abs
                        .get(c.id as usize - n)
                        .copied()
                        .unwrap_or(T::one())
                };
                // Within `primal_tol |b|` plus round-off it holds whatever its terms are (the
                // common case, one comparison); otherwise the exact terms decide.
                let base = s.primal_tol * b.abs() + floor * l1;
                holds &= e.abs() <= base || e.abs() <= base + s.primal_tol * nabs(p, n, c, &self.x);
                let v = e - dot_cap::<T, N>(col(&self.r, k, k), &self.z.as_slice()[..k]);
                self.z[k] = v / at(&self.r, k, k);
            }
            if holds && pass > 0 {
                break;
            }
            for k in 0..q {
                axpy(
                    &mut self.x.as_mut_slice()[..n],
                    self.z[k],
                    col(&self.j, k, n),
                );
            }
        }
        // A bound in the working set holds exactly: its variable is the bound (the passes
        // leave it at round-off of the other components, `-1e-84` for a bound at 0 next to
        // components of `1e7`, which no relative test can tell from a violation).
        for k in 0..q {
            let c = self.act[k];
            let id = c.id as usize;
            if id < n {
                let (sg, b) = side(p, n, c);
                self.x[id] = sg * b;
            }
        }
    }

    /// Factorises `H + rho I` into `U = L'` in `r` (`J` pending); see [`cholesky`].
    fn factor(&mut self, p: &QpProblem<T, N, M>, rho: T, tiny: T, neg: T) -> Factor {
        let (n, _, _) = self.sizes();
        let f = cholesky(&p.h, rho, n, tiny, neg, &mut self.r);
        self.j_pending = matches!(f, Factor::Ok);
        f
    }

    /// Forms `J = L^{-T}` from the factor in `r` if it is still pending (the working set is
    /// then empty, so `r` holds nothing else).
    fn ensure_j(&mut self) {
        if self.j_pending {
            let (n, _, _) = self.sizes();
            invert_factor(&self.r, n, &mut self.j);
            self.j_pending = false;
        }
    }

    /// `d = J' n_c`.
    fn compute_d(&mut self, p: &QpProblem<T, N, M>, c: ActiveConstraint) {
        self.ensure_j();
        let (n, _, _) = self.sizes();
        let id = c.id as usize;
        let sg = if c.upper { -T::one() } else { T::one() };
        if id < n {
            for k in 0..n {
                self.d[k] = sg * at(&self.j, id, k);
            }
        } else {
            let a = col(&p.at, id - n, n);
            for k in 0..n {
                self.d[k] = sg * dot_cap::<T, N>(col(&self.j, k, n), a);
            }
            // A row that may enter the working set: its 1-norm, for the members' tests.
            if let Some(l1) = self.row_abs.get_mut(id - n) {
                if *l1 < T::zero() {
                    *l1 = abs_sum(a);
                }
            }
        }
    }

    /// Whether the candidate whose `d = J'n` has `||d_2||^2 = d2` and `||d||^2 = dd` is
    /// linearly dependent on the working set: `d2 <= tol dd` ([`Settings::dependency_tol`]),
    /// or `d2` within the round-off that the working set's own conditioning puts on it. Each
    /// member `k` was added by rotating its `d_2` onto `R_kk`, which carries `eps ||R_k||`
    /// of round-off: the span of `J`'s first columns is off by up to `eps ||R_k|| / |R_kk|`,
    /// and so is any later `d_2`. A new `d_2` under `eps max_k ||R_k|| / |R_kk|` of `||d||`
    /// is noise (in f32, a member added at `1.2e-3` of its norm gave an exactly dependent
    /// bound a `d_2` of `4.9e-5`, five times `dependency_tol`'s `1e-5`, against a noise of
    /// `1e-4`, and a step of `1e9`). Not `q eps` times it: that took independent rows of
    /// f32 semidefinite problems (`d_2` at `1e-4..5e-4`, amplification `~2000`) for
    /// dependent ones and proved a solvable problem infeasible. The amplification is only
    /// measured for a `d_2` under `1e-6` (f64) or `1e-2` (f32) of `||d||`: above that it
    /// would have to exceed `4e9` (f64) or `8e4` (f32) to matter.
    #[inline(always)]
    fn dependent(&self, tol: T, d2: T, dd: T) -> bool {
        if d2 <= tol * dd || d2 == T::zero() {
            return true;
        }
        if d2 > T::pick(1e-12, 1e-4) * dd {
            return false;
        }
        self.dependent_by_noise(d2, dd)
    }

    /// The second half of [`QpSolver::dependent`]: `d2` within the working set's
    /// amplification of round-off (out of line: rarely reached).
    #[inline(never)]
    fn dependent_by_noise(&self, d2: T, dd: T) -> bool {
        let (_, _, q) = self.sizes();
        let mut amp = T::zero();
        for k in 0..q {
            let rk = col(&self.r, k, k + 1);
            let diag = rk.get(k).copied().unwrap_or(T::zero()).abs();
            let nrm = dot_cap::<T, N>(rk, rk).root();
            if diag > T::zero() {
                amp = amp.larger(nrm / diag);
            }
        }
        let noise = T::EPSILON * amp;
        d2 <= noise * noise * dd
    }

    /// The data's scale of `x` without constraint `id`'s own sides: `xref`, or for the
    /// constraint that set it the largest of the others'. With the answer's `||x||_inf`, the
    /// scale at which a side's round-off is measured ([`viol_tol`]): a far side
    /// (`-4.8 x in [-1e15, 0]`) sets `xref = 2e14` and would excuse any miss of its near side.
    #[inline]
    fn xref_without(&self, id: usize) -> T {
        if id == self.xref_id as usize {
            self.xref_second
        } else {
            self.xref
        }
    }

    /// The scale of `x` a working-set member's residual is round-off of: the larger of its own
    /// held side over its norm (the side of its multiplier; the nearer one without) and the
    /// data's scale without the constraint that set `xref` (`xref` when no other constraint
    /// has a scale), at most `xref`. Not `xref` itself: a far bound `x_0 <= 1e15` would
    /// excuse, in f32, a member row violated by `1.05`.
    /// `id` is the constraint, `y` its multiplier.
    fn member_scale(&self, p: &QpProblem<T, N, M>, id: usize, y: T) -> T {
        let (n, m, _) = self.sizes();
        let (lo, hi, norm) = if id < n {
            (p.lb[id], p.ub[id], T::one())
        } else if id - n < m {
            let i = id - n;
            (p.bl[i], p.bu[i], self.row_norm[i])
        } else {
            return self.xref;
        };
        let upper = y > T::zero() || (y == T::zero() && hi.abs() <= lo.abs());
        let side = if upper { hi } else { lo };
        let own = if side.finite() && norm > T::zero() {
            side.abs() / norm
        } else {
            T::zero()
        };
        own.larger(self.others_scale()).smaller(self.xref)
    }

    /// The data's scale of `x` without the constraint that set `xref` (`xref` itself when no
    /// other constraint has a scale): the floor of [`QpSolver::member_scale`].
    #[inline]
    fn others_scale(&self) -> T {
        if self.xref_second > T::zero() {
            self.xref_second.smaller(self.xref)
        } else {
            self.xref
        }
    }

    /// Squared norms of `d` outside and over the working set part: `(||d_2||^2, ||d||^2)`.
    fn d_norms(&self) -> (T, T) {
        let (n, _, q) = self.sizes();
        let d = self.d.as_slice();
        let d1 = &d[..q];
        let d2 = d.get(q..n).unwrap_or(&[]);
        let s2 = dot_cap::<T, N>(d2, d2);
        (s2, dot_cap::<T, N>(d1, d1) + s2)
    }

    /// Appends constraint `c` (with `d = J'n_c` computed) to the working set: rotates
    /// `d_2` onto its first entry and makes `R`'s new column `d_1..d_q`.
    fn add_constraint(&mut self, c: ActiveConstraint, eq: bool, mult: T) {
        let (n, _, q) = self.sizes();
        // Only called with `q < n` (`d_2` is not empty); a full set has no room.
        if q >= n {
            return;
        }
        for i in (q + 1..n).rev() {
            let b = self.d[i];
            if b == T::zero() {
                continue;
            }
            let (cs, sn, h) = givens(self.d[i - 1], b);
            self.d[i - 1] = h;
            self.d[i] = T::zero();
            rotate_columns(&mut self.j, i - 1, n, cs, sn);
        }
        for k in 0..=q {
            *at_mut(&mut self.r, k, q) = self.d[k];
        }
        self.u[q] = mult;
        self.act[q] = c;
        self.act_eq[q] = eq;
        self.set_member(c, true);
        self.q = q + 1;
    }

    /// Removes working-set entry `l` and restores the triangle of `R` by Givens rotations,
    /// applied to `J`'s columns and to `d` alike: `d = J'n_c` stays `J'n_c` for the rotated
    /// `J` (a partial step goes on with the same `c` without recomputing it).
    fn drop_constraint(&mut self, l: usize) {
        let (n, _, q) = self.sizes();
        // Only called with a member `l < q`.
        if l >= q {
            return;
        }
        let c = self.act[l];
        self.set_member(c, false);
        for k in l..q - 1 {
            self.act[k] = self.act[k + 1];
            self.act_eq[k] = self.act_eq[k + 1];
            self.u[k] = self.u[k + 1];
            for i in 0..=k + 1 {
                *at_mut(&mut self.r, i, k) = at(&self.r, i, k + 1);
            }
        }
        for k in l..q - 1 {
            let (cs, sn, h) = givens(at(&self.r, k, k), at(&self.r, k + 1, k));
            *at_mut(&mut self.r, k, k) = h;
            *at_mut(&mut self.r, k + 1, k) = T::zero();
            for col in k + 1..q - 1 {
                let a = at(&self.r, k, col);
                let b = at(&self.r, k + 1, col);
                *at_mut(&mut self.r, k, col) = cs * a + sn * b;
                *at_mut(&mut self.r, k + 1, col) = cs * b - sn * a;
            }
            rotate_columns(&mut self.j, k, n, cs, sn);
            let (a, b) = (self.d[k], self.d[k + 1]);
            self.d[k] = cs * a + sn * b;
            self.d[k + 1] = cs * b - sn * a;
        }
        self.q = q - 1;
    }

    fn set_member(&mut self, c: ActiveConstraint, v: bool) {
        let (n, _, _) = self.sizes();
        let id = c.id as usize;
        let state = if v { MEMBER } else { FREE };
        if id < n {
            self.bound_state[id] = state;
        } else if let Some(w) = self.row_state.get_mut(id - n) {
            *w = state;
        }
    }

    /// Every member back to [`FREE`] (the working set emptied; constraints set aside stay).
    fn clear_members(&mut self, n: usize, m: usize) {
        let states = self.bound_state[..n.min(N)]
            .iter_mut()
            .chain(self.row_state[..m.min(M)].iter_mut());
        for st in states.filter(|st| **st == MEMBER) {
            *st = FREE;
        }
    }

    fn is_member(&self, c: ActiveConstraint) -> bool {
        let (n, _, _) = self.sizes();
        let id = c.id as usize;
        if id < n {
            self.bound_state[id] == MEMBER
        } else {
            self.row_state.get(id - n) == Some(&MEMBER)
        }
    }

    /// Recomputes the working set's multipliers from the original problem's gradient at `x`:
    /// `u = R^{-1} J_1' (H x + f)` (as `J' N = [R; 0]`, the solution of `N u = H x + f` in
    /// `J`'s metric). A multiplier formed this way is free of the round-off of a large
    /// unconstrained minimiser (`|f| / rho` in proximal rounds, `|H^{-1} f|` for a tiny `H`).
    /// Kept, and `true`, when every inequality's multiplier stays non-negative and the
    /// stationarity residual does not grow; otherwise the old ones stay and `false`.
    fn refine_multipliers(&mut self, p: &QpProblem<T, N, M>) -> bool {
        let (n, _, q) = self.sizes();
        if q == 0 {
            return false;
        }
        let before = self.stationarity(p).0;
        let old = self.u;
        let x = &self.x.as_slice()[..n];
        let mut g: SVector<T, N> = SVector::zeros();
        for i in 0..n {
            g[i] = dot_cap::<T, N>(col(&p.h, i, n), x) + p.f[i];
        }
        for k in 0..q {
            self.z[k] = dot_cap::<T, N>(col(&self.j, k, n), &g.as_slice()[..n]);
        }
        for k in (0..q).rev() {
            let mut v = self.z[k];
            for i in k + 1..q {
                v -= at(&self.r, k, i) * self.u[i];
            }
            self.u[k] = v / at(&self.r, k, k);
        }
        let signs = self
            .act_eq
            .iter()
            .zip(self.u.iter())
            .take(q)
            .all(|(&eq, &u)| eq || u >= T::zero());
        if signs && self.stationarity(p).0 <= before {
            true
        } else {
            self.u = old;
            false
        }
    }

    /// The original problem's stationarity residual at `x` with the working set's multipliers,
    /// `||H x + f - sum_k u_k n_k||_inf`, and the size of its terms (the largest
    /// `sum_k |H_ik x_k| + |f_i| + sum_k |u_k (n_k)_i|`), computed on the data; and the
    /// objective `1/2 x'Hx + f'x` from the same products.
    fn stationarity(&self, p: &QpProblem<T, N, M>) -> (T, T, T) {
        let (n, _, q) = self.sizes();
        let x = &self.x.as_slice()[..n];
        let mut r: SVector<T, N> = SVector::zeros();
        let mut a: SVector<T, N> = SVector::zeros();
        let mut objective = T::zero();
        for i in 0..n {
            let (v, t) = dot_abs(col(&p.h, i, n), x);
            r[i] = v + p.f[i];
            a[i] = t + p.f[i].abs();
            objective += x[i] * (T::c(0.5) * v + p.f[i]);
        }
        for k in 0..q {
            let (id, y) = self.member_multiplier(p, n, k);
            if id < n {
                r[id] -= y;
                a[id] += y.abs();
            } else {
                let row = col(&p.at, id - n, n);
                for ((ri, ai), &v) in r.iter_mut().zip(a.iter_mut()).zip(row) {
                    *ri -= y * v;
                    *ai += (y * v).abs();
                }
            }
        }
        let (mut res, mut size) = (T::zero(), T::zero());
        for i in 0..n {
            res = res.larger(r[i].abs());
            size = size.larger(a[i]);
        }
        (res, size, objective)
    }

    /// Working-set entry `k`'s constraint id and its multiplier on the normal `n_k` as the
    /// data writes it (`u_k` signed by the side: `H x + f = sum_k y_k n_k` at an optimum).
    #[inline(always)]
    fn member_multiplier(&self, p: &QpProblem<T, N, M>, n: usize, k: usize) -> (usize, T) {
        let c = self.act[k];
        let (sg, _) = side(p, n, c);
        (c.id as usize, sg * self.u[k])
    }

    /// [`QpSolver::stationarity`] without the absolute terms: the residual, a lower bound of
    /// the size of its terms (the largest of `|(H x)_i|`, `|f_i|`, `|sum_k u_k (n_k)_i|`,
    /// each at most the sum of its terms' magnitudes), and the objective; half the work.
    fn stationarity_quick(&self, p: &QpProblem<T, N, M>) -> (T, T, T) {
        let (n, _, q) = self.sizes();
        let x = &self.x.as_slice()[..n];
        let mut ny: SVector<T, N> = SVector::zeros();
        for k in 0..q {
            let (id, y) = self.member_multiplier(p, n, k);
            if id < n {
                ny[id] += y;
            } else {
                axpy(&mut ny.as_mut_slice()[..n], y, col(&p.at, id - n, n));
            }
        }
        let (mut res, mut objective, mut lower) = (T::zero(), T::zero(), T::zero());
        for i in 0..n {
            let (v, f) = (dot_cap::<T, N>(col(&p.h, i, n), x), p.f[i]);
            res = res.larger((v + f - ny[i]).abs());
            lower = lower.larger(v.abs()).larger(f.abs()).larger(ny[i].abs());
            objective += x[i] * (T::c(0.5) * v + f);
        }
        (res, lower, objective)
    }

    /// The round-off a right-hand side `b` may carry at the scale of `x`:
    /// `16 n eps ||a||_2 min(xref, max(||x||_inf, |b| / ||a||_2, xref'))` (`xref` the largest
    /// finite bound, or row side over its norm, `xref'` the same without the constraint that
    /// set it; 16 for the few operations that computed the side).
    /// A dependent constraint whose side misses the combination of the working set's by no
    /// more than this (plus `redundancy_tol` of the side) is redundant, not infeasible. Not
    /// `xref` alone, nor the largest variable bound: a far side (`-4.8 x in [-1e15, -3.7]`, or
    /// a bound `x_1 >= -1e50`) sets them to `2e14` or `1e50`, whose round-off would excuse
    /// any miss of the near one.
    fn aside_floor(&self, n: usize, c: ActiveConstraint, b: T) -> T {
        let id = c.id as usize;
        let norm = if id < n {
            T::one()
        } else {
            self.row_norm.get(id - n).copied().unwrap_or(T::one())
        };
        let own = if norm > T::zero() {
            b.abs() / norm
        } else {
            T::zero()
        };
        let xs = self.x.as_slice()[..n.min(N)]
            .iter()
            .fold(own.larger(self.xref_second), |a, v| a.larger(v.abs()));
        T::c(16.0) * noise_of::<T>(n) * norm * self.xref.smaller(xs)
    }

    /// The tolerance that sets constraint `id` (sides `lo`, `hi`, value `v` at `x`) aside as
    /// redundant: `redundancy_tol` of the side it is nearer to violating plus
    /// [`QpSolver::aside_floor`]; the certificate holds a constraint set aside to it.
    #[allow(clippy::too_many_arguments)]
    fn aside_tol(&self, s: &Settings<T>, n: usize, id: usize, lo: T, hi: T, v: T) -> T {
        let c = ActiveConstraint {
            id: id as u32,
            upper: false,
        };
        let (_, b, _) = worse_side(lo, hi, v);
        self.aside_floor(n, c, b) + s.redundancy_tol * b.abs()
    }

    /// Adds a working-set entry without a step (a warm start's, an equality) when it fits the
    /// problem and is independent of the set so far: `||d_2||^2 > tol ||d||^2`.
    fn try_install(&mut self, p: &QpProblem<T, N, M>, tol: T, c: ActiveConstraint) -> bool {
        let (n, m, _) = self.sizes();
        let id = c.id as usize;
        if id >= n + m
            || self.q >= n
            || self.is_member(c)
            || (id >= n && self.row_state.get(id - n) != Some(&FREE))
        {
            return false;
        }
        let (_, b) = side(p, n, c);
        if !b.finite() {
            return false;
        }
        self.compute_d(p, c);
        let (d2, dd) = self.d_norms();
        if self.dependent(tol, d2, dd) {
            return false;
        }
        self.add_constraint(c, is_equality(p, n, c), T::zero());
        true
    }

    /// The most violated constraint outside the working set, by violation normalised with the
    /// row norm; in Bland mode the lowest-index violated one. `None` when all hold (each
    /// within `primal_tol` relative to its terms, [`Settings::primal_tol`]).
    ///
    /// The scan is the loop's hot path: a side is screened by `viol > primal_tol |b|` (which
    /// every violated side passes), and the full tolerance of [`viol_tol`] is evaluated only
    /// for a side that would become the candidate (its normalised violation beats the best so
    /// far), so the answer is the one the full test on every side gives. With `lo <= hi` at
    /// most one side of a constraint is violated ([`worse_side`]).
    /// A complete scan (one that finds no violated constraint, or is not in Bland mode) leaves
    /// the largest violation it saw in `scan_worst`.
    fn most_violated(
        &mut self,
        p: &QpProblem<T, N, M>,
        s: &Settings<T>,
        bland: bool,
    ) -> Option<(ActiveConstraint, T)> {
        let (n, m, _) = self.sizes();
        let x = &self.x.as_slice()[..n];
        let mut best: Option<(ActiveConstraint, T)> = None;
        let mut best_v = T::zero();
        let mut worst = T::zero();
        // `||x||_inf`, computed when a row first needs it (a bound on the size of its terms).
        let mut xinf = -T::one();
        for jx in 0..n {
            if self.bound_state[jx] != FREE {
                continue;
            }
            let v = x[jx];
            let (lo, hi) = (p.lb[jx], p.ub[jx]);
            let (viol, b, upper) = worse_side(lo, hi, v);
            // A side that holds (`viol <= 0`, nearly every one) costs one comparison.
            // (`!(>)`: a NaN is never taken for a violation.)
            if !(viol > T::zero()) {
                continue;
            }
            worst = worst.larger(viol);
            if !(viol > s.primal_tol * b.abs()) || (best.is_some() && viol <= best_v) {
                continue;
            }
            let xw = self.xref_without(jx);
            if viol
                <= viol_tol(
                    s,
                    n,
                    b,
                    sides_of(lo, hi),
                    v,
                    v.abs(),
                    T::one(),
                    self.xref,
                    xw,
                )
            {
                continue;
            }
            best_v = viol;
            best = Some((
                ActiveConstraint {
                    id: jx as u32,
                    upper,
                },
                -viol,
            ));
            if bland {
                return best;
            }
        }
        for i in 0..m {
            if self.row_state[i] != FREE {
                continue;
            }
            let a = col(&p.at, i, n);
            let ax = dot_cap::<T, N>(a, x);
            let (lo, hi) = (p.bl[i], p.bu[i]);
            let (viol, b, upper) = worse_side(lo, hi, ax);
            if !(viol > T::zero()) {
                continue;
            }
            worst = worst.larger(viol);
            if !(viol > s.primal_tol * b.abs()) {
                continue;
            }
            let nv = viol / self.row_norm[i];
            if best.is_some() && nv <= best_v {
                continue;
            }
            // Past the tolerance at `sum_j |a_j x_j| <= ||a||_1 ||x||_inf` a side is violated,
            // within `primal_tol |b|` it holds; between the two the exact terms decide.
            if self.row_abs[i] < T::zero() {
                self.row_abs[i] = abs_sum(a);
            }
            let l1 = self.row_abs[i];
            if xinf < T::zero() {
                xinf = x.iter().fold(T::zero(), |acc, v| acc.larger(v.abs()));
            }
            let sides = sides_of(lo, hi);
            let xw = self.xref_without(n + i);
            if viol <= viol_tol(s, n, b, sides, ax, l1 * xinf, l1, self.xref, xw)
                && viol <= viol_tol(s, n, b, sides, ax, abs_dot(a, x), l1, self.xref, xw)
            {
                continue;
            }
            best_v = nv;
            best = Some((
                ActiveConstraint {
                    id: (n + i) as u32,
                    upper,
                },
                -viol,
            ));
            if bland {
                return best;
            }
        }
        self.scan_worst = worst;
        best
    }

    /// The Goldfarb-Idnani iteration from a dual-feasible start.
    fn dual_loop(&mut self, p: &QpProblem<T, N, M>, s: &Settings<T>, it: &mut u32) -> Inner {
        let (n, _, _) = self.sizes();
        let mut zero_steps = 0u32;
        let mut bland = false;
        let mut refined = false;
        loop {
            let Some((c, mut slack)) = self.most_violated(p, s, bland) else {
                // With an empty working set there is nothing to refine: x is the unconstrained
                // minimiser itself.
                if refined || self.q == 0 {
                    return Inner::Optimal;
                }
                // Before accepting, restore the working set to round-off of `x` itself (the
                // iterate was reached by steps whose magnitude can dwarf the solution's)
                // and scan once more.
                self.refine(p, s);
                refined = true;
                continue;
            };
            refined = false;
            let eq = is_equality(p, n, c);
            let mut up = T::zero();
            self.compute_d(p, c);
            // Step loop: partial steps drop constraints until `c` can be added (each drop
            // rotates `d` with `J`, so it is computed once per candidate).
            loop {
                if *it >= s.max_iterations {
                    return Inner::IterationLimit;
                }
                let (_, _, q) = self.sizes();
                let (d2, dd) = self.d_norms();
                // Primal direction z = J_2 d_2 and its curvature z'n = ||d_2||^2.
                let full = if !self.dependent(s.dependency_tol, d2, dd) {
                    // (`d2 > 0`: `q < n`.) The first term written, not a cleared `z` added to.
                    // (`get`: the optimiser cannot carry `q < n` from `d2 > 0` to the index.)
                    let dq = self.d.get(q).copied().unwrap_or(T::zero());
                    for (zi, ji) in self.z.as_mut_slice()[..n]
                        .iter_mut()
                        .zip(col(&self.j, q, n))
                    {
                        *zi = dq * *ji;
                    }
                    for k in q + 1..n {
                        axpy(
                            &mut self.z.as_mut_slice()[..n],
                            self.d[k],
                            col(&self.j, k, n),
                        );
                    }
                    -slack / d2
                } else {
                    T::INFINITY
                };
                // Dual direction r = R^{-1} d_1.
                for k in (0..q).rev() {
                    let mut v = self.d[k];
                    for i in k + 1..q {
                        v -= at(&self.r, k, i) * self.rv[i];
                    }
                    self.rv[k] = v / at(&self.r, k, k);
                }
                let mut partial = T::INFINITY;
                let mut l = usize::MAX;
                for k in 0..q {
                    if !self.act_eq[k] && self.rv[k] > T::zero() {
                        let t = self.u[k] / self.rv[k];
                        // `l` is `usize::MAX` (no candidate yet) or an earlier `k`.
                        if t < partial
                            || (bland
                                && t == partial
                                && self.act.get(l).is_some_and(|al| self.act[k].id < al.id))
                        {
                            partial = t;
                            l = k;
                        }
                    }
                }
                if !full.finite() && !partial.finite() {
                    // `n_c = sum_k r_k n_k` over the working set, and no member can leave. When
                    // its right-hand side is the same combination of theirs up to round-off
                    // (and before any step for it changed the multipliers) it is redundant: set
                    // it aside for this solve. Otherwise nothing can satisfy it together with
                    // the working set.
                    let (_, b) = side(p, n, c);
                    if up == T::zero() {
                        // First make sure the violation is not the round-off of a large
                        // unconstrained minimiser: refine the working set and re-measure.
                        self.refine(p, s);
                        slack = ndot(p, n, c, &self.x) - b;
                        if -slack <= s.primal_tol * (nabs(p, n, c, &self.x) + b.abs()) {
                            // Counted, so that the loop stays bounded by max_iterations.
                            *it += 1;
                            break;
                        }
                    }
                    let (mut comb, mut mag) = (T::zero(), T::zero());
                    for k in 0..q {
                        let (_, bk) = side(p, n, self.act[k]);
                        comb += self.rv[k] * bk;
                        mag += (self.rv[k] * bk).abs();
                    }
                    // `b - sum_k r_k b_k > 0` with `r_k <= 0` on every inequality member is a
                    // Farkas certificate: on the data, `n_c'x <= sum_k r_k b_k < b` for every
                    // point that satisfies the members. Right-hand sides carry the round-off
                    // of whatever computed them, so the gap must also exceed that at the
                    // data's scale of `x` (`aside_floor`): a level QP whose sides are `4e-13`
                    // of round-off next to bounds of `50` is not infeasible. The sum itself
                    // carries up to `q eps sum_k |r_k b_k|` of round-off (that, not a multiple
                    // of `redundancy_tol`: in f32 `1e-4 sum_k |r_k b_k|` exceeded a gap of
                    // `0.28` at `|r| ~ 800`, and `16 n eps` of it a gap of `7e-4` at
                    // `sum_k |r_k b_k| = 192`, both certified infeasible by Clarabel). The
                    // same gap is the violation `-slack` at `x`, which satisfies the members:
                    // it must agree, so that no round-off of `r` alone makes a consistent
                    // constraint a certificate.
                    let id = c.id as usize;
                    let tol = s.redundancy_tol * b.abs()
                        + self.aside_floor(n, c, b)
                        + noise_of::<T>(q) * mag;
                    if b - comb > tol && -slack > tol {
                        return Inner::Infeasible;
                    }
                    if id < n {
                        self.bound_state[id] = ASIDE;
                    } else if let Some(sk) = self.row_state.get_mut(id - n) {
                        *sk = ASIDE;
                    }
                    *it += 1;
                    if up != T::zero() {
                        // The partial steps moved multipliers onto `c`'s: recompute the
                        // iterate and the multipliers for the working set as it is now.
                        self.equality_point(p);
                        if !self.restore_dual(p, s, it) {
                            return Inner::IterationLimit;
                        }
                    }
                    break;
                }
                let t = if full <= partial { full } else { partial };
                if t <= T::zero() {
                    zero_steps += 1;
                    if zero_steps > s.cycling_guard {
                        bland = true;
                    }
                } else {
                    zero_steps = 0;
                }
                if full.finite() {
                    axpy(&mut self.x.as_mut_slice()[..n], t, &self.z.as_slice()[..n]);
                    slack += t * d2;
                }
                for k in 0..q {
                    self.u[k] -= t * self.rv[k];
                }
                up += t;
                *it += 1;
                if full <= partial {
                    // `d` still holds J'n_c for the current J.
                    self.add_constraint(c, eq, up);
                    break;
                }
                // `partial` is finite here, so `l` is the blocking member.
                if let Some(ul) = self.u.get_mut(l) {
                    *ul = T::zero();
                }
                self.drop_constraint(l);
            }
        }
    }
}

/// A bound or row outside the working set (`bound_state`, `row_state`).
const FREE: u8 = 0;
/// A member of the working set.
const MEMBER: u8 = 1;
/// A constraint set aside for this solve (a zero row, or redundant within `redundancy_tol`).
const ASIDE: u8 = 2;

/// Sign and right side of constraint `c` written as `n'x >= b`.
#[inline]
fn side<T: Real, const N: usize, const M: usize>(
    p: &QpProblem<T, N, M>,
    n: usize,
    c: ActiveConstraint,
) -> (T, T) {
    let id = c.id as usize;
    let (lo, hi) = if id < n {
        (p.lb[id], p.ub[id])
    } else {
        // Rows have ids `n..n + m`; anything else is unbounded (never active).
        match (p.bl.get(id - n), p.bu.get(id - n)) {
            (Some(&lo), Some(&hi)) => (lo, hi),
            _ => (-T::INFINITY, T::INFINITY),
        }
    };
    if c.upper {
        (-T::one(), -hi)
    } else {
        (T::one(), lo)
    }
}

/// `n eps`: the relative round-off of an `x` computed by the solver's `O(n)`-term sums; a
/// working-set member's residual within `n eps ||a||_1 ||x||_inf` is round-off.
#[inline]
fn noise_of<T: Real>(n: usize) -> T {
    T::EPSILON * T::c(n as f64)
}

/// The feasibility tolerance of a constraint with side `b`, value `a'x`, terms
/// `sum_j |a_j x_j|` and `||a||_1 = l1` ([`Settings::primal_tol`]):
/// `primal_tol (|b| + min(|a'x|, l1 xref))` (relative to the constraint's side and value, as
/// OSQP's `eps_rel max(|Ax|, |z|)`, but never beyond the data's scale of x: a violation of
/// `2e11` at an `x` of `1e20` is one) plus round-off: of the sum, `2 eps terms` (its
/// result and largest term; more would excuse real violations of f32 rows at `|x| ~ 2e3`), and
/// of sides computed from data of their size, `16 n eps min(sides, max(terms, l1 xw))`,
/// `sides` the larger finite `|lo|`, `|hi|` of the constraint (at a degenerate vertex where
/// rows `[0, 300]`, `[-160, 0]`, ... meet at `x = 0`, an `x` of `1e-35` is no violation of
/// any of them), at most the larger of the terms and the value the row takes at `xw`, the
/// data's scale of x without the constraint's own sides ([`QpSolver::xref_without`]; a side
/// far out of reach says nothing of the round-off of the near one: in f32 a row
/// `-4.8 x in [-1e15, 0]` at `x = -7.2`, on its bound, is violated by `34`, which
/// `16 eps 1e15` would excuse, and in f64 a bound `x in [-1e50, -2]` at `x = 0` by `2`; not
/// `xref`, which such a far side sets).
#[inline]
#[allow(clippy::too_many_arguments)]
fn viol_tol<T: Real>(
    s: &Settings<T>,
    n: usize,
    b: T,
    sides: T,
    value: T,
    terms: T,
    l1: T,
    xref: T,
    xw: T,
) -> T {
    s.primal_tol * (b.abs() + value.abs().smaller(l1 * xref))
        + T::c(2.0) * T::EPSILON * terms
        + T::c(16.0) * noise_of::<T>(n) * sides.smaller(terms.larger(l1 * xw))
}

/// The side of `lo <= v <= hi` that may be violated (with `lo <= hi` at most one is: the one
/// with the larger violation): `(violation, side, upper)`, the violation `<= 0` when it holds.
#[inline(always)]
fn worse_side<T: Real>(lo: T, hi: T, v: T) -> (T, T, bool) {
    let (vl, vh) = (lo - v, v - hi);
    if vl > vh {
        (vl, lo, false)
    } else {
        (vh, hi, true)
    }
}

/// The larger finite magnitude of a constraint's two sides (0 when both are infinite).
#[inline]
fn sides_of<T: Real>(lo: T, hi: T) -> T {
    let m = |v: T| if v.finite() { v.abs() } else { T::zero() };
    m(lo).larger(m(hi))
}

/// `||a||_1`.
#[inline]
fn abs_sum<T: Real>(a: &[T]) -> T {
    a.iter().fold(T::zero(), |acc, &v| acc + v.abs())
}

/// `sum_j |a_j v_j|`: the size of the terms of `a'v`, what its rounding is relative to.
#[inline]
fn abs_dot<T: Real>(a: &[T], v: &[T]) -> T {
    a.iter()
        .zip(v)
        .fold(T::zero(), |acc, (&x, &y)| acc + (x * y).abs())
}

/// `(a'v, sum_j |a_j v_j|)` in one pass, two accumulators each.
#[inline]
fn dot_abs<T: Real>(a: &[T], v: &[T]) -> (T, T) {
    let (mut s0, mut s1, mut t0, mut t1) = (T::zero(), T::zero(), T::zero(), T::zero());
    let mut ca = a.chunks_exact(2);
    let mut cv = v.chunks_exact(2);
    for (x, y) in (&mut ca).zip(&mut cv) {
        let (p0, p1) = (x[0] * y[0], x[1] * y[1]);
        s0 += p0;
        s1 += p1;
        t0 += p0.abs();
        t1 += p1.abs();
    }
    for (x, y) in ca.remainder().iter().zip(cv.remainder()) {
        let p0 = *x * *y;
        s0 += p0;
        t0 += p0.abs();
    }
    (s0 + s1, t0 + t1)
}

/// `sum_j |(n_c)_j v_j|` (`|v_id|` for a bound).
#[inline]
fn nabs<T: Real, const N: usize, const M: usize>(
    p: &QpProblem<T, N, M>,
    n: usize,
    c: ActiveConstraint,
    v: &SVector<T, N>,
) -> T {
    let id = c.id as usize;
    if id < n {
        v[id].abs()
    } else {
        abs_dot(col(&p.at, id - n, n), &v.as_slice()[..n])
    }
}

/// `n_c' v`.
#[inline]
fn ndot<T: Real, const N: usize, const M: usize>(
    p: &QpProblem<T, N, M>,
    n: usize,
    c: ActiveConstraint,
    v: &SVector<T, N>,
) -> T {
    let id = c.id as usize;
    let sg = if c.upper { -T::one() } else { T::one() };
    if id < n {
        sg * v[id]
    } else {
        sg * dot_cap::<T, N>(col(&p.at, id - n, n), &v.as_slice()[..n])
    }
}

fn is_equality<T: Real, const N: usize, const M: usize>(
    p: &QpProblem<T, N, M>,
    n: usize,
    c: ActiveConstraint,
) -> bool {
    let id = c.id as usize;
    if id < n {
        p.lb[id] == p.ub[id]
    } else {
        matches!((p.bl.get(id - n), p.bu.get(id - n)), (Some(lo), Some(hi)) if lo == hi)
    }
}

fn not_convex() -> Status {
    Status::InvalidInput(InputError::new("H", 0, InputErrorKind::NotConvex))
}
