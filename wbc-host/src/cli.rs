//! The `wbc` command-line tool, as a library so that it can be tested in-process.
//!
//! ```text
//! wbc qp solve FILE [--solver kernel|clarabel|both] [--warm] [--max-iter K]
//! ```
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
//! With `--solver both` a third object follows the two, comparing them ([`CompareRecord`]):
//!
//! ```text
//! {"name":"simple","solver":"both","kernel_status":"optimal","clarabel_status":"optimal",
//!  "max_abs_diff_x":3.1e-11,"abs_diff_objective":2.0e-12}
//! ```
//!
//! `max_abs_diff_x` is `max_j |x_kernel[j] - x_clarabel[j]|`, and `abs_diff_objective` the
//! difference of the two objectives; each is `null` when either solver returned no `x`.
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
//! kernel's capacity of 128 variables`) and `NumericalFailure` → `unsupported`.
//! The kernel's `InvalidInput` of kind `OutOfRange` is not invalid input: the exchange format
//! allows any finite number, and the kernel refuses magnitudes beyond its
//! `Settings::max_abs_input` (`1e100` in `f64`) in `H`, `f`, `A` and finite bounds. It is
//! reported as `unsupported` with exit status 5, like the capacity, the message naming the
//! entry, its value and the limit ([`range_message`]): `ub[0] = 2e150 is beyond the kernel's
//! input range 1e100 (Settings::max_abs_input); ...`. Clarabel has no such limit and solves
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
//! | 0 | every problem optimal for every selected solver |
//! | 2 | invalid input: unreadable file, a file without problems, malformed JSON, a field the reader refuses, or a solver's `invalid_input` (such as the kernel's non-convex `H`); also a command-line usage error |
//! | 5 | some problem exceeds the kernel's capacity ([`CLI_MAX_N`] variables, [`CLI_MAX_M`] rows) or input range (a magnitude beyond `Settings::max_abs_input`, `1e100`); only when the kernel is selected |
//! | 3 | some problem infeasible (or unbounded) |
//! | 4 | some problem hit the iteration limit |
//! | 1 | some other failure (kernel `NumericalFailure`, Clarabel numerical trouble) |
//!
//! When several apply, the most severe wins, in the order of the table: **2 > 5 > 3 > 4 > 1**.
//! Every problem of a file is still solved and printed before the tool exits. No input makes
//! the tool panic; output errors (a closed pipe) are ignored.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use serde::Serialize;
use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem, QpSolver, Settings, Status};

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
}

/// `wbc qp ...` commands.
#[derive(Debug, Subcommand)]
pub enum QpCommand {
    /// Solve every problem of a .json or .jsonl file and print one JSON result per problem and
    /// solver.
    Solve(SolveArgs),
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
    /// Warm-start each .jsonl problem from the working set of the one before (kernel only).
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
}

/// Severity rank of an exit code (higher wins): 2 > 5 > 3 > 4 > 1 > 0.
fn severity(code: i32) -> u8 {
    match code {
        EXIT_INVALID => 5,
        EXIT_CAPACITY => 4,
        EXIT_INFEASIBLE => 3,
        EXIT_ITERATION_LIMIT => 2,
        EXIT_OTHER => 1,
        _ => 0,
    }
}

/// The more severe of two exit codes, by the order 2 > 5 > 3 > 4 > 1 > 0.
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
        Status::Unsolved => ("unsupported", "not solved".into(), false),
    }
}

/// The message for the kernel's refusal of a finite entry beyond its input range
/// (`Settings::max_abs_input`, `limit`): `"H[1][1] = 2e150 is beyond the kernel's input range
/// 1e100 (Settings::max_abs_input); ..."`, with the entry named in the exchange format's terms
/// and its value from `qp`. The exchange format allows any finite number, so this is a limit of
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
}

impl KernelRunner {
    /// A runner with default kernel settings, `max_iterations` replaced by `max_iter` when
    /// given; `warm` makes every solve a `solve_warm` from the previous working set.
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
        }
    }

    /// Solves `qp` with the kernel and reports it as a [`SolveRecord`], plus whether an
    /// `unsupported` status is one of the kernel's limits: its capacity, or its input range
    /// (an entry beyond `Settings::max_abs_input`, which the kernel reports as
    /// `InvalidInput` of kind `OutOfRange` and the tool as `unsupported`, see
    /// [`range_message`]).
    pub fn solve(&mut self, qp: &DenseQp, name: &str) -> (SolveRecord, bool) {
        let start = Instant::now();
        if let Err(e) = qp.fill_kernel(&mut *self.problem) {
            let us = start.elapsed().as_secs_f64() * 1e6;
            let (status, message, capacity) = map_kernel_status(&Status::from(e));
            let rec = record(name, "kernel", status, None, None, 0, us, message);
            return (rec, capacity);
        }
        let info = if self.warm {
            self.solver.solve_warm(&self.problem, &self.settings)
        } else {
            self.solver.solve(&self.problem, &self.settings)
        };
        let us = start.elapsed().as_secs_f64() * 1e6;
        let (mut status, mut message, mut capacity) = map_kernel_status(&info.status);
        if let Status::InvalidInput(e) = &info.status {
            if e.kind == InputErrorKind::OutOfRange {
                status = "unsupported";
                message = range_message(qp, e, self.settings.max_abs_input);
                capacity = true;
            }
        }
        let keep = matches!(info.status, Status::Optimal | Status::IterationLimit);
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

/// Compares two results of the same problem.
pub fn compare(kernel: &SolveRecord, clarabel: &SolveRecord) -> CompareRecord {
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
    CompareRecord {
        name: kernel.name.clone(),
        solver: "both",
        kernel_status: kernel.status,
        clarabel_status: clarabel.status,
        max_abs_diff_x,
        abs_diff_objective,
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
                print_json(out, &compare(k, &rec));
            }
        }
    }
    code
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
                Command::Sim(args) => crate::cli_sim::run_sim(args, &mut out, &mut err),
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
    fn severity_order_is_2_5_3_4_1() {
        let order = [
            EXIT_INVALID,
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

    #[test]
    fn compare_needs_both_points() {
        let a = record(
            "p",
            "kernel",
            "optimal",
            Some(vec![1.0, 2.0]),
            Some(1.0),
            1,
            1.0,
            String::new(),
        );
        let b = record(
            "p",
            "clarabel",
            "optimal",
            Some(vec![1.5, 1.0]),
            Some(0.5),
            1,
            1.0,
            String::new(),
        );
        let c = compare(&a, &b);
        assert_eq!(c.max_abs_diff_x, Some(1.0));
        assert_eq!(c.abs_diff_objective, Some(0.5));
        let none = record(
            "p",
            "clarabel",
            "infeasible",
            None,
            None,
            1,
            1.0,
            String::new(),
        );
        let c = compare(&a, &none);
        assert_eq!(c.max_abs_diff_x, None);
        assert_eq!(c.clarabel_status, "infeasible");
    }
}
