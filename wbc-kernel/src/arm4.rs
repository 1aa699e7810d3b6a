//! The 4-DoF planar arm of the benchmark scenario (`docs/arm4-scenario.md`, "Model"; Li et
//! al. 2023, Sect. 4).
//!
//! A planar 4R chain in the vertical x-y plane with revolute joints about z. The joint angles
//! `q` are *relative*; the absolute link angles and their rates are
//!
//! ```text
//! phi_k    = q_1 + .. + q_k,        w_k = phidot_k = qd_1 + .. + qd_k      (k = 1..4)
//! ```
//!
//! `q = 0` puts every link along +x, the base is at the origin, gravity is `g` along -y.
//! Link `k` has length `l_k`, mass `m_k` with its centre of mass (COM) at the link midpoint, and
//! rotational inertia `izz_k` about its COM. There is no friction and no motor inertia.
//!
//! Everything is evaluated in closed form from the four pairs `(sin phi_k, cos phi_k)`, each
//! computed once ([`Arm4::model`] evaluates all quantities in one pass). The cost of a full
//! [`Arm4::model`] call is 4 `sin_cos` plus roughly 250 flops, with no temporaries larger than
//! 4x4; [`Arm4::forward_dynamics`] adds a 4x4 `L D L'` Cholesky solve (about 70 flops and
//! 4 divisions, no square roots).
//!
//! # How the dynamics are reduced to closed-form sums
//!
//! The COM of link `k` is `p_k = sum_{i<k} l_i e_i + (l_k/2) e_k`, `e_i = (cos phi_i, sin phi_i)`.
//! Write `r_{k,i} = l_i` for `i < k` and `r_{k,k} = l_k / 2`, and `n_i = (-sin phi_i, cos phi_i)`.
//! With respect to the absolute angles, the COM Jacobian of link `k` has columns `r_{k,i} n_i`
//! (`i <= k`), and `d phi / d q = L`, the lower-triangular matrix of ones, so `Jv_k = Jphi_k L`.
//! Since `n_i . n_j = cos(phi_i - phi_j)` and `n_i . e_j = -sin(phi_i - phi_j)`,
//!
//! ```text
//! M   = L' Mphi L + Mw,   Mphi_ij = A_ij cos(phi_i - phi_j),   Mw_ij = sum_{k >= max(i,j)} izz_k
//! c   = L' cphi,          cphi_i  = sum_j A_ij sin(phi_i - phi_j) w_j^2 + g B_i cos phi_i
//! ```
//!
//! with the parameter-only constants (`mt_i = sum_{k>i} m_k`, the mass beyond link `i`)
//!
//! ```text
//! B_i  = l_i (m_i / 2 + mt_i)      (mass moment of links i..4 about joint i, along link i)
//! A_ii = l_i^2 (m_i / 4 + mt_i),   A_ij = l_i B_j  for i < j  (A symmetric)
//! ```
//!
//! `L' X L` and `L' x` are suffix sums: `(L' X L)_{ab} = sum_{i>=a, j>=b} X_ij`.

use nalgebra::{Matrix3x4, Matrix4, Vector3, Vector4};

use crate::Real;

/// Converts degrees to radians: `deg * pi / 180`.
///
/// The factor `pi / 180` is rounded once to `T`, so this is one multiplication.
#[inline]
pub fn deg2rad<T: Real>(deg: T) -> T {
    deg * T::c(core::f64::consts::PI / 180.0)
}

/// Parameters of the planar 4R arm.
///
/// All four links are modelled as rigid bodies with the COM at the midpoint of the link;
/// `izz_k` is the rotational inertia of link `k` about its COM (about z). Gravity has magnitude
/// `g` and points along -y.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Arm4<T> {
    /// Link lengths `l_k` \[m\].
    pub l: [T; 4],
    /// Link masses `m_k` \[kg\].
    pub m: [T; 4],
    /// Link rotational inertias `izz_k` about the COM \[kg m^2\].
    pub izz: [T; 4],
    /// Gravitational acceleration `g` \[m/s^2\], acting along -y.
    pub g: T,
}

/// Kinematics and dynamics of the arm at one state `(q, qd)`, as returned by [`Arm4::model`].
///
/// The task-space coordinates are `(x, y, theta)` of the tool centre point (TCP), the end of
/// link 4, with `theta = phi_4`. The equations of motion are `M(q) qdd + c(q, qd) = tau`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmModel<T> {
    /// TCP pose `(x, y, theta)`: `x = sum l_k cos phi_k`, `y = sum l_k sin phi_k`, `theta = phi_4`.
    pub tcp: Vector3<T>,
    /// `(sin theta, cos theta)`: the TCP frame's rotation about `z` (computed once for the
    /// kinematics, kept for the model embedded in 3-D, [`crate::model::ModelState`]).
    pub tcp_sin_cos: (T, T),
    /// TCP Jacobian `d(x, y, theta) / dq` (rows x, y, theta):
    /// column `j` is `(-sum_{i>=j} l_i sin phi_i, sum_{i>=j} l_i cos phi_i, 1)`.
    pub jacobian: Matrix3x4<T>,
    /// `Jdot qd` (rows x, y, theta): `(-sum l_k cos(phi_k) w_k^2, -sum l_k sin(phi_k) w_k^2, 0)`.
    pub jdot_qd: Vector3<T>,
    /// Joint-space inertia matrix `M = sum_k (m_k Jv_k' Jv_k + izz_k Jw_k' Jw_k)`, `Jv_k` the COM
    /// Jacobian of link `k`, `Jw_k = [1 .. 1 (k ones), 0 ..]`. Exactly symmetric (the upper
    /// triangle is mirrored).
    pub mass: Matrix4<T>,
    /// Bias forces `c(q, qd) = sum_k m_k Jv_k' (Jvdot_k qd + [0; g])`: Coriolis, centrifugal and
    /// gravity torques.
    pub bias: Vector4<T>,
}

impl<T: Real> ArmModel<T> {
    /// Inverse dynamics at this state: `tau = M qdd + c`.
    #[inline]
    pub fn inverse_dynamics(&self, qdd: &Vector4<T>) -> Vector4<T> {
        self.mass * qdd + self.bias
    }

    /// Forward dynamics at this state: `qdd = M^-1 (tau - c)` by a 4x4 `L D L'` Cholesky
    /// factorisation.
    ///
    /// Returns `None` (never panics) when `tau`, `M` or `c` hold a non-finite value, when `M` is
    /// not numerically positive definite (an `L D L'` pivot `d_j <= eps * M_jj`), or when the
    /// result is not finite.
    #[inline]
    pub fn forward_dynamics(&self, tau: &Vector4<T>) -> Option<Vector4<T>> {
        let rhs = tau - self.bias;
        cholesky_solve4(&self.mass, &rhs)
    }
}

impl<T: Real> Arm4<T> {
    /// The scenario's arm: `l = [0.5, 0.5, 0.5, 0.2]` m, `m = [1, 1, 1, 0.4]` kg, COM at the link
    /// midpoints, `izz_k = m_k l_k^2 / 12` (uniform slender rods), `g = 9.81` m/s^2 along -y.
    ///
    /// Each parameter is evaluated in `f64` and rounded once to `T`.
    #[inline]
    pub fn paper() -> Self {
        // Literal f64 expressions are constant-folded: no soft-float f64 code is emitted on a
        // single-precision FPU (Cortex-M4F).
        let c = T::c;
        Arm4 {
            l: [c(0.5), c(0.5), c(0.5), c(0.2)],
            m: [c(1.0), c(1.0), c(1.0), c(0.4)],
            izz: [
                c(1.0 * 0.5 * 0.5 / 12.0),
                c(1.0 * 0.5 * 0.5 / 12.0),
                c(1.0 * 0.5 * 0.5 / 12.0),
                c(0.4 * 0.2 * 0.2 / 12.0),
            ],
            g: c(9.81),
        }
    }

    /// An arm of uniform slender rods: COM at the midpoints and `izz_k = m_k l_k^2 / 12`.
    pub fn from_rods(l: [T; 4], m: [T; 4], g: T) -> Self {
        let twelfth = T::c(1.0 / 12.0);
        let izz = [
            m[0] * l[0] * l[0] * twelfth,
            m[1] * l[1] * l[1] * twelfth,
            m[2] * l[2] * l[2] * twelfth,
            m[3] * l[3] * l[3] * twelfth,
        ];
        Arm4 { l, m, izz, g }
    }

    /// The same parameters converted to another scalar type (through `f64`, so `f64 -> f32`
    /// rounds each parameter once).
    pub fn cast<U: Real>(&self) -> Arm4<U> {
        let cv = |a: [T; 4]| a.map(|v| U::c(v.to_f64()));
        Arm4 {
            l: cv(self.l),
            m: cv(self.m),
            izz: cv(self.izz),
            g: U::c(self.g.to_f64()),
        }
    }

    /// Kinematics and dynamics at `(q, qd)` in one pass: TCP pose, TCP Jacobian, `Jdot qd`,
    /// `M(q)` and `c(q, qd)` (see [`ArmModel`] for the formulas). The sine and cosine of each
    /// absolute angle `phi_k` are computed once and shared by every quantity.
    ///
    /// Non-finite inputs propagate to non-finite outputs; nothing panics.
    pub fn model(&self, q: &Vector4<T>, qd: &Vector4<T>) -> ArmModel<T> {
        let t = Trig::new(q);
        let w = prefix_sums(qd);
        let k = self.consts();
        ArmModel {
            tcp: self.tcp_from(&t),
            tcp_sin_cos: (t.s[3], t.c[3]),
            jacobian: self.jacobian_from(&t),
            jdot_qd: self.jdot_qd_from(&t, &w),
            mass: self.mass_from(&t, &k),
            bias: self.bias_from(&t, &w, &k),
        }
    }

    /// TCP pose `(x, y, theta) = (sum l_k cos phi_k, sum l_k sin phi_k, phi_4)`.
    pub fn tcp(&self, q: &Vector4<T>) -> Vector3<T> {
        self.tcp_from(&Trig::new(q))
    }

    /// TCP Jacobian `d(x, y, theta) / dq` (rows x, y, theta); see [`ArmModel::jacobian`].
    pub fn jacobian(&self, q: &Vector4<T>) -> Matrix3x4<T> {
        self.jacobian_from(&Trig::new(q))
    }

    /// `Jdot(q, qd) qd` of the TCP (rows x, y, theta); see [`ArmModel::jdot_qd`].
    pub fn jdot_qd(&self, q: &Vector4<T>, qd: &Vector4<T>) -> Vector3<T> {
        self.jdot_qd_from(&Trig::new(q), &prefix_sums(qd))
    }

    /// Joint-space inertia matrix `M(q) = sum_k (m_k Jv_k' Jv_k + izz_k Jw_k' Jw_k)`; see
    /// [`ArmModel::mass`].
    pub fn mass_matrix(&self, q: &Vector4<T>) -> Matrix4<T> {
        self.mass_from(&Trig::new(q), &self.consts())
    }

    /// Bias forces `c(q, qd) = sum_k m_k Jv_k' (Jvdot_k qd + [0; g])` (Coriolis, centrifugal,
    /// gravity); see [`ArmModel::bias`].
    pub fn bias(&self, q: &Vector4<T>, qd: &Vector4<T>) -> Vector4<T> {
        self.bias_from(&Trig::new(q), &prefix_sums(qd), &self.consts())
    }

    /// Forward dynamics `qdd = M(q)^-1 (tau - c(q, qd))` by a 4x4 `L D L'` Cholesky factorisation.
    ///
    /// Returns `None` (never panics) if any input or intermediate is not finite, if `M` is not
    /// numerically positive definite (an `L D L'` pivot `d_j <= eps * M_jj`, e.g. for zero or
    /// negative masses), or if the result is not finite.
    pub fn forward_dynamics(
        &self,
        q: &Vector4<T>,
        qd: &Vector4<T>,
        tau: &Vector4<T>,
    ) -> Option<Vector4<T>> {
        let t = Trig::new(q);
        let k = self.consts();
        let mass = self.mass_from(&t, &k);
        let bias = self.bias_from(&t, &prefix_sums(qd), &k);
        cholesky_solve4(&mass, &(tau - bias))
    }

    // ---- internals -------------------------------------------------------------------------

    /// Parameter-only constants `A` (upper triangle used), `B`, and the inertia tails.
    #[inline]
    fn consts(&self) -> Consts<T> {
        let (l, m) = (&self.l, &self.m);
        let half = T::c(0.5);
        let quarter = T::c(0.25);
        // Mass beyond link i: mt = [m2+m3+m4, m3+m4, m4, 0].
        let mt3 = T::zero();
        let mt2 = m[3];
        let mt1 = m[2] + mt2;
        let mt0 = m[1] + mt1;
        let mt = [mt0, mt1, mt2, mt3];
        let mut b = [T::zero(); 4];
        let mut a_diag = [T::zero(); 4];
        for i in 0..4 {
            b[i] = l[i] * (m[i] * half + mt[i]);
            a_diag[i] = l[i] * l[i] * (m[i] * quarter + mt[i]);
        }
        let izz = &self.izz;
        let it3 = izz[3];
        let it2 = izz[2] + it3;
        let it1 = izz[1] + it2;
        let it0 = izz[0] + it1;
        Consts {
            b,
            a_diag,
            izz_tail: [it0, it1, it2, it3],
        }
    }

    #[inline]
    fn tcp_from(&self, t: &Trig<T>) -> Vector3<T> {
        let l = &self.l;
        let mut x = T::zero();
        let mut y = T::zero();
        for i in 0..4 {
            x += l[i] * t.c[i];
            y += l[i] * t.s[i];
        }
        Vector3::new(x, y, t.phi[3])
    }

    #[inline]
    fn jacobian_from(&self, t: &Trig<T>) -> Matrix3x4<T> {
        let l = &self.l;
        // Suffix sums of l_i (-sin phi_i) and l_i cos phi_i.
        let mut jx = [T::zero(); 4];
        let mut jy = [T::zero(); 4];
        let mut sx = T::zero();
        let mut sy = T::zero();
        for i in (0..4).rev() {
            sx -= l[i] * t.s[i];
            sy += l[i] * t.c[i];
            jx[i] = sx;
            jy[i] = sy;
        }
        let one = T::one();
        Matrix3x4::new(
            jx[0], jx[1], jx[2], jx[3], //
            jy[0], jy[1], jy[2], jy[3], //
            one, one, one, one,
        )
    }

    #[inline]
    fn jdot_qd_from(&self, t: &Trig<T>, w: &[T; 4]) -> Vector3<T> {
        let l = &self.l;
        let mut x = T::zero();
        let mut y = T::zero();
        for i in 0..4 {
            let lw2 = l[i] * w[i] * w[i];
            x -= lw2 * t.c[i];
            y -= lw2 * t.s[i];
        }
        Vector3::new(x, y, T::zero())
    }

    /// `A_ij` for `i < j`.
    #[inline(always)]
    fn a_off(&self, k: &Consts<T>, i: usize, j: usize) -> T {
        self.l[i] * k.b[j]
    }

    #[inline]
    fn mass_from(&self, t: &Trig<T>, k: &Consts<T>) -> Matrix4<T> {
        // Full (symmetric) Mphi_ij = A_ij cos(phi_i - phi_j); the diagonal is A_ii.
        let mut p = [[T::zero(); 4]; 4];
        for i in 0..4 {
            p[i][i] = k.a_diag[i];
            for j in (i + 1)..4 {
                let v = self.a_off(k, i, j) * t.cos_diff(i, j);
                p[i][j] = v;
                p[j][i] = v;
            }
        }
        // Row suffix sums: r_ib = sum_{j>=b} Mphi_ij.
        for row in p.iter_mut() {
            for b in (0..3).rev() {
                row[b] += row[b + 1];
            }
        }
        // Column suffix sums give (L' Mphi L)_ab = sum_{i>=a} r_ib; only a <= b is needed.
        let mut out = Matrix4::zeros();
        for b in 0..4 {
            let mut acc = T::zero();
            for i in (0..4).rev() {
                acc += p[i][b];
                if i <= b {
                    // Rotational part: sum_{k >= max(a,b)} izz_k.
                    let v = acc + k.izz_tail[b];
                    out[(i, b)] = v;
                    out[(b, i)] = v;
                }
            }
        }
        out
    }

    #[inline]
    fn bias_from(&self, t: &Trig<T>, w: &[T; 4], k: &Consts<T>) -> Vector4<T> {
        // cphi_i = sum_j A_ij sin(phi_i - phi_j) w_j^2 + g B_i cos phi_i (sine antisymmetric).
        let w2 = [w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]];
        let mut cp = [T::zero(); 4];
        for i in 0..4 {
            cp[i] = self.g * k.b[i] * t.c[i];
        }
        for i in 0..4 {
            for j in (i + 1)..4 {
                let v = self.a_off(k, i, j) * t.sin_diff(i, j); // A_ij sin(phi_i - phi_j)
                cp[i] += v * w2[j];
                cp[j] -= v * w2[i];
            }
        }
        // c = L' cphi: suffix sums.
        let c3 = cp[3];
        let c2 = cp[2] + c3;
        let c1 = cp[1] + c2;
        let c0 = cp[0] + c1;
        Vector4::new(c0, c1, c2, c3)
    }
}

/// Parameter-only constants of the closed-form dynamics.
struct Consts<T> {
    /// `B_i = l_i (m_i/2 + sum_{k>i} m_k)`; also `A_ij = l_i B_j` for `i < j`.
    b: [T; 4],
    /// `A_ii = l_i^2 (m_i/4 + sum_{k>i} m_k)`.
    a_diag: [T; 4],
    /// `sum_{k>=i} izz_k`.
    izz_tail: [T; 4],
}

/// Absolute angles and their sines and cosines, each computed once.
struct Trig<T> {
    phi: [T; 4],
    s: [T; 4],
    c: [T; 4],
}

impl<T: Real> Trig<T> {
    #[inline]
    fn new(q: &Vector4<T>) -> Self {
        let phi = prefix_sums(q);
        let mut s = [T::zero(); 4];
        let mut c = [T::zero(); 4];
        for i in 0..4 {
            let (si, ci) = phi[i].sincos();
            s[i] = si;
            c[i] = ci;
        }
        Trig { phi, s, c }
    }

    /// `cos(phi_i - phi_j)`.
    #[inline(always)]
    fn cos_diff(&self, i: usize, j: usize) -> T {
        self.c[i] * self.c[j] + self.s[i] * self.s[j]
    }

    /// `sin(phi_i - phi_j)`.
    #[inline(always)]
    fn sin_diff(&self, i: usize, j: usize) -> T {
        self.s[i] * self.c[j] - self.c[i] * self.s[j]
    }
}

/// Prefix sums `(v_1, v_1 + v_2, ..)`: absolute angles from `q`, absolute rates from `qd`.
#[inline]
fn prefix_sums<T: Real>(v: &Vector4<T>) -> [T; 4] {
    let a0 = v.x;
    let a1 = a0 + v.y;
    let a2 = a1 + v.z;
    let a3 = a2 + v.w;
    [a0, a1, a2, a3]
}

/// Solves `M x = rhs` for a symmetric positive definite 4x4 `M` (lower triangle read) by the
/// square-root-free Cholesky factorisation `M = L D L'` (`L` unit lower triangular, `D`
/// diagonal): about 70 flops and 4 divisions, no square roots (which are software `libm` calls
/// on a Cortex-M4F). `None` if an entry is not finite, a pivot `d_j <= eps * M_jj` (not
/// numerically positive definite), or the solution is not finite.
fn cholesky_solve4<T: Real>(m: &Matrix4<T>, rhs: &Vector4<T>) -> Option<Vector4<T>> {
    if !m.iter().chain(rhs.iter()).all(|v| v.finite()) {
        return None;
    }
    // Column-wise LDL': for each column j, u_jk = L_jk d_k (k < j) is kept in `ld` so that
    // d_j = M_jj - sum_k L_jk u_jk and L_ij = (M_ij - sum_k L_ik u_jk) / d_j.
    let mut l = [[T::zero(); 4]; 4];
    let mut dd = [T::zero(); 4];
    let mut dinv = [T::zero(); 4];
    for j in 0..4 {
        let mut ld = [T::zero(); 4];
        let mut d = m[(j, j)];
        for k in 0..j {
            ld[k] = l[j][k] * dd[k];
            d -= l[j][k] * ld[k];
        }
        // NaN-safe: a NaN pivot compares false and is rejected.
        let positive = d > T::EPSILON * m[(j, j)];
        if !positive || !d.finite() {
            return None;
        }
        let r = T::one() / d;
        dd[j] = d;
        dinv[j] = r;
        for i in (j + 1)..4 {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[i][k] * ld[k];
            }
            l[i][j] = s * r;
        }
    }
    // L y = rhs, then L' x = D^-1 y.
    let mut x = [rhs.x, rhs.y, rhs.z, rhs.w];
    for i in 1..4 {
        for k in 0..i {
            x[i] -= l[i][k] * x[k];
        }
    }
    for i in (0..4).rev() {
        x[i] *= dinv[i];
        for k in (i + 1)..4 {
            x[i] -= l[k][i] * x[k];
        }
    }
    let out = Vector4::new(x[0], x[1], x[2], x[3]);
    if out.iter().all(|v| v.finite()) {
        Some(out)
    } else {
        None
    }
}
