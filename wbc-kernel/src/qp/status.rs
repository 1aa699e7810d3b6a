//! Outcomes of a solve and the input errors that refuse one.

use core::fmt;

/// What was wrong with an input. Each variant is a distinct, documented reason.
///
/// The discriminants start at `STATUS_NICHE_START` (9) rather than 0 for the memory layout of
/// [`Status`], whose variants other than `InvalidInput` are stored in the unused values of
/// this enum's byte, one value per variant index from `Unsolved` to `Inaccurate` (nine):
/// rustc puts them below the used range when they fit there exactly, so
/// `Status::Unsolved` is the all-zero byte, and a solver or controller in its initial `const`
/// state is all zero bits: a `static` of it goes to `.bss` instead of carrying a ~10 KB
/// `.data` image in the firmware's flash (`examples/firmware` asserts that `.data` stays
/// small). Layout only: nothing depends on the numbers, and the discriminants are not
/// public API.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum InputErrorKind {
    /// A value is NaN, or infinite where only finite values are allowed (H, f, A).
    NonFinite = STATUS_NICHE_START,
    /// `H[i][j]` and `H[j][i]` differ by more than the symmetry tolerance.
    NotSymmetric,
    /// `H` is not positive semidefinite (a pivot of its factorisation is clearly negative).
    NotConvex,
    /// A lower bound exceeds its upper bound (`lb > ub` or `bl > bu`).
    EmptyInterval,
    /// A size is larger than the compile-time capacity of the container.
    Capacity,
    /// A slice passed in has the wrong length, or an index is out of range.
    Length,
    /// A value is finite but so large that squaring it would overflow the scalar type.
    OutOfRange,
    /// A non-zero row of `A` so small that its squared norm is below the type's smallest
    /// normal value over `eps` (a norm below about `1.5e-146` in f64, `3e-16` in f32): its
    /// squares lose their precision or vanish, and it would be taken for a zero row, its
    /// sides ignored. `index` is the row's first non-zero entry; scaling the row (and its
    /// sides) by a power of two fixes it. Reported by the solver, not by
    /// [`QpProblem::validate`](super::QpProblem::validate).
    TooSmall,
    /// A set of rows lacks the rank a formulation needs (e.g. hard equalities that do not
    /// determine the variables GHC eliminates); `index` names the first variable or row left
    /// undetermined.
    RankDeficient,
    /// A setting is outside its documented range (a negative, NaN or infinite tolerance, a
    /// zero limit where zero makes no sense); `field` names it (`"settings.primal_tol"`),
    /// `index` is 0.
    InvalidSetting,
    /// A task weight is negative: it would reward the task's residual instead of penalising
    /// it (and make the QP non-convex). `index` is the first task row it would weigh.
    NegativeWeight,
}

/// The first discriminant of [`InputErrorKind`]: the number of values [`Status`] reserves in
/// its niche (one per variant index, `Unsolved` to `Inaccurate`), so that they are `0..9`.
const STATUS_NICHE_START: isize = 9;

/// An input refused before any computation: names the field and the index of the entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct InputError {
    /// The offending field, in the exchange format's names: `"H"`, `"f"`, `"A"`, `"bl"`,
    /// `"bu"`, `"lb"`, `"ub"`, `"n"`, `"m"`, or a formulation's field name.
    pub field: &'static str,
    /// Flat index of the offending entry (row-major for matrices), or the offending size.
    pub index: usize,
    /// What is wrong with it.
    pub kind: InputErrorKind,
}

impl InputError {
    /// Builds an error for `field[index]`.
    pub const fn new(field: &'static str, index: usize, kind: InputErrorKind) -> Self {
        Self { field, index, kind }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            InputErrorKind::NonFinite => "is not a finite number",
            InputErrorKind::NotSymmetric => "breaks the symmetry of H",
            InputErrorKind::NotConvex => "makes H indefinite (not positive semidefinite)",
            InputErrorKind::EmptyInterval => "has its lower bound above its upper bound",
            InputErrorKind::Capacity => "exceeds the compile-time capacity",
            InputErrorKind::Length => "has the wrong length or index",
            InputErrorKind::OutOfRange => "is too large in magnitude for the scalar type",
            InputErrorKind::TooSmall => "is in a row too small in norm for the scalar type",
            InputErrorKind::RankDeficient => "is not determined: the rows lack the rank needed",
            InputErrorKind::InvalidSetting => "is outside the setting's documented range",
            InputErrorKind::NegativeWeight => "is a negative weight",
        };
        write!(f, "{}[{}] {}", self.field, self.index, what)
    }
}

impl core::error::Error for InputError {}

/// A size that does not fit a compile-time capacity: the payload of
/// [`Status::CapacityExceeded`]. It is an [`InputError`] of kind [`InputErrorKind::Capacity`]
/// without the kind (implied), so that [`Status`] keeps the size of an `InputError` (the
/// unit variants live in the niche of `InputError::kind`; a second full `InputError` payload
/// would need a separate tag, measured +3.7 % instructions per WQP step on the Cortex-M4F).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CapacityError {
    /// The size that does not fit, in the exchange format's names (`"n"`, `"m"`) or a
    /// formulation's (`"levels"`, `"tasks"`, `"nx"`, ...).
    pub field: &'static str,
    /// Its value (the `index` of the `InputError`).
    pub size: usize,
}

impl From<CapacityError> for InputError {
    fn from(e: CapacityError) -> Self {
        InputError::new(e.field, e.size, InputErrorKind::Capacity)
    }
}

impl fmt::Display for CapacityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        InputError::from(*self).fmt(f)
    }
}

impl core::error::Error for CapacityError {}

/// The outcome of [`QpSolver::solve`](super::QpSolver::solve).
///
/// What the returned `x` guarantees in each case:
///
/// | status | `x` |
/// |---|---|
/// | `Optimal` | a KKT point, checked on the data before the status is given ([`Settings::kkt_tol`](super::Settings)): stationary within `kkt_tol`, every constraint within `primal_tol`, multipliers of the right sign |
/// | `Inaccurate` | the point the iteration ended at, finite, which failed that check |
/// | `IterationLimit` | the minimiser over the current working set (dual feasible); it satisfies the working set exactly but may violate other constraints, by at most [`SolveInfo::max_violation`](super::SolveInfo) |
/// | `Infeasible` | the last dual iterate, finite, with no feasibility guarantee |
/// | `Unbounded` | the last iterate, finite, with no guarantee |
/// | `InvalidInput`, `CapacityExceeded`, `NumericalFailure` | all zeros |
///
/// In no case does `x` contain NaN or infinity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Status {
    /// No solve has run yet.
    #[default]
    Unsolved,
    /// An optimal solution was found.
    Optimal,
    /// `max_iterations` working-set changes were made without reaching optimality.
    IterationLimit,
    /// The constraints have no common point (primal infeasible).
    Infeasible,
    /// The objective is unbounded below on the feasible set (only possible for semidefinite H):
    /// the iterates left `Settings::divergence_limit`, or a descent direction of zero
    /// curvature that no constraint blocks was found (a ray).
    Unbounded,
    /// The input was refused before solving; the error names the field.
    InvalidInput(InputError),
    /// The problem does not fit the compile-time capacities; the error names the size that
    /// does not fit (`field`, e.g. `"n"`, `"m"`, `"levels"`) and its value.
    CapacityExceeded(CapacityError),
    /// Finite input produced a non-finite intermediate (extreme scaling); `x` is zeroed.
    NumericalFailure,
    /// The iteration ended at a point that fails the KKT check of
    /// [`Settings::kkt_tol`](super::Settings) (round-off beyond the tolerances: an extremely
    /// ill-conditioned or badly scaled problem). `x` is that point; it is never called optimal.
    Inaccurate,
}

impl Status {
    /// `true` for [`Status::Optimal`].
    pub fn is_optimal(&self) -> bool {
        matches!(self, Status::Optimal)
    }
    /// `true` for [`Status::Infeasible`].
    pub fn is_infeasible(&self) -> bool {
        matches!(self, Status::Infeasible)
    }
    /// `true` for [`Status::IterationLimit`].
    pub fn is_iteration_limit(&self) -> bool {
        matches!(self, Status::IterationLimit)
    }
    /// `true` when the input was refused ([`Status::InvalidInput`] or [`Status::CapacityExceeded`]).
    pub fn is_refused(&self) -> bool {
        matches!(self, Status::InvalidInput(_) | Status::CapacityExceeded(_))
    }
    /// The input error of a refusal ([`Status::InvalidInput`], or [`Status::CapacityExceeded`]
    /// as an error of kind [`InputErrorKind::Capacity`]), naming the field; `None` for every
    /// other status.
    pub fn input_error(&self) -> Option<InputError> {
        match self {
            Status::InvalidInput(e) => Some(*e),
            Status::CapacityExceeded(e) => Some(InputError::from(*e)),
            _ => None,
        }
    }
    /// A short lowercase name, the one the exchange format prints (`unbounded`,
    /// `capacity_exceeded`, `numerical_failure` and `inaccurate` are the kernel's own
    /// refinements).
    pub fn name(&self) -> &'static str {
        match self {
            Status::Unsolved => "unsolved",
            Status::Optimal => "optimal",
            Status::IterationLimit => "iteration_limit",
            Status::Infeasible => "infeasible",
            Status::Unbounded => "unbounded",
            Status::InvalidInput(_) => "invalid_input",
            Status::CapacityExceeded(_) => "capacity_exceeded",
            Status::NumericalFailure => "numerical_failure",
            Status::Inaccurate => "inaccurate",
        }
    }
}

impl From<InputError> for Status {
    /// [`Status::CapacityExceeded`] for an error of kind [`InputErrorKind::Capacity`],
    /// [`Status::InvalidInput`] otherwise; both keep the error.
    fn from(e: InputError) -> Self {
        if e.kind == InputErrorKind::Capacity {
            Status::CapacityExceeded(CapacityError {
                field: e.field,
                size: e.index,
            })
        } else {
            Status::InvalidInput(e)
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::InvalidInput(e) => write!(f, "invalid input: {e}"),
            Status::CapacityExceeded(e) => write!(f, "capacity exceeded: {e}"),
            s => f.write_str(s.name()),
        }
    }
}
