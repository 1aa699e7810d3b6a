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
