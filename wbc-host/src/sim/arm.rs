//! The closed loop of the arm simulations (`docs/arm4-scenario.md`, "Simulation"): one
//! controller per algorithm, the plant, and what every cycle records.
//!
//! Each cycle `k = 0..steps`: the scenario's reference at `t = k dt` (and in scenario B the
//! joint-limit task and its activation at `q_k`), the controller's solve, then the plant
//! `qdd_sim = M^-1 (tau - c)`, `qd += dt qdd_sim`, `q += dt qd` (semi-implicit Euler).
//! The step is timed (wall clock, for the paper's Fig. 8-9; never asserted on), with the part
//! spent inside QP solves read from the formulation's clock hook.

use std::time::Instant;

use nalgebra::Vector4;
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{
    build_tasks, ArmController, ArmParams, ArmTasks, LimitTask, Priority, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::{QpProblem, Status};
use wbc_kernel::report::{WbcReport, WbcSettings};
use wbc_kernel::tasks::RowKind;
use wbc_kernel::Real;

use super::output::Summary;
use super::scenario::{Algo, ScenarioA, ScenarioB, ScenarioId};
use crate::dense::DenseQp;
use crate::formulation::ghc::Ghc;
use crate::formulation::hqp_original::{wqp_qp, Backend, HqpOriginal};
use crate::formulation::no_priority::NoPriority;
use crate::formulation::priority::{GhcPriority, Psi, RhpPriority};
use crate::formulation::rhp::Rhp;

/// GHC at the arm's capacity: 8 variables, 4 hard rows, 5 task copies of 4, 16 QP rows.
pub type ArmGhc<T> = Ghc<T, 8, 4, 20, 16, ARM_LEVELS>;
/// RHP at the arm's capacity: 8 variables, 16 QP rows, 5 tasks on at most 5 levels.
pub type ArmRhp<T> = Rhp<T, 8, 8, 16, ARM_LEVELS, ARM_LEVELS>;
/// The "no priority" baseline at the arm's capacity.
pub type ArmNoPriority<T> = NoPriority<T, 8, 4, 8, 8, ARM_LEVELS>;
/// The arm's joint accelerations: the variables GHC projects (`x = [qdd; tau]`).
pub const ARM_JOINTS: usize = 4;

/// Options of a run.
#[derive(Clone, Copy, Debug)]
pub struct SimOptions {
    /// Cycles (10 000 = 10 s).
    pub steps: usize,
    /// Control period (1 ms).
    pub dt: f64,
    /// Working-set changes allowed per QP (`WbcSettings::qp.max_iterations`); `None` keeps
    /// the default (1000). A small cap shows what a firmware's iteration budget does to
    /// the closed loop: a QP that needs more ends `IterationLimit` with its last iterate.
    pub max_iterations: Option<u32>,
    /// The form in which an observer of [`run_arm`] sees the kernel WQP's QPs.
    pub qp_form: QpForm,
}

/// The form of the kernel WQP's QP that an observer sees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QpForm {
    /// The QPs the controller solves: for WQP and HQP-nullspace, over the nullspace of the
    /// hard equalities (then the soft slacks).
    #[default]
    Solved,
    /// WQP (`wqp1`, `wqp2`) only: the same cycle's QP in the paper's form, eq. 8 over
    /// `[qdd; tau; v]` with the dynamics as equality rows
    /// ([`crate::formulation::hqp_original::wqp_qp`]), with the controller's solution.
    Paper,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            steps: 10_000,
            dt: 1e-3,
            max_iterations: None,
            qp_form: QpForm::Solved,
        }
    }
}

impl SimOptions {
    /// The formulation settings of a run: the defaults for `T` with
    /// [`SimOptions::max_iterations`] applied.
    pub fn wbc_settings<T: Real>(&self) -> WbcSettings<T> {
        let mut s = WbcSettings::<T>::default();
        if let Some(k) = self.max_iterations {
            s.qp.max_iterations = k;
        }
        s
    }
}

/// One trajectory row: the state at `t` and the command computed there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time of the cycle.
    pub t: f64,
    /// Joint angles at `t`.
    pub q: [f64; 4],
    /// Joint velocities at `t`.
    pub qd: [f64; 4],
    /// Commanded accelerations (the solution's `qdd`).
    pub qdd: [f64; 4],
    /// Applied torques.
    pub tau: [f64; 4],
    /// TCP `(x, y, theta)` at `t`.
    pub tcp: [f64; 3],
    /// TCP reference `(x, y, theta)` at `t`.
    pub tcp_ref: [f64; 3],
    /// Activation `alpha` of the joint-limit task at `q` (eq. 35; 0 in scenario A).
    pub alpha: f64,
    /// Target acceleration of the joint-limit task (eq. 32; 0 in scenario A).
    pub limit_target: f64,
    /// Acceleration loss per task, PD-expected minus achieved, `b_i - A_i x` at the solution
    /// `x = [qdd; tau]`: x, y, theta, the 2-norm over the posture rows, the joint limit.
    pub acc_loss: [f64; 5],
    /// Wall time of the control step outside the QP solves (model, tasks, problem building).
    pub build_us: f64,
    /// Wall time inside the QP solves.
    pub solve_us: f64,
    /// Largest per-QP iteration count of the cycle.
    pub iterations: u32,
    /// Status of the cycle's solve.
    pub status: Status,
}

/// What one control step hands back to the loop.
struct StepOut<T> {
    qdd: Vector4<T>,
    tau: Vector4<T>,
    iterations: u32,
    status: Status,
    solve_ns: u64,
    acc_loss: [f64; 5],
}

/// What a cycle's controller gets.
struct CycleIn<'a, T> {
    q: &'a Vector4<T>,
    qd: &'a Vector4<T>,
    reference: &'a TcpReference<T>,
    limit: Option<LimitTask<T>>,
}

/// A QP the controller solved in a cycle, with the solution its solver returned (widened to
/// `f64`): for export (`--export-qps`) and for cross-checks against another solver.
/// Called as `obs(cycle, level, qp, solution)`.
pub type QpObserver<'a> = dyn FnMut(usize, usize, &DenseQp, &[f64]) + 'a;

/// A controller's view of the observer: `obs(level, qp, solution)` within one cycle.
type LevelObserver<'a> = dyn FnMut(usize, &DenseQp, &[f64]) + 'a;

/// A finished run.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// The scenario run.
    pub scenario: ScenarioId,
    /// The algorithm run.
    pub algo: Algo,
    /// One row per cycle, plus the final state as the last row (`t = steps * dt`, zero
    /// command, status `Unsolved`).
    pub trajectory: Vec<Sample>,
    /// The run's summary (`summary.json`).
    pub summary: Summary,
}

/// The priority matrices of a run: fixed, or `Psi_0 -> Psi_1` by the joint limit's alpha.
#[derive(Clone, Copy, Debug)]
enum PsiPlan<T, const R: usize, const C: usize> {
    Fixed(Psi<T, R, C>),
    Transition(Psi<T, R, C>, Psi<T, R, C>),
}

impl<T: Real, const R: usize, const C: usize> PsiPlan<T, R, C> {
    fn at(&self, alpha: T) -> Psi<T, R, C> {
        match self {
            PsiPlan::Fixed(p) => *p,
            // Same shapes by construction: `lerp` cannot fail here; keep `p0` if it did.
            PsiPlan::Transition(p0, p1) => p0.lerp(p1, alpha).unwrap_or(*p0),
        }
    }
}

/// A controller of one algorithm, with its workspaces (boxed: created once, reused every
/// cycle, no allocation inside a step).
enum Controller<T: Real> {
    Kernel {
        ctl: Box<ArmController<T>>,
        priority: Priority<T>,
    },
    Ghc {
        ws: Box<ArmGhc<T>>,
        ts: Box<ArmTasks<T>>,
        psi: PsiPlan<T, ARM_LEVELS, ARM_LEVELS>,
    },
    Rhp {
        ws: Box<ArmRhp<T>>,
        ts: Box<ArmTasks<T>>,
        psi: PsiPlan<T, ARM_LEVELS, ARM_LEVELS>,
    },
    NoPriority {
        ws: Box<ArmNoPriority<T>>,
        ts: Box<ArmTasks<T>>,
    },
}

/// Why a run could not start.
#[derive(Clone, Debug, PartialEq)]
pub struct SimError(pub String);

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SimError {}

fn unsupported(sc: ScenarioId, algo: Algo) -> SimError {
    SimError(format!(
        "algorithm '{}' does not run in scenario '{}' (available: {})",
        algo.name(),
        sc.name(),
        sc.algorithm_names()
    ))
}

impl<T: Real> Controller<T> {
    fn new(sc: ScenarioId, algo: Algo) -> Result<Self, SimError> {
        if !sc.supports(algo) {
            return Err(unsupported(sc, algo));
        }
        let params = sc.params::<T>();
        let ts = || Box::new(ArmTasks::<T>::with_full_width());
        let strict_ghc = |r| GhcPriority::<T, ARM_LEVELS>::strict(r).map(|p| *p.psi());
        let strict_rhp = |r| RhpPriority::<T, ARM_LEVELS, ARM_LEVELS>::strict(r).map(|p| *p.psi());
        let bad = |e: crate::formulation::priority::PriorityError| SimError(e.to_string());
        Ok(match algo {
            Algo::Wqp1 | Algo::Wqp2 | Algo::HqpNullspace => {
                let priority = match (algo, sc) {
                    (Algo::Wqp1, ScenarioId::Fixed) => Priority::Weighted(ScenarioA::wqp1()),
                    (Algo::Wqp1, ScenarioId::Transition) => Priority::Weighted(ScenarioB::wqp1()),
                    (Algo::Wqp2, _) => Priority::Weighted(ScenarioA::wqp2()),
                    _ => Priority::Nullspace,
                };
                Controller::Kernel {
                    ctl: Box::new(ArmController::new(Arm4::paper(), params)),
                    priority,
                }
            }
            Algo::Ghc => Controller::Ghc {
                ws: Box::new(ArmGhc::new(ARM_JOINTS)),
                ts: ts(),
                psi: match sc {
                    ScenarioId::Fixed => PsiPlan::Fixed(strict_ghc(4).map_err(bad)?),
                    ScenarioId::Transition => {
                        let (a, b) = ScenarioB::ghc_psi();
                        PsiPlan::Transition(a, b)
                    }
                },
            },
            Algo::Rhp | Algo::Rhp1 | Algo::Rhp2 => Controller::Rhp {
                ws: Box::new(ArmRhp::new()),
                ts: ts(),
                psi: match algo {
                    Algo::Rhp => PsiPlan::Fixed(strict_rhp(4).map_err(bad)?),
                    Algo::Rhp1 => {
                        let (a, b) = ScenarioB::rhp1_psi();
                        PsiPlan::Transition(a, b)
                    }
                    _ => {
                        let (a, b) = ScenarioB::rhp2_psi();
                        PsiPlan::Transition(a, b)
                    }
                },
            },
            Algo::NoPriority => Controller::NoPriority {
                ws: Box::new(ArmNoPriority::new(ARM_JOINTS)),
                ts: ts(),
            },
            Algo::HqpOriginal | Algo::HqpOriginalClarabel => {
                return Err(SimError(
                    "hqp-original runs on the host in f64 only (run_hqp_original)".into(),
                ))
            }
        })
    }

    /// One control step; `warm` after the first. `obs` sees every QP with its solution.
    fn step(
        &mut self,
        c: &CycleIn<T>,
        params: &ArmParams<T>,
        settings: &WbcSettings<T>,
        warm: bool,
        clock: &mut dyn FnMut() -> u64,
        obs: &mut Option<&mut LevelObserver>,
    ) -> StepOut<T> {
        match self {
            Controller::Kernel { ctl, priority } => {
                let mut rec = Recorder::new(obs.is_some());
                let mut out = wbc_kernel::arm4_control::ArmCommand {
                    qdd: Vector4::zeros(),
                    tau: Vector4::zeros(),
                    report: Default::default(),
                };
                ctl.step_clocked(
                    *priority,
                    c.q,
                    c.qd,
                    c.reference,
                    c.limit,
                    |lev, qp| rec.keep(lev, qp),
                    &mut *clock,
                    &mut out,
                );
                rec.report(obs, |lev| match priority {
                    Priority::Weighted(_) => ctl.wqp().qp_solution(),
                    Priority::Nullspace => ctl.hqp().level_solution(lev),
                });
                let x = joined(&out.qdd, &out.tau);
                StepOut {
                    acc_loss: task_losses(&ctl.tasks, &x),
                    qdd: out.qdd,
                    tau: out.tau,
                    iterations: out.report.max_level_iterations,
                    status: out.report.status,
                    solve_ns: out.report.solve_ticks,
                }
            }
            Controller::Ghc { ws, ts, psi } => {
                let alpha = c.limit.map(|l| l.alpha).unwrap_or(T::zero());
                let psi = match GhcPriority::new(psi.at(alpha), settings.priority_tol) {
                    Ok(p) => p,
                    Err(_) => return refused(),
                };
                if !hierarchy(c, params, ts) {
                    return refused();
                }
                let mut rec = Recorder::new(obs.is_some());
                let rep = ws.solve_clocked(
                    ts,
                    &psi,
                    settings,
                    warm,
                    |lev, qp| rec.keep(lev, qp),
                    &mut *clock,
                );
                rec.report(obs, |_| ws.qp_solution());
                finish(ws.solution(), ts, &rep, params)
            }
            Controller::Rhp { ws, ts, psi } => {
                let alpha = c.limit.map(|l| l.alpha).unwrap_or(T::zero());
                let psi = match RhpPriority::new(psi.at(alpha), settings.priority_tol) {
                    Ok(p) => p,
                    Err(_) => return refused(),
                };
                if !hierarchy(c, params, ts) {
                    return refused();
                }
                let mut rec = Recorder::new(obs.is_some());
                let rep = ws.solve_clocked(
                    ts,
                    &psi,
                    settings,
                    warm,
                    |lev, qp| rec.keep(lev, qp),
                    &mut *clock,
                );
                rec.report(obs, |lev| ws.level_solution(lev));
                finish(ws.solution(), ts, &rep, params)
            }
            Controller::NoPriority { ws, ts } => {
                if !hierarchy(c, params, ts) {
                    return refused();
                }
                let mut rec = Recorder::new(obs.is_some());
                let rep = ws.solve_clocked(ts, settings, |lev, qp| rec.keep(lev, qp), &mut *clock);
                rec.report(obs, |lev| ws.task_solution(lev));
                finish(ws.solution(), ts, &rep, params)
            }
        }
    }
}

/// Fills `ts` with the cycle's hierarchy, all row weights 1 (the priority is `Psi`'s);
/// `false` when the state was refused (non-finite model data).
fn hierarchy<T: Real>(c: &CycleIn<T>, params: &ArmParams<T>, ts: &mut ArmTasks<T>) -> bool {
    let model = Arm4::<T>::paper().model(c.q, c.qd);
    build_tasks(
        &model,
        c.q,
        c.qd,
        c.reference,
        params,
        c.limit,
        &[T::one(); ARM_LEVELS],
        ts,
    )
    .is_ok()
}

/// The QPs of one step (only when someone observes: converting them allocates), kept until
/// their solutions are known; a retried level's last QP is the one its solution belongs to.
struct Recorder {
    on: bool,
    qps: Vec<(usize, DenseQp)>,
}

impl Recorder {
    fn new(on: bool) -> Self {
        Self {
            on,
            qps: Vec::new(),
        }
    }

    fn keep<T: Real, const N: usize, const M: usize>(
        &mut self,
        lev: usize,
        qp: &QpProblem<T, N, M>,
    ) {
        if self.on {
            self.keep_dense(lev, DenseQp::from_kernel(qp, None));
        }
    }

    fn keep_dense(&mut self, lev: usize, qp: DenseQp) {
        match self.qps.iter_mut().find(|(l, _)| *l == lev) {
            Some(e) => e.1 = qp,
            None => self.qps.push((lev, qp)),
        }
    }

    /// Passes every kept QP with its level's solution to the observer.
    fn report<'a, T: Real + 'a>(
        &self,
        obs: &mut Option<&mut LevelObserver>,
        solution: impl Fn(usize) -> &'a [T],
    ) {
        if let Some(o) = obs.as_mut() {
            for (lev, qp) in &self.qps {
                o(*lev, qp, &widen(solution(*lev)));
            }
        }
    }
}

fn widen<T: Real>(x: &[T]) -> Vec<f64> {
    x.iter().map(|v| v.to_f64()).collect()
}

fn joined<T: Real>(qdd: &Vector4<T>, tau: &Vector4<T>) -> [T; 8] {
    let mut x = [T::zero(); 8];
    for i in 0..4 {
        x[i] = qdd[i];
        x[4 + i] = tau[i];
    }
    x
}

/// A step whose input was refused before solving: zero command.
fn refused<T: Real>() -> StepOut<T> {
    StepOut {
        qdd: Vector4::zeros(),
        tau: Vector4::zeros(),
        iterations: 0,
        status: Status::InvalidInput(wbc_kernel::qp::InputError::new(
            "tasks",
            0,
            wbc_kernel::qp::InputErrorKind::NonFinite,
        )),
        solve_ns: 0,
        acc_loss: [0.0; 5],
    }
}

/// The command of a host formulation's solution `x = [qdd; tau]`: torques clamped to the
/// limits (they hold already when the solve was optimal).
fn finish<T: Real>(
    x: &[T],
    ts: &ArmTasks<T>,
    rep: &WbcReport<T, ARM_LEVELS>,
    params: &ArmParams<T>,
) -> StepOut<T> {
    let mut qdd = Vector4::zeros();
    let mut tau = Vector4::zeros();
    if x.len() >= 8 {
        for i in 0..4 {
            qdd[i] = x[i];
            let lim = params.tau_max[i];
            tau[i] = x[4 + i].larger(-lim).smaller(lim);
        }
    }
    StepOut {
        acc_loss: task_losses(ts, x),
        qdd,
        tau,
        iterations: rep.max_level_iterations,
        status: rep.status,
        solve_ns: rep.solve_ticks,
    }
}

/// `b_i - A_i x` per task of the arm's stack: x, y, theta, the posture rows' 2-norm, the
/// joint limit (0 when absent).
fn task_losses<T: Real>(ts: &ArmTasks<T>, x: &[T]) -> [f64; 5] {
    let mut out = [0.0; 5];
    for (k, o) in out.iter_mut().enumerate().take(ts.levels().min(5)) {
        let mut sq = 0.0;
        let mut last = 0.0;
        for r in ts.level_rows(k) {
            let Ok((kind, _, b, _)) = ts.task_row_info(r) else {
                continue;
            };
            if kind != RowKind::Equality {
                continue;
            }
            let ax: f64 = ts
                .task_row(r)
                .iter()
                .zip(x)
                .map(|(a, v)| a.to_f64() * v.to_f64())
                .sum();
            last = b.to_f64() - ax;
            sq += last * last;
        }
        *o = if k == 3 { sq.sqrt() } else { last };
    }
    out
}

/// Runs `algo` in scenario `sc` with the controller in scalar `T` (the plant is integrated in
/// `T` too). HQP-original is host-only and `f64`: see [`run_hqp_original`]. `obs` sees every
/// QP solved with its solution (converting them costs allocations; `None` for a plain run);
/// with an observer HQP-nullspace solves every level as a QP (`direct_solves` off), so that
/// `obs` sees all of them.
pub fn run_arm<T: Real>(
    sc: ScenarioId,
    algo: Algo,
    opts: &SimOptions,
    mut obs: Option<&mut QpObserver>,
) -> Result<SimResult, SimError> {
    if matches!(algo, Algo::HqpOriginal | Algo::HqpOriginalClarabel) {
        if !sc.supports(algo) {
            return Err(unsupported(sc, algo));
        }
        let backend = match algo {
            Algo::HqpOriginal => Backend::Kernel,
            #[cfg(feature = "clarabel")]
            _ => Backend::Clarabel,
            #[cfg(not(feature = "clarabel"))]
            _ => {
                return Err(SimError(
                    "hqp-original-clarabel needs the clarabel feature".into(),
                ))
            }
        };
        return Ok(run_hqp_original(sc, backend, opts, obs));
    }
    let paper = opts.qp_form == QpForm::Paper;
    if paper {
        paper_form_supported(algo)?;
    }
    let mut ctl = ArmControl::<T>::new(sc, algo)?;
    let mut settings = opts.wbc_settings();
    // An observer (export, cross-checks) sees every level's QP: HQP-nullspace then builds
    // every level as one, none solved directly (`WbcSettings::direct_solves`).
    settings.direct_solves &= obs.is_none();
    ctl.set_settings(settings);
    Ok(run_loop::<T>(sc, algo, opts, |k, c, clock| {
        if paper {
            let out = ctl.step_in(c, clock, &mut None);
            if let (Some(f), Some((qp, x))) = (obs.as_deref_mut(), ctl.paper_qp(&out)) {
                f(k, 0, &qp, &x);
            }
            return out;
        }
        // Tag every QP with its cycle.
        let mut o = obs
            .as_deref_mut()
            .map(|f| move |lev: usize, qp: &DenseQp, x: &[f64]| f(k, lev, qp, x));
        let mut dynobs: Option<&mut LevelObserver> = o.as_mut().map(|f| f as &mut LevelObserver);
        ctl.step_in(c, clock, &mut dynobs)
    }))
}

/// `Ok` when `algo` has the paper form of [`QpForm::Paper`]: the kernel's WQP (`wqp1`, `wqp2`).
pub fn paper_form_supported(algo: Algo) -> Result<(), SimError> {
    if matches!(algo, Algo::Wqp1 | Algo::Wqp2) {
        return Ok(());
    }
    Err(SimError(format!(
        "the paper form of the QP (eq. 8 over [qdd; tau]) is the kernel WQP's (wqp1, wqp2), \
         not {}'s",
        algo.name()
    )))
}

/// `Ok` when [`run_arm_hierarchies`] runs `algo`: the kernel's controllers (`wqp1`, `wqp2`,
/// `hqp-nullspace`).
pub fn hierarchy_supported(algo: Algo) -> Result<(), SimError> {
    if matches!(algo, Algo::Wqp1 | Algo::Wqp2 | Algo::HqpNullspace) {
        return Ok(());
    }
    Err(SimError(format!(
        "the task hierarchy is exported for the kernel's controllers (wqp1, wqp2, \
         hqp-nullspace), not {}",
        algo.name()
    )))
}

/// One cycle's task hierarchy as stacked constraint levels, for solvers with a hierarchical
/// mode (DAQP's `break_points`): level 0 the hard rows and the finite bounds (as unit rows),
/// then one level per priority level of the task stack, every row scaled by the square root
/// of its weight (so that a level's least-squares infeasibility is its weighted objective).
/// An equality task row is `bl == bu`.
#[derive(Clone, Debug, PartialEq)]
pub struct Hierarchy {
    /// Variables (`[qdd; tau]`: 8).
    pub n: usize,
    /// The levels, highest priority first.
    pub levels: Vec<HierarchyLevel>,
    /// The controller's solution `[qdd; tau]` of this cycle.
    pub x: Vec<f64>,
}

/// The rows of one level of a [`Hierarchy`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HierarchyLevel {
    /// Rows, row-major, `n` entries each.
    pub a: Vec<f64>,
    /// Lower sides (`-inf`: open).
    pub bl: Vec<f64>,
    /// Upper sides (`+inf`: open).
    pub bu: Vec<f64>,
}

impl HierarchyLevel {
    fn push(&mut self, row: impl Iterator<Item = f64>, lo: f64, hi: f64) {
        self.a.extend(row);
        self.bl.push(lo);
        self.bu.push(hi);
    }
}

/// The task stack of a kernel controller's cycle as a [`Hierarchy`].
fn hierarchy_of<T: Real>(ts: &ArmTasks<T>, x: Vec<f64>) -> Hierarchy {
    let n = ts.nx();
    let mut hard = HierarchyLevel::default();
    for r in 0..ts.hard_rows() {
        if let Ok((lo, hi)) = ts.hard_bounds(r) {
            hard.push(
                ts.hard_row(r).iter().map(|v| v.to_f64()),
                lo.to_f64(),
                hi.to_f64(),
            );
        }
    }
    for j in 0..n {
        if let Ok((lo, hi)) = ts.bounds(j) {
            if lo.finite() || hi.finite() {
                hard.push(
                    (0..n).map(|i| f64::from(u8::from(i == j))),
                    lo.to_f64(),
                    hi.to_f64(),
                );
            }
        }
    }
    let mut levels = vec![hard];
    for k in 0..ts.levels() {
        let mut lev = HierarchyLevel::default();
        for r in ts.level_rows(k) {
            let Ok((_, w, lo, hi)) = ts.task_row_info(r) else {
                continue;
            };
            let sw = w.to_f64().sqrt();
            let row = ts.task_row(r).iter().map(|v| sw * v.to_f64());
            lev.push(row, sw * lo.to_f64(), sw * hi.to_f64());
        }
        levels.push(lev);
    }
    Hierarchy { n, levels, x }
}

/// [`run_arm`] for a kernel controller (`wqp1`, `wqp2`, `hqp-nullspace`), passing every
/// cycle's task hierarchy with the controller's solution to `on(cycle, hierarchy)`.
pub fn run_arm_hierarchies<T: Real>(
    sc: ScenarioId,
    algo: Algo,
    opts: &SimOptions,
    on: &mut dyn FnMut(usize, &Hierarchy),
) -> Result<SimResult, SimError> {
    hierarchy_supported(algo)?;
    let mut ctl = ArmControl::<T>::new(sc, algo)?;
    ctl.set_settings(opts.wbc_settings());
    Ok(run_loop::<T>(sc, algo, opts, |k, c, clock| {
        let out = ctl.step_in(c, clock, &mut None);
        if let Controller::Kernel { ctl: kc, .. } = &ctl.ctl {
            on(
                k,
                &hierarchy_of(&kc.tasks, widen(&joined(&out.qdd, &out.tau))),
            );
        }
        out
    }))
}

/// The controller of one algorithm for the arm in one scenario (every algorithm but
/// HQP-original, which is a host-only reference): the model, the task stack and the
/// formulation's workspaces, created once; one step per cycle, warm-started after the first.
/// Nothing allocates inside a step.
pub struct ArmControl<T: Real> {
    ctl: Controller<T>,
    sc: ScenarioId,
    params: ArmParams<T>,
    settings: WbcSettings<T>,
    warm: bool,
}

/// The result of one [`ArmControl`] step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmStep<T> {
    /// Joint accelerations of the solution.
    pub qdd: Vector4<T>,
    /// Torques to apply (within the limits).
    pub tau: Vector4<T>,
    /// Status of the solve.
    pub status: Status,
    /// Largest working-set changes of one QP.
    pub iterations: u32,
    /// Ticks of the step's clock spent inside QP solves (the rest is building the problem).
    pub solve_ticks: u64,
}

impl<T: Real> ArmControl<T> {
    /// The controller of `algo` in scenario `sc`; fails for HQP-original and for an algorithm
    /// the scenario does not run.
    pub fn new(sc: ScenarioId, algo: Algo) -> Result<Self, SimError> {
        Ok(Self {
            ctl: Controller::new(sc, algo)?,
            sc,
            params: sc.params(),
            settings: WbcSettings::default(),
            warm: false,
        })
    }

    /// One step at time `t` and state `(q, qd)`: the scenario's reference and joint limit at
    /// that state, the tasks, the solve.
    pub fn step(&mut self, t: f64, q: &Vector4<T>, qd: &Vector4<T>) -> ArmStep<T> {
        self.step_clocked(t, q, qd, &mut || 0)
    }

    /// [`ArmControl::step`], reading `clock` around every QP solve.
    pub fn step_clocked(
        &mut self,
        t: f64,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        clock: &mut dyn FnMut() -> u64,
    ) -> ArmStep<T> {
        let reference = self.sc.reference::<T>(t);
        let input = CycleIn {
            q,
            qd,
            reference: &reference,
            limit: self.sc.limit::<T>().map(|l| l.task(q[0], qd[0])),
        };
        let o = self.step_in(&input, clock, &mut None);
        ArmStep {
            qdd: o.qdd,
            tau: o.tau,
            status: o.status,
            iterations: o.iterations,
            solve_ticks: o.solve_ns,
        }
    }

    /// The next step starts cold (no working sets carried over).
    pub fn forget_warm_start(&mut self) {
        self.warm = false;
        if let Controller::Kernel { ctl, .. } = &mut self.ctl {
            let (arm, params) = (ctl.arm, ctl.params);
            ctl.configure(arm, params);
            ctl.settings = self.settings;
        }
    }

    /// The formulation settings of every later step (default: `WbcSettings::default()`).
    pub fn set_settings(&mut self, settings: WbcSettings<T>) {
        self.settings = settings;
        if let Controller::Kernel { ctl, .. } = &mut self.ctl {
            ctl.settings = settings;
        }
    }

    /// The kernel WQP's QP of the last step in the paper's form (eq. 8 over `[qdd; tau; v]`)
    /// and the controller's solution of it (`[qdd; tau]` and the reduced QP's slacks);
    /// `None` for any other controller.
    fn paper_qp(&self, out: &StepOut<T>) -> Option<(DenseQp, Vec<f64>)> {
        let Controller::Kernel {
            ctl,
            priority: Priority::Weighted(_),
        } = &self.ctl
        else {
            return None;
        };
        let qp = wqp_qp(&ctl.tasks, &self.settings);
        let mut x = widen(&joined(&out.qdd, &out.tau));
        let z = ctl.wqp().qp_solution();
        let slacks = qp.n.saturating_sub(x.len());
        x.extend(widen(&z[z.len().saturating_sub(slacks)..]));
        x.resize(qp.n, 0.0);
        Some((qp, x))
    }

    fn step_in(
        &mut self,
        c: &CycleIn<T>,
        clock: &mut dyn FnMut() -> u64,
        obs: &mut Option<&mut LevelObserver>,
    ) -> StepOut<T> {
        let out = self
            .ctl
            .step(c, &self.params, &self.settings, self.warm, clock, obs);
        self.warm = true;
        out
    }
}

/// Runs HQP-original (eq. 10) on the host in `f64`, each level on `backend`; `obs` sees every
/// level's QP with its solution.
pub fn run_hqp_original(
    sc: ScenarioId,
    backend: Backend,
    opts: &SimOptions,
    mut obs: Option<&mut QpObserver>,
) -> SimResult {
    let params = sc.params::<f64>();
    let settings = opts.wbc_settings::<f64>();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut hqp = HqpOriginal::new(backend);
    let algo = match backend {
        Backend::Kernel => Algo::HqpOriginal,
        #[cfg(feature = "clarabel")]
        Backend::Clarabel => Algo::HqpOriginalClarabel,
    };
    run_loop::<f64>(sc, algo, opts, |k, c, _clock| {
        if !hierarchy(c, &params, &mut ts) {
            return refused();
        }
        let mut rec = Recorder::new(obs.is_some());
        let (x, levels) = hqp.solve(&ts, &settings, |lev, qp| {
            if rec.on {
                rec.keep_dense(lev, qp.clone());
            }
        });
        let mut o = obs
            .as_deref_mut()
            .map(|f| move |lev: usize, qp: &DenseQp, x: &[f64]| f(k, lev, qp, x));
        let mut lo: Option<&mut LevelObserver> = o.as_mut().map(|f| f as &mut LevelObserver);
        rec.report(&mut lo, |lev| levels[lev].solution.as_slice());
        let status = levels
            .iter()
            .map(|l| l.status)
            .find(|s| *s != Status::Optimal)
            .unwrap_or(Status::Optimal);
        let it = levels.iter().map(|l| l.iterations).max().unwrap_or(0);
        let solve_ns: u64 = levels.iter().map(|l| l.solve_time.as_nanos() as u64).sum();
        let qdd = Vector4::new(x[0], x[1], x[2], x[3]);
        let mut tau = Vector4::new(x[4], x[5], x[6], x[7]);
        for i in 0..4 {
            tau[i] = tau[i].clamp(-params.tau_max[i], params.tau_max[i]);
        }
        StepOut {
            acc_loss: task_losses(&ts, &x),
            qdd,
            tau,
            iterations: it,
            status,
            solve_ns,
        }
    })
}

/// Runs a kernel algorithm (WQP-1, WQP-2, HQP-nullspace) with the controller in scalar `T`,
/// passing every kernel QP as `on_qp(cycle, level, qp)` just before it is solved (WQP: just
/// after), in the kernel's own type: for replays on the kernel solver. The controller's
/// settings are the defaults, so an HQP-nullspace level solved directly
/// (`WbcSettings::direct_solves`) builds no QP and is not passed.
pub fn run_kernel<T: Real>(
    sc: ScenarioId,
    algo: Algo,
    opts: &SimOptions,
    mut on_qp: impl FnMut(usize, usize, &QpProblem<T, 8, 16>),
) -> Result<SimResult, SimError> {
    let Controller::Kernel { mut ctl, priority } = Controller::<T>::new(sc, algo)? else {
        return Err(SimError(format!(
            "'{}' is not a kernel algorithm (wqp1, wqp2, hqp-nullspace)",
            algo.name()
        )));
    };
    ctl.settings = opts.wbc_settings();
    Ok(run_loop::<T>(sc, algo, opts, |k, c, clock| {
        let mut out = wbc_kernel::arm4_control::ArmCommand {
            qdd: Vector4::zeros(),
            tau: Vector4::zeros(),
            report: Default::default(),
        };
        ctl.step_clocked(
            priority,
            c.q,
            c.qd,
            c.reference,
            c.limit,
            |lev, qp| on_qp(k, lev, qp),
            clock,
            &mut out,
        );
        let x = joined(&out.qdd, &out.tau);
        StepOut {
            acc_loss: task_losses(&ctl.tasks, &x),
            qdd: out.qdd,
            tau: out.tau,
            iterations: out.report.max_level_iterations,
            status: out.report.status,
            solve_ns: out.report.solve_ticks,
        }
    }))
}

/// Runs any algorithm in `f64` without observing its QPs.
pub fn run(sc: ScenarioId, algo: Algo, opts: &SimOptions) -> Result<SimResult, SimError> {
    run_arm::<f64>(sc, algo, opts, None)
}

/// The closed loop shared by every algorithm: `control(cycle, input, clock) -> StepOut`.
fn run_loop<T: Real>(
    sc: ScenarioId,
    algo: Algo,
    opts: &SimOptions,
    mut control: impl FnMut(usize, &CycleIn<T>, &mut dyn FnMut() -> u64) -> StepOut<T>,
) -> SimResult {
    let arm = Arm4::<T>::paper();
    let limit = sc.limit::<T>();
    let dt = T::c(opts.dt);
    let mut q = sc.q0::<T>();
    let mut qd = Vector4::<T>::zeros();
    let mut traj = Vec::with_capacity(opts.steps + 1);
    let epoch = Instant::now();
    let mut clock = || epoch.elapsed().as_nanos() as u64;
    let tcp3 = |v: &nalgebra::Vector3<T>| [v[0].to_f64(), v[1].to_f64(), v[2].to_f64()];
    for k in 0..opts.steps {
        let t = k as f64 * opts.dt;
        let reference = sc.reference::<T>(t);
        let lt = limit.map(|l| l.task(q[0], qd[0]));
        let input = CycleIn {
            q: &q,
            qd: &qd,
            reference: &reference,
            limit: lt,
        };
        let t0 = Instant::now();
        let out = control(k, &input, &mut clock);
        let total = t0.elapsed().as_nanos() as u64;
        let solve = out.solve_ns.min(total);
        let model = arm.model(&q, &qd);
        traj.push(Sample {
            t,
            q: arr4(&q),
            qd: arr4(&qd),
            qdd: arr4(&out.qdd),
            tau: arr4(&out.tau),
            tcp: tcp3(&model.tcp),
            tcp_ref: tcp3(&reference.p),
            alpha: lt.map(|l| l.alpha.to_f64()).unwrap_or(0.0),
            limit_target: lt.map(|l| l.b.to_f64()).unwrap_or(0.0),
            acc_loss: out.acc_loss,
            build_us: (total - solve) as f64 * 1e-3,
            solve_us: solve as f64 * 1e-3,
            iterations: out.iterations,
            status: out.status,
        });
        let qdd_sim = model
            .forward_dynamics(&out.tau)
            .unwrap_or_else(Vector4::zeros);
        qd += qdd_sim * dt;
        q += qd * dt;
    }
    let t = opts.steps as f64 * opts.dt;
    let reference = sc.reference::<T>(t);
    let lt = limit.map(|l| l.task(q[0], qd[0]));
    traj.push(Sample {
        t,
        q: arr4(&q),
        qd: arr4(&qd),
        qdd: [0.0; 4],
        tau: [0.0; 4],
        tcp: tcp3(&arm.tcp(&q)),
        tcp_ref: tcp3(&reference.p),
        alpha: lt.map(|l| l.alpha.to_f64()).unwrap_or(0.0),
        limit_target: lt.map(|l| l.b.to_f64()).unwrap_or(0.0),
        acc_loss: [0.0; 5],
        build_us: 0.0,
        solve_us: 0.0,
        iterations: 0,
        status: Status::Unsolved,
    });
    let scalar = T::name();
    SimResult {
        scenario: sc,
        algo,
        summary: Summary::of(sc, algo, scalar, &traj),
        trajectory: traj,
    }
}

fn arr4<T: Real>(v: &Vector4<T>) -> [f64; 4] {
    [v[0].to_f64(), v[1].to_f64(), v[2].to_f64(), v[3].to_f64()]
}
