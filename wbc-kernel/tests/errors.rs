//! Errors name what is wrong: capacity refusals keep the field and the size, the containers'
//! accessors refuse an out-of-range index instead of answering for another entry, and task
//! weights are checked by kind.

use core::mem::size_of;
use nalgebra::{Matrix1x2, Vector1};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::{CapacityError, InputError, InputErrorKind, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;

/// Two levels of one task each over `x` in R^2, plus one soft row on the second: the WQP
/// needs 2 + 1 QP variables.
fn two_levels() -> TaskStack<f64, 2, 4, 1, 2> {
    let mut ts = TaskStack::<f64, 2, 4, 1, 2>::new(2).unwrap();
    ts.begin_level().unwrap();
    ts.add_task(&Matrix1x2::new(1.0, 0.0), &Vector1::new(1.0), 1.0)
        .unwrap();
    ts.begin_level().unwrap();
    ts.add_task(&Matrix1x2::new(0.0, 1.0), &Vector1::new(1.0), 1.0)
        .unwrap();
    let lo = Vector1::new(-1.0);
    ts.add_soft_inequality(&Matrix1x2::new(1.0, 1.0), &lo, &Vector1::new(1.0), 1.0)
        .unwrap();
    ts
}

/// A QP that does not fit the formulation's capacity is `CapacityExceeded` with the field
/// and the size (the level of the QP that did not fit), in both formulations, and the status
/// gives the same error back as an `InputError` of kind `Capacity`.
#[test]
fn capacity_refusals_keep_the_field() {
    let s = WbcSettings::<f64>::default();
    let ts = two_levels();
    // QP capacity 2 variables: the WQP's 2 + 1 slack do not fit.
    let mut wqp = Wqp::<f64, 2, 2, 4>::new();
    let st = wqp.solve(&ts, &s, false).status;
    let cap = CapacityError {
        field: "levels",
        size: 0,
    };
    assert_eq!(st, Status::CapacityExceeded(cap));
    assert_eq!(
        st.input_error(),
        Some(InputError::new("levels", 0, InputErrorKind::Capacity))
    );
    assert_eq!(
        st.to_string(),
        "capacity exceeded: levels[0] exceeds the compile-time capacity"
    );
    // HQP with QP capacity 1: the first level's QP already has 2 variables (both free
    // directions of x).
    let mut hqp = HqpNullspace::<f64, 2, 1, 4, 2>::new();
    let st = hqp.solve(&ts, &s, false).status;
    assert_eq!(
        st,
        Status::CapacityExceeded(CapacityError {
            field: "levels",
            size: 0
        })
    );
    assert!(st.is_refused());
}

/// `Status` is as large as an `InputError`: the unit variants sit in the niche of its `kind`,
/// and the capacity payload (field and size, no kind) leaves that niche free. A second full
/// `InputError` payload would need a tag: larger statuses, and measurably more instructions
/// for every copy of one on the Cortex-M4F.
#[test]
fn status_needs_no_tag() {
    assert_eq!(size_of::<Status>(), size_of::<InputError>());
}

/// `QpProblem`'s indexed accessors answer only for entries of the used block: an index at or
/// beyond `m` (`n`) is an error naming the field, also where the storage has room (the entries
/// there are not part of the problem) and where it has none (`M = 0`, which used to panic).
/// In range they return the entry. `set_row` reports the flat index of the row's first entry,
/// or the offending length, as the `InputError` doc promises.
#[test]
fn qp_accessors_refuse_out_of_range_indices() {
    use wbc_kernel::qp::QpProblem;
    let mut p = QpProblem::<f64, 4, 3>::new(2, 2).unwrap();
    p.set_row(1, &[3.0, 4.0], -1.0, 2.0).unwrap();
    p.set_var_bounds(1, -5.0, 5.0).unwrap();
    assert_eq!(p.row_bounds(1), Ok((-1.0, 2.0)));
    assert_eq!(p.var_bounds(1), Ok((-5.0, 5.0)));
    assert_eq!(p.a(1, 1), Ok(4.0));
    fn len<V>(field: &'static str, index: usize) -> Result<V, InputError> {
        Err(InputError::new(field, index, InputErrorKind::Length))
    }
    // Inside the capacity, outside the problem (m = 2 < M = 3, n = 2 < N = 4).
    assert_eq!(p.row_bounds(2), len("bl", 2));
    assert_eq!(p.var_bounds(2), len("lb", 2));
    assert_eq!(p.a(2, 0), len("A", 4));
    assert_eq!(p.a(0, 2), len("A", 2));
    // Beyond the capacity.
    assert_eq!(p.row_bounds(usize::MAX), len("bl", usize::MAX));
    assert_eq!(p.var_bounds(7), len("lb", 7));
    // No rows at all: M = 0.
    let q = QpProblem::<f64, 2, 0>::new(2, 0).unwrap();
    assert_eq!(q.row_bounds(0), len("bl", 0));
    assert_eq!(q.var_bounds(0), Ok((f64::NEG_INFINITY, f64::INFINITY)));
    // set_row: a row out of range names its first entry's flat index (row 2 of n = 2: 4); a
    // slice of the wrong length names the length.
    assert_eq!(p.set_row(2, &[1.0, 1.0], 0.0, 1.0), len("A", 4));
    assert_eq!(p.set_row(0, &[1.0, 1.0, 1.0], 0.0, 1.0), len("A", 3));
    assert_eq!(p.set_a(1, 2, 1.0), len("A", 4));
}

/// `TaskStack`'s row accessors: in range the row's data, out of range (beyond the rows added,
/// whatever the capacity, including a capacity of zero hard rows, which used to panic) an
/// error naming the field; `row_kind` and `hard_is_equality` answer `None` / `false` there.
#[test]
fn task_stack_accessors_refuse_out_of_range_indices() {
    use wbc_kernel::tasks::RowKind;
    let len = |field, index| InputError::new(field, index, InputErrorKind::Length);
    let ts = two_levels();
    assert_eq!(
        ts.task_row_info(2),
        Ok((RowKind::SoftInequality, 1.0, -1.0, 1.0))
    );
    assert_eq!(ts.row_kind(0), Some(RowKind::Equality));
    assert_eq!(ts.task_row_info(3), Err(len("task_rows", 3)));
    assert_eq!(ts.row_kind(3), None);
    // No hard row added (capacity 1), and a capacity of none.
    assert_eq!(ts.hard_bounds(0), Err(len("hard", 0)));
    assert!(!ts.hard_is_equality(0));
    let none = TaskStack::<f64, 2, 1, 0, 1>::new(2).unwrap();
    assert_eq!(none.hard_bounds(0), Err(len("hard", 0)));
    // Bounds: nx = 1 of capacity 2 (the second variable is not part of the stack).
    let mut one = TaskStack::<f64, 2, 1, 0, 1>::new(1).unwrap();
    one.set_bounds(0, -2.0, 3.0).unwrap();
    assert_eq!(one.bounds(0), Ok((-2.0, 3.0)));
    assert_eq!(one.bounds(1), Err(len("bounds", 1)));
    assert_eq!(one.set_bounds(1, 0.0, 1.0), Err(len("bounds", 1)));
}

/// `NullspaceBasis`: a size above the capacity is an error (it used to be clamped to `NX`), an
/// entry or row outside the basis is `None` / an error (they used to read as zero).
#[test]
fn nullspace_basis_refuses_out_of_range() {
    use nalgebra::SVector;
    use wbc_kernel::nullspace::NullspaceBasis;
    assert_eq!(
        NullspaceBasis::<f64, 3>::identity(4).err(),
        Some(InputError::new("nx", 4, InputErrorKind::Capacity))
    );
    let mut b = NullspaceBasis::<f64, 3>::identity(2).unwrap();
    assert_eq!(b.dim(), 2);
    assert_eq!(b.get(1, 1), Some(1.0));
    assert_eq!(b.get(2, 0), None, "row 2 is outside nx = 2");
    assert_eq!(b.get(0, 2), None, "column 2 is outside r = 2");
    let mut out = SVector::<f64, 3>::repeat(7.0);
    b.row(1, &mut out).unwrap();
    assert_eq!(out, SVector::<f64, 3>::new(0.0, 1.0, 0.0));
    assert_eq!(
        b.row(2, &mut out),
        Err(InputError::new("row", 2, InputErrorKind::Length))
    );
    assert!(b.reset(4).is_err());
    assert_eq!(b.dim(), 2, "a refused reset leaves the basis unchanged");
}

/// A negative task weight is refused with its own kind (it used to be reported `NonFinite`),
/// naming `"weight"` at the task's first row, for equality tasks and soft inequalities, and
/// through the arm controller's weighted priority; a non-finite weight stays `NonFinite`, and
/// zero (also `-0.0`) is a valid weight.
#[test]
fn negative_weights_have_their_own_kind() {
    use nalgebra::{Vector3, Vector4};
    use wbc_kernel::arm4_control::{ArmController, Priority, TcpReference};
    let mut ts = two_levels();
    let a = Matrix1x2::new(1.0, 1.0);
    let b = Vector1::new(0.0);
    let weight = |kind| Err(InputError::new("weight", 3, kind));
    assert_eq!(
        ts.add_task(&a, &b, -1.0),
        weight(InputErrorKind::NegativeWeight)
    );
    let (lo, hi) = (Vector1::new(-1.0), Vector1::new(1.0));
    assert_eq!(
        ts.add_soft_inequality(&a, &lo, &hi, -1e-300),
        weight(InputErrorKind::NegativeWeight)
    );
    assert_eq!(
        ts.add_task(&a, &b, f64::NAN),
        weight(InputErrorKind::NonFinite)
    );
    assert_eq!(
        ts.add_task(&a, &b, f64::NEG_INFINITY),
        weight(InputErrorKind::NonFinite)
    );
    assert_eq!(ts.task_rows(), 3, "nothing was added");
    assert!(ts.add_task(&a, &b, -0.0).is_ok());
    let e = InputError::new("weight", 0, InputErrorKind::NegativeWeight);
    assert_eq!(e.to_string(), "weight[0] is a negative weight");
    // The controller's WQP weights go through the same check: the x task (row 0) weighs -1.
    let mut ctl = ArmController::<f64>::scenario_a();
    let q = Vector4::new(1.0, -0.5, -0.5, -0.5);
    let r = TcpReference::fixed(Vector3::new(0.6, 0.9, 0.0));
    let w = Priority::Weighted([-1.0, 100.0, 10.0, 1.0, 0.0]);
    let cmd = ctl.step(w, &q, &Vector4::zeros(), &r, None);
    assert_eq!(
        cmd.report.status,
        Status::InvalidInput(InputError::new("weight", 0, InputErrorKind::NegativeWeight))
    );
    assert_eq!(cmd.tau, Vector4::zeros());
}

/// `QpProblem::validate` accepts an interval (of a bound and of a row alike) exactly when
/// `lo <= hi`, neither side is NaN, `lo` is not `+inf`, `hi` is not `-inf`, and each finite
/// side is within `max_abs_input`: the documented rule, stated here independently of the
/// solver's one-pass test, over every pair of a grid of special values.
#[test]
fn intervals_are_accepted_exactly_by_the_documented_rule() {
    use wbc_kernel::qp::{QpProblem, Settings};
    let s = Settings::<f64>::default();
    let big = s.max_abs_input;
    let inf = f64::INFINITY;
    let grid = [
        -inf,
        -2.0 * big,
        -big,
        -1.0,
        0.0,
        1.0,
        big,
        2.0 * big,
        inf,
        f64::NAN,
    ];
    let rule = |lo: f64, hi: f64| {
        lo <= hi
            && lo != inf
            && hi != -inf
            && !(lo.is_finite() && lo.abs() > big)
            && !(hi.is_finite() && hi.abs() > big)
    };
    for &lo in &grid {
        for &hi in &grid {
            for on_row in [false, true] {
                let mut p = QpProblem::<f64, 2, 1>::new(2, 1).unwrap();
                for i in 0..2 {
                    p.set_hessian_sym(i, i, 1.0).unwrap();
                }
                p.set_row(0, &[1.0, 1.0], -1.0, 1.0).unwrap();
                // The setters store any pair: the check is validate's.
                if on_row {
                    p.set_row_bounds(0, lo, hi).unwrap();
                } else {
                    p.set_var_bounds(1, lo, hi).unwrap();
                }
                assert_eq!(
                    p.validate(&s).is_ok(),
                    rule(lo, hi),
                    "[{lo}, {hi}] on a {}",
                    if on_row { "row" } else { "bound" }
                );
            }
        }
    }
}
