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
