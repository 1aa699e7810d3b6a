//! Tests of the 4-DoF planar arm model (`wbc_kernel::arm4`) against independent computations.
//!
//! The references are written here without reusing any formula of the kernel:
//! * a recursive Newton-Euler algorithm (RNEA) for the planar chain, in `f64`;
//! * a Lagrangian check of `c` against finite differences of `M` and of an independently
//!   computed potential energy (f64 only);
//! * central finite differences of the TCP for the Jacobian and of `J(q + s qd) qd` for `Jdot qd`;
//! * the spot TCP values of the spec (`docs/arm4-scenario.md`).
//!
//! Every generic check is instantiated for `f32` and `f64` by `scalar_tests!`, with the
//! per-type tolerances of [`Tol`]. References always run in `f64` on the *same* inputs and
//! parameters (the `f32` values widen exactly), so only the kernel's arithmetic is measured.

use nalgebra::{Matrix4, SymmetricEigen, Vector4};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::Real;

/// Random states per test.
const SAMPLES: usize = 2000;

// ------------------------------------------------------------------------------------------
// Per-scalar tolerances
// ------------------------------------------------------------------------------------------

/// Tolerances of one scalar type. `eps` is the machine epsilon: 2.2e-16 (f64), 1.2e-7 (f32).
///
/// Scales on the sampled states (q in [-pi, pi]^4, qd in [-4, 4]^4, qdd in [-20, 20]^4):
/// |M| <= 4.5 kg m^2, |c| <= ~60 N m, absolute angles |phi| <= 4 pi (they enter sin/cos with
/// an absolute error ~|phi| eps), absolute rates |w| <= 16 rad/s, and
/// 2.1e-3 <= lambda(M) <= 4.5, i.e. cond(M) <= 2.1e3 (observed; the proven lower bound
/// lambda_min >= izz_min / 4 = 3.3e-4 gives cond(M) <= 1.4e4).
/// "Observed" below is the worst case over the seeded samples.
trait Tol: Real {
    /// Max |M - M_ref| and |c - c_ref| relative to (1 + max |ref|), against the f64 RNEA:
    /// each entry is ~20 roundings of O(ref) terms plus the |phi| eps angle error.
    /// f64: observed 5e-15 -> bound 1e-13 (~450 eps). f32: observed 1.4e-6 -> bound 1e-5 (~80 eps).
    const DYN: f64;
    /// Central-difference step, ~cbrt(eps): balances the h^2 |f'''| / 6 truncation
    /// (|f'''| <= sum l = 1.7) against the eps |f| / h round-off.
    const FD_H: f64;
    /// Jacobian FD tolerance (absolute; |J| <= 1.7).
    /// f64, h = 1e-5: truncation 3e-11 + round-off ~4 * 2.2e-16 * 1.7 / 1e-5 = 1.5e-10
    ///   (observed 1.3e-10) -> bound 1e-9.
    /// f32, h = 5e-3: truncation 7e-6 + round-off ~4 * 1.2e-7 * 1.7 / 5e-3 = 1.6e-4
    ///   (observed 7e-5) -> bound 4e-4.
    const FD_J: f64;
    /// `Jdot qd` FD tolerance relative to (1 + w_max)^2 (see `check_jdot_qd_fd`), same h.
    /// Truncation h^2 / 6 * 1.7; round-off from evaluating J qd (eps 1.7 / h) and from rounding
    /// q + s qd (|q| eps / 2 per angle, 1.7 per unit angle, over a step h).
    /// f64: 3e-11 + ~1e-10 (observed 6e-11) -> bound 1e-9.
    /// f32: 7e-6 + ~7e-5 (observed 2.2e-5) -> bound 2e-4.
    const FD_JDOT: f64;
    /// f32-vs-f64 agreement, relative to (1 + max |f64 value|); only used for f32. The f64 path
    /// is exact to ~1e-14, so this is the f32 error itself, the DYN budget: observed 1.8e-6
    /// (on tcp, J, Jdot qd, M, c) -> bound 2e-5.
    const VS_F64: f64;
    /// forward_dynamics(RNEA(qdd)) recovery, relative to (1 + |qdd|_inf). A backward-stable
    /// Cholesky solve has forward error <~ cond(M) * (a few eps) on top of the DYN error of M, c.
    /// f64: 1.4e4 * 4 eps = 1.2e-11 (observed 2.4e-14) -> bound 1e-11.
    /// f32: 2.1e3 * 4 eps = 1e-3 with the observed cond (observed 1.8e-5) -> bound 1e-3.
    const FD_REC: f64;
    /// Spot TCP tolerance for the spec's 7-decimal values: half a unit in the 7th decimal
    /// (5e-8) plus the kernel's error (f64: ~1e-15; f32: ~4 eps * 1.5 = 7e-7).
    const SPOT7: f64;
}

impl Tol for f64 {
    const DYN: f64 = 1e-13;
    const FD_H: f64 = 1e-5;
    const FD_J: f64 = 1e-9;
    const FD_JDOT: f64 = 1e-9;
    const VS_F64: f64 = 0.0;
    const FD_REC: f64 = 1e-11;
    const SPOT7: f64 = 6e-8;
}

impl Tol for f32 {
    const DYN: f64 = 1e-5;
    const FD_H: f64 = 5e-3;
    const FD_J: f64 = 4e-4;
    const FD_JDOT: f64 = 2e-4;
    const VS_F64: f64 = 2e-5;
    const FD_REC: f64 = 1e-3;
    const SPOT7: f64 = 1e-6;
}

// ------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------

fn v4<T: Real>(a: [f64; 4]) -> Vector4<T> {
    Vector4::new(T::c(a[0]), T::c(a[1]), T::c(a[2]), T::c(a[3]))
}

fn to64(v: &Vector4<impl Real>) -> [f64; 4] {
    [v.x.to_f64(), v.y.to_f64(), v.z.to_f64(), v.w.to_f64()]
}

fn rand4(rng: &mut SmallRng, r: f64) -> [f64; 4] {
    [
        rng.random_range(-r..r),
        rng.random_range(-r..r),
        rng.random_range(-r..r),
        rng.random_range(-r..r),
    ]
}

/// A random state `(q, qd)` in `T` (q in [-pi, pi]^4, so |phi| <= 4 pi; qd in [-4, 4]^4 rad/s).
fn rand_state<T: Real>(rng: &mut SmallRng) -> (Vector4<T>, Vector4<T>) {
    (v4(rand4(rng, core::f64::consts::PI)), v4(rand4(rng, 4.0)))
}

fn max_abs(it: impl IntoIterator<Item = f64>) -> f64 {
    it.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

fn mat64(m: &Matrix4<impl Real>) -> Matrix4<f64> {
    m.map(|v| v.to_f64())
}

// ------------------------------------------------------------------------------------------
// Independent reference: recursive Newton-Euler for the planar chain (f64)
// ------------------------------------------------------------------------------------------

/// 2-D cross product (z component).
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Inverse dynamics `tau = M qdd + c` by RNEA. Gravity enters as an upward base acceleration
/// `(0, g)`. Outward pass: link angular velocity/acceleration and COM accelerations; inward
/// pass: joint forces `f_k = f_{k+1} + m_k a_k` and moments about joint `k`,
/// `n_k = n_{k+1} + r_k x f_{k+1} + rc_k x (m_k a_k) + izz_k alpha_k`.
fn rnea(arm: &Arm4<f64>, q: [f64; 4], qd: [f64; 4], qdd: [f64; 4], g: f64) -> [f64; 4] {
    let mut phi = 0.0;
    let mut w = 0.0;
    let mut al = 0.0;
    let mut a_joint = [0.0, g];
    let mut a_com = [[0.0; 2]; 4];
    let mut r = [[0.0; 2]; 4];
    let mut rc = [[0.0; 2]; 4];
    let mut alpha = [0.0; 4];
    for k in 0..4 {
        phi += q[k];
        w += qd[k];
        al += qdd[k];
        let e = [phi.cos(), phi.sin()];
        r[k] = [arm.l[k] * e[0], arm.l[k] * e[1]];
        rc[k] = [0.5 * r[k][0], 0.5 * r[k][1]];
        alpha[k] = al;
        // a_p = a_joint + alpha x p - w^2 p for a point p on the link (relative to the joint).
        let acc = |p: [f64; 2]| {
            [
                a_joint[0] - al * p[1] - w * w * p[0],
                a_joint[1] + al * p[0] - w * w * p[1],
            ]
        };
        a_com[k] = acc(rc[k]);
        a_joint = acc(r[k]);
    }
    let mut f = [0.0, 0.0];
    let mut n = 0.0;
    let mut tau = [0.0; 4];
    for k in (0..4).rev() {
        let fi = [arm.m[k] * a_com[k][0], arm.m[k] * a_com[k][1]];
        n += cross(r[k], f) + cross(rc[k], fi) + arm.izz[k] * alpha[k];
        f = [f[0] + fi[0], f[1] + fi[1]];
        tau[k] = n;
    }
    tau
}

/// `M` by RNEA: column j = RNEA(q, 0, e_j) - RNEA(q, 0, 0) (with gravity, as specified).
fn rnea_mass(arm: &Arm4<f64>, q: [f64; 4]) -> Matrix4<f64> {
    let g0 = rnea(arm, q, [0.0; 4], [0.0; 4], arm.g);
    Matrix4::from_fn(|i, j| {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        rnea(arm, q, [0.0; 4], e, arm.g)[i] - g0[i]
    })
}

/// Potential energy `V = g sum m_k y_com_k`, computed directly from the link geometry.
fn potential(arm: &Arm4<f64>, q: [f64; 4]) -> f64 {
    let mut phi = 0.0;
    let mut y = 0.0;
    let mut v = 0.0;
    for k in 0..4 {
        phi += q[k];
        v += arm.g * arm.m[k] * (y + 0.5 * arm.l[k] * phi.sin());
        y += arm.l[k] * phi.sin();
    }
    v
}

// ------------------------------------------------------------------------------------------
// Generic checks
// ------------------------------------------------------------------------------------------

/// (a) M exactly symmetric and positive definite, with lambda_min(M) >= izz_min / 4.
/// Bound: 2 KE >= sum izz_k w_k^2 = |D^1/2 L qd|^2, so M >= L' D L and
/// lambda_min >= izz_min * sigma_min(L)^2 >= izz_min / 4 (||L^-1||_2 <= 2, L^-1 bidiagonal).
/// The f32 rounding of M (<= 4e-5 * 6) perturbs eigenvalues far less than this bound; the
/// check uses 0.99 of it.
fn check_mass_spd<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let izz_min = arm
        .izz
        .iter()
        .map(|v| v.to_f64())
        .fold(f64::INFINITY, f64::min);
    let mut rng = SmallRng::seed_from_u64(1);
    for _ in 0..SAMPLES {
        let (q, _) = rand_state::<T>(&mut rng);
        let m = arm.mass_matrix(&q);
        assert_eq!(m, m.transpose(), "M not exactly symmetric at q = {q:?}");
        let m64 = mat64(&m);
        assert!(m64.cholesky().is_some(), "Cholesky failed at q = {q:?}");
        let lmin = SymmetricEigen::new(m64).eigenvalues.min();
        assert!(
            lmin >= 0.99 * izz_min / 4.0,
            "lambda_min(M) = {lmin} < izz_min / 4 at q = {q:?}"
        );
    }
}

/// (b) M and c against RNEA (M columns, c = RNEA(q, qd, 0)), over random states.
fn check_dynamics_vs_rnea<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let arm64 = arm.cast::<f64>();
    let mut rng = SmallRng::seed_from_u64(2);
    for _ in 0..SAMPLES {
        let (q, qd) = rand_state::<T>(&mut rng);
        let model = arm.model(&q, &qd);
        let m_ref = rnea_mass(&arm64, to64(&q));
        let err_m = max_abs((mat64(&model.mass) - m_ref).iter().copied());
        let scale_m = 1.0 + max_abs(m_ref.iter().copied());
        assert!(
            err_m <= T::DYN * scale_m,
            "M error {err_m:e} at q = {q:?}\nM = {}\nM_ref = {m_ref}",
            model.mass
        );
        let c_ref = rnea(&arm64, to64(&q), to64(&qd), [0.0; 4], arm64.g);
        let c = to64(&model.bias);
        let err_c = max_abs((0..4).map(|i| c[i] - c_ref[i]));
        let scale_c = 1.0 + max_abs(c_ref);
        assert!(
            err_c <= T::DYN * scale_c,
            "c error {err_c:e} at q = {q:?}, qd = {qd:?}: {c:?} vs {c_ref:?}"
        );
    }
}

/// The one-pass model equals the single-quantity conveniences bit for bit.
fn check_model_matches_conveniences<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..200 {
        let (q, qd) = rand_state::<T>(&mut rng);
        let m = arm.model(&q, &qd);
        assert_eq!(m.tcp, arm.tcp(&q));
        assert_eq!(m.jacobian, arm.jacobian(&q));
        assert_eq!(m.jdot_qd, arm.jdot_qd(&q, &qd));
        assert_eq!(m.mass, arm.mass_matrix(&q));
        assert_eq!(m.bias, arm.bias(&q, &qd));
    }
}

/// (c) Jacobian against central differences of the TCP. The step actually taken,
/// `(q_j + h) - (q_j - h)`, is used as the denominator so that the rounding of `q +- h`
/// does not enter.
fn check_jacobian_fd<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let h = T::c(T::FD_H);
    let mut rng = SmallRng::seed_from_u64(4);
    for _ in 0..SAMPLES {
        let (q, _) = rand_state::<T>(&mut rng);
        let jac = arm.jacobian(&q);
        for j in 0..4 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let step = (qp[j] - qm[j]).to_f64();
            let (tp, tm) = (arm.tcp(&qp), arm.tcp(&qm));
            for r in 0..3 {
                let fd = (tp[r].to_f64() - tm[r].to_f64()) / step;
                let err = (jac[(r, j)].to_f64() - fd).abs();
                assert!(
                    err <= T::FD_J,
                    "J[{r},{j}] = {:?} vs FD {fd} (err {err:e}) at q = {q:?}",
                    jac[(r, j)]
                );
            }
        }
    }
}

/// (c) `Jdot qd` against the central difference `(J(q + s qd) qd - J(q - s qd) qd) / 2s`
/// (the time derivative of `J qd` along `q(t) = q + t qd` with `qd` held constant). The
/// absolute link rates `w_k` reach 16 rad/s, so the time step is `s = h / (1 + w_max)`: each
/// absolute angle then moves by at most `h`, and both the truncation and the round-off error
/// scale with `(1 + w_max)^2`, like `Jdot qd` itself.
fn check_jdot_qd_fd<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let mut rng = SmallRng::seed_from_u64(5);
    for _ in 0..SAMPLES {
        let (q, qd) = rand_state::<T>(&mut rng);
        let jd = arm.jdot_qd(&q, &qd);
        let qd64 = to64(&qd);
        let mut w = 0.0;
        let mut w_max: f64 = 0.0;
        for v in qd64 {
            w += v;
            w_max = w_max.max(w.abs());
        }
        let s = T::c(T::FD_H / (1.0 + w_max));
        let qp = q + qd * s;
        let qm = q - qd * s;
        let fp = arm.jacobian(&qp) * qd;
        let fm = arm.jacobian(&qm) * qd;
        let scale = (1.0 + w_max).powi(2);
        for r in 0..3 {
            let fd = (fp[r].to_f64() - fm[r].to_f64()) / (2.0 * s.to_f64());
            let err = (jd[r].to_f64() - fd).abs();
            assert!(
                err <= T::FD_JDOT * scale,
                "Jdot qd [{r}] = {:?} vs FD {fd} (err {err:e}) at q = {q:?}, qd = {qd:?}",
                jd[r]
            );
        }
        assert_eq!(jd.z, T::zero());
    }
}

/// (d) Spot TCP values of the spec.
#[allow(clippy::approx_constant)] // -0.78540 is the spec's 5-decimal rounding of -pi/4.
fn check_spot_values<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let deg = |a: [f64; 4]| v4::<T>(a).map(deg2rad);
    let cases: [([f64; 4], [f64; 3], f64); 3] = [
        // Scenario A q0; the spec rounds to 5 decimals: half a unit (5e-6) plus the kernel error.
        (
            [90.0, -45.0, -45.0, -45.0],
            [0.99497, 0.71213, -0.78540],
            6e-6,
        ),
        // Scenario B q0 = p0 and target p1, 7 decimals.
        (
            [0.0, -9.0, -21.0, -29.0],
            [1.5298645, -0.4996507, -1.0297443],
            T::SPOT7,
        ),
        (
            [-13.0, -40.0, -20.0, 25.0],
            [1.0681045, -1.1385746, -0.8377580],
            T::SPOT7,
        ),
    ];
    for (qdeg, want, tol) in cases {
        let tcp = arm.tcp(&deg(qdeg));
        for r in 0..3 {
            let err = (tcp[r].to_f64() - want[r]).abs();
            assert!(
                err <= tol,
                "tcp({qdeg:?} deg)[{r}] = {:?}, want {} (err {err:e})",
                tcp[r],
                want[r]
            );
        }
    }
    // Scenario A q0 in closed form: x = 1/2 + 0.7 sqrt(1/2), y = 1/2 + 0.3 sqrt(1/2),
    // theta = -pi/4.
    let s = core::f64::consts::FRAC_1_SQRT_2;
    let exact = [0.5 + 0.7 * s, 0.5 + 0.3 * s, -core::f64::consts::FRAC_PI_4];
    let tcp = arm.tcp(&deg([90.0, -45.0, -45.0, -45.0]));
    for r in 0..3 {
        // ~10 roundings of O(1) values.
        let tol = 16.0 * T::EPSILON.to_f64();
        assert!(
            (tcp[r].to_f64() - exact[r]).abs() <= tol,
            "{tcp:?} vs {exact:?}"
        );
    }
    // deg2rad is x * pi / 180.
    assert!(
        (deg2rad(T::c(180.0)).to_f64() - core::f64::consts::PI).abs() <= 4.0 * T::EPSILON.to_f64()
    );
}

/// (f) forward_dynamics inverts RNEA: tau = RNEA(q, qd, qdd) with random qdd in [-20, 20]^4
/// recovers qdd; also through `ArmModel::{forward,inverse}_dynamics`.
fn check_forward_dynamics<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let arm64 = arm.cast::<f64>();
    let mut rng = SmallRng::seed_from_u64(6);
    for _ in 0..SAMPLES {
        let (q, qd) = rand_state::<T>(&mut rng);
        let qdd = rand4(&mut rng, 20.0);
        let tau = v4::<T>(rnea(&arm64, to64(&q), to64(&qd), qdd, arm64.g));
        let got = arm
            .forward_dynamics(&q, &qd, &tau)
            .expect("forward_dynamics failed on a valid state");
        let got = to64(&got);
        let err = max_abs((0..4).map(|i| got[i] - qdd[i]));
        assert!(
            err <= T::FD_REC * (1.0 + max_abs(qdd)),
            "qdd error {err:e}: {got:?} vs {qdd:?} at q = {q:?}"
        );
        let model = arm.model(&q, &qd);
        let got2 = model
            .forward_dynamics(&tau)
            .expect("ArmModel::forward_dynamics");
        assert_eq!(
            to64(&got2),
            got,
            "ArmModel and Arm4 forward dynamics differ"
        );
        // inverse_dynamics(qdd) reproduces tau (up to the accuracy of M and c).
        let back = to64(&model.inverse_dynamics(&got2));
        let tau64 = to64(&tau);
        let err_t = max_abs((0..4).map(|i| back[i] - tau64[i]));
        // M qdd and c may cancel in tau: scale by 1 + |c| + |M| |qdd| (|M| <= 4.5), DYN budget.
        let scale = 1.0 + max_abs(to64(&model.bias)) + 4.5 * max_abs(qdd);
        assert!(err_t <= T::DYN * scale, "tau error {err_t:e}");
    }
}

/// (f) Non-finite inputs and non-SPD inertia give None, never a panic or a non-finite qdd.
fn check_forward_dynamics_rejects<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let q = v4::<T>([0.3, -0.2, 0.1, 0.4]);
    let qd = v4::<T>([0.1, 0.2, -0.3, 0.0]);
    let tau = v4::<T>([1.0, 2.0, 0.5, 0.1]);
    assert!(arm.forward_dynamics(&q, &qd, &tau).is_some());
    let bad = [T::c(f64::NAN), T::INFINITY, -T::INFINITY];
    for b in bad {
        for i in 0..4 {
            let (mut q1, mut qd1, mut tau1) = (q, qd, tau);
            q1[i] = b;
            qd1[i] = b;
            tau1[i] = b;
            assert_eq!(arm.forward_dynamics(&q1, &qd, &tau), None, "q[{i}] = {b:?}");
            assert_eq!(
                arm.forward_dynamics(&q, &qd1, &tau),
                None,
                "qd[{i}] = {b:?}"
            );
            assert_eq!(
                arm.forward_dynamics(&q, &qd, &tau1),
                None,
                "tau[{i}] = {b:?}"
            );
            assert_eq!(arm.model(&q, &qd).forward_dynamics(&tau1), None);
        }
    }
    // Huge but finite torques overflow M^-1 tau in f32 / are fine in f64: never a non-finite Some.
    let huge = Vector4::repeat(T::MAX);
    if let Some(x) = arm.forward_dynamics(&q, &qd, &huge) {
        assert!(x.iter().all(|v| v.finite()));
    }
    // Massless / negative-mass arms: M is not positive definite.
    let mut zero = arm;
    zero.m = [T::zero(); 4];
    zero.izz = [T::zero(); 4];
    assert_eq!(zero.forward_dynamics(&q, &qd, &tau), None);
    let mut neg = arm;
    neg.m = neg.m.map(|v| -v);
    neg.izz = neg.izz.map(|v| -v);
    assert_eq!(neg.forward_dynamics(&q, &qd, &tau), None);
    // A massless last link leaves qdd_4 undetermined.
    let mut tip = arm;
    tip.m[3] = T::zero();
    tip.izz[3] = T::zero();
    assert_eq!(tip.forward_dynamics(&q, &qd, &tau), None);
}

/// (e) f32 against f64 on the same (f32-representable) inputs.
fn check_f32_vs_f64() {
    let a32 = Arm4::<f32>::paper();
    let a64 = a32.cast::<f64>();
    let tol = <f32 as Tol>::VS_F64;
    let mut rng = SmallRng::seed_from_u64(7);
    for _ in 0..SAMPLES {
        let (q, qd) = rand_state::<f32>(&mut rng);
        let m32 = a32.model(&q, &qd);
        let m64 = a64.model(&q.map(f64::from), &qd.map(f64::from));
        let cmp = |name: &str, x: &[f32], y: &[f64]| {
            let scale = 1.0 + max_abs(y.iter().copied());
            let err = max_abs(x.iter().zip(y).map(|(a, b)| f64::from(*a) - b));
            assert!(
                err <= tol * scale,
                "{name}: f32 vs f64 error {err:e} (scale {scale})"
            );
        };
        cmp("tcp", m32.tcp.as_slice(), m64.tcp.as_slice());
        cmp("jacobian", m32.jacobian.as_slice(), m64.jacobian.as_slice());
        cmp("jdot_qd", m32.jdot_qd.as_slice(), m64.jdot_qd.as_slice());
        cmp("mass", m32.mass.as_slice(), m64.mass.as_slice());
        cmp("bias", m32.bias.as_slice(), m64.bias.as_slice());
    }
}

/// (b, Lagrangian, f64 only) c_i = (Mdot qd)_i - 1/2 qd' (dM/dq_i) qd + dV/dq_i, with
/// Mdot qd and dM/dq_i by central differences of the kernel's M and V computed here.
/// Tolerance, h = 1e-5: truncation h^2 |M'''| |qd|^2 ~ 1e-10 * 5 * 16 ~ 1e-8 and round-off
/// eps |M| |qd|^2 / h ~ 2e-16 * 5 * 16 / 1e-5 ~ 2e-9; bound 1e-6 * (1 + |c|).
/// This checks c's Coriolis part is consistent with M (the Christoffel form), independently
/// of RNEA, and the gravity part against the potential energy.
fn check_lagrangian_f64() {
    let arm = Arm4::<f64>::paper();
    let h = 1e-5;
    let mut rng = SmallRng::seed_from_u64(8);
    for _ in 0..500 {
        let (q, qd) = rand_state::<f64>(&mut rng);
        let c = arm.bias(&q, &qd);
        let mdot = (arm.mass_matrix(&(q + qd * h)) - arm.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let mut want = mdot * qd;
        for i in 0..4 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let dm = (arm.mass_matrix(&qp) - arm.mass_matrix(&qm)) / (2.0 * h);
            let dv = (potential(&arm, to64(&qp)) - potential(&arm, to64(&qm))) / (2.0 * h);
            want[i] += -0.5 * qd.dot(&(dm * qd)) + dv;
        }
        let err = (c - want).amax();
        assert!(
            err <= 1e-6 * (1.0 + c.amax()),
            "Lagrangian c mismatch {err:e}: {c} vs {want}"
        );
    }
}

/// Hand-checkable special case: the arm hanging straight down at rest needs zero torque
/// (gravity along the links), and straight out along +x needs the static moments
/// tau_j = g sum_{k>=j} m_k (x_com_k - x_joint_j).
fn check_static_gravity<T: Tol>() {
    let arm = Arm4::<T>::paper();
    let zero = Vector4::zeros();
    let down = v4::<T>([-core::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0]);
    let c = arm.bias(&down, &zero);
    assert!(
        c.iter()
            .all(|v| v.to_f64().abs() <= 1e3 * T::EPSILON.to_f64()),
        "{c:?}"
    );
    let c = to64(&arm.bias(&zero, &zero));
    // Joints at x = 0, 0.5, 1.0, 1.5; COMs at 0.25, 0.75, 1.25, 1.6; m = 1, 1, 1, 0.4.
    let g = 9.81;
    let want = [
        g * (0.25 + 0.75 + 1.25 + 0.4 * 1.6),
        g * (0.25 + 0.75 + 0.4 * 1.1),
        g * (0.25 + 0.4 * 0.6),
        g * (0.4 * 0.1),
    ];
    for i in 0..4 {
        assert!(
            (c[i] - want[i]).abs() <= 16.0 * T::EPSILON.to_f64() * want[0],
            "{c:?} vs {want:?}"
        );
    }
}

// ------------------------------------------------------------------------------------------
// Instantiation per scalar
// ------------------------------------------------------------------------------------------

macro_rules! scalar_tests {
    ($($modname:ident: $t:ty),*) => {$(
        mod $modname {
            use super::*;
            #[test]
            fn mass_symmetric_positive_definite() { check_mass_spd::<$t>() }
            #[test]
            fn dynamics_match_rnea() { check_dynamics_vs_rnea::<$t>() }
            #[test]
            fn model_matches_conveniences() { check_model_matches_conveniences::<$t>() }
            #[test]
            fn jacobian_matches_finite_differences() { check_jacobian_fd::<$t>() }
            #[test]
            fn jdot_qd_matches_finite_differences() { check_jdot_qd_fd::<$t>() }
            #[test]
            fn spec_spot_values() { check_spot_values::<$t>() }
            #[test]
            fn static_gravity_torques() { check_static_gravity::<$t>() }
            #[test]
            fn forward_dynamics_inverts_rnea() { check_forward_dynamics::<$t>() }
            #[test]
            fn forward_dynamics_rejects_bad_input() { check_forward_dynamics_rejects::<$t>() }
        }
    )*};
}

scalar_tests!(f64_tests: f64, f32_tests: f32);

#[test]
fn f32_agrees_with_f64() {
    check_f32_vs_f64()
}

#[test]
fn bias_matches_lagrangian_f64() {
    check_lagrangian_f64()
}
