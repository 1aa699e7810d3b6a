//! Robot models (model stage): what a controller and its tasks read from any robot, one
//! evaluation per control cycle.
//!
//! A model turns the state `(q, qd)` into the equations of motion `M(q) qdd + c(q, qd) = tau`
//! and the kinematics of one tip frame: its pose, its `6 x n` Jacobian and `Jdot qd`. The
//! rigid-body chain ([`crate::chain::Chain`], any fixed-base serial robot) and the benchmark's
//! planar arm ([`crate::arm4::Arm4`], embedded in 3-D) both implement [`RobotModel`].

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::arm4::{Arm4, ArmModel};
use crate::Real;

/// Everything a control cycle needs from the model at one state `(q, qd)`.
///
/// Velocities and accelerations of the tip are in root (world) coordinates, stacked linear
/// over angular: rows `vx, vy, vz, wx, wy, wz`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelState<T: Real, const N: usize> {
    /// Joint-space inertia matrix `M(q)` (symmetric positive definite for a physical robot).
    pub mass: SMatrix<T, N, N>,
    /// Bias forces `c(q, qd)`: gravity, Coriolis and centrifugal, `tau` at `qdd = 0`.
    pub bias: SVector<T, N>,
    /// Tip position (its frame's origin) in root coordinates.
    pub tip_position: Vector3<T>,
    /// Tip orientation: columns are the tip frame's axes in root coordinates.
    pub tip_rotation: Matrix3<T>,
    /// Tip Jacobian: `[v; w] = J qd`, `v` the velocity of the tip origin and `w` the angular
    /// velocity, both in root coordinates.
    pub jacobian: SMatrix<T, 6, N>,
    /// `Jdot qd`: the tip origin's classical acceleration and the tip's angular acceleration at
    /// `qdd = 0` (root coordinates).
    pub jdot_qd: Vector6<T>,
}

impl<T: Real, const N: usize> ModelState<T, N> {
    /// Inverse dynamics at this state: `tau = M qdd + c`.
    pub fn inverse_dynamics(&self, qdd: &SVector<T, N>) -> SVector<T, N> {
        self.mass * qdd + self.bias
    }

    /// Forward dynamics at this state, `qdd = M^-1 (tau - c)` by a Cholesky factorisation;
    /// `None` (never a panic) when `M` is not numerically positive definite or a value is not
    /// finite.
    pub fn forward_dynamics(&self, tau: &SVector<T, N>) -> Option<SVector<T, N>> {
        solve_dynamics(&self.mass, &self.bias, tau)
    }
}

/// `qdd = M^-1 (tau - c)` by a Cholesky factorisation; `None` when `M` is not numerically
/// positive definite or a value is not finite.
pub(crate) fn solve_dynamics<T: Real, const N: usize>(
    mass: &SMatrix<T, N, N>,
    bias: &SVector<T, N>,
    tau: &SVector<T, N>,
) -> Option<SVector<T, N>> {
    let rhs = tau - bias;
    if !rhs.iter().chain(mass.iter()).all(|v| v.finite()) {
        return None;
    }
    let qdd = mass.cholesky()?.solve(&rhs);
    qdd.iter().all(|v| v.finite()).then_some(qdd)
}

/// A robot model with `N` joints: the one interface the controller and the tasks use.
pub trait RobotModel<T: Real, const N: usize> {
    /// Evaluates the dynamics and the tip's kinematics at `(q, qd)` in one pass. Non-finite
    /// inputs give non-finite outputs, never a panic.
    fn evaluate(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> ModelState<T, N>;
}

/// The planar arm in the vertical `x-y` plane of root coordinates: joints about `z`, the tip
/// the TCP at the end of link 4 with its frame turned by `theta = phi_4` about `z`. The
/// Jacobian's rows `vx, vy, wz` are [`Arm4::jacobian`]'s rows `x, y, theta`; `vz, wx, wy` are
/// zero.
impl<T: Real> RobotModel<T, 4> for Arm4<T> {
    fn evaluate(&self, q: &SVector<T, 4>, qd: &SVector<T, 4>) -> ModelState<T, 4> {
        ModelState::from(&self.model(q, qd))
    }
}

/// The arm's planar model embedded in 3-D (see the [`RobotModel`] impl of [`Arm4`]).
impl<T: Real> From<&ArmModel<T>> for ModelState<T, 4> {
    fn from(m: &ArmModel<T>) -> Self {
        let (s, c) = m.tcp_sin_cos;
        // Rows x, y, theta go to vx, vy, wz (written out: constant indices, no bounds checks).
        let mut jacobian = SMatrix::<T, 6, 4>::zeros();
        jacobian.set_row(0, &m.jacobian.row(0));
        jacobian.set_row(1, &m.jacobian.row(1));
        jacobian.set_row(5, &m.jacobian.row(2));
        let (jd, o) = (&m.jdot_qd, T::zero());
        let jdot_qd = Vector6::new(jd[0], jd[1], o, o, o, jd[2]);
        ModelState {
            mass: m.mass,
            bias: m.bias,
            tip_position: Vector3::new(m.tcp[0], m.tcp[1], T::zero()),
            tip_rotation: planar_rotation(s, c),
            jacobian,
            jdot_qd,
        }
    }
}

/// The rotation by the angle with sine `s` and cosine `c` about `z`.
pub fn planar_rotation<T: Real>(s: T, c: T) -> Matrix3<T> {
    let (o, l) = (T::zero(), T::one());
    Matrix3::new(c, -s, o, s, c, o, o, o, l)
}
