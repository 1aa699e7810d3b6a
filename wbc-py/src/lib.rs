//! Native part of the `wbc` Python package (bindings stage): the kernel's QP solver, the URDF
//! chain model and the arm simulations behind NumPy arrays. The Python modules in
//! `python/wbc/` wrap these functions into the documented API (`wbc.qp`, `wbc.model`,
//! `wbc.sim`); this file converts and checks arguments, raises `ValueError` naming the
//! offending argument, and releases the GIL around every solve and simulation. Nothing here
//! panics across the boundary: every error is a Python exception.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

use wbc_host::cli::{map_kernel_status, CliProblem, CliSolver, CLI_MAX_M, CLI_MAX_N};
use wbc_host::sim::arm::{run, SimOptions};
use wbc_host::sim::scenario::{Algo, ScenarioId};
use wbc_host::urdf;
use wbc_kernel::model::RobotModel;
use wbc_kernel::qp::{ActiveConstraint, Settings};

fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Runs `f` on a thread with a 64 MiB stack (the formulations' and simulations' workspaces
/// are large), the GIL released meanwhile; a failed spawn or a panic is a `RuntimeError`.
fn on_large_stack<R: Send + 'static>(
    py: Python<'_>,
    f: impl FnOnce() -> R + Send + 'static,
) -> PyResult<R> {
    py.detach(move || {
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(f)
            .map_err(|e| e.to_string())?
            .join()
            .map_err(|_| "the computation panicked".to_string())
    })
    .map_err(PyRuntimeError::new_err)
}

/// A `rows x cols` array with entry `(i, j)` equal to `at(i, j)`.
fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        numpy::ndarray::Array2::from_shape_fn((rows, cols), |(i, j)| at(i, j)),
    )
}

/// A vector argument of length `n` (or its default when absent), checked: the name, the
/// expected length, and no NaN.
fn vector(
    name: &str,
    v: Option<PyReadonlyArray1<'_, f64>>,
    n: usize,
    default: f64,
) -> PyResult<Vec<f64>> {
    let Some(v) = v else {
        return Ok(vec![default; n]);
    };
    let a = v.as_array();
    if a.len() != n {
        return Err(value_error(format!(
            "{name}: expected {n} entries, got {}",
            a.len()
        )));
    }
    let out: Vec<f64> = a.iter().copied().collect();
    if let Some(i) = out.iter().position(|x| x.is_nan()) {
        return Err(value_error(format!("{name}[{i}] is NaN")));
    }
    Ok(out)
}

/// [`vector`] with every entry finite (a model state, a gradient), for required arguments.
fn finite_vector(name: &str, v: PyReadonlyArray1<'_, f64>, n: usize) -> PyResult<Vec<f64>> {
    let out = vector(name, Some(v), n, 0.0)?;
    match out.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(value_error(format!("{name}[{i}] is not finite"))),
        None => Ok(out),
    }
}

/// A matrix argument of shape `(rows, cols)`, row-major, checked as [`vector`]; every entry
/// finite.
fn matrix(
    name: &str,
    m: &PyReadonlyArray2<'_, f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Vec<f64>> {
    let s = m.shape();
    if s != [rows, cols] {
        return Err(value_error(format!(
            "{name}: expected shape ({rows}, {cols}), got ({}, {})",
            s[0], s[1]
        )));
    }
    let a = m.as_array();
    let mut out = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for j in 0..cols {
            let x = a[[i, j]];
            if !x.is_finite() {
                return Err(value_error(format!("{name}[{i}, {j}] is not finite ({x})")));
            }
            out.push(x);
        }
    }
    Ok(out)
}

/// `lo <= hi` entry by entry, or an error naming both arguments.
fn ordered(lo_name: &str, lo: &[f64], hi_name: &str, hi: &[f64]) -> PyResult<()> {
    match lo.iter().zip(hi).position(|(l, h)| l > h) {
        Some(i) => Err(value_error(format!(
            "{lo_name}[{i}] = {:?} > {hi_name}[{i}] = {:?}",
            lo[i], hi[i]
        ))),
        None => Ok(()),
    }
}

/// One QP's checked data, row-major.
struct QpData {
    n: usize,
    m: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    bl: Vec<f64>,
    bu: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
}

#[allow(clippy::too_many_arguments)] // the QP's arguments, as the Python call names them
fn qp_data(
    h: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray1<'_, f64>,
    a: Option<PyReadonlyArray2<'_, f64>>,
    bl: Option<PyReadonlyArray1<'_, f64>>,
    bu: Option<PyReadonlyArray1<'_, f64>>,
    lb: Option<PyReadonlyArray1<'_, f64>>,
    ub: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<QpData> {
    let n = f.as_array().len();
    if n == 0 {
        return Err(value_error("f: a QP has at least one variable"));
    }
    let hv = matrix("H", &h, n, n)?;
    let f = finite_vector("f", f, n)?;
    let (m, av) = match &a {
        Some(a) => {
            let rows = a.shape()[0];
            (rows, matrix("A", a, rows, n)?)
        }
        None => (0, vec![]),
    };
    if a.is_none() && (bl.is_some() || bu.is_some()) {
        return Err(value_error("bl/bu: given without A"));
    }
    let bl = vector("bl", bl, m, f64::NEG_INFINITY)?;
    let bu = vector("bu", bu, m, f64::INFINITY)?;
    let lb = vector("lb", lb, n, f64::NEG_INFINITY)?;
    let ub = vector("ub", ub, n, f64::INFINITY)?;
    ordered("bl", &bl, "bu", &bu)?;
    ordered("lb", &lb, "ub", &ub)?;
    if n > CLI_MAX_N || m > CLI_MAX_M {
        return Err(value_error(format!(
            "H/A: {n} variables and {m} rows exceed the solver's capacity ({CLI_MAX_N} and {CLI_MAX_M})"
        )));
    }
    Ok(QpData {
        n,
        m,
        h: hv,
        f,
        a: av,
        bl,
        bu,
        lb,
        ub,
    })
}

/// The kernel's QP solver at the `wbc` tool's capacity (128 variables, 512 rows), with its
/// problem container; keeps the working set (and, for unchanged `H` and `A`, the factors)
/// from one solve to the next.
#[pyclass(module = "wbc._wbc")]
pub struct NativeSolver {
    problem: Box<CliProblem>,
    solver: Box<CliSolver>,
    settings: Settings<f64>,
    /// The container holds the problem the solver solved last.
    solved: bool,
}

impl NativeSolver {
    /// Fills the container; `true` when `H` and `A` equal the previous problem's (the factors
    /// can be kept).
    fn fill(&mut self, d: &QpData) -> PyResult<bool> {
        let p = &mut *self.problem;
        let same = self.solved
            && p.n() == d.n
            && p.m() == d.m
            && (0..d.n).all(|i| (0..d.n).all(|j| p.hessian()[(i, j)] == d.h[i * d.n + j]))
            && (0..d.m).all(|i| p.row(i)[..d.n] == d.a[i * d.n..(i + 1) * d.n]);
        self.solved = false;
        let err = |e: wbc_kernel::qp::InputError| value_error(format!("invalid QP: {e}"));
        p.reset(d.n, d.m).map_err(err)?;
        {
            let h = p.hessian_mut();
            for i in 0..d.n {
                for j in 0..d.n {
                    h[(i, j)] = d.h[i * d.n + j];
                }
            }
        }
        p.linear_mut().as_mut_slice()[..d.n].copy_from_slice(&d.f);
        for i in 0..d.m {
            p.row_mut(i)[..d.n].copy_from_slice(&d.a[i * d.n..(i + 1) * d.n]);
            p.set_row_bounds(i, d.bl[i], d.bu[i]).map_err(err)?;
        }
        for j in 0..d.n {
            p.set_var_bounds(j, d.lb[j], d.ub[j]).map_err(err)?;
        }
        Ok(same)
    }
}

/// The kernel's `Settings<f64>` with the entries of `overrides` (field name -> value)
/// replacing the defaults, checked by `Settings::validate`; an unknown name, a value of the
/// wrong kind or out of range is a `ValueError` naming the field.
fn settings_from(overrides: Option<Vec<(String, f64)>>) -> PyResult<Settings<f64>> {
    let mut s = Settings::default();
    for (name, v) in overrides.unwrap_or_default() {
        let count = |v: f64| -> PyResult<u32> {
            if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
                Ok(v as u32)
            } else {
                Err(value_error(format!(
                    "settings[{name:?}]: a whole number >= 0, got {v}"
                )))
            }
        };
        macro_rules! fields {
            (reals: $($r:ident)*; counts: $($c:ident)*) => {
                match name.as_str() {
                    $(stringify!($r) => s.$r = v,)*
                    $(stringify!($c) => s.$c = count(v)?,)*
                    _ => {
                        return Err(value_error(format!(
                            "settings: {name:?} is not a setting of the QP solver (one of: {})",
                            [$(stringify!($r),)* $(stringify!($c),)*].join(", ")
                        )))
                    }
                }
            };
        }
        fields!(
            reals: primal_tol dependency_tol install_tol redundancy_tol symmetry_tol
                singular_tol prox_rho prox_tol divergence_limit max_abs_input ray_step_tol
                ray_slope_tol ray_extrapolation kkt_tol;
            counts: max_iterations max_prox_rounds cycling_guard refine_passes
        );
    }
    s.validate()
        .map_err(|e| value_error(format!("settings: {e}")))?;
    Ok(s)
}

/// The outcome of one solve (`wbc.qp.Result`; built here, so that a call costs no
/// Python-level object construction).
///
/// `status` is the exchange format's name, as `wbc qp solve` prints it: `"optimal"` (checked
/// against the KKT conditions on the problem's data), `"iteration_limit"`, `"infeasible"`
/// (also for an unbounded problem), `"invalid_input"` or `"unsupported"`; `kernel_status` is
/// the kernel's own (`"optimal"`, `"unbounded"`, `"inaccurate"`, ...) and `message` says
/// more. `x` is the solution (for `"optimal"`; the last iterate otherwise). At an optimum
/// `H x + f + A' row_multipliers + bound_multipliers = 0`, a multiplier positive at an active
/// upper side and negative at an active lower side. `working_set` lists the active
/// constraints as `(index, upper)`: index `0..n` a bound on `x[index]`, `n..n+m` the row
/// `index - n`; it is the warm start a later solve can take. `solve_time_us`: filling the
/// kernel's container and solving, measured inside Rust.
#[pyclass(module = "wbc._wbc", name = "Result", frozen, get_all)]
pub struct QpResult {
    /// The exchange format's status name.
    status: &'static str,
    /// The kernel's own status.
    kernel_status: String,
    /// More on the status.
    message: String,
    /// The solution (or last iterate).
    x: Py<PyArray1<f64>>,
    /// Multipliers of the bounds.
    bound_multipliers: Py<PyArray1<f64>>,
    /// Multipliers of the rows.
    row_multipliers: Py<PyArray1<f64>>,
    /// Working-set changes.
    iterations: u32,
    /// Objective at `x`.
    objective: f64,
    /// Largest violation at `x`.
    max_violation: f64,
    /// Fill + solve, measured inside Rust.
    solve_time_us: f64,
    /// The final working set as `(index, upper)`.
    working_set: Vec<(u32, bool)>,
}

#[pymethods]
impl QpResult {
    /// `True` when the status is `"optimal"`.
    #[getter]
    fn optimal(&self) -> bool {
        self.status == "optimal"
    }

    fn __repr__(&self) -> String {
        format!(
            "Result(status={:?}, iterations={}, objective={}, message={:?})",
            self.status, self.iterations, self.objective, self.message
        )
    }
}

#[pymethods]
impl NativeSolver {
    /// A solver with the kernel's default settings, `settings` (pairs of a field name of
    /// `wbc_kernel::qp::Settings` and its value) replacing some of them.
    #[new]
    #[pyo3(signature = (settings=None))]
    fn new(settings: Option<Vec<(String, f64)>>) -> PyResult<Self> {
        Ok(Self {
            problem: Box::new(CliProblem::empty()),
            solver: Box::new(CliSolver::new()),
            settings: settings_from(settings)?,
            solved: false,
        })
    }

    /// Solves one QP (see `wbc.qp.solve`). `warm`: `None` for a cold solve, `"previous"` to
    /// start from the previous solve's working set, or a list of `(index, upper)` pairs
    /// seeding it. Returns a dict (status, message, x, the multipliers, iterations,
    /// objective, max_violation, solve_time_us, working_set).
    #[pyo3(signature = (h, f, a=None, bl=None, bu=None, lb=None, ub=None, warm=None))]
    #[allow(clippy::too_many_arguments)] // the QP's arguments, as the Python call names them
    fn solve<'py>(
        &mut self,
        py: Python<'py>,
        h: PyReadonlyArray2<'py, f64>,
        f: PyReadonlyArray1<'py, f64>,
        a: Option<PyReadonlyArray2<'py, f64>>,
        bl: Option<PyReadonlyArray1<'py, f64>>,
        bu: Option<PyReadonlyArray1<'py, f64>>,
        lb: Option<PyReadonlyArray1<'py, f64>>,
        ub: Option<PyReadonlyArray1<'py, f64>>,
        warm: Option<Bound<'py, PyAny>>,
    ) -> PyResult<QpResult> {
        let d = qp_data(h, f, a, bl, bu, lb, ub)?;
        let start = Instant::now();
        let same = self.fill(&d)?;
        // `None`: cold; "previous": the stored working set; a list: a seed.
        let mode = match &warm {
            None => 0,
            Some(w) if w.extract::<String>().is_ok_and(|s| s == "previous") => {
                if same {
                    2
                } else {
                    1
                }
            }
            Some(w) => {
                let seed: Vec<(u32, bool)> = w.extract().map_err(|_| {
                    value_error("warm: None, \"previous\", or a list of (index, upper) pairs")
                })?;
                let ws: Vec<ActiveConstraint> = seed
                    .into_iter()
                    .map(|(id, upper)| ActiveConstraint { id, upper })
                    .collect();
                self.solver
                    .set_working_set(&self.problem, &ws)
                    .map_err(|e| value_error(format!("warm: {e}")))?;
                1
            }
        };
        let (problem, solver, settings) = (&*self.problem, &mut *self.solver, &self.settings);
        let info = py.detach(|| match mode {
            2 => solver.solve_update(problem, settings),
            1 => solver.solve_warm(problem, settings),
            _ => solver.solve(problem, settings),
        });
        self.solved = true;
        let us = start.elapsed().as_secs_f64() * 1e6;
        let (status, message, _) = map_kernel_status(&info.status);
        let ws: Vec<(u32, bool)> = self
            .solver
            .working_set()
            .iter()
            .map(|c| (c.id, c.upper))
            .collect();
        Ok(QpResult {
            status,
            kernel_status: info.status.to_string(),
            message,
            x: PyArray1::from_slice(py, self.solver.solution()).unbind(),
            bound_multipliers: PyArray1::from_slice(py, self.solver.bound_multipliers()).unbind(),
            row_multipliers: PyArray1::from_slice(py, self.solver.row_multipliers()).unbind(),
            iterations: info.iterations,
            objective: info.objective,
            max_violation: info.max_violation,
            solve_time_us: us,
            working_set: ws,
        })
    }
}

/// What one evaluation gives, row-major.
struct ModelOut {
    mass: Vec<f64>,
    bias: Vec<f64>,
    tip_position: Vec<f64>,
    tip_rotation: Vec<f64>,
    jacobian: Vec<f64>,
    jdot_qd: Vec<f64>,
}

/// One evaluation at `(q, qd)` (each of the chain's length).
type Evaluator = Box<dyn Fn(&[f64], &[f64]) -> ModelOut + Send + Sync>;

/// A rigid-body chain loaded from a URDF file, from its root link to `tip`.
#[pyclass(module = "wbc._wbc")]
pub struct NativeChain {
    chain: urdf::UrdfChain,
    /// The kernel chain at its compile-time length, built once.
    eval: Evaluator,
}

/// The evaluator of the kernel chain of `c` with `N` joints (`None` when `N` is not its
/// length).
fn evaluator<const N: usize>(c: &urdf::UrdfChain) -> Option<Evaluator> {
    let chain = c.chain::<N>()?;
    Some(Box::new(move |q: &[f64], qd: &[f64]| {
        let q = nalgebra::SVector::<f64, N>::from_column_slice(q);
        let qd = nalgebra::SVector::<f64, N>::from_column_slice(qd);
        let m = chain.evaluate(&q, &qd);
        let flat = |r: usize, c: usize, at: &dyn Fn(usize, usize) -> f64| {
            (0..r * c).map(|k| at(k / c, k % c)).collect::<Vec<f64>>()
        };
        ModelOut {
            mass: flat(N, N, &|i, j| m.mass[(i, j)]),
            bias: m.bias.iter().copied().collect(),
            tip_position: m.tip_position.iter().copied().collect(),
            tip_rotation: flat(3, 3, &|i, j| m.tip_rotation[(i, j)]),
            jacobian: flat(6, N, &|i, j| m.jacobian[(i, j)]),
            jdot_qd: m.jdot_qd.iter().copied().collect(),
        }
    }))
}

#[pymethods]
impl NativeChain {
    /// Loads the chain of `path` from its root link to the link `tip`.
    #[new]
    fn new(path: &str, tip: &str) -> PyResult<Self> {
        let chain = urdf::load_file(std::path::Path::new(path), tip)
            .map_err(|e| value_error(format!("{path}: {e}")))?;
        macro_rules! dispatch {
            ($($k:literal)*) => {
                match chain.dof() {
                    $($k => evaluator::<$k>(&chain),)*
                    _ => None,
                }
            };
        }
        let eval = dispatch!(1 2 3 4 5 6 7 8 9 10 11 12).ok_or_else(|| {
            value_error(format!(
                "{path}: the chain has {} movable joints; the bindings evaluate 1 to 12",
                chain.dof()
            ))
        })?;
        Ok(Self { chain, eval })
    }

    /// Number of movable joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The movable joints' names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names.clone()
    }

    /// `(lower, upper, velocity, effort)` per joint.
    #[getter]
    fn limits(&self) -> Vec<(f64, f64, f64, f64)> {
        self.chain
            .limits
            .iter()
            .map(|l| (l.lower, l.upper, l.velocity, l.effort))
            .collect()
    }

    /// M, bias, tip pose, Jacobian and `Jdot qd` at `(q, qd)`, as a dict of arrays.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.chain.dof();
        let q = finite_vector("q", q, n)?;
        let qd = finite_vector("qd", qd, n)?;
        let m = (self.eval)(&q, &qd);
        let mat = |v: &[f64], r: usize, c: usize| array2(py, r, c, |i, j| v[i * c + j]);
        let out = PyDict::new(py);
        out.set_item("M", mat(&m.mass, n, n))?;
        out.set_item("bias", PyArray1::from_slice(py, &m.bias))?;
        out.set_item("tip_position", PyArray1::from_slice(py, &m.tip_position))?;
        out.set_item("tip_rotation", mat(&m.tip_rotation, 3, 3))?;
        out.set_item("jacobian", mat(&m.jacobian, 6, n))?;
        out.set_item("jdot_qd", PyArray1::from_slice(py, &m.jdot_qd))?;
        Ok(out)
    }
}

/// Runs one arm simulation (`wbc sim`'s scenario and algorithm names) in `f64` and returns
/// `(columns, summary_json)`: the trajectory's columns as arrays (`t`, `q`, `qd`, `qdd`,
/// `tau` of shape (rows, 4), `tcp`, `tcp_ref` (rows, 3), `alpha`, `limit_target`,
/// `iterations`, `status`) and the summary as JSON text (`summary.json`'s).
#[pyfunction]
#[pyo3(signature = (scenario, algo, steps=None))]
fn sim_run<'py>(
    py: Python<'py>,
    scenario: &str,
    algo: &str,
    steps: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, String)> {
    let sc = match scenario {
        "fixed" => ScenarioId::Fixed,
        "transition" => ScenarioId::Transition,
        _ => {
            return Err(value_error(format!(
                "scenario: {scenario:?} is none of \"fixed\", \"transition\""
            )))
        }
    };
    let al = Algo::parse(algo)
        .filter(|a| sc.supports(*a))
        .ok_or_else(|| {
            value_error(format!(
                "algo: {algo:?} is not an algorithm of scenario {scenario:?} ({})",
                sc.algorithm_names()
            ))
        })?;
    let mut opts = SimOptions::default();
    if let Some(s) = steps {
        if s == 0 {
            return Err(value_error("steps: at least 1"));
        }
        opts.steps = s;
    }
    let r = on_large_stack(py, move || run(sc, al, &opts))?
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let cols = PyDict::new(py);
    let tr = &r.trajectory;
    let scalar =
        |f: &dyn Fn(&wbc_host::sim::arm::Sample) -> f64| -> Vec<f64> { tr.iter().map(f).collect() };
    let block = |k: usize, f: &dyn Fn(&wbc_host::sim::arm::Sample, usize) -> f64| {
        array2(py, tr.len(), k, |row, i| f(&tr[row], i))
    };
    cols.set_item("t", PyArray1::from_vec(py, scalar(&|s| s.t)))?;
    cols.set_item("q", block(4, &|s, i| s.q[i]))?;
    cols.set_item("qd", block(4, &|s, i| s.qd[i]))?;
    cols.set_item("qdd", block(4, &|s, i| s.qdd[i]))?;
    cols.set_item("tau", block(4, &|s, i| s.tau[i]))?;
    cols.set_item("tcp", block(3, &|s, i| s.tcp[i]))?;
    cols.set_item("tcp_ref", block(3, &|s, i| s.tcp_ref[i]))?;
    cols.set_item("alpha", PyArray1::from_vec(py, scalar(&|s| s.alpha)))?;
    cols.set_item(
        "limit_target",
        PyArray1::from_vec(py, scalar(&|s| s.limit_target)),
    )?;
    cols.set_item(
        "iterations",
        PyArray1::from_vec(py, scalar(&|s| f64::from(s.iterations))),
    )?;
    let status: Vec<&str> = tr.iter().map(|s| map_kernel_status(&s.status).0).collect();
    cols.set_item("status", status)?;
    let summary =
        serde_json::to_string(&r.summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((cols, summary))
}

/// Capacities of the task stacks the bindings solve: variables, task rows, hard rows, levels.
const PX: usize = 16;
const PR: usize = 64;
const PH: usize = 16;
const PL: usize = 8;
/// QP capacities of WQP, HQP-nullspace and RHP (variables `>= nx + soft rows`, rows `>= hard
/// rows + bounds + soft rows`), and of GHC (one copy of the free variables per task).
const PQ: usize = PX + PR;
const PM: usize = PH + PX + PR;
const GQ: usize = PL * PX + PR;
type Stack = wbc_kernel::tasks::TaskStack<f64, PX, PR, PH, PL>;

/// One task row from Python: `(level, soft, row, lo, hi, weight)`.
type PyRow = (usize, bool, Vec<f64>, f64, f64, f64);

fn stack_error(what: &str, e: wbc_kernel::qp::InputError) -> PyErr {
    value_error(format!("{what}: {e}"))
}

/// Builds the task stack: `hard` rows `(row, lo, hi)`, variable bounds, and the task rows.
fn build_stack(
    nx: usize,
    hard: &[(Vec<f64>, f64, f64)],
    lb: &[f64],
    ub: &[f64],
    rows: &[PyRow],
    levels: usize,
) -> PyResult<Box<Stack>> {
    let mut ts = Box::new(Stack::new(nx).map_err(|e| stack_error("nx", e))?);
    let row = |r: &[f64], what: &str| -> PyResult<nalgebra::DMatrix<f64>> {
        if r.len() != nx {
            return Err(value_error(format!(
                "{what}: a row of {} entries in a stack of {nx} variables",
                r.len()
            )));
        }
        Ok(nalgebra::DMatrix::from_row_slice(1, nx, r))
    };
    for (i, (r, lo, hi)) in hard.iter().enumerate() {
        let v = nalgebra::DVector::from_element(1, *lo);
        let w = nalgebra::DVector::from_element(1, *hi);
        ts.add_hard(&row(r, "hard")?, &v, &w)
            .map_err(|e| stack_error(&format!("hard row {i}"), e))?;
    }
    for j in 0..nx {
        ts.set_bounds(j, lb[j], ub[j])
            .map_err(|e| stack_error("bounds", e))?;
    }
    for k in 0..levels {
        ts.begin_level().map_err(|e| stack_error("levels", e))?;
        for (i, (_, soft, r, lo, hi, w)) in rows.iter().enumerate().filter(|(_, r)| r.0 == k) {
            let a = row(r, "task")?;
            let (l, h) = (
                nalgebra::DVector::from_element(1, *lo),
                nalgebra::DVector::from_element(1, *hi),
            );
            let res = if *soft {
                ts.add_soft_inequality(&a, &l, &h, *w)
            } else {
                ts.add_task(&a, &l, *w)
            };
            res.map_err(|e| stack_error(&format!("task row {i} (level {k})"), e))?;
        }
    }
    Ok(ts)
}

fn level_dicts<'py>(
    py: Python<'py>,
    levels: &[wbc_kernel::report::LevelReport<f64>],
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    levels
        .iter()
        .map(|l| {
            let d = PyDict::new(py);
            d.set_item("status", map_kernel_status(&l.status).0)?;
            d.set_item("rank", l.rank)?;
            d.set_item("nullspace_dim", l.nullspace_dim)?;
            d.set_item("residual", l.residual)?;
            d.set_item("slack_norm", l.slack_norm)?;
            d.set_item("iterations", l.iterations)?;
            d.set_item("fallback", l.fallback)?;
            d.set_item("active", l.active)?;
            d.set_item("direct", l.direct)?;
            Ok(d)
        })
        .collect()
}

/// What a formulation's solve gives: status, `x`, per-level reports.
struct FormOut {
    status: wbc_kernel::qp::Status,
    x: Vec<f64>,
    levels: Vec<wbc_kernel::report::LevelReport<f64>>,
}

/// Solves a task stack with one of the five formulations (see `wbc.formulation.solve`).
#[pyfunction]
#[pyo3(signature = (nx, hard, lb, ub, rows, levels, algo, psi=None, np=None))]
#[allow(clippy::too_many_arguments)] // the stack's parts, as the Python wrapper passes them
fn formulation_solve<'py>(
    py: Python<'py>,
    nx: usize,
    hard: Vec<(Vec<f64>, f64, f64)>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    rows: Vec<PyRow>,
    levels: usize,
    algo: &str,
    psi: Option<Vec<Vec<f64>>>,
    np: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use wbc_host::formulation::{ghc, hqp_original, priority, rhp};
    if nx == 0 || nx > PX || hard.len() > PH || rows.len() > PR || levels == 0 || levels > PL {
        return Err(value_error(format!(
            "the stack ({nx} variables, {} hard rows, {} task rows, {levels} levels) must have 1 to {PX} variables, at most {PH} hard rows, {PR} task rows and 1 to {PL} levels",
            hard.len(),
            rows.len()
        )));
    }
    if lb.len() != nx || ub.len() != nx {
        return Err(value_error(format!("lb/ub: expected {nx} entries each")));
    }
    if let Some(i) = rows.iter().position(|r| r.0 >= levels) {
        return Err(value_error(format!(
            "task row {i}: level beyond the stack's {levels}"
        )));
    }
    let ts = build_stack(nx, &hard, &lb, &ub, &rows, levels)?;
    let s = wbc_kernel::report::WbcSettings::<f64>::default();
    let psi_of = |r: usize, c: usize| -> PyResult<priority::Psi<f64, PL, PL>> {
        let Some(p) = &psi else {
            return Err(value_error("psi: required"));
        };
        if p.len() != r || p.iter().any(|row| row.len() != c) {
            return Err(value_error(format!("psi: expected shape ({r}, {c})")));
        }
        priority::Psi::from_fn(r, c, |i, j| p[i][j]).map_err(|e| value_error(format!("psi: {e}")))
    };
    let algo_owned = algo.to_string();
    let hard_eq = (0..ts.hard_rows())
        .filter(|&r| ts.hard_is_equality(r))
        .count();
    let np = np.unwrap_or(nx.saturating_sub(hard_eq));
    // GHC's and RHP's priorities, checked with the GIL held (errors are Python's).
    let ghc_psi = if algo == "ghc" {
        let p = match &psi {
            Some(_) => psi_of(levels, levels)?,
            None => *priority::GhcPriority::<f64, PL>::strict(levels)
                .map_err(|e| value_error(format!("psi: {e}")))?
                .psi(),
        };
        Some(
            priority::GhcPriority::<f64, PL>::new(p, s.priority_tol)
                .map_err(|e| value_error(format!("psi: {e}")))?,
        )
    } else {
        None
    };
    let rhp_psi = if algo == "rhp" {
        let p = match &psi {
            Some(v) => psi_of(v.len(), levels)?,
            None => *priority::RhpPriority::<f64, PL, PL>::strict(levels)
                .map_err(|e| value_error(format!("psi: {e}")))?
                .psi(),
        };
        Some(
            priority::RhpPriority::<f64, PL, PL>::new(p, s.priority_tol)
                .map_err(|e| value_error(format!("psi: {e}")))?,
        )
    } else {
        None
    };
    if !["wqp", "hqp-nullspace", "hqp-original", "ghc", "rhp"].contains(&algo) {
        return Err(value_error(format!(
            "algo: {algo:?} is none of \"wqp\", \"hqp-nullspace\", \"hqp-original\", \"ghc\", \"rhp\""
        )));
    }
    // The workspaces are large: built and solved on a large stack, the GIL released.
    let out: FormOut = on_large_stack(py, move || -> FormOut {
        // (Not reached: the priorities were built above for "ghc" and "rhp".)
        let no_psi = || FormOut {
            status: wbc_kernel::qp::Status::from(wbc_kernel::qp::InputError::new(
                "psi",
                0,
                wbc_kernel::qp::InputErrorKind::Length,
            )),
            x: vec![],
            levels: vec![],
        };
        let of = |r: &wbc_kernel::report::WbcReport<f64, PL>, x: &[f64]| FormOut {
            status: r.status,
            x: x.to_vec(),
            levels: r.level[..r.levels.min(PL)].to_vec(),
        };
        match algo_owned.as_str() {
            "wqp" => {
                let mut w = Box::new(wbc_kernel::wqp::Wqp::<f64, PX, PQ, PM>::new());
                let r = w.solve(&ts, &s, false);
                of(&r, w.solution())
            }
            "hqp-nullspace" => {
                let mut h = Box::new(wbc_kernel::hqp::HqpNullspace::<f64, PX, PQ, PM, PL>::new());
                let r = h.solve(&ts, &s, false);
                of(&r, h.solution())
            }
            "hqp-original" => {
                let mut h = hqp_original::HqpOriginal::new(hqp_original::Backend::Kernel);
                let (x, lv) = h.solve(&ts, &s, |_, _| {});
                let status = lv
                    .iter()
                    .map(|l| l.status)
                    .find(|st| *st != wbc_kernel::qp::Status::Optimal)
                    .unwrap_or(wbc_kernel::qp::Status::Optimal);
                let levels = lv
                    .iter()
                    .map(|l| wbc_kernel::report::LevelReport {
                        status: l.status,
                        iterations: l.iterations,
                        fallback: l.fallback,
                        ..Default::default()
                    })
                    .collect();
                FormOut { status, x, levels }
            }
            "ghc" => match ghc_psi {
                Some(psi) => {
                    let mut g = Box::new(ghc::Ghc::<f64, PX, PH, GQ, PM, PL>::new(np));
                    let r = g.solve(&ts, &psi, &s, false);
                    of(&r, g.solution())
                }
                None => no_psi(),
            },
            _ => match rhp_psi {
                Some(psi) => {
                    let mut h = Box::new(rhp::Rhp::<f64, PX, PQ, PM, PL, PL>::new());
                    let r = h.solve(&ts, &psi, &s, false);
                    of(&r, h.solution())
                }
                None => no_psi(),
            },
        }
    })?;
    let d = PyDict::new(py);
    let (status, message, _) = map_kernel_status(&out.status);
    d.set_item("status", status)?;
    d.set_item("message", message)?;
    d.set_item("x", PyArray1::from_slice(py, &out.x))?;
    d.set_item("levels", level_dicts(py, &out.levels)?)?;
    Ok(d)
}

/// Runs the reaching scenario (`wbc sim --scenario reach`) on the chain of `urdf` to `tip`
/// with `algo` (`"wqp"` or `"hqp-nullspace"`) and returns `(columns, summary_json)`: `t`,
/// `q`, `qd`, `tau` (rows, dof), `tip` (rows, 3), `position_error`, `orientation_error`,
/// `iterations`, `status`, and the summary as JSON text.
#[pyfunction]
#[pyo3(signature = (urdf, tip, algo, steps=None))]
fn reach_run<'py>(
    py: Python<'py>,
    urdf: &str,
    tip: &str,
    algo: &str,
    steps: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, String)> {
    use wbc_host::sim::reach::{run_reach, ReachAlgo};
    let al = match algo {
        "wqp" => ReachAlgo::Wqp,
        "hqp-nullspace" => ReachAlgo::HqpNullspace,
        _ => {
            return Err(value_error(format!(
                "algo: {algo:?} is none of \"wqp\", \"hqp-nullspace\" (the reaching scenario's)"
            )))
        }
    };
    let steps = steps.unwrap_or(10_000);
    if steps == 0 {
        return Err(value_error("steps: at least 1"));
    }
    let chain = urdf::load_file(std::path::Path::new(urdf), tip)
        .map_err(|e| value_error(format!("{urdf}: {e}")))?;
    let tip = tip.to_string();
    let r = on_large_stack(py, move || run_reach(&chain, &tip, al, steps))?.map_err(value_error)?;
    let n = r.joints.len();
    let sm = &r.samples;
    let block = |k: usize, f: &dyn Fn(&wbc_host::sim::reach::ReachSample, usize) -> f64| {
        array2(py, sm.len(), k, |row, i| f(&sm[row], i))
    };
    let cols = PyDict::new(py);
    cols.set_item(
        "t",
        PyArray1::from_vec(py, sm.iter().map(|s| s.t).collect()),
    )?;
    cols.set_item("q", block(n, &|s, i| s.q[i]))?;
    cols.set_item("qd", block(n, &|s, i| s.qd[i]))?;
    cols.set_item("tau", block(n, &|s, i| s.tau[i]))?;
    cols.set_item("tip", block(3, &|s, i| s.tip[i]))?;
    cols.set_item(
        "position_error",
        PyArray1::from_vec(py, sm.iter().map(|s| s.position_error).collect()),
    )?;
    cols.set_item(
        "orientation_error",
        PyArray1::from_vec(py, sm.iter().map(|s| s.orientation_error).collect()),
    )?;
    cols.set_item(
        "iterations",
        PyArray1::from_vec(py, sm.iter().map(|s| f64::from(s.iterations)).collect()),
    )?;
    let status: Vec<&str> = sm.iter().map(|s| map_kernel_status(&s.status).0).collect();
    cols.set_item("status", status)?;
    let summary =
        serde_json::to_string(&r.summary()).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((cols, summary))
}

/// The native module `wbc._wbc`.
#[pymodule]
fn _wbc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeSolver>()?;
    m.add_class::<QpResult>()?;
    m.add_class::<NativeChain>()?;
    m.add_function(wrap_pyfunction!(sim_run, m)?)?;
    m.add_function(wrap_pyfunction!(reach_run, m)?)?;
    m.add_function(wrap_pyfunction!(formulation_solve, m)?)?;
    Ok(())
}
