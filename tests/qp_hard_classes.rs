//! The kernel QP solver on the hard classes of issue 10 ("the solver tells the truth on hard
//! problems: no false unbounded or infeasible, no wrong optimal"), one test per class.
//!
//! Each test builds its class with [`wbc_host::gen_hard`] (hundreds of seeded problems whose
//! expected status, and for optimal ones the objective and, when unique, `x*`, are known by
//! construction), solves every problem with the kernel (`QpSolver<_, 24, 48>`, default
//! settings) in f64, cold and warm-started from the previous problem of the class, and in
//! f32 on the problems that are meaningful in f32 (`Known::f32`; the classes and why are
//! listed at [`wbc_host::gen_hard::HardClass`]: near-dependent, inconsistent, objective
//! scaling within the f32 input range, LPs, and the boxed rank-deficient semidefinite kind;
//! not the variable/row scaling, the ill-conditioned class, nor the weak-curvature and rank-1
//! semidefinite kinds), and with Clarabel at tight settings for reference. Every answer is
//! judged by [`wbc_host::hard_check::judge`] against the known answer, never against
//! another solver; the tolerances (violation `1e-8` / `1e-4` of the constraint's scale,
//! objective `1e-7` / `1e-3` of the size of its terms, `x` `max(1e-6, 100 kappa u)` /
//! `max(1e-3, 100 kappa u)` in f64 / f32) are stated and justified in that module's docs.
//!
//! Run with `--nocapture` for the per-class table (problems, correct, wrong "optimal", false
//! infeasible, false unbounded, iteration limit, other, median and worst iterations);
//! `cargo run --release --example hard_classes` prints the whole table in one go.
//!
//! Each class test asserts that the kernel is 100% correct in every configuration; the
//! failure message counts the wrong answers and lists the first ones (the README's "Hard
//! problems" table, from `cargo run --release --example hard_classes`, counts them all).
//!
//! [`clarabel_confirms_the_generators`] checks the generators themselves with an independent
//! solver: on the kinds where Clarabel is reliable it must agree with every known answer.

use wbc_host::gen_hard::{HardClass, HardQp};
use wbc_host::hard_check::{kernel_tallies, run_clarabel, table_header, table_row, tally, TOL_F64};

/// Runs every configuration on `class`, prints its table rows, and asserts that the kernel
/// answered every problem correctly in each.
fn check(class: HardClass) {
    let problems = class.problems();
    let kernel = kernel_tallies(&problems);
    let clarabel = tally(&problems, &run_clarabel(&problems), &TOL_F64);
    let mut table = vec![table_header()];
    for (solver, t) in &kernel {
        table.push(table_row(class.name(), solver, t));
    }
    table.push(table_row(class.name(), "clarabel (reference)", &clarabel));
    eprintln!("{}", table.join("\n"));
    let wrong: Vec<String> = kernel
        .iter()
        .filter(|(_, t)| !t.all_correct())
        .map(|(solver, t)| {
            format!(
                "{solver}: {} of {} wrong, first: \n  {}",
                t.problems - t.correct,
                t.problems,
                t.failures
                    .iter()
                    .take(8)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join("\n  ")
            )
        })
        .collect();
    assert!(
        wrong.is_empty(),
        "{}: the kernel is not always right:\n{}",
        class.name(),
        wrong.join("\n")
    );
}

/// Class 1: near-dependent, consistent equalities (`a2 = a1 + 1e-8 p`, and clusters of
/// numerical rank `r < k`) with a box: optimal, `x*` known.
#[test]
fn c1_near_dependent_equalities() {
    check(HardClass::NearDependent);
}

/// Class 2: the same systems with a right-hand side moved by `1e-3..1e-1`: infeasible.
#[test]
fn c2_inconsistent_equalities() {
    check(HardClass::Inconsistent);
}

/// Class 3: one box QP with `H` and `f` scaled by `10^k`, `k = -20..=20`: the same `x*`.
#[test]
fn c3_objective_scaling() {
    check(HardClass::ObjectiveScaling);
}

/// Class 4: variables scaled by `10^+-3` and rows by `10^+-6`: `x*` scales with them.
#[test]
fn c4_variable_and_row_scaling() {
    check(HardClass::Scaling);
}

/// Class 5: LPs: Klee-Minty cubes, degenerate vertices, unbounded rays, solutions at `1e14`.
#[test]
fn c5_linear_programs() {
    check(HardClass::Lp);
}

/// Class 6: ill-conditioned positive definite `H` (`diag(1e6, 1e-6)`, `1e-12 M`, `cond` up
/// to `1e12`).
#[test]
fn c6_ill_conditioned() {
    check(HardClass::IllConditioned);
}

/// Class 7: semidefinite `H` (weak `1e-8` curvature, rank 1 with an equality, rank
/// deficient with a box), bounded.
#[test]
fn c7_semidefinite() {
    check(HardClass::Semidefinite);
}

/// An independent check of the generators: on the kinds whose data are well scaled for an
/// interior-point method (no `10^+-20` objective, no `1e14` bounds, no `5^18` right-hand
/// sides, no curvature below `1e-6` that its tolerances cannot resolve), Clarabel agrees with
/// every known answer under the same verdict: the statuses (infeasible, unbounded) and the
/// optima built backwards from KKT points are what an independent solver finds.
#[test]
fn clarabel_confirms_the_generators() {
    let kinds = [
        "near_dependent/",
        "inconsistent/",
        "objective_scaling/base0(k=0,",
        "objective_scaling/base3(k=0,",
        "objective_scaling/base7(k=0,",
        "scaling/",
        "lp/degenerate",
        "lp/unbounded",
        "lp/klee_minty_eps",
        "ill_conditioned/diagonal",
        "semidefinite/rank_one",
        "semidefinite/rank_deficient",
    ];
    let mut checked = 0;
    for class in HardClass::ALL {
        let problems: Vec<HardQp> = class
            .problems()
            .into_iter()
            .filter(|p| {
                let name = p.qp.name.as_deref().unwrap_or("");
                kinds.iter().any(|k| name.starts_with(k))
            })
            .collect();
        let t = tally(&problems, &run_clarabel(&problems), &TOL_F64);
        checked += t.problems;
        assert!(
            t.all_correct(),
            "{}: Clarabel disagrees with the generator on {} of {}:\n{}",
            class.name(),
            t.problems - t.correct,
            t.problems,
            t.failures[..t.failures.len().min(10)].join("\n")
        );
    }
    // Every kind above matched something (a renamed kind would silently check nothing).
    assert!(checked >= 1500, "only {checked} problems checked");
}
