//! The arm's whole-body controller of Sect. 4 (`docs/arm4-scenario.md`, "The control
//! problem of one cycle").
//!
//! Each cycle builds, over `x = [qdd; tau]` in R^8, the hard dynamics `[M, -I] x = -c`, the
//! hard torque bounds `|tau| <= tau_max`, and one level per task in the order x > y > theta >
//! posture (> joint limit in scenario B): TCP tasks `A = [J_i, 0]`,
//! `b = xdd_ref + Kp (x_ref - x) + Kd (xd_ref - xd) - Jdot_i qd`, posture `A = [I, 0]`,
//! `b = Kp (q_ref - q) - Kd qd`. It is then solved by WQP (priority as weights) or
//! HQP-nullspace (strict priority). Everything is fixed-size; nothing allocates.
//!
//! The rows come from the generic task objects ([`crate::robot_tasks`]) on the arm's model
//! embedded in 3-D ([`ModelState`]): one-row [`TipAxis`] tasks for x, y and theta, a
//! posture task, a joint-acceleration task for the limit; this file holds only the arm's
//! parameters, its task list and the controller's state. The rows are the paper's bit for
//! bit but for theta's target: the generic planar task reads the tip angle back from the
//! tip's rotation (`atan2` of `sin`, `cos`), a few ulps from `phi_4`, and turns the short way
//! when `|theta_ref - theta| > pi` (`wbc-kernel/tests/arm_on_task_objects.rs`).

use nalgebra::{Vector3, Vector4, Vector6};

use crate::arm4::{Arm4, ArmModel};
use crate::hqp::HqpNullspace;
use crate::model::{planar_rotation, ModelState};
use crate::qp::Status;
use crate::report::{WbcReport, WbcSettings};
use crate::robot_tasks::{
    add_dynamics, add_joint_acceleration, add_posture, add_tip_axis, TipAxis, TipReference,
};
pub use crate::robot_tasks::{Gains, JointLimit, LimitTask};
use crate::scalar::zero_matrix;
use crate::tasks::TaskStack;
use crate::wqp::Wqp;
use crate::Real;

/// Levels of the arm's hierarchy: x, y, theta, posture, joint limit.
pub const ARM_LEVELS: usize = 5;
/// The arm's task stack: 8 variables, 8 task rows, 4 hard rows, 5 levels.
pub type ArmTasks<T> = TaskStack<T, 8, 8, 4, ARM_LEVELS>;
/// WQP workspace at the arm's capacity (8 variables, 16 rows).
pub type ArmWqp<T> = Wqp<T, 8, 8, 16>;
/// HQP-nullspace workspace at the arm's capacity.
pub type ArmHqp<T> = HqpNullspace<T, 8, 8, 16, ARM_LEVELS>;
/// Report of one arm control step.
pub type ArmReport<T> = WbcReport<T, ARM_LEVELS>;

/// How the priorities are resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Priority<T> {
    /// One weighted QP with these weights for x, y, theta, posture (and joint limit).
    Weighted([T; ARM_LEVELS]),
    /// Strict hierarchy, HQP-nullspace; every row weight 1.
    Nullspace,
}

/// Controller parameters: gains, torque limits, posture reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmParams<T> {
    /// Gains of the x and y tasks (spec: Kp 100, Kd 30).
    pub xy: Gains<T>,
    /// Gains of the theta task (Kp 35, Kd 10).
    pub theta: Gains<T>,
    /// Gains of the posture task (Kp 20, Kd 8).
    pub posture: Gains<T>,
    /// Torque limits `|tau_i| <= tau_max_i` (scenario A: 150, 80, 8, 2 N m).
    pub tau_max: Vector4<T>,
    /// Posture reference `q_ref`.
    pub q_ref: Vector4<T>,
}

impl<T: Real> ArmParams<T> {
    /// The spec's gains and scenario A's limits and posture reference (`q_ref = 0`).
    pub fn scenario_a() -> Self {
        Self {
            xy: Gains {
                kp: T::c(100.0),
                kd: T::c(30.0),
            },
            theta: Gains {
                kp: T::c(35.0),
                kd: T::c(10.0),
            },
            posture: Gains {
                kp: T::c(20.0),
                kd: T::c(8.0),
            },
            tau_max: Vector4::new(T::c(150.0), T::c(80.0), T::c(8.0), T::c(2.0)),
            q_ref: Vector4::zeros(),
        }
    }
}

/// The TCP reference `(x, y, theta)` with its velocity and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TcpReference<T> {
    /// Position reference.
    pub p: Vector3<T>,
    /// Velocity reference.
    pub v: Vector3<T>,
    /// Acceleration reference.
    pub a: Vector3<T>,
}

impl<T: Real> TcpReference<T> {
    /// A constant set point (scenario A: `(0.6, 0.9, 0)`).
    pub fn fixed(p: Vector3<T>) -> Self {
        Self {
            p,
            v: Vector3::zeros(),
            a: Vector3::zeros(),
        }
    }

    /// The reference as a tip pose in the `x-y` plane of root coordinates: position
    /// `(x, y, 0)`, rotation by `theta` about `z`, velocity and acceleration on the rows
    /// `vx, vy, wz`.
    pub fn tip(&self) -> TipReference<T> {
        let (s, c) = self.p[2].sincos();
        let planar = |v: &Vector3<T>| {
            let o = T::zero();
            Vector6::new(v[0], v[1], o, o, o, v[2])
        };
        TipReference {
            position: Vector3::new(self.p[0], self.p[1], T::zero()),
            rotation: planar_rotation(s, c),
            velocity: planar(&self.v),
            acceleration: planar(&self.a),
        }
    }
}

/// The output of one control step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmCommand<T> {
    /// Joint accelerations of the solution.
    pub qdd: Vector4<T>,
    /// Joint torques to apply, always finite and within `tau_max` (clamped when the solve
    /// did not end optimal; zero when the input was refused).
    pub tau: Vector4<T>,
    /// Status and per-level diagnostics.
    pub report: ArmReport<T>,
}

/// Fills `ts` with the cycle's hierarchy. `weights` are the per-level row weights (all 1 for
/// the hierarchical methods). Fails (without panicking) on non-finite model data.
#[allow(clippy::too_many_arguments)] // one argument per input of the control law
pub fn build_tasks<T: Real>(
    model: &ArmModel<T>,
    q: &Vector4<T>,
    qd: &Vector4<T>,
    reference: &TcpReference<T>,
    params: &ArmParams<T>,
    limit: Option<LimitTask<T>>,
    weights: &[T; ARM_LEVELS],
    ts: &mut ArmTasks<T>,
) -> Result<(), crate::qp::InputError> {
    ts.clear();
    let m = ModelState::from(model);
    add_dynamics(ts, &m, &params.tau_max)?;
    let tip = reference.tip();
    // The task objects' own row builders, called directly (the list is fixed: a firmware
    // links only these four, not every task `add_task` dispatches to).
    let axes = [
        (TipAxis::X, params.xy),
        (TipAxis::Y, params.xy),
        (TipAxis::PlanarAngle, params.theta),
    ];
    for ((axis, gains), w) in axes.iter().zip(weights) {
        ts.begin_level()?;
        add_tip_axis(ts, *axis, gains, &m, qd, &tip, *w)?;
    }
    ts.begin_level()?;
    add_posture(ts, &params.q_ref, &params.posture, q, qd, weights[3])?;
    if let Some(l) = limit {
        ts.begin_level()?;
        add_joint_acceleration::<T, 4, 8, 8, 4, ARM_LEVELS>(ts, 0, l.b, weights[4])?;
    }
    Ok(())
}

/// The arm controller: model, task stack and both solver workspaces, all fixed-size.
#[derive(Clone, Debug)]
pub struct ArmController<T: Real> {
    /// The arm model.
    pub arm: Arm4<T>,
    /// Gains, limits and posture reference.
    pub params: ArmParams<T>,
    /// Formulation settings.
    pub settings: WbcSettings<T>,
    /// The last cycle's task stack (for inspection and export).
    pub tasks: ArmTasks<T>,
    wqp: ArmWqp<T>,
    hqp: ArmHqp<T>,
    started: bool,
}

impl<T: Real> ArmController<T> {
    /// A controller for the paper's arm with scenario A's parameters.
    pub fn scenario_a() -> Self {
        Self::new(Arm4::paper(), ArmParams::scenario_a())
    }

    /// A controller with the given model and parameters and default settings.
    pub fn new(arm: Arm4<T>, params: ArmParams<T>) -> Self {
        let mut c = Self::zeroed();
        c.configure(arm, params);
        c
    }

    /// An unconfigured controller (numbers zero, workspaces empty) as a `const` value: it can
    /// sit in a `static`, so nothing is built on the stack (a by-value [`ArmController::new`]
    /// builds its ~10 KB in temporaries and copies them, so two copies are live at once).
    /// The value is all zero bits, so such a static lands in `.bss` and costs no flash: the
    /// unit variants of [`Status`] live in the niche of `InputErrorKind`, whose discriminants
    /// start where that puts `Unsolved` at the zero byte (see
    /// [`InputErrorKind`](crate::qp::InputErrorKind)), and the
    /// solvers' initial fields are zeros (`examples/firmware` checks that `.data` stays
    /// small; an explicit `u8` tag on `Status` would also do it, but makes every copy of a
    /// status a `memcpy` call on the M4F: +7 % instructions per WQP step, measured).
    /// Call [`ArmController::configure`] before stepping; a step of an unconfigured
    /// controller is refused (`InvalidInput`, zero torques).
    pub const fn zeroed() -> Self {
        let z = T::ZERO;
        let gains = Gains { kp: z, kd: z };
        Self {
            arm: Arm4 {
                l: [z; 4],
                m: [z; 4],
                izz: [z; 4],
                g: z,
            },
            params: ArmParams {
                xy: gains,
                theta: gains,
                posture: gains,
                tau_max: zero_matrix(),
                q_ref: zero_matrix(),
            },
            settings: WbcSettings::zeroed(),
            tasks: ArmTasks::zeroed(),
            wqp: ArmWqp::new(),
            hqp: ArmHqp::new(),
            started: false,
        }
    }

    /// In place, the controller of [`ArmController::new`]: sets the model, the parameters
    /// and default settings, and forgets the warm start (the next step solves cold). Also the
    /// way to reuse one controller for another run.
    pub fn configure(&mut self, arm: Arm4<T>, params: ArmParams<T>) {
        self.arm = arm;
        self.params = params;
        self.settings = WbcSettings::default();
        self.tasks.reset_full_width();
        self.started = false;
    }

    /// The WQP workspace (its last QP, for export).
    pub fn wqp(&self) -> &ArmWqp<T> {
        &self.wqp
    }

    /// The HQP workspace.
    pub fn hqp(&self) -> &ArmHqp<T> {
        &self.hqp
    }

    /// One control step at state `(q, qd)`: model, tasks, solve. Warm-starts from the previous
    /// step after the first. Never panics; see [`ArmCommand`] for what the torques guarantee.
    pub fn step(
        &mut self,
        priority: Priority<T>,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        reference: &TcpReference<T>,
        limit: Option<LimitTask<T>>,
    ) -> ArmCommand<T> {
        self.step_with(priority, q, qd, reference, limit, |_, _| {})
    }

    /// [`ArmController::step`], passing every QP solved (level index, problem) to `on_qp`.
    pub fn step_with(
        &mut self,
        priority: Priority<T>,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        reference: &TcpReference<T>,
        limit: Option<LimitTask<T>>,
        on_qp: impl FnMut(usize, &crate::qp::QpProblem<T, 8, 16>),
    ) -> ArmCommand<T> {
        let mut out = ArmCommand {
            qdd: Vector4::zeros(),
            tau: Vector4::zeros(),
            report: ArmReport::default(),
        };
        self.step_into(priority, q, qd, reference, limit, on_qp, &mut out);
        out
    }

    /// [`ArmController::step_with`], writing the command into `out` (every field is
    /// overwritten). Firmware calls this one: the command and its report are a few hundred
    /// bytes, which a by-value return copies on a small target.
    #[allow(clippy::too_many_arguments)] // the inputs of step_with, plus the output
    pub fn step_into(
        &mut self,
        priority: Priority<T>,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        reference: &TcpReference<T>,
        limit: Option<LimitTask<T>>,
        on_qp: impl FnMut(usize, &crate::qp::QpProblem<T, 8, 16>),
        out: &mut ArmCommand<T>,
    ) {
        self.step_clocked(priority, q, qd, reference, limit, on_qp, || 0, out);
    }

    /// [`ArmController::step_into`], reading `clock` (any monotonic tick counter) around every
    /// QP solve: `out.report.solve_ticks` is the time spent solving QPs, the rest of the step
    /// is building them (model, task stack, nullspace bases, QP assembly).
    #[allow(clippy::too_many_arguments)] // the inputs of step_into, plus the clock
    pub fn step_clocked(
        &mut self,
        priority: Priority<T>,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        reference: &TcpReference<T>,
        limit: Option<LimitTask<T>>,
        mut on_qp: impl FnMut(usize, &crate::qp::QpProblem<T, 8, 16>),
        clock: impl FnMut() -> u64,
        out: &mut ArmCommand<T>,
    ) {
        let model = self.arm.model(q, qd);
        let weights = match priority {
            Priority::Weighted(w) => {
                let mut w = w;
                if let Some(l) = limit {
                    w[4] *= l.alpha;
                }
                w
            }
            Priority::Nullspace => [T::one(); ARM_LEVELS],
        };
        let warm = self.started;
        out.qdd = Vector4::zeros();
        out.tau = Vector4::zeros();
        out.report.clear(0);
        if let Err(e) = build_tasks(
            &model,
            q,
            qd,
            reference,
            &self.params,
            limit,
            &weights,
            &mut self.tasks,
        ) {
            out.report.status = Status::from(e);
            self.started = false;
            return;
        }
        let x = match priority {
            Priority::Weighted(_) => {
                self.wqp
                    .solve_clocked(&self.tasks, &self.settings, warm, clock, &mut out.report);
                // The QP of this cycle (none when its build was refused).
                if let Some(qp) = self.wqp.qp() {
                    on_qp(0, qp);
                }
                self.wqp.solution()
            }
            Priority::Nullspace => {
                self.hqp.solve_clocked(
                    &self.tasks,
                    &self.settings,
                    warm,
                    &mut on_qp,
                    clock,
                    &mut out.report,
                );
                self.hqp.solution()
            }
        };
        if x.len() >= 8 {
            for i in 0..4 {
                out.qdd[i] = x[i];
                let lim = self.params.tau_max[i];
                out.tau[i] = x[4 + i].larger(-lim).smaller(lim);
            }
        }
        if !(0..4).all(|i| out.tau[i].finite() && out.qdd[i].finite()) {
            out.tau = Vector4::zeros();
            out.qdd = Vector4::zeros();
        }
        self.started = true;
    }
}
