//! Bad priority matrices and bad problems for GHC and RHP: each is a clear error that names
//! the entry or the field, never a panic or a silently wrong solution.

use nalgebra::{Matrix1x2, SMatrix, Vector1};
use wbc_host::formulation::ghc::Ghc;
use wbc_host::formulation::priority::{GhcPriority, PriorityError, Psi, RhpPriority};
use wbc_host::formulation::rhp::Rhp;
use wbc_kernel::qp::{InputErrorKind, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;

type P3 = Psi<f64, 3, 3>;

#[test]
fn ghc_entries_are_checked_and_named() {
    let mut p = P3::from_rows(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]).unwrap();
    assert!(GhcPriority::new(p, 1e-9).is_ok());

    p.set(1, 2, f64::NAN).unwrap();
    let e = GhcPriority::new(p, 1e-9).unwrap_err();
    assert_eq!(e, PriorityError::NotFinite { row: 1, col: 2 });
    assert_eq!(e.to_string(), "Psi[1][2] is not a finite number");

    p.set(1, 2, 1.5).unwrap();
    let e = GhcPriority::new(p, 1e-9).unwrap_err();
    assert!(
        matches!(e, PriorityError::OutOfRange { row: 1, col: 2, .. }),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "Psi[1][2] = 1.5 is outside [0, 1]");

    p.set(1, 2, -0.25).unwrap();
    assert!(matches!(
        GhcPriority::new(p, 1e-9),
        Err(PriorityError::OutOfRange { row: 1, col: 2, .. })
    ));

    // alpha_12 + alpha_21 = 0.3 + 1: GHC needs 1.
    p.set(1, 2, 0.3).unwrap();
    let e = GhcPriority::new(p, 1e-9).unwrap_err();
    assert!(
        matches!(e, PriorityError::NotComplementary { row: 1, col: 2, sum } if (sum - 1.3).abs() < 1e-15),
        "{e:?}"
    );
    assert!(e.to_string().contains("Psi[1][2] + Psi[2][1]"), "{e}");
    // ... within the tolerance it is accepted.
    p.set(1, 2, 0.0).unwrap();
    p.set(2, 1, 1.0 - 1e-12).unwrap();
    assert!(GhcPriority::new(p, 1e-9).is_ok());

    let rect = Psi::<f64, 3, 3>::zeros(2, 3).unwrap();
    assert!(matches!(
        GhcPriority::new(rect, 1e-9),
        Err(PriorityError::Shape {
            rows: 2,
            cols: 3,
            ..
        })
    ));
    assert!(matches!(
        Psi::<f64, 3, 3>::zeros(4, 3),
        Err(PriorityError::Shape { rows: 4, .. })
    ));
}

#[test]
fn rhp_columns_must_not_decrease() {
    let ok = P3::from_rows(&[[0.5, 0.0, 0.0], [1.0, 0.2, 0.0], [1.0, 1.0, 1.0]]).unwrap();
    assert!(RhpPriority::new(ok, 1e-9).is_ok());
    let bad = P3::from_rows(&[[0.5, 0.0, 0.0], [1.0, 0.2, 0.0], [1.0, 0.1, 1.0]]).unwrap();
    let e = RhpPriority::new(bad, 1e-9).unwrap_err();
    assert!(
        matches!(e, PriorityError::Decreasing { row: 2, col: 1, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("Psi[2][1] = 0.1 is below Psi[1][1] = 0.2"),
        "{e}"
    );
    let mut nan = ok;
    nan.set(0, 0, f64::INFINITY).unwrap();
    assert_eq!(
        RhpPriority::new(nan, 1e-9).unwrap_err(),
        PriorityError::NotFinite { row: 0, col: 0 }
    );
}

/// Two tasks over `x` in R^2, or a stack whose hard equality leaves the second variable free.
fn stack(dynamics: bool) -> TaskStack<f64, 2, 4, 2, 3> {
    let mut ts = TaskStack::<f64, 2, 4, 2, 3>::new(2).unwrap();
    if dynamics {
        // x0 - 0 x1 = 1: determines x0, not x1.
        ts.add_hard(
            &SMatrix::<f64, 1, 2>::new(1.0, 0.0),
            &Vector1::new(1.0),
            &Vector1::new(1.0),
        )
        .unwrap();
    }
    for a in [[1.0, 0.0], [0.0, 1.0]] {
        ts.begin_level().unwrap();
        ts.add_task(&Matrix1x2::new(a[0], a[1]), &Vector1::new(0.5), 1.0)
            .unwrap();
    }
    ts
}

#[test]
fn solves_refuse_mismatched_psi_and_undetermined_variables() {
    let s = WbcSettings::<f64>::default();
    let ts = stack(false);
    // Psi for three tasks, the stack has two.
    let mut ghc = Ghc::<f64, 2, 2, 8, 4, 3>::new(2);
    let rep = ghc.solve(&ts, &GhcPriority::strict(3).unwrap(), &s, false);
    match rep.status {
        Status::InvalidInput(e) => assert_eq!((e.field, e.index), ("Psi", 3)),
        other => panic!("{other:?}"),
    }
    assert!(ghc.solution().iter().all(|v| *v == 0.0));
    let mut rhp = Rhp::<f64, 2, 4, 4, 3, 3>::new();
    let rep = rhp.solve(&ts, &RhpPriority::strict(3).unwrap(), &s, false);
    assert!(
        matches!(rep.status, Status::InvalidInput(e) if e.field == "Psi"),
        "{:?}",
        rep.status
    );

    // GHC eliminates the variables after np = 1 with the hard equalities: x0 = 1 does not
    // determine x1.
    let ts = stack(true);
    let mut ghc = Ghc::<f64, 2, 2, 8, 4, 3>::new(1);
    let rep = ghc.solve(&ts, &GhcPriority::strict(2).unwrap(), &s, false);
    match rep.status {
        Status::InvalidInput(e) => {
            assert_eq!(
                (e.field, e.index, e.kind),
                ("hard", 1, InputErrorKind::RankDeficient)
            );
            assert!(e.to_string().contains("hard[1]"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // With np = 2 nothing is eliminated and the equality becomes a constraint on p.
    let mut ghc = Ghc::<f64, 2, 2, 8, 4, 3>::new(2);
    let rep = ghc.solve(&ts, &GhcPriority::strict(2).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal);
    assert!(
        (ghc.solution()[0] - 1.0).abs() < 1e-9,
        "{:?}",
        ghc.solution()
    );
    assert!(
        (ghc.solution()[1] - 0.5).abs() < 1e-5,
        "{:?}",
        ghc.solution()
    );
}

/// GHC, RHP and the no-priority baseline check the formulation settings first: a bad value
/// (here `regularization = 0`, which would leave the QPs without strict convexity, and a NaN
/// `qp.primal_tol`) is `InvalidInput` naming the field, with a zero solution, where the same
/// stack with the defaults is solved.
#[test]
fn solves_refuse_bad_settings_by_name() {
    use wbc_host::formulation::no_priority::NoPriority;
    let d = WbcSettings::<f64>::default();
    let ts = stack(false);
    let bad = [
        (
            "settings.regularization",
            WbcSettings {
                regularization: 0.0,
                ..d
            },
        ),
        (
            "settings.qp.primal_tol",
            WbcSettings {
                qp: wbc_kernel::qp::Settings {
                    primal_tol: f64::NAN,
                    ..d.qp
                },
                ..d
            },
        ),
    ];
    let named = |st: Status, field: &str| {
        matches!(st, Status::InvalidInput(e)
            if e.field == field && e.kind == InputErrorKind::InvalidSetting)
    };
    let mut ghc = Ghc::<f64, 2, 2, 8, 4, 3>::new(2);
    let mut rhp = Rhp::<f64, 2, 4, 4, 3, 3>::new();
    let mut none = NoPriority::<f64, 2, 2, 4, 4, 3>::new(2);
    let (gp, rp) = (
        GhcPriority::strict(2).unwrap(),
        RhpPriority::strict(2).unwrap(),
    );
    for (field, s) in bad {
        assert_eq!(ghc.solve(&ts, &gp, &d, false).status, Status::Optimal);
        let st = ghc.solve(&ts, &gp, &s, false).status;
        assert!(named(st, field), "GHC {field}: {st:?}");
        assert!(ghc.solution().iter().all(|v| *v == 0.0));
        assert_eq!(rhp.solve(&ts, &rp, &d, false).status, Status::Optimal);
        let st = rhp.solve(&ts, &rp, &s, false).status;
        assert!(named(st, field), "RHP {field}: {st:?}");
        assert!(rhp.solution().iter().all(|v| *v == 0.0));
        let ok = none.solve_clocked(&ts, &d, |_, _| {}, || 0).status;
        assert_eq!(ok, Status::Optimal);
        let st = none.solve_clocked(&ts, &s, |_, _| {}, || 0).status;
        assert!(named(st, field), "no priority {field}: {st:?}");
        assert!(none.solution().iter().all(|v| *v == 0.0));
    }
}
