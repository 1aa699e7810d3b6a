//! HQP-nullspace and levels without rows (a buffer-zone joint limit whose activation is zero
//! leaves its level empty). Below the first level such a level's QP is `min eps |u|^2` over
//! intervals clamped to contain `u = 0`: its solution is `u = 0`, so the level is neither built
//! nor solved. These tests pin what that must preserve: the solution of a hierarchy with
//! empty levels is the solution of the same hierarchy without them, bit for bit (both solve
//! the same QPs for the non-empty levels); the empty levels report `Optimal` with no
//! iterations, no rank and the nullspace they were given; no QP of theirs is passed to
//! `on_qp`. An empty *first* level is skipped only when the hard equalities' minimum-norm
//! solution lies inside every hard interval; otherwise it is solved, since its QP is what
//! enforces the hard rows and bounds.

use nalgebra::{Matrix1x3, Matrix1x5, Matrix2x5, Vector1, Vector2};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::Status;
use wbc_kernel::report::{WbcReport, WbcSettings};
use wbc_kernel::tasks::TaskStack;

type Ts = TaskStack<f64, 5, 8, 4, 5>;
type Hqp = HqpNullspace<f64, 5, 6, 12, 5>;

/// The hierarchy of the tests over 5 variables: one hard equality, one hard inequality,
/// bounds; level A two equality rows, level B one soft inequality and one equality row, with
/// `empty[i]` empty levels opened before level `i` (`i = 2`: after B).
fn stack(empty: [usize; 3], s: f64) -> Ts {
    let mut ts = Ts::new(5).unwrap();
    let one = |v: f64| Vector1::new(v);
    ts.add_hard(
        &Matrix1x5::new(1.0, -0.5, 0.25, 0.1, 0.0),
        &one(0.3),
        &one(0.3),
    )
    .unwrap();
    ts.add_hard(
        &Matrix1x5::new(0.2, 1.0, 1.0, -0.3, 0.4),
        &one(-1.0),
        &one(0.8 + s),
    )
    .unwrap();
    for j in 0..5 {
        ts.set_bounds(j, -1.2, 1.1).unwrap();
    }
    let open = |ts: &mut Ts, n: usize| {
        for _ in 0..n {
            ts.begin_level().unwrap();
        }
    };
    open(&mut ts, empty[0]);
    ts.begin_level().unwrap();
    ts.add_task(
        &Matrix2x5::new(1.0, 0.3, -0.2, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0),
        &Vector2::new(2.0 * s, -0.7),
        1.0,
    )
    .unwrap();
    open(&mut ts, empty[1]);
    ts.begin_level().unwrap();
    ts.add_soft_inequality(
        &Matrix1x5::new(0.0, 1.0, 0.5, 0.0, 0.0),
        &one(-0.1),
        &one(0.1),
        1.0,
    )
    .unwrap();
    ts.add_task(&Matrix1x5::new(1.0, 1.0, 1.0, 1.0, 0.0), &one(0.4 - s), 1.0)
        .unwrap();
    open(&mut ts, empty[2]);
    ts
}

/// Solves `steps` cycles (warm from the second), each with its own data; returns the last
/// cycle's solution, report and the levels passed to `on_qp` over all cycles.
fn run(empty: [usize; 3], steps: usize) -> (Vec<f64>, WbcReport<f64, 5>, Vec<usize>) {
    let mut h = Hqp::new();
    // Every non-empty level built and solved as a QP (none directly), for the QP sequence.
    let s = WbcSettings {
        direct_solves: false,
        ..WbcSettings::default()
    };
    let mut seen = Vec::new();
    let mut rep = WbcReport::default();
    for k in 0..steps {
        let ts = stack(empty, 0.1 * k as f64);
        rep = h.solve_with(&ts, &s, k > 0, |lev, _| seen.push(lev));
    }
    (h.solution().to_vec(), rep, seen)
}

/// Indices of the non-empty levels of `stack(empty, _)`: A, then B.
fn levels_of(empty: [usize; 3]) -> [usize; 2] {
    [empty[0], empty[0] + 1 + empty[1]]
}

#[test]
fn empty_levels_change_nothing_and_are_not_solved() {
    let steps = 12;
    let (x0, rep0, seen0) = run([0, 0, 0], steps);
    assert_eq!(rep0.status, Status::Optimal);
    // Freedom is left after B, so the empty levels below it are skipped for being empty
    // (not for an empty nullspace, which skips a level anyway).
    assert!(rep0.level[1].nullspace_dim > 0);
    // Empty levels between, after, and before A (where `x*`, the hard equality's minimum-norm
    // solution, lies inside the hard inequality and the bounds, so an empty first level is
    // skipped as well and A's QP is the same, its intervals containing `u = 0` anyway).
    for empty in [
        [0, 1, 0],
        [0, 0, 2],
        [0, 2, 1],
        [1, 0, 0],
        [2, 1, 0],
        [1, 0, 1],
    ] {
        let (x, rep, seen) = run(empty, steps);
        // The same QPs are solved for A and B, with the same warm starts: the same bits.
        assert_eq!(
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            x0.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "{empty:?}: {x:?} vs {x0:?}"
        );
        assert_eq!(rep.status, Status::Optimal, "{empty:?}");
        assert_eq!(rep.iterations, rep0.iterations, "{empty:?}");
        let [a, b] = levels_of(empty);
        for (k, k0) in [(a, 0), (b, 1)] {
            assert_eq!(rep.level[k], rep0.level[k0], "{empty:?} level {k}");
        }
        // Only A's and B's QPs, every cycle.
        let want: Vec<usize> = (0..steps).flat_map(|_| [a, b]).collect();
        assert_eq!(seen, want, "{empty:?}");
        assert_eq!(seen0.len(), want.len());
        for k in (0..rep.levels).filter(|&k| k != a && k != b) {
            let l = &rep.level[k];
            assert_eq!(l.status, Status::Optimal, "{empty:?} level {k}");
            assert_eq!((l.iterations, l.rank, l.fallback), (0, 0, false));
            assert_eq!((l.residual, l.slack_norm), (0.0, 0.0));
            // The nullspace left by the level above: before A the hard equality's (4), then
            // what A and B left.
            let above = if k < a {
                4
            } else if k < b {
                rep.level[a].nullspace_dim
            } else {
                rep.level[b].nullspace_dim
            };
            assert_eq!(l.nullspace_dim, above, "{empty:?} level {k}");
        }
    }
}

/// An empty first level is solved: the hard equality `x0 + x1 + x2 = 3` has the minimum-norm
/// solution `(1, 1, 1)`, outside the bound `x0 <= 0.5`; the first level's QP moves it to the
/// closest point (in the nullspace) that satisfies the bound, `(0.5, 1.25, 1.25)`, and the
/// task level below (`x1 - x2 = 0.5`, whose minimiser keeps `x0 = 0.5` active) ends at
/// `(0.5, 1.5, 1.0)`, both up to the regularisation's `eps` (1e-6 of a unit step: 1e-5).
#[test]
fn an_empty_first_level_still_enforces_the_bounds() {
    let mut ts = TaskStack::<f64, 3, 8, 4, 5>::new(3).unwrap();
    let one = |v: f64| Vector1::new(v);
    ts.add_hard(&Matrix1x3::new(1.0, 1.0, 1.0), &one(3.0), &one(3.0))
        .unwrap();
    ts.set_bounds(0, -10.0, 0.5).unwrap();
    ts.begin_level().unwrap();
    ts.begin_level().unwrap();
    ts.add_task(&Matrix1x3::new(0.0, 1.0, -1.0), &one(0.5), 1.0)
        .unwrap();
    // The task level's QP is built with direct solves off; with them on (the default) it is
    // solved in closed form with the bound held at its side (`WbcSettings::direct_solves`).
    for direct in [false, true] {
        let s = WbcSettings {
            direct_solves: direct,
            ..WbcSettings::default()
        };
        let mut h = HqpNullspace::<f64, 3, 6, 12, 5>::new();
        let mut seen = Vec::new();
        let rep = h.solve_with(&ts, &s, false, |lev, _| seen.push(lev));
        assert_eq!(rep.status, Status::Optimal);
        let want: &[usize] = if direct { &[0] } else { &[0, 1] };
        assert_eq!(seen, want, "direct {direct}");
        assert_eq!(rep.level[1].direct, direct);
        assert_eq!(
            rep.level[1].active, 1,
            "x0 <= 0.5 stays active (direct {direct})"
        );
        let x = h.solution();
        for (xi, want) in x.iter().zip([0.5, 1.5, 1.0]) {
            assert!((xi - want).abs() <= 1e-5, "{x:?}");
        }
        assert!(x[0] <= 0.5 + 1e-12, "{x:?}");
    }
}
