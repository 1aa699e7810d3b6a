//! The arm's two scenarios (`docs/arm4-scenario.md`): their constants, references,
//! priority matrices and the algorithms each one runs.

use clap::ValueEnum;
use nalgebra::{Vector3, Vector4};
use serde::Serialize;
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{
    build_tasks, ArmParams, ArmTasks, JointLimit, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::InputError;
use wbc_kernel::Real;

use crate::formulation::priority::Psi;

/// Which scenario of the spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioId {
    /// Scenario A: fixed priorities, step response to a constant TCP target (Table 2).
    Fixed,
    /// Scenario B: a joint-1 limit activated by a continuous priority transition (Fig. 10-11).
    Transition,
}

impl ScenarioId {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioId::Fixed => "fixed",
            ScenarioId::Transition => "transition",
        }
    }

    /// The algorithms `--all` runs, in the order of the paper's tables.
    pub fn algorithms(self) -> &'static [Algo] {
        match self {
            ScenarioId::Fixed => &[
                Algo::Wqp1,
                Algo::Wqp2,
                Algo::HqpOriginal,
                Algo::HqpNullspace,
                Algo::Ghc,
                Algo::Rhp,
                Algo::NoPriority,
            ],
            ScenarioId::Transition => &[Algo::Wqp1, Algo::Ghc, Algo::Rhp1, Algo::Rhp2],
        }
    }

    /// Whether `algo` can run in this scenario (`--all`'s list plus the reference
    /// `hqp-original-clarabel` in scenario A).
    pub fn supports(self, algo: Algo) -> bool {
        self.algorithms().contains(&algo)
            || (self == ScenarioId::Fixed
                && algo == Algo::HqpOriginalClarabel
                && cfg!(feature = "clarabel"))
    }

    /// The names of the algorithms this scenario supports, comma separated.
    pub fn algorithm_names(self) -> String {
        let mut v: Vec<&str> = self.algorithms().iter().map(|a| a.name()).collect();
        if self.supports(Algo::HqpOriginalClarabel) {
            v.push(Algo::HqpOriginalClarabel.name());
        }
        v.join(", ")
    }

    /// Initial joint angles.
    pub fn q0<T: Real>(self) -> Vector4<T> {
        match self {
            ScenarioId::Fixed => ScenarioA::q0(),
            ScenarioId::Transition => ScenarioB::q0(),
        }
    }

    /// Gains, torque limits and posture reference.
    pub fn params<T: Real>(self) -> ArmParams<T> {
        match self {
            ScenarioId::Fixed => ArmParams::scenario_a(),
            ScenarioId::Transition => ScenarioB::params(),
        }
    }

    /// The TCP reference at time `t`.
    pub fn reference<T: Real>(self, t: f64) -> TcpReference<T> {
        match self {
            ScenarioId::Fixed => ScenarioA::reference(),
            ScenarioId::Transition => ScenarioB::reference(t),
        }
    }

    /// The joint-1 limit task (scenario B only).
    pub fn limit<T: Real>(self) -> Option<JointLimit<T>> {
        match self {
            ScenarioId::Fixed => None,
            ScenarioId::Transition => Some(ScenarioB::limit()),
        }
    }

    /// Number of tasks (levels of the task stack).
    pub fn tasks(self) -> usize {
        match self {
            ScenarioId::Fixed => 4,
            ScenarioId::Transition => 5,
        }
    }
}

/// The algorithms of the simulations (command-line names in kebab case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Algo {
    /// WQP (eq. 8) with weights 1000/100/10/1 (scenario B: joint limit 10 000 alpha); `wqp`
    /// too, the name the reaching scenario uses (its weights are its own).
    #[value(alias = "wqp")]
    Wqp1,
    /// WQP with weights 15/10/5/1.
    Wqp2,
    /// HQP in constraint form (eq. 10), every level on the kernel's QP solver.
    HqpOriginal,
    /// HQP in constraint form with every level on Clarabel (the independent reference; only
    /// in a build with the `clarabel` feature).
    #[cfg_attr(not(feature = "clarabel"), value(skip))]
    HqpOriginalClarabel,
    /// HQP in nullspace form (eqs. 13-17), the kernel's.
    HqpNullspace,
    /// Generalized hierarchical control (eqs. 18-20).
    Ghc,
    /// Recursive hierarchical projection (eqs. 21-28), scenario A's strict hierarchy.
    Rhp,
    /// RHP in scenario B with `Psi_0` of eq. (33) (right).
    Rhp1,
    /// RHP in scenario B with `Psi_0` of eq. (38).
    Rhp2,
    /// Every task solved alone, accelerations summed, inverse dynamics, clamped (Fig. 6).
    NoPriority,
}

impl Algo {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Wqp1 => "wqp1",
            Algo::Wqp2 => "wqp2",
            Algo::HqpOriginal => "hqp-original",
            Algo::HqpOriginalClarabel => "hqp-original-clarabel",
            Algo::HqpNullspace => "hqp-nullspace",
            Algo::Ghc => "ghc",
            Algo::Rhp => "rhp",
            Algo::Rhp1 => "rhp1",
            Algo::Rhp2 => "rhp2",
            Algo::NoPriority => "no-priority",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Algo> {
        <Algo as ValueEnum>::from_str(s, false).ok()
    }

    /// Table 2 of the paper (dx, dy, dtheta, ||dq||) for the algorithms it lists.
    pub fn paper_table2(self) -> Option<[f64; 4]> {
        match self {
            Algo::Wqp1 => Some([0.000, 0.000, -0.004, 2.373]),
            Algo::Wqp2 => Some([0.001, 0.008, -0.016, 2.357]),
            Algo::HqpOriginal
            | Algo::HqpOriginalClarabel
            | Algo::HqpNullspace
            | Algo::Ghc
            | Algo::Rhp => Some([0.000, 0.000, 0.000, 2.375]),
            _ => None,
        }
    }
}

/// Scenario A's constants (spec, "Scenario A").
pub struct ScenarioA;

impl ScenarioA {
    /// `q0 = deg2rad([90, -45, -45, -45])`.
    pub fn q0<T: Real>() -> Vector4<T> {
        deg4([90.0, -45.0, -45.0, -45.0])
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

/// Scenario B's constants (spec, "Scenario B"): the joint-1 limit, the minimum-jerk TCP
/// reference and the priority matrices of eqs. (33), (34) and (38).
pub struct ScenarioB;

/// Duration `T` of scenario B's TCP transfer (s).
pub const TRANSFER_TIME: f64 = 4.0;

impl ScenarioB {
    /// `q0 = q_ref = deg2rad([0, -9, -21, -29])`.
    pub fn q0<T: Real>() -> Vector4<T> {
        deg4([0.0, -9.0, -21.0, -29.0])
    }

    /// The joint angles whose TCP is the final target `p1`: `deg2rad([-13, -40, -20, 25])`.
    pub fn q1_target<T: Real>() -> Vector4<T> {
        deg4([-13.0, -40.0, -20.0, 25.0])
    }

    /// Scenario A's gains and torque limits, posture reference `q0`.
    pub fn params<T: Real>() -> ArmParams<T> {
        ArmParams {
            q_ref: Self::q0(),
            ..ArmParams::scenario_a()
        }
    }

    /// Joint 1 in `[-15, 15]` deg with a 5 deg buffer, `kp = 100`, `kv = 20` (eq. 32).
    pub fn limit<T: Real>() -> JointLimit<T> {
        JointLimit {
            lo: deg2rad(T::c(-15.0)),
            hi: deg2rad(T::c(15.0)),
            beta: deg2rad(T::c(5.0)),
            kp: T::c(100.0),
            kv: T::c(20.0),
        }
    }

    /// The TCP reference at `t`: `p0 + (p1 - p0) s(t / T)`, `s(u) = 10u^3 - 15u^4 + 6u^5`
    /// up to `T` and 1 after, with its exact first and second derivatives; `p0 = tcp(q0)`,
    /// `p1 = tcp(q1_target)`.
    pub fn reference<T: Real>(t: f64) -> TcpReference<T> {
        let arm = Arm4::<f64>::paper();
        let p0 = arm.tcp(&Self::q0());
        let p1 = arm.tcp(&Self::q1_target());
        let d = p1 - p0;
        let u = (t / TRANSFER_TIME).clamp(0.0, 1.0);
        let (s, ds, dds) = if t >= TRANSFER_TIME {
            (1.0, 0.0, 0.0)
        } else {
            (
                u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
                u * u * (30.0 - 60.0 * u + 30.0 * u * u) / TRANSFER_TIME,
                u * (60.0 - 180.0 * u + 120.0 * u * u) / (TRANSFER_TIME * TRANSFER_TIME),
            )
        };
        let cast = |v: Vector3<f64>| Vector3::new(T::c(v[0]), T::c(v[1]), T::c(v[2]));
        TcpReference {
            p: cast(p0 + d * s),
            v: cast(d * ds),
            a: cast(d * dds),
        }
    }

    /// WQP-1 weights with the joint limit at 10 times the largest weight (the controller
    /// scales it by alpha).
    pub fn wqp1<T: Real>() -> [T; ARM_LEVELS] {
        [
            T::c(1000.0),
            T::c(100.0),
            T::c(10.0),
            T::c(1.0),
            T::c(10_000.0),
        ]
    }

    /// GHC's `(Psi_0, Psi_1)`: eq. (33) left and eq. (34) left.
    pub fn ghc_psi<T: Real>() -> (Psi<T, 5, 5>, Psi<T, 5, 5>) {
        (
            psi5(&[
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 1.0, 1.0],
            ]),
            psi5(&[
                [0.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, 0.0, 0.0],
            ]),
        )
    }

    /// RHP's `Psi_1`, eq. (34) right (the limit on the highest level, then x, y, theta,
    /// posture).
    fn rhp_psi1<T: Real>() -> Psi<T, 5, 5> {
        psi5(&[
            [0.0, 0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0],
        ])
    }

    /// RHP-1's `(Psi_0, Psi_1)`: eq. (33) right and eq. (34) right.
    pub fn rhp1_psi<T: Real>() -> (Psi<T, 5, 5>, Psi<T, 5, 5>) {
        (
            psi5(&[
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 1.0, 0.0],
            ]),
            Self::rhp_psi1(),
        )
    }

    /// RHP-2's `(Psi_0, Psi_1)`: eq. (38) and eq. (34) right.
    pub fn rhp2_psi<T: Real>() -> (Psi<T, 5, 5>, Psi<T, 5, 5>) {
        (
            psi5(&[
                [1.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 0.0, 0.0],
                [1.0, 1.0, 1.0, 1.0, 0.0],
                [1.0, 1.0, 1.0, 1.0, 0.0],
            ]),
            Self::rhp_psi1(),
        )
    }
}

/// One of the paper's 5 x 5 matrices (it fits the 5 x 5 capacity by construction).
fn psi5<T: Real>(rows: &[[f64; 5]; 5]) -> Psi<T, 5, 5> {
    Psi::from_rows(rows).expect("a 5 x 5 matrix fits a 5 x 5 capacity")
}

fn deg4<T: Real>(d: [f64; 4]) -> Vector4<T> {
    Vector4::new(
        deg2rad(T::c(d[0])),
        deg2rad(T::c(d[1])),
        deg2rad(T::c(d[2])),
        deg2rad(T::c(d[3])),
    )
}
