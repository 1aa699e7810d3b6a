//! The qualitative results of the paper's Table 2 on scenario A (spec `arm4.md`), and the
//! sanity of each run's `Summary`.
//!
//! Measured (this build, `cargo test ... -- --nocapture` prints the table), static errors at
//! t = 10 s (reference minus actual):
//!
//! | algorithm | dx | dy | dtheta | `||dq||_2` | max iterations per level QP |
//! |---|---|---|---|---|---|
//! | WQP-1 | -6.4e-4 | -6.6e-3 | 4.6e-2 | 2.4698 | 1 (one QP) |
//! | WQP-2 | -4.2e-2 | -6.2e-2 | 7.3e-2 | 2.3330 | 1 (one QP) |
//! | HQP-original | -7.8e-8 | 3.8e-8 | -2.0e-8 | 2.4950 | 4, 6, 7, 8 |
//! | HQP-nullspace | -7.8e-8 | 3.8e-8 | -2.0e-8 | 2.4950 | 0, 1, 1, 1 |
//!
//! The hierarchical residue of ~1e-7 is the `eps = 1e-6` regularisation's bias at the
//! equilibrium (`Kp e ~ eps |x*_0| / sigma^2`), hence the `1e-6` "zero static error" bound.
//! The paper's posture error is 2.375; the spec's model and eps give 2.495 (its final HQP pose
//! (1.727, -0.130, -1.786, 0.189) has exactly that norm), so the posture is checked against the
//! spec, and Table 2's ordering (WQP-2 < WQP-1 < hierarchical) is checked qualitatively.
//!
//! **Iteration bounds** (working-set changes of one QP, over all 10 000 cycles). The runs are
//! deterministic: the kernel runs are replayed step by step on a second controller and must
//! reproduce every command bit for bit. The bounds are derived, not measured: the only
//! inequality rows of these QPs are the four torque bounds, and a solve that adds and drops
//! each of them at most once (no revisit, which is what the cycling guard and the dual
//! method's monotone objective give on these problems) makes at most 8 changes for them. So:
//! WQP-1, WQP-2 (warm, no equality rows left after the reduction) `<= 8`; HQP-nullspace
//! (warm per level, equalities eliminated) `<= 8` on every level; HQP-original (cold; its
//! level-`k` QP also adds its `4 + k - 1` equality rows, the dynamics and the fixed higher
//! tasks, once each) `<= 8 + 3 + k`, i.e. 12, 13, 14, 15. A violation means a torque bound was
//! revisited: cycling or a wasted warm start.

use nalgebra::Vector4;
use wbc_host::formulation::hqp_original::{Backend, HqpOriginal};
use wbc_host::sim::arm::{run, SimOptions, SimResult};
use wbc_host::sim::scenario::{Algo, ScenarioA, ScenarioId};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{ArmController, ArmParams, ArmTasks, Priority, ARM_LEVELS};
use wbc_kernel::report::WbcSettings;

/// The spec's final HQP pose, given to 3 decimals (so it carries up to 5e-4 rounding).
const SPEC_POSE: [f64; 4] = [1.727, -0.130, -1.786, 0.189];

/// Per-level maxima of the iterations, replaying a kernel run on a fresh controller; asserts
/// that the replay reproduces every command exactly.
fn replay_kernel(algo: Algo, r: &SimResult) -> Vec<u32> {
    let priority = match algo {
        Algo::Wqp1 => Priority::Weighted(ScenarioA::wqp1()),
        Algo::Wqp2 => Priority::Weighted(ScenarioA::wqp2()),
        _ => Priority::Nullspace,
    };
    let mut ctl = ArmController::<f64>::scenario_a();
    let reference = ScenarioA::reference::<f64>();
    let mut max = Vec::new();
    for (k, s) in r.trajectory[..r.summary.cycles].iter().enumerate() {
        let cmd = ctl.step(
            priority,
            &Vector4::from(s.q),
            &Vector4::from(s.qd),
            &reference,
            None,
        );
        assert_eq!(cmd.tau, Vector4::from(s.tau), "{algo:?} cycle {k}");
        assert_eq!(cmd.qdd, Vector4::from(s.qdd), "{algo:?} cycle {k}");
        assert_eq!(cmd.report.max_level_iterations, s.iterations);
        let per_level: Vec<u32> = match priority {
            Priority::Weighted(_) => vec![cmd.report.iterations],
            Priority::Nullspace => (0..cmd.report.levels)
                .map(|l| cmd.report.level[l].iterations)
                .collect(),
        };
        max.resize(per_level.len().max(max.len()), 0);
        for (m, i) in max.iter_mut().zip(per_level) {
            *m = (*m).max(i);
        }
    }
    max
}

/// Per-level maxima of HQP-original (kernel backend) over the states of its own run.
fn replay_original(r: &SimResult) -> Vec<u32> {
    let settings = WbcSettings::<f64>::default();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut h = HqpOriginal::new(Backend::Kernel);
    let mut max = vec![0u32; 4];
    for (k, s) in r.trajectory[..r.summary.cycles].iter().enumerate() {
        let (q, qd) = (Vector4::from(s.q), Vector4::from(s.qd));
        ScenarioA::tasks(&q, &qd, &[1.0; ARM_LEVELS], &mut ts).unwrap();
        let (x, levels) = h.solve(&ts, &settings, |_, _| {});
        assert_eq!(levels.len(), 4);
        assert_eq!(&x[..4], &s.qdd, "cycle {k}: replay differs");
        for (m, l) in max.iter_mut().zip(&levels) {
            *m = (*m).max(l.iterations);
        }
    }
    max
}

/// Everything a summary must agree with in its own trajectory.
fn check_summary(algo: Algo, r: &SimResult) {
    let s = &r.summary;
    let arm = Arm4::<f64>::paper();
    let tau_max = ArmParams::<f64>::scenario_a().tau_max;
    assert_eq!(s.scenario, "fixed");
    assert_eq!(s.algo, algo.name());
    assert_eq!(s.scalar, "f64");
    assert_eq!(s.cycles, 10_000);
    assert_eq!(
        r.trajectory.len(),
        s.cycles + 1,
        "one row per cycle + final"
    );
    assert_eq!(s.non_optimal_cycles, 0, "{algo:?}");
    let last = r.trajectory.last().unwrap();
    assert!((last.t - 10.0).abs() < 1e-9);
    assert_eq!(s.q_final, last.q);
    assert!(s.q_final.iter().all(|v| v.is_finite()));
    // Static errors are reference minus actual at q_10000 (q_ref = 0).
    let tcp = arm.tcp(&Vector4::from(s.q_final));
    let e = &s.static_error;
    assert!((e.dx - (0.6 - tcp[0])).abs() < 1e-12);
    assert!((e.dy - (0.9 - tcp[1])).abs() < 1e-12);
    assert!((e.dtheta - (0.0 - tcp[2])).abs() < 1e-12);
    assert!((e.posture_norm - Vector4::from(s.q_final).norm()).abs() < 1e-12);
    // Iterations and limit activity agree with the per-cycle rows.
    let cycles = &r.trajectory[..s.cycles];
    assert_eq!(
        s.max_iterations,
        cycles.iter().map(|c| c.iterations).max().unwrap()
    );
    let active: Vec<usize> = cycles
        .iter()
        .enumerate()
        .filter(|(_, c)| (0..4).any(|i| c.tau[i].abs() >= tau_max[i] - 1e-7))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(s.torque_limit_active_cycles, active.len());
    // The bounds bind, and only in the first tens of milliseconds (spec).
    assert!(!active.is_empty(), "{algo:?}: no torque bound ever active");
    assert!(active.iter().all(|&k| k < 100), "{algo:?}: {active:?}");
    for c in cycles {
        assert!(c.status.is_optimal());
        for i in 0..4 {
            assert!(c.tau[i].abs() <= tau_max[i], "{algo:?} at t = {}", c.t);
        }
    }
}

#[test]
fn table2_qualitative_results() {
    let opts = SimOptions::default();
    let table = [
        Algo::Wqp1,
        Algo::Wqp2,
        Algo::HqpOriginal,
        Algo::HqpNullspace,
    ];
    let runs: Vec<(Algo, SimResult)> = table
        .iter()
        .map(|&a| (a, run(ScenarioId::Fixed, a, &opts).unwrap()))
        .collect();
    for (algo, r) in &runs {
        check_summary(*algo, r);
    }
    let get = |a: Algo| &runs.iter().find(|(b, _)| *b == a).unwrap().1;
    let (w1, w2) = (get(Algo::Wqp1), get(Algo::Wqp2));
    let (ho, hn) = (get(Algo::HqpOriginal), get(Algo::HqpNullspace));

    // Hierarchical methods: zero static error on x, y, theta.
    for r in [ho, hn] {
        let e = &r.summary.static_error;
        for (v, what) in [(e.dx, "dx"), (e.dy, "dy"), (e.dtheta, "dtheta")] {
            assert!(v.abs() < 1e-6, "{}: {what} = {v:e}", r.summary.algo);
        }
        for i in 0..4 {
            let d = (r.summary.q_final[i] - SPEC_POSE[i]).abs();
            assert!(
                d < 1e-3,
                "{}: q_{} off the spec pose by {d}",
                r.summary.algo,
                i + 1
            );
        }
    }
    // ... and the same posture error, indeed the same trajectory (the two forms differ by
    // <= 3e-4 N m during the first 21 cycles, which the stable closed loop damps out).
    let (po, pn) = (
        ho.summary.static_error.posture_norm,
        hn.summary.static_error.posture_norm,
    );
    assert!((po - pn).abs() < 1e-6, "{po} vs {pn}");
    let spec_norm = SPEC_POSE.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((pn - spec_norm).abs() < 1e-3, "{pn} vs spec {spec_norm}");
    let dq = ho
        .trajectory
        .iter()
        .zip(&hn.trajectory)
        .flat_map(|(a, b)| (0..4).map(move |i| (a.q[i] - b.q[i]).abs()))
        .fold(0.0, f64::max);
    assert!(
        dq < 1e-6,
        "HQP-original and HQP-nullspace trajectories differ by {dq}"
    );

    // WQP: no zero-error guarantee, and the flatter weights (WQP-2) are worse on the
    // high-priority tasks.
    let (e1, e2) = (&w1.summary.static_error, &w2.summary.static_error);
    assert!(e1.dy.abs() > 1e-4, "WQP-1 dy = {:e}", e1.dy);
    assert!(e2.dx.abs() > e1.dx.abs(), "{e1:?} / {e2:?}");
    assert!(e2.dy.abs() > e1.dy.abs(), "{e1:?} / {e2:?}");
    // Table 2's posture ordering: what WQP gives up on the tasks it gains on the posture.
    assert!(
        e2.posture_norm < e1.posture_norm && e1.posture_norm < pn,
        "{} < {} < {pn} expected",
        e2.posture_norm,
        e1.posture_norm
    );

    // Iteration bounds (module docs): every torque bound added and dropped at most once.
    const TORQUE_CHANGES: u32 = 2 * 4;
    for r in [w1, w2, hn] {
        assert!(
            r.summary.max_iterations <= TORQUE_CHANGES,
            "{}: {} iterations",
            r.summary.algo,
            r.summary.max_iterations
        );
    }
    for (algo, r) in [(Algo::Wqp1, w1), (Algo::Wqp2, w2)] {
        let m = replay_kernel(algo, r);
        assert_eq!(m.len(), 1);
        assert!(m[0] <= TORQUE_CHANGES, "{algo:?}: {m:?}");
        assert_eq!(m[0], r.summary.max_iterations);
    }
    let m = replay_kernel(Algo::HqpNullspace, hn);
    assert_eq!(m.len(), 4);
    assert!(
        m.iter().all(|&i| i <= TORQUE_CHANGES),
        "HQP-nullspace per level {m:?}"
    );
    assert_eq!(*m.iter().max().unwrap(), hn.summary.max_iterations);
    let m = replay_original(ho);
    for (k, &i) in m.iter().enumerate() {
        // Level k + 1: the 4 dynamics rows and k fixed task rows, each added once.
        let bound = TORQUE_CHANGES + 4 + k as u32;
        assert!(
            i <= bound,
            "HQP-original level {}: {i} > {bound} ({m:?})",
            k + 1
        );
    }
    assert_eq!(*m.iter().max().unwrap(), ho.summary.max_iterations);
    eprintln!(
        "{}",
        wbc_host::sim::output::table2(
            &runs
                .iter()
                .map(|(_, r)| r.summary.clone())
                .collect::<Vec<_>>()
        )
    );
}

/// The transition-capable methods and the baseline in scenario A (the rest of Table 2 and
/// Fig. 6):
///
/// * RHP with its strict `Psi` is HQP: its closed loop follows HQP-nullspace's to 1e-9 rad
///   (the per-cycle solutions agree to 7.7e-14 relative, `transition_hierarchy.rs`, and the
///   stable loop does not amplify that);
/// * GHC meets x and y at 10 s (< 1e-6) and converges on theta more slowly than HQP (the
///   paper's remark on Fig. 6(c): the orientation settles late), within 5e-3 rad at 10 s,
///   towards the same pose: ||dq|| within 1e-2 rad of HQP's;
/// * "no priority" (each task alone, summed) misses every TCP task by more than 0.1 (m or
///   rad) but, not giving up the posture for them, keeps a posture error below HQP's.
#[test]
fn ghc_rhp_and_no_priority_in_scenario_a() {
    let opts = SimOptions::default();
    let get = |a: Algo| run(ScenarioId::Fixed, a, &opts).unwrap();
    let (hn, ghc, rhp, np) = (
        get(Algo::HqpNullspace),
        get(Algo::Ghc),
        get(Algo::Rhp),
        get(Algo::NoPriority),
    );
    for r in [&hn, &ghc, &rhp, &np] {
        assert_eq!(r.summary.non_optimal_cycles, 0, "{}", r.summary.algo);
    }
    let dq = hn
        .trajectory
        .iter()
        .zip(&rhp.trajectory)
        .flat_map(|(a, b)| (0..4).map(move |i| (a.q[i] - b.q[i]).abs()))
        .fold(0.0, f64::max);
    assert!(
        dq < 1e-9,
        "RHP and HQP-nullspace trajectories differ by {dq:e}"
    );
    let (eg, eh, en) = (
        &ghc.summary.static_error,
        &hn.summary.static_error,
        &np.summary.static_error,
    );
    assert!(eg.dx.abs() < 1e-6 && eg.dy.abs() < 1e-6, "GHC {eg:?}");
    assert!(
        eg.dtheta.abs() < 5e-3 && eg.dtheta.abs() > eh.dtheta.abs(),
        "GHC {eg:?} vs HQP {eh:?}"
    );
    assert!((eg.posture_norm - eh.posture_norm).abs() < 1e-2);
    assert!(
        en.dx.abs() > 0.1 && en.dy.abs() > 0.1 && en.dtheta.abs() > 0.1,
        "no priority {en:?}"
    );
    assert!(en.posture_norm < eh.posture_norm);
}
