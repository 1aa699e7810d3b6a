//! Closed-loop simulation of the 4-DoF arm (spec `arm4.md`, "Simulation") and scenario A.
//!
//! Each cycle `k = 0..steps`: build the control problem at `(q_k, qd_k, t = k dt)`, solve it
//! with the chosen algorithm, then integrate the plant with `qdd_sim = M^-1 (tau - c)`,
//! `qd += dt qdd_sim`, `q += dt qd` (semi-implicit Euler).

use std::io::Write;
use std::path::Path;

use nalgebra::{Vector3, Vector4};
use serde::Serialize;
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{
    build_tasks, ArmController, ArmParams, ArmTasks, Priority, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::{InputError, QpProblem, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::Real;

use crate::dense::DenseQp;
use crate::formulation::hqp_original::{Backend, HqpOriginal};

/// The fixed-priority algorithms of scenario A.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algo {
    /// WQP with weights 1000/100/10/1.
    Wqp1,
    /// WQP with weights 15/10/5/1.
    Wqp2,
    /// HQP in constraint form (eq. 10) on the kernel QP solver.
    HqpOriginal,
    /// HQP in constraint form on Clarabel (reference).
    #[cfg(feature = "clarabel")]
    HqpOriginalClarabel,
    /// HQP in nullspace form (eqs. 13-17), the kernel's.
    HqpNullspace,
}

impl Algo {
    /// Every algorithm of scenario A, in the order of the paper's Table 2.
    pub const TABLE: [Algo; 4] = [
        Algo::Wqp1,
        Algo::Wqp2,
        Algo::HqpOriginal,
        Algo::HqpNullspace,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Wqp1 => "wqp1",
            Algo::Wqp2 => "wqp2",
            Algo::HqpOriginal => "hqp-original",
            #[cfg(feature = "clarabel")]
            Algo::HqpOriginalClarabel => "hqp-original-clarabel",
            Algo::HqpNullspace => "hqp-nullspace",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Algo> {
        [
            Algo::Wqp1,
            Algo::Wqp2,
            Algo::HqpOriginal,
            #[cfg(feature = "clarabel")]
            Algo::HqpOriginalClarabel,
            Algo::HqpNullspace,
        ]
        .into_iter()
        .find(|a| a.name() == s)
    }

    /// Table 2 of the paper (dx, dy, dtheta, ||dq||), for side-by-side printing.
    pub fn paper_table2(self) -> [f64; 4] {
        match self {
            Algo::Wqp1 => [0.000, 0.000, -0.004, 2.373],
            Algo::Wqp2 => [0.001, 0.008, -0.016, 2.357],
            _ => [0.000, 0.000, 0.000, 2.375],
        }
    }
}

/// Scenario A's constants (spec `arm4.md`, "Scenario A").
pub struct ScenarioA;

impl ScenarioA {
    /// `q0 = deg2rad([90, -45, -45, -45])`.
    pub fn q0<T: Real>() -> Vector4<T> {
        Vector4::new(
            deg2rad(T::c(90.0)),
            deg2rad(T::c(-45.0)),
            deg2rad(T::c(-45.0)),
            deg2rad(T::c(-45.0)),
        )
    }
    /// The constant TCP set point `(0.6, 0.9, 0)`.
    pub fn reference<T: Real>() -> TcpReference<T> {
        TcpReference::fixed(Vector3::new(T::c(0.6), T::c(0.9), T::zero()))
    }
    /// Fills `ts` with scenario A's hierarchy at the state `(q, qd)`: the paper's arm,
    /// [`ArmParams::scenario_a`], the fixed target, per-level `weights` (all 1 for the
    /// hierarchical methods), no joint-limit task.
    pub fn tasks(
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
        weights: &[f64; ARM_LEVELS],
        ts: &mut ArmTasks<f64>,
    ) -> Result<(), InputError> {
        let arm = Arm4::<f64>::paper();
        build_tasks(
            &arm.model(q, qd),
            q,
            qd,
            &Self::reference(),
            &ArmParams::scenario_a(),
            None,
            weights,
            ts,
        )
    }
    /// WQP-1 weights (task 5 unused).
    pub fn wqp1<T: Real>() -> [T; ARM_LEVELS] {
        [T::c(1000.0), T::c(100.0), T::c(10.0), T::c(1.0), T::zero()]
    }
    /// WQP-2 weights.
    pub fn wqp2<T: Real>() -> [T; ARM_LEVELS] {
        [T::c(15.0), T::c(10.0), T::c(5.0), T::c(1.0), T::zero()]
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
    /// Largest per-QP iteration count of the cycle.
    pub iterations: u32,
    /// Status of the cycle's solve.
    pub status: Status,
}

/// Static errors at the end of the run (reference minus actual).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StaticError {
    /// `x_ref - x`.
    pub dx: f64,
    /// `y_ref - y`.
    pub dy: f64,
    /// `theta_ref - theta`.
    pub dtheta: f64,
    /// `||q_ref - q||_2`.
    pub posture_norm: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name (`fixed`).
    pub scenario: String,
    /// Algorithm name.
    pub algo: String,
    /// Errors at `t = steps * dt`.
    pub static_error: StaticError,
    /// Largest iteration count of any single QP over the run.
    pub max_iterations: u32,
    /// Cycles in which some `|tau_i| >= tau_max_i - 1e-7`.
    pub torque_limit_active_cycles: usize,
    /// Cycles whose solve did not end optimal.
    pub non_optimal_cycles: usize,
    /// Cycles simulated.
    pub cycles: usize,
    /// Final joint angles.
    pub q_final: [f64; 4],
    /// Scalar type of the controller (`f64` or `f32`).
    pub scalar: String,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// One row per cycle, plus the final state as the last row (`t = steps * dt`, zero command).
    pub trajectory: Vec<Sample>,
    /// The summary.
    pub summary: Summary,
}

/// Options of a run.
#[derive(Clone, Copy, Debug)]
pub struct SimOptions {
    /// Cycles (10 000 = 10 s).
    pub steps: usize,
    /// Control period (1 ms).
    pub dt: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            steps: 10_000,
            dt: 1e-3,
        }
    }
}

fn arr4<T: Real>(v: &Vector4<T>) -> [f64; 4] {
    [v[0].to_f64(), v[1].to_f64(), v[2].to_f64(), v[3].to_f64()]
}

/// Runs scenario A with a kernel algorithm (WQP or HQP-nullspace) in scalar `T`; the plant is
/// integrated in `T` too. `on_qp(cycle, level, qp)` sees every QP solved.
pub fn run_kernel<T: Real>(
    algo: Algo,
    opts: &SimOptions,
    mut on_qp: impl FnMut(usize, usize, &QpProblem<T, 8, 16>),
) -> SimResult {
    let priority = match algo {
        Algo::Wqp1 => Priority::Weighted(ScenarioA::wqp1()),
        Algo::Wqp2 => Priority::Weighted(ScenarioA::wqp2()),
        _ => Priority::Nullspace,
    };
    let mut ctl = ArmController::<T>::scenario_a();
    let reference = ScenarioA::reference::<T>();
    run_loop::<T>(algo, opts, |k, q, qd| {
        let cmd = ctl.step_with(priority, q, qd, &reference, None, |lev, p| on_qp(k, lev, p));
        (
            cmd.qdd,
            cmd.tau,
            cmd.report.max_level_iterations,
            cmd.report.status,
        )
    })
}

/// Runs scenario A with HQP-original on the host (`f64`), each level on `backend`.
pub fn run_hqp_original(
    backend: Backend,
    opts: &SimOptions,
    mut on_qp: impl FnMut(usize, usize, &DenseQp),
) -> SimResult {
    let params = ArmParams::<f64>::scenario_a();
    let settings = WbcSettings::<f64>::default();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut hqp = HqpOriginal::new(backend);
    let algo = match backend {
        Backend::Kernel => Algo::HqpOriginal,
        #[cfg(feature = "clarabel")]
        Backend::Clarabel => Algo::HqpOriginalClarabel,
    };
    run_loop::<f64>(algo, opts, |k, q, qd| {
        if let Err(e) = ScenarioA::tasks(q, qd, &[1.0; ARM_LEVELS], &mut ts) {
            return (Vector4::zeros(), Vector4::zeros(), 0, Status::from(e));
        }
        let (x, levels) = hqp.solve(&ts, &settings, |lev, qp| on_qp(k, lev, qp));
        let status = levels
            .iter()
            .map(|l| l.status)
            .find(|s| *s != Status::Optimal)
            .unwrap_or(Status::Optimal);
        let it = levels.iter().map(|l| l.iterations).max().unwrap_or(0);
        let qdd = Vector4::new(x[0], x[1], x[2], x[3]);
        let mut tau = Vector4::new(x[4], x[5], x[6], x[7]);
        for i in 0..4 {
            tau[i] = tau[i].clamp(-params.tau_max[i], params.tau_max[i]);
        }
        (qdd, tau, it, status)
    })
}

/// Runs any algorithm of [`Algo`] in `f64`.
pub fn run(algo: Algo, opts: &SimOptions) -> SimResult {
    match algo {
        Algo::HqpOriginal => run_hqp_original(Backend::Kernel, opts, |_, _, _| {}),
        #[cfg(feature = "clarabel")]
        Algo::HqpOriginalClarabel => run_hqp_original(Backend::Clarabel, opts, |_, _, _| {}),
        _ => run_kernel::<f64>(algo, opts, |_, _, _| {}),
    }
}

/// The closed loop shared by every algorithm: `control(cycle, q, qd) -> (qdd, tau, its, status)`.
fn run_loop<T: Real>(
    algo: Algo,
    opts: &SimOptions,
    mut control: impl FnMut(usize, &Vector4<T>, &Vector4<T>) -> (Vector4<T>, Vector4<T>, u32, Status),
) -> SimResult {
    let arm = Arm4::<T>::paper();
    let params = ArmParams::<T>::scenario_a();
    let reference = ScenarioA::reference::<T>();
    let dt = T::c(opts.dt);
    let mut q = ScenarioA::q0::<T>();
    let mut qd = Vector4::<T>::zeros();
    let mut traj = Vec::with_capacity(opts.steps + 1);
    let (mut max_it, mut limit_cycles, mut non_opt) = (0u32, 0usize, 0usize);
    let lim_tol = T::c(1e-7);
    for k in 0..opts.steps {
        let (qdd, tau, it, status) = control(k, &q, &qd);
        max_it = max_it.max(it);
        if status != Status::Optimal {
            non_opt += 1;
        }
        if (0..4).any(|i| tau[i].abs() >= params.tau_max[i] - lim_tol) {
            limit_cycles += 1;
        }
        let model = arm.model(&q, &qd);
        let tcp = model.tcp;
        traj.push(Sample {
            t: k as f64 * opts.dt,
            q: arr4(&q),
            qd: arr4(&qd),
            qdd: arr4(&qdd),
            tau: arr4(&tau),
            tcp: [tcp[0].to_f64(), tcp[1].to_f64(), tcp[2].to_f64()],
            iterations: it,
            status,
        });
        let qdd_sim = model.forward_dynamics(&tau).unwrap_or_else(Vector4::zeros);
        qd += qdd_sim * dt;
        q += qd * dt;
    }
    let tcp = arm.tcp(&q);
    traj.push(Sample {
        t: opts.steps as f64 * opts.dt,
        q: arr4(&q),
        qd: arr4(&qd),
        qdd: [0.0; 4],
        tau: [0.0; 4],
        tcp: [tcp[0].to_f64(), tcp[1].to_f64(), tcp[2].to_f64()],
        iterations: 0,
        status: Status::Unsolved,
    });
    let e = |i: usize| (reference.p[i] - tcp[i]).to_f64();
    let summary = Summary {
        scenario: "fixed".into(),
        algo: algo.name().into(),
        static_error: StaticError {
            dx: e(0),
            dy: e(1),
            dtheta: e(2),
            posture_norm: (params.q_ref - q).norm().to_f64(),
        },
        max_iterations: max_it,
        torque_limit_active_cycles: limit_cycles,
        non_optimal_cycles: non_opt,
        cycles: opts.steps,
        q_final: arr4(&q),
        scalar: if T::EPSILON > T::c(1e-10) {
            "f32".into()
        } else {
            "f64".into()
        },
    };
    SimResult {
        trajectory: traj,
        summary,
    }
}

/// Writes `trajectory.csv` (header `t,q1..q4,qd1..qd4,qdd1..qdd4,tau1..tau4,x,y,theta,iterations`)
/// and `summary.json` into `dir` (created if missing).
pub fn write_outputs(dir: &Path, r: &SimResult) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(dir.join("trajectory.csv"))?);
    writeln!(
        w,
        "t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,qdd1,qdd2,qdd3,qdd4,tau1,tau2,tau3,tau4,x,y,theta,iterations"
    )?;
    for s in &r.trajectory {
        write!(w, "{}", s.t)?;
        for v in
            s.q.iter()
                .chain(&s.qd)
                .chain(&s.qdd)
                .chain(&s.tau)
                .chain(&s.tcp)
        {
            write!(w, ",{v:.12e}")?;
        }
        writeln!(w, ",{}", s.iterations)?;
    }
    w.flush()?;
    let json = serde_json::to_string_pretty(&r.summary).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
}

/// The paper's Table 2 layout with this run's values and the paper's side by side.
pub fn table2(rows: &[Summary]) -> String {
    let mut s = String::new();
    s.push_str("Static error at t = 10 s (reference minus actual); paper's Table 2 in brackets\n");
    s.push_str(&format!(
        "{:<16} {:>20} {:>20} {:>20} {:>20} {:>8}\n",
        "Algorithm", "dx (m)", "dy (m)", "dtheta (rad)", "||dq||_2 (rad)", "max it"
    ));
    for r in rows {
        let p = Algo::parse(&r.algo)
            .map(|a| a.paper_table2())
            .unwrap_or([f64::NAN; 4]);
        let e = &r.static_error;
        let cell = |v: f64, pv: f64| format!("{v:>10.3} [{pv:>6.3}]");
        s.push_str(&format!(
            "{:<16} {:>20} {:>20} {:>20} {:>20} {:>8}\n",
            r.algo,
            cell(e.dx, p[0]),
            cell(e.dy, p[1]),
            cell(e.dtheta, p[2]),
            cell(e.posture_norm, p[3]),
            r.max_iterations
        ));
    }
    s
}
