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

use crate::arm4_control::{Gains, JointLimit};
use crate::model::ModelState;
use crate::qp::InputError;
use crate::tasks::TaskStack;
use crate::Real;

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
    let s = w.norm();
    let theta = s.atan2(c);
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
            ((r[(0, 0)] - c) / d).larger(T::zero()).sqrt(),
            ((r[(1, 1)] - c) / d).larger(T::zero()).sqrt(),
            ((r[(2, 2)] - c) / d).larger(T::zero()).sqrt(),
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
        let n = a.norm();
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
    // The PD target of tip row `r` with error `e` (the row's velocity `J_r qd` only for the
    // rows a task uses).
    let target = |r: usize, e: T, g: &Gains<T>| {
        let v = m.jacobian.row(r).transpose().dot(qd);
        reference.acceleration[r] + g.kp * e + g.kd * (reference.velocity[r] - v) - m.jdot_qd[r]
    };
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
            let angle = |r: &Matrix3<T>| r[(1, 0)].atan2(r[(0, 0)]);
            // The angle error wrapped into (-pi, pi].
            let d = angle(&reference.rotation) - angle(&m.tip_rotation);
            let pi = T::pi();
            let two_pi = T::two_pi();
            let d = if d > pi {
                d - two_pi
            } else if d <= -pi {
                d + two_pi
            } else {
                d
            };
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
        Task::Posture { reference, gains } => {
            let b = (reference - q) * gains.kp - qd * gains.kd;
            ts.add_task(&SMatrix::<T, N, N>::identity(), &b, weight)
        }
        Task::JointLimit { joint, limit } => {
            let j = (*joint).min(N.saturating_sub(1));
            let mut a = SMatrix::<T, 1, N>::zeros();
            if let Some(x) = a.get_mut((0, j)) {
                *x = T::one();
            }
            let (qj, qdj) = (q.get(j).copied(), qd.get(j).copied());
            let b = limit.target(qj.unwrap_or(T::zero()), qdj.unwrap_or(T::zero()));
            ts.add_task(&a, &nalgebra::Vector1::new(b), weight)
        }
    }
}
