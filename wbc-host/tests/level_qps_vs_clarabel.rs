//! Every cycle of both scenarios: each QP the host formulations solved on the kernel's solver
//! (GHC's one QP, every RHP level, every no-priority task QP, scenario B's WQP-1), exported as
//! it was solved, is solved again by Clarabel and the two solutions compared.
//!
//! What is compared, and why not only `x`: Clarabel stops at a relative gap of 1e-10 (1e-7
//! after its reduced-accuracy fallback), and directions that only the regularisation
//! `eps = 1e-6` curves (GHC's copies in the nullspaces of their projectors, RHP's `u` in the
//! nullspace of `P`) are then resolved only to `sqrt(2 gap / eps)`: measured up to 0.2 of
//! `|z|` for GHC, while the objectives agree to 3e-8. Those directions do not move the robot
//! (`P_i z_i`, `P u` do not see them). So, for every QP:
//!
//! * **the kernel is optimal**: its objective is never above Clarabel's by more than
//!   `1e-12 (1 + |f|)` (measured <= 2.3e-14; Clarabel's points are feasible to 5e-14, so they
//!   cannot undercut the true optimum by more than that times a multiplier) plus the round-off
//!   of evaluating the two objectives in f64, `n eps` times the size of their terms
//!   `1/2 |x|'|H||x| + |f|'|x|` each (RHP's levels reach `|x| ~ 6e3` along directions only
//!   the regularisation curves, where that is `1e-8`, far above `1e-12 (1 + |f|)`);
//! * **the kernel is feasible**: every bound and row within `1e-9` (measured 1.8e-14);
//! * **the two solutions are the same point in the QP's own metric**: for a strictly convex QP
//!   with optimum `z*`, every feasible `z` has `f(z) - f(z*) >= 1/2 |z - z*|_H^2`, so
//!   `|z_clarabel - z_kernel|_H <= sqrt(2 (f_clarabel - f_kernel))` (asserted with 1 %
//!   for round-off, and `1e-12 (1 + |f|)` and the evaluation round-off added to the gap;
//!   measured ratio <= 0.99999);
//! * where every direction is curved by a task (WQP-1, the no-priority task QPs), also
//!   `max_i |z_i - z_ref_i| / (1 + |z_ref|_inf) <= 1e-6`, the project's cross-check tolerance
//!   (`scenario_a_crosscheck.rs`; measured 2.3e-13 and 3.2e-7).

mod common;

use common::rel;
use wbc_host::clarabel_qp;
use wbc_host::dense::DenseQp;
use wbc_host::sim::arm::{run_arm, SimOptions};
use wbc_host::sim::scenario::{Algo, ScenarioId};

/// `sqrt(d' H d)` for `d = a - b`.
fn h_norm(qp: &DenseQp, a: &[f64], b: &[f64]) -> f64 {
    let n = qp.n;
    let d: Vec<f64> = a.iter().zip(b).map(|(p, q)| p - q).collect();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += d[i] * qp.h[i * n + j] * d[j];
        }
    }
    s.max(0.0).sqrt()
}

/// The size of the terms of the objective at `x`: `1/2 |x|'|H||x| + |f|'|x|` (its
/// evaluation in floating point is exact to `n eps` times this).
fn objective_terms(qp: &DenseQp, x: &[f64]) -> f64 {
    let n = qp.n;
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += 0.5 * (x[i] * qp.h[i * n + j] * x[j]).abs();
        }
        s += (qp.f[i] * x[i]).abs();
    }
    s
}

#[derive(Default, Debug)]
struct Worst {
    rel_x: f64,
    f_excess: f64,
    f_gap: f64,
    h_ratio: f64,
    viol_k: f64,
}

/// Runs `algo` in `sc` (10 000 cycles) and checks every QP against Clarabel; returns the worst
/// differences and the number of QPs.
fn check(sc: ScenarioId, algo: Algo) -> (Worst, usize) {
    let curved = matches!(algo, Algo::Wqp1 | Algo::NoPriority);
    let opts = SimOptions::default();
    let mut w = Worst::default();
    let mut count = 0usize;
    let mut obs = |k: usize, lev: usize, qp: &DenseQp, x: &[f64]| {
        let at = || format!("{} {} cycle {k} level {lev}", sc.name(), algo.name());
        let c = clarabel_qp::solve(qp);
        assert_eq!(c.status, "optimal", "{}: {}", at(), c.message);
        let xc = c.x.expect("optimal has x");
        let (fk, fc) = (qp.objective(x), qp.objective(&xc));
        let scale = 1.0 + fc.abs();
        let excess = (fk - fc) / scale;
        let noise =
            2.0 * qp.n as f64 * f64::EPSILON * objective_terms(qp, x).max(objective_terms(qp, &xc));
        assert!(
            excess <= 1e-12 + noise / scale,
            "{}: kernel objective above Clarabel's by {excess:e} (evaluation round-off {:e})",
            at(),
            noise / scale
        );
        let viol = qp.max_violation(x);
        assert!(
            viol <= 1e-9,
            "{}: kernel violates a constraint by {viol:e}",
            at()
        );
        let ratio =
            h_norm(qp, x, &xc) / (2.0 * ((fc - fk).max(0.0) + 1e-12 * scale + noise)).sqrt();
        assert!(ratio <= 1.01, "{}: |dz|_H / sqrt(2 df) = {ratio}", at());
        let d = rel(&xc, x);
        if curved {
            assert!(d <= 1e-6, "{}: kernel vs Clarabel {d:e}", at());
        }
        w.rel_x = w.rel_x.max(d);
        w.f_excess = w.f_excess.max(excess);
        w.f_gap = w.f_gap.max((fc - fk).abs() / scale);
        w.h_ratio = w.h_ratio.max(ratio);
        w.viol_k = w.viol_k.max(viol);
        count += 1;
    };
    let r = run_arm::<f64>(sc, algo, &opts, Some(&mut obs)).unwrap();
    assert_eq!(r.summary.non_optimal_cycles, 0, "{}", algo.name());
    eprintln!("{} {}: {count} QPs, {w:?}", sc.name(), algo.name());
    (w, count)
}

#[test]
fn scenario_a_ghc_rhp_no_priority() {
    let (_, n) = check(ScenarioId::Fixed, Algo::Ghc);
    assert_eq!(n, 10_000, "one GHC QP a cycle");
    let (_, n) = check(ScenarioId::Fixed, Algo::Rhp);
    assert!(n >= 40_000, "four RHP levels a cycle: {n}");
    let (_, n) = check(ScenarioId::Fixed, Algo::NoPriority);
    assert_eq!(n, 40_000, "one QP per task a cycle");
}

#[test]
fn scenario_b_wqp1_ghc_rhp() {
    let (_, n) = check(ScenarioId::Transition, Algo::Wqp1);
    assert_eq!(n, 10_000);
    check(ScenarioId::Transition, Algo::Ghc);
    // RHP: four levels before the limit activates, five after (level 0 holds the limit).
    for algo in [Algo::Rhp1, Algo::Rhp2] {
        let (_, n) = check(ScenarioId::Transition, algo);
        assert!((40_000..=50_000).contains(&n), "{algo:?}: {n}");
    }
}
