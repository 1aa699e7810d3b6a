//! Issue 11's robustness family: degenerate QPs with `~100` variables and many weakly active
//! or redundant constraints (more active constraints at `x*` than variables, a quarter of them
//! with zero multipliers; [`wbc_host::gen_hard::large_degenerate_family`]), solved by the
//! kernel at the `wbc` tool's capacity `QpSolver<_, 128, 512>` with default settings.
//!
//! Asserted: every answer correct against the known `x*` and objective
//! ([`wbc_host::hard_check::judge`], the hard classes' tolerances, which that module states
//! and justifies), in f64 cold and warm (each solve warm-started from the previous problem's
//! working set, of another problem: the warm start must recover), and in f32 cold; and every
//! solve well within the default iteration limit: at most a quarter of
//! `Settings::max_iterations` working-set changes (a solve that stalls or cycles on the
//! degenerate vertex runs into the limit; a correct one needs about one change per active
//! constraint, `~1.05 n`, plus the drops of constraints that enter and leave). Clarabel
//! confirms the generator: it must agree with every known answer, at the same tolerances
//! except for `x` (see [`CLARABEL_TOL`]).

use wbc_host::gen_hard::large_degenerate_family;
use wbc_host::hard_check::{
    run_clarabel, run_kernel_at, table_header, table_row, tally, Tolerances, TOL_F32, TOL_F64,
};
use wbc_kernel::qp::Settings;

/// The `wbc` tool's capacity.
const N: usize = 128;
const M: usize = 512;

#[test]
fn large_degenerate_problems_are_solved_within_the_iteration_limit() {
    let problems = large_degenerate_family();
    assert!(problems.len() >= 50);
    let f32_problems: Vec<_> = problems.iter().filter(|p| p.known.f32).cloned().collect();
    assert_eq!(
        f32_problems.len(),
        problems.len(),
        "every problem is meant for f32 too"
    );
    let limit = Settings::<f64>::default().max_iterations / 4;
    let runs = [
        (
            "wbc kernel f64",
            tally(
                &problems,
                &run_kernel_at::<f64, N, M>(&problems, false),
                &TOL_F64,
            ),
        ),
        (
            "wbc kernel f64 --warm",
            tally(
                &problems,
                &run_kernel_at::<f64, N, M>(&problems, true),
                &TOL_F64,
            ),
        ),
        (
            "wbc kernel f32",
            tally(
                &f32_problems,
                &run_kernel_at::<f32, N, M>(&f32_problems, false),
                &TOL_F32,
            ),
        ),
    ];
    let mut table = vec![table_header()];
    for (solver, t) in &runs {
        table.push(table_row("large_degenerate", solver, t));
    }
    eprintln!("{}", table.join("\n"));
    for (solver, t) in &runs {
        assert!(
            t.all_correct(),
            "{solver}: {} of {} wrong, first:\n  {}",
            t.problems - t.correct,
            t.problems,
            t.failures[..t.failures.len().min(8)].join("\n  ")
        );
        assert!(
            t.worst_iterations() <= limit,
            "{solver}: {} working-set changes, more than a quarter of the limit ({limit})",
            t.worst_iterations()
        );
    }
}

/// The verdict's tolerances for Clarabel on this family: [`TOL_F64`] except an `x` tolerance
/// of `1e-4`. An interior-point method stops at a duality gap `t`; where strict
/// complementarity fails (a quarter of the active constraints here have zero multipliers)
/// its iterates approach `x*` only like `sqrt(t)`, not like `t`, and Clarabel's loosest stop
/// (its retry at its default `1e-8`, see `wbc_host::clarabel_qp`) gives `sqrt(1e-8) = 1e-4`.
/// (Measured: up to `7.7e-6` off `x*` on 11 of the 60 problems, with the objective and the
/// constraints within [`TOL_F64`]; the kernel, an active-set method that ends on the exact
/// minimiser of its working set, is held to `1e-6`.)
const CLARABEL_TOL: Tolerances = Tolerances {
    x_base: 1e-4,
    ..TOL_F64
};

#[test]
fn clarabel_confirms_the_large_degenerate_generator() {
    let problems = large_degenerate_family();
    let t = tally(&problems, &run_clarabel(&problems), &CLARABEL_TOL);
    assert!(
        t.all_correct(),
        "Clarabel disagrees with the generator on {} of {}:\n{}",
        t.problems - t.correct,
        t.problems,
        t.failures[..t.failures.len().min(10)].join("\n")
    );
}
