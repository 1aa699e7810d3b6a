//! The reaching scenario for any robot loaded from URDF (simulation stage): the generic
//! kernel controller in closed loop with the chain's own forward dynamics.
//!
//! The setup, for a chain of `N` joints: the start `q0` is the middle of every joint's
//! position range (0 for a joint without finite limits), at rest; the target is the tip's
//! pose at `q0` moved by `(0.1, -0.1, -0.1)` m and turned by 0.3 rad about `(1, 1, 0)/sqrt 2`
//! (root coordinates). Tasks: the buffer-zone limit of eqs. 32 and 35 for every joint with a
//! finite range (buffer 10 % of the range, at most 0.2 rad; gains 400, 40), then the tip pose
//! (PD 100, 20 on position and orientation), then the posture `q0` (PD 10, 6); torque limits
//! the URDF's efforts. HQP-nullspace takes them as levels in that order; WQP weighs them 1,
//! 1, 1e-3 (each limit by its activation). The plant: the chain's forward dynamics,
//! semi-implicit Euler at 1 ms (`q += dt qd` after `qd += dt qdd`), as the arm's simulation.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, SVector, Unit, Vector3};
use serde::Serialize;
use wbc_kernel::arm4_control::{Gains, JointLimit};
use wbc_kernel::chain::Chain;
use wbc_kernel::controller::{Controller, Formulation};
use wbc_kernel::model::RobotModel;
use wbc_kernel::qp::Status;
use wbc_kernel::robot_tasks::{so3_log, Task, TipReference};

use crate::urdf::UrdfChain;

/// Control period (s).
pub const REACH_DT: f64 = 1e-3;
/// Largest number of joints the scenario runs (one controller type per size).
pub const REACH_MAX_DOF: usize = 12;

/// The formulation of a reaching run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReachAlgo {
    /// One weighted QP.
    Wqp,
    /// Strict priorities.
    HqpNullspace,
}

impl ReachAlgo {
    /// The CLI's name.
    pub fn name(self) -> &'static str {
        match self {
            ReachAlgo::Wqp => "wqp",
            ReachAlgo::HqpNullspace => "hqp-nullspace",
        }
    }
}

/// One cycle of a reaching run.
#[derive(Clone, Debug)]
pub struct ReachSample {
    /// Time (s).
    pub t: f64,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// The commanded torques.
    pub tau: Vec<f64>,
    /// Tip position.
    pub tip: [f64; 3],
    /// `|p_ref - p|` (m).
    pub position_error: f64,
    /// `|log(R_ref R')|` (rad).
    pub orientation_error: f64,
    /// The step's status.
    pub status: Status,
    /// Working-set changes of the step.
    pub iterations: u32,
    /// Wall time of the controller's step, the model's evaluation excluded (s).
    pub step_s: f64,
}

/// A whole reaching run.
#[derive(Clone, Debug)]
pub struct ReachResult {
    /// The robot's name.
    pub robot: String,
    /// The tip link.
    pub tip: String,
    /// The formulation.
    pub algo: ReachAlgo,
    /// The chain's joints, with their limits `(lower, upper, effort)`.
    pub joints: Vec<(String, f64, f64, f64)>,
    /// The target position.
    pub target_position: [f64; 3],
    /// The cycles, and a last sample with the final state (its command and status those of
    /// the last cycle).
    pub samples: Vec<ReachSample>,
}

/// The run's summary, as `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReachSummary {
    /// The robot's name.
    pub robot: String,
    /// The tip link.
    pub tip: String,
    /// The formulation's name.
    pub algo: String,
    /// Number of joints.
    pub dof: usize,
    /// Control cycles.
    pub steps: usize,
    /// Tip position error at the end (m).
    pub final_position_error: f64,
    /// Tip orientation error at the end (rad).
    pub final_orientation_error: f64,
    /// Largest excursion of any joint beyond its limits over the run (rad or m; 0 inside).
    pub max_joint_limit_violation: f64,
    /// Largest `|tau_i| / effort_i` over the run (at most 1: the command is clamped).
    pub max_torque_ratio: f64,
    /// Cycles whose step did not end optimal.
    pub non_optimal_cycles: usize,
    /// Mean wall time of a controller step: task stack, formulation and QPs, the model's
    /// evaluation excluded (us).
    pub mean_step_us: f64,
}

impl ReachResult {
    /// The summary of the run.
    pub fn summary(&self) -> ReachSummary {
        let last = self.samples.last();
        let mut viol = 0.0f64;
        let mut ratio = 0.0f64;
        for s in &self.samples {
            for (i, (_, lo, hi, effort)) in self.joints.iter().enumerate() {
                let q = s.q[i];
                viol = viol.max(lo - q).max(q - hi);
                ratio = ratio.max(s.tau[i].abs() / effort);
            }
        }
        let cycles = self.samples.len().saturating_sub(1);
        let cyc = &self.samples[..cycles];
        ReachSummary {
            robot: self.robot.clone(),
            tip: self.tip.clone(),
            algo: self.algo.name().into(),
            dof: self.joints.len(),
            steps: cycles,
            final_position_error: last.map_or(f64::NAN, |s| s.position_error),
            final_orientation_error: last.map_or(f64::NAN, |s| s.orientation_error),
            max_joint_limit_violation: viol.max(0.0),
            max_torque_ratio: ratio,
            non_optimal_cycles: cyc.iter().filter(|s| s.status != Status::Optimal).count(),
            mean_step_us: cyc.iter().map(|s| s.step_s).sum::<f64>() * 1e6 / cycles.max(1) as f64,
        }
    }

    /// The run as [`crate::sim::plots::reach_figures`] draws it.
    pub fn plot(&self) -> crate::sim::plots::ReachPlot {
        let n = self.joints.len();
        crate::sim::plots::ReachPlot {
            label: self.algo.name().into(),
            t: self.samples.iter().map(|s| s.t).collect(),
            position_error: self.samples.iter().map(|s| s.position_error).collect(),
            orientation_error: self.samples.iter().map(|s| s.orientation_error).collect(),
            joint_range: (0..n)
                .map(|i| {
                    let (_, lo, hi, _) = self.joints[i];
                    let w = if (hi - lo).is_finite() && hi > lo {
                        hi - lo
                    } else {
                        f64::NAN
                    };
                    self.samples.iter().map(|s| (s.q[i] - lo) / w).collect()
                })
                .collect(),
            torque_ratio: (0..n)
                .map(|i| {
                    self.samples
                        .iter()
                        .map(|s| s.tau[i] / self.joints[i].3)
                        .collect()
                })
                .collect(),
        }
    }
}

/// Runs the reaching scenario on `chain` for `steps` cycles; an error names what the URDF
/// lacks (an effort limit) or a chain too long for the scenario.
pub fn run_reach(
    chain: &UrdfChain,
    tip: &str,
    algo: ReachAlgo,
    steps: usize,
) -> Result<ReachResult, String> {
    for (name, l) in chain.joint_names.iter().zip(&chain.limits) {
        if !(l.effort.is_finite() && l.effort > 0.0) {
            return Err(format!(
                "joint '{name}' has no effort limit (<limit effort> must be > 0): the scenario takes its torque limits from the URDF"
            ));
        }
    }
    macro_rules! dispatch {
        ($(($n:literal, $nx:literal, $nr:literal, $nl:literal, $nq:literal, $mq:literal)),*) => {
            match chain.dof() {
                $($n => run_n::<$n, $nx, $nr, $nl, $nq, $mq>(chain, tip, algo, steps),)*
                n => Err(format!("the chain has {n} joints; the reaching scenario runs 1 to {REACH_MAX_DOF}")),
            }
        };
    }
    dispatch!(
        (1, 2, 8, 3, 2, 12),
        (2, 4, 10, 4, 4, 16),
        (3, 6, 12, 5, 6, 20),
        (4, 8, 14, 6, 8, 24),
        (5, 10, 16, 7, 10, 28),
        (6, 12, 18, 8, 12, 32),
        (7, 14, 20, 9, 14, 36),
        (8, 16, 22, 10, 16, 40),
        (9, 18, 24, 11, 18, 44),
        (10, 20, 26, 12, 20, 48),
        (11, 22, 28, 13, 22, 52),
        (12, 24, 30, 14, 24, 56)
    )
}

fn run_n<
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NL: usize,
    const NQ: usize,
    const MQ: usize,
>(
    urdf: &UrdfChain,
    tip: &str,
    algo: ReachAlgo,
    steps: usize,
) -> Result<ReachResult, String> {
    let chain: Chain<f64, N> = urdf
        .chain::<N>()
        .ok_or_else(|| "the chain could not be built".to_string())?;
    let lim = &urdf.limits;
    let q0 = SVector::<f64, N>::from_fn(|i, _| {
        let (lo, hi) = (lim[i].lower, lim[i].upper);
        if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            0.0
        }
    });
    let start = chain.forward_kinematics(&q0);
    let turn = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)), 0.3);
    let reference = TipReference::fixed(
        start.tip_position + Vector3::new(0.1, -0.1, -0.1),
        turn.matrix() * start.tip_rotation,
    );
    let mut tasks: Vec<Task<f64, N>> = vec![];
    for (j, l) in lim.iter().enumerate() {
        if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower {
            tasks.push(Task::JointLimit {
                joint: j,
                limit: JointLimit {
                    lo: l.lower,
                    hi: l.upper,
                    beta: (0.1 * (l.upper - l.lower)).min(0.2),
                    kp: 400.0,
                    kv: 40.0,
                },
            });
        }
    }
    let g = Gains {
        kp: 100.0,
        kd: 20.0,
    };
    tasks.push(Task::Pose {
        position: g,
        orientation: g,
    });
    tasks.push(Task::Posture {
        reference: q0,
        gains: Gains { kp: 10.0, kd: 6.0 },
    });
    let mut weights = [1.0; NL];
    if let Some(w) = weights.get_mut(tasks.len() - 1) {
        *w = 1e-3;
    }
    let formulation = match algo {
        ReachAlgo::Wqp => Formulation::Wqp(weights),
        ReachAlgo::HqpNullspace => Formulation::HqpNullspace,
    };
    let effort = SVector::<f64, N>::from_fn(|i, _| lim[i].effort);
    let mut ctrl = Controller::<f64, N, NX, NR, NL, NQ, MQ>::new(&tasks, effort)
        .map_err(|e| format!("the controller refused its tasks: {e:?}"))?;
    let (mut q, mut qd) = (q0, SVector::<f64, N>::zeros());
    let mut samples = Vec::with_capacity(steps + 1);
    // A cycle's record; `tip` the pose at `q` (the cycle's model evaluation has it).
    let sample = |t: f64,
                  q: &SVector<f64, N>,
                  qd: &SVector<f64, N>,
                  tip: (Vector3<f64>, Matrix3<f64>),
                  tau: &[f64],
                  status,
                  iterations,
                  step_s| {
        let (p, r) = tip;
        ReachSample {
            t,
            q: q.iter().copied().collect(),
            qd: qd.iter().copied().collect(),
            tau: tau.to_vec(),
            tip: [p[0], p[1], p[2]],
            position_error: (reference.position - p).norm(),
            orientation_error: so3_log(&(reference.rotation * r.transpose())).norm(),
            status,
            iterations,
            step_s,
        }
    };
    let mut last = (vec![0.0; N], Status::Unsolved, 0);
    for k in 0..steps {
        let m = chain.evaluate(&q, &qd);
        let t0 = Instant::now();
        let cmd = ctrl.step_model(&m, &q, &qd, &reference, formulation);
        let step_s = t0.elapsed().as_secs_f64();
        let tau: Vec<f64> = cmd.tau.iter().copied().collect();
        samples.push(sample(
            k as f64 * REACH_DT,
            &q,
            &qd,
            (m.tip_position, m.tip_rotation),
            &tau,
            cmd.report.status,
            cmd.report.iterations,
            step_s,
        ));
        let Some(qdd) = m.forward_dynamics(&cmd.tau) else {
            return Err(format!("the plant's forward dynamics failed at cycle {k}"));
        };
        qd += qdd * REACH_DT;
        q += qd * REACH_DT;
        last = (tau, cmd.report.status, cmd.report.iterations);
    }
    let end = chain.forward_kinematics(&q);
    samples.push(sample(
        steps as f64 * REACH_DT,
        &q,
        &qd,
        (end.tip_position, end.tip_rotation),
        &last.0,
        last.1,
        last.2,
        0.0,
    ));
    Ok(ReachResult {
        robot: urdf.robot.clone(),
        tip: tip.to_string(),
        algo,
        joints: urdf
            .joint_names
            .iter()
            .zip(lim)
            .map(|(n, l)| (n.clone(), l.lower, l.upper, l.effort))
            .collect(),
        target_position: [
            reference.position[0],
            reference.position[1],
            reference.position[2],
        ],
        samples,
    })
}

/// Writes `trajectory.csv` (time, `q`, `qd`, `tau` per joint, tip position, both errors,
/// status, iterations, step time in us; the last row the final state) and `summary.json`
/// into `dir`.
pub fn write_reach_outputs(dir: &Path, r: &ReachResult) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let n = r.joints.len();
    let mut csv = std::io::BufWriter::new(std::fs::File::create(dir.join("trajectory.csv"))?);
    let mut head = vec!["t".to_string()];
    for p in ["q", "qd", "tau"] {
        head.extend((1..=n).map(|i| format!("{p}{i}")));
    }
    head.extend(
        [
            "tip_x",
            "tip_y",
            "tip_z",
            "position_error",
            "orientation_error",
            "status",
            "iterations",
            "step_us",
        ]
        .map(String::from),
    );
    writeln!(csv, "{}", head.join(","))?;
    for s in &r.samples {
        let mut row = vec![format!("{}", s.t)];
        for v in s.q.iter().chain(&s.qd).chain(&s.tau).chain(&s.tip) {
            row.push(format!("{v}"));
        }
        row.push(format!("{}", s.position_error));
        row.push(format!("{}", s.orientation_error));
        row.push(s.status.name().to_string());
        row.push(format!("{}", s.iterations));
        row.push(format!("{}", s.step_s * 1e6));
        writeln!(csv, "{}", row.join(","))?;
    }
    csv.flush()?;
    let summary = serde_json::to_string_pretty(&r.summary()).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), summary + "\n")
}
