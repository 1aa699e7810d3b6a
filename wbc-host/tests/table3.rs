//! The paper's Table 3, every cell that can be computed, on small problems with closed-form
//! answers: strict hierarchy, Pareto optimality under the hierarchy (the paper's Fig. 4
//! example), and how each method treats a soft inequality. (The continuous-transition row is
//! `continuity.rs`; the computation-efficiency row is the arm benchmark, not a test.)
//!
//! Every problem is over `x` in R^2 with no hard constraints, rows of norm ~1 and targets of
//! size ~1, solved with the default settings (`eps = 1e-6` on every QP). `eps` moves each
//! level's minimiser by about `eps |x| / sigma_min^2` (here ~1e-6), which sets the tolerance
//! `EPS_TOL = 1e-5` wherever a closed-form optimum is compared.

use nalgebra::{Matrix1x2, Matrix2, Vector1, Vector2};
use wbc_host::formulation::ghc::Ghc;
use wbc_host::formulation::hqp_original::{Backend, HqpOriginal};
use wbc_host::formulation::priority::{GhcPriority, Psi, RhpPriority};
use wbc_host::formulation::rhp::Rhp;
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;

type Stack = TaskStack<f64, 2, 4, 1, 3>;

/// Closed-form comparisons: `eps = 1e-6` (module docs).
const EPS_TOL: f64 = 1e-5;

/// A task row: equality `a x = b` or soft `a x <= b`.
#[derive(Clone, Copy)]
enum Row {
    Eq([f64; 2], f64),
    SoftUpper([f64; 2], f64),
}

/// One task per level, in priority order, with row weight `w` each.
fn stack(rows: &[Row], w: &[f64]) -> Stack {
    let mut ts = Stack::new(2).unwrap();
    for (r, &wt) in rows.iter().zip(w) {
        ts.begin_level().unwrap();
        match *r {
            Row::Eq(a, b) => ts
                .add_task(&Matrix1x2::new(a[0], a[1]), &Vector1::new(b), wt)
                .unwrap(),
            Row::SoftUpper(a, b) => ts
                .add_soft_inequality(
                    &Matrix1x2::new(a[0], a[1]),
                    &Vector1::new(f64::NEG_INFINITY),
                    &Vector1::new(b),
                    wt,
                )
                .unwrap(),
        }
    }
    ts
}

/// The five methods of Table 3 on `ts` (all rows weight 1 for the hierarchical ones): GHC
/// and RHP with the strict hierarchy in level order. Returns `(name, x)`.
fn all_methods(rows: &[Row], wqp_weights: &[f64]) -> Vec<(&'static str, Vec<f64>)> {
    let s = WbcSettings::<f64>::default();
    let ones = vec![1.0; rows.len()];
    let ts = stack(rows, &ones);
    let r = rows.len();
    let mut out = Vec::new();

    let tw = stack(rows, wqp_weights);
    let mut wqp = Wqp::<f64, 2, 4, 4>::new();
    let rep = wqp.solve(&tw, &s, false);
    assert_eq!(rep.status, Status::Optimal, "wqp");
    out.push(("wqp", wqp.solution().to_vec()));

    let (x, levels) = HqpOriginal::new(Backend::Kernel).solve(&ts, &s, |_, _| {});
    assert!(
        levels.iter().all(|l| l.status == Status::Optimal),
        "hqp-original"
    );
    out.push(("hqp-original", x));

    let mut hqp = HqpNullspace::<f64, 2, 4, 4, 3>::new();
    let rep = hqp.solve(&ts, &s, false);
    assert_eq!(rep.status, Status::Optimal, "hqp-nullspace");
    out.push(("hqp-nullspace", hqp.solution().to_vec()));

    let mut ghc = Ghc::<f64, 2, 1, 8, 4, 3>::new(2);
    let rep = ghc.solve(&ts, &GhcPriority::strict(r).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal, "ghc");
    out.push(("ghc", ghc.solution().to_vec()));

    let mut rhp = Rhp::<f64, 2, 4, 4, 3, 3>::new();
    let rep = rhp.solve(&ts, &RhpPriority::strict(r).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal, "rhp");
    out.push(("rhp", rhp.solution().to_vec()));
    out
}

fn residual(row: Row, x: &[f64]) -> f64 {
    match row {
        Row::Eq(a, b) => a[0] * x[0] + a[1] * x[1] - b,
        Row::SoftUpper(a, b) => (a[0] * x[0] + a[1] * x[1] - b).max(0.0),
    }
}

/// Row "strict hierarchy": two conflicting tasks on the same direction, `x0 = 1` above
/// `x0 = -1`. The hierarchical methods satisfy the first exactly (up to eps); WQP (weights
/// 1000 / 1) trades: `x0 = (1000 - 1) / (1000 + 1)`, off by `2/1001`.
#[test]
fn strict_hierarchy_row() {
    let rows = [Row::Eq([1.0, 0.0], 1.0), Row::Eq([1.0, 0.0], -1.0)];
    for (name, x) in all_methods(&rows, &[1000.0, 1.0]) {
        let top = residual(rows[0], &x).abs();
        if name == "wqp" {
            let closed = 999.0 / 1001.0;
            assert!(
                (x[0] - closed).abs() < EPS_TOL,
                "wqp x0 {} vs {closed}",
                x[0]
            );
            assert!(top > 1e-3, "WQP must not be strict: top residual {top:e}");
        } else {
            assert!(top < EPS_TOL, "{name}: top residual {top:e}");
        }
    }
}

/// The paper's Fig. 4: two one-row tasks in R^2 that can both be met, at `x*`. The transition
/// ends (`alpha = 1`) with task 1 above task 2: GHC's `Psi` (29) `[[0, 0], [1, 0]]`, RHP's
/// (30) `[[1, 0], [1, 1]]`. The lexicographic optimum, solved independently in closed form,
/// is `x*` itself (task 1 exactly, then task 2 exactly in task 1's solution set). RHP returns
/// it: Pareto optimal under the hierarchy. GHC meets task 1 but not task 2 although `x*`
/// meets both: its solution is dominated, not Pareto optimal.
#[test]
fn pareto_under_hierarchy_row_fig4() {
    let (a1, b1) = ([1.0, 0.4], 0.8);
    let (a2, b2) = ([0.3, 1.0], -0.5);
    // Lexicographic optimum: both rows exactly (2 x 2 solve).
    let m = Matrix2::new(a1[0], a1[1], a2[0], a2[1]);
    let xstar = m.lu().solve(&Vector2::new(b1, b2)).unwrap();
    let rows = [Row::Eq(a1, b1), Row::Eq(a2, b2)];
    let ts = stack(&rows, &[1.0, 1.0]);
    let s = WbcSettings::<f64>::default();

    let alpha = 1.0;
    let ghc_psi = Psi::<f64, 3, 3>::from_rows(&[[1.0 - alpha, 1.0 - alpha], [alpha, 0.0]]).unwrap();
    let mut ghc = Ghc::<f64, 2, 1, 8, 4, 3>::new(2);
    let rep = ghc.solve(&ts, &GhcPriority::new(ghc_psi, 1e-12).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal);
    let xg = ghc.solution().to_vec();

    let rhp_psi = Psi::<f64, 3, 3>::from_rows(&[[alpha, 0.0], [alpha, 1.0]]).unwrap();
    let mut rhp = Rhp::<f64, 2, 4, 4, 3, 3>::new();
    let rep = rhp.solve(&ts, &RhpPriority::new(rhp_psi, 1e-12).unwrap(), &s, false);
    assert_eq!(rep.status, Status::Optimal);
    let xr = rhp.solution().to_vec();

    let dist = |x: &[f64]| ((x[0] - xstar[0]).powi(2) + (x[1] - xstar[1]).powi(2)).sqrt();
    assert!(dist(&xr) < EPS_TOL, "RHP {xr:?} vs x* {xstar:?}");
    // GHC: task 1 holds, task 2 clearly does not, while x* meets both (dominated).
    assert!(residual(rows[0], &xg).abs() < EPS_TOL, "GHC task 1 {xg:?}");
    let r2 = residual(rows[1], &xg).abs();
    assert!(r2 > 0.1, "GHC task 2 residual {r2} (x* has 0)");
    // In closed form: GHC's x = z1 + P2 z2, z_i = a_i b_i / |a_i|^2 (each task alone),
    // P2 = I - n1 n1' with n1 = a1 / |a1|.
    let n1 = Vector2::new(a1[0], a1[1]).normalize();
    let z = |a: [f64; 2], b: f64| Vector2::new(a[0], a[1]) * (b / (a[0] * a[0] + a[1] * a[1]));
    let p2 = Matrix2::identity() - n1 * n1.transpose();
    let closed = z(a1, b1) + p2 * z(a2, b2);
    assert!(
        (xg[0] - closed[0]).abs() < EPS_TOL && (xg[1] - closed[1]).abs() < EPS_TOL,
        "GHC {xg:?} vs closed form {closed:?}"
    );
    // The other hierarchical methods reach x* too; so does WQP here (no conflict).
    for (name, x) in all_methods(&rows, &[1000.0, 1.0]) {
        if name != "ghc" {
            assert!(dist(&x) < EPS_TOL, "{name} {x:?} vs x* {xstar:?}");
        }
    }
}

/// Row "Pareto optimum" for WQP in the plain multi-objective sense: with conflicting tasks
/// (`x0 = 1` and `x0 + x1 = -1`, weights 10 / 1), no point of a fine grid around the WQP
/// solution improves one task without worsening the other (dominance checked directly,
/// independently of the weighted-sum argument).
#[test]
fn wqp_is_pareto_optimal() {
    let rows = [
        Row::Eq([1.0, 0.0], 1.0),
        Row::Eq([1.0, 1.0], -1.0),
        Row::Eq([0.0, 1.0], 3.0),
    ];
    let x = all_methods(&rows, &[10.0, 1.0, 0.5])
        .into_iter()
        .find(|(n, _)| *n == "wqp")
        .unwrap()
        .1;
    let f = |p: &[f64]| rows.map(|r| residual(r, p).powi(2));
    let fx = f(&x);
    let (h, n) = (1e-3, 400);
    for i in -n..=n {
        for j in -n..=n {
            let p = [x[0] + i as f64 * h, x[1] + j as f64 * h];
            let fp = f(&p);
            // A dominating point is no worse on every task and better on one, beyond the
            // eps-level perturbation of the WQP minimiser.
            let no_worse = fp.iter().zip(&fx).all(|(a, b)| *a <= b + 1e-9);
            let better = fp.iter().zip(&fx).any(|(a, b)| *a < b - 1e-6);
            assert!(
                !(no_worse && better),
                "{p:?} dominates the WQP solution {x:?}"
            );
        }
    }
}

/// Soft inequalities: a soft `x0 <= 0.5` above the equality task `x0 = 1`. HQP (both forms)
/// and RHP keep the higher soft inequality (its slack is frozen for the lower level, eq. 16d
/// and 21d): `x0 = 0.5`. WQP (weights 1 / 1) and GHC (eq. 18b: one weighted term, not
/// prioritised) trade it off at `x0 = 0.75` (minimise `v^2 + (x0 - 1)^2` with
/// `x0 + v <= 0.5`). All five accept the soft row and solve to optimality.
#[test]
fn soft_inequality_row() {
    let rows = [
        Row::SoftUpper([1.0, 0.0], 0.5),
        Row::Eq([1.0, 0.0], 1.0),
        Row::Eq([0.0, 1.0], 0.3),
    ];
    for (name, x) in all_methods(&rows, &[1.0, 1.0, 1.0]) {
        let viol = residual(rows[0], &x);
        match name {
            "wqp" | "ghc" => assert!(
                (x[0] - 0.75).abs() < EPS_TOL,
                "{name} trades the soft row: x0 = {}",
                x[0]
            ),
            _ => assert!(
                viol < EPS_TOL,
                "{name} violates the higher soft row by {viol}"
            ),
        }
        // The third task is independent of the others: every method meets it.
        assert!((x[1] - 0.3).abs() < EPS_TOL, "{name}: x1 = {}", x[1]);
    }
}
