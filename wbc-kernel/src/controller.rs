//! A whole-body controller for any robot model (the stack on top of formulation and solver):
//! model -> task objects -> task stack -> WQP or HQP-nullspace, one `step` per cycle.
//!
//! Over `x = [qdd; tau]` (`NX = 2 N` variables, checked at compile time), each cycle adds the
//! hard dynamics `[M, -I] x = -c` and torque bounds, then one priority level per task, in
//! order ([`crate::robot_tasks`]); WQP weighs the levels, HQP-nullspace solves them in strict
//! priority. Capacities are const parameters: `NR` task rows, `NL` levels (tasks), `NQ` and
//! `MQ` the QP's variables and rows (a level QP has at most `N` variables plus its soft rows,
//! and at most `N` bound rows plus the soft rows). A description that cannot fit is refused
//! by [`Controller::new`] with a named error, never at the first step.

use nalgebra::SVector;

use crate::hqp::HqpNullspace;
use crate::model::{ModelState, RobotModel};
use crate::qp::{InputError, InputErrorKind, Status};
use crate::report::{WbcReport, WbcSettings};
use crate::robot_tasks::{add_dynamics, add_task, Task, TipReference};
use crate::tasks::TaskStack;
use crate::wqp::Wqp;
use crate::Real;

/// How the priorities are resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Formulation<T, const NL: usize> {
    /// One weighted QP (eq. 8), with these weights per level (task).
    Wqp([T; NL]),
    /// Strict priority, HQP-nullspace (eqs. 13-17).
    HqpNullspace,
}

/// The output of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<T: Real, const N: usize, const NL: usize> {
    /// Joint accelerations of the solution.
    pub qdd: SVector<T, N>,
    /// Joint torques to apply: finite and within the torque limits (clamped), zero when the
    /// input was refused or the result not finite.
    pub tau: SVector<T, N>,
    /// Status and per-level diagnostics.
    pub report: WbcReport<T, NL>,
}

/// The controller: tasks, limits, task stack and both formulations' workspaces.
#[derive(Clone, Debug)]
pub struct Controller<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NL: usize,
    const NQ: usize,
    const MQ: usize,
> {
    tasks: [Option<Task<T, N>>; NL],
    levels: usize,
    tau_max: SVector<T, N>,
    /// Formulation settings.
    pub settings: WbcSettings<T>,
    ts: TaskStack<T, NX, NR, N, NL>,
    wqp: Wqp<T, NX, NQ, MQ>,
    hqp: HqpNullspace<T, NX, NQ, MQ, NL>,
    started: bool,
}

fn rows<T: Real, const N: usize>(t: &Task<T, N>) -> usize {
    match t {
        Task::Position { .. } | Task::Orientation { .. } | Task::Planar { .. } => 3,
        Task::Pose { .. } => 6,
        Task::Posture { .. } => N,
        Task::JointLimit { .. } | Task::TipAxis { .. } | Task::JointAcceleration { .. } => 1,
    }
}

impl<
        T: Real,
        const N: usize,
        const NX: usize,
        const NR: usize,
        const NL: usize,
        const NQ: usize,
        const MQ: usize,
    > Controller<T, N, NX, NR, NL, NQ, MQ>
{
    /// A controller for `tasks` (level 0 first) and torque limits `tau_max` (`> 0`).
    /// Compile-time: `NX == 2 N`, `NQ >= N`, `MQ >= N`. Refused with a named error: more tasks
    /// than `NL` (`"tasks"`, `Capacity`), more task rows than `NR` (`"task_rows"`), a joint
    /// limit or joint acceleration on a joint beyond `N` (`"joint"`, `Length`), a non-finite
    /// joint acceleration (`"acceleration"`, `OutOfRange`), a joint limit with non-finite
    /// values or a buffer outside `0 < beta <= (hi - lo) / 2` (`"limit"`, `OutOfRange`; these
    /// at the task's index), a non-positive or non-finite torque limit (`"tau_max"`,
    /// `OutOfRange`).
    pub fn new(tasks: &[Task<T, N>], tau_max: SVector<T, N>) -> Result<Self, InputError> {
        const {
            assert!(NX == 2 * N, "NX must be 2 N: x = [qdd; tau]");
            assert!(
                NQ >= N && MQ >= N,
                "the QP capacities must hold N variables and N bounds"
            );
        }
        if tasks.len() > NL {
            return Err(InputError::new(
                "tasks",
                tasks.len(),
                InputErrorKind::Capacity,
            ));
        }
        let total: usize = tasks.iter().map(rows).sum();
        if total > NR {
            return Err(InputError::new(
                "task_rows",
                total,
                InputErrorKind::Capacity,
            ));
        }
        for (i, t) in tasks.iter().enumerate() {
            if let Task::JointAcceleration {
                joint,
                acceleration,
            } = t
            {
                if *joint >= N {
                    return Err(InputError::new("joint", i, InputErrorKind::Length));
                }
                if !acceleration.finite() {
                    return Err(InputError::new(
                        "acceleration",
                        i,
                        InputErrorKind::OutOfRange,
                    ));
                }
            }
            if let Task::JointLimit { joint, limit } = t {
                if *joint >= N {
                    return Err(InputError::new("joint", i, InputErrorKind::Length));
                }
                let width = limit.hi - limit.lo;
                let ok = [limit.lo, limit.hi, limit.beta, limit.kp, limit.kv]
                    .iter()
                    .all(|v| v.finite())
                    && limit.beta > T::zero()
                    && limit.beta * T::c(2.0) <= width;
                if !ok {
                    return Err(InputError::new("limit", i, InputErrorKind::OutOfRange));
                }
            }
        }
        if let Some(i) = tau_max.iter().position(|v| !(v.finite() && *v > T::zero())) {
            return Err(InputError::new("tau_max", i, InputErrorKind::OutOfRange));
        }
        let mut slots = [None; NL];
        for (s, t) in slots.iter_mut().zip(tasks) {
            *s = Some(*t);
        }
        Ok(Self {
            tasks: slots,
            levels: tasks.len(),
            tau_max,
            settings: WbcSettings::default(),
            ts: TaskStack::with_full_width(),
            wqp: Wqp::new(),
            hqp: HqpNullspace::new(),
            started: false,
        })
    }

    /// The tasks, level 0 first.
    pub fn tasks(&self) -> impl Iterator<Item = &Task<T, N>> {
        self.tasks.iter().take(self.levels).flatten()
    }

    /// The last cycle's task stack.
    pub fn task_stack(&self) -> &TaskStack<T, NX, NR, N, NL> {
        &self.ts
    }

    /// One control cycle: evaluates `model` at `(q, qd)`, builds the task stack and solves it
    /// with `formulation`, warm-started from the previous step.
    pub fn step(
        &mut self,
        model: &impl RobotModel<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        reference: &TipReference<T>,
        formulation: Formulation<T, NL>,
    ) -> Command<T, N, NL> {
        let m = model.evaluate(q, qd);
        self.step_model(&m, q, qd, reference, formulation)
    }

    /// [`Controller::step`] with the model already evaluated at `(q, qd)`.
    pub fn step_model(
        &mut self,
        m: &ModelState<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        reference: &TipReference<T>,
        formulation: Formulation<T, NL>,
    ) -> Command<T, N, NL> {
        let mut out = Command {
            qdd: SVector::zeros(),
            tau: SVector::zeros(),
            report: WbcReport::default(),
        };
        if let Err(e) = self.build(m, q, qd, reference, &formulation) {
            out.report.status = Status::from(e);
            self.started = false;
            return out;
        }
        let warm = self.started;
        let x = match formulation {
            Formulation::Wqp(_) => {
                self.wqp
                    .solve_into(&self.ts, &self.settings, warm, &mut out.report);
                self.wqp.solution()
            }
            Formulation::HqpNullspace => {
                self.hqp
                    .solve_into(&self.ts, &self.settings, warm, |_, _| {}, &mut out.report);
                self.hqp.solution()
            }
        };
        for i in 0..N {
            let lim = self.tau_max[i];
            out.qdd[i] = x.get(i).copied().unwrap_or(T::zero());
            out.tau[i] = x
                .get(N + i)
                .copied()
                .unwrap_or(T::zero())
                .larger(-lim)
                .smaller(lim);
        }
        if !out.tau.iter().chain(out.qdd.iter()).all(|v| v.finite()) {
            out.tau = SVector::zeros();
            out.qdd = SVector::zeros();
        }
        self.started = true;
        out
    }

    fn build(
        &mut self,
        m: &ModelState<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        reference: &TipReference<T>,
        formulation: &Formulation<T, NL>,
    ) -> Result<(), InputError> {
        self.ts.clear();
        add_dynamics(&mut self.ts, m, &self.tau_max)?;
        for (k, task) in self.tasks.iter().take(self.levels).enumerate() {
            let Some(task) = task else { continue };
            let mut weight = match formulation {
                Formulation::Wqp(w) => w.get(k).copied().unwrap_or(T::zero()),
                Formulation::HqpNullspace => T::one(),
            };
            self.ts.begin_level()?;
            // A buffer-zone limit acts only inside its buffer (eq. 35's activation): WQP
            // weighs its row by the activation, HQP-nullspace leaves its level empty while the
            // activation is zero (a row `qdd_j = 0` at high priority would hold the joint).
            if let Task::JointLimit { joint, limit } = task {
                let alpha = limit.activation(q.get(*joint).copied().unwrap_or(T::zero()));
                match formulation {
                    Formulation::Wqp(_) => weight *= alpha,
                    Formulation::HqpNullspace if !(alpha > T::zero()) => continue,
                    Formulation::HqpNullspace => {}
                }
            }
            add_task(&mut self.ts, task, m, q, qd, reference, weight)?;
        }
        Ok(())
    }
}
