//! WQP and HQP-nullspace take the hard equalities out first (`x = x* + N u`). These tests pin
//! what that must preserve and report, against closed forms:
//!
//! * WQP's solution is the minimiser of eq. 8 itself (the reduction is exact);
//! * a redundant but consistent equality changes nothing;
//! * inconsistent equalities, and equalities that fix `x` outside a hard bound, are reported
//!   `Infeasible` by both formulations, never `Optimal`.
//!
//! Tolerance 1e-12: every closed form below is a 2x2 problem solved in f64 with condition
//! number <= 4, so both sides agree to a few ulps.

use nalgebra::{Matrix1x2, Vector1};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;

type Ts = TaskStack<f64, 2, 4, 4, 2>;
const TOL: f64 = 1e-12;

/// Hard rows `c_i x = d_i`, one level with the task `x0 = 0` (weight 1).
fn stack(hard: &[([f64; 2], f64)]) -> Ts {
    let mut ts = Ts::new(2).unwrap();
    for (c, d) in hard {
        let d = Vector1::new(*d);
        ts.add_hard(&Matrix1x2::new(c[0], c[1]), &d, &d).unwrap();
    }
    ts.begin_level().unwrap();
    ts.add_task(&Matrix1x2::new(1.0, 0.0), &Vector1::new(0.0), 1.0)
        .unwrap();
    ts
}

fn wqp(ts: &Ts) -> (Status, [f64; 2]) {
    let mut w = Wqp::<f64, 2, 4, 8>::new();
    let r = w.solve(ts, &WbcSettings::default(), false);
    let x = w.solution();
    (r.status, [x[0], x[1]])
}

fn hqp(ts: &Ts) -> (Status, [f64; 2]) {
    let mut h = HqpNullspace::<f64, 2, 4, 8, 2>::new();
    let r = h.solve(ts, &WbcSettings::default(), false);
    let x = h.solution();
    (r.status, [x[0], x[1]])
}

/// `min x0^2 + eps ||x||^2  s.t.  x0 + x1 = 1`: `x0 = eps / (1 + 2 eps)`, `x1 = 1 - x0`.
fn closed_form() -> [f64; 2] {
    let eps = WbcSettings::<f64>::default().regularization;
    let x0 = eps / (1.0 + 2.0 * eps);
    [x0, 1.0 - x0]
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() <= TOL && (a[1] - b[1]).abs() <= TOL
}

#[test]
fn wqp_solves_eq8_exactly_in_the_nullspace() {
    let (st, x) = wqp(&stack(&[([1.0, 1.0], 1.0)]));
    assert_eq!(st, Status::Optimal);
    assert!(close(x, closed_form()), "{x:?} vs {:?}", closed_form());
}

#[test]
fn a_redundant_consistent_equality_changes_nothing() {
    let ts = stack(&[([1.0, 1.0], 1.0), ([2.0, 2.0], 2.0)]);
    let (st, x) = wqp(&ts);
    assert_eq!(st, Status::Optimal);
    assert!(close(x, closed_form()), "WQP {x:?}");
    let (st, x) = hqp(&ts);
    assert_eq!(st, Status::Optimal);
    // HQP-nullspace regularises the step from x*, not x: x0 = 0 exactly is reachable in the
    // nullspace, so the level's minimiser is x0 = eps/(1+2 eps) as well (N orthonormal,
    // x* orthogonal to N).
    assert!(close(x, closed_form()), "HQP {x:?}");
}

#[test]
fn inconsistent_equalities_are_infeasible() {
    let ts = stack(&[([1.0, 1.0], 1.0), ([2.0, 2.0], 3.0)]);
    assert_eq!(wqp(&ts).0, Status::Infeasible);
    assert_eq!(hqp(&ts).0, Status::Infeasible);
}

#[test]
fn equalities_that_fix_x_outside_a_bound_are_infeasible() {
    let mut ts = stack(&[([1.0, 0.0], 1.0), ([0.0, 1.0], 2.0)]);
    let (st, x) = wqp(&ts);
    assert_eq!(st, Status::Optimal, "x = (1, 2) is the only choice");
    assert!(close(x, [1.0, 2.0]), "{x:?}");
    assert_eq!(hqp(&ts).0, Status::Optimal);
    ts.set_bounds(1, -1.0, 1.0).unwrap();
    assert_eq!(wqp(&ts).0, Status::Infeasible);
    assert_eq!(hqp(&ts).0, Status::Infeasible);
}

/// With nothing free, WQP's exported QP is this cycle's, not the previous cycle's: a QP of
/// one dummy variable (curvature `eps`) whose rows are all zero and carry each bound's interval
/// at `x* = (1, 2)`, solved by `z = 0` (`qp_solution`). Replayed by a fresh solver it gives
/// the status WQP reports (optimal inside the bound, infeasible outside). After a refused
/// build (bad settings) there is no QP at all, and HQP-nullspace, which solves no level when
/// nothing is free, has none either.
#[test]
fn with_nothing_free_the_exported_qp_is_the_current_one() {
    use wbc_kernel::qp::{QpSolver, Settings};
    // Every QP built (none solved directly), so that there is one to go stale.
    let s = WbcSettings::<f64> {
        direct_solves: false,
        ..WbcSettings::default()
    };
    let mut w = Wqp::<f64, 2, 4, 8>::new();
    assert!(w.qp().is_none(), "nothing built yet");
    // A cycle with freedom: x0 + x1 = 1 leaves one direction.
    let free = stack(&[([1.0, 1.0], 1.0)]);
    assert_eq!(w.solve(&free, &s, false).status, Status::Optimal);
    assert_eq!(w.qp().map(|qp| (qp.n(), qp.m())), Some((1, 0)));
    // Then one with none, and a bound 0 <= x1 <= 3 around x1 = 2: one zero row [-2, 1].
    let mut fixed = stack(&[([1.0, 0.0], 1.0), ([0.0, 1.0], 2.0)]);
    fixed.set_bounds(1, 0.0, 3.0).unwrap();
    for (hi, want) in [(3.0, Status::Optimal), (1.0, Status::Infeasible)] {
        fixed.set_bounds(1, 0.0, hi).unwrap();
        let rep = w.solve(&fixed, &s, true);
        assert_eq!(rep.status, want, "x1 <= {hi}");
        let qp = w.qp().expect("this cycle's QP");
        assert_eq!((qp.n(), qp.m()), (1, 1));
        assert_eq!(qp.hessian()[(0, 0)], s.regularization);
        assert_eq!(qp.linear()[0], 0.0);
        assert_eq!(qp.a(0, 0), Ok(0.0));
        assert_eq!(qp.row_bounds(0), Ok((-2.0, hi - 2.0)));
        assert_eq!(w.qp_solution(), &[0.0]);
        assert!(close([w.solution()[0], w.solution()[1]], [1.0, 2.0]));
        let mut replay = QpSolver::<f64, 4, 8>::new();
        assert_eq!(replay.solve(qp, &Settings::default()).status, want);
    }
    let bad = WbcSettings {
        regularization: 0.0,
        ..s
    };
    assert!(w.solve(&free, &bad, false).status.is_refused());
    assert!(w.qp().is_none(), "a refused build has no QP");
    let mut h = HqpNullspace::<f64, 2, 4, 8, 2>::new();
    assert_eq!(h.solve(&free, &s, false).status, Status::Optimal);
    assert!(h.qp().is_some());
    // (`fixed` has x1 <= 1 by now: x* = (1, 2) violates it.)
    assert_eq!(h.solve(&fixed, &s, false).status, Status::Infeasible);
    assert!(h.qp().is_none(), "no level was solved");
}

/// The arm controller hands `on_qp` the QP of the cycle, once per WQP cycle, and nothing for a
/// cycle whose build was refused (settings out of range), never the previous cycle's QP.
/// Direct solves off, as an exporting run has them (a cycle solved directly builds no QP, so
/// `on_qp` is not called for it either: checked in `tests/direct_solves.rs`).
#[test]
fn the_controller_never_exports_a_stale_qp() {
    use nalgebra::{Vector3, Vector4};
    use wbc_kernel::arm4_control::{ArmController, Priority, TcpReference};
    let mut ctl = ArmController::<f64>::scenario_a();
    ctl.settings.direct_solves = false;
    let pr = Priority::Weighted([1000.0, 100.0, 10.0, 1.0, 0.0]);
    let q = Vector4::new(1.5, -0.8, -0.8, -0.8);
    let r = TcpReference::fixed(Vector3::new(0.6, 0.9, 0.0));
    let mut count = 0;
    let cmd = ctl.step_with(pr, &q, &Vector4::zeros(), &r, None, |_, _| count += 1);
    assert_eq!((cmd.report.status, count), (Status::Optimal, 1));
    ctl.settings.regularization = f64::NAN;
    let mut count = 0;
    let cmd = ctl.step_with(pr, &q, &Vector4::zeros(), &r, None, |_, _| count += 1);
    assert!(cmd.report.status.is_refused(), "{:?}", cmd.report.status);
    assert_eq!(count, 0, "no QP was built in this cycle");
    assert!(ctl.wqp().qp().is_none());
}
