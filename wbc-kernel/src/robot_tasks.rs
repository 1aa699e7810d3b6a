//! Task objects (tasks stage): the rows a task adds to the task stack, from any robot's
//! [`ModelState`], over `x = [qdd; tau]` (`2 N` variables).
//!
//! Every tip task is an acceleration-level PD law on the tip frame of the model,
//!
//! ```text
//! J_s qdd = a_ref,s + Kp e_s + Kd (v_ref,s - J_s qd) - (Jdot qd)_s
//! ```
//!
//! for the selected rows `s` of the `6 x N` Jacobian (linear rows 0-2, angular rows 3-5): the
//! position error `e = p_ref - p`; the orientation error the SO(3) logarithm of `R_ref R'`
//! (the rotation vector, in root coordinates, that turns the tip onto the reference); the
//! planar error `(x_ref - x, y_ref - y, theta_ref - theta)` with `theta` the tip's angle about
//! `z`, for a robot moving in the `x-y` plane (the paper's arm). The posture task is
//! `qdd = Kp (q_ref - q) - Kd qd`; the joint-limit task is eq. 32 on one joint, weighted by its
//! activation of eq. 35 under WQP ([`JointLimit`]). The dynamics `[M, -I] x = -c` and the
//! torque bounds are the hard rows ([`add_dynamics`]).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::model::ModelState;
use crate::qp::InputError;
use crate::tasks::TaskStack;
use crate::Real;

/// A PD gain pair.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Gains<T> {
    /// Proportional gain.
    pub kp: T,
    /// Derivative gain.
    pub kd: T,
}

/// A joint-limit task evaluated at one state (scenario B's task 5 on `q_1`): the target
/// acceleration `b` of the joint and its activation `alpha` (the weight factor for WQP).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitTask<T> {
    /// Target acceleration of the joint (eq. 32).
    pub b: T,
    /// Activation in `[0, 1]` (eq. 35).
    pub alpha: T,
}

/// A joint-position limit with a buffer zone (Sect. 4.2, eqs. 31-35): `lo <= q <= hi`, the
/// task becomes active inside the buffer of width `beta` at either end and pushes the joint
/// back to the buffer's inner edge with a PD law.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointLimit<T> {
    /// Lower limit (rad).
    pub lo: T,
    /// Upper limit (rad).
    pub hi: T,
    /// Buffer width `beta` (rad), `0 < beta <= (hi - lo) / 2`.
    pub beta: T,
    /// Proportional gain `k_p` of eq. 32 (1/s^2).
    pub kp: T,
    /// Velocity gain `k_v` of eq. 32 (1/s).
    pub kv: T,
}

impl<T: Real> JointLimit<T> {
    /// Target acceleration of eq. 32 at joint angle `q` and velocity `qd`: `kp (lo + beta - q)
    /// - kv qd` below `lo + beta`, `kp (hi - beta - q) - kv qd` above `hi - beta`, else 0.
    pub fn target(&self, q: T, qd: T) -> T {
        if q < self.lo + self.beta {
            self.kp * (self.lo + self.beta - q) - self.kv * qd
        } else if q > self.hi - self.beta {
            self.kp * (self.hi - self.beta - q) - self.kv * qd
        } else {
            T::zero()
        }
    }

    /// Activation `alpha` of eq. 35: 0 between the buffers, 1 outside `[lo, hi]`, linear in
    /// between (`(lo + beta - q) / beta` in the lower buffer, `(q - hi + beta) / beta` in the
    /// upper one). Continuous in `q`; a NaN `q` gives 1 (the limit fully active).
    pub fn activation(&self, q: T) -> T {
        if q >= self.lo + self.beta && q < self.hi - self.beta {
            T::zero()
        } else if q >= self.lo && q < self.lo + self.beta {
            (self.lo + self.beta - q) / self.beta
        } else if q >= self.hi - self.beta && q <= self.hi {
            (q - self.hi + self.beta) / self.beta
        } else {
            T::one()
        }
    }

    /// The joint-limit task at `(q, qd)`: target and activation.
    pub fn task(&self, q: T, qd: T) -> LimitTask<T> {
        LimitTask {
            b: self.target(q, qd),
            alpha: self.activation(q),
        }
    }
}

/// The reference of the tip tasks: pose, velocity and acceleration (root coordinates, linear
/// over angular).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipReference<T: Real> {
    /// Target position of the tip.
    pub position: Vector3<T>,
    /// Target orientation (columns: the tip's axes).
    pub rotation: Matrix3<T>,
    /// Target velocity `[v; w]`.
    pub velocity: Vector6<T>,
    /// Target acceleration `[a; w']` (feed-forward).
    pub acceleration: Vector6<T>,
}

impl<T: Real> TipReference<T> {
    /// A fixed target pose (zero velocity and acceleration).
    pub fn fixed(position: Vector3<T>, rotation: Matrix3<T>) -> Self {
        Self {
            position,
            rotation,
            velocity: Vector6::zeros(),
            acceleration: Vector6::zeros(),
        }
    }
}

/// One task; each occupies one priority level of the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Task<T: Real, const N: usize> {
    /// Tip position (3 rows).
    Position {
        /// PD gains.
        gains: Gains<T>,
    },
    /// Tip orientation (3 rows), error by the SO(3) logarithm.
    Orientation {
        /// PD gains.
        gains: Gains<T>,
    },
    /// Tip position and orientation (6 rows).
    Pose {
        /// Gains of the position rows.
        position: Gains<T>,
        /// Gains of the orientation rows.
        orientation: Gains<T>,
    },
    /// Planar tip position and angle about `z` (rows `vx`, `vy`, `wz`; 3 rows), the
    /// reference angle taken from the reference rotation about `z`.
    Planar {
        /// Gains of `x` and `y`.
        xy: Gains<T>,
        /// Gains of the angle.
        theta: Gains<T>,
    },
    /// One coordinate of the tip (1 row).
    TipAxis {
        /// Which coordinate.
        axis: TipAxis,
        /// PD gains.
        gains: Gains<T>,
    },
    /// Joint posture (N rows).
    Posture {
        /// The posture reference `q_ref`.
        reference: SVector<T, N>,
        /// PD gains.
        gains: Gains<T>,
    },
    /// The buffer-zone limit of one joint (eq. 32; 1 row).
    JointLimit {
        /// The joint's index.
        joint: usize,
        /// Limits, buffer and gains.
        limit: JointLimit<T>,
    },
    /// A target acceleration of one joint, `qdd_j = acceleration` (1 row): e.g. a joint
    /// limit's eq. 32 evaluated by the caller ([`JointLimit::task`]).
    JointAcceleration {
        /// The joint's index.
        joint: usize,
        /// The target acceleration.
        acceleration: T,
    },
}

/// A single coordinate of the tip for [`Task::TipAxis`]: a linear one (Jacobian row `vx`,
/// `vy` or `vz`, error `p_ref - p` in that coordinate) or the planar angle about `z` (row
/// `wz`, error [`planar_angle_error`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TipAxis {
    /// The tip's `x` (root coordinates).
    X,
    /// The tip's `y`.
    Y,
    /// The tip's `z`.
    Z,
    /// The tip's angle about `z`, for a robot moving in the `x-y` plane.
    PlanarAngle,
}

impl TipAxis {
    /// The Jacobian row of the coordinate (`vx, vy, vz, wx, wy, wz` numbering).
    pub fn row(self) -> usize {
        match self {
            TipAxis::X => 0,
            TipAxis::Y => 1,
            TipAxis::Z => 2,
            TipAxis::PlanarAngle => 5,
        }
    }
}

/// The planar angle error `theta_ref - theta`, wrapped into `(-pi, pi]`, where `theta` is a
/// frame's angle about `z` (`atan2` of its x axis' `y` and `x` components): the shortest turn
/// from `rotation` to `reference` in the `x-y` plane.
pub fn planar_angle_error<T: Real>(reference: &Matrix3<T>, rotation: &Matrix3<T>) -> T {
    let angle = |r: &Matrix3<T>| r[(1, 0)].angle(r[(0, 0)]);
    let d = angle(reference) - angle(rotation);
    let (pi, two_pi) = (T::pi(), T::two_pi());
    if d > pi {
        d - two_pi
    } else if d <= -pi {
        d + two_pi
    } else {
        d
    }
}

/// The rotation vector `log(R)` of a rotation matrix (`|log R| <= pi`); robust at 0 and `pi`.
pub fn so3_log<T: Real>(r: &Matrix3<T>) -> Vector3<T> {
    let half = T::c(0.5);
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * half;
    let c = ((r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - T::one()) * half)
        .larger(-T::one())
        .smaller(T::one());
    let s = w.norm_squared().root();
    let theta = s.angle(c);
    if c > -T::c(0.99) {
        // theta / sin(theta) -> 1 as theta -> 0.
        if s > T::EPSILON {
            w * (theta / s)
        } else {
            w
        }
    } else {
        // Near pi: the axis from the symmetric part, R + R' = 2 (cos t 1 + (1 - cos t) a a').
        let d = T::one() - c;
        let mut a = Vector3::new(
            ((r[(0, 0)] - c) / d).larger(T::zero()).root(),
            ((r[(1, 1)] - c) / d).larger(T::zero()).root(),
            ((r[(2, 2)] - c) / d).larger(T::zero()).root(),
        );
        // Signs relative to the largest component, from the off-diagonal terms.
        let k = if a[0] >= a[1] && a[0] >= a[2] {
            0
        } else if a[1] >= a[2] {
            1
        } else {
            2
        };
        let at = |i: usize, j: usize| r.get((i, j)).copied().unwrap_or(T::zero());
        for (i, ai) in a.iter_mut().enumerate() {
            if i != k && (at(i, k) + at(k, i)) < T::zero() {
                *ai = -*ai;
            }
        }
        // The sign of the whole axis from the skew part (sin theta a).
        if a.dot(&w) < T::zero() {
            a = -a;
        }
        let n = a.norm_squared().root();
        if n > T::zero() {
            a * (theta / n)
        } else {
            a
        }
    }
}

/// Adds the hard rows: the dynamics `M qdd - tau = -c` (rows `[M, -I]`) and the torque bounds
/// `|tau_i| <= tau_max_i` on variables `N..2N`.
pub fn add_dynamics<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &mut TaskStack<T, NX, NR, NH, NL>,
    m: &ModelState<T, N>,
    tau_max: &SVector<T, N>,
) -> Result<(), InputError> {
    let mut rows = SMatrix::<T, N, NX>::zeros();
    for i in 0..N {
        for j in 0..N {
            rows[(i, j)] = m.mass[(i, j)];
        }
        if let Some(v) = rows.get_mut((i, N + i)) {
            *v = -T::one();
        }
    }
    let rhs = -m.bias;
    ts.add_hard(&rows, &rhs, &rhs)?;
    for i in 0..N {
        ts.set_bounds(N + i, -tau_max[i], tau_max[i])?;
    }
    Ok(())
}

/// The rows of `task` at `(q, qd)`: adds them to the current level of `ts` with `weight`.
#[allow(clippy::too_many_arguments)] // one argument per input of the control law
pub fn add_task<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &mut TaskStack<T, NX, NR, NH, NL>,
    task: &Task<T, N>,
    m: &ModelState<T, N>,
    q: &SVector<T, N>,
    qd: &SVector<T, N>,
    reference: &TipReference<T>,
    weight: T,
) -> Result<(), InputError> {
    let target = |r: usize, e: T, g: &Gains<T>| tip_target(m, qd, reference, r, e, g);
    // The errors, computed by the tasks that use them (the SO(3) log is the dear one).
    let pos_err = || reference.position - m.tip_position;
    let rot_err = || so3_log(&(reference.rotation * m.tip_rotation.transpose()));
    match task {
        Task::Position { gains } => {
            let e = pos_err();
            let b = Vector3::from_fn(|i, _| target(i, e[i], gains));
            ts.add_task(&m.jacobian.fixed_rows::<3>(0), &b, weight)
        }
        Task::Orientation { gains } => {
            let e = rot_err();
            let b = Vector3::from_fn(|i, _| target(3 + i, e[i], gains));
            ts.add_task(&m.jacobian.fixed_rows::<3>(3), &b, weight)
        }
        Task::Pose {
            position,
            orientation,
        } => {
            let (ep, er) = (pos_err(), rot_err());
            let b = Vector6::from_fn(|i, _| {
                if i < 3 {
                    target(i, ep[i], position)
                } else {
                    target(i, er[i - 3], orientation)
                }
            });
            ts.add_task(&m.jacobian, &b, weight)
        }
        Task::Planar { xy, theta } => {
            let d = planar_angle_error(&reference.rotation, &m.tip_rotation);
            let mut a = SMatrix::<T, 3, N>::zeros();
            a.set_row(0, &m.jacobian.row(0));
            a.set_row(1, &m.jacobian.row(1));
            a.set_row(2, &m.jacobian.row(5));
            let e = pos_err();
            let b = Vector3::new(
                target(0, e[0], xy),
                target(1, e[1], xy),
                target(5, d, theta),
            );
            ts.add_task(&a, &b, weight)
        }
        Task::TipAxis { axis, gains } => add_tip_axis(ts, *axis, gains, m, qd, reference, weight),
        Task::Posture { reference, gains } => add_posture(ts, reference, gains, q, qd, weight),
        Task::JointLimit { joint, limit } => {
            let j = (*joint).min(N.saturating_sub(1));
            let (qj, qdj) = (q.get(j).copied(), qd.get(j).copied());
            let b = limit.target(qj.unwrap_or(T::zero()), qdj.unwrap_or(T::zero()));
            add_joint_acceleration::<T, N, NX, NR, NH, NL>(ts, j, b, weight)
        }
        Task::JointAcceleration {
            joint,
            acceleration,
        } => add_joint_acceleration::<T, N, NX, NR, NH, NL>(ts, *joint, *acceleration, weight),
    }
}

/// The PD target of tip row `r` (`vx .. wz`) with error `e`:
/// `a_ref,r + Kp e + Kd (v_ref,r - J_r qd) - (Jdot qd)_r`. The row's velocity `J_r qd` is
/// summed in joint order, the order of a matrix-vector product (nalgebra's `dot` pairs the
/// terms differently, which would change the last bit).
fn tip_target<T: Real, const N: usize>(
    m: &ModelState<T, N>,
    qd: &SVector<T, N>,
    reference: &TipReference<T>,
    r: usize,
    e: T,
    g: &Gains<T>,
) -> T {
    // Bounds-checked reads (`r` is a runtime row here): out of range reads zero, no panic.
    let jac = |j: usize| m.jacobian.get((r, j)).copied().unwrap_or(T::zero());
    let at = |v: &Vector6<T>| v.get(r).copied().unwrap_or(T::zero());
    let v = (qd.iter().enumerate()).fold(T::zero(), |s, (j, qdj)| s + jac(j) * *qdj);
    at(&reference.acceleration) + g.kp * e + g.kd * (at(&reference.velocity) - v) - at(&m.jdot_qd)
}

/// The row of [`Task::TipAxis`] (`axis` with `gains`), added to the current level of `ts`:
/// what [`add_task`] does for that task, callable directly where the task list is fixed (the
/// arm's controller), so that a firmware links only the tasks it uses.
#[allow(clippy::too_many_arguments)] // the task's fields and add_task's inputs
pub fn add_tip_axis<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &mut TaskStack<T, NX, NR, NH, NL>,
    axis: TipAxis,
    gains: &Gains<T>,
    m: &ModelState<T, N>,
    qd: &SVector<T, N>,
    reference: &TipReference<T>,
    weight: T,
) -> Result<(), InputError> {
    let r = axis.row();
    let e = match axis {
        TipAxis::PlanarAngle => planar_angle_error(&reference.rotation, &m.tip_rotation),
        _ => reference.position[r] - m.tip_position[r],
    };
    let b = nalgebra::Vector1::new(tip_target(m, qd, reference, r, e, gains));
    ts.add_task(&m.jacobian.fixed_rows::<1>(r), &b, weight)
}

/// The rows of [`Task::Posture`] (`q_ref`, `gains`): `qdd = Kp (q_ref - q) - Kd qd`.
pub fn add_posture<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &mut TaskStack<T, NX, NR, NH, NL>,
    q_ref: &SVector<T, N>,
    gains: &Gains<T>,
    q: &SVector<T, N>,
    qd: &SVector<T, N>,
    weight: T,
) -> Result<(), InputError> {
    let b = (q_ref - q) * gains.kp - qd * gains.kd;
    ts.add_task(&SMatrix::<T, N, N>::identity(), &b, weight)
}

/// The row of [`Task::JointAcceleration`]: `qdd_j = b` (joint `j` clamped to the last
/// joint; the controller refuses a joint beyond `N` at construction).
pub fn add_joint_acceleration<
    T: Real,
    const N: usize,
    const NX: usize,
    const NR: usize,
    const NH: usize,
    const NL: usize,
>(
    ts: &mut TaskStack<T, NX, NR, NH, NL>,
    joint: usize,
    b: T,
    weight: T,
) -> Result<(), InputError> {
    let mut a = SMatrix::<T, 1, N>::zeros();
    if let Some(x) = a.get_mut((0, joint.min(N.saturating_sub(1)))) {
        *x = T::one();
    }
    ts.add_task(&a, &nalgebra::Vector1::new(b), weight)
}
