//! The `wbc` command-line tool, as a library so that it can be tested in-process.
//!
//! ```text
//! wbc qp solve FILE [--solver kernel|clarabel|both] [--warm] [--max-iter K]
//! wbc qp gen FAMILY [--seed S] [--count K] [--out FILE]
//! wbc model --urdf FILE --tip LINK --states STATES.jsonl
//! wbc codegen --urdf FILE --tip LINK [--out FILE]
//! ```
//!
//! `wbc qp gen` writes benchmark problems; see [`run_gen`]. The rest of this page is
//! about `wbc qp solve`.
//!
//! `FILE` is a `.json` document with one problem or a `.jsonl` file with one per line (see
//! [`crate::qpjson`] for what is accepted; a leading UTF-8 byte-order mark is skipped); `-`
//! reads standard input, as one JSON document when it is one and else as one problem per line
//! (labels `stdin`, `stdin:LINE`). An input without a problem (empty, or only blank lines) is
//! an error: `wbc: FILE: no problems ...` on standard error, nothing on standard output, exit
//! 2 (`standard input: no problems ...` for `-`).
//!
//! For every problem and every selected solver one JSON object is printed on its own line of
//! standard output, in the order kernel, clarabel (the spec's result shape, see
//! [`SolveRecord`]):
//!
//! ```text
//! {"name":"simple","solver":"kernel","status":"optimal","x":[1.0,2.0],"objective":-3.5,
//!  "iterations":2,"solve_time_us":4.1,"message":"optimal"}
//! ```
//!
//! With `--solver both` a third object follows the two, comparing them ([`CompareRecord`],
//! [`compare`]):
//!
//! ```text
//! {"name":"simple","solver":"both","kernel_status":"optimal","clarabel_status":"optimal",
//!  "max_abs_diff_x":3.1e-11,"abs_diff_objective":2.0e-12,"kernel_violation":0.0,
//!  "clarabel_violation":1.2e-13,"agree":true,"better":null,"message":"agree"}
//! ```
//!
//! `max_abs_diff_x` is `max_j |x_kernel[j] - x_clarabel[j]|`, and `abs_diff_objective` the
//! difference of the two objectives; each is `null` when either solver returned no `x`.
//! `kernel_violation` and `clarabel_violation` are each point's [`relative_violation`] of the
//! file's constraints. `agree` is the verdict, computed on the host from the file's data in
//! `f64` (objective and violation at each point, whatever the solvers say about themselves):
//! two `optimal` results agree when both points are feasible within
//! [`AGREE_FEASIBILITY_TOL`] (`1e-6`, relative) and their objectives within
//! [`AGREE_OBJECTIVE_TOL`]` * (1 + max |obj|)` (`1e-6`); two `infeasible` ones agree; one of
//! each disagrees; anything else (an iteration limit, a refusal) gets no verdict (`null`).
//! When they disagree, `better` names the solver whose point is better on the data (feasible,
//! lower objective, no larger violation), or `"neither"` (no feasible point), or is `null`
//! (the data cannot rank them), `message` says why, a line `wbc: FILE: NAME: solvers
//! disagree: ...` goes to standard error, and the exit status is 6.
//!
//! # Fields
//!
//! * `name`: the problem's `name`, or when it has none the file's stem (`simple` for
//!   `simple.json`), with `:LINE` appended for a `.jsonl` line (`batch:3`).
//! * `x`: the returned point for `optimal` and `iteration_limit` (for the kernel at the
//!   iteration limit, the minimiser over its final working set, which may violate other
//!   constraints: the message gives the violation), `null` otherwise.
//! * `objective`: `1/2 x'Hx + f'x` at `x`, from the file's data; `null` with `x`.
//! * `solve_time_us`: kernel, wall time of [`DenseQp::fill_kernel`] (copying the problem into
//!   the kernel's container, which touches only its leading `n x n`, `m x n` blocks) plus the
//!   solve; the workspaces' pages are touched once when the tool starts, so nothing that
//!   scales with the 128 x 512 capacity is timed. Clarabel: its setup plus solve, summed over
//!   the tolerance retries of [`crate::clarabel_qp::solve_limited`]. Parsing is never
//!   included.
//!
//! Kernel statuses map to the spec's: `Optimal` → `optimal`, `IterationLimit` →
//! `iteration_limit`, `Infeasible` → `infeasible`, `Unbounded` → `infeasible` (message
//! "unbounded (dual infeasible)"), `InvalidInput` → `invalid_input` (e.g. a non-convex `H`),
//! `CapacityExceeded` (message naming the size that does not fit, e.g. `n = 200 exceeds the
//! kernel's capacity of 128 variables`), `NumericalFailure` and `Inaccurate` (the point, kept
//! in `x`, failed the kernel's KKT check) → `unsupported`.
//! The kernel's `InvalidInput` of kind `OutOfRange` is not invalid input: the exchange format
//! allows any finite number, and the kernel refuses magnitudes beyond its
//! `Settings::max_abs_input` (`1e100` in `f64`) in `H`, `f`, `A` and finite bounds. It is
//! reported as `unsupported` with exit status 5, like the capacity, the message naming the
//! entry, its value and the limit ([`range_message`]): `ub[0] = 2e150 is beyond the kernel's
//! input range 1e100 (Settings::max_abs_input); ...`. So is its `TooSmall`, a non-zero row of
//! `A` whose norm is below about `1.5e-146` (`A[0][0] = 1e-300 is in row 0 of A, whose norm is
//! too small ...`). Clarabel has no such limit and solves
//! the problem (`--solver clarabel`, or `both`, whose exit status is then still 5).
//!
//! A problem the reader refuses gives one `invalid_input` object per selected solver
//! (`x`, `objective` null, `iterations` 0) and a message on standard error naming the field.
//! A problem whose `H` is indefinite within the reader's tolerance
//! ([`PSD_TOL`](crate::qpjson::PSD_TOL); beyond it the reader refuses it, the message giving
//! the smallest eigenvalue) is solved, and every result's message ends with the reader's
//! warning (`optimal; warning: H is not positive semidefinite: smallest eigenvalue -5e-7
//! ...`), which also goes to standard error once.
//!
//! # Exit status
//!
//! | code | meaning |
//! |---|---|
//! | 0 | every problem optimal for every selected solver (with `--solver both`, and no disagreement) |
//! | 2 | invalid input: unreadable file, a file without problems, malformed JSON, a field the reader refuses, or a solver's `invalid_input` (such as the kernel's non-convex `H`); also a command-line usage error |
//! | 6 | with `--solver both`, the solvers disagree on some problem ([`compare`]) |
//! | 5 | some problem exceeds the kernel's capacity ([`CLI_MAX_N`] variables, [`CLI_MAX_M`] rows) or input range (a magnitude beyond `Settings::max_abs_input`, `1e100`); only when the kernel is selected |
//! | 3 | some problem infeasible (or unbounded) |
//! | 4 | some problem hit the iteration limit |
//! | 1 | some other failure (kernel `NumericalFailure`, Clarabel numerical trouble) |
//!
//! When several apply, the most severe wins, in the order of the table: **2 > 6 > 5 > 3 > 4 >
//! 1**. A disagreement ranks right after invalid input: it is the one outcome in which a
//! solver called a wrong answer optimal.
//! Every problem of a file is still solved and printed before the tool exits. No input makes
//! the tool panic; output errors (a closed pipe) are ignored.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use serde::Serialize;
use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Settings, Status};

use crate::bench_families::{self, Family};
use crate::dense::DenseQp;
use crate::qpjson::{self, FileEntry};

/// Variable capacity `N` of the kernel solver the tool uses.
pub const CLI_MAX_N: usize = 128;
/// Row capacity `M` (general constraint rows, bounds not counted) of the kernel solver the tool
/// uses.
pub const CLI_MAX_M: usize = 512;

/// The kernel problem container at the tool's capacity.
pub type CliProblem = QpProblem<f64, CLI_MAX_N, CLI_MAX_M>;
/// The kernel solver at the tool's capacity.
pub type CliSolver = QpSolver<f64, CLI_MAX_N, CLI_MAX_M>;

/// Exit status: every problem optimal.
pub const EXIT_OK: i32 = 0;
/// Exit status: some other failure (numerical); the least severe non-zero code.
pub const EXIT_OTHER: i32 = 1;
/// Exit status: invalid input.
pub const EXIT_INVALID: i32 = 2;
/// Exit status: some problem infeasible.
pub const EXIT_INFEASIBLE: i32 = 3;
/// Exit status: some problem hit the iteration limit.
pub const EXIT_ITERATION_LIMIT: i32 = 4;
/// Exit status: some problem exceeds the kernel's capacity or input range.
pub const EXIT_CAPACITY: i32 = 5;
/// Exit status: with `--solver both`, the two solvers disagree on some problem (see
/// [`compare`]).
pub const EXIT_DISAGREE: i32 = 6;

/// Objective tolerance of the `--solver both` check: two `optimal` results agree in their
/// objectives when `|obj_kernel - obj_clarabel| <= AGREE_OBJECTIVE_TOL * (1 + max(|obj_kernel|,
/// |obj_clarabel|))`, both objectives computed from the file's data at the returned points.
///
/// Clarabel's `Solved` has a relative duality gap below its tolerance, at worst `1e-8` (the
/// last of [`RETRY_TOLS`](crate::clarabel_qp::RETRY_TOLS)), and the kernel's active-set answer
/// is exact up to round-off; so two honest answers differ by about `1e-8 (1 + |obj|)`, and
/// `1e-6` leaves a factor of 100 for the residual terms of Clarabel's stopping test (see
/// [`crate::clarabel_qp`]). Measured: on 56 752 QPs exported by `wbc sim` (every tenth QP of
/// every algorithm in both scenarios, `f64` and `f32` runs) the largest difference was
/// `2.0e-8 (1 + |obj|)` (a Clarabel `AlmostSolved`). A larger difference means one answer is
/// not optimal; Clarabel's `AlmostSolved` at its last retry (gap only within `5e-5`) can be
/// such an answer.
pub const AGREE_OBJECTIVE_TOL: f64 = 1e-6;

/// Feasibility tolerance of the `--solver both` check: a point is feasible on the file's data
/// when [`relative_violation`] is at most this.
///
/// Both solvers normally stop far inside it: the kernel's `Optimal` satisfies every
/// constraint within `primal_tol = 1e-9` times `|b| + |a'x|` (plus round-off), a scale
/// [`relative_violation`]'s
/// exceeds; Clarabel's `Solved` has a primal residual below `1e-8` (at the loosest retry)
/// relative to a global scale (the norms of all of `b`, `x` and the slacks), which exceeds a
/// row's own scale by a factor of 100 only on badly scaled data, where a flagged point does
/// violate that row by more than `1e-6` of its own size. Measured on the same 56 752 exported
/// QPs: largest violation `5.0e-10` (kernel) and `1.4e-15` (Clarabel).
pub const AGREE_FEASIBILITY_TOL: f64 = 1e-6;

/// Violations closer than this (relative, as [`relative_violation`]) count as equal when
/// [`compare`] ranks two feasible points: it is above the round-off of evaluating `a'x` in
/// `f64` (`n * eps`, `2.8e-14` at the kernel's `n = 128`), so two points that both satisfy the
/// constraints to round-off are ranked by their objectives alone.
pub const AGREE_VIOLATION_FLOOR: f64 = 1e-12;

/// Whole-body-control toolkit.
#[derive(Debug, Parser)]
#[command(name = "wbc", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Dense convex QPs in the exchange format.
    Qp {
        /// The QP command.
        #[command(subcommand)]
        command: QpCommand,
    },
    /// Closed-loop simulations of the 4-DoF arm (Sect. 4 of the paper).
    Sim(crate::cli_sim::SimArgs),
    /// A URDF robot's rigid-body model (M, bias, tip pose, Jacobian, Jdot qd) at given states.
    Model(crate::cli_model::ModelArgs),
    /// A URDF robot as `const` Rust items for no_std firmware.
    Codegen(crate::cli_model::CodegenArgs),
}

/// `wbc qp ...` commands.
#[derive(Debug, Subcommand)]
pub enum QpCommand {
    /// Solve every problem of a .json or .jsonl file and print one JSON result per problem and
    /// solver.
    Solve(SolveArgs),
    /// Write a benchmark family (the problems of benches/qp.rs) as .jsonl, one problem per
    /// line.
    Gen(GenArgs),
}

/// Arguments of `wbc qp gen` (see [`run_gen`]).
#[derive(Clone, Debug, Args)]
pub struct GenArgs {
    /// The family: n8 (n = 8, 4 equalities, 8 inequality rows), n40 (n = 40, 20, 60),
    /// n8-drift, n40-drift (one drifting sequence of those sizes, for --warm).
    #[arg(value_name = "FAMILY", value_parser = parse_family)]
    pub family: Family,
    /// Seed: cold problem k is seeded S + k, a drifting sequence is seeded S. Default: the
    /// benchmark's (8000, 40000; 9000, 41000 for the drift families).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Number of problems (steps of the sequence for a drift family), at least 1. Default:
    /// the benchmark's (64 cold, 32 drift).
    #[arg(long, value_name = "K", value_parser = parse_count)]
    pub count: Option<u64>,
    /// Write to FILE instead of standard output (`-` is standard output).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `FAMILY` of `wbc qp gen`: a name of [`bench_families::FAMILIES`].
fn parse_family(s: &str) -> Result<Family, String> {
    bench_families::family(s).ok_or_else(|| {
        format!(
            "unknown family '{s}' (the families are {})",
            bench_families::family_names()
        )
    })
}

/// `--count` of `wbc qp gen`: a whole number, at least 1.
fn parse_count(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(0) => Err("--count must be at least 1".into()),
        Ok(k) => Ok(k),
        Err(e) => Err(format!("--count must be a whole number >= 1 ({e})")),
    }
}

/// Which solver(s) `wbc qp solve` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// The wbc-kernel dual active-set solver.
    Kernel,
    /// The Clarabel interior-point solver.
    Clarabel,
    /// Both, plus a comparison of their solutions.
    Both,
}

/// Arguments of `wbc qp solve`.
#[derive(Clone, Debug, Args)]
pub struct SolveArgs {
    /// Problem file: .json (one problem) or .jsonl (one problem per line); `-` reads
    /// standard input (one JSON document, or one problem per line).
    pub file: PathBuf,
    /// Solver to run.
    #[arg(long, value_enum, default_value_t = SolverChoice::Kernel)]
    pub solver: SolverChoice,
    /// Warm-start each .jsonl problem from the working set of the one before (kernel only);
    /// when its H and A equal the one before's, the factors are kept too (solve_update).
    #[arg(long)]
    pub warm: bool,
    /// Iteration limit: the kernel's working-set changes, Clarabel's interior-point
    /// iterations.
    #[arg(long, value_name = "K")]
    pub max_iter: Option<u32>,
}

/// One result object, exactly the spec's shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveRecord {
    /// The problem's label.
    pub name: String,
    /// `"kernel"` or `"clarabel"`.
    pub solver: &'static str,
    /// `optimal`, `iteration_limit`, `infeasible`, `invalid_input` or `unsupported`.
    pub status: &'static str,
    /// The returned point, when it means something (see the module docs).
    pub x: Option<Vec<f64>>,
    /// `1/2 x'Hx + f'x` at `x`.
    pub objective: Option<f64>,
    /// Solver iterations.
    pub iterations: u32,
    /// Solver setup + solve time in microseconds.
    pub solve_time_us: f64,
    /// Detail in words.
    pub message: String,
}

/// The comparison object printed after the two results with `--solver both`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareRecord {
    /// The problem's label.
    pub name: String,
    /// Always `"both"`.
    pub solver: &'static str,
    /// The kernel's status.
    pub kernel_status: &'static str,
    /// Clarabel's status.
    pub clarabel_status: &'static str,
    /// `max_j |x_kernel[j] - x_clarabel[j]|`, `None` when either `x` is missing.
    pub max_abs_diff_x: Option<f64>,
    /// `|objective_kernel - objective_clarabel|`, `None` when either is missing.
    pub abs_diff_objective: Option<f64>,
    /// [`relative_violation`] of the kernel's `x` on the file's data, `None` without `x`.
    pub kernel_violation: Option<f64>,
    /// [`relative_violation`] of Clarabel's `x` on the file's data, `None` without `x`.
    pub clarabel_violation: Option<f64>,
    /// Whether the two results agree (see [`compare`]); `None` when there is no verdict
    /// (either result is neither `optimal` nor `infeasible`).
    pub agree: Option<bool>,
    /// When they disagree, which solver is better on the data: `"kernel"` or `"clarabel"`,
    /// the one whose point is feasible (within [`AGREE_FEASIBILITY_TOL`]) when only one is;
    /// of two feasible points the one with the lower objective if its violation is not larger
    /// (beyond [`AGREE_VIOLATION_FLOOR`]); for one `optimal` and one `infeasible` result, the
    /// optimal one if its point is feasible. `"neither"` when no point is feasible. `None`
    /// when they agree, when there is no verdict, or when the data cannot decide (the lower
    /// objective comes with the larger violation; a feasible point against a claim of
    /// unboundedness).
    pub better: Option<&'static str>,
    /// The verdict in words: `agree`, `no verdict: ...`, or `disagree: ...` with the reasons
    /// and the better solver.
    pub message: String,
}

/// Severity rank of an exit code (higher wins): 2 > 6 > 5 > 3 > 4 > 1 > 0.
///
/// A disagreement (6) comes right after invalid input: it is the one outcome in which a solver
/// has called a wrong answer optimal, which matters more than an honest refusal (5), an
/// infeasible problem (3) or a spent iteration budget (4).
fn severity(code: i32) -> u8 {
    match code {
        EXIT_INVALID => 6,
        EXIT_DISAGREE => 5,
        EXIT_CAPACITY => 4,
        EXIT_INFEASIBLE => 3,
        EXIT_ITERATION_LIMIT => 2,
        EXIT_OTHER => 1,
        _ => 0,
    }
}

/// The more severe of two exit codes, by the order 2 > 6 > 5 > 3 > 4 > 1 > 0.
pub fn worse(a: i32, b: i32) -> i32 {
    if severity(b) > severity(a) {
        b
    } else {
        a
    }
}

/// The exit code one result contributes. `capacity` marks an `unsupported` that is the
/// kernel's capacity or input-range refusal.
fn code_of(status: &str, capacity: bool) -> i32 {
    match status {
        "optimal" => EXIT_OK,
        "invalid_input" => EXIT_INVALID,
        "infeasible" => EXIT_INFEASIBLE,
        "iteration_limit" => EXIT_ITERATION_LIMIT,
        "unsupported" if capacity => EXIT_CAPACITY,
        _ => EXIT_OTHER,
    }
}

/// A kernel status in the exchange format's terms: `(status, message, is_capacity)`.
pub fn map_kernel_status(s: &Status) -> (&'static str, String, bool) {
    match s {
        Status::Optimal => ("optimal", "optimal".into(), false),
        Status::IterationLimit => ("iteration_limit", "iteration limit reached".into(), false),
        Status::Infeasible => ("infeasible", "infeasible (primal)".into(), false),
        Status::Unbounded => ("infeasible", "unbounded (dual infeasible)".into(), false),
        Status::InvalidInput(e) => ("invalid_input", format!("invalid input: {e}"), false),
        Status::CapacityExceeded(e) => {
            let (what, cap) = if e.field == "m" {
                ("rows", CLI_MAX_M)
            } else {
                ("variables", CLI_MAX_N)
            };
            let msg = format!(
                "{} = {} exceeds the kernel's capacity of {cap} {what}",
                e.field, e.size
            );
            ("unsupported", msg, true)
        }
        Status::NumericalFailure => (
            "unsupported",
            "numerical failure (non-finite intermediate)".into(),
            false,
        ),
        Status::Inaccurate => (
            "unsupported",
            "inaccurate: the point the solver ended at fails its KKT check (Settings::kkt_tol)"
                .into(),
            false,
        ),
        Status::Unsolved => ("unsupported", "not solved".into(), false),
    }
}

/// The message for the kernel's refusal of a finite entry beyond its input range
/// (`Settings::max_abs_input`, `limit`): `"H[1][1] = 2e150 is beyond the kernel's input range
/// 1e100 (Settings::max_abs_input); ..."`, with the entry named in the exchange format's terms
/// and its value from `qp`; for a row too small in norm ([`InputErrorKind::TooSmall`]) the
/// entry and its row. The exchange format allows any finite number, so this is a limit of
/// the kernel, not an error in the file.
pub fn range_message(qp: &DenseQp, e: &InputError, limit: f64) -> String {
    let (n, k) = (qp.n.max(1), e.index);
    let (path, value) = match e.field {
        "H" => (format!("H[{}][{}]", k / n, k % n), qp.h.get(k)),
        "A" => (format!("A[{}][{}]", k / n, k % n), qp.a.get(k)),
        "f" => (format!("f[{k}]"), qp.f.get(k)),
        "bl" => (format!("bl[{k}]"), qp.bl.get(k)),
        "bu" => (format!("bu[{k}]"), qp.bu.get(k)),
        "lb" => (format!("lb[{k}]"), qp.lb.get(k)),
        "ub" => (format!("ub[{k}]"), qp.ub.get(k)),
        other => (format!("{other}[{k}]"), None),
    };
    let entry = match value {
        Some(v) => format!("{path} = {v:e}"),
        None => path,
    };
    if e.kind == InputErrorKind::TooSmall {
        return format!(
            "{entry} is in row {} of A, whose norm is too small for the kernel's f64 (its \
             squares lose their precision; scale the row and its sides); the exchange format \
             allows any finite number, and --solver clarabel solves it",
            k / n
        );
    }
    format!(
        "{entry} is beyond the kernel's input range {limit:e} (Settings::max_abs_input); the \
         exchange format allows any finite number, and --solver clarabel solves it"
    )
}

/// The kernel's problem and solver at the tool's capacity, on the heap (they are large), and
/// the settings.
pub struct KernelRunner {
    problem: Box<CliProblem>,
    solver: Box<CliSolver>,
    settings: Settings<f64>,
    warm: bool,
    /// The container holds the problem the solver solved last (no refused fill since).
    solved_last: bool,
}

impl KernelRunner {
    /// A runner with default kernel settings, `max_iterations` replaced by `max_iter` when
    /// given; `warm` makes every solve a warm start from the previous working set:
    /// `solve_update` (the previous factors kept) when the problem's sizes, `H` and `A` equal
    /// the previous problem's entry for entry, `solve_warm` otherwise.
    ///
    /// The problem container (about 660 kB) is built on the stack before it is boxed, which
    /// overflows a default 2 MiB test thread: call this from a thread with at least 8 MiB of
    /// stack ([`run`] uses 64 MiB).
    pub fn new(max_iter: Option<u32>, warm: bool) -> Self {
        let mut settings = Settings::default();
        if let Some(k) = max_iter {
            settings.max_iterations = k;
        }
        // An empty container; `fill_kernel` resets it to each problem's sizes.
        let mut problem = Box::new(CliProblem::empty());
        let mut solver = Box::new(CliSolver::new());
        // Touch every page of both workspaces once, here: they are allocated zeroed, so the
        // operating system maps their pages on first write, and that cost (it scales with the
        // tool's capacity, ~1 MB) would otherwise land in the first timed solves. A full-size
        // reset writes the whole problem; a full-size solve of `min 1/2 |x|^2` writes the
        // solver's factors.
        if problem.reset(CLI_MAX_N, CLI_MAX_M).is_ok() {
            for i in 0..CLI_MAX_N {
                let _ = problem.set_hessian_sym(i, i, 1.0);
            }
            solver.solve(&problem, &settings);
            solver.clear_working_set();
        }
        Self {
            problem,
            solver,
            settings,
            warm,
            solved_last: false,
        }
    }

    /// Solves `qp` with the kernel and reports it as a [`SolveRecord`], plus whether an
    /// `unsupported` status is one of the kernel's limits: its capacity, or its input range
    /// (an entry beyond `Settings::max_abs_input`, which the kernel reports as
    /// `InvalidInput` of kind `OutOfRange` and the tool as `unsupported`, see
    /// [`range_message`]).
    pub fn solve(&mut self, qp: &DenseQp, name: &str) -> (SolveRecord, bool) {
        let start = Instant::now();
        // Compared before the container is overwritten (and timed: it is part of the cost of
        // the kept factors), and only with a container the last solve solved (a refused
        // problem may have left a part of its own data in it).
        let same = self.warm && self.solved_last && same_matrices(qp, &self.problem);
        self.solved_last = false;
        if let Err(e) = qp.fill_kernel(&mut *self.problem) {
            let us = start.elapsed().as_secs_f64() * 1e6;
            let (status, message, capacity) = map_kernel_status(&Status::from(e));
            let rec = record(name, "kernel", status, None, None, 0, us, message);
            return (rec, capacity);
        }
        let info = if same {
            self.solver.solve_update(&self.problem, &self.settings)
        } else if self.warm {
            self.solver.solve_warm(&self.problem, &self.settings)
        } else {
            self.solver.solve(&self.problem, &self.settings)
        };
        self.solved_last = true;
        let us = start.elapsed().as_secs_f64() * 1e6;
        let (mut status, mut message, mut capacity) = map_kernel_status(&info.status);
        if let Status::InvalidInput(e) = &info.status {
            if matches!(
                e.kind,
                InputErrorKind::OutOfRange | InputErrorKind::TooSmall
            ) {
                status = "unsupported";
                message = range_message(qp, e, self.settings.max_abs_input);
                capacity = true;
            }
        }
        let keep = matches!(
            info.status,
            Status::Optimal | Status::IterationLimit | Status::Inaccurate
        );
        let x = keep.then(|| self.solver.solution().to_vec());
        if info.status == Status::IterationLimit {
            message = format!(
                "{message} ({} working-set changes); max violation {:e}",
                info.iterations, info.max_violation
            );
        }
        let objective = x.as_deref().map(|x| qp.objective(x));
        let rec = record(
            name,
            "kernel",
            status,
            x,
            objective,
            info.iterations,
            us,
            message,
        );
        (rec, capacity)
    }
}

/// `true` when `qp` has the sizes, `H` and `A` that `p` holds, entry for entry (what
/// [`QpSolver::solve_update`] needs to keep its factors).
fn same_matrices(qp: &DenseQp, p: &CliProblem) -> bool {
    let (n, m) = (qp.n, qp.m);
    if p.n() != n || p.m() != m || qp.h.len() != n * n || qp.a.len() != m * n {
        return false;
    }
    let h = p.hessian();
    let h_same = (0..n).all(|i| (0..n).all(|j| h[(i, j)] == qp.h[i * n + j]));
    h_same && (0..m).all(|i| p.row(i)[..n] == qp.a[i * n..(i + 1) * n])
}

/// One result object from its fields.
#[allow(clippy::too_many_arguments)]
fn record(
    name: &str,
    solver: &'static str,
    status: &'static str,
    x: Option<Vec<f64>>,
    objective: Option<f64>,
    iterations: u32,
    solve_time_us: f64,
    message: String,
) -> SolveRecord {
    SolveRecord {
        name: name.to_string(),
        solver,
        status,
        x,
        objective,
        iterations,
        solve_time_us,
        message,
    }
}

#[cfg(feature = "clarabel")]
fn clarabel_record(qp: &DenseQp, name: &str, max_iter: Option<u32>) -> SolveRecord {
    let r = match max_iter {
        Some(k) => crate::clarabel_qp::solve_limited(qp, k),
        None => crate::clarabel_qp::solve(qp),
    };
    record(
        name,
        "clarabel",
        r.status,
        r.x,
        r.objective,
        r.iterations,
        r.solve_time_us,
        r.message,
    )
}

#[cfg(not(feature = "clarabel"))]
fn clarabel_record(_qp: &DenseQp, name: &str, _max_iter: Option<u32>) -> SolveRecord {
    record(
        name,
        "clarabel",
        "unsupported",
        None,
        None,
        0,
        0.0,
        "this wbc was built without the clarabel feature".into(),
    )
}

/// Largest constraint violation of `x` on the data of `qp`, each constraint's relative to its
/// own scale: for a row `bl <= a'x <= bu`, the violated side's `(bl - a'x)` or `(a'x - bu)`
/// over `1 + |b| + sum_j |a_j| max(1, |x_j|)` (`b` that side's bound), and for a bound on
/// `x_j` the same with `a = e_j`. The scale is at least the kernel's (`||a|| + |b|`) and the
/// size of the terms `a'x` sums, so round-off in `a'x` does not count. `0` for a feasible
/// point; infinite for an `x` of the wrong length or with a NaN.
pub fn relative_violation(qp: &DenseQp, x: &[f64]) -> f64 {
    let n = qp.n;
    if x.len() != n || qp.check_lengths().is_err() || x.iter().any(|v| v.is_nan()) {
        return f64::INFINITY;
    }
    let side = |lo: f64, v: f64, hi: f64, scale: f64| -> f64 {
        let low = if lo.is_finite() {
            (lo - v) / (scale + lo.abs())
        } else {
            0.0
        };
        let high = if hi.is_finite() {
            (v - hi) / (scale + hi.abs())
        } else {
            0.0
        };
        low.max(high).max(0.0)
    };
    let mut worst = 0.0_f64;
    for j in 0..n {
        let scale = 1.0 + x[j].abs().max(1.0);
        worst = worst.max(side(qp.lb[j], x[j], qp.ub[j], scale));
    }
    for i in 0..qp.m {
        let row = &qp.a[i * n..(i + 1) * n];
        let ax: f64 = row.iter().zip(x).map(|(a, v)| a * v).sum();
        let scale = 1.0
            + row
                .iter()
                .zip(x)
                .map(|(a, v)| a.abs() * v.abs().max(1.0))
                .sum::<f64>();
        worst = worst.max(side(qp.bl[i], ax, qp.bu[i], scale));
    }
    if worst.is_nan() {
        f64::INFINITY
    } else {
        worst
    }
}

/// Compares the kernel's and Clarabel's results of `qp` on the file's data (objective
/// `1/2 x'Hx + f'x` and [`relative_violation`] at each returned point, both in `f64` on the
/// host, whatever either solver reports about itself).
///
/// There is a verdict when each result is `optimal` or `infeasible` (an iteration limit, a
/// refusal or a failure is reported by its own status and exit code, and is compared by
/// nothing but `max_abs_diff_x` and `abs_diff_objective`). They **agree** when
///
/// * both are `infeasible` (the claims are not checked on the data); or
/// * both are `optimal`, each point is feasible within [`AGREE_FEASIBILITY_TOL`], and the
///   objectives agree within [`AGREE_OBJECTIVE_TOL`]` * (1 + max |obj|)`.
///
/// `x` itself is not compared: a semidefinite `H` can have many minimisers. Anything else
/// (one `optimal` and one `infeasible`, an infeasible point, different objectives) is a
/// disagreement: the message says why and which solver is [better](CompareRecord::better) on
/// the data, and the tool exits [`EXIT_DISAGREE`].
///
/// Near-dependent constraints are where this matters: there a violation far inside
/// [`AGREE_FEASIBILITY_TOL`] (say `1e-7`, against the kernel's `1e-17`) can buy a decrease of
/// the objective of order one, so a point with a lower objective and a larger violation is
/// not ranked better; `better` is then `null` and the message says so.
pub fn compare(qp: &DenseQp, kernel: &SolveRecord, clarabel: &SolveRecord) -> CompareRecord {
    let max_abs_diff_x = match (&kernel.x, &clarabel.x) {
        (Some(a), Some(b)) if a.len() == b.len() => Some(
            a.iter()
                .zip(b)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0_f64, f64::max),
        ),
        _ => None,
    };
    let abs_diff_objective = match (kernel.objective, clarabel.objective) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        _ => None,
    };
    let kernel_violation = kernel.x.as_deref().map(|x| relative_violation(qp, x));
    let clarabel_violation = clarabel.x.as_deref().map(|x| relative_violation(qp, x));
    let (agree, better, message) = verdict(
        qp,
        [kernel, clarabel],
        [kernel_violation, clarabel_violation],
    );
    CompareRecord {
        name: kernel.name.clone(),
        solver: "both",
        kernel_status: kernel.status,
        clarabel_status: clarabel.status,
        max_abs_diff_x,
        abs_diff_objective,
        kernel_violation,
        clarabel_violation,
        agree,
        better,
        message,
    }
}

/// The `(agree, better, message)` of [`compare`] for the results `[kernel, clarabel]` and their
/// points' violations.
fn verdict(
    qp: &DenseQp,
    recs: [&SolveRecord; 2],
    viol: [Option<f64>; 2],
) -> (Option<bool>, Option<&'static str>, String) {
    const NAMES: [&str; 2] = ["kernel", "clarabel"];
    let judged = |s: &str| s == "optimal" || s == "infeasible";
    if !recs.iter().all(|r| judged(r.status)) {
        let msg = format!(
            "no verdict: kernel {}, clarabel {} (only optimal and infeasible results are \
             compared)",
            recs[0].status, recs[1].status
        );
        return (None, None, msg);
    }
    if recs.iter().all(|r| r.status == "infeasible") {
        return (Some(true), None, "agree: both infeasible".into());
    }
    // Objective, violation and feasibility of each `optimal` result's point.
    let point = |k: usize| -> Option<(f64, f64, bool)> {
        let r = recs[k];
        let x = r.x.as_deref().filter(|_| r.status == "optimal")?;
        let v = viol[k].unwrap_or(f64::INFINITY);
        Some((qp.objective(x), v, v <= AGREE_FEASIBILITY_TOL))
    };
    let pts = [point(0), point(1)];
    let mut reasons: Vec<String> = Vec::new();
    for k in 0..2 {
        match pts[k] {
            Some((_, v, false)) => reasons.push(format!(
                "{}'s x violates the constraints by {v:e} (relative; tolerance \
                 {AGREE_FEASIBILITY_TOL:e})",
                NAMES[k]
            )),
            None if recs[k].status == "optimal" => {
                reasons.push(format!("{} is optimal without a point", NAMES[k]))
            }
            _ => {}
        }
    }
    let (better, tail) = if recs[0].status == recs[1].status {
        // Both optimal.
        if let (Some((a, _, _)), Some((b, _, _))) = (pts[0], pts[1]) {
            let tol = AGREE_OBJECTIVE_TOL * (1.0 + a.abs().max(b.abs()));
            if !((a - b).abs() <= tol) {
                reasons.push(format!(
                    "objectives differ: kernel {a:e}, clarabel {b:e} (|difference| {:e} > \
                     {AGREE_OBJECTIVE_TOL:e} * (1 + max |obj|) = {tol:e})",
                    (a - b).abs()
                ));
            }
        }
        if reasons.is_empty() {
            return (Some(true), None, "agree".into());
        }
        rank(pts)
    } else {
        // One optimal, one infeasible (or unbounded).
        let (o, i) = if recs[0].status == "optimal" {
            (0, 1)
        } else {
            (1, 0)
        };
        let claim = if recs[i].message.contains("unbounded") {
            "unbounded"
        } else {
            "infeasible"
        };
        reasons.insert(
            0,
            format!("{} says optimal, {} says {claim}", NAMES[o], NAMES[i]),
        );
        match pts[o] {
            Some((_, _, true)) if claim == "unbounded" => (
                None,
                format!(
                    "{}'s x is feasible on the data, which does not refute unboundedness: the \
                     data cannot tell which is right",
                    NAMES[o]
                ),
            ),
            Some((_, _, true)) => (
                Some(NAMES[o]),
                format!(
                    "{} is better on the data (its x is feasible, so the problem is not \
                     infeasible)",
                    NAMES[o]
                ),
            ),
            _ => (
                Some("neither"),
                "no point is feasible on the data".to_string(),
            ),
        }
    };
    let msg = format!("disagree: {}; {tail}", reasons.join("; "));
    (Some(false), better, msg)
}

/// Which of two `optimal` points (objective, violation, feasible) is better on the data, and
/// why: the feasible one when only one is; of two feasible ones, the one with the lower
/// objective, provided its violation is not larger (beyond [`AGREE_VIOLATION_FLOOR`]); else
/// undecided, since near-dependent constraints let a violation far inside the feasibility
/// tolerance buy a large decrease of the objective.
fn rank(pts: [Option<(f64, f64, bool)>; 2]) -> (Option<&'static str>, String) {
    const NAMES: [&str; 2] = ["kernel", "clarabel"];
    let better = |k: usize, why: &str| {
        let msg = format!("{} is better on the data ({why})", NAMES[k]);
        (Some(NAMES[k]), msg)
    };
    match pts {
        [Some((a, va, true)), Some((b, vb, true))] => {
            let (lo, (vl, vh)) = if a <= b { (0, (va, vb)) } else { (1, (vb, va)) };
            if vl <= vh + AGREE_VIOLATION_FLOOR {
                better(lo, "feasible, lower objective, no larger violation")
            } else {
                let msg = format!(
                    "{}'s objective is lower but its x violates the constraints more ({vl:e} \
                     against {vh:e}): the data cannot rank them (near-dependent constraints \
                     let a small violation buy a large decrease of the objective)",
                    NAMES[lo]
                );
                (None, msg)
            }
        }
        [Some((_, _, true)), _] => better(0, "its x is feasible, clarabel's is not"),
        [_, Some((_, _, true))] => better(1, "its x is feasible, the kernel's is not"),
        _ => (
            Some("neither"),
            "no point is feasible on the data".to_string(),
        ),
    }
}

fn print_json<T: Serialize>(out: &mut dyn Write, value: &T) {
    if let Ok(s) = serde_json::to_string(value) {
        let _ = writeln!(out, "{s}");
    }
}

/// The label of a problem: its `name`, else the file stem (`:LINE` for a `.jsonl` line).
fn label(file: &Path, entry: &FileEntry) -> String {
    if let Ok(DenseQp {
        name: Some(name), ..
    }) = &entry.problem
    {
        return name.clone();
    }
    let stem = if file.as_os_str() == "-" {
        "stdin".to_string()
    } else {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "problem".into())
    };
    match entry.line {
        Some(l) => format!("{stem}:{l}"),
        None => stem,
    }
}

/// Runs `wbc qp solve` with the given arguments, printing results on `out` and diagnostics on
/// `err`; returns the exit code (see the module docs). Runs on the calling thread: the kernel's
/// workspace is on the heap, but its solve uses stack proportional to its capacity, so call
/// from a thread with a few MiB of stack ([`run`] arranges that).
pub fn run_solve(args: &SolveArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let stdin = args.file.as_os_str() == "-";
    let parsed = if stdin {
        let mut bytes = Vec::new();
        match std::io::Read::read_to_end(&mut std::io::stdin(), &mut bytes) {
            Ok(_) => qpjson::parse_bytes(&bytes, "standard input", None),
            Err(e) => Err(qpjson::QpFormatError::message(format!(
                "cannot read standard input: {e}"
            ))),
        }
    } else {
        qpjson::parse_file(&args.file)
    };
    let entries = match parsed {
        Ok(e) => e,
        Err(e) => {
            let _ = writeln!(err, "wbc: {e}");
            return EXIT_INVALID;
        }
    };
    let use_kernel = matches!(args.solver, SolverChoice::Kernel | SolverChoice::Both);
    let use_clarabel = matches!(args.solver, SolverChoice::Clarabel | SolverChoice::Both);
    let mut kernel = use_kernel.then(|| KernelRunner::new(args.max_iter, args.warm));
    let mut code = EXIT_OK;
    let file = args.file.display();
    for entry in &entries {
        let name = label(&args.file, entry);
        let qp = match &entry.problem {
            Ok(qp) => qp,
            Err(e) => {
                let _ = writeln!(err, "wbc: {file}: {e}");
                let solvers: &[&'static str] = match args.solver {
                    SolverChoice::Kernel => &["kernel"],
                    SolverChoice::Clarabel => &["clarabel"],
                    SolverChoice::Both => &["kernel", "clarabel"],
                };
                for solver in solvers {
                    let msg = e.to_string();
                    print_json(
                        out,
                        &record(&name, solver, "invalid_input", None, None, 0, 0.0, msg),
                    );
                }
                code = worse(code, EXIT_INVALID);
                continue;
            }
        };
        // A warning about the problem (an H indefinite within tolerance) goes on standard error
        // once and into every result's message.
        if let Some(w) = &entry.warning {
            let _ = writeln!(err, "wbc: {file}: {name}: {w}");
        }
        let warn = |mut rec: SolveRecord| {
            if let Some(w) = &entry.warning {
                rec.message = format!("{}; {w}", rec.message);
            }
            rec
        };
        let mut kernel_rec = None;
        if let Some(k) = kernel.as_mut() {
            let (rec, capacity) = k.solve(qp, &name);
            let rec = warn(rec);
            if rec.status == "invalid_input" || capacity {
                let _ = writeln!(err, "wbc: {file}: {name}: kernel: {}", rec.message);
            }
            code = worse(code, code_of(rec.status, capacity));
            print_json(out, &rec);
            kernel_rec = Some(rec);
        }
        if use_clarabel {
            let rec = warn(clarabel_record(qp, &name, args.max_iter));
            if rec.status == "invalid_input" {
                let _ = writeln!(err, "wbc: {file}: {name}: clarabel: {}", rec.message);
            }
            code = worse(code, code_of(rec.status, false));
            print_json(out, &rec);
            if let Some(k) = &kernel_rec {
                let cmp = compare(qp, k, &rec);
                if cmp.agree == Some(false) {
                    let _ = writeln!(err, "wbc: {file}: {name}: solvers {}", cmp.message);
                    code = worse(code, EXIT_DISAGREE);
                }
                print_json(out, &cmp);
            }
        }
    }
    code
}

/// Runs `wbc qp gen`: writes the `--count` problems of the family from `--seed` (defaults: the
/// benchmark's, [`Family::default_seed`] and [`Family::default_count`]) to `--out` or to `out`,
/// one exchange-format line each ([`qpjson::to_json`]: shortest round-trip numbers, so the
/// reader gets the same `f64`s back bit for bit; unbounded sides `null`), named
/// [`Family::problem_name`] (`n8-s8000-k3`). The problems are generated and written one at
/// a time.
///
/// Returns [`EXIT_OK`], or [`EXIT_INVALID`] with a message on `err` when the seed and count
/// do not fit together ([`Family::problems`]), `FILE` cannot be created, or writing fails
/// (the file is then incomplete). A closed standard output (a pipe into `head`) ends the
/// output quietly with [`EXIT_OK`], as `wbc qp solve` does.
pub fn run_gen(args: &GenArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let family = args.family;
    let seed = args.seed.unwrap_or_else(|| family.default_seed());
    let count = args.count.unwrap_or_else(|| family.default_count());
    let problems = match family.problems(seed, count) {
        Ok(p) => p,
        Err(e) => {
            let _ = writeln!(err, "wbc: qp gen {}: {e}", family.name);
            return EXIT_INVALID;
        }
    };
    let to_file = args.out.as_ref().filter(|p| p.as_os_str() != "-");
    let mut file = match to_file {
        Some(path) => match std::fs::File::create(path) {
            Ok(f) => Some(std::io::BufWriter::new(f)),
            Err(e) => {
                let _ = writeln!(err, "wbc: cannot create {}: {e}", path.display());
                return EXIT_INVALID;
            }
        },
        None => None,
    };
    let sink: &mut dyn Write = match file.as_mut() {
        Some(f) => f,
        None => out,
    };
    let mut result = Ok(());
    for qp in problems {
        result = writeln!(sink, "{}", qpjson::to_json(&qp));
        if result.is_err() {
            break;
        }
    }
    let result = result.and_then(|()| sink.flush());
    match (result, to_file) {
        (Ok(()), _) => EXIT_OK,
        (Err(e), None) if e.kind() == std::io::ErrorKind::BrokenPipe => EXIT_OK,
        (Err(e), None) => {
            let _ = writeln!(err, "wbc: cannot write to standard output: {e}");
            EXIT_INVALID
        }
        (Err(e), Some(path)) => {
            let _ = writeln!(
                err,
                "wbc: cannot write {}: {e} (the file is incomplete)",
                path.display()
            );
            EXIT_INVALID
        }
    }
}

/// Parses `argv` (program name first) and runs the command on a worker thread with a large
/// stack, writing to the process's standard output and error; returns the exit code. Usage
/// errors exit 2 (`--help` and `--version` exit 0), as clap does.
pub fn run<I, S>(argv: I) -> i32
where
    I: IntoIterator<Item = S>,
    S: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                EXIT_INVALID
            } else {
                EXIT_OK
            };
        }
    };
    let worker = std::thread::Builder::new()
        .name("wbc-solve".into())
        .stack_size(64 << 20)
        .spawn(move || {
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            let mut out = stdout.lock();
            let mut err = stderr.lock();
            let code = match &cli.command {
                Command::Qp {
                    command: QpCommand::Solve(args),
                } => run_solve(args, &mut out, &mut err),
                Command::Qp {
                    command: QpCommand::Gen(args),
                } => run_gen(args, &mut out, &mut err),
                Command::Sim(args) => crate::cli_sim::run_sim(args, &mut out, &mut err),
                Command::Model(args) => crate::cli_model::run_model(args, &mut out, &mut err),
                Command::Codegen(args) => crate::cli_model::run_codegen(args, &mut out, &mut err),
            };
            let _ = out.flush();
            code
        });
    match worker.map(|h| h.join()) {
        Ok(Ok(code)) => code,
        Ok(Err(_)) => {
            eprintln!("wbc: internal error: the solve thread panicked");
            EXIT_OTHER
        }
        Err(e) => {
            eprintln!("wbc: cannot start the solve thread: {e}");
            EXIT_OTHER
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wbc_kernel::qp::{CapacityError, InputError, InputErrorKind};

    #[test]
    fn severity_order_is_2_6_5_3_4_1() {
        let order = [
            EXIT_INVALID,
            EXIT_DISAGREE,
            EXIT_CAPACITY,
            EXIT_INFEASIBLE,
            EXIT_ITERATION_LIMIT,
        ];
        for (i, &a) in order.iter().enumerate() {
            for &b in &order[i + 1..] {
                assert_eq!(worse(a, b), a);
                assert_eq!(worse(b, a), a);
            }
            assert_eq!(worse(a, EXIT_OTHER), a);
            assert_eq!(worse(EXIT_OK, a), a);
        }
        assert_eq!(worse(EXIT_OK, EXIT_OTHER), EXIT_OTHER);
    }

    #[test]
    fn kernel_status_mapping() {
        let e = InputError::new("H", 0, InputErrorKind::NotConvex);
        let cap = CapacityError {
            field: "n",
            size: 200,
        };
        let cases = [
            (Status::Optimal, "optimal", EXIT_OK),
            (
                Status::IterationLimit,
                "iteration_limit",
                EXIT_ITERATION_LIMIT,
            ),
            (Status::Infeasible, "infeasible", EXIT_INFEASIBLE),
            (Status::Unbounded, "infeasible", EXIT_INFEASIBLE),
            (Status::InvalidInput(e), "invalid_input", EXIT_INVALID),
            (Status::CapacityExceeded(cap), "unsupported", EXIT_CAPACITY),
            (Status::NumericalFailure, "unsupported", EXIT_OTHER),
            (Status::Inaccurate, "unsupported", EXIT_OTHER),
        ];
        for (s, name, code) in cases {
            let (status, msg, cap) = map_kernel_status(&s);
            assert_eq!(status, name, "{s:?}");
            assert_eq!(code_of(status, cap), code, "{s:?}");
            assert!(!msg.is_empty());
        }
        assert_eq!(
            map_kernel_status(&Status::Unbounded).1,
            "unbounded (dual infeasible)"
        );
        assert!(map_kernel_status(&Status::InvalidInput(e))
            .1
            .contains("H[0]"));
        // The capacity refusal keeps the field: the message names the size that does not fit.
        let msg = map_kernel_status(&Status::CapacityExceeded(cap)).1;
        assert_eq!(
            msg,
            "n = 200 exceeds the kernel's capacity of 128 variables"
        );
        let cap = InputError::new("m", 600, InputErrorKind::Capacity);
        let msg = map_kernel_status(&Status::from(cap)).1;
        assert_eq!(msg, "m = 600 exceeds the kernel's capacity of 512 rows");
    }

    const INF: f64 = f64::INFINITY;

    /// min 1/2 |x|^2 - x0 - x1  s.t.  x0 + x1 <= 1, 0 <= x <= 10: x* = (0.5, 0.5), -0.75.
    fn small() -> DenseQp {
        DenseQp {
            name: None,
            n: 2,
            h: vec![1.0, 0.0, 0.0, 1.0],
            f: vec![-1.0, -1.0],
            m: 1,
            a: vec![1.0, 1.0],
            bl: vec![-INF],
            bu: vec![1.0],
            lb: vec![0.0, 0.0],
            ub: vec![10.0, 10.0],
        }
    }

    /// A result of `qp` at `x` (objective from the data, as the tool computes it).
    fn rec(
        qp: &DenseQp,
        solver: &'static str,
        status: &'static str,
        x: Option<&[f64]>,
    ) -> SolveRecord {
        let x = x.map(<[f64]>::to_vec);
        let objective = x.as_deref().map(|x| qp.objective(x));
        let message = if status == "infeasible" {
            "infeasible (primal)"
        } else {
            status
        };
        record("p", solver, status, x, objective, 1, 1.0, message.into())
    }

    #[test]
    fn relative_violation_is_scaled_per_constraint() {
        let qp = small();
        assert_eq!(relative_violation(&qp, &[0.5, 0.5]), 0.0);
        // x0 + x1 = 2 against bu = 1: (2 - 1) / (1 + |1| + (1 * 1 + 1 * 1)).
        assert_eq!(relative_violation(&qp, &[1.0, 1.0]), 0.25);
        // x0 = -3 against lb = 0: 3 / (1 + 0 + max(1, 3)); the row holds.
        assert_eq!(relative_violation(&qp, &[-3.0, 0.0]), 0.75);
        assert_eq!(relative_violation(&qp, &[0.5]), INF);
        assert_eq!(relative_violation(&qp, &[f64::NAN, 0.0]), INF);
    }

    #[test]
    fn compare_agrees_on_two_optimal_points() {
        let qp = small();
        let k = rec(&qp, "kernel", "optimal", Some(&[0.5, 0.5]));
        // Within both tolerances: 1e-9 off in x (objective and violation change by ~1e-9).
        let c = rec(&qp, "clarabel", "optimal", Some(&[0.5 + 1e-9, 0.5]));
        let v = compare(&qp, &k, &c);
        assert_eq!(v.agree, Some(true), "{}", v.message);
        assert_eq!(v.better, None);
        assert_eq!(v.message, "agree");
        assert_eq!(v.kernel_violation, Some(0.0));
        assert!(v.clarabel_violation.expect("x") > 0.0);
        assert_eq!(v.max_abs_diff_x, Some((0.5 + 1e-9) - 0.5));
        let both_infeasible = compare(
            &qp,
            &rec(&qp, "kernel", "infeasible", None),
            &rec(&qp, "clarabel", "infeasible", None),
        );
        assert_eq!(both_infeasible.agree, Some(true));
    }

    #[test]
    fn compare_names_the_better_solver_when_they_disagree() {
        let qp = small();
        let opt = rec(&qp, "kernel", "optimal", Some(&[0.5, 0.5]));
        // A feasible point with a worse objective (-0.36): the kernel's is better.
        let worse_pt = rec(&qp, "clarabel", "optimal", Some(&[0.2, 0.2]));
        let v = compare(&qp, &opt, &worse_pt);
        assert_eq!(v.agree, Some(false));
        assert_eq!(v.better, Some("kernel"), "{}", v.message);
        assert!(v.message.contains("objectives differ"), "{}", v.message);
        // The same the other way round: the solvers' roles do not matter.
        let v = compare(
            &qp,
            &rec(&qp, "kernel", "optimal", Some(&[0.2, 0.2])),
            &rec(&qp, "clarabel", "optimal", Some(&[0.5, 0.5])),
        );
        assert_eq!(v.better, Some("clarabel"), "{}", v.message);
        // An infeasible point (violation 0.25) is worse whatever its objective (-1.0 < -0.75).
        let infeasible_pt = rec(&qp, "clarabel", "optimal", Some(&[1.0, 1.0]));
        let v = compare(&qp, &opt, &infeasible_pt);
        assert_eq!(v.agree, Some(false));
        assert_eq!(v.better, Some("kernel"));
        assert!(v.message.contains("clarabel's x violates"), "{}", v.message);
        let v = compare(
            &qp,
            &rec(&qp, "kernel", "optimal", Some(&[1.0, 1.0])),
            &infeasible_pt,
        );
        assert_eq!(v.better, Some("neither"), "{}", v.message);
        // Optimal against infeasible: a feasible point refutes infeasibility ...
        let v = compare(&qp, &rec(&qp, "kernel", "infeasible", None), &opt);
        assert_eq!(v.agree, Some(false));
        assert_eq!(v.better, Some("clarabel"));
        assert!(
            v.message.contains("kernel says infeasible"),
            "{}",
            v.message
        );
        // ... but not unboundedness.
        let mut unbounded = rec(&qp, "kernel", "infeasible", None);
        unbounded.message = "unbounded (dual infeasible)".into();
        let v = compare(&qp, &unbounded, &opt);
        assert_eq!((v.agree, v.better), (Some(false), None), "{}", v.message);
        assert!(v.message.contains("says unbounded"), "{}", v.message);
        // Optimal without a point is no answer.
        let v = compare(&qp, &opt, &rec(&qp, "clarabel", "optimal", None));
        assert_eq!((v.agree, v.better), (Some(false), Some("kernel")));
    }

    #[test]
    fn compare_does_not_rank_a_lower_objective_bought_by_violation() {
        // x0 - x1 = 0 and x0 - (1 + 1e-6) x1 = 0 leave only x = 0 (objective 0). At
        // x = (0.5, 0.5) the second row is off by 5e-7 (relative 1.7e-7, inside the
        // feasibility tolerance) and the objective is -0.75: lower, but bought by violating.
        let qp = DenseQp {
            name: None,
            n: 2,
            h: vec![1.0, 0.0, 0.0, 1.0],
            f: vec![-1.0, -1.0],
            m: 2,
            a: vec![1.0, -1.0, 1.0, -(1.0 + 1e-6)],
            bl: vec![0.0, 0.0],
            bu: vec![0.0, 0.0],
            lb: vec![-INF; 2],
            ub: vec![INF; 2],
        };
        let exact = rec(&qp, "kernel", "optimal", Some(&[0.0, 0.0]));
        let near = rec(&qp, "clarabel", "optimal", Some(&[0.5, 0.5]));
        let v = compare(&qp, &exact, &near);
        let cv = v.clarabel_violation.expect("x");
        assert!(
            cv > AGREE_VIOLATION_FLOOR && cv <= AGREE_FEASIBILITY_TOL,
            "{cv:e}"
        );
        assert_eq!(v.agree, Some(false));
        assert_eq!(v.better, None, "{}", v.message);
        assert!(v.message.contains("cannot rank"), "{}", v.message);
    }

    #[test]
    fn compare_gives_no_verdict_without_two_answers() {
        let qp = small();
        let opt = rec(&qp, "kernel", "optimal", Some(&[0.5, 0.5]));
        for status in ["iteration_limit", "unsupported", "invalid_input"] {
            let other = rec(&qp, "clarabel", status, Some(&[0.2, 0.2]));
            let v = compare(&qp, &opt, &other);
            assert_eq!((v.agree, v.better), (None, None), "{status}");
            assert!(v.message.starts_with("no verdict"), "{}", v.message);
            // The differences are still reported.
            assert!(v.abs_diff_objective.is_some());
        }
    }

    #[test]
    fn range_message_names_entry_value_and_limit() {
        let mut qp = small();
        qp.h[3] = 2e150;
        let limit = Settings::<f64>::default().max_abs_input;
        let e = InputError::new("H", 3, InputErrorKind::OutOfRange);
        let msg = range_message(&qp, &e, limit);
        let want = format!(
            "H[1][1] = 2e150 is beyond the kernel's input range {limit:e} \
             (Settings::max_abs_input)"
        );
        assert!(msg.starts_with(&want), "{msg}");
        qp.ub[0] = -3e200;
        let e = InputError::new("ub", 0, InputErrorKind::OutOfRange);
        assert!(range_message(&qp, &e, limit).starts_with("ub[0] = -3e200 is beyond"));
        // An index the problem does not have: named, without a value.
        let e = InputError::new("bl", 9, InputErrorKind::OutOfRange);
        assert!(range_message(&qp, &e, limit).starts_with("bl[9] is beyond"));
        // A row too small in norm: the entry and its row, not the range.
        let e = InputError::new("A", 0, InputErrorKind::TooSmall);
        let msg = range_message(&qp, &e, limit);
        assert!(
            msg.contains("is in row 0 of A") && !msg.contains("beyond"),
            "{msg}"
        );
    }

    #[test]
    fn kernel_range_refusal_is_unsupported_at_the_kernel_limit() {
        // The runner needs a large stack (see KernelRunner::new).
        let worker = std::thread::Builder::new().stack_size(64 << 20).spawn(|| {
            let mut qp = small();
            let mut runner = KernelRunner::new(None, false);
            let limit = runner.settings.max_abs_input;
            qp.f[1] = -2.0 * limit;
            let (rec, limit_flag) = runner.solve(&qp, "p");
            assert_eq!(rec.status, "unsupported", "{}", rec.message);
            assert!(limit_flag);
            assert_eq!(code_of(rec.status, limit_flag), EXIT_CAPACITY);
            let want = format!("f[1] = {:e} is beyond", qp.f[1]);
            assert!(rec.message.starts_with(&want), "{}", rec.message);
            // At the limit itself it is solved.
            qp.f[1] = -limit;
            let (rec, _) = runner.solve(&qp, "p");
            assert_ne!(rec.status, "unsupported", "{}", rec.message);
        });
        worker.expect("spawn").join().expect("no panic");
    }
}
