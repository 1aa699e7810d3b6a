//! Scenario B (spec, "Scenario B"): the joint-1 limit with a continuous priority transition,
//! WQP-1, GHC, RHP-1 and RHP-2 over the full 10 s.
//!
//! * The reference: `p0 = tcp(q0)` and `p1` as the spec prints them (7 significant digits:
//!   compared to 5e-8), and the velocity and acceleration references are the derivatives of
//!   the position reference (central differences at 1e-6 s: `O(h^2)` error ~1e-12, compared to
//!   1e-7).
//! * **q1 stays within [-15, 15] deg** for GHC, RHP-1 and RHP-2 at every cycle: the hard
//!   limits themselves, no tolerance (measured minimum -13.08 deg: the buffer zone keeps it
//!   1.9 deg inside).
//! * **The alpha trace is continuous**: alpha (eq. 35) is piecewise linear in `q1` with slope
//!   `1 / beta`, so between cycles `|alpha_{k+1} - alpha_k| <= |q1_{k+1} - q1_k| / beta`
//!   (plus 1e-12 for round-off); the per-cycle change is also at most `dt max|qd1| / beta`.
//! * No non-finite value anywhere in the trajectory, every cycle optimal.
//! * The paper's qualitative results (Sect. 4.2, Fig. 10-11): the limit task activates in
//!   every run; RHP-1 still tracks every TCP task (final errors < 1e-6) while GHC does not
//!   (> 1e-3, the clipping the paper describes); RHP-2 has an orientation error (> 1e-2, the
//!   conflict on its fourth level) and a smaller posture error than RHP-1.

use nalgebra::Vector4;
use wbc_host::sim::arm::{run, ArmControl, SimOptions, SimResult};
use wbc_host::sim::scenario::{Algo, ScenarioB, ScenarioId};
use wbc_kernel::arm4::Arm4;
use wbc_kernel::qp::Status;

fn run_b(algo: Algo) -> SimResult {
    run(ScenarioId::Transition, algo, &SimOptions::default()).unwrap()
}

#[test]
fn reference_matches_the_spec() {
    let p0 = ScenarioB::reference::<f64>(0.0).p;
    let p1 = ScenarioB::reference::<f64>(10.0).p;
    let spec0 = [1.5298645, -0.4996507, -1.0297443];
    let spec1 = [1.0681045, -1.1385746, -0.8377580];
    let arm = Arm4::<f64>::paper();
    let tcp0 = arm.tcp(&ScenarioB::q0());
    for i in 0..3 {
        assert!((p0[i] - spec0[i]).abs() < 5e-8, "p0[{i}] = {}", p0[i]);
        assert!((p1[i] - spec1[i]).abs() < 5e-8, "p1[{i}] = {}", p1[i]);
        assert_eq!(p0[i], tcp0[i], "p0 is tcp(q0)");
    }
    let h = 1e-6;
    for t in [0.3, 1.0, 2.0, 3.7] {
        let (m, c, p) = (
            ScenarioB::reference::<f64>(t - h),
            ScenarioB::reference::<f64>(t),
            ScenarioB::reference::<f64>(t + h),
        );
        for i in 0..3 {
            let v = (p.p[i] - m.p[i]) / (2.0 * h);
            let a = (p.v[i] - m.v[i]) / (2.0 * h);
            assert!((v - c.v[i]).abs() < 1e-7, "v at {t}: {v} vs {}", c.v[i]);
            assert!((a - c.a[i]).abs() < 1e-7, "a at {t}: {a} vs {}", c.a[i]);
        }
    }
    let after = ScenarioB::reference::<f64>(4.5);
    assert_eq!(after.p, ScenarioB::reference::<f64>(10.0).p);
    assert!(after.v.iter().chain(after.a.iter()).all(|v| *v == 0.0));
}

fn check_run(r: &SimResult, limits_hold: bool) {
    let name = r.algo.name();
    let lim = ScenarioB::limit::<f64>();
    let cycles = r.summary.cycles;
    assert_eq!(cycles, 10_000);
    assert_eq!(r.summary.non_optimal_cycles, 0, "{name}");
    for (k, s) in r.trajectory.iter().enumerate() {
        let extra = [s.alpha, s.limit_target];
        let all =
            s.q.iter()
                .chain(&s.qd)
                .chain(&s.qdd)
                .chain(&s.tau)
                .chain(&s.tcp)
                .chain(&s.acc_loss)
                .chain(&extra);
        assert!(all.into_iter().all(|v| v.is_finite()), "{name} cycle {k}");
        if k < cycles {
            assert_eq!(s.status, Status::Optimal, "{name} cycle {k}");
        }
        if limits_hold {
            assert!(
                s.q[0] >= lim.lo && s.q[0] <= lim.hi,
                "{name} cycle {k}: q1 = {} deg",
                s.q[0].to_degrees()
            );
        }
        // alpha of the recorded state, and its continuity along the trajectory.
        assert_eq!(s.alpha, lim.activation(s.q[0]), "{name} cycle {k}");
        if let Some(n) = r.trajectory.get(k + 1) {
            let da = (n.alpha - s.alpha).abs();
            let dq = (n.q[0] - s.q[0]).abs();
            assert!(
                da <= dq / lim.beta + 1e-12,
                "{name} cycle {k}: alpha jumps by {da} for dq1 = {dq}"
            );
        }
    }
    let q1: Vec<f64> = r.trajectory.iter().map(|s| s.q[0].to_degrees()).collect();
    let min = q1.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = q1.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(r.summary.q1_min_deg, min);
    assert_eq!(r.summary.q1_max_deg, max);
    let last = r.trajectory.last().unwrap();
    assert_eq!(r.summary.alpha_final, Some(lim.activation(last.q[0])));
    assert!(
        r.trajectory.iter().any(|s| s.alpha > 0.0),
        "{name}: the limit task never activated"
    );
}

#[test]
fn transition_runs_keep_the_limit_and_match_the_paper() {
    let runs: Vec<SimResult> = [Algo::Wqp1, Algo::Ghc, Algo::Rhp1, Algo::Rhp2]
        .into_iter()
        .map(run_b)
        .collect();
    for r in &runs {
        // WQP has no hard priority for the limit; the spec asks it of the transitions only.
        check_run(r, r.algo != Algo::Wqp1);
    }
    let get = |a: Algo| &runs.iter().find(|r| r.algo == a).unwrap().summary;
    let (ghc, r1, r2) = (get(Algo::Ghc), get(Algo::Rhp1), get(Algo::Rhp2));
    let tcp =
        |e: &wbc_host::sim::output::StaticError| e.dx.abs().max(e.dy.abs()).max(e.dtheta.abs());
    assert!(tcp(&r1.static_error) < 1e-6, "RHP-1 {:?}", r1.static_error);
    assert!(tcp(&ghc.static_error) > 1e-3, "GHC {:?}", ghc.static_error);
    assert!(
        r2.static_error.dtheta.abs() > 1e-2,
        "RHP-2 {:?}",
        r2.static_error
    );
    assert!(
        r2.static_error.posture_norm < r1.static_error.posture_norm,
        "RHP-2 posture {} vs RHP-1 {}",
        r2.static_error.posture_norm,
        r1.static_error.posture_norm
    );
    for s in [ghc, r1, r2] {
        let a = s.alpha_final.unwrap();
        assert!(a > 0.0 && a < 1.0, "{}: alpha_final {a}", s.algo);
    }
}

/// `ArmControl` (the controller the benchmarks and bindings use) is the simulation's
/// controller: stepping it along a recorded trajectory gives the recorded torques bit for bit,
/// warm as in the loop, and cold after `forget_warm_start` within the solver's tolerance.
#[test]
fn arm_control_replays_the_simulation() {
    let opts = SimOptions {
        steps: 3500,
        ..SimOptions::default()
    };
    for algo in [Algo::Wqp1, Algo::Ghc, Algo::Rhp1, Algo::Rhp2] {
        let r = run(ScenarioId::Transition, algo, &opts).unwrap();
        let mut ctl = ArmControl::<f64>::new(ScenarioId::Transition, algo).unwrap();
        for s in &r.trajectory[..opts.steps] {
            let out = ctl.step(s.t, &Vector4::from(s.q), &Vector4::from(s.qd));
            assert_eq!(out.tau, Vector4::from(s.tau), "{algo:?} at t = {}", s.t);
        }
        let s = &r.trajectory[3400];
        ctl.forget_warm_start();
        let cold = ctl.step(s.t, &Vector4::from(s.q), &Vector4::from(s.qd));
        let d = (cold.tau - Vector4::from(s.tau)).amax();
        assert!(d < 1e-9, "{algo:?}: cold step differs by {d:e}");
    }
    assert!(ArmControl::<f64>::new(ScenarioId::Fixed, Algo::HqpOriginal).is_err());
    assert!(ArmControl::<f64>::new(ScenarioId::Fixed, Algo::Rhp1).is_err());
}

/// A task whose priority entries make it vanish costs nothing: with `alpha = 0` GHC's limit
/// task has a zero projector (its row of (33) is all ones and the other tasks span the joint
/// space), so the QP has 4 copies of 4 variables, not 5; once `alpha > 0` it has 5. RHP-1's
/// level 0 holds only the limit (eq. 33's first row is zero), so with `alpha = 0` it is skipped
/// and four level QPs are solved per cycle, five once the limit is active.
#[test]
fn vanished_tasks_cost_no_qp() {
    let opts = SimOptions {
        steps: 3400,
        ..SimOptions::default()
    };
    for (algo, before, after) in [(Algo::Ghc, (1, 16), (1, 20)), (Algo::Rhp1, (4, 8), (5, 8))] {
        let mut per_cycle: Vec<(usize, usize)> = vec![(0, 0); opts.steps];
        let mut obs = |k: usize, _lev: usize, qp: &wbc_host::dense::DenseQp, _x: &[f64]| {
            per_cycle[k].0 += 1;
            per_cycle[k].1 = per_cycle[k].1.max(qp.n);
        };
        let r =
            wbc_host::sim::arm::run_arm::<f64>(ScenarioId::Transition, algo, &opts, Some(&mut obs))
                .unwrap();
        for (k, s) in r.trajectory[..opts.steps].iter().enumerate() {
            let want = if s.alpha > 0.0 { after } else { before };
            assert_eq!(per_cycle[k], want, "{algo:?} cycle {k}, alpha {}", s.alpha);
        }
        assert!(r.trajectory[..opts.steps].iter().any(|s| s.alpha > 0.0));
    }
}

/// `forget_warm_start` makes the whole controller cold, also the RHP level that a step
/// skips: replaying RHP-1 a second time after it gives the recorded torques bit for bit,
/// through cycle 3118 where the limit's level is first solved (found by the formulations
/// benchmark: that level warm-started from the previous replay's working set).
#[test]
fn forget_warm_start_resets_every_level() {
    let opts = SimOptions {
        steps: 3300,
        ..SimOptions::default()
    };
    let r = run(ScenarioId::Transition, Algo::Rhp1, &opts).unwrap();
    let mut ctl = ArmControl::<f64>::new(ScenarioId::Transition, Algo::Rhp1).unwrap();
    for pass in 0..2 {
        ctl.forget_warm_start();
        for s in &r.trajectory[..opts.steps] {
            let out = ctl.step(s.t, &Vector4::from(s.q), &Vector4::from(s.qd));
            assert_eq!(out.tau, Vector4::from(s.tau), "pass {pass} at t = {}", s.t);
        }
    }
}
