//! The arm controller under hostile inputs: every `ArmController::step` returns a named
//! status and finite torques within `|tau_i| <= tau_max_i`, and never panics.
//!
//! Cases, each for WQP-1, WQP-2 and HQP-nullspace and in `f64` and `f32`:
//! * the stretched arm `q = 0` (singular: the x row of `J` vanishes), standing and moving;
//! * unreachable targets (`x_ref = 5` m, reach 1.7 m), closed loop for 2 s: the arm runs into
//!   the singular stretched pose; under strict priority the saturated TCP task can make the
//!   plant run away (joint speeds of 1e2..1e77 rad/s, depending chaotically on round-off), and
//!   every step must still keep the invariants below;
//! * conflicting tasks: a TCP target with a huge feed-forward acceleration (1e4 m/s^2) against
//!   the torque bounds, and torque limits too weak to hold the arm against gravity (0.5 N m);
//! * NaN and ±Inf in each component of `q` or `qd`, and NaN in the reference;
//! * huge velocities (1e3 .. 1e300 rad/s, beyond the squared-overflow range of each type);
//! * a seeded random sweep mixing all of the above.
//!
//! What is asserted on every step: `report.status` is not `Unsolved`; `tau` and `qdd` are
//! finite; `|tau_i| <= tau_max_i` (which the controller's final clamp guarantees whatever the
//! solve did). Where a step must be `Optimal`, the QP's own torque, before that clamp, is
//! checked too: it keeps the bounds to the solver's feasibility tolerance and the clamp leaves
//! it as it is. A non-finite state or reference gives
//! `Status::InvalidInput` with zero torques (the model and the task targets are not finite,
//! and `build_tasks` refuses them by field). After any refused step the controller is usable
//! again.
//!
//! A finite state of moderate size (`|q|, |qd| <= 1e3`: the closed loops while the plant has
//! not run away, `qd = 50`) gives `Optimal` in `f64` and `f32`:
//! the hard set `{x : [M, -I] x = -c, |tau| <= tau_max}` is never empty (`qdd` is free) and
//! every QP is strictly convex. (f32 used to be allowed `IterationLimit` here: a level QP whose
//! only curvature in some direction is the `eps = 1e-6` regularisation met the solver's f32
//! `singular_tol * max(1, max H_ii) = 1e-6`, so it ran proximal rounds, which can exhaust
//! `max_prox_rounds`. The formulations' f32 `qp.singular_tol` is `1e-7` now, below `eps`.)
//! One exception remains, in `f32` only and only in the unreachable-target loops, where the
//! joint speeds reach 1e2 rad/s: a few level QPs of HQP-nullspace (5 of the 2 x 2000
//! cycles, measured) are reported `Infeasible` by the f32 solver although the same QP widened
//! to f64 is solved (degenerate rows whose intervals were clamped to end at the current
//! point, at f32 round-off of torques ~1e2 N m); that level keeps the solution of the level
//! above (`fallback`), and the torque invariants still hold. There `Infeasible` is accepted,
//! and so is `Inaccurate`: since the theta task's error is wrapped into half a turn (the
//! generic planar task; before, the arm's own code chased `theta_ref - phi_4` over several
//! turns), the loops pass through a state (cycle 1116 of the first target under
//! HQP-nullspace, `qd ~ 84 rad/s`) whose second level QP has almost no curvature in two
//! directions in f32 (entries of `H` ~1e-2 against a gradient of ~50): the f32 solver's
//! proximal rounds end 0.03 outside a row, and it says `Inaccurate` rather than optimal (the
//! same QP in f64 is solved and agrees with Clarabel). The level falls back as above.

use nalgebra::{Vector3, Vector4};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::arm4::deg2rad;
use wbc_kernel::arm4_control::{ArmCommand, ArmController, ArmParams, Priority, TcpReference};
use wbc_kernel::qp::Status;
use wbc_kernel::Real;

fn priorities<T: Real>() -> [Priority<T>; 3] {
    let w = |a: [f64; 4]| {
        Priority::Weighted([T::c(a[0]), T::c(a[1]), T::c(a[2]), T::c(a[3]), T::zero()])
    };
    [
        w([1000.0, 100.0, 10.0, 1.0]),
        w([15.0, 10.0, 5.0, 1.0]),
        Priority::Nullspace,
    ]
}

fn scenario_ref<T: Real>() -> TcpReference<T> {
    TcpReference::fixed(Vector3::new(T::c(0.6), T::c(0.9), T::zero()))
}

fn q0<T: Real>() -> Vector4<T> {
    Vector4::new(
        deg2rad(T::c(90.0)),
        deg2rad(T::c(-45.0)),
        deg2rad(T::c(-45.0)),
        deg2rad(T::c(-45.0)),
    )
}

/// The invariants of every step.
fn check_cmd<T: Real>(cmd: &ArmCommand<T>, tau_max: &Vector4<T>, what: &str) {
    let st = cmd.report.status;
    assert_ne!(st, Status::Unsolved, "{what}: no status");
    for i in 0..4 {
        assert!(
            cmd.tau[i].finite() && cmd.qdd[i].finite(),
            "{what}: non-finite command {cmd:?}"
        );
        assert!(
            cmd.tau[i].abs() <= tau_max[i],
            "{what}: |tau_{i}| = {:e} above {:e}",
            cmd.tau[i].to_f64(),
            tau_max[i].to_f64()
        );
    }
}

/// A refused step: `InvalidInput` and zero torques (and accelerations).
fn check_refused<T: Real>(cmd: &ArmCommand<T>, what: &str) {
    assert!(
        matches!(cmd.report.status, Status::InvalidInput(_)),
        "{what}: expected invalid_input, got {}",
        cmd.report.status
    );
    assert_eq!(cmd.tau, Vector4::zeros(), "{what}");
    assert_eq!(cmd.qdd, Vector4::zeros(), "{what}");
}

/// A finite, moderate input: `Optimal`; with `degenerate_f32`, in f32 `Optimal`,
/// `Infeasible` or `Inaccurate` (the unreachable targets' exception, see the module docs). An optimal step's
/// QP solution `[qdd; tau]` (before the controller's clamp) keeps `|tau_i| <= tau_max_i` to
/// the solver's own bound tolerance `primal_tol * (1 + tau_max_i)` (a bound row has norm 1;
/// doubled, as the reduced QP checks the bound on a row of `Z`, not on `tau` itself) plus
/// `4 eps ||x||_inf`, the round-off of the reconstruction `x = x0 + Z z` of the nullspace
/// methods (a sum of eight products: a few ulps of the largest entry; in f32 at `qd = 50`,
/// where `||x|| ~ 5e4`, that is the larger term). The command is that solution.
fn check_solved<T: Real>(
    ctl: &ArmController<T>,
    pr: Priority<T>,
    cmd: &ArmCommand<T>,
    what: &str,
    degenerate_f32: bool,
) {
    let st = cmd.report.status;
    if T::SINGLE && degenerate_f32 {
        assert!(
            matches!(
                st,
                Status::Optimal | Status::Infeasible | Status::Inaccurate
            ),
            "{what}: {st}"
        );
    } else {
        assert_eq!(st, Status::Optimal, "{what}");
    }
    if st != Status::Optimal {
        return;
    }
    let x = match pr {
        Priority::Weighted(_) => ctl.wqp().solution(),
        Priority::Nullspace => ctl.hqp().solution(),
    };
    assert_eq!(x.len(), 8, "{what}: solution length");
    let primal_tol = ctl.settings.qp.primal_tol.to_f64();
    let x_max = x.iter().fold(0.0f64, |a, v| a.max(v.to_f64().abs()));
    let round_off = 4.0 * T::EPSILON.to_f64() * x_max;
    for i in 0..4 {
        let (tau, lim) = (x[4 + i].to_f64(), ctl.params.tau_max[i].to_f64());
        let tol = 2.0 * primal_tol * (1.0 + lim) + round_off;
        assert!(
            tau.abs() <= lim + tol,
            "{what}: the QP's tau_{i} = {tau:e} breaks the bound {lim:e}; |x| = {x_max:e}"
        );
        assert!(
            (cmd.tau[i].to_f64() - tau).abs() <= tol,
            "{what}: the clamp moved tau_{i} from {tau:e} to {:e}",
            cmd.tau[i].to_f64()
        );
        assert_eq!(cmd.qdd[i], x[i], "{what}: qdd_{i} is not the solution's");
    }
}

/// Largest joint speed (rad/s) and angle (rad) of a *moderate* state, where `check_solved`
/// applies. Beyond it the plant itself has run away (an unreachable target under strict
/// priority can pump energy into the arm faster than the torque bounds remove it, and the
/// Coriolis terms grow with `qd^2`): such states are the "huge velocities" case, where only the
/// invariants of `check_cmd` are asserted. Which cycle (if any) leaves the moderate range is
/// chaotic in the closed loop: round-off differences of 1 ulp change it.
const MODERATE: f64 = 1e3;

/// Closed loop from `q` for `steps` cycles; every step checked, every status optimal while the
/// state is moderate (`degenerate_f32`: see [`check_solved`]); stops if the plant's state is
/// no longer finite.
fn closed_loop<T: Real>(
    ctl: &mut ArmController<T>,
    pr: Priority<T>,
    mut q: Vector4<T>,
    reference: &TcpReference<T>,
    steps: usize,
    what: &str,
    degenerate_f32: bool,
) -> Vector4<T> {
    let dt = T::c(1e-3);
    let mut qd = Vector4::zeros();
    for k in 0..steps {
        let cmd = ctl.step(pr, &q, &qd, reference, None);
        let label = format!("{what}, cycle {k}");
        check_cmd(&cmd, &ctl.params.tau_max, &label);
        let moderate =
            (0..4).all(|i| qd[i].to_f64().abs() <= MODERATE && q[i].to_f64().abs() <= MODERATE);
        if moderate {
            check_solved(ctl, pr, &cmd, &label, degenerate_f32);
        } else if matches!(cmd.report.status, Status::InvalidInput(_)) {
            check_refused(&cmd, &label);
        }
        let model = ctl.arm.model(&q, &qd);
        let Some(qdd) = model.forward_dynamics(&cmd.tau) else {
            // The simulated plant overflowed (a runaway state): the controller's part ends.
            assert!(
                !moderate,
                "{label}: the plant's dynamics failed at a moderate state"
            );
            break;
        };
        qd += qdd * dt;
        q += qd * dt;
    }
    q
}

fn stretched_arm<T: Real>() {
    for pr in priorities::<T>() {
        let mut ctl = ArmController::<T>::scenario_a();
        let tm = ctl.params.tau_max;
        let z = Vector4::<T>::zeros();
        let cmd = ctl.step(pr, &z, &z, &scenario_ref(), None);
        check_cmd(&cmd, &tm, "q = 0");
        check_solved(&ctl, pr, &cmd, "q = 0", false);
        let qd = Vector4::new(T::c(0.5), T::c(-0.5), T::c(0.25), T::zero());
        let cmd = ctl.step(pr, &z, &qd, &scenario_ref(), None);
        check_cmd(&cmd, &tm, "q = 0 moving");
        check_solved(&ctl, pr, &cmd, "q = 0 moving", false);
        // Closed loop out of the singularity towards the scenario target.
        closed_loop(&mut ctl, pr, z, &scenario_ref(), 500, "from q = 0", false);
    }
}

fn unreachable_target<T: Real>() {
    for pr in priorities::<T>() {
        let mut ctl = ArmController::<T>::scenario_a();
        for target in [
            Vector3::new(T::c(5.0), T::c(0.9), T::zero()),
            Vector3::new(T::c(-5.0), T::c(-5.0), T::c(3.0)),
        ] {
            let reference = TcpReference::fixed(target);
            closed_loop(&mut ctl, pr, q0(), &reference, 2000, "unreachable", true);
        }
    }
}

fn conflicting_tasks<T: Real>() {
    for pr in priorities::<T>() {
        // A feed-forward acceleration no torque within the bounds can produce.
        let mut ctl = ArmController::<T>::scenario_a();
        let mut reference = scenario_ref::<T>();
        reference.a = Vector3::new(T::c(1e4), T::c(-1e4), T::c(1e4));
        closed_loop(&mut ctl, pr, q0(), &reference, 200, "huge xdd_ref", false);
        // Torque limits far below gravity: the arm falls, every task is violated.
        let mut params = ArmParams::<T>::scenario_a();
        params.tau_max = Vector4::repeat(T::c(0.5));
        let mut weak = ArmController::new(ctl.arm, params);
        closed_loop(
            &mut weak,
            pr,
            q0(),
            &scenario_ref(),
            1000,
            "weak motors",
            false,
        );
    }
}

fn non_finite_states<T: Real>() {
    let bad = [T::c(f64::NAN), T::INFINITY, -T::INFINITY];
    for pr in priorities::<T>() {
        let mut ctl = ArmController::<T>::scenario_a();
        let tm = ctl.params.tau_max;
        let reference = scenario_ref::<T>();
        // Warm up so that the refusals hit a controller with a working set.
        let cmd = ctl.step(pr, &q0(), &Vector4::zeros(), &reference, None);
        assert_eq!(cmd.report.status, Status::Optimal);
        for v in bad {
            for i in 0..4 {
                let mut q = q0::<T>();
                q[i] = v;
                let cmd = ctl.step(pr, &q, &Vector4::zeros(), &reference, None);
                let what = format!("q[{i}] = {v:?}, {pr:?}");
                check_cmd(&cmd, &tm, &what);
                check_refused(&cmd, &what);
                let mut qd = Vector4::<T>::zeros();
                qd[i] = v;
                let cmd = ctl.step(pr, &q0(), &qd, &reference, None);
                let what = format!("qd[{i}] = {v:?}, {pr:?}");
                check_cmd(&cmd, &tm, &what);
                check_refused(&cmd, &what);
                // The controller recovers at once.
                let cmd = ctl.step(pr, &q0(), &Vector4::zeros(), &reference, None);
                check_cmd(&cmd, &tm, "recovery");
                assert_eq!(cmd.report.status, Status::Optimal, "recovery after {what}");
            }
        }
        // A NaN reference is refused the same way.
        let mut r = reference;
        r.p[1] = T::c(f64::NAN);
        let cmd = ctl.step(pr, &q0(), &Vector4::zeros(), &r, None);
        check_cmd(&cmd, &tm, "NaN reference");
        check_refused(&cmd, "NaN reference");
    }
}

fn huge_velocities<T: Real>() {
    for pr in priorities::<T>() {
        let mut ctl = ArmController::<T>::scenario_a();
        let tm = ctl.params.tau_max;
        for mag in [1e3, 1e6, 1e10, 1e20, 1e40, 1e160, 1e300] {
            for sign in [T::one(), -T::one()] {
                let qd = Vector4::new(T::c(mag), -T::c(mag), T::c(mag), T::c(0.5 * mag)) * sign;
                let cmd = ctl.step(pr, &q0(), &qd, &scenario_ref(), None);
                let what = format!("qd ~ {mag:e}, {pr:?}");
                check_cmd(&cmd, &tm, &what);
                if !(0..4).all(|i| qd[i].finite()) {
                    // 1e40 and above are already infinite in f32.
                    check_refused(&cmd, &what);
                }
                let cmd = ctl.step(pr, &Vector4::zeros(), &qd, &scenario_ref(), None);
                check_cmd(&cmd, &tm, &format!("q = 0, {what}"));
            }
        }
        // Moderately fast motion is an ordinary, solvable cycle.
        let qd = Vector4::repeat(T::c(50.0));
        let cmd = ctl.step(pr, &q0(), &qd, &scenario_ref(), None);
        check_cmd(&cmd, &tm, "qd = 50");
        check_solved(&ctl, pr, &cmd, &format!("qd = 50, {pr:?}"), false);
    }
}

/// Random states mixing ordinary values, extremes and non-finite entries.
fn random_sweep<T: Real>(seed: u64) {
    let pool = [
        0.0,
        1e-300,
        -1e-30,
        0.7,
        -2.5,
        1e3,
        -1e8,
        1e20,
        f64::MAX,
        f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut rng = SmallRng::seed_from_u64(seed);
    for pr in priorities::<T>() {
        let mut ctl = ArmController::<T>::scenario_a();
        let tm = ctl.params.tau_max;
        for n in 0..300 {
            let pick = |rng: &mut SmallRng| {
                if rng.random_bool(0.6) {
                    T::c(rng.random_range(-3.0..3.0))
                } else {
                    T::c(pool[rng.random_range(0..pool.len())])
                }
            };
            let q = Vector4::from_fn(|_, _| pick(&mut rng));
            let qd = Vector4::from_fn(|_, _| pick(&mut rng));
            let p = Vector3::from_fn(|_, _| pick(&mut rng));
            let reference = TcpReference::fixed(p);
            let cmd = ctl.step(pr, &q, &qd, &reference, None);
            let what = format!("sample {n}: q {q:?} qd {qd:?} ref {p:?}, {pr:?}");
            check_cmd(&cmd, &tm, &what);
            let finite =
                (0..4).all(|i| q[i].finite() && qd[i].finite()) && (0..3).all(|i| p[i].finite());
            if !finite {
                check_refused(&cmd, &what);
            }
        }
    }
}

#[test]
fn stretched_arm_f64() {
    stretched_arm::<f64>();
}

#[test]
fn stretched_arm_f32() {
    stretched_arm::<f32>();
}

#[test]
fn unreachable_target_f64() {
    unreachable_target::<f64>();
}

#[test]
fn unreachable_target_f32() {
    unreachable_target::<f32>();
}

#[test]
fn conflicting_tasks_f64() {
    conflicting_tasks::<f64>();
}

#[test]
fn conflicting_tasks_f32() {
    conflicting_tasks::<f32>();
}

#[test]
fn non_finite_states_f64() {
    non_finite_states::<f64>();
}

#[test]
fn non_finite_states_f32() {
    non_finite_states::<f32>();
}

#[test]
fn huge_velocities_f64() {
    huge_velocities::<f64>();
}

#[test]
fn huge_velocities_f32() {
    huge_velocities::<f32>();
}

#[test]
fn random_sweep_f64() {
    random_sweep::<f64>(0xa4_0001);
}

#[test]
fn random_sweep_f32() {
    random_sweep::<f32>(0xa4_0002);
}

/// Regression (was a bug), QP level: a 1-variable level QP of HQP-nullspace in f32 (the posture
/// level of the cycle at `q0`, `qd = 50` rad/s, exported from `step_with` and widened to f64
/// exactly). `u = 0` satisfies every row exactly (the intervals were clamped to contain the
/// current point), but the feasible set is the single point `{0}` (rows 1 and 2 bound `u`
/// from opposite sides at 0) and the unconstrained minimiser is `u = -2.5e4`. The f32 solver
/// reported `Infeasible`, which its `Status` contract reserves for constraints without a
/// common point; the f64 solver on the same data returns `u = 0` (test below). Cause: the
/// primal tolerance `1e-5 (1 + |b| / ||a||)` is absolute here (`b = 0`) while the iterate
/// carried an f32 round-off of `ulp(2.5e4) ~ 2e-3`. The solver now refines the working set
/// before declaring a dependent constraint infeasible.
#[test]
fn f32_qp_with_a_single_feasible_point_is_solved() {
    let st = degenerate_level_qp::<f32>();
    assert_eq!(st.0, Status::Optimal);
}

/// The same QP in f64 is solved: `u = 0`.
#[test]
fn degenerate_level_qp_f64() {
    let (st, u) = degenerate_level_qp::<f64>();
    assert_eq!(st, Status::Optimal);
    assert!(u.abs() <= 1e-6, "u = {u:e}");
}

fn degenerate_level_qp<T: Real>() -> (Status, f64) {
    use wbc_kernel::qp::{QpProblem, QpSolver, Settings};
    let rows: [(f64, f64, f64); 4] = [
        (-0.013195157051086426, 0.0, 300.0),
        (0.04311857745051384, -160.00563049316406, 0.0),
        (0.011262599378824234, 0.0, 16.00298500061035),
        (
            -1.7345882952213287e-8,
            -3.9997920989990234,
            0.00020778179168701172,
        ),
    ];
    let mut p = QpProblem::<T, 1, 4>::new(1, 4).unwrap();
    p.set_hessian_sym(0, 0, T::c(0.9978408217430115)).unwrap();
    p.linear_mut()[0] = T::c(25189.205078125);
    for (i, (a, lo, hi)) in rows.iter().enumerate() {
        p.set_row(i, &[T::c(*a)], T::c(*lo), T::c(*hi)).unwrap();
    }
    assert_eq!(
        p.max_violation(&[T::zero()]),
        T::zero(),
        "u = 0 is feasible"
    );
    let mut s = QpSolver::<T, 1, 4>::new();
    let info = s.solve(&p, &Settings::default());
    (info.status, s.solution()[0].to_f64())
}

/// Regression (was a bug), controller level: one `f32` HQP-nullspace step from scenario A's
/// start pose with `qd = 50` rad/s on every joint (30 rad/s too) ended `Infeasible` on the
/// posture level (the fallback keeps `x*` of the level above, so the torques are still safe);
/// the `f64` controller solves the same step (`huge_velocities_f64`). Two causes combine:
/// the f32 QP above, and the retry's `infeasible_relax = 1e-5` being below the f32 resolution
/// of the torques (`ulp(150 N m) ~ 1.5e-5`), so the retry cannot widen the clamped rows.
#[test]
fn f32_hqp_at_high_speed_is_solved() {
    let mut ctl = ArmController::<f32>::scenario_a();
    let cmd = ctl.step(
        Priority::Nullspace,
        &q0(),
        &Vector4::repeat(50.0),
        &scenario_ref(),
        None,
    );
    assert_eq!(cmd.report.status, Status::Optimal, "{:?}", cmd.report);
}
