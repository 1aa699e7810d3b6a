//! The rigid-body chain (`wbc_kernel::chain`) against computations written separately here,
//! on random 7-joint chains (revolute and prismatic joints, turned origins, rotated inertias
//! with off-diagonal entries) and random states:
//!
//! * `M` and `c` against a naive Newton-Euler in world coordinates with the classical
//!   (centre-of-mass) equations, `M` column by column from unit accelerations;
//! * `M` against the kinetic energy summed over the bodies (`1/2 qd' M qd`), and the gravity
//!   part of `c` against a central difference of the potential energy;
//! * the Jacobian and `Jdot qd` against central differences of the kinematics;
//! * forward dynamics against inverse dynamics;
//! * the 4-DoF arm built as a chain against the closed forms of `Arm4`.
//!
//! Tolerances (f64): the recursions and the naive sums are the same arithmetic in a different
//! order on unit-scale data (masses <= 3 kg, lengths <= 0.5 m, |qd| <= 2): agreement to
//! `1e-10` leaves a factor of ~1e5 above the round-off of a few hundred operations. Central
//! differences with step `h = 1e-5` have truncation error `~h^2 |f'''| / 6 ~ 1e-10` and
//! round-off `~u / h ~ 1e-11` on these magnitudes: bound `1e-7`.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Unit, Vector3, Vector4};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::chain::{Body, Chain, ChainError, Frame, Joint, JointKind, ModelSettings};
use wbc_kernel::model::RobotModel;

const N: usize = 7;
const G: [f64; 3] = [0.0, 0.0, -9.81];

fn unit(rng: &mut SmallRng) -> [f64; 3] {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm() > 0.2 {
            let u = v.normalize();
            return [u[0], u[1], u[2]];
        }
    }
}

fn frame(rng: &mut SmallRng) -> Frame<f64> {
    let mut xyz = [0.0; 3];
    let mut rpy = [0.0; 3];
    for k in 0..3 {
        xyz[k] = rng.random_range(-0.5..0.5);
        rpy[k] = rng.random_range(-3.0..3.0);
    }
    Frame::from_xyz_rpy(xyz, rpy)
}

/// A random chain: joints 2 and 5 prismatic, the others revolute.
fn random_chain(rng: &mut SmallRng) -> ([Joint<f64>; N], [Body<f64>; N], Frame<f64>) {
    let joints = std::array::from_fn(|i| Joint {
        kind: if i == 2 || i == 5 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        },
        origin: frame(rng),
        axis: unit(rng),
    });
    let bodies = std::array::from_fn(|_| {
        // Principal moments that satisfy the triangle inequality, turned by a random rotation.
        let p = [
            rng.random_range(0.01..0.1),
            rng.random_range(0.01..0.1),
            rng.random_range(0.01..0.1),
        ];
        let r = Rotation3::from_axis_angle(
            &Unit::new_normalize(Vector3::from(unit(rng))),
            rng.random_range(-3.0..3.0),
        );
        let i = r.matrix() * Matrix3::from_diagonal(&Vector3::from(p)) * r.matrix().transpose();
        let com = [
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
        ];
        Body {
            mass: rng.random_range(0.5..3.0),
            com,
            inertia: [
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)],
            ],
        }
    });
    (joints, bodies, frame(rng))
}

fn state(rng: &mut SmallRng) -> (SVector<f64, N>, SVector<f64, N>) {
    (
        SVector::from_fn(|_, _| rng.random_range(-3.0..3.0)),
        SVector::from_fn(|_, _| rng.random_range(-2.0..2.0)),
    )
}

// ---- the independent computation -------------------------------------------------------

fn mat(f: &Frame<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| f.rotation[i][j])
}

/// World pose of each body and of the tip, from nalgebra's axis-angle rotations.
struct Naive {
    r: Vec<Matrix3<f64>>,
    p: Vec<Vector3<f64>>,
    tip_r: Matrix3<f64>,
    tip_p: Vector3<f64>,
}

fn naive_fk(j: &[Joint<f64>; N], tip: &Frame<f64>, q: &SVector<f64, N>) -> Naive {
    let (mut rw, mut pw) = (Matrix3::identity(), Vector3::zeros());
    let (mut r, mut p) = (vec![], vec![]);
    for i in 0..N {
        let axis = Unit::new_normalize(Vector3::from(j[i].axis));
        let o = mat(&j[i].origin);
        let t = Vector3::from(j[i].origin.translation);
        let (lr, lp) = match j[i].kind {
            JointKind::Revolute => (o * Rotation3::from_axis_angle(&axis, q[i]).matrix(), t),
            JointKind::Prismatic => (o, t + o * axis.into_inner() * q[i]),
        };
        pw += rw * lp;
        rw *= lr;
        r.push(rw);
        p.push(pw);
    }
    Naive {
        tip_p: pw + rw * Vector3::from(tip.translation),
        tip_r: rw * mat(tip),
        r,
        p,
    }
}

fn inertia(b: &Body<f64>) -> Matrix3<f64> {
    let [xx, yy, zz, xy, xz, yz] = b.inertia;
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// Classical Newton-Euler in world coordinates: velocities and accelerations of each body's
/// origin and centre of mass, Newton and Euler at the centre of mass, moments summed back.
/// Returns the torques and the kinetic energy.
fn naive_rnea(
    j: &[Joint<f64>; N],
    b: &[Body<f64>; N],
    tip: &Frame<f64>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
    g: Vector3<f64>,
) -> (SVector<f64, N>, f64) {
    let k = naive_fk(j, tip, q);
    let (mut w, mut dw, mut v, mut a) = (
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
    );
    let mut prev = Vector3::zeros();
    let (mut forces, mut moments, mut coms, mut energy) = (vec![], vec![], vec![], 0.0);
    for i in 0..N {
        let z = k.r[i] * Vector3::from(j[i].axis).normalize();
        let r = k.p[i] - prev;
        // Origin of body i: a point of body i - 1 (plus the slide for a prismatic joint).
        let (w_new, dw_new) = match j[i].kind {
            JointKind::Revolute => (w + z * qd[i], dw + z * qdd[i] + w.cross(&z) * qd[i]),
            JointKind::Prismatic => (w, dw),
        };
        let mut v_new = v + w.cross(&r);
        let mut a_new = a + dw.cross(&r) + w.cross(&w.cross(&r));
        if j[i].kind == JointKind::Prismatic {
            v_new += z * qd[i];
            a_new += z * qdd[i] + w.cross(&z) * (2.0 * qd[i]);
        }
        (w, dw, v, a) = (w_new, dw_new, v_new, a_new);
        prev = k.p[i];
        let c = k.r[i] * Vector3::from(b[i].com);
        let vc = v + w.cross(&c);
        let ac = a + dw.cross(&c) + w.cross(&w.cross(&c));
        let iw = k.r[i] * inertia(&b[i]) * k.r[i].transpose();
        energy += 0.5 * b[i].mass * vc.norm_squared() + 0.5 * w.dot(&(iw * w));
        forces.push(b[i].mass * (ac - g));
        moments.push(iw * dw + w.cross(&(iw * w)));
        coms.push(k.p[i] + c);
    }
    let mut tau = SVector::<f64, N>::zeros();
    let (mut f, mut n) = (Vector3::zeros(), Vector3::zeros());
    for i in (0..N).rev() {
        // Force and moment (about body i's origin) that body i - 1 exerts on body i.
        let child = if i + 1 < N { k.p[i + 1] } else { k.p[i] };
        n = moments[i] + (coms[i] - k.p[i]).cross(&forces[i]) + n + (child - k.p[i]).cross(&f);
        f += forces[i];
        let z = k.r[i] * Vector3::from(j[i].axis).normalize();
        tau[i] = match j[i].kind {
            JointKind::Revolute => z.dot(&n),
            JointKind::Prismatic => z.dot(&f),
        };
    }
    (tau, energy)
}

fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}

#[test]
fn mass_matrix_and_bias_match_a_naive_newton_euler_and_the_energies() {
    let mut rng = SmallRng::seed_from_u64(3);
    let s = ModelSettings::default();
    let g = Vector3::from(G);
    for case in 0..50 {
        let (j, b, tip) = random_chain(&mut rng);
        let chain = Chain::new(&j, &b, &tip, G, &s).unwrap();
        let (q, qd) = state(&mut rng);
        let m = chain.evaluate(&q, &qd);
        let zero = SVector::<f64, N>::zeros();
        let (t0, _) = naive_rnea(&j, &b, &tip, &q, &zero, &zero, g);
        let mut m_naive = SMatrix::<f64, N, N>::zeros();
        for c in 0..N {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == c { 1.0 } else { 0.0 });
            let (t, _) = naive_rnea(&j, &b, &tip, &q, &zero, &e, g);
            m_naive.set_column(c, &(t - t0));
        }
        let dm = max_abs(&(m.mass - m_naive));
        assert!(dm <= 1e-10, "case {case}: M differs by {dm:e}");
        assert!(
            max_abs(&(m.mass - m.mass.transpose())) <= 1e-12,
            "case {case}: M asymmetric"
        );
        let (bias, energy) = naive_rnea(&j, &b, &tip, &q, &qd, &zero, g);
        let db = max_abs(&(m.bias - bias));
        assert!(db <= 1e-10, "case {case}: bias differs by {db:e}");
        let de = (0.5 * qd.dot(&(m.mass * qd)) - energy).abs();
        assert!(de <= 1e-10, "case {case}: kinetic energy differs by {de:e}");
        // Gravity torques = dU/dq, U = -sum m_i g . p_com,i.
        let potential = |q: &SVector<f64, N>| {
            let k = naive_fk(&j, &tip, q);
            (0..N)
                .map(|i| -b[i].mass * g.dot(&(k.p[i] + k.r[i] * Vector3::from(b[i].com))))
                .sum::<f64>()
        };
        let h = 1e-5;
        let grav = chain.bias(&q, &zero);
        for c in 0..N {
            let mut qp = q;
            let mut qm = q;
            qp[c] += h;
            qm[c] -= h;
            let d = (potential(&qp) - potential(&qm)) / (2.0 * h);
            assert!(
                (d - grav[c]).abs() <= 1e-7,
                "case {case}: gravity {c}: {d} vs {}",
                grav[c]
            );
        }
        // Inverse and forward dynamics undo each other.
        let qdd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-5.0..5.0));
        let tau = chain.inverse_dynamics(&q, &qd, &qdd);
        let back = chain.forward_dynamics(&q, &qd, &tau).unwrap();
        assert!(
            max_abs(&(back - qdd)) <= 1e-8,
            "case {case}: forward dynamics"
        );
    }
}

#[test]
fn jacobian_and_jdot_qd_match_finite_differences_of_the_kinematics() {
    let mut rng = SmallRng::seed_from_u64(4);
    let s = ModelSettings::default();
    let h = 1e-5;
    for case in 0..50 {
        let (j, b, tip) = random_chain(&mut rng);
        let chain = Chain::new(&j, &b, &tip, G, &s).unwrap();
        let (q, qd) = state(&mut rng);
        let m = chain.evaluate(&q, &qd);
        let k = naive_fk(&j, &tip, &q);
        assert!(
            (m.tip_position - k.tip_p).norm() <= 1e-12,
            "case {case}: tip position"
        );
        assert!(
            max_abs(&(m.tip_rotation - k.tip_r)) <= 1e-12,
            "case {case}: tip rotation"
        );
        let jac = |q: &SVector<f64, N>| {
            let mut out = SMatrix::<f64, 6, N>::zeros();
            for c in 0..N {
                let mut qp = *q;
                let mut qm = *q;
                qp[c] += h;
                qm[c] -= h;
                let (kp, km) = (naive_fk(&j, &tip, &qp), naive_fk(&j, &tip, &qm));
                let v = (kp.tip_p - km.tip_p) / (2.0 * h);
                // [w]x = dR/dq R'.
                let wx =
                    (kp.tip_r - km.tip_r) / (2.0 * h) * naive_fk(&j, &tip, q).tip_r.transpose();
                let w = Vector3::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]);
                out.set_column(
                    c,
                    &SVector::<f64, 6>::from_iterator(v.iter().chain(w.iter()).copied()),
                );
            }
            out
        };
        let dj = max_abs(&(m.jacobian - jac(&q)));
        assert!(dj <= 1e-7, "case {case}: Jacobian differs by {dj:e}");
        // d/dt (J qd) along q(t) = q + t qd, at qdd = 0.
        let jp = chain.evaluate(&(q + qd * h), &qd).jacobian;
        let jm = chain.evaluate(&(q - qd * h), &qd).jacobian;
        let jdot = (jp - jm) / (2.0 * h) * qd;
        let dd = max_abs(&(m.jdot_qd - jdot));
        assert!(dd <= 1e-7, "case {case}: Jdot qd differs by {dd:e}");
    }
}

/// `Arm4` as a chain: joints about z, joint k + 1 at the end of link k, centres of mass at
/// the midpoints, gravity along -y, the tip at the end of link 4.
fn arm_chain(arm: &Arm4<f64>) -> Chain<f64, 4> {
    let joints = std::array::from_fn(|i| Joint {
        kind: JointKind::Revolute,
        origin: Frame::from_xyz_rpy(
            [if i == 0 { 0.0 } else { arm.l[i - 1] }, 0.0, 0.0],
            [0.0; 3],
        ),
        axis: [0.0, 0.0, 1.0],
    });
    let bodies = std::array::from_fn(|i| Body {
        mass: arm.m[i],
        com: [arm.l[i] / 2.0, 0.0, 0.0],
        // Only izz acts in the plane; the others are those of a slender rod.
        inertia: [0.0, arm.izz[i], arm.izz[i], 0.0, 0.0, 0.0],
    });
    let tip = Frame::from_xyz_rpy([arm.l[3], 0.0, 0.0], [0.0; 3]);
    Chain::new(
        &joints,
        &bodies,
        &tip,
        [0.0, -arm.g, 0.0],
        &ModelSettings::default(),
    )
    .unwrap()
}

#[test]
fn the_arm_as_a_chain_equals_arm4() {
    let arm = Arm4::<f64>::paper();
    let chain = arm_chain(&arm);
    let mut rng = SmallRng::seed_from_u64(9);
    for case in 0..100 {
        let q = Vector4::from_fn(|_, _| rng.random_range(-3.0..3.0));
        let qd = Vector4::from_fn(|_, _| rng.random_range(-3.0..3.0));
        let (a, c) = (arm.evaluate(&q, &qd), chain.evaluate(&q, &qd));
        let d = [
            max_abs(&(a.mass - c.mass)),
            max_abs(&(a.bias - c.bias)),
            (a.tip_position - c.tip_position).norm(),
            max_abs(&(a.tip_rotation - c.tip_rotation)),
            max_abs(&(a.jacobian - c.jacobian)),
            max_abs(&(a.jdot_qd - c.jdot_qd)),
        ];
        assert!(d.iter().all(|&e| e <= 1e-10), "case {case}: {d:?}");
    }
}

#[test]
fn f32_agrees_with_f64() {
    // The same chain in f32: errors of a few hundred operations at u = 6e-8 on unit-scale
    // data, relative to the largest entry (bound 1e-4).
    let mut rng = SmallRng::seed_from_u64(12);
    let (j, b, tip) = random_chain(&mut rng);
    let c64 = Chain::new(&j, &b, &tip, G, &ModelSettings::default()).unwrap();
    let cast_frame = |f: &Frame<f64>| Frame {
        rotation: f.rotation.map(|r| r.map(|v| v as f32)),
        translation: f.translation.map(|v| v as f32),
    };
    let j32 = j.map(|j| Joint {
        kind: j.kind,
        origin: cast_frame(&j.origin),
        axis: j.axis.map(|v| v as f32),
    });
    let b32 = b.map(|b| Body {
        mass: b.mass as f32,
        com: b.com.map(|v| v as f32),
        inertia: b.inertia.map(|v| v as f32),
    });
    let c32 = Chain::new(
        &j32,
        &b32,
        &cast_frame(&tip),
        G.map(|v| v as f32),
        &ModelSettings::default(),
    )
    .unwrap();
    for _ in 0..20 {
        let (q, qd) = state(&mut rng);
        let m64 = c64.evaluate(&q, &qd);
        let m32 = c32.evaluate(&q.map(|v| v as f32), &qd.map(|v| v as f32));
        let rel = |a: f64, b: f64, scale: f64| (a - b).abs() / scale.max(1.0);
        let sm = max_abs(&m64.mass);
        assert!(m64
            .mass
            .iter()
            .zip(m32.mass.iter())
            .all(|(a, b)| rel(*a, *b as f64, sm) <= 1e-4));
        let sb = max_abs(&m64.bias);
        assert!(m64
            .bias
            .iter()
            .zip(m32.bias.iter())
            .all(|(a, b)| rel(*a, *b as f64, sb) <= 1e-4));
        let sj = max_abs(&m64.jdot_qd);
        assert!(m64
            .jdot_qd
            .iter()
            .zip(m32.jdot_qd.iter())
            .all(|(a, b)| rel(*a, *b as f64, sj) <= 1e-4));
    }
}

#[test]
fn bad_descriptions_are_refused_naming_the_element() {
    let mut rng = SmallRng::seed_from_u64(1);
    let (j, b, tip) = random_chain(&mut rng);
    let s = ModelSettings::default();
    let try_new = |j: &[Joint<f64>; N], b: &[Body<f64>; N], tip: &Frame<f64>, g: [f64; 3]| {
        Chain::new(j, b, tip, g, &s).err()
    };
    assert_eq!(try_new(&j, &b, &tip, G), None);
    let mut jj = j;
    jj[3].axis = [0.0; 3];
    assert_eq!(try_new(&jj, &b, &tip, G), Some(ChainError::Joint(3)));
    let mut jj = j;
    jj[1].origin.translation[2] = f64::NAN;
    assert_eq!(try_new(&jj, &b, &tip, G), Some(ChainError::Joint(1)));
    let mut jj = j;
    jj[4].origin.rotation[0][0] *= 1.01;
    assert_eq!(
        try_new(&jj, &b, &tip, G),
        Some(ChainError::JointRotation(4))
    );
    let mut jj = j;
    // A reflection: orthonormal, determinant -1.
    jj[0].origin.rotation = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert_eq!(
        try_new(&jj, &b, &tip, G),
        Some(ChainError::JointRotation(0))
    );
    let mut bb = b;
    bb[2].mass = -1.0;
    assert_eq!(try_new(&j, &bb, &tip, G), Some(ChainError::Body(2)));
    let mut bb = b;
    bb[6].inertia = [0.1, 0.1, -0.05, 0.0, 0.0, 0.0];
    assert_eq!(try_new(&j, &bb, &tip, G), Some(ChainError::Body(6)));
    let mut bb = b;
    // Diagonal fine, but not positive semidefinite: ixy larger than sqrt(ixx iyy).
    bb[5].inertia = [0.1, 0.1, 0.1, 0.5, 0.0, 0.0];
    assert_eq!(try_new(&j, &bb, &tip, G), Some(ChainError::Body(5)));
    let mut t = tip;
    t.rotation[1][1] = 3.0;
    assert_eq!(try_new(&j, &b, &t, G), Some(ChainError::Tip));
    assert_eq!(
        try_new(&j, &b, &tip, [0.0, f64::INFINITY, 0.0]),
        Some(ChainError::Gravity)
    );
    // Massless bodies: M singular, forward dynamics says so instead of returning garbage.
    let bb = b.map(|b| Body {
        mass: 0.0,
        com: b.com,
        inertia: [0.0; 6],
    });
    let c = Chain::new(&j, &bb, &tip, G, &s).unwrap();
    let z = SVector::<f64, N>::zeros();
    assert_eq!(c.forward_dynamics(&z, &z, &z), None);
}
