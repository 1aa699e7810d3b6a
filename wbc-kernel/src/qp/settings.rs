//! Every tolerance and limit of the QP solver, in one place.

use super::status::{InputError, InputErrorKind};
use crate::Real;

/// Settings of [`QpSolver`](super::QpSolver). `Settings::default()` gives the documented
/// defaults for the scalar type (`f64` and `f32` columns below). Every solve checks them first
/// ([`Settings::validate`]): a field outside its range is refused by name, never used.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Settings<T> {
    /// Cap on working-set changes (adds and drops, over all proximal rounds).
    /// Default 1000 (both types). The solve never runs longer than this.
    pub max_iterations: u32,
    /// A constraint `a'x >= b` (a bound on `x_j`: `a = e_j`) counts as violated when `b - a'x`
    /// exceeds `primal_tol * (|b| + min(|a'x|, ||a||_1 xref)) + 2 eps sum_j |a_j x_j| +
    /// 16 n eps min(sides, max(sum_j |a_j x_j|, ||a||_1 xref'))`: relative to the
    /// constraint's side and value (as OSQP's `eps_rel max(|Ax|, |z|)`), never beyond the
    /// data's scale of `x` (`xref`, the largest finite bound or row side over the row's norm,
    /// at most the largest bound when every variable has both; for data with no finite
    /// non-zero side and a singular `H`, the proximal rounds' `||f||_inf / rho`), plus the
    /// round-off of the sum and of the sides (`sides` the larger finite `|lo|`, `|hi|`,
    /// `xref'` the data's scale without the constraint's own sides: a far side does not
    /// excuse a miss of the near one). A working-set member, held as an equality, may also
    /// miss by the round-off of a computed `x`, `n eps max(sum_j |a_j x_j|, ||a||_1 s)`, `s`
    /// the larger of its held side over its norm and the data's scale without the constraint
    /// that set `xref`. No absolute part: the test is the same when the variables, the rows
    /// or the bounds are scaled by any power of ten.
    /// Default `1e-9` (f64), `1e-5` (f32).
    pub primal_tol: T,
    /// A new constraint normal is linearly dependent on the working set when the part of
    /// `J'n` outside the working set has squared norm `<= dependency_tol * ||J'n||^2`, or
    /// (under `1e-6` of the norm in f64, `1e-2` in f32) no more than the round-off the working set's conditioning
    /// puts on it, `eps max_k ||R_k|| / |R_kk|` of `||J'n||` (relative, so the same for any
    /// scaling of the rows). Default `1e-20` (f64), `1e-10` (f32): squared, so about
    /// `1e-10` / `1e-5` in norm.
    pub dependency_tol: T,
    /// Equality rows join the working set before the first scan (a cold start finds them
    /// without a scan and a step each) when the part of `J'n` outside the set so far has
    /// squared norm `> install_tol * ||J'n||^2`, i.e. each costs the working set at most a
    /// factor `1 / sqrt(install_tol)` of conditioning. A nearly dependent one (a redundant
    /// copy, a row perturbed by round-off) is left to the iteration, which sets it aside when
    /// it is consistent and proves the problem infeasible when it is not.
    /// Default `1e-2` (both): a new row at least `0.1` of its norm off the others' span.
    pub install_tol: T,
    /// A violated constraint `n'x >= b` whose normal is a combination `n = sum_k r_k n_k` of
    /// working-set members (linearly dependent, and no partial step possible) is set aside as
    /// redundant, instead of reported infeasible, when its right-hand side is the same
    /// combination of theirs up to round-off: `b - sum_k r_k b_k <= tol` or `b - n'x <= tol`
    /// at the iterate (which satisfies the members), with `tol = redundancy_tol |b| +
    /// 16 n eps ||n||_2 min(xref, max(||x||_inf, |b| / ||n||_2, xref')) + q eps sum_k |r_k b_k|`
    /// over the `q` members (a duplicated or combined equality; the second term because sides
    /// carry the round-off of what computed them, at the scale of `x`: `xref` is the data's
    /// scale, its largest finite bound or row side over the row's norm, `xref'` the same
    /// without the constraint that set it, so that a far side elsewhere does not excuse an
    /// inconsistent equality; the last because the sum carries its own).
    /// Beyond it, by both measures, the combination is a Farkas certificate and the problem
    /// is infeasible. Every term scales with the data, so no scaling changes the verdict.
    /// Default `1e-8` (f64), `1e-4` (f32): ten times `primal_tol`.
    pub redundancy_tol: T,
    /// `|H[i][j] - H[j][i]| <= symmetry_tol * max|H|` is accepted as symmetric
    /// (the solver uses the lower triangle). Default `1e-9` (f64), `1e-5` (f32).
    pub symmetry_tol: T,
    /// A Cholesky pivot `<= singular_tol * H_ii` (the pivot against its own diagonal entry: how
    /// much of column `i` is independent of the columns before it) marks H as singular; then
    /// the proximal rounds below are used, as they are after a pivot
    /// `< -sqrt(singular_tol) * H_ii` (round-off of a semidefinite H); H is refused as not
    /// convex when `H + rho I` does not factor either. Relative to H's own entries, so a
    /// positive definite `diag(1e6, 1e-6)` or `1e-12 I` is positive definite.
    /// Also the floor of the adaptive proximal weight: `rho >= singular_tol * h`.
    /// Default `1e-12` (f64), `1e-6` (f32).
    pub singular_tol: T,
    /// First proximal weight for a semidefinite H, relative to the curvature scale `h`
    /// (`max H_ii`; for `H = 0`, `||f||_inf / xref` with `xref` the largest finite bound in
    /// the units of `x`): each round solves `min 1/2 x'(H + rho I)x + (f - rho x_k)'x`
    /// (proximal-point iteration), whose fixed point solves the original QP. A round that does
    /// not halve the stationarity residual divides `rho` by 10, down to
    /// `singular_tol * h` (the factorisation is redone, the working set kept).
    /// Default `1e-6` (f64), `1e-3` (f32).
    pub prox_rho: T,
    /// Proximal rounds stop when the original problem's stationarity residual at the round's
    /// solution (`rho ||x_{k+1} - x_k||_inf` in exact arithmetic, evaluated on the data as
    /// [`Settings::kkt_tol`] does) is at most `prox_tol` times the size of its terms, or when it
    /// has stalled (a round did not halve it) within `kkt_tol`: round-off of the working set's
    /// solve. Default `1e-11` (f64), `1e-6` (f32).
    pub prox_tol: T,
    /// Proximal rounds at most (each also spends `max_iterations`). Default 200.
    pub max_prox_rounds: u32,
    /// In proximal mode, `||x||_inf` above `divergence_limit` times the problem's own scale of
    /// `x` (the largest of `xref` above and `||x||_inf` after the first round) means the
    /// objective is unbounded below (a fallback: rays are certified directly, see
    /// [`Settings::ray_slope_tol`]). Default `1e12` (both).
    pub divergence_limit: T,
    /// Consecutive zero-length steps after which the solver switches to Bland's rule
    /// (lowest index first) to break cycling on degenerate problems. Default 16.
    pub cycling_guard: u32,
    /// Input magnitudes above this are refused as out of range (their squares would overflow).
    /// Default `1e100` (f64), `1e15` (f32).
    pub max_abs_input: T,
    /// In proximal mode, two successive steps `x_{k+1} - x_k` count as the same (a ray of the
    /// proximal map, then followed by [`Settings::ray_extrapolation`] or certified unbounded)
    /// when no entry differs by more than `ray_step_tol * ||step||_inf` plus the round-off of a
    /// difference of iterates, `n eps ||x||_inf` (and a step within 16 times that is no
    /// direction). Default `1e-6` (both).
    pub ray_step_tol: T,
    /// Along a ray `d`, a bound whose slope `|d_j|` is at most `ray_slope_tol * ||d||_inf`,
    /// or a row whose slope `|a'd|` is at most `ray_slope_tol * ||d||_inf * ||a||`, counts as
    /// parallel to it: it does not block the ray (both plus the round-off of `d`, a difference
    /// of iterates: `2 n eps ||x||_inf` per unit of `||a||_1`). Every bound and row is tested,
    /// the working set's included. An unblocked ray certifies unboundedness when it is a descent
    /// direction (`(Hx + f)'d < 0`) of zero curvature: `d'Hd <= sqrt(singular_tol) *
    /// sum_i H_ii d_i^2` (relative to H's own diagonal; exactly zero for an LP).
    /// Default `1e-9` (both).
    pub ray_slope_tol: T,
    /// A repeated proximal step that no constraint blocks, but along which `H` curves (so it
    /// is no certificate of unboundedness), moves the next proximal centre
    /// `ray_extrapolation` steps along it at once. Default `1e6` (both).
    pub ray_extrapolation: T,
    /// Passes of iterative refinement of the working set at most, each time the solver
    /// refines it (before accepting an optimum, and before declaring a dependent constraint
    /// infeasible or redundant); each pass shrinks the error by about
    /// `eps |x0| / |x|`. Default 4 (both).
    pub refine_passes: u32,
    /// The certificate behind [`Status::Optimal`](super::Status): before a solve says
    /// optimal it checks the KKT conditions at the returned point, on the problem's data:
    /// stationarity `||H x + f + A' y_r + y_b||_inf <= kkt_tol * s` with `s` the largest
    /// `sum_k |H_ik x_k| + |f_i| + sum_r |A_ri y_r| + |y_b,i|` (the size of the terms that
    /// cancel), primal feasibility of every bound and row within `primal_tol` (above; the
    /// iteration's last scan checked the constraints outside the working set at this `x`, the
    /// certificate checks the members and the ones set aside as redundant), and the
    /// multipliers' signs (`y >= 0` at an active upper side, `<= 0` at a lower side, zero when
    /// inactive: complementarity). A point that fails is returned with
    /// [`Status::Inaccurate`](super::Status), never as optimal.
    /// Default `1e-8` (f64), `1e-4` (f32): above the round-off of the dual method's iterate,
    /// about `eps cond(H)` (a weak curvature of `1e-8` leaves `1.1e-9` in f64) and of the
    /// proximal rounds on an f32-rounded semidefinite H (`5e-5` on a rank-5 `J'J` of size 11),
    /// below the error of a wrong working set (a neighbouring vertex of a Klee-Minty `eps`
    /// cube, `1e-7` in f64). The test is normwise, relative to the largest term: an error in
    /// components whose terms are all below `kkt_tol` times the largest goes unseen (data
    /// whose range exceeds `1 / kkt_tol`, such as an f32 Klee-Minty `5^n` cube with `n >= 12`).
    pub kkt_tol: T,
}

impl<T: Real> Settings<T> {
    /// Checks every field against its documented range; the error names the first bad field
    /// (`"settings.primal_tol"`, kind [`InputErrorKind::InvalidSetting`], index 0):
    ///
    /// * `max_iterations`, `max_prox_rounds`, `refine_passes`: at least 1 (`cycling_guard`
    ///   may be 0: Bland's rule from the first zero-length step);
    /// * `primal_tol`, `redundancy_tol`, `symmetry_tol`, `singular_tol`, `prox_tol`,
    ///   `ray_step_tol`, `kkt_tol`: finite and `>= 0`;
    /// * `dependency_tol`, `install_tol`, `ray_slope_tol`: finite, `>= 0` and `< 1` (they
    ///   compare a part of a vector with the whole: 1 or more would take every constraint for
    ///   dependent, or every constraint for parallel to a ray);
    /// * `prox_rho`, `divergence_limit`, `max_abs_input`: finite and `> 0`;
    /// * `ray_extrapolation`: finite and `>= 1` (1 disables the extrapolation).
    ///
    /// Every solve calls it first and returns [`Status::InvalidInput`](super::Status) naming
    /// the field; it is a handful of comparisons.
    pub fn validate(&self) -> Result<(), InputError> {
        self.check(false)
    }

    /// [`Settings::validate`]; `nested` names the fields `"settings.qp.<name>"` (the solver
    /// settings inside a formulation's `WbcSettings`).
    pub(crate) fn check(&self, nested: bool) -> Result<(), InputError> {
        macro_rules! require {
            ($ok:expr, $name:literal) => {
                if !$ok {
                    let field = if nested {
                        concat!("settings.qp.", $name)
                    } else {
                        concat!("settings.", $name)
                    };
                    return Err(InputError::new(field, 0, InputErrorKind::InvalidSetting));
                }
            };
        }
        let (zero, one, max) = (T::zero(), T::one(), T::MAX);
        // `v >= lo && v <= max` is false for NaN and for +inf.
        let nonneg = |v: T| v >= zero && v <= max;
        let positive = |v: T| v > zero && v <= max;
        let fraction = |v: T| v >= zero && v < one;
        require!(self.max_iterations >= 1, "max_iterations");
        require!(nonneg(self.primal_tol), "primal_tol");
        require!(fraction(self.dependency_tol), "dependency_tol");
        require!(fraction(self.install_tol), "install_tol");
        require!(nonneg(self.redundancy_tol), "redundancy_tol");
        require!(nonneg(self.symmetry_tol), "symmetry_tol");
        require!(nonneg(self.singular_tol), "singular_tol");
        require!(positive(self.prox_rho), "prox_rho");
        require!(nonneg(self.prox_tol), "prox_tol");
        require!(self.max_prox_rounds >= 1, "max_prox_rounds");
        require!(positive(self.divergence_limit), "divergence_limit");
        require!(positive(self.max_abs_input), "max_abs_input");
        require!(nonneg(self.ray_step_tol), "ray_step_tol");
        require!(fraction(self.ray_slope_tol), "ray_slope_tol");
        require!(
            self.ray_extrapolation >= one && self.ray_extrapolation <= max,
            "ray_extrapolation"
        );
        require!(self.refine_passes >= 1, "refine_passes");
        require!(nonneg(self.kkt_tol), "kkt_tol");
        Ok(())
    }

    /// Every field zero: `const` storage only. A solve with it is refused (`InvalidInput`
    /// naming `settings.max_iterations`, the first field [`Settings::validate`] checks);
    /// overwrite with [`Settings::default`] before use.
    pub(crate) const fn zeroed() -> Self {
        Self {
            max_iterations: 0,
            primal_tol: T::ZERO,
            dependency_tol: T::ZERO,
            install_tol: T::ZERO,
            redundancy_tol: T::ZERO,
            symmetry_tol: T::ZERO,
            singular_tol: T::ZERO,
            prox_rho: T::ZERO,
            prox_tol: T::ZERO,
            max_prox_rounds: 0,
            divergence_limit: T::ZERO,
            cycling_guard: 0,
            max_abs_input: T::ZERO,
            ray_step_tol: T::ZERO,
            ray_slope_tol: T::ZERO,
            ray_extrapolation: T::ZERO,
            refine_passes: 0,
            kkt_tol: T::ZERO,
        }
    }
}

impl<T: Real> Default for Settings<T> {
    fn default() -> Self {
        let pick = T::pick;
        Self {
            max_iterations: 1000,
            primal_tol: pick(1e-9, 1e-5),
            dependency_tol: pick(1e-20, 1e-10),
            install_tol: T::c(1e-2),
            redundancy_tol: pick(1e-8, 1e-4),
            symmetry_tol: pick(1e-9, 1e-5),
            singular_tol: pick(1e-12, 1e-6),
            prox_rho: pick(1e-6, 1e-3),
            prox_tol: pick(1e-11, 1e-6),
            max_prox_rounds: 200,
            divergence_limit: T::c(1e12),
            cycling_guard: 16,
            max_abs_input: pick(1e100, 1e15),
            ray_step_tol: T::c(1e-6),
            ray_slope_tol: T::c(1e-9),
            ray_extrapolation: T::c(1e6),
            refine_passes: 4,
            kkt_tol: pick(1e-8, 1e-4),
        }
    }
}
