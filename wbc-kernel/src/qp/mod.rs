//! A bounded-iteration dual active-set QP solver (Goldfarb-Idnani) with fixed capacities.
//!
//! See [`QpSolver`] for the method and [`Status`] for what each outcome guarantees.

pub(crate) mod factor;
mod problem;
mod settings;
mod solver;
mod status;

pub use problem::QpProblem;
pub use settings::Settings;
pub use solver::{ActiveConstraint, QpSolver, SolveInfo};
pub use status::{CapacityError, InputError, InputErrorKind, Status};
