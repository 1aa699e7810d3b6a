//! Settings and per-level diagnostics shared by the WQP and HQP formulations.

use crate::qp::{InputError, InputErrorKind, Settings, Status};
use crate::Real;

/// Settings of a multi-task formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WbcSettings<T> {
    /// The QP solver's settings, used for every QP. Default [`Settings::default`] except
    /// `singular_tol`: `1e-12` (f64, unchanged) and `1e-7` (f32, where the solver's own
    /// default is `1e-6`); see [`WbcSettings::regularization`] for why.
    pub qp: Settings<T>,
    /// Regularisation `eps` of every QP: `+ eps ||z||^2` over its free variable (the spec's
    /// `1e-6`, in both types: it is part of the benchmark). Must be `> 0`: it is what makes
    /// every formulation QP strictly convex (a level whose rows depend on the levels above,
    /// e.g. a repeated task or a TCP row at a kinematic singularity, has no other curvature
    /// in those directions, and its minimiser would not be unique). Default `1e-6`.
    ///
    /// The solver takes a Cholesky pivot `<= qp.singular_tol * H_ii` (against its own
    /// diagonal entry) for a singular `H` and then runs its slow proximal rounds. A pivot of a
    /// formulation QP is never below `eps` in exact arithmetic, and a partially dependent
    /// level puts it next to diagonal entries of ~1, so the threshold must sit below `eps`: in
    /// f64 `1e-12` is far below. In f32 the solver's default `1e-6` would *equal* `eps` (such
    /// levels taken as singular, proximal rounds converging at a rate
    /// `rho / (rho + eps) = 0.999` per round), so the formulations'
    /// f32 default is `1e-7`: f32 computes a pivot `H_ii - sum l_ik^2` of a matrix with
    /// `H_ii ~ 1` to a few unit round-offs (`u = 6e-8`), i.e. about `1e-7`, so a pivot
    /// of `eps = 1e-6` is resolved and one below `1e-7` is round-off. Unit-weight levels of
    /// unit-scale rows (the arm's HQP levels, whose rows are projected onto an orthonormal
    /// basis) keep `max H_ii` near 1; a level with `max H_ii` above ~10 (heavy weights)
    /// resolves `eps` only when `eps > 1e-7 max H_ii`, which needs a larger `regularization`.
    pub regularization: T,
    /// Rank tolerance: a row `a` counts as independent of the rows eliminated before it (and
    /// is eliminated from the nullspace basis) when its projection `N'a` onto the basis left
    /// has norm above `rank_tol * max(1, |a|)`; the same test, relative to each row's own norm,
    /// drops dependent rows in GHC's and RHP's Gram-Schmidt and zeroes projected constraint
    /// rows. Default `1e-9` (f64), `1e-5` (f32).
    pub rank_tol: T,
    /// A level `k >= 2` QP reported infeasible (degenerate round-off) is solved once more with
    /// its inequality bounds widened by this amount; if still infeasible the level keeps the
    /// previous solution. Default `1e-9` (f64), `1e-5` (f32).
    pub infeasible_relax: T,
    /// Tolerance on priority-matrix entries (the host's GHC and RHP): two entries closer than
    /// this are equal (RHP: a task enters a level only when its entry changes by more), and
    /// GHC's `alpha_ij + alpha_ji` may miss 1 by this much. Default `1e-9` (the spec's
    /// threshold; f64), `1e-6` (f32, a few units in the last place of an entry near 1).
    pub priority_tol: T,
    /// Direct solves: a QP of equality task rows only (no soft rows), an HQP-nullspace level
    /// or WQP's one QP, is first solved in closed form, its unconstrained minimiser through
    /// the smaller of two systems (the `rows x rows` one of its rows when they are fewer
    /// than the freedom `r` left, else the `r x r` Hessian, at most 8 x 8; `Reduced::direct`
    /// in the source, no QP completed). Where that point leaves an interval the QP would
    /// carry (a bound, a hard inequality, a frozen soft row of a higher level), the most
    /// violated constraint is held at its side and the point solved again with it as an
    /// equality, up to 4 held constraints (a dual active-set pass in closed form, without
    /// drops). The point is taken when the QP's own tests accept it as the QP's optimum
    /// (inside every other interval, held ones at their sides, their multipliers of the
    /// side's sign, stationary within `qp.kkt_tol`), as on every cycle of the arm's scenario
    /// A that the firmware runs, torque limits and all; otherwise (more constraints, one that
    /// would have to be released, a dependent one) the QP is built and solved, the attempt
    /// having cost its factorisation and tests. `false` makes every solve a QP that `on_qp`
    /// (and `Wqp::qp`) sees: export and replay of every level. Default `true`.
    pub direct_solves: bool,
}

impl<T: Real> WbcSettings<T> {
    /// Checks every field against its documented range and names the first bad one
    /// ([`InputErrorKind::InvalidSetting`], index 0): the QP settings as
    /// [`Settings::validate`] does, named `"settings.qp.<name>"`; `regularization` finite and
    /// `> 0` (the formulations rely on it for strict convexity); `rank_tol` finite, `>= 0`
    /// and `< 1` (it compares a projection with the row: 1 or more would take every row for
    /// dependent); `infeasible_relax` and `priority_tol` finite and `>= 0`. Every formulation
    /// calls it at the start of a solve and returns [`Status::InvalidInput`] naming the field.
    pub fn validate(&self) -> Result<(), InputError> {
        self.qp.check(true)?;
        let (zero, one, max) = (T::zero(), T::one(), T::MAX);
        let bad = |field| Err(InputError::new(field, 0, InputErrorKind::InvalidSetting));
        // `v <= max` is false for NaN and +inf.
        if !(self.regularization > zero && self.regularization <= max) {
            return bad("settings.regularization");
        }
        if !(self.rank_tol >= zero && self.rank_tol < one) {
            return bad("settings.rank_tol");
        }
        if !(self.infeasible_relax >= zero && self.infeasible_relax <= max) {
            return bad("settings.infeasible_relax");
        }
        if !(self.priority_tol >= zero && self.priority_tol <= max) {
            return bad("settings.priority_tol");
        }
        Ok(())
    }

    /// Every field zero: `const` storage only (refused by [`WbcSettings::validate`], naming
    /// `settings.qp.max_iterations`); overwrite with [`WbcSettings::default`].
    pub(crate) const fn zeroed() -> Self {
        Self {
            qp: Settings::zeroed(),
            regularization: T::ZERO,
            rank_tol: T::ZERO,
            infeasible_relax: T::ZERO,
            priority_tol: T::ZERO,
            direct_solves: false,
        }
    }
}

impl<T: Real> Default for WbcSettings<T> {
    fn default() -> Self {
        Self {
            qp: Settings {
                singular_tol: T::pick(1e-12, 1e-7),
                ..Settings::default()
            },
            regularization: T::c(1e-6),
            rank_tol: T::pick(1e-9, 1e-5),
            infeasible_relax: T::pick(1e-9, 1e-5),
            priority_tol: T::pick(1e-9, 1e-6),
            direct_solves: true,
        }
    }
}

/// Diagnostics of one priority level, returned by value.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LevelReport<T> {
    /// Status of this level's QP (`Unsolved` when the level was skipped because no freedom
    /// was left, or for WQP, where one QP serves all levels).
    pub status: Status,
    /// Rank of the level's equality rows projected into the remaining nullspace: the degrees
    /// of freedom this level used.
    pub rank: u8,
    /// Dimension of the nullspace left for the levels below.
    pub nullspace_dim: u8,
    /// The level's weighted squared task residual at the final solution.
    pub residual: T,
    /// Euclidean norm of the level's soft-inequality slacks.
    pub slack_norm: T,
    /// Working-set changes of the level's QP.
    pub iterations: u32,
    /// `true` when the level's QP needed the widened-bounds retry or kept the previous solution.
    pub fallback: bool,
    /// Constraints in the level QP's final working set (for a level solved directly, the
    /// constraints it held at their sides; 0 for a skipped level).
    pub active: u8,
    /// `true` when the level's QP (WQP: the one QP of all levels) was solved directly, with
    /// no QP built ([`WbcSettings::direct_solves`]).
    pub direct: bool,
}

/// The outcome of one multi-task solve: the overall status and one report per level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcReport<T, const NL: usize> {
    /// `Optimal` when every solved QP was optimal; otherwise the first non-optimal level's
    /// status (the solution is still finite; see the formulation's docs).
    pub status: Status,
    /// Total working-set changes over all QPs.
    pub iterations: u32,
    /// Largest working-set changes of any one QP.
    pub max_level_iterations: u32,
    /// Time spent inside the QP solver, summed over the QPs, in ticks of the clock given to a
    /// `*_clocked` solve (0 with the plain solves), and the direct solves (`direct_solves`),
    /// taken or declined, which stand in for QPs. The rest
    /// of a control step is building the problem: the split of the paper's Fig. 9.
    pub solve_ticks: u64,
    /// Per-level diagnostics (`levels` entries are used).
    pub level: [LevelReport<T>; NL],
    /// Number of levels reported.
    pub levels: usize,
}

impl<T: Real, const NL: usize> WbcReport<T, NL> {
    /// Resets every field in place (no temporary: a report is a few hundred bytes), with
    /// `levels` levels reported.
    pub fn clear(&mut self, levels: usize) {
        self.status = Status::Unsolved;
        self.iterations = 0;
        self.max_level_iterations = 0;
        self.solve_ticks = 0;
        for l in self.level.iter_mut() {
            l.status = Status::Unsolved;
            l.rank = 0;
            l.nullspace_dim = 0;
            l.residual = T::zero();
            l.slack_norm = T::zero();
            l.iterations = 0;
            l.fallback = false;
        }
        self.levels = levels.min(NL);
    }
}

impl<T: Real, const NL: usize> WbcReport<T, NL> {
    /// The report of nothing solved (`Unsolved`, no level), the `Default`, as a constant: a
    /// report built from it is one block copy (all zero bits: one clear), not a store per
    /// field and level.
    pub const BLANK: Self = Self {
        status: Status::Unsolved,
        iterations: 0,
        max_level_iterations: 0,
        solve_ticks: 0,
        level: [LevelReport {
            status: Status::Unsolved,
            rank: 0,
            nullspace_dim: 0,
            residual: T::ZERO,
            slack_norm: T::ZERO,
            iterations: 0,
            fallback: false,
            active: 0,
            direct: false,
        }; NL],
        levels: 0,
    };
}

impl<T: Real, const NL: usize> Default for WbcReport<T, NL> {
    fn default() -> Self {
        Self::BLANK
    }
}
