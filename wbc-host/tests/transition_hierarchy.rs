//! GHC and RHP with a strict (0/1) priority matrix: what the hierarchy guarantees.
//!
//! * **RHP is HQP**: at every cycle of scenario A's HQP-nullspace closed loop, RHP with
//!   `Psi_kj = 1` for `j <= k` returns the same `x = [qdd; tau]` as the kernel's
//!   HQP-nullspace. Both solve, level by level, the same QP: minimise the level's residual
//!   plus `eps ||x - x*_{k-1}||^2` over the hard set intersected with the higher tasks'
//!   solution set. HQP-nullspace parametrises the step by an orthonormal basis of the
//!   nullspace of the dynamics and the higher tasks (`x = x* + N u`), RHP by the projector
//!   `x = x* + P u`, `u` in R^8, with the dynamics as equality rows: for `u` in the range
//!   of `P` (where the regularised minimiser lies) `||u|| = ||P u||`, so the objectives and
//!   the feasible sets coincide. The two agree to round-off: measured 7.7e-14 relative,
//!   asserted at 1e-9 (`max |x - x_ref| / (1 + |x_ref|_inf)`), far below the 1e-6 at which
//!   the differently regularised HQP-original differs (`scenario_a_crosscheck.rs`).
//! * **Strict hierarchy** (property test, 48 fixed-seed cases over random states and
//!   targets, the setting of `hierarchy_property.rs`): for every task `k`, the residual of
//!   task `k` with all lower tasks present equals its residual when the tasks below `k` are
//!   removed. RHP keeps this with the torque bounds active (the lower levels are solved in
//!   the higher ones' solution set, bounds included); GHC keeps it for the equality tasks
//!   (torque limits 1e9 N m, never active, asserted): each lower copy is projected out of
//!   the higher tasks' row spaces, so it cannot move them. Tolerance `1e-9 (1 + r_k)` on the
//!   squared residual `r_k` (measured <= 5e-13 absolute on residual norms of up to ~1e2):
//!   round-off of the projectors and of 8- to 16-variable QP solves with `cond(H) ~ 1/eps`.
//! * **GHC's hierarchy under active inequality constraints is not strict**: the copies share
//!   the hard constraints of one QP (eq. 18c), so when a torque bound binds, a lower task can
//!   take torque a higher copy would have used. Scenario A's first state shows it (the y
//!   task's squared residual moves by 5 % when the lower tasks are added), while RHP
//!   at the same state stays strict. The paper's Table 3 "strict hierarchy: yes" for GHC holds
//!   for the equality tasks.

mod common;

use common::{rel, restack};
use nalgebra::{Vector3, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use wbc_host::formulation::priority::{GhcPriority, RhpPriority};
use wbc_host::sim::arm::{run_kernel, ArmGhc, ArmRhp, SimOptions, ARM_JOINTS};
use wbc_host::sim::scenario::{Algo, ScenarioA, ScenarioId};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{build_tasks, ArmParams, ArmTasks, TcpReference, ARM_LEVELS};
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;

/// RHP vs HQP-nullspace (module docs).
const RHP_HQP_TOL: f64 = 1e-9;
/// Relative tolerance on a squared residual (module docs).
const HIERARCHY_TOL: f64 = 1e-9;

#[test]
fn rhp_with_strict_psi_equals_hqp_nullspace_every_cycle() {
    let opts = SimOptions::default();
    let r = run_kernel::<f64>(ScenarioId::Fixed, Algo::HqpNullspace, &opts, |_, _, _| {}).unwrap();
    assert_eq!(r.summary.non_optimal_cycles, 0);
    let settings = WbcSettings::<f64>::default();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut rhp = Box::new(ArmRhp::<f64>::new());
    let psi = RhpPriority::strict(4).unwrap();
    let mut worst = (0.0f64, 0usize);
    for (k, s) in r.trajectory[..opts.steps].iter().enumerate() {
        let (q, qd) = (Vector4::from(s.q), Vector4::from(s.qd));
        ScenarioA::tasks(&q, &qd, &[1.0; ARM_LEVELS], &mut ts).unwrap();
        // Warm, as in the closed loop: the working sets carry over from the previous state.
        let rep = rhp.solve(&ts, &psi, &settings, k > 0);
        assert_eq!(rep.status, Status::Optimal, "cycle {k}: {rep:?}");
        assert!(rep.level[..4].iter().all(|l| !l.fallback), "cycle {k}");
        // One row each, the freedom shrinking 7, 6, 5, 4 (the last four: the torques, which
        // the dynamics equalities, not P, tie to qdd).
        let dims: Vec<(u8, u8)> = rep.level[..4]
            .iter()
            .map(|l| (l.rank, l.nullspace_dim))
            .collect();
        assert_eq!(dims, [(1, 7), (1, 6), (1, 5), (1, 4)], "cycle {k}");
        let mut xn = [0.0; 8];
        xn[..4].copy_from_slice(&s.qdd);
        xn[4..].copy_from_slice(&s.tau);
        let d = rel(&xn, rhp.solution());
        assert!(d <= RHP_HQP_TOL, "cycle {k}: RHP vs HQP-nullspace {d:e}");
        if d > worst.0 {
            worst = (d, k);
        }
    }
    eprintln!(
        "RHP vs HQP-nullspace: max {:.2e} at cycle {}",
        worst.0, worst.1
    );
}

/// The arm's hierarchy at a state, with torque limits `tau_max` (all four equal).
fn stack(
    q: [f64; 4],
    qd: [f64; 4],
    target: [f64; 3],
    q_ref: [f64; 4],
    tau_max: Option<f64>,
) -> ArmTasks<f64> {
    let arm = Arm4::<f64>::paper();
    let mut params = ArmParams::<f64>::scenario_a();
    params.q_ref = Vector4::from(q_ref);
    if let Some(t) = tau_max {
        params.tau_max = Vector4::repeat(t);
    }
    let (q, qd) = (Vector4::from(q), Vector4::from(qd));
    let mut ts = ArmTasks::<f64>::with_full_width();
    build_tasks(
        &arm.model(&q, &qd),
        &q,
        &qd,
        &TcpReference::fixed(Vector3::from(target)),
        &params,
        None,
        &[1.0; ARM_LEVELS],
        &mut ts,
    )
    .unwrap();
    ts
}

/// Residual of every task with all tasks present and with the tasks below it removed, for
/// GHC (`ghc = true`) or RHP.
fn residuals(ts: &ArmTasks<f64>, ghc: bool) -> Vec<(f64, f64)> {
    let s = WbcSettings::<f64>::default();
    let solve = |t: &ArmTasks<f64>| -> (Status, Vec<f64>) {
        let r = t.levels();
        if ghc {
            let mut w = Box::new(ArmGhc::<f64>::new(ARM_JOINTS));
            let rep = w.solve(t, &GhcPriority::strict(r).unwrap(), &s, false);
            (rep.status, w.solution().to_vec())
        } else {
            let mut w = Box::new(ArmRhp::<f64>::new());
            let rep = w.solve(t, &RhpPriority::strict(r).unwrap(), &s, false);
            (rep.status, w.solution().to_vec())
        }
    };
    let (st, x) = solve(ts);
    assert_eq!(st, Status::Optimal);
    (0..ts.levels())
        .map(|k| {
            let tk = restack(ts, 0..=k);
            let (st, xk) = solve(&tk);
            assert_eq!(st, Status::Optimal);
            (ts.level_residual(k, &x), tk.level_residual(k, &xk))
        })
        .collect()
}

fn angle() -> std::ops::Range<f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

fn check_case(
    q: [f64; 4],
    qd: [f64; 4],
    target: [f64; 3],
    q_ref: [f64; 4],
) -> Result<(), TestCaseError> {
    // GHC on the equality tasks: torque limits out of reach.
    let free = stack(q, qd, target, q_ref, Some(1e9));
    let s = WbcSettings::<f64>::default();
    let mut w = Box::new(ArmGhc::<f64>::new(ARM_JOINTS));
    w.solve(&free, &GhcPriority::strict(4).unwrap(), &s, false);
    let tau = &w.solution()[4..];
    prop_assert!(tau.iter().all(|t| t.abs() < 1e8), "bound active: {tau:?}");
    for (k, (with_lower, alone)) in residuals(&free, true).into_iter().enumerate() {
        let tol = HIERARCHY_TOL * (1.0 + alone);
        prop_assert!(
            (with_lower - alone).abs() <= tol,
            "GHC task {k}: {alone:e} alone, {with_lower:e} with the lower tasks"
        );
    }
    // RHP with scenario A's torque limits (active in most of these states).
    let bounded = stack(q, qd, target, q_ref, None);
    for (k, (with_lower, alone)) in residuals(&bounded, false).into_iter().enumerate() {
        let tol = HIERARCHY_TOL * (1.0 + alone);
        prop_assert!(
            (with_lower - alone).abs() <= tol,
            "RHP task {k}: {alone:e} alone, {with_lower:e} with the lower tasks"
        );
    }
    Ok(())
}

#[test]
fn lower_tasks_never_change_higher_residuals() {
    let config = Config {
        cases: 48,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x6ec_0b1e),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let strategy = (
        [angle(), angle(), angle(), angle()],
        [-1.0..1.0f64, -1.0..1.0, -1.0..1.0, -1.0..1.0],
        [-2.5..2.5f64, -2.5..2.5, angle()],
        [angle(), angle(), angle(), angle()],
    );
    runner
        .run(&strategy, |(q, qd, target, q_ref)| {
            check_case(q, qd, target, q_ref)
        })
        .unwrap();
}

#[test]
fn ghc_hierarchy_is_not_strict_under_active_bounds() {
    // Scenario A's first cycle: the torque bounds bind (spec).
    let q = ScenarioA::q0::<f64>();
    let ts = stack(
        [q[0], q[1], q[2], q[3]],
        [0.0; 4],
        [0.6, 0.9, 0.0],
        [0.0; 4],
        None,
    );
    let ghc = residuals(&ts, true);
    let rhp = residuals(&ts, false);
    // The y task (second): moved by the theta and posture copies through the shared bounds
    // (measured: 153.3 alone, 145.9 with them, i.e. 5 %; asserted at 1 %).
    let (with_lower, alone) = ghc[1];
    assert!(
        (with_lower - alone).abs() > 1e-2 * alone,
        "GHC y residual {alone:e} alone, {with_lower:e} with the lower tasks"
    );
    for (k, (with_lower, alone)) in rhp.into_iter().enumerate() {
        assert!(
            (with_lower - alone).abs() <= HIERARCHY_TOL * (1.0 + alone),
            "RHP task {k}: {alone:e} vs {with_lower:e}"
        );
    }
}

/// Regression (found by `continuity.rs`): at this state the x, y and theta tasks fix `tau_4`
/// exactly, so the posture level's nullspace direction has a `tau_4` component of round-off
/// size (`-1e-17`) while `tau_4` sits at its bound `-2`. The interval clamped to contain
/// `x*` then ended at 0 and the round-off row forbade the whole direction: HQP-nullspace
/// returned "optimal" with the posture residual 49 695 instead of 49 666 (0.06 % worse, `x`
/// 1.8e-2 off). Projected rows below the rank tolerance are now zero (`reduced.rs`), and
/// HQP-nullspace equals RHP (same QPs) and HQP-original (kernel and Clarabel) again.
#[test]
fn round_off_constraint_rows_do_not_forbid_a_direction() {
    let q = [
        0.34106901152121705,
        -0.34076814839137065,
        -0.446730051360189,
        -0.4280310268569276,
    ];
    let qd = [
        0.16278727701841245,
        -0.19050608383584233,
        0.17779645200291272,
        0.4093839349204047,
    ];
    let target = [
        0.9646477868566168,
        -0.5703152423670549,
        -0.19599865485819445,
    ];
    let q0 = wbc_host::sim::scenario::ScenarioB::q0::<f64>();
    let ts = stack(q, qd, target, [q0[0], q0[1], q0[2], q0[3]], None);
    let s = WbcSettings::<f64>::default();
    let mut hqp = Box::new(wbc_kernel::arm4_control::ArmHqp::<f64>::new());
    assert_eq!(hqp.solve(&ts, &s, false).status, Status::Optimal);
    let xn = hqp.solution().to_vec();
    let mut rhp = Box::new(ArmRhp::<f64>::new());
    let rep = rhp.solve(&ts, &RhpPriority::strict(4).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal);
    assert!(
        rel(rhp.solution(), &xn) <= RHP_HQP_TOL,
        "{:e}",
        rel(rhp.solution(), &xn)
    );
    use wbc_host::formulation::hqp_original::{Backend, HqpOriginal};
    let (xc, levels) = HqpOriginal::new(Backend::Clarabel).solve(&ts, &s, |_, _| {});
    assert!(levels.iter().all(|l| l.status == Status::Optimal));
    // HQP-original regularises differently (O(eps) while a bound binds, 5e-6 relative in
    // scenario_a_crosscheck.rs); the bug was 1.8e-2.
    assert!(
        rel(&xc, &xn) <= 5e-6,
        "HQP-nullspace vs HQP-original {:e}",
        rel(&xc, &xn)
    );
    let (pn, pc) = (ts.level_residual(3, &xn), ts.level_residual(3, &xc));
    assert!(pn <= pc * (1.0 + 1e-6), "posture residual {pn} vs {pc}");
}

/// Reordering by `Psi` alone: RHP with the strict hierarchy of a permutation `perm` (task
/// `perm[0]` highest) equals HQP-nullspace on the stack whose levels are permuted, and GHC
/// with that permutation's `Psi` equals GHC's strict `Psi` on the permuted stack; on the first
/// states of scenario A's HQP-nullspace loop, every permutation of the four tasks (to 1e-9,
/// as above: the same QPs in other coordinates or another order of the copies).
#[test]
fn psi_reorders_tasks_like_a_reordered_stack() {
    let opts = SimOptions {
        steps: 40,
        ..SimOptions::default()
    };
    let r = run_kernel::<f64>(ScenarioId::Fixed, Algo::HqpNullspace, &opts, |_, _, _| {}).unwrap();
    let s = WbcSettings::<f64>::default();
    let mut perms = vec![];
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let p = [a, b, c, d];
                    if (0..4).all(|i| p.contains(&i)) {
                        perms.push(p);
                    }
                }
            }
        }
    }
    assert_eq!(perms.len(), 24);
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut hqp = Box::new(wbc_kernel::arm4_control::ArmHqp::<f64>::new());
    let mut rhp = Box::new(ArmRhp::<f64>::new());
    let mut ghc = Box::new(ArmGhc::<f64>::new(ARM_JOINTS));
    for k in [0, 5, 20, 39] {
        let smp = &r.trajectory[k];
        let (q, qd) = (Vector4::from(smp.q), Vector4::from(smp.qd));
        ScenarioA::tasks(&q, &qd, &[1.0; ARM_LEVELS], &mut ts).unwrap();
        for p in &perms {
            let rank = |j: usize| p.iter().position(|&t| t == j).unwrap();
            let permuted = restack(&ts, p.iter().copied());
            assert_eq!(hqp.solve(&permuted, &s, false).status, Status::Optimal);
            let rpsi = wbc_host::formulation::priority::Psi::from_fn(4, 4, |lev, j| {
                if rank(j) <= lev {
                    1.0
                } else {
                    0.0
                }
            })
            .unwrap();
            let rep = rhp.solve(&ts, &RhpPriority::new(rpsi, 0.0).unwrap(), &s, false);
            assert_eq!(rep.status, Status::Optimal);
            let d = rel(hqp.solution(), rhp.solution());
            assert!(d <= RHP_HQP_TOL, "cycle {k} order {p:?}: RHP vs HQP {d:e}");

            let gpsi = wbc_host::formulation::priority::Psi::from_fn(4, 4, |i, j| {
                if rank(j) < rank(i) {
                    1.0
                } else {
                    0.0
                }
            })
            .unwrap();
            assert_eq!(
                ghc.solve(&ts, &GhcPriority::new(gpsi, 0.0).unwrap(), &s, false)
                    .status,
                Status::Optimal
            );
            let x = ghc.solution().to_vec();
            assert_eq!(
                ghc.solve(&permuted, &GhcPriority::strict(4).unwrap(), &s, false)
                    .status,
                Status::Optimal
            );
            let d = rel(ghc.solution(), &x);
            assert!(
                d <= RHP_HQP_TOL,
                "cycle {k} order {p:?}: GHC by Psi vs by stack {d:e}"
            );
        }
    }
}
