//! QPs in the nullspace of the hard equalities, shared by WQP and HQP-nullspace.
//!
//! Both formulations first take the hard equalities out (level 0 of eq. 13): `x*` is their
//! minimum-norm solution and `N` an orthonormal basis of their nullspace, so every `x` that
//! satisfies them is `x* + N u`. A QP over `u` (plus one slack per soft row) then carries the
//! tasks of a range of rows, with every hard inequality and bound written on `x* + N u`.
//!
//! For WQP this is an exact reformulation of eq. 8, not an approximation: `x*` is orthogonal
//! to the columns of `N`, so `eps ||x* + N u||^2 = eps ||x*||^2 + eps ||u||^2` and the reduced
//! QP has the same minimiser. It is also smaller and better conditioned: the arm's dynamics
//! rows `[M, -I] x = -c` fix `tau` given `qdd`, so the WQP over `[qdd; tau]` (8 variables,
//! curvature `eps` along `tau`) becomes one over 4 variables whose curvature is that of the
//! tasks.

use nalgebra::SVector;

use crate::nullspace::{axpy_fixed, dot_fixed, NullspaceBasis};
use crate::qp::{ActiveConstraint, InputError, InputErrorKind, QpProblem, QpSolver};
use crate::report::WbcSettings;
use crate::scalar::zero_matrix;
use crate::tasks::{dot_cap, RowKind, TaskStack};
use crate::Real;

/// The hard equalities' solution and nullspace, and the QP built over it.
#[derive(Clone, Debug)]
pub(crate) struct Reduced<T: Real, const NX: usize, const NQ: usize, const MQ: usize> {
    /// Orthonormal basis `N` of the freedom left.
    pub basis: NullspaceBasis<T, NX>,
    /// `x*`: the solution so far.
    pub x: SVector<T, NX>,
    /// Frozen slacks `v*` of the soft rows solved so far, in row order.
    pub vstar: SVector<T, MQ>,
    ahat: SVector<T, NX>,
    /// A block of the level's projected equality rows and their weights, for the Gram
    /// update of `H` ([`add_gram`]): kept here, not on the stack, so that nothing is cleared
    /// per build.
    eq_rows: [SVector<T, NX>; EQ_BLOCK],
    eq_w: [T; EQ_BLOCK],
    /// The variables with a finite bound, in order (the first `n_bounded`): listed once per
    /// solve by [`Reduced::start`], for every level's build.
    bounded: [usize; NX],
    n_bounded: usize,
    /// How many hard rows are inequalities (also counted by `start`).
    n_hard_ineq: usize,
    /// The QP of the last build.
    pub qp: QpProblem<T, NQ, MQ>,
    /// A bound on the magnitude of every entry of `qp`'s `H`, `f` and `A`, summed from the
    /// quantities the last build formed anyway (infinite after a failed build; zero before
    /// the first, for the all-zero QP of `new`, which keeps the initial image all zero and
    /// out of flash): the solver then skips the entries' own validation pass
    /// ([`QpProblem::validate_bounded`]).
    pub entry_bound: T,
}

/// Which rows a reduced QP carries and how its intervals are formed.
#[derive(Clone, Debug)]
pub(crate) struct Carry {
    /// Task rows in the objective (equalities) and as soft rows with their own slack.
    pub rows: core::ops::Range<usize>,
    /// Task rows of higher levels whose soft rows are kept with their slack frozen (16d).
    pub frozen: core::ops::Range<usize>,
    /// Widen every inequality interval to contain the current `x*` (HQP from level 2 on).
    pub clamp: bool,
    /// The level reported in a capacity error.
    pub level: usize,
}

/// What [`Reduced::build_objective`] hands to [`Reduced::build_constraints`]: the next row
/// of `A`, the entry bound's sums so far, and the widening.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Part<T> {
    row: usize,
    hsum: T,
    fsum: T,
    a2sum: T,
    relax: T,
}

impl<T: Real, const NX: usize, const NQ: usize, const MQ: usize> Reduced<T, NX, NQ, MQ> {
    /// Empty state (`const`, all zero).
    pub const fn new() -> Self {
        Self {
            basis: NullspaceBasis::zeroed(),
            x: zero_matrix(),
            vstar: zero_matrix(),
            ahat: zero_matrix(),
            eq_rows: [zero_matrix(); EQ_BLOCK],
            eq_w: [T::ZERO; EQ_BLOCK],
            bounded: [0; NX],
            n_bounded: 0,
            n_hard_ineq: 0,
            qp: QpProblem::empty(),
            entry_bound: T::ZERO,
        }
    }

    /// Level 0: `x*` the minimum-norm solution of the hard equalities of `ts`, `N` their
    /// nullspace. Returns `false` when they are inconsistent: a row dependent on earlier ones
    /// (within `rank_tol`) whose value at `x*` misses its right side by more than the QP's
    /// `primal_tol * (|b| + ||c|| (1 + |x*|_inf))`. Rows that each own a pivot column are
    /// taken out at once ([`NullspaceBasis::eliminate_pivoted`]), others one at a time.
    /// Also lists the variables with a finite bound and counts the hard inequality rows, for
    /// the builds of this solve.
    pub fn start<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
    ) -> bool {
        let nx = ts.nx();
        let mut nb = 0;
        for j in 0..nx.min(NX) {
            let finite = ts
                .bounds(j)
                .is_ok_and(|(lo, hi)| lo.finite() || hi.finite());
            if let Some(b) = self.bounded.get_mut(nb).filter(|_| finite) {
                *b = j;
                nb += 1;
            }
        }
        self.n_bounded = nb;
        self.x.fill(T::zero());
        // All at once when every equality row owns a pivot column (the dynamics do).
        let mut eq = [0usize; NX];
        let mut m = 0;
        for r in 0..ts.hard_rows() {
            if ts.hard_is_equality(r) {
                if let Some(e) = eq.get_mut(m) {
                    *e = r;
                }
                m += 1;
            }
        }
        self.n_hard_ineq = ts.hard_rows() - m;
        let row = |k: usize| ts.hard_row_full(eq.get(k).copied().unwrap_or(usize::MAX));
        // `nx <= NX` (TaskStack): nothing is clamped. On refusal the basis is `I_nx`.
        if self
            .basis
            .eliminate_pivoted_fresh(nx, m, row, s.rank_tol, &mut self.x)
        {
            return true;
        }
        let mut dependent = false;
        for r in 0..ts.hard_rows() {
            let Ok((lo, hi)) = ts.hard_bounds(r) else {
                continue;
            };
            if lo == hi {
                let c = ts.hard_row(r);
                let e = lo - dot_cap::<T, NX>(c, self.x.as_slice());
                dependent |= !self.basis.eliminate(c, s.rank_tol, Some((e, &mut self.x)));
            }
        }
        if !dependent {
            return true;
        }
        let xmax = self.x.iter().fold(T::zero(), |a, v| a.larger(v.abs()));
        (0..ts.hard_rows()).all(|r| {
            let Ok((lo, hi)) = ts.hard_bounds(r) else {
                return true;
            };
            let c = ts.hard_row(r);
            let norm = dot_cap::<T, NX>(c, c).root();
            lo != hi
                || (dot_cap::<T, NX>(c, self.x.as_slice()) - lo).abs()
                    <= s.qp.primal_tol * (lo.abs() + norm * (T::one() + xmax))
        })
    }

    /// `true` when `ok(v, lo, hi, c)` holds for every hard inequality row (`v = c'x*`, `c` the
    /// row) and every bound (`v = x*_j`, `c = None`): the one walk of the two tests below.
    fn hard_all<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        ok: impl Fn(T, T, T, Option<&[T]>) -> bool,
    ) -> bool {
        let nx = ts.nx().min(NX);
        let xsl = &self.x.as_slice()[..nx];
        let rows_ok = (0..ts.hard_rows()).all(|r| {
            let Ok((lo, hi)) = ts.hard_bounds(r) else {
                return true;
            };
            lo == hi || {
                let c = ts.hard_row(r);
                ok(dot_cap::<T, NX>(c, xsl), lo, hi, Some(c))
            }
        });
        rows_ok
            && xsl
                .iter()
                .enumerate()
                .all(|(j, &v)| ts.bounds(j).is_ok_and(|(lo, hi)| ok(v, lo, hi, None)))
    }

    /// `true` when `x*` lies inside every hard inequality row's interval and every bound
    /// exactly (no tolerance): then every interval of a QP that [`Reduced::build`] would form
    /// (`[lo - v, hi - v]`, `v` the row's value at `x*`, computed as `build` computes it)
    /// contains `u = 0`. (`lo - v <= 0` exactly when `lo <= v`: a floating-point difference
    /// is zero only for equal operands and has the sign of the exact one.)
    pub fn hard_inside<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
    ) -> bool {
        self.hard_all(ts, |v, lo, hi, _| lo <= v && v <= hi)
    }

    /// `true` when `x*` satisfies every hard inequality row and bound of `ts` within the QP's
    /// `primal_tol` (relative to the row norm and the bound); used when no freedom is left
    /// to build a QP over.
    pub fn hard_feasible<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
    ) -> bool {
        let tol = s.qp.primal_tol;
        self.hard_all(ts, |v, lo, hi, c| {
            let scale = c.map_or(T::one(), |c| dot_cap::<T, NX>(c, c).root());
            v >= lo - tol * (scale + lo.abs()) && v <= hi + tol * (scale + hi.abs())
        })
    }

    /// Solves the QP that [`Reduced::build`] would write for `carry` (with `relax = 0`)
    /// without writing it, when that QP's answer is found in closed form: a level of `k`
    /// equality rows, all of positive weight, with fewer rows than the freedom left
    /// (`k < r = basis.dim()`, `k <= 8`). With `B` the rows projected onto the basis (`k x r`),
    /// `W` their weights, `e = A x* - b` and `eps` the regularisation, the QP's objective is
    /// `1/2 u'(B'WB + eps I)u + (B'We)'u`, whose unconstrained minimiser is, by the
    /// push-through identity `(B'WB + eps I) B' = B'(WBB' + eps I)`,
    ///
    /// ```text
    /// u = -B' y,   (B B' + eps W^-1) y = e      (k x k, symmetric positive definite)
    /// ```
    ///
    /// a Cholesky solve of order `k` instead of the QP's `r x r` Hessian and its rows; the
    /// same factor applies `H^-1` (Woodbury: `H^-1 g = (g - B'(BB' + eps W^-1)^-1 B g) / eps`)
    /// when constraints are held at a side ([`Reduced::conclude`]). The answer is taken, and
    /// recorded in `solver` as that QP's optimum ([`QpSolver::set_direct`]), only when it
    /// passes the QP's own tests (see `conclude`). A level whose QP entries could be out of
    /// the solver's range (the bound `build` computes above half of `qp.max_abs_input`) is
    /// left to the QP, which checks and may refuse it. Returns `false` (nothing recorded)
    /// otherwise, or for any non-finite quantity: the level is then built and solved as a
    /// QP. `x*` is not changed.
    pub fn direct<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        solver: &mut QpSolver<T, NQ, MQ>,
        work: &mut DirectWork<T, NX>,
    ) -> bool {
        let r = self.basis.dim();
        let k = carry.rows.len();
        if k == 0 || k >= r || r > NQ {
            return false;
        }
        let mut fac = [[T::zero(); EQ_BLOCK]; EQ_BLOCK];
        let (mut u0, mut f) = ([T::zero(); NX], [T::zero(); NX]);
        if !self.minimiser_by_rows(ts, s, carry, &mut fac, &mut u0, &mut f) {
            return false;
        }
        let curv = RowsCurvature {
            rows: &self.eq_rows,
            w: &self.eq_w,
            fac: &fac,
            k: k.min(EQ_BLOCK),
            eps: s.regularization,
        };
        self.conclude(ts, s, carry, &curv, &u0, &f, solver, work)
    }

    /// [`Reduced::direct`] for a level of `k >= r` equality rows (`r <= 8`), from the
    /// objective that [`Reduced::build_objective`] just wrote (`part` its sums): `u =
    /// -H^-1 f` by Cholesky of a copy of `H`'s block with the regularisation added (the
    /// factor also serves the held constraints), then the same acceptance. A declined level's
    /// objective stays in the QP for [`Reduced::build_constraints`], so the attempt costs
    /// only the factorisation and the test. The caller guarantees that every row of the level
    /// is an equality (no soft row; weights are `>= 0` by [`TaskStack`]'s checks).
    pub fn direct_objective<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        part: &Part<T>,
        solver: &mut QpSolver<T, NQ, MQ>,
        work: &mut DirectWork<T, NX>,
    ) -> bool {
        let r = self.basis.dim();
        let k = carry.rows.len();
        if k == 0 || k < r || r > EQ_BLOCK || r > NQ || r > NX || self.qp.n() != r {
            return false;
        }
        if !(part.hsum + part.fsum <= s.qp.max_abs_input * T::c(0.5)) {
            return false;
        }
        let (mut u0, mut f) = ([T::zero(); NX], [T::zero(); NX]);
        if r <= 4 {
            let mut c = GramCurvature::<T, 4>::ZERO;
            self.objective_minimiser(s, &mut c, &mut u0, &mut f)
                && self.conclude(ts, s, carry, &c, &u0, &f, solver, work)
        } else {
            let mut c = GramCurvature::<T, EQ_BLOCK>::ZERO;
            self.objective_minimiser(s, &mut c, &mut u0, &mut f)
                && self.conclude(ts, s, carry, &c, &u0, &f, solver, work)
        }
    }

    /// The minimiser `u = -H^-1 f` of the objective in the QP's storage (its `r x r` block,
    /// `r = basis.dim() <= K`, lower triangle, plus `eps I`) into `u`, with `H` and its
    /// factor into `curv` (which arrives zero) and `f` into `fx`, when the factorisation
    /// succeeds; over `K x K` arrays (the block padded with the identity,
    /// `f` with zeros: the padding's entries of `u` are 0), so that the loops have
    /// compile-time lengths.
    fn objective_minimiser<const K: usize>(
        &self,
        s: &WbcSettings<T>,
        curv: &mut GramCurvature<T, K>,
        u: &mut [T; NX],
        fx: &mut [T; NX],
    ) -> bool {
        let r = self.basis.dim().min(K);
        let eps = s.regularization;
        // Row `i`, column `j <= i`: column `j` of the QP's storage holds rows `j..r`
        // (`add_gram` writes the lower triangle); `curv` arrives zero.
        let cols = &self.qp.h.data.0;
        let fs = &self.qp.f.data.0[0];
        let h = &mut curv.h;
        let mut y = [T::zero(); K];
        for i in 0..K {
            for j in 0..K {
                if j <= i && i < r {
                    h[i][j] = cols
                        .get(j)
                        .and_then(|c| c.get(i))
                        .copied()
                        .unwrap_or(T::zero());
                }
            }
            h[i][i] += if i < r { eps } else { T::one() };
            if i < r {
                let fi = fs.get(i).copied().unwrap_or(T::zero());
                y[i] = -fi;
                if let Some(d) = fx.get_mut(i) {
                    *d = fi;
                }
            }
        }
        curv.l = curv.h;
        curv.r = r;
        // `K = 4` unrolled; the block of 8 factors its leading `r x r` only.
        let factored = if K <= 4 {
            factor_all(&mut curv.l)
        } else {
            factor_leading(&mut curv.l, r)
        };
        if !factored {
            return false;
        }
        curv.substitute(&mut y);
        for (uq, &yq) in u.iter_mut().zip(&y).take(r) {
            *uq = yq;
        }
        true
    }

    /// The end of both direct paths, from the QP's unconstrained minimiser `u0`, its linear
    /// term `f` and its curvature: a dual active-set pass in closed form. While the point
    /// leaves an interval the QP would carry (bounds, hard inequality rows, frozen soft rows
    /// of higher levels, clamped as `build` clamps them), the most violated one is held at
    /// its violated side (at most [`HELD_MAX`], and at most `r`): the point becomes the
    /// minimiser with the held constraints as equalities, `u = u0 - H^-1 G' lambda`,
    /// `(G H^-1 G') lambda = G u0 - beta` (`G` their rows over the basis, `beta` the sides;
    /// with `r` of them held the point is theirs alone, `G u = beta`, see `vertex`).
    /// It is taken, and recorded in `solver` as the QP's optimum with the held constraints
    /// as its working set and `lambda` as their multipliers, only when it passes the QP's own
    /// tests: every multiplier has the sign of its side (none needs to leave: a pass that
    /// would drop one is the QP's work), every other interval contains the point's value
    /// exactly (no tolerance), every held constraint is at its side within `primal_tol` of
    /// the side and of its terms, and the stationarity residual `H u + f + G' lambda` is
    /// within `kkt_tol` of the larger of `|H u|`, `|f|` and `|G' lambda|` in every component
    /// (the solver's quick test). A held row dependent on the ones before it (its pivot in
    /// `G H^-1 G'` below `rank_tol` of its diagonal), a row that `build` would prune to zero,
    /// or a non-finite quantity declines. `false`: nothing recorded.
    #[allow(clippy::too_many_arguments)]
    fn conclude<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        curv: &dyn Curvature<T, NX>,
        u0: &[T; NX],
        f: &[T; NX],
        solver: &mut QpSolver<T, NQ, MQ>,
        work: &mut DirectWork<T, NX>,
    ) -> bool {
        let r = self.basis.dim().min(NX);
        let mut dx = SVector::<T, NX>::zeros();
        self.basis.add_image(&u0[..r], &mut dx);
        let Some(scan) = self.scan(ts, s, carry, &dx, &[]) else {
            return false;
        };
        match scan.violated {
            // The unconstrained minimiser: nothing held.
            None => self.record(s, curv, u0, f, &[T::zero(); NX], &[], &[], scan, solver),
            Some(c) => self.hold(ts, s, carry, curv, u0, f, c, solver, work),
        }
    }

    /// [`Reduced::conclude`]'s passes that hold constraints, from the first violated one
    /// `first` (not inlined: the common case holds none).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn hold<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        curv: &dyn Curvature<T, NX>,
        u0: &[T; NX],
        f: &[T; NX],
        first: Candidate<T>,
        solver: &mut QpSolver<T, NQ, MQ>,
        work: &mut DirectWork<T, NX>,
    ) -> bool {
        let r = self.basis.dim().min(NX);
        // Vectors over the basis are zero from entry `r` on: with `half` their products and
        // updates stop at `NX / 2` (the arm's WQP and HQP levels: `r <= 4` of 8).
        let half = r <= NX / 2;
        // Slots `..nh` are this solve's; the others hold stale data, never read.
        let held = &mut work.held;
        let mut nh = 0usize;
        let mut lam = [T::zero(); HELD_MAX];
        let mut next = first;
        // Each pass holds one more constraint, then scans again.
        for _ in 0..HELD_MAX {
            let c = next;
            let Some(slot) = held.get_mut(nh).filter(|_| nh < r) else {
                return false;
            };
            // The row over the basis, refused where `build` would prune it to zero; written
            // into the slot in place, `w = H^-1 g` beside it.
            let (n2, c2) = match c.which {
                Which::Bound(j) => (self.basis.row_into(j, &mut slot.g), T::one()),
                Which::Hard(i) => {
                    let Some(row) = ts.hard_row_full(i) else {
                        return false;
                    };
                    let mut g = SVector::<T, NX>::zeros();
                    self.basis.project(row.0, &mut g);
                    slot.g = g.data.0[0];
                    (dot_basis(&slot.g, &slot.g, half), dot_fixed(row.0, row.0))
                }
                Which::Frozen(i) => {
                    let Some(row) = ts.task_row_full(i) else {
                        return false;
                    };
                    let mut g = SVector::<T, NX>::zeros();
                    self.basis.project(row, &mut g);
                    slot.g = g.data.0[0];
                    (dot_basis(&slot.g, &slot.g, half), dot_fixed(row, row))
                }
            };
            if !(n2 > s.rank_tol * s.rank_tol * c2.larger(T::one())) {
                return false;
            }
            slot.w = slot.g;
            curv.solve(&mut slot.w);
            slot.row = c.row;
            slot.upper = c.upper;
            slot.target = c.target;
            nh += 1;
            // (G H^-1 G') lambda = G u0 - beta, its pivots tested for dependence.
            let mut gm = [[T::zero(); HELD_MAX]; HELD_MAX];
            let mut diag = [T::zero(); HELD_MAX];
            for (i, hi) in held.iter().enumerate().take(nh) {
                for (j, hj) in held.iter().enumerate().take(i + 1) {
                    gm[i][j] = dot_basis(&hi.g, &hj.w, half);
                }
                diag[i] = gm[i][i];
                lam[i] = dot_basis(&hi.g, u0, half) - hi.target;
            }
            if !factor_leading(&mut gm, nh) {
                return false;
            }
            let independent = (0..nh).all(|i| gm[i][i] * gm[i][i] > s.rank_tol * diag[i]);
            if !independent {
                return false;
            }
            substitute_leading(&gm, &mut lam, nh);
            // The point, then one step of iterative refinement on the held rows (their
            // values come out of `u0 - sum w_j lambda_j`, whose terms may be far larger than
            // the result): `rho = G u - beta`, `lambda += (G H^-1 G')^-1 rho`.
            let mut u = *u0;
            for (hd, &l) in held.iter().zip(&lam).take(nh) {
                axpy_basis(&mut u, -l, &hd.w, half);
            }
            let mut rho = [T::zero(); HELD_MAX];
            for (rh, hd) in rho.iter_mut().zip(held.iter()).take(nh) {
                *rh = dot_basis(&hd.g, &u, half) - hd.target;
            }
            substitute_leading(&gm, &mut rho, nh);
            for ((hd, l), &rh) in held.iter().zip(lam.iter_mut()).zip(&rho).take(nh) {
                axpy_basis(&mut u, -rh, &hd.w, half);
                *l += rh;
            }
            if nh == r && !vertex(held, r, &mut u) {
                // As many held rows as freedom: the point is theirs alone, `G u = beta`,
                // solved as such (no cancellation against `u0`; a side at 0 gives 0).
                return false;
            }
            // A positive multiplier holds an upper side, a negative one a lower side.
            let signs = held.iter().zip(&lam).take(nh).all(|(hd, &l)| {
                if hd.upper {
                    l >= T::zero()
                } else {
                    l <= T::zero()
                }
            });
            if !signs {
                return false;
            }
            for hd in held.iter_mut().take(nh) {
                hd.value = dot_basis(&hd.g, &u, half);
                hd.terms = abs_dot_basis(&hd.g, &u, half);
            }
            let mut dx = SVector::<T, NX>::zeros();
            self.basis.add_image(&u[..r], &mut dx);
            let Some(scan) = self.scan(ts, s, carry, &dx, &held[..nh.min(HELD_MAX)]) else {
                return false;
            };
            match scan.violated {
                Some(c) => next = c,
                None => {
                    // The working set: QP rows `r + row` (the QP has no slack here), and
                    // `G' lambda` for the stationarity test.
                    let nh = nh.min(HELD_MAX);
                    let mut ws = [ActiveConstraint::default(); HELD_MAX];
                    let mut gl = [T::zero(); NX];
                    for ((a, hd), y) in ws.iter_mut().zip(held.iter()).zip(lam.iter_mut()).take(nh)
                    {
                        axpy_basis(&mut gl, *y, &hd.g, half);
                        *a = ActiveConstraint {
                            id: r.saturating_add(hd.row) as u32,
                            upper: hd.upper,
                        };
                        // The solver keeps a member's multiplier `>= 0`, its sign in the side.
                        *y = y.abs();
                    }
                    return self.record(s, curv, &u, f, &gl, &ws[..nh], &lam[..nh], scan, solver);
                }
            }
        }
        false
    }

    /// The end of a direct solve at `u` (linear term `f`, `gl = G' lambda` of the held
    /// constraints `ws` with multipliers `mult`, the last scan `scan`): the stationarity
    /// test, then the record in `solver`.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        s: &WbcSettings<T>,
        curv: &dyn Curvature<T, NX>,
        u: &[T; NX],
        f: &[T; NX],
        gl: &[T; NX],
        ws: &[ActiveConstraint],
        mult: &[T],
        scan: Scan<T>,
        solver: &mut QpSolver<T, NQ, MQ>,
    ) -> bool {
        // Entries `r..` of every vector here are zero.
        let r = self.basis.dim().min(NX);
        let mut hu = [T::zero(); NX];
        curv.times(u, &mut hu);
        let (mut res, mut lower, mut objective) = (T::zero(), T::zero(), T::zero());
        for j in 0..r {
            res = res.larger((hu[j] + f[j] + gl[j]).abs());
            lower = lower
                .larger(hu[j].abs())
                .larger(f[j].abs())
                .larger(gl[j].abs());
            objective += u[j] * (T::c(0.5) * hu[j] + f[j]);
        }
        if !(res <= s.qp.kkt_tol * lower) || !objective.finite() {
            return false;
        }
        let m = self.n_hard_ineq + self.n_bounded + scan.frozen;
        solver.set_direct(&u[..r], m, objective, ws, mult, scan.worst)
    }

    /// [`Reduced::conclude`]'s walk over every interval the QP would carry, at the step
    /// `dx = N u`, in the QP's row order (frozen soft rows, hard inequality rows, bounds):
    /// `None` when a held constraint is off its side by more than its tolerance or a value is
    /// not finite; otherwise the most violated constraint outside `held` (the largest
    /// violation in its own units; `None` when every interval contains its value exactly),
    /// the held ones' largest violation and the count of frozen soft rows. Not inlined:
    /// one copy for both paths.
    #[inline(never)]
    fn scan<const NR: usize, const NH: usize, const NL: usize>(
        &self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        dx: &SVector<T, NX>,
        held: &[Held<T, NX>],
    ) -> Option<Scan<T>> {
        let (xf, df) = (&self.x.data.0[0], &dx.data.0[0]);
        let mut out = Scan {
            violated: None,
            worst: T::zero(),
            frozen: 0,
        };
        let mut amount = T::zero();
        let mut row = 0usize;
        // The round-off of a held row's value `g'u` (at most `NX` products): `NX eps` of its
        // terms, the standard bound of a dot product's error (a constant: no conversion at
        // run time, which in f32 on the target would be soft-float f64).
        let noise = T::c(NX as f64) * T::EPSILON;
        // One interval: `v` the value at `x*`, `d` the step's.
        let mut visit = |lo: T, hi: T, v: T, d: T, which: Which, row: usize| {
            if !d.finite() {
                return false;
            }
            let (l, h) = step_interval(lo, hi, v, T::zero(), carry.clamp);
            if let Some(hd) = held.iter().find(|hd| hd.row == row) {
                // Its value over the basis, `g'u`, as the QP has it: at its side within
                // `primal_tol` of the side and the value, plus the product's round-off.
                let (d, terms) = (hd.value, hd.terms);
                let tol = s.qp.primal_tol * (hd.target.abs() + d.abs()) + noise * terms;
                out.worst = out.worst.larger(l - d).larger(d - h);
                return (d - hd.target).abs() <= tol && l - tol <= d && d <= h + tol;
            }
            let (by, upper, target) = if d < l {
                (l - d, false, l)
            } else if d > h {
                (d - h, true, h)
            } else {
                return true;
            };
            if by > amount {
                amount = by;
                out.violated = Some(Candidate {
                    row,
                    upper,
                    target,
                    which,
                });
            }
            true
        };
        if ts.soft_rows() > 0 {
            let mut ordinal = 0;
            for i in carry.frozen.clone() {
                let (kind, _, lo, hi) = ts.task_row_info(i).ok()?;
                if kind != RowKind::SoftInequality {
                    continue;
                }
                let &vs = self.vstar.get(ordinal)?;
                let c = ts.task_row_full(i)?;
                let d = dot_fixed(c, df);
                if !visit(lo - vs, hi - vs, dot_fixed(c, xf), d, Which::Frozen(i), row) {
                    return None;
                }
                ordinal += 1;
                row += 1;
            }
            out.frozen = ordinal;
        }
        if self.n_hard_ineq > 0 {
            for i in 0..ts.hard_rows() {
                let (lo, hi) = ts.hard_bounds(i).ok()?;
                if lo == hi {
                    continue;
                }
                let c = ts.hard_row_full(i)?.0;
                let d = dot_fixed(c, df);
                if !visit(lo, hi, dot_fixed(c, xf), d, Which::Hard(i), row) {
                    return None;
                }
                row += 1;
            }
        }
        for &j in self.bounded.iter().take(self.n_bounded.min(NX)) {
            let (lo, hi) = ts.bounds(j).ok()?;
            let (&v, &d) = (xf.get(j)?, df.get(j)?);
            if !visit(lo, hi, v, d, Which::Bound(j), row) {
                return None;
            }
            row += 1;
        }
        Some(out)
    }

    /// [`Reduced::direct`]'s minimiser for `k < r` rows: `u = -B'y`, `(BB' + eps W^-1) y = e`
    /// (`k <= 8`) into `u`, with the factor of `BB' + eps W^-1` into `sm` (for `k = 1` the
    /// number itself) and the linear term `f = B'We` into `f` (`u` and `f` arrive zero), when
    /// every row is an equality of positive weight and the entries are in range; `false`
    /// otherwise.
    fn minimiser_by_rows<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        sm: &mut [[T; EQ_BLOCK]; EQ_BLOCK],
        u: &mut [T; NX],
        f: &mut [T; NX],
    ) -> bool {
        let k = carry.rows.len();
        if k > EQ_BLOCK {
            return false;
        }
        let eps = s.regularization;
        let kk = k.min(EQ_BLOCK);
        // B's rows (in `eq_rows`, zero beyond `r`), e, and S = B B' + eps W^-1 (lower part).
        let mut e = [T::zero(); EQ_BLOCK];
        for (slot, ((b, wk), ek)) in self
            .eq_rows
            .iter_mut()
            .zip(self.eq_w.iter_mut())
            .zip(e.iter_mut())
            .enumerate()
            .take(kk)
        {
            let i = carry.rows.start + slot;
            let Ok((kind, w, lo, _)) = ts.task_row_info(i) else {
                return false;
            };
            if kind != RowKind::Equality || !(w > T::zero()) {
                return false;
            }
            let Some(a) = ts.task_row_full(i) else {
                return false;
            };
            self.basis.project(a, b);
            *wk = w;
            *ek = dot_fixed(a, &self.x.data.0[0]) - lo;
        }
        // The bound `build` would compute on the QP's entries (`H` up to `eps + sum w |b|^2`,
        // `f` up to `sum |w e| |b| <= sum |w e| max(1, |b|^2)`): a level whose QP the solver
        // would check entry by entry, and may refuse, is left to it.
        let mut bound = eps;
        for (i, (si, bi)) in sm.iter_mut().zip(self.eq_rows.iter()).enumerate().take(kk) {
            for (sip, bp) in si.iter_mut().zip(self.eq_rows.iter()).take(i + 1) {
                *sip = dot_fixed(&bi.data.0[0], &bp.data.0[0]);
            }
            if let (Some(d), Some(&w), Some(&ei)) = (si.get_mut(i), self.eq_w.get(i), e.get(i)) {
                bound += w * *d + (w * ei).abs() * d.larger(T::one());
                *d += eps / w;
            }
        }
        if !(bound <= s.qp.max_abs_input * T::c(0.5)) {
            return false;
        }
        let mut y = e;
        if kk == 1 {
            // One row (a joint limit, one TCP axis): `y = e / s`, `s` kept unfactored.
            let d = sm[0][0];
            if !(d > T::zero() && d.finite()) {
                return false;
            }
            y[0] = e[0] / d;
        } else if factor_leading(sm, kk) {
            substitute_leading(sm, &mut y, kk);
        } else {
            return false;
        }
        // u = -B' y, f = B'W e (both arrive zero).
        for (((b, &yk), &w), &ek) in self.eq_rows.iter().zip(&y).zip(&self.eq_w).zip(&e).take(kk) {
            axpy_fixed(u, -yk, &b.data.0[0]);
            axpy_fixed(f, w * ek, &b.data.0[0]);
        }
        true
    }

    /// Writes into `self.qp` the QP over `u` (dimension `basis.dim()`) and the slacks of the
    /// soft rows in `carry.rows`:
    ///
    /// ```text
    /// min  sum_eq rows w (a'(x* + N u) - b)^2 + sum_soft rows w v^2 + eps ||[u; v]||^2
    /// s.t. lo <= c'(x* + N u) + v <= hi                 (soft rows of carry.rows)
    ///      lo - v*_j <= c_j'(x* + N u) <= hi - v*_j     (soft rows of carry.frozen)
    ///      hard inequality rows and bounds on x* + N u
    /// ```
    ///
    /// (objective halved as `1/2 z'Hz + f'z`). With `carry.clamp` every interval except the
    /// carried soft rows' is widened to contain `u = 0`; `relax` widens all of them.
    ///
    /// With nothing free (`basis.dim() == 0` and no soft row carried) the QP has one dummy
    /// variable with curvature `eps` that no row touches: every constraint is a zero row
    /// whose interval says whether `x*` satisfies it, so the QP still records the cycle (it
    /// is solved by `z = 0`).
    ///
    /// `ts` is the task stack of the last [`Reduced::start`], whose list of bounded variables
    /// and count of hard inequality rows this uses.
    pub fn build<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        relax: T,
    ) -> Result<(), InputError> {
        let part = self.build_objective(ts, s, carry, relax)?;
        self.build_constraints(ts, s, carry, part)
    }

    /// The first part of [`Reduced::build`]: sizes the QP, writes `f`, the lower triangle
    /// of `H`'s leading `r x r` block (without the regularisation) and the level's own soft
    /// rows; [`Reduced::build_constraints`] completes it. In between, `H`'s block and `f` are
    /// the level's objective, which [`Reduced::direct_objective`] reads.
    pub fn build_objective<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        relax: T,
    ) -> Result<Part<T>, InputError> {
        // `nx <= NX` (TaskStack); clamped so that the compiler sees it.
        let nx = ts.nx().min(NX);
        let r = self.basis.dim();
        self.entry_bound = T::INFINITY;
        // The soft rows here and frozen (none to look for in a stack without any).
        let soft = |i: &usize| ts.row_kind(*i) == Some(RowKind::SoftInequality);
        let (soft_here, soft_frozen) = if ts.soft_rows() > 0 {
            (
                carry.rows.clone().filter(soft).count(),
                carry.frozen.clone().filter(soft).count(),
            )
        } else {
            (0, 0)
        };
        // The hard inequality rows and the variables with a finite bound (counted and
        // listed by `start`), of this solve's task stack.
        let n_bounded = self.n_bounded.min(NX);
        let m = soft_here + soft_frozen + self.n_hard_ineq + n_bounded;
        // One dummy variable when nothing is free (a QP has at least one variable).
        let nz = (r + soft_here).max(1);
        if nz > NQ || m > MQ {
            return Err(InputError::new(
                "levels",
                carry.level,
                InputErrorKind::Capacity,
            ));
        }
        // Every row below is written over its whole length and, with tasks' coordinates and
        // no slack, H's leading block by `add_gram` and the mirror: nothing to clear first.
        // Slack columns (and the dummy variable) take the clearing reset.
        let writes_all = soft_here == 0 && r > 0;
        self.qp.resize(nz, m, !writes_all)?;
        let xs = self.x;
        let xsl = &xs.as_slice()[..nx];
        let mut row = 0;
        let mut col = r;
        // Equality rows waiting in `eq_rows` for the Gram update of H, and whether one
        // update has written H's block yet (the first assigns, later ones add).
        let mut pending = 0;
        let mut gram_started = false;
        // The entry bound's terms ([`Reduced::entry_bound`]), each a sum of magnitudes: `H`'s
        // entries are at most `sum |w| |â|^2` over the equality rows plus the diagonal's
        // additions, `f`'s at most `sum |w e| |â|`, `A`'s at most the root of the sum of its
        // rows' squared norms, or 1 (a slack). A NaN or infinity anywhere carries through.
        let (mut hsum, mut fsum, mut a2sum) = (s.regularization, T::zero(), T::zero());
        for i in carry.rows.clone() {
            let a = ts.task_row(i);
            let (kind, w, lo, hi) = ts.task_row_info(i)?;
            let ax = dot_cap::<T, NX>(a, xsl);
            match kind {
                RowKind::Equality => {
                    // Slot `pending` of the block (`pending < EQ_BLOCK`: a full block is
                    // added to H at once below).
                    let (Some(ahat), Some(wk)) =
                        (self.eq_rows.get_mut(pending), self.eq_w.get_mut(pending))
                    else {
                        break;
                    };
                    self.basis.project(a, ahat);
                    *wk = w;
                    // f += w e â (`project` zeroes â beyond `r`: whole columns of the
                    // compile-time length, unrolled; the extra entries add zero).
                    let we = w * (ax - lo);
                    let f = &mut self.qp.f.data.0[0];
                    let mut n2 = T::zero();
                    for (fp, &ap) in f.iter_mut().zip(ahat.data.0[0].iter()) {
                        *fp += we * ap;
                        n2 += ap * ap;
                    }
                    hsum += w.abs() * n2;
                    fsum += we.abs() * n2.root();
                    pending += 1;
                    if pending == EQ_BLOCK {
                        let h = &mut self.qp.h.data.0;
                        add_gram::<T, NX, NQ, EQ_BLOCK>(
                            h,
                            &self.eq_rows,
                            &self.eq_w,
                            r,
                            !gram_started,
                        );
                        gram_started = true;
                        pending = 0;
                    }
                }
                RowKind::SoftInequality => {
                    self.basis.project(a, &mut self.ahat);
                    // `col < r + soft_here <= NQ` (checked above); set_a refuses it otherwise.
                    let h = &mut self.qp.hessian_mut().data.0;
                    if let Some(d) = h.get_mut(col).and_then(|c| c.get_mut(col)) {
                        *d += w;
                    }
                    hsum += w.abs();
                    a2sum += self.set_projected_row(row)?;
                    self.qp.set_a(row, col, T::one())?;
                    // The carried soft rows are not clamped: their slack absorbs violation.
                    self.qp
                        .set_row_bounds(row, lo - ax - relax, hi - ax + relax)?;
                    row += 1;
                    col += 1;
                }
            }
        }
        // The last, partial block, as a block of 2, 4 or 8 slots (the fewest that hold it):
        // the unused slots are zero (weight and entries, so that no stale entry meets a zero
        // weight) and add nothing.
        if pending > 0 || !gram_started {
            let slots = if pending <= 2 {
                2
            } else if pending <= 4 {
                4
            } else {
                EQ_BLOCK
            };
            // (Fixed-length loops with a test: no runtime-length iterator adapters.)
            for (k, (row, wk)) in self
                .eq_rows
                .iter_mut()
                .zip(self.eq_w.iter_mut())
                .enumerate()
            {
                if k >= pending && k < slots {
                    *row = zero_matrix();
                    *wk = T::zero();
                }
            }
            let (h, rows, w) = (&mut self.qp.h.data.0, &self.eq_rows, &self.eq_w);
            match slots {
                2 => add_gram::<T, NX, NQ, 2>(h, rows, w, r, !gram_started),
                4 => add_gram::<T, NX, NQ, 4>(h, rows, w, r, !gram_started),
                _ => add_gram::<T, NX, NQ, EQ_BLOCK>(h, rows, w, r, !gram_started),
            }
        }
        Ok(Part {
            row,
            hsum,
            fsum,
            a2sum,
            relax,
        })
    }

    /// The rest of [`Reduced::build`] after [`Reduced::build_objective`] (whose `part` it
    /// takes): the frozen soft rows, the hard inequality rows and the bounds, `H`'s mirror and
    /// regularisation, and the entry bound.
    pub fn build_constraints<const NR: usize, const NH: usize, const NL: usize>(
        &mut self,
        ts: &TaskStack<T, NX, NR, NH, NL>,
        s: &WbcSettings<T>,
        carry: &Carry,
        part: Part<T>,
    ) -> Result<(), InputError> {
        let Part {
            mut row,
            hsum,
            fsum,
            mut a2sum,
            relax,
        } = part;
        // `nx <= NX` (TaskStack); clamped so that the compiler sees it.
        let nx = ts.nx().min(NX);
        let r = self.basis.dim();
        let nz = self.qp.n();
        let soft = |i: &usize| ts.row_kind(*i) == Some(RowKind::SoftInequality);
        let soft_frozen = if ts.soft_rows() > 0 {
            carry.frozen.clone().filter(soft).count()
        } else {
            0
        };
        let hard_rows = if self.n_hard_ineq > 0 {
            ts.hard_rows()
        } else {
            0
        };
        let hard_ineq = (0..hard_rows).filter(|&i| !ts.hard_is_equality(i));
        let n_bounded = self.n_bounded.min(NX);
        let xs = self.x;
        let xsl = &xs.as_slice()[..nx];
        let interval = |lo: T, hi: T, v: T| step_interval(lo, hi, v, relax, carry.clamp);
        // Soft rows of higher levels, with their slacks frozen (16d).
        let mut ordinal = 0;
        let frozen = if soft_frozen > 0 {
            carry.frozen.clone()
        } else {
            0..0
        };
        for i in frozen {
            let (kind, _, lo, hi) = ts.task_row_info(i)?;
            if kind != RowKind::SoftInequality {
                continue;
            }
            let a = ts.task_row(i);
            self.basis.project(a, &mut self.ahat);
            // `ordinal < soft_frozen <= m <= MQ` (checked above).
            let Some(&v) = self.vstar.get(ordinal) else {
                return Err(InputError::new(
                    "levels",
                    carry.level,
                    InputErrorKind::Capacity,
                ));
            };
            let (l, h) = interval(lo - v, hi - v, dot_cap::<T, NX>(a, xsl));
            self.prune_projected(dot_cap::<T, NX>(a, a), s.rank_tol);
            a2sum += self.set_projected_row(row)?;
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
            ordinal += 1;
        }
        for i in hard_ineq {
            let c = ts.hard_row(i);
            let (lo, hi) = ts.hard_bounds(i)?;
            self.basis.project(c, &mut self.ahat);
            let (l, h) = interval(lo, hi, dot_cap::<T, NX>(c, xsl));
            self.prune_projected(dot_cap::<T, NX>(c, c), s.rank_tol);
            a2sum += self.set_projected_row(row)?;
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        for k in 0..n_bounded {
            let j = self.bounded[k];
            let (lo, hi) = ts.bounds(j)?;
            let xj = xsl.get(j).copied().unwrap_or(T::zero());
            let (l, h) = interval(lo, hi, xj);
            // Row j of N straight into the QP's row (`row < m`, counted above), pruned as
            // `prune_projected` prunes (a bound's normal has norm 1).
            let Some(dst) = self.qp.at.data.0.get_mut(row) else {
                return Err(InputError::new("A", row * nz, InputErrorKind::Length));
            };
            let n2 = self.basis.row_into(j, dst);
            if n2 <= s.rank_tol * s.rank_tol {
                dst.fill(T::zero());
            }
            a2sum += n2;
            self.qp.set_row_bounds(row, l, h)?;
            row += 1;
        }
        // Mirror the lower triangle of the tasks' block into the upper one (the slacks'
        // columns are diagonal) and regularise the diagonal.
        let h = &mut self.qp.h.data.0;
        let rr = r.min(NQ);
        for q in 0..rr {
            for p in q + 1..rr {
                h[p][q] = h[q][p];
            }
        }
        for (p, c) in h.iter_mut().enumerate().take(nz) {
            c[p] += s.regularization;
        }
        self.entry_bound = hsum + fsum + a2sum.root() + T::one();
        Ok(())
    }

    /// Zeroes the projected normal `ahat = N'c` of a constraint row `c` (`c_norm2 = |c|^2`)
    /// when `|ahat| <= rank_tol * max(1, |c|)`: the nullspace basis is only resolved to that
    /// tolerance (the rank test of `NullspaceBasis::eliminate`), so such a row is constant
    /// over the nullspace, and its round-off (e.g. `1e-17` where the higher tasks fix a
    /// torque exactly) must not become a constraint: with an interval clamped to end at 0 it
    /// would forbid a whole direction. A zero row is then checked by the QP solver against its
    /// interval alone.
    fn prune_projected(&mut self, c_norm2: T, rank_tol: T) {
        let a2 = self.ahat.iter().fold(T::zero(), |acc, v| acc + *v * *v);
        if a2 <= rank_tol * rank_tol * c_norm2.larger(T::one()) {
            self.ahat.fill(T::zero());
        }
    }

    /// Row `row` of the QP's `A` over its whole storage: `ahat` (zero beyond `r`), then
    /// zeros (the slack columns; `set_a` marks a row's own slack after this); returns the
    /// row's squared norm.
    fn set_projected_row(&mut self, row: usize) -> Result<T, InputError> {
        let (n, m) = (self.qp.n(), self.qp.m());
        let Some(dst) = self.qp.at.data.0.get_mut(row).filter(|_| row < m) else {
            // The flat index of the row's first entry.
            return Err(InputError::new("A", row * n, InputErrorKind::Length));
        };
        // Loops of the compile-time lengths (unrolled), not a copy of the runtime length `r`
        // (a call to the target's `memcpy`, dearer than the copy at these sizes).
        let ahat = &self.ahat.data.0[0];
        let mut n2 = T::zero();
        for (i, d) in dst.iter_mut().enumerate() {
            *d = ahat.get(i).copied().unwrap_or(T::zero());
            n2 += *d * *d;
        }
        Ok(n2)
    }
}

/// Distance of soft row `r`'s value at `x` to its interval (`v` with `lo <= a'x + v <= hi`,
/// smallest `|v|`).
pub(crate) fn soft_distance<
    T: Real,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &TaskStack<T, NX, NR, NH, NL>,
    r: usize,
    x: &[T],
) -> T {
    let Ok((_, _, lo, hi)) = ts.task_row_info(r) else {
        return T::zero();
    };
    let ax = dot_cap::<T, NX>(ts.task_row(r), x);
    if ax < lo {
        lo - ax
    } else if ax > hi {
        hi - ax
    } else {
        T::zero()
    }
}

/// The interval a level QP gives a row whose value at `x*` is `v`, shifted to the step
/// `N u`: `[lo - v - relax, hi - v + relax]`, widened to contain 0 with `clamp` (HQP from
/// the second level on).
#[inline(always)]
fn step_interval<T: Real>(lo: T, hi: T, v: T, relax: T, clamp: bool) -> (T, T) {
    let (mut l, mut h) = (lo - v - relax, hi - v + relax);
    if clamp {
        l = l.smaller(T::zero());
        h = h.larger(T::zero());
    }
    (l, h)
}

/// The Cholesky factorisation `S = L L'` of the leading `k x k` block of `s` (its lower
/// triangle, overwritten by `L`); `false` for a pivot that is not positive and finite. Not
/// inlined: the direct solves' systems above 4 x 4 (the Panda's pose) and the held
/// constraints' Gram matrices keep their own size in runtime loops, and the code stays small.
#[inline(never)]
fn factor_leading<T: Real, const K: usize>(s: &mut [[T; K]; K], k: usize) -> bool {
    cholesky_factor(s, k.min(K))
}

/// [`factor_leading`] of the whole `K x K` matrix: with the compile-time size the loops
/// unroll (the arm's systems, padded to 4 x 4 with the identity).
#[inline(never)]
fn factor_all<T: Real, const K: usize>(s: &mut [[T; K]; K]) -> bool {
    cholesky_factor(s, K)
}

/// `y <- S^-1 y` with the factor of [`factor_leading`] over the leading `k x k` block.
#[inline(never)]
fn substitute_leading<T: Real, const K: usize>(l: &[[T; K]; K], y: &mut [T; K], k: usize) {
    cholesky_substitute(l, y, k.min(K))
}

/// [`substitute_leading`] over the whole `K x K` factor (unrolled, as [`factor_all`]).
#[inline(never)]
fn substitute_all<T: Real, const K: usize>(l: &[[T; K]; K], y: &mut [T; K]) {
    cholesky_substitute(l, y, K)
}

/// The factorisation of [`factor_leading`] and [`factor_all`], `k <= K`.
#[inline(always)]
fn cholesky_factor<T: Real, const K: usize>(s: &mut [[T; K]; K], k: usize) -> bool {
    let k = k.min(K);
    for j in 0..k {
        let mut d = s[j][j];
        for p in 0..j {
            d -= s[j][p] * s[j][p];
        }
        if !(d > T::zero() && d.finite()) {
            return false;
        }
        let l = d.root();
        s[j][j] = l;
        for i in j + 1..k {
            let mut v = s[i][j];
            for p in 0..j {
                v -= s[i][p] * s[j][p];
            }
            s[i][j] = v / l;
        }
    }
    true
}

/// The two triangular solves with a factor `L` (`L L' y = b`, `y` holding `b`), `k <= K`.
#[inline(always)]
fn cholesky_substitute<T: Real, const K: usize>(l: &[[T; K]; K], y: &mut [T; K], k: usize) {
    let k = k.min(K);
    for i in 0..k {
        for p in 0..i {
            y[i] -= l[i][p] * y[p];
        }
        y[i] /= l[i][i];
    }
    for i in (0..k).rev() {
        for p in i + 1..k {
            y[i] -= l[p][i] * y[p];
        }
        y[i] /= l[i][i];
    }
}

/// `u[..r] = G^-1 beta` for the `r x r` system of the held rows' first `r` entries and their
/// sides (`r <= HELD_MAX`), by Gaussian elimination with partial pivoting; `false` (`u`
/// unchanged) for a pivot that is zero or not finite.
#[inline(never)]
fn vertex<T: Real, const NX: usize>(
    held: &[Held<T, NX>; HELD_MAX],
    r: usize,
    u: &mut [T; NX],
) -> bool {
    let r = r.min(HELD_MAX);
    let mut a = [[T::zero(); HELD_MAX]; HELD_MAX];
    let mut b = [T::zero(); HELD_MAX];
    for ((ai, bi), hd) in a.iter_mut().zip(b.iter_mut()).zip(held).take(r) {
        for (aij, &g) in ai.iter_mut().zip(&hd.g).take(r) {
            *aij = g;
        }
        *bi = hd.target;
    }
    // Every loop runs over a range with the compile-time end `HELD_MAX` and stops at `r`:
    // no index check is left at any `opt-level`, and no work is done past `r`.
    for c in 0..HELD_MAX {
        if c >= r {
            break;
        }
        let mut p = c;
        for i in c + 1..HELD_MAX {
            if i >= r {
                break;
            }
            if a[i][c].abs() > a[p][c].abs() {
                p = i;
            }
        }
        a.swap(c, p);
        b.swap(c, p);
        let d = a[c][c];
        if !(d != T::zero() && d.finite()) {
            return false;
        }
        for i in c + 1..HELD_MAX {
            if i >= r {
                break;
            }
            let m = a[i][c] / d;
            for j in c..HELD_MAX {
                if j >= r {
                    break;
                }
                let v = a[c][j];
                a[i][j] -= m * v;
            }
            let v = b[c];
            b[i] -= m * v;
        }
    }
    let mut x = [T::zero(); HELD_MAX];
    for i in (0..HELD_MAX).rev() {
        if i >= r {
            continue;
        }
        let mut v = b[i];
        for j in i + 1..HELD_MAX {
            if j >= r {
                break;
            }
            v -= a[i][j] * x[j];
        }
        x[i] = v / a[i][i];
    }
    if !x.iter().all(|v| v.finite()) {
        return false;
    }
    for (ui, &xi) in u.iter_mut().zip(&x).take(r) {
        *ui = xi;
    }
    true
}

/// At most this many constraints one direct solve holds at a side ([`Reduced::conclude`]):
/// the arm's four torque limits; a level that needs more is the QP's.
const HELD_MAX: usize = 4;

/// A constraint a direct solve holds at its side: its QP row (`row`, among the QP's rows),
/// the side (`upper`) and its value `target` over the basis, the row's value `g'u` at the
/// current point with the magnitude of that product's terms `sum |g_k u_k|`, the row `g`
/// over the basis and `w = H^-1 g`.
#[derive(Clone, Copy, Debug)]
struct Held<T, const NX: usize> {
    row: usize,
    upper: bool,
    target: T,
    value: T,
    terms: T,
    g: [T; NX],
    w: [T; NX],
}

impl<T: Real, const NX: usize> Held<T, NX> {
    /// An unused slot (all zero bits, so that a formulation's `const` initial state stays in
    /// `.bss`; only the first `held` slots of a pass are read).
    const NONE: Self = Self {
        row: 0,
        upper: false,
        target: T::ZERO,
        value: T::ZERO,
        terms: T::ZERO,
        g: [T::ZERO; NX],
        w: [T::ZERO; NX],
    };
}

/// The direct solves' workspace: the constraints held at a side. Kept in the formulation,
/// not on the stack, so that nothing is cleared per solve.
#[derive(Clone, Debug)]
pub(crate) struct DirectWork<T, const NX: usize> {
    held: [Held<T, NX>; HELD_MAX],
}

impl<T: Real, const NX: usize> DirectWork<T, NX> {
    /// Empty (`const`, for the formulations' `const fn new`).
    pub const fn new() -> Self {
        Self {
            held: [Held::NONE; HELD_MAX],
        }
    }
}

/// Which constraint of the task stack a QP row is.
#[derive(Clone, Copy, Debug)]
enum Which {
    /// A frozen soft row: task row `i`.
    Frozen(usize),
    /// Hard inequality row `i`.
    Hard(usize),
    /// The bound of variable `j`.
    Bound(usize),
}

/// The most violated interval of [`Reduced::scan`]: QP row, side, the side's value over the
/// basis, and the constraint.
#[derive(Clone, Copy, Debug)]
struct Candidate<T> {
    row: usize,
    upper: bool,
    target: T,
    which: Which,
}

/// What [`Reduced::scan`] found.
#[derive(Clone, Copy, Debug)]
struct Scan<T> {
    violated: Option<Candidate<T>>,
    /// The held constraints' largest violation (0 when none is outside).
    worst: T,
    /// The frozen soft rows the QP would carry.
    frozen: usize,
}

/// The curvature `H` of a directly solved level QP, as each path holds it.
trait Curvature<T: Real, const NX: usize> {
    /// `v <- H^-1 v` (`v` zero beyond the basis' dimension, and so is the result).
    fn solve(&self, v: &mut [T; NX]);
    /// `out = H v` (`out` arrives zero).
    fn times(&self, v: &[T; NX], out: &mut [T; NX]);
}

/// `H` as its `r x r` block (padded to `K x K` with the identity) and its Cholesky factor:
/// the Hessian path.
struct GramCurvature<T, const K: usize> {
    l: [[T; K]; K],
    h: [[T; K]; K],
    r: usize,
}

impl<T: Real, const K: usize> GramCurvature<T, K> {
    /// All zero, for [`Reduced::objective_minimiser`] to fill.
    const ZERO: Self = Self {
        l: [[T::ZERO; K]; K],
        h: [[T::ZERO; K]; K],
        r: 0,
    };

    /// `y <- H^-1 y` over the padded `K` entries.
    fn substitute(&self, y: &mut [T; K]) {
        if K <= 4 {
            substitute_all(&self.l, y);
        } else {
            substitute_leading(&self.l, y, self.r);
        }
    }
}

impl<T: Real, const K: usize, const NX: usize> Curvature<T, NX> for GramCurvature<T, K> {
    fn solve(&self, v: &mut [T; NX]) {
        let mut y = [T::zero(); K];
        for (yi, &vi) in y.iter_mut().zip(v.iter()).take(self.r) {
            *yi = vi;
        }
        self.substitute(&mut y);
        for (vi, &yi) in v.iter_mut().zip(&y).take(self.r) {
            *vi = yi;
        }
    }

    fn times(&self, v: &[T; NX], out: &mut [T; NX]) {
        for (i, o) in out.iter_mut().enumerate().take(self.r.min(K)) {
            let mut acc = T::zero();
            for (j, &vj) in v.iter().enumerate().take(self.r.min(K)) {
                acc += if j <= i { self.h[i][j] } else { self.h[j][i] } * vj;
            }
            *o = acc;
        }
    }
}

/// `H = B'WB + eps I` as the level's `k` projected rows `B`, their weights and the factor of
/// `S = BB' + eps W^-1` (for `k = 1` the number `S` itself): the rows path.
struct RowsCurvature<'a, T: Real, const NX: usize> {
    rows: &'a [SVector<T, NX>; EQ_BLOCK],
    w: &'a [T; EQ_BLOCK],
    fac: &'a [[T; EQ_BLOCK]; EQ_BLOCK],
    k: usize,
    eps: T,
}

impl<T: Real, const NX: usize> Curvature<T, NX> for RowsCurvature<'_, T, NX> {
    /// Woodbury: `H^-1 v = (v - B' S^-1 B v) / eps`.
    fn solve(&self, v: &mut [T; NX]) {
        let mut t = [T::zero(); EQ_BLOCK];
        for (tk, b) in t.iter_mut().zip(self.rows).take(self.k) {
            *tk = dot_fixed(&b.data.0[0], v);
        }
        if self.k == 1 {
            t[0] /= self.fac[0][0];
        } else {
            substitute_leading(self.fac, &mut t, self.k);
        }
        for (b, &tk) in self.rows.iter().zip(&t).take(self.k) {
            axpy_fixed(v, -tk, &b.data.0[0]);
        }
        let inv = T::one() / self.eps;
        for vi in v.iter_mut() {
            *vi *= inv;
        }
    }

    /// `H v = B'W(B v) + eps v`.
    fn times(&self, v: &[T; NX], out: &mut [T; NX]) {
        for (b, &w) in self.rows.iter().zip(self.w).take(self.k) {
            let b = &b.data.0[0];
            axpy_fixed(out, w * dot_fixed(b, v), b);
        }
        axpy_fixed(out, self.eps, v);
    }
}

/// `a . b` for vectors over the basis, zero from entry `r` on: with `half` (`r <= K / 2`)
/// over the first `K / 2` entries only (the products left out are exact zeros: the same sum),
/// else over all `K`; both compile-time lengths, unrolled.
#[inline(always)]
fn dot_basis<T: Real, const K: usize>(a: &[T; K], b: &[T; K], half: bool) -> T {
    let mut s = T::zero();
    if half {
        for i in 0..K / 2 {
            s += a[i] * b[i];
        }
    } else {
        for i in 0..K {
            s += a[i] * b[i];
        }
    }
    s
}

/// `y += alpha x` for vectors over the basis, as [`dot_basis`] (entries past `K / 2` of `x`
/// are zero with `half`, so `y`'s stay as they are).
#[inline(always)]
fn axpy_basis<T: Real, const K: usize>(y: &mut [T; K], alpha: T, x: &[T; K], half: bool) {
    if half {
        for i in 0..K / 2 {
            y[i] += alpha * x[i];
        }
    } else {
        for i in 0..K {
            y[i] += alpha * x[i];
        }
    }
}

/// `sum |a_i| |b_i|` for vectors over the basis, as [`dot_basis`].
#[inline(always)]
fn abs_dot_basis<T: Real, const K: usize>(a: &[T; K], b: &[T; K], half: bool) -> T {
    let mut t = T::zero();
    if half {
        for i in 0..K / 2 {
            t += a[i].abs() * b[i].abs();
        }
    } else {
        for i in 0..K {
            t += a[i].abs() * b[i].abs();
        }
    }
    t
}

/// Equality rows per Gram update of `H` (the arm's and the Panda's levels have at most 7).
const EQ_BLOCK: usize = 8;

/// `H += sum_k w_k â_k â_k'` (`assign`: `H =`) over the first `K` rows of a block of
/// projected rows (weights `w`), lower triangle of the leading `r x r` block (column `q`, rows
/// `q..r`). Each entry is summed in row order with the products formed as `(w a_q) a_p`: the
/// same terms, added in the same order, as one rank-one update per row (zero slots add zero),
/// with one load and store of an entry per block instead of per row, and only the
/// `r (r + 1) / 2` entries that exist. (One instance per block size `K`: with the count a
/// runtime value the optimiser unrolled the whole triangle for every count, 14 KB of flash
/// for the arm's 8 x 8 block.)
fn add_gram<T: Real, const NX: usize, const NQ: usize, const K: usize>(
    h: &mut [[T; NQ]; NQ],
    rows: &[SVector<T, NX>; EQ_BLOCK],
    w: &[T; EQ_BLOCK],
    r: usize,
    assign: bool,
) {
    let r = r.min(NQ).min(NX);
    // The block's first `K` rows (`K <= EQ_BLOCK` at every call).
    let rows = rows.first_chunk::<K>();
    let w = w.first_chunk::<K>();
    let (Some(rows), Some(w)) = (rows, w) else {
        return;
    };
    for q in 0..r {
        // `w_k a_k[q]`, once per column.
        let mut wa = [T::zero(); K];
        for ((x, &wk), a) in wa.iter_mut().zip(w).zip(rows) {
            *x = wk * a.data.0[0][q];
        }
        let hc = &mut h[q];
        for p in q..r {
            let mut acc = if assign { T::zero() } else { hc[p] };
            for (&x, a) in wa.iter().zip(rows) {
                acc += x * a.data.0[0][p];
            }
            hc[p] = acc;
        }
    }
}
