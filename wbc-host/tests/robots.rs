//! The shipped robots (`examples/robots/`: the Franka Emika Panda with its hand, a UR5) loaded
//! into the kernel's chain and checked against independent computations on random states:
//!
//! * the tip pose against the vendors' published Denavit-Hartenberg kinematics, written out
//!   here (Panda: modified DH of Franka's documentation, flange 0.107 m, hand turned by
//!   -pi/4, TCP 0.1034 m; UR5: standard DH, the URDF's base turned by pi about z);
//! * the mass matrix (composite-rigid-body) against the Newton-Euler inverse dynamics column
//!   by column (two algorithms);
//! * the Jacobian and `Jdot qd` against central differences of the kinematics;
//! * energy: a free motion under gravity integrated by RK4 keeps `1/2 qd'M qd + U` (`U` from
//!   the bodies' centres of mass at the forward kinematics' poses).
//!
//! Tolerances: DH against URDF frames `1e-12` (the same rotations composed in another order);
//! M against inverse dynamics `1e-10` (masses up to 8 kg, lengths under 1 m: entries up to ~5,
//! round-off ~1e-15 per operation); central differences `h = 1e-5`, `1e-7` (truncation
//! `h^2 / 6 |f'''| ~ 1e-10`); RK4 with `dt = 1e-3` over 0.3 s, relative energy drift `1e-7`
//! (the global error of RK4 is `O(dt^4) = 1e-12` per unit time times the motion's
//! derivatives, here fast joints of ~3 rad/s, so drift of order 1e-9 is expected).

use std::path::PathBuf;

use nalgebra::{Matrix3, Matrix4, Rotation3, SMatrix, SVector, Vector3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_host::urdf::{load_file, UrdfChain};
use wbc_kernel::chain::Chain;
use wbc_kernel::model::RobotModel;

fn robot(name: &str, tip: &str) -> UrdfChain {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/robots")
        .join(name);
    load_file(&path, tip).unwrap()
}

fn panda() -> UrdfChain {
    robot("panda.urdf", "panda_hand_tcp")
}

fn ur5() -> UrdfChain {
    robot("ur5.urdf", "tool0")
}

fn rx(a: f64) -> Matrix4<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a).to_homogeneous()
}
fn rz(a: f64) -> Matrix4<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a).to_homogeneous()
}
fn tr(x: f64, y: f64, z: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&Vector3::new(x, y, z))
}

/// Franka's modified DH: T_i = Rx(alpha_i) Tx(a_i) Rz(q_i) Tz(d_i), then the flange, the hand
/// and the TCP.
fn panda_dh(q: &[f64]) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2 as H;
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let al = [0.0, -H, H, H, -H, H, H];
    let mut t = Matrix4::<f64>::identity();
    for i in 0..7 {
        t = t * rx(al[i]) * tr(a[i], 0.0, 0.0) * rz(q[i]) * tr(0.0, 0.0, d[i]);
    }
    t * tr(0.0, 0.0, 0.107) * rz(-std::f64::consts::FRAC_PI_4) * tr(0.0, 0.0, 0.1034)
}

/// UR5 standard DH: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); the flange's origin.
fn ur5_dh_origin(q: &[f64]) -> Vector3<f64> {
    use std::f64::consts::FRAC_PI_2 as H;
    let a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
    let al = [H, 0.0, 0.0, H, -H, 0.0];
    let mut t = Matrix4::<f64>::identity();
    for i in 0..6 {
        t = t * rz(q[i]) * tr(0.0, 0.0, d[i]) * tr(a[i], 0.0, 0.0) * rx(al[i]);
    }
    Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

fn random_q<const N: usize>(rng: &mut SmallRng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| rng.random_range(-2.5..2.5))
}

#[test]
fn the_panda_loads_with_its_hand_and_fingers_merged() {
    let p = panda();
    assert_eq!(p.dof(), 7);
    assert_eq!(p.joint_names[0], "panda_joint1");
    assert_eq!(p.joint_names[6], "panda_joint7");
    let efforts: Vec<f64> = p.limits.iter().map(|l| l.effort).collect();
    assert_eq!(efforts, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    assert_eq!((p.limits[3].lower, p.limits[3].upper), (-3.0718, -0.0698));
    // Links 1-7 (Gaz et al.), the hand and two fingers; link 0 is the fixed base.
    let links = 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522;
    let total: f64 = p.bodies.iter().map(|b| b.mass).sum();
    assert!((total - (links + 0.73 + 0.03)).abs() < 1e-12);
    assert!((p.bodies[6].mass - (0.735522 + 0.73 + 0.03)).abs() < 1e-12);
    let u = ur5();
    assert_eq!(u.dof(), 6);
    assert_eq!(u.limits[0].effort, 150.0);
}

#[test]
fn tip_poses_match_the_published_dh_kinematics() {
    let mut rng = SmallRng::seed_from_u64(1);
    let p = panda().chain::<7>().unwrap();
    let u = ur5().chain::<6>().unwrap();
    for _ in 0..100 {
        let q = random_q::<7>(&mut rng);
        let k = p.forward_kinematics(&q);
        let t = panda_dh(q.as_slice());
        let r = t.fixed_view::<3, 3>(0, 0).into_owned();
        let o = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        assert!(
            (k.tip_position - o).norm() <= 1e-12,
            "{} vs {o}",
            k.tip_position
        );
        assert!((k.tip_rotation - r).abs().max() <= 1e-12);
        let q6 = random_q::<6>(&mut rng);
        let k = u.forward_kinematics(&q6);
        let o = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            * ur5_dh_origin(q6.as_slice());
        assert!(
            (k.tip_position - o).norm() <= 1e-12,
            "{} vs {o}",
            k.tip_position
        );
    }
    // The Panda's known zero pose: flange above the base at 0.088, 0, 0.926 m, TCP 0.1034 below.
    let k = p.forward_kinematics(&SVector::zeros());
    assert!((k.tip_position - Vector3::new(0.088, 0.0, 0.926 - 0.1034)).norm() <= 1e-12);
}

fn check_dynamics<const N: usize>(c: &UrdfChain, seed: u64) {
    let chain: Chain<f64, N> = c.chain::<N>().unwrap();
    let mut rng = SmallRng::seed_from_u64(seed);
    let h = 1e-5;
    for case in 0..30 {
        let q = random_q::<N>(&mut rng);
        let qd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let m = chain.evaluate(&q, &qd);
        let zero = SVector::<f64, N>::zeros();
        let t0 = chain.inverse_dynamics(&q, &zero, &zero);
        for j in 0..N {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
            let col = chain.inverse_dynamics(&q, &zero, &e) - t0;
            let d = (m.mass.column(j) - col).abs().max();
            assert!(d <= 1e-10, "{}: case {case}: M column {j}: {d:e}", c.robot);
        }
        let mut jfd = SMatrix::<f64, 6, N>::zeros();
        for j in 0..N {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let (kp, km) = (chain.forward_kinematics(&qp), chain.forward_kinematics(&qm));
            let v = (kp.tip_position - km.tip_position) / (2.0 * h);
            let wx: Matrix3<f64> =
                (kp.tip_rotation - km.tip_rotation) / (2.0 * h) * m.tip_rotation.transpose();
            for (r, x) in [v[0], v[1], v[2], wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]]
                .into_iter()
                .enumerate()
            {
                jfd[(r, j)] = x;
            }
        }
        let d = (m.jacobian - jfd).abs().max();
        assert!(d <= 1e-7, "{}: case {case}: Jacobian {d:e}", c.robot);
        let jp = chain.evaluate(&(q + qd * h), &qd).jacobian;
        let jm = chain.evaluate(&(q - qd * h), &qd).jacobian;
        let d = (m.jdot_qd - (jp - jm) / (2.0 * h) * qd).abs().max();
        assert!(d <= 1e-7, "{}: case {case}: Jdot qd {d:e}", c.robot);
    }
    // Energy along a free motion (tau = 0) under gravity.
    let energy = |q: &SVector<f64, N>, qd: &SVector<f64, N>| {
        let k = chain.forward_kinematics(q);
        let u: f64 = (0..N)
            .map(|i| {
                let com = k.position[i] + k.rotation[i] * Vector3::from(c.bodies[i].com);
                -c.bodies[i].mass * Vector3::from(c.gravity).dot(&com)
            })
            .sum();
        0.5 * qd.dot(&(chain.mass_matrix(q) * qd)) + u
    };
    let f = |q: &SVector<f64, N>, qd: &SVector<f64, N>| {
        chain.forward_dynamics(q, qd, &SVector::zeros()).unwrap()
    };
    let (mut q, mut qd) = (
        random_q::<N>(&mut rng),
        SVector::<f64, N>::from_element(1.0),
    );
    let e0 = energy(&q, &qd);
    let dt = 1e-3;
    for _ in 0..300 {
        let k1 = (qd, f(&q, &qd));
        let k2 = (
            qd + k1.1 * (dt / 2.0),
            f(&(q + k1.0 * (dt / 2.0)), &(qd + k1.1 * (dt / 2.0))),
        );
        let k3 = (
            qd + k2.1 * (dt / 2.0),
            f(&(q + k2.0 * (dt / 2.0)), &(qd + k2.1 * (dt / 2.0))),
        );
        let k4 = (qd + k3.1 * dt, f(&(q + k3.0 * dt), &(qd + k3.1 * dt)));
        q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (dt / 6.0);
        qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (dt / 6.0);
    }
    let e1 = energy(&q, &qd);
    let scale = e0.abs().max(1.0);
    assert!(
        (e1 - e0).abs() / scale <= 1e-7,
        "{}: energy {e0} -> {e1}",
        c.robot
    );
    assert!(
        qd.iter().any(|v| (v - 1.0).abs() > 0.1),
        "{}: the motion must not be trivial",
        c.robot
    );
}

#[test]
fn panda_dynamics_are_consistent_and_conserve_energy() {
    check_dynamics::<7>(&panda(), 2);
}

#[test]
fn ur5_dynamics_are_consistent_and_conserve_energy() {
    check_dynamics::<6>(&ur5(), 3);
}
