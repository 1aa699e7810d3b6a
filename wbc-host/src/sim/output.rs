//! What a simulation writes: `trajectory.csv`, `summary.json` and the paper's tables.

use std::io::Write;
use std::path::Path;

use serde::Serialize;
use wbc_kernel::qp::Status;

use super::arm::{Sample, SimResult};
use super::plots::{self, LimitBand, PlotError, PlotRun};
use super::scenario::{Algo, ScenarioB, ScenarioId};

/// A torque bound counts as active when `|tau_i| >= tau_max_i - 1e-7` (the spec's threshold).
pub const TORQUE_ACTIVE_TOL: f64 = 1e-7;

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

/// Wall-clock cost of the control steps (a report from a shared machine, never asserted on).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Mean time per cycle outside the QP solves (microseconds).
    pub mean_build_us: f64,
    /// Mean time per cycle inside the QP solves (microseconds).
    pub mean_solve_us: f64,
    /// Median of the whole step (microseconds).
    pub median_step_us: f64,
    /// 99th percentile of the whole step (microseconds).
    pub p99_step_us: f64,
    /// Largest step (microseconds; on a shared machine mostly preemption).
    pub max_step_us: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name (`fixed` or `transition`).
    pub scenario: String,
    /// Algorithm name.
    pub algo: String,
    /// Errors at the final state against the final reference (scenario B: `p1`).
    pub static_error: StaticError,
    /// Largest iteration count of any single QP over the run.
    pub max_iterations: u32,
    /// Cycles in which some `|tau_i| >= tau_max_i - 1e-7`.
    pub torque_limit_active_cycles: usize,
    /// Cycles whose solve did not end optimal (the trajectory's `status` column says why).
    pub non_optimal_cycles: usize,
    /// Cycles simulated.
    pub cycles: usize,
    /// Time of the final state, `cycles * dt` (s): where the static errors are taken.
    pub t_final: f64,
    /// Final joint angles.
    pub q_final: [f64; 4],
    /// Smallest joint-1 angle over the run (deg).
    pub q1_min_deg: f64,
    /// Largest joint-1 angle over the run (deg).
    pub q1_max_deg: f64,
    /// Activation of the joint limit at the final state (scenario B only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_final: Option<f64>,
    /// Scalar type of the controller (`f64` or `f32`).
    pub scalar: String,
    /// Step times.
    pub timing: Timing,
}

impl Summary {
    /// The summary of a run's trajectory (one row per cycle and the final state last).
    pub fn of(sc: ScenarioId, algo: Algo, scalar: &str, trajectory: &[Sample]) -> Summary {
        let params = sc.params::<f64>();
        let cycles = trajectory.len().saturating_sub(1);
        let run = &trajectory[..cycles];
        let last = trajectory.last().copied().unwrap_or_else(empty_sample);
        let e = |i: usize| last.tcp_ref[i] - last.tcp[i];
        let posture_norm = (0..4)
            .map(|i| (params.q_ref[i] - last.q[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let active = run
            .iter()
            .filter(|s| (0..4).any(|i| s.tau[i].abs() >= params.tau_max[i] - TORQUE_ACTIVE_TOL))
            .count();
        let q1 = trajectory.iter().map(|s| s.q[0].to_degrees());
        let mut steps: Vec<f64> = run.iter().map(|s| s.build_us + s.solve_us).collect();
        steps.sort_by(f64::total_cmp);
        let pct = |p: f64| -> f64 {
            if steps.is_empty() {
                0.0
            } else {
                steps[((steps.len() - 1) as f64 * p).round() as usize]
            }
        };
        let mean = |f: fn(&Sample) -> f64| -> f64 {
            if run.is_empty() {
                0.0
            } else {
                run.iter().map(f).sum::<f64>() / run.len() as f64
            }
        };
        Summary {
            scenario: sc.name().into(),
            algo: algo.name().into(),
            static_error: StaticError {
                dx: e(0),
                dy: e(1),
                dtheta: e(2),
                posture_norm,
            },
            max_iterations: run.iter().map(|s| s.iterations).max().unwrap_or(0),
            torque_limit_active_cycles: active,
            non_optimal_cycles: run.iter().filter(|s| s.status != Status::Optimal).count(),
            cycles,
            t_final: last.t,
            q_final: last.q,
            q1_min_deg: q1.clone().fold(f64::INFINITY, f64::min),
            q1_max_deg: q1.fold(f64::NEG_INFINITY, f64::max),
            alpha_final: (sc == ScenarioId::Transition).then_some(last.alpha),
            scalar: scalar.into(),
            timing: Timing {
                mean_build_us: mean(|s| s.build_us),
                mean_solve_us: mean(|s| s.solve_us),
                median_step_us: pct(0.5),
                p99_step_us: pct(0.99),
                max_step_us: steps.last().copied().unwrap_or(0.0),
            },
        }
    }
}

fn empty_sample() -> Sample {
    Sample {
        t: 0.0,
        q: [0.0; 4],
        qd: [0.0; 4],
        qdd: [0.0; 4],
        tau: [0.0; 4],
        tcp: [0.0; 3],
        tcp_ref: [0.0; 3],
        alpha: 0.0,
        limit_target: 0.0,
        acc_loss: [0.0; 5],
        build_us: 0.0,
        solve_us: 0.0,
        iterations: 0,
        status: Status::Unsolved,
    }
}

/// The header of `trajectory.csv`.
pub const CSV_HEADER: &str =
    "t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,qdd1,qdd2,qdd3,qdd4,tau1,tau2,tau3,tau4,\
x,y,theta,x_ref,y_ref,theta_ref,alpha,limit_target,\
loss_x,loss_y,loss_theta,loss_posture,loss_limit,build_us,solve_us,iterations,status";

/// Writes `trajectory.csv` (columns [`CSV_HEADER`]: state, command, TCP and its reference,
/// the joint limit's activation and target, the acceleration loss per task, the step's
/// build and solve time, the QP iterations and the solve status; one row per cycle, then a
/// last row with the final state, which has no command: zero torques, status `unsolved`)
/// and `summary.json` into `dir` (created if missing).
pub fn write_outputs(dir: &Path, r: &SimResult) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(dir.join("trajectory.csv"))?);
    writeln!(w, "{CSV_HEADER}")?;
    for s in &r.trajectory {
        write!(w, "{}", s.t)?;
        for v in
            s.q.iter()
                .chain(&s.qd)
                .chain(&s.qdd)
                .chain(&s.tau)
                .chain(&s.tcp)
                .chain(&s.tcp_ref)
                .chain([s.alpha, s.limit_target].iter())
                .chain(&s.acc_loss)
        {
            write!(w, ",{v:.12e}")?;
        }
        writeln!(
            w,
            ",{:.3},{:.3},{},{}",
            s.build_us,
            s.solve_us,
            s.iterations,
            s.status.name()
        )?;
    }
    w.flush()?;
    let json = serde_json::to_string_pretty(&r.summary).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
}

/// The paper's Table 2 layout with this run's values and the paper's side by side.
pub fn table2(rows: &[Summary]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Static error at t = {} s (reference minus actual); paper's Table 2 (at 10 s) in brackets\n",
        final_time(rows)
    ));
    s.push_str(&format!(
        "{:<16} {:>20} {:>20} {:>20} {:>20} {:>8}\n",
        "Algorithm", "dx (m)", "dy (m)", "dtheta (rad)", "||dq||_2 (rad)", "max it"
    ));
    for r in rows {
        let p = Algo::parse(&r.algo).and_then(Algo::paper_table2);
        let e = &r.static_error;
        let cell = |v: f64, i: usize| match p {
            Some(p) => format!("{v:>10.3} [{:>6.3}]", p[i]),
            None => format!("{v:>10.3} [{:>6}]", "-"),
        };
        s.push_str(&format!(
            "{:<16} {:>20} {:>20} {:>20} {:>20} {:>8}\n",
            r.algo,
            cell(e.dx, 0),
            cell(e.dy, 1),
            cell(e.dtheta, 2),
            cell(e.posture_norm, 3),
            r.max_iterations
        ));
    }
    s
}

/// The final time of the runs, `"?"` when there are none, the times joined by `/` when they
/// differ.
fn final_time(rows: &[Summary]) -> String {
    let mut times: Vec<String> = rows.iter().map(|r| format!("{}", r.t_final)).collect();
    times.dedup();
    if times.is_empty() {
        "?".into()
    } else {
        times.join("/")
    }
}

/// Scenario B's comparison: the joint limit's final activation, the range of `q1`, the final
/// errors against `p1`, the cycles that were not optimal.
pub fn table_transition(rows: &[Summary]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Scenario B (joint-1 limit [-15, 15] deg, buffer 5 deg): final state at t = {} s, \
         errors against the reference there; the paper reports alpha ~ 0.326 for GHC\n",
        final_time(rows)
    ));
    s.push_str(&format!(
        "{:<10} {:>8} {:>10} {:>10} {:>10} {:>10} {:>12} {:>10} {:>8} {:>8}\n",
        "Algorithm",
        "alpha",
        "q1min(deg)",
        "q1max(deg)",
        "dx (m)",
        "dy (m)",
        "dtheta(rad)",
        "||dq||",
        "max it",
        "non-opt"
    ));
    for r in rows {
        let e = &r.static_error;
        s.push_str(&format!(
            "{:<10} {:>8.3} {:>10.3} {:>10.3} {:>10.4} {:>10.4} {:>12.4} {:>10.4} {:>8} {:>8}\n",
            r.algo,
            r.alpha_final.unwrap_or(f64::NAN),
            r.q1_min_deg,
            r.q1_max_deg,
            e.dx,
            e.dy,
            e.dtheta,
            e.posture_norm,
            r.max_iterations,
            r.non_optimal_cycles
        ));
    }
    s
}

/// Scenario A's step response is drawn over its first seconds (the transients the paper's
/// Fig. 6-7 discuss, up to ~1.2 s; the runs themselves last 10 s).
pub const FIXED_PLOT_SECONDS: f64 = 3.0;

/// A run reduced to what the figures show (the final-state row, which has no command, left
/// out).
pub fn plot_run(r: &SimResult) -> PlotRun {
    let params = r.scenario.params::<f64>();
    let rows = &r.trajectory[..r.trajectory.len().saturating_sub(1)];
    let posture = |s: &Sample| {
        (0..4)
            .map(|i| (params.q_ref[i] - s.q[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    PlotRun {
        label: r.algo.name().into(),
        t: rows.iter().map(|s| s.t).collect(),
        task_error: rows
            .iter()
            .map(|s| {
                [
                    s.tcp_ref[0] - s.tcp[0],
                    s.tcp_ref[1] - s.tcp[1],
                    s.tcp_ref[2] - s.tcp[2],
                    posture(s),
                ]
            })
            .collect(),
        acc_loss: rows
            .iter()
            .map(|s| [s.acc_loss[0], s.acc_loss[1], s.acc_loss[2], s.acc_loss[3]])
            .collect(),
        build_us: rows.iter().map(|s| s.build_us).collect(),
        solve_us: rows.iter().map(|s| s.solve_us).collect(),
        alpha: match r.scenario {
            ScenarioId::Fixed => Vec::new(),
            ScenarioId::Transition => rows.iter().map(|s| s.alpha).collect(),
        },
        q1_deg: rows.iter().map(|s| s.q[0].to_degrees()).collect(),
    }
}

/// The figures of one scenario's runs into `dir`: scenario A's Fig. 6-9 (Fig. 6-7 over the
/// first [`FIXED_PLOT_SECONDS`]), scenario B's Fig. 10, 11 and its own Fig. 8-9. Returns the
/// files written.
pub fn write_figures(
    sc: ScenarioId,
    runs: &[SimResult],
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, PlotError> {
    let pr: Vec<PlotRun> = runs.iter().map(plot_run).collect();
    match sc {
        ScenarioId::Fixed => plots::write_all_scenario_a(&pr, FIXED_PLOT_SECONDS, dir),
        ScenarioId::Transition => {
            let l = ScenarioB::limit::<f64>();
            let band = LimitBand {
                lo: l.lo.to_degrees(),
                hi: l.hi.to_degrees(),
                beta: l.beta.to_degrees(),
            };
            plots::write_all_scenario_b(&pr, &band, dir)
        }
    }
}
