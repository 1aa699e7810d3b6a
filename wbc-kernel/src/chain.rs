//! Rigid-body model of a fixed-base serial chain (model stage): kinematics, Jacobian, mass
//! matrix and bias forces of any robot with `N` revolute or prismatic joints.
//!
//! # The description
//!
//! Joint `i` connects body `i - 1` (the root for `i = 0`) to body `i`. Its [`Frame`] `origin`
//! places the joint frame in the parent body's frame (as a URDF `<origin>`); the joint turns
//! about, or slides along, its unit `axis` given in the joint frame, and body `i`'s frame is the
//! joint frame after that motion. Each [`Body`] has a mass, a centre of mass and a rotational
//! inertia about the centre of mass, both in the body's frame. The tip frame is a fixed
//! [`Frame`] on the last body; gravity is a vector in root coordinates.
//!
//! # The algorithms (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, chs. 2-6)
//!
//! Spatial vectors in root coordinates, about the root's origin (the "spatial in world"
//! form): motions `(w, v)` (angular velocity, velocity of the body-fixed point at the root's
//! origin) and forces `(n, f)` (moment about the root's origin, force). A body's spatial
//! inertia is kept as `(m, h = m c, I_o)` (mass, first moment, rotational inertia about the
//! origin), ten numbers instead of a `6 x 6` matrix. The forward pass places every body and
//! turns its inertia and its joint's motion subspace `S_i` into root coordinates once; after
//! that the recursions need no coordinate transforms between bodies (a child's velocity is its
//! parent's plus `S_i qd_i`, a child's force adds to its parent's as it is), which is what
//! makes this form cheaper than body coordinates for a serial chain whose every quantity is
//! wanted at once.
//!
//! * `M(q)`: composite-rigid-body algorithm, the composite inertias summed from the tip down,
//!   `M_ij = S_j' (I^c_i S_i)` for `j <= i` (`O(n^2)` dot products).
//! * `c(q, qd)`: recursive Newton-Euler with `qdd = 0`, gravity as a base acceleration
//!   `-g` (`O(n)`): `v_i = v_{i-1} + S_i qd_i`, `a_i = a_{i-1} + S_i qdd_i + v_i x S_i qd_i`,
//!   `f_i = I_i a_i + v_i x* I_i v_i`, `tau_i = S_i' sum_{k >= i} f_k`.
//! * Tip pose, Jacobian (`S_i` moved to the tip point) and `Jdot qd` (the last body's
//!   acceleration of the same recursion without gravity, at the tip point) (`O(n)`).
//!
//! Nothing allocates; every loop runs over the compile-time `N`; nothing indexes past it.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::model::{ModelState, RobotModel};
use crate::Real;

/// A rigid transform: `rotation` (row-major; its columns are the frame's axes in the parent's
/// coordinates) and `translation` (the frame's origin in the parent's coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame<T> {
    /// Rotation matrix, row-major.
    pub rotation: [[T; 3]; 3],
    /// Origin of the frame in the parent's coordinates.
    pub translation: [T; 3],
}

impl<T: Real> Frame<T> {
    /// The identity transform.
    pub fn identity() -> Self {
        let (o, z) = (T::one(), T::zero());
        Self {
            rotation: [[o, z, z], [z, o, z], [z, z, o]],
            translation: [z; 3],
        }
    }

    /// A URDF `<origin xyz rpy>`: `rotation = Rz(yaw) Ry(pitch) Rx(roll)` (fixed axes x, y, z).
    pub fn from_xyz_rpy(xyz: [T; 3], rpy: [T; 3]) -> Self {
        let (sr, cr) = rpy[0].sincos();
        let (sp, cp) = rpy[1].sincos();
        let (sy, cy) = rpy[2].sincos();
        Self {
            rotation: [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ],
            translation: xyz,
        }
    }

    fn matrix(&self) -> Matrix3<T> {
        let r = &self.rotation;
        Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }

    fn vector(&self) -> Vector3<T> {
        Vector3::from(self.translation)
    }
}

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis.
    Revolute,
    /// Translation by `q` (m) along the axis.
    Prismatic,
}

/// One joint: its kind, where it sits on the parent body, and its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint<T> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame in the parent body's frame (at `q = 0`).
    pub origin: Frame<T>,
    /// The axis in the joint frame; normalised by [`Chain::new`] (must not be zero).
    pub axis: [T; 3],
}

/// The rigid body a joint moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body<T> {
    /// Mass \[kg\], `>= 0`.
    pub mass: T,
    /// Centre of mass in the body's frame \[m\].
    pub com: [T; 3],
    /// Rotational inertia about the centre of mass in the body's axes \[kg m^2\], as URDF
    /// gives it: `[ixx, iyy, izz, ixy, ixz, iyz]`.
    pub inertia: [T; 6],
}

/// What [`Chain::new`] refused, and where.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ChainError {
    /// Joint `i`'s origin or axis holds a non-finite value, or its axis is zero.
    Joint(usize),
    /// Joint `i`'s origin rotation is not a rotation (`|R'R - I| > rotation_tol` or
    /// `det R < 0`).
    JointRotation(usize),
    /// Body `i`'s mass is negative, or a value is not finite, or a principal moment of its
    /// inertia is negative (a diagonal entry `< 0` or a `2 x 2` / `3 x 3` minor `< 0`, within
    /// `rotation_tol` relative to the trace).
    Body(usize),
    /// The tip frame holds a non-finite value or a non-rotation.
    Tip,
    /// The gravity vector is not finite.
    Gravity,
}

/// Tolerances of the model layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSettings<T> {
    /// How far a given rotation matrix may be from orthonormal (max-abs entry of `R'R - I`),
    /// and how negative an inertia's minor may be relative to its trace: files give rotations
    /// and inertias rounded to a few digits. Default `1e-6` (f64 and f32: six digits, as URDF
    /// files print them, and ten f32 ulps).
    pub rotation_tol: T,
}

impl<T: Real> Default for ModelSettings<T> {
    fn default() -> Self {
        Self {
            rotation_tol: T::c(1e-6),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct JointData<T: Real> {
    kind: JointKind,
    rot: Matrix3<T>,
    trans: Vector3<T>,
    axis: Vector3<T>,
}

/// Spatial inertia `(m, h = m c, I_o)` about a frame's origin.
#[derive(Clone, Copy, Debug)]
struct Inertia<T: Real> {
    m: T,
    h: Vector3<T>,
    io: Matrix3<T>,
}

/// A spatial motion `(w, v)` or force `(n, f)`.
#[derive(Clone, Copy, Debug)]
struct Sv<T: Real> {
    a: Vector3<T>,
    l: Vector3<T>,
}

impl<T: Real> Sv<T> {
    fn zero() -> Self {
        Self {
            a: Vector3::zeros(),
            l: Vector3::zeros(),
        }
    }
    fn add(&self, o: &Self) -> Self {
        Self {
            a: self.a + o.a,
            l: self.l + o.l,
        }
    }
    fn dot(&self, o: &Self) -> T {
        self.a.dot(&o.a) + self.l.dot(&o.l)
    }
    /// Motion cross motion: `(w, v) x (w2, v2) = (w x w2, w x v2 + v x w2)`.
    fn cross_motion(&self, o: &Self) -> Self {
        Self {
            a: self.a.cross(&o.a),
            l: self.a.cross(&o.l) + self.l.cross(&o.a),
        }
    }
    /// Motion cross force: `(w, v) x* (n, f) = (w x n + v x f, w x f)`.
    fn cross_force(&self, f: &Self) -> Self {
        Self {
            a: self.a.cross(&f.a) + self.l.cross(&f.l),
            l: self.a.cross(&f.l),
        }
    }
}

/// Parent-to-child transform `(E, r)`: `E` rotates parent to child coordinates, `r` is the
/// child's origin in parent coordinates.
#[derive(Clone, Copy, Debug)]
struct Xform<T: Real> {
    e: Matrix3<T>,
    r: Vector3<T>,
}

impl<T: Real> Xform<T> {
    /// An inertia from child to parent coordinates.
    fn inertia_to_parent(&self, i: &Inertia<T>) -> Inertia<T> {
        // I_o' = E' I_o E - [r]x [E'h]x - [h']x [r]x with h' = E'h + m r; for skew matrices
        // [a]x [b]x = b a' - (a . b) 1, so the two products are outer products.
        let eh = self.e.tr_mul(&i.h);
        let h = eh + self.r * i.m;
        let r = self.r;
        let d = r.dot(&eh) + h.dot(&r);
        let mut io = self.e.tr_mul(&(i.io * self.e)) - eh * r.transpose() - r * h.transpose();
        for k in 0..3 {
            io[(k, k)] += d;
        }
        Inertia { m: i.m, h, io }
    }
}

impl<T: Real> Inertia<T> {
    /// `I (w, v) = (I_o w + h x v, m v - h x w)`.
    fn apply(&self, m: &Sv<T>) -> Sv<T> {
        Sv {
            a: self.io * m.a + self.h.cross(&m.l),
            l: m.l * self.m - self.h.cross(&m.a),
        }
    }
    fn add(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h + o.h,
            io: self.io + o.io,
        }
    }
}

/// A fixed-base serial chain of `N` joints and bodies with a tip frame: the rigid-body model
/// of any such robot. Built by [`Chain::new`], which checks the description; evaluated by
/// [`RobotModel::evaluate`] or the single quantities.
#[derive(Clone, Copy, Debug)]
pub struct Chain<T: Real, const N: usize> {
    joints: [JointData<T>; N],
    bodies: [Inertia<T>; N],
    tip_rot: Matrix3<T>,
    tip_trans: Vector3<T>,
    gravity: Vector3<T>,
}

/// The chain at one `q` in root coordinates: poses, joint motion subspaces, body inertias.
#[derive(Clone, Copy, Debug)]
struct World<T: Real, const N: usize> {
    poses: Poses<T, N>,
    s: [Sv<T>; N],
    inertia: [Inertia<T>; N],
}

/// Poses of every body and of the tip in root coordinates, from [`Chain::forward_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Poses<T: Real, const N: usize> {
    /// Body `i`'s orientation (columns: its axes in root coordinates).
    pub rotation: [Matrix3<T>; N],
    /// Body `i`'s origin in root coordinates (a point on joint `i`'s axis).
    pub position: [Vector3<T>; N],
    /// The tip frame's orientation.
    pub tip_rotation: Matrix3<T>,
    /// The tip frame's origin.
    pub tip_position: Vector3<T>,
}

fn rotation_ok<T: Real>(r: &Matrix3<T>, tol: T) -> bool {
    let d = r.transpose() * r - Matrix3::identity();
    r.iter().all(|v| v.finite()) && d.iter().all(|v| v.abs() <= tol) && r.determinant() > T::zero()
}

fn frame_finite<T: Real>(f: &Frame<T>) -> bool {
    f.rotation
        .iter()
        .flatten()
        .chain(&f.translation)
        .all(|v| v.finite())
}

impl<T: Real, const N: usize> Chain<T, N> {
    /// Checks and stores a chain description: joints root to tip, the body each moves, the
    /// tip frame on the last body and gravity in root coordinates (e.g. `[0, 0, -9.81]`).
    /// Axes are normalised; everything else is taken as given. Refused (naming the element):
    /// a non-finite value, a zero axis, a rotation that is not one, a negative mass or
    /// principal moment. `N = 0` is allowed (no joints: the tip is fixed).
    pub fn new(
        joints: &[Joint<T>; N],
        bodies: &[Body<T>; N],
        tip: &Frame<T>,
        gravity: [T; 3],
        settings: &ModelSettings<T>,
    ) -> Result<Self, ChainError> {
        let tol = settings.rotation_tol;
        let mut jd = [JointData {
            kind: JointKind::Revolute,
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
            axis: Vector3::z(),
        }; N];
        for (i, (j, d)) in joints.iter().zip(jd.iter_mut()).enumerate() {
            let axis = Vector3::from(j.axis);
            let n = axis.norm();
            if !frame_finite(&j.origin) || !axis.iter().all(|v| v.finite()) || !(n > T::zero()) {
                return Err(ChainError::Joint(i));
            }
            let rot = j.origin.matrix();
            if !rotation_ok(&rot, tol) {
                return Err(ChainError::JointRotation(i));
            }
            *d = JointData {
                kind: j.kind,
                rot,
                trans: j.origin.vector(),
                axis: axis / n,
            };
        }
        let mut bd = [Inertia {
            m: T::zero(),
            h: Vector3::zeros(),
            io: Matrix3::zeros(),
        }; N];
        for (i, (b, d)) in bodies.iter().zip(bd.iter_mut()).enumerate() {
            let [ixx, iyy, izz, ixy, ixz, iyz] = b.inertia;
            let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            let c = Vector3::from(b.com);
            let finite = b.mass.finite()
                && c.iter().all(|v| v.finite())
                && b.inertia.iter().all(|v| v.finite());
            let scale = (ixx.abs() + iyy.abs() + izz.abs()) * tol;
            let m2 = ixx * iyy - ixy * ixy;
            let psd = [ixx, iyy, izz].iter().all(|&v| v >= -scale)
                && m2 >= -scale * scale.larger(ixx.abs() + iyy.abs())
                && ic.determinant() >= -scale * (ixx * iyy + iyy * izz + ixx * izz).abs();
            if !finite || !(b.mass >= T::zero()) || !psd {
                return Err(ChainError::Body(i));
            }
            // About the frame's origin: I_o = I_c + m (|c|^2 1 - c c') = I_c - m [c]x [c]x.
            let cx = c.cross_matrix();
            *d = Inertia {
                m: b.mass,
                h: c * b.mass,
                io: ic - cx * cx * b.mass,
            };
        }
        let tip_rot = tip.matrix();
        if !frame_finite(tip) || !rotation_ok(&tip_rot, tol) {
            return Err(ChainError::Tip);
        }
        let gravity = Vector3::from(gravity);
        if !gravity.iter().all(|v| v.finite()) {
            return Err(ChainError::Gravity);
        }
        Ok(Self {
            joints: jd,
            bodies: bd,
            tip_rot,
            tip_trans: tip.vector(),
            gravity,
        })
    }

    /// The kind of each joint, root to tip.
    pub fn joint_kinds(&self) -> [JointKind; N] {
        self.joints.map(|j| j.kind)
    }

    /// Gravity in root coordinates.
    pub fn gravity(&self) -> Vector3<T> {
        self.gravity
    }

    /// Body `i`'s frame in its parent's: rotation (columns: child axes in parent coordinates)
    /// and origin, at joint position `qi`.
    fn local(j: &JointData<T>, qi: T) -> (Matrix3<T>, Vector3<T>) {
        match j.kind {
            JointKind::Revolute => {
                // Rodrigues for a unit axis: R(a, q) = c 1 + s [a]x + (1 - c) a a'.
                let (s, c) = qi.sincos();
                let a = j.axis;
                let mut r = a * (a.transpose() * (T::one() - c)) + a.cross_matrix() * s;
                for k in 0..3 {
                    r[(k, k)] += c;
                }
                (j.rot * r, j.trans)
            }
            JointKind::Prismatic => (j.rot, j.trans + j.rot * (j.axis * qi)),
        }
    }

    /// The forward pass: every body's pose, and its joint's motion subspace and its spatial
    /// inertia in root coordinates (about the root's origin).
    fn world(&self, q: &SVector<T, N>) -> World<T, N> {
        let mut w = World {
            poses: Poses {
                rotation: [Matrix3::identity(); N],
                position: [Vector3::zeros(); N],
                tip_rotation: Matrix3::identity(),
                tip_position: Vector3::zeros(),
            },
            s: [Sv::zero(); N],
            inertia: self.bodies,
        };
        let (mut rw, mut pw) = (Matrix3::<T>::identity(), Vector3::<T>::zeros());
        for i in 0..N {
            let j = &self.joints[i];
            let (r, p) = Self::local(j, q[i]);
            pw += rw * p;
            rw *= r;
            w.poses.rotation[i] = rw;
            w.poses.position[i] = pw;
            // The axis in root coordinates; a revolute joint's motion at the root's origin is
            // `(z, p x z)` (the velocity there of a rotation about the line through p).
            let z = rw * j.axis;
            w.s[i] = match j.kind {
                JointKind::Revolute => Sv {
                    a: z,
                    l: pw.cross(&z),
                },
                JointKind::Prismatic => Sv {
                    a: Vector3::zeros(),
                    l: z,
                },
            };
            w.inertia[i] = Xform {
                e: rw.transpose(),
                r: pw,
            }
            .inertia_to_parent(&self.bodies[i]);
        }
        w.poses.tip_position = pw + rw * self.tip_trans;
        w.poses.tip_rotation = rw * self.tip_rot;
        w
    }

    /// World poses of every body and of the tip at `q`.
    pub fn forward_kinematics(&self, q: &SVector<T, N>) -> Poses<T, N> {
        self.world(q).poses
    }

    /// Joint torques `tau = M(q) qdd + c(q, qd)` by recursive Newton-Euler (gravity included).
    pub fn inverse_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> SVector<T, N> {
        self.rnea(&self.world(q), qd, qdd, true).0
    }

    /// Recursive Newton-Euler in root coordinates: the torques, and the last body's velocity
    /// and acceleration (the latter with gravity as a base acceleration when `gravity`).
    fn rnea(
        &self,
        w: &World<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
        gravity: bool,
    ) -> (SVector<T, N>, Sv<T>, Sv<T>) {
        let mut f = [Sv::zero(); N];
        let mut v = Sv::zero();
        let mut a = Sv {
            a: Vector3::zeros(),
            l: if gravity {
                -self.gravity
            } else {
                Vector3::zeros()
            },
        };
        for i in 0..N {
            let s = &w.s[i];
            let vj = Sv {
                a: s.a * qd[i],
                l: s.l * qd[i],
            };
            v = v.add(&vj);
            a = a
                .add(&Sv {
                    a: s.a * qdd[i],
                    l: s.l * qdd[i],
                })
                .add(&v.cross_motion(&vj));
            let inertia = &w.inertia[i];
            f[i] = inertia.apply(&a).add(&v.cross_force(&inertia.apply(&v)));
        }
        let mut tau = SVector::<T, N>::zeros();
        let mut acc = Sv::zero();
        for i in (0..N).rev() {
            acc = acc.add(&f[i]);
            tau[i] = w.s[i].dot(&acc);
        }
        (tau, v, a)
    }

    /// The joint-space inertia matrix by the composite-rigid-body algorithm.
    fn crba(&self, w: &World<T, N>) -> SMatrix<T, N, N> {
        let mut m = SMatrix::<T, N, N>::zeros();
        let mut ic: Option<Inertia<T>> = None;
        for i in (0..N).rev() {
            let c = match ic {
                Some(c) => c.add(&w.inertia[i]),
                None => w.inertia[i],
            };
            let f = c.apply(&w.s[i]);
            for j in 0..=i {
                let mij = w.s[j].dot(&f);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
            ic = Some(c);
        }
        m
    }

    /// The joint-space inertia matrix `M(q)`.
    pub fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        self.crba(&self.world(q))
    }

    /// The bias forces `c(q, qd)` (gravity, Coriolis, centrifugal).
    pub fn bias(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.inverse_dynamics(q, qd, &SVector::zeros())
    }

    /// Forward dynamics `qdd = M(q)^-1 (tau - c(q, qd))`; `None` when `M` is not numerically
    /// positive definite (e.g. massless bodies) or a value is not finite.
    pub fn forward_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Option<SVector<T, N>> {
        // M and c from one forward pass.
        let w = self.world(q);
        let bias = self.rnea(&w, qd, &SVector::zeros(), true).0;
        crate::model::solve_dynamics(&self.crba(&w), &bias, tau)
    }
}

impl<T: Real, const N: usize> RobotModel<T, N> for Chain<T, N> {
    fn evaluate(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> ModelState<T, N> {
        let w = self.world(q);
        let (bias, vl, al) = self.rnea(&w, qd, &SVector::zeros(), true);
        let mass = self.crba(&w);
        let pt = w.poses.tip_position;
        // Column i: joint i's motion at the tip point, `(v + w x p_t, w)`.
        let mut jacobian = SMatrix::<T, 6, N>::zeros();
        for (i, s) in w.s.iter().enumerate() {
            let lin = s.l + s.a.cross(&pt);
            jacobian.set_column(
                i,
                &Vector6::new(lin[0], lin[1], lin[2], s.a[0], s.a[1], s.a[2]),
            );
        }
        // Jdot qd: the last body's acceleration at qdd = 0 without gravity (the recursion's
        // minus its base acceleration -g, which every body's linear part carries unchanged in
        // root coordinates), at the tip point: a = a_O + w' x p + w x (v_O + w x p).
        let jdot_qd = if N > 0 {
            let wv = vl.a;
            let lin = al.l + self.gravity;
            let acc = lin + al.a.cross(&pt) + wv.cross(&(vl.l + wv.cross(&pt)));
            let dw = al.a;
            Vector6::new(acc[0], acc[1], acc[2], dw[0], dw[1], dw[2])
        } else {
            Vector6::zeros()
        };
        ModelState {
            mass,
            bias,
            tip_position: pt,
            tip_rotation: w.poses.tip_rotation,
            jacobian,
            jdot_qd,
        }
    }
}
