//! Solver workload of `benches/qp.rs`'s families, for instruction counting: the same seeded
//! problems (cold pools of 64, drift pools of 8 sequences of 32 steps), solved once each by
//! `QpSolver::solve` (cold), `solve_warm` along the sequences (warm) or `solve_update` along
//! them (update: `H` and `A` do not change along a sequence) inside one function,
//! `solve_all`, that a counter can isolate. `benches/qp_instructions.sh` runs it under
//! callgrind (load-independent: executed instructions, not time) at this revision and,
//! optionally, at an older one, side by side.
//!
//! ```text
//! cargo run --release --example qp_instructions -- FAMILY MODE
//! ```
//!
//! `FAMILY` is `n8_f64`, `n8_f32` or `n40_f64` (as in `benches/qp.rs`), `MODE` `cold`,
//! `warm` or `update`. Prints the number of solves, how many were optimal and the iterations; exits 1
//! on bad arguments or when a solve is not optimal (a count of a failing solver means
//! nothing).

use std::hint::black_box;
use std::process::ExitCode;

use wbc_host::dense::DenseQp;
use wbc_host::gen::{drifting_sequence_opts, random_qp, RandomQpOptions};
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

/// `benches/qp.rs`'s pool sizes, drift and seeds.
const POOL: u64 = 64;
const SEQS: u64 = 8;
const STEPS: usize = 32;
const DRIFT: f64 = 0.01;

/// Writes `qp` into a kernel problem of capacity `N x M` in the scalar type `T`.
fn convert<T: Real, const N: usize, const M: usize>(qp: &DenseQp) -> Option<QpProblem<T, N, M>> {
    let mut p = QpProblem::<T, N, M>::empty();
    p.reset(qp.n, qp.m).ok()?;
    let n = qp.n;
    for i in 0..n {
        for j in 0..n {
            p.hessian_mut()[(i, j)] = T::c(qp.h[i * n + j]);
        }
        p.linear_mut()[i] = T::c(qp.f[i]);
    }
    for i in 0..qp.m {
        let row: Vec<T> = qp.a[i * n..(i + 1) * n].iter().map(|&v| T::c(v)).collect();
        p.set_row(i, &row, T::c(qp.bl[i]), T::c(qp.bu[i])).ok()?;
    }
    for j in 0..n {
        p.set_var_bounds(j, T::c(qp.lb[j]), T::c(qp.ub[j])).ok()?;
    }
    Some(p)
}

/// How the pools are solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// `solve` on every cold problem.
    Cold,
    /// `solve_warm` along each sequence.
    Warm,
    /// `solve_update` along each sequence (its `H` and `A` are fixed).
    Update,
}

/// The counted region: every cold problem once, or every sequence warm from its start.
/// Returns (solves, optimal, iterations).
#[inline(never)]
fn solve_all<T: Real, const N: usize, const M: usize>(
    cold: &[QpProblem<T, N, M>],
    seqs: &[Vec<QpProblem<T, N, M>>],
    mode: Mode,
) -> (u32, u32, u32) {
    let s = Settings::<T>::default();
    let (mut solves, mut optimal, mut iterations) = (0, 0, 0);
    let mut tally = |i: wbc_kernel::qp::SolveInfo<T>| {
        solves += 1;
        optimal += u32::from(i.status == Status::Optimal);
        iterations += i.iterations;
    };
    if mode != Mode::Cold {
        for seq in seqs {
            let mut solver = QpSolver::<T, N, M>::new();
            for p in seq {
                tally(if mode == Mode::Update {
                    solver.solve_update(black_box(p), &s)
                } else {
                    solver.solve_warm(black_box(p), &s)
                });
            }
        }
    } else {
        let mut solver = QpSolver::<T, N, M>::new();
        for p in cold {
            tally(solver.solve(black_box(p), &s));
        }
    }
    (solves, optimal, iterations)
}

/// Builds the family's pools and runs [`solve_all`]; `false` when a solve is not optimal.
fn family<T: Real, const N: usize, const M: usize>(
    spec: (usize, usize, usize, u64),
    mode: Mode,
) -> bool {
    let (n, m_eq, m_ineq, seed) = spec;
    let o = RandomQpOptions {
        bounded_var_prob: 1.0,
        ..RandomQpOptions::default()
    };
    let cold: Option<Vec<_>> = (0..POOL)
        .map(|k| convert::<T, N, M>(&random_qp(seed + k, n, m_eq, m_ineq, &o)))
        .collect();
    let seqs: Option<Vec<Vec<_>>> = (0..SEQS)
        .map(|k| {
            drifting_sequence_opts(seed + 1_000 + k, n, m_eq, m_ineq, STEPS, DRIFT, &o)
                .iter()
                .map(convert::<T, N, M>)
                .collect()
        })
        .collect();
    let (Some(cold), Some(seqs)) = (cold, seqs) else {
        eprintln!("qp_instructions: a problem does not fit its capacity");
        return false;
    };
    let (solves, optimal, iterations) = solve_all(&cold, &seqs, mode);
    println!("solves {solves} optimal {optimal} iterations {iterations}");
    solves == optimal
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = match args.get(1).map(String::as_str) {
        Some("cold") => Mode::Cold,
        Some("warm") => Mode::Warm,
        Some("update") => Mode::Update,
        _ => {
            eprintln!("usage: qp_instructions n8_f64|n8_f32|n40_f64 cold|warm|update");
            return ExitCode::FAILURE;
        }
    };
    // (n, equalities, inequality rows, seed) as in benches/qp.rs.
    let ok = match args.first().map(String::as_str) {
        Some("n8_f64") => family::<f64, 8, 12>((8, 4, 8, 8_000), mode),
        Some("n8_f32") => family::<f32, 8, 12>((8, 4, 8, 8_000), mode),
        Some("n40_f64") => family::<f64, 40, 80>((40, 20, 60, 40_000), mode),
        _ => {
            eprintln!("usage: qp_instructions n8_f64|n8_f32|n40_f64 cold|warm|update");
            return ExitCode::FAILURE;
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
