//! Scenario A (spec `arm4.md`), cycle by cycle: the kernel's solutions against independent
//! ones, over all 10 000 cycles (Clarabel included: every cycle, ~40 s of the run).
//!
//! * **WQP-1 vs Clarabel**: at every state of the WQP-1 closed loop, eq. 8 in the paper's form
//!   (over `[qdd; tau]`, dynamics as constraints; `hqp_original::wqp_qp`) is solved by Clarabel
//!   and its `x` compared with the kernel's `[qdd; tau]` of that cycle (which the kernel gets
//!   from the same problem reduced to the dynamics' nullspace).
//! * **HQP-nullspace vs HQP-original**: at every state of the HQP-nullspace closed loop the
//!   same hierarchy (`build_tasks`) is solved by the host's HQP-original (eq. 10), once on the
//!   kernel QP solver and once on Clarabel, and the whole `x = [qdd; tau]` compared.
//! * **f32 vs f64**: the f32 kernel's closed loop stays near the f64 one.
//!
//! Differences are `max_i |x_i - x_ref_i| / (1 + |x_ref|_inf)`. Measured (this build):
//!
//! | comparison | cycles | max difference |
//! |---|---|---|
//! | WQP-1 kernel vs Clarabel | all | 4.4e-10 |
//! | HQP-original kernel vs Clarabel | all | 4.4e-9 |
//! | HQP-nullspace vs HQP-original (kernel) | torque bound active (21, cycles 0-20) | 1.9e-6 |
//! | HQP-nullspace vs HQP-original (kernel) | no bound active | 5.9e-7 (cycle 21), < 1e-8 after cycle ~60 |
//! | HQP-nullspace vs HQP-original (Clarabel) | bound active / none | 1.9e-6 / 5.9e-7 |
//!
//! Why the two HQP forms differ at all: every level QP carries `eps ||z||^2`, `eps = 1e-6`, over
//! its own free variable. HQP-nullspace regularises the step, `eps ||u||^2 = eps ||x - x*_{k-1}||^2`
//! (N orthonormal); HQP-original regularises `eps ||x||^2`. Where a level can reach its task
//! exactly, the two minimisers differ by `O(eps |x| / sigma^2)` in the directions the level fixes
//! (and lower levels fix the rest), i.e. ~1e-7..1e-6 relative while `|tau|` is ~100 N m, and
//! ~1e-10 once the arm has slowed down. While a torque bound binds, a level whose task the bound
//! blocks keeps a non-zero residual, and then the regularisation moves the fixed task value
//! `A_k x*_k` itself at first order in eps; it is not cancelled by the lower levels. The spec
//! warns that this dependence can be O(1); on scenario A it stays at 1.9e-6 relative
//! (~3e-4 N m on 150 N m). So the comparison asserts 1e-6 where no bound is active, and the
//! measured bound with a 2.5x margin, 5e-6, on the 21 cycles where one is.

mod common;

use common::rel;
use nalgebra::Vector4;
use wbc_host::clarabel_qp;
use wbc_host::formulation::hqp_original::{wqp_qp, Backend, HqpOriginal};
use wbc_host::sim::arm::{run_kernel, Sample, SimOptions};
use wbc_host::sim::scenario::{Algo, ScenarioA, ScenarioId};
use wbc_kernel::arm4_control::{ArmParams, ArmTasks, ARM_LEVELS};
use wbc_kernel::report::WbcSettings;

/// Kernel solver vs Clarabel on the same QP. Clarabel stops at relative gap and feasibility
/// 1e-10 (1e-8 after its InsufficientProgress retry at default tolerances, which
/// `clarabel_qp::solve` does itself); with the conditioning of the arm QPs (the torque
/// directions carry only the 1e-6 regularisation, pinned by the dynamics equalities) that
/// leaves x accurate to ~1e-8..1e-7 relative; 1e-6 is the project's cross-check tolerance.
const SOLVER_TOL: f64 = 1e-6;
/// HQP-nullspace vs HQP-original while no torque bound is active: the two regularisations
/// differ at O(eps) = 1e-6 relative (module docs); measured 5.9e-7.
const FORM_TOL_FREE: f64 = 1e-6;
/// HQP-nullspace vs HQP-original while a torque bound is active: measured 1.9e-6, asserted
/// with a 2.5x margin (module docs).
const FORM_TOL_BOUND: f64 = 5e-6;
/// The spec's activity threshold for a torque bound.
const ACTIVE: f64 = 1e-7;

fn x_of(s: &Sample) -> [f64; 8] {
    let mut x = [0.0; 8];
    x[..4].copy_from_slice(&s.qdd);
    x[4..].copy_from_slice(&s.tau);
    x
}

fn bound_active(x: &[f64], tau_max: &Vector4<f64>) -> bool {
    (0..4).any(|i| x[4 + i].abs() >= tau_max[i] - ACTIVE)
}

#[test]
fn wqp1_matches_clarabel_every_cycle() {
    let opts = SimOptions::default();
    // At most one WQP per cycle is built: none on the cycles whose QP is solved directly
    // (`WbcSettings::direct_solves`: the unconstrained minimiser, or with the active torque
    // limits held at their sides); the check below compares every cycle's solution, direct
    // or not, with Clarabel's of eq. 8.
    let mut last = None;
    let r = run_kernel::<f64>(ScenarioId::Fixed, Algo::Wqp1, &opts, |k, level, _| {
        assert!(level == 0 && last < Some(k), "one WQP per cycle at most");
        last = Some(k);
    })
    .unwrap();
    // The torque-limited cycles of the first tens of milliseconds are among those compared.
    let tau_max = ArmParams::<f64>::scenario_a().tau_max;
    let limited = r.trajectory[..opts.steps]
        .iter()
        .filter(|s| bound_active(&x_of(s), &tau_max))
        .count();
    assert!(limited >= 10, "{limited} torque-limited cycles");
    assert_eq!(r.summary.non_optimal_cycles, 0);
    let settings = WbcSettings::<f64>::default();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut worst = (0.0, 0);
    for (k, s) in r.trajectory[..opts.steps].iter().enumerate() {
        let (q, qd) = (Vector4::from(s.q), Vector4::from(s.qd));
        ScenarioA::tasks(&q, &qd, &ScenarioA::wqp1(), &mut ts).unwrap();
        // Eq. 8 as the paper writes it, over [qdd; tau] with the dynamics as constraints:
        // the kernel solves it in the dynamics' nullspace, Clarabel in this form.
        let qp = wqp_qp(&ts, &settings);
        let c = clarabel_qp::solve(&qp);
        assert_eq!(c.status, "optimal", "cycle {k}: {}", c.message);
        let xc = c.x.expect("optimal has x");
        let d = rel(&xc, &x_of(s));
        assert!(
            d <= SOLVER_TOL,
            "cycle {k}: kernel WQP-1 differs from Clarabel by {d:e}"
        );
        if d > worst.0 {
            worst = (d, k);
        }
    }
    eprintln!(
        "WQP-1 vs Clarabel: max {:.2e} at cycle {}",
        worst.0, worst.1
    );
}

#[test]
fn hqp_nullspace_matches_hqp_original_every_cycle() {
    let opts = SimOptions::default();
    let r = run_kernel::<f64>(ScenarioId::Fixed, Algo::HqpNullspace, &opts, |_, _, _| {}).unwrap();
    assert_eq!(r.summary.non_optimal_cycles, 0);
    let params = ArmParams::<f64>::scenario_a();
    let settings = WbcSettings::<f64>::default();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let mut on_kernel = HqpOriginal::new(Backend::Kernel);
    let mut on_clarabel = HqpOriginal::new(Backend::Clarabel);
    // Worst differences: [kernel-orig vs clarabel-orig, null vs kernel-orig (bound, free),
    // null vs clarabel-orig (bound, free)].
    let mut worst = [0.0f64; 5];
    let mut bound_cycles = Vec::new();
    for (k, s) in r.trajectory[..opts.steps].iter().enumerate() {
        let (q, qd) = (Vector4::from(s.q), Vector4::from(s.qd));
        ScenarioA::tasks(&q, &qd, &[1.0; ARM_LEVELS], &mut ts).unwrap();
        let (xk, lk) = on_kernel.solve(&ts, &settings, |_, _| {});
        let (xc, lc) = on_clarabel.solve(&ts, &settings, |_, _| {});
        assert!(
            lk.iter().all(|l| l.status.is_optimal() && !l.fallback),
            "cycle {k}: {lk:?}"
        );
        assert!(
            lc.iter().all(|l| l.status.is_optimal() && !l.fallback),
            "cycle {k}: {lc:?}"
        );
        let xn = x_of(s);
        let d_kc = rel(&xk, &xc);
        assert!(
            d_kc <= SOLVER_TOL,
            "cycle {k}: HQP-original on the kernel vs on Clarabel: {d_kc:e}"
        );
        worst[0] = worst[0].max(d_kc);
        let active = bound_active(&xn, &params.tau_max) || bound_active(&xk, &params.tau_max);
        let (tol, slot) = if active {
            bound_cycles.push(k);
            (FORM_TOL_BOUND, 1)
        } else {
            (FORM_TOL_FREE, 2)
        };
        for (j, xo) in [(0, &xk), (2, &xc)] {
            let d = rel(xo, &xn);
            assert!(
                d <= tol,
                "cycle {k} (bound active: {active}): HQP-nullspace vs HQP-original ({}): {d:e} > {tol:e}",
                if j == 0 { "kernel" } else { "Clarabel" }
            );
            worst[slot + j] = worst[slot + j].max(d);
        }
    }
    // The bounds bind in the first tens of milliseconds only (spec), and the loose tolerance
    // is used nowhere else.
    assert!(!bound_cycles.is_empty() && bound_cycles.len() < 100);
    assert!(bound_cycles.iter().all(|&k| k < 100), "{bound_cycles:?}");
    eprintln!(
        "HQP: {} bound cycles; orig kernel vs clarabel {:.2e}; null vs orig-kernel bound {:.2e} free {:.2e}; null vs orig-clarabel bound {:.2e} free {:.2e}",
        bound_cycles.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4]
    );
}

/// f32 vs f64 kernel over the whole closed loop, WQP-1 and HQP-nullspace.
///
/// * trajectory: `max_k |q32_k - q64_k|_inf <= 1e-4` rad (measured 2.4e-5 WQP-1, 2.5e-5
///   HQP-nullspace). f32 rounds `q` (~2 rad, ulp 2.4e-7) at each of the 10^4 Euler steps, a
///   random walk of ~1e-5, and the f32 solver tolerances (primal 1e-5) perturb the torques by
///   up to ~5e-4 N m during the transient (measured);
/// * final static errors: `|e32 - e64| <= 1e-4` per component (measured <= 3.4e-5: the
///   f32 equilibrium is resolved to about the f32 state resolution times the PD gains'
///   ratio), `| ||dq||32 - ||dq||64 | <= 1e-5` (measured 9e-7);
/// * the f32 HQP-nullspace static errors on x, y, theta are themselves below 1e-4 (measured
///   3.3e-5), and every f32 cycle is optimal.
#[test]
fn f32_tracks_f64() {
    let opts = SimOptions::default();
    for algo in [Algo::Wqp1, Algo::HqpNullspace] {
        let a = run_kernel::<f64>(ScenarioId::Fixed, algo, &opts, |_, _, _| {}).unwrap();
        let b = run_kernel::<f32>(ScenarioId::Fixed, algo, &opts, |_, _, _| {}).unwrap();
        assert_eq!(b.summary.scalar, "f32");
        assert_eq!(b.summary.non_optimal_cycles, 0, "{algo:?}");
        assert_eq!(a.trajectory.len(), b.trajectory.len());
        let mut dq = 0.0f64;
        for (s, t) in a.trajectory.iter().zip(&b.trajectory) {
            for i in 0..4 {
                dq = dq.max((s.q[i] - t.q[i]).abs());
            }
        }
        assert!(dq <= 1e-4, "{algo:?}: f32 trajectory off by {dq:e} rad");
        let (e64, e32) = (a.summary.static_error, b.summary.static_error);
        for (x, y, what) in [
            (e64.dx, e32.dx, "dx"),
            (e64.dy, e32.dy, "dy"),
            (e64.dtheta, e32.dtheta, "dtheta"),
        ] {
            assert!(
                (x - y).abs() <= 1e-4,
                "{algo:?} {what}: f64 {x:e}, f32 {y:e}"
            );
            if algo == Algo::HqpNullspace {
                assert!(y.abs() <= 1e-4, "{algo:?} f32 {what} = {y:e}");
            }
        }
        assert!(
            (e64.posture_norm - e32.posture_norm).abs() <= 1e-5,
            "{algo:?}: {} vs {}",
            e64.posture_norm,
            e32.posture_norm
        );
        eprintln!("{algo:?}: f32 vs f64 max |dq| {dq:.2e}; static errors f64 {e64:?} f32 {e32:?}");
    }
}
