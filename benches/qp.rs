//! Timing of the kernel's dense QP solver against Clarabel on robot-like least-squares QPs.
//!
//! # Problems
//!
//! The families of `wbc_host::bench_families` (defined there once, for this bench, `wbc qp
//! gen` and `benches/compare_solvers.sh`): `random_qp` / `drifting_sequence_opts` with
//! `H = J'J + 1e-3 I` (Gaussian `J` with `2n` rows), `bounded_var_prob = 1.0` (every variable
//! gets a box; each side is finite with probability 0.9) in two sizes:
//!
//! | family | n | equalities | inequality rows | kernel capacity |
//! |---|---|---|---|---|
//! | `n8_f64` | 8 | 4 | 8 | `QpProblem<f64, 8, 12>` |
//! | `n8_f32` | 8 | 4 | 8 | `QpProblem<f32, 8, 12>` (the same problems, rounded to `f32`) |
//! | `n40_f64` | 40 | 20 | 60 | `QpProblem<f64, 40, 80>` |
//!
//! Each family has a *cold pool* of 64 independently seeded problems (seeds 8 000.. and
//! 40 000..) and a *drift pool* of 8 sequences of 32 steps (drift `0.01`, seeds 9 000.. and
//! 41 000.., see `drifting_sequence_opts`). Every timed
//! iteration moves to the next problem of the pool, so branch predictors and caches do not
//! learn a single problem.
//!
//! # What is timed
//!
//! * **kernel cold** — "setup + solve": copying the precomputed `H`, `f`, `A`, `bl`, `bu`,
//!   `lb`, `ub` (already in the scalar type, as a controller would write its matrices) into
//!   a `QpProblem` of fixed size (`hessian_mut`, `linear_mut`, `set_row`, `set_var_bounds`),
//!   then `QpSolver::solve` (validation, Cholesky, the dual active-set iteration, multipliers
//!   and the solve summary).
//! * **kernel warm** — the same fill, then `QpSolver::solve_warm` on step `k` of a drifting
//!   sequence with the solver holding the working set of step `k - 1` of the same sequence
//!   (one solver per sequence; the steps are walked forwards and backwards, so every
//!   transition is one drift step).
//! * **Clarabel** — `clarabel_qp::solve_with` at Clarabel's own default accuracy (gap and
//!   feasibility `1e-8`, `tol_ktratio` `1e-6`; the cross-check's tighter tolerances would only
//!   add iterations). In the criterion groups the whole call is timed (input check,
//!   dense-to-CSC conversion, `DefaultSolver::new`, `solve`, copying `x` out). In the summary,
//!   Clarabel's *setup + solve* only (`DefaultSolver::new` + `solve`, the `solve_time_us`
//!   that `solve_with` measures itself with `Instant`), i.e. the conversion is excluded, which
//!   favours Clarabel: a controller could build the CSC data directly, while the kernel's
//!   setup is included. Clarabel has no warm start; on the drift pool it is cold. (The sanity
//!   pass compares against `clarabel_qp::solve`, the tight cross-check.)
//!
//! # Summary
//!
//! After the criterion groups (in `cargo bench` mode only, not `cargo test --benches` or
//! `--list`) a summary times every problem of every pool a fixed number of times with
//! `std::time::Instant` (the pools are cycled, one problem per measurement), takes the median
//! per problem and reports the median (and 90th percentile) over problems and the ratios to
//! Clarabel, and writes the table to `target/qp-bench-summary.txt`. DAQP and the other
//! solvers are timed side by side on the same problems by `benches/compare_solvers.sh`
//! (through `wbc qp gen`). Nothing here asserts on timing; a sanity pass before timing checks
//! that every problem solves and prints the largest difference from Clarabel's solution.

mod common;
use common::{bench_mode, config, load_average, median_of_medians, slots};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use wbc_host::bench_families::{
    Size, COLD_POOL as POOL, DRIFT_SEQUENCES as SEQS, DRIFT_STEPS as STEPS, N40, N8,
};
use wbc_host::clarabel_qp;
use wbc_host::dense::DenseQp;
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

/// Summary: timed runs per problem for the kernel and for Clarabel.
const REPS_KERNEL: usize = 31;
const REPS_CLARABEL: usize = 5;
/// Summary: Clarabel (which has no warm start) runs on every this-many-th drift step only.
const CLARABEL_DRIFT_STRIDE: usize = 4;
/// Clarabel's timing settings: `clarabel_qp::settings()` (silent, `max_iter` 500) with
/// Clarabel's default accuracy put back (the `DefaultSettings::default()` values). A macro
/// because the root package does not depend on `clarabel` and cannot name the type.
macro_rules! clarabel_settings {
    () => {{
        let mut s = clarabel_qp::settings();
        s.tol_gap_abs = 1e-8;
        s.tol_gap_rel = 1e-8;
        s.tol_feas = 1e-8;
        s.tol_ktratio = 1e-6;
        s.reduced_tol_gap_abs = 5e-5;
        s.reduced_tol_gap_rel = 5e-5;
        s.reduced_tol_feas = 1e-4;
        s
    }};
}

/// The problems of one family as `DenseQp`s (for Clarabel and for conversion).
struct Pools {
    cold: Vec<DenseQp>,
    drift: Vec<Vec<DenseQp>>,
}

impl Pools {
    fn new(s: Size) -> Self {
        let cold = (0..POOL as u64)
            .map(|k| s.cold_problem(s.seed + k))
            .collect();
        let drift = (0..SEQS as u64)
            .map(|k| s.drift_sequence(s.drift_seed(k), STEPS))
            .collect();
        Self { cold, drift }
    }
}

/// One problem's data precomputed in the kernel's scalar type, row-major, as a controller
/// holds it before writing it into the solver's container.
struct Data<T> {
    n: usize,
    m: usize,
    h: Vec<T>,
    f: Vec<T>,
    a: Vec<T>,
    bl: Vec<T>,
    bu: Vec<T>,
    lb: Vec<T>,
    ub: Vec<T>,
}

impl<T: Real> Data<T> {
    fn new(qp: &DenseQp) -> Self {
        let cv = |v: &[f64]| v.iter().map(|&x| T::c(x)).collect::<Vec<T>>();
        Self {
            n: qp.n,
            m: qp.m,
            h: cv(&qp.h),
            f: cv(&qp.f),
            a: cv(&qp.a),
            bl: cv(&qp.bl),
            bu: cv(&qp.bu),
            lb: cv(&qp.lb),
            ub: cv(&qp.ub),
        }
    }

    /// Writes every used entry of `p` (sized `n x m` beforehand; nothing else is touched).
    /// `H` is symmetric, so its rows are copied as the container's (column-major) columns.
    #[inline]
    fn fill<const N: usize, const M: usize>(&self, p: &mut QpProblem<T, N, M>) {
        let n = self.n;
        {
            let h = p.hessian_mut().as_mut_slice();
            for j in 0..n {
                h[j * N..j * N + n].copy_from_slice(&self.h[j * n..(j + 1) * n]);
            }
        }
        p.linear_mut().as_mut_slice()[..n].copy_from_slice(&self.f);
        for i in 0..self.m {
            p.set_row(i, &self.a[i * n..(i + 1) * n], self.bl[i], self.bu[i])
                .expect("row fits");
        }
        for j in 0..n {
            p.set_var_bounds(j, self.lb[j], self.ub[j])
                .expect("variable fits");
        }
    }
}

/// A family converted to the kernel's scalar type.
struct KernelPools<T> {
    cold: Vec<Data<T>>,
    drift: Vec<Vec<Data<T>>>,
}

impl<T: Real> KernelPools<T> {
    fn new(p: &Pools) -> Self {
        Self {
            cold: p.cold.iter().map(Data::new).collect(),
            drift: p
                .drift
                .iter()
                .map(|s| s.iter().map(Data::new).collect())
                .collect(),
        }
    }
}

/// Steps `0, 1, .., len-1, len-2, .., 1` (then back to 0): consecutive entries, including the
/// wrap-around, are always one drift step apart.
fn ping_pong(len: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..len).collect();
    v.extend((1..len - 1).rev());
    v
}

// ---------------------------------------------------------------------------------------------
// Sanity pass (not timed).
// ---------------------------------------------------------------------------------------------

/// Solves every problem once cold and the sequences warm, compares with Clarabel and prints
/// one line per family. Returns the line (also used in the summary file).
fn sanity<T: Real, const N: usize, const M: usize>(
    name: &str,
    pools: &Pools,
    kp: &KernelPools<T>,
) -> String {
    let s = Settings::<T>::default();
    let mut p = QpProblem::<T, N, M>::new(kp.cold[0].n, kp.cold[0].m).expect("capacity");
    let mut solver = QpSolver::<T, N, M>::new();
    let (mut bad, mut dx_max, mut it_cold, mut active) = (0usize, 0.0f64, 0u64, 0u64);
    let mut check = |x: &[T], qp: &DenseQp| {
        let r = clarabel_qp::solve(qp);
        if let Some(xc) = r.x {
            let scale = 1.0 + xc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let d = x
                .iter()
                .zip(&xc)
                .fold(0.0f64, |a, (k, c)| a.max((k.to_f64() - c).abs()));
            dx_max = dx_max.max(d / scale);
        }
    };
    for (d, qp) in kp.cold.iter().zip(&pools.cold) {
        d.fill(&mut p);
        let info = solver.solve(&p, &s);
        if info.status != Status::Optimal {
            bad += 1;
        }
        it_cold += u64::from(info.iterations);
        active += u64::from(info.active);
        check(solver.solution(), qp);
    }
    let (mut bad_warm, mut it_warm, mut it_drift_cold, mut warm_n) = (0usize, 0u64, 0u64, 0u64);
    let mut cold_solver = QpSolver::<T, N, M>::new();
    for seq in &kp.drift {
        solver.clear_working_set();
        for (k, d) in seq.iter().enumerate() {
            d.fill(&mut p);
            let info = solver.solve_warm(&p, &s);
            if k > 0 {
                if info.status != Status::Optimal {
                    bad_warm += 1;
                }
                it_warm += u64::from(info.iterations);
                it_drift_cold += u64::from(cold_solver.solve(&p, &s).iterations);
                warm_n += 1;
            }
        }
    }
    let line = format!(
        "{name}: cold pool {}/{} optimal, mean {:.1} working-set changes, mean {:.1} active at \
         the optimum, max |x - x_clarabel| / (1 + |x_clarabel|_inf) = {dx_max:.1e}; drift pool \
         {}/{} warm solves optimal, mean working-set changes {:.2} warm vs {:.1} cold",
        POOL - bad,
        POOL,
        it_cold as f64 / POOL as f64,
        active as f64 / POOL as f64,
        warm_n as usize - bad_warm,
        warm_n,
        it_warm as f64 / warm_n as f64,
        it_drift_cold as f64 / warm_n as f64,
    );
    println!("{line}");
    line
}

// ---------------------------------------------------------------------------------------------
// Criterion groups.
// ---------------------------------------------------------------------------------------------

fn kernel_group<T: Real, const N: usize, const M: usize>(
    c: &mut Criterion,
    name: &str,
    pools: &Pools,
    with_clarabel: bool,
) {
    let kp = KernelPools::<T>::new(pools);
    sanity::<T, N, M>(name, pools, &kp);
    let s = Settings::<T>::default();
    let mut g = c.benchmark_group(format!("qp/{name}"));

    let mut p = QpProblem::<T, N, M>::new(kp.cold[0].n, kp.cold[0].m).expect("capacity");
    let mut solver = QpSolver::<T, N, M>::new();
    let mut k = 0usize;
    g.bench_function("kernel_cold", |b| {
        b.iter(|| {
            let d = &kp.cold[k];
            k = (k + 1) % POOL;
            d.fill(&mut p);
            black_box(solver.solve(black_box(&p), &s))
        })
    });

    // One solver per sequence, primed with step 0; iteration i serves sequence i % SEQS at
    // position (i / SEQS) of its ping-pong walk.
    let walk = ping_pong(STEPS);
    let mut solvers: Vec<QpSolver<T, N, M>> = kp
        .drift
        .iter()
        .map(|seq| {
            let mut sv = QpSolver::new();
            seq[0].fill(&mut p);
            sv.solve(&p, &s);
            sv
        })
        .collect();
    let mut i = SEQS;
    g.bench_function("kernel_warm", |b| {
        b.iter(|| {
            let sq = i % SEQS;
            let step = walk[(i / SEQS) % walk.len()];
            i += 1;
            kp.drift[sq][step].fill(&mut p);
            black_box(solvers[sq].solve_warm(black_box(&p), &s))
        })
    });
    // The same walk with the factors kept (`H` and `A` are fixed along a sequence).
    let mut i = SEQS;
    g.bench_function("kernel_update", |b| {
        b.iter(|| {
            let sq = i % SEQS;
            let step = walk[(i / SEQS) % walk.len()];
            i += 1;
            kp.drift[sq][step].fill(&mut p);
            black_box(solvers[sq].solve_update(black_box(&p), &s))
        })
    });

    if with_clarabel {
        // Clarabel takes milliseconds at n = 40: fewer samples keep the run short.
        g.sample_size(10);
        let mut k = 0usize;
        g.bench_function("clarabel", |b| {
            b.iter(|| {
                let qp = &pools.cold[k];
                k = (k + 1) % POOL;
                black_box(clarabel_qp::solve_with(black_box(qp), clarabel_settings!()))
            })
        });
    }
    g.finish();
}

fn bench_n8(c: &mut Criterion) {
    let pools = Pools::new(N8);
    kernel_group::<f64, 8, 12>(c, "n8_f64", &pools, true);
    kernel_group::<f32, 8, 12>(c, "n8_f32", &pools, false);
}

fn bench_n40(c: &mut Criterion) {
    let pools = Pools::new(N40);
    kernel_group::<f64, 40, 80>(c, "n40_f64", &pools, true);
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_n8, bench_n40
}

// ---------------------------------------------------------------------------------------------
// Summary with Instant.
// ---------------------------------------------------------------------------------------------

/// Medians (us) of one family.
struct Timings {
    cold: (f64, f64),
    warm: (f64, f64),
    drift_cold: (f64, f64),
}

fn time_kernel<T: Real, const N: usize, const M: usize>(kp: &KernelPools<T>) -> Timings {
    let s = Settings::<T>::default();
    let mut p = QpProblem::<T, N, M>::new(kp.cold[0].n, kp.cold[0].m).expect("capacity");
    let mut solver = QpSolver::<T, N, M>::new();
    let mut cold = slots(POOL, REPS_KERNEL);
    let drift_len = SEQS * (STEPS - 1);
    let mut warm = slots(drift_len, REPS_KERNEL);
    let mut drift_cold = slots(drift_len, REPS_KERNEL);
    for _ in 0..REPS_KERNEL {
        for (k, d) in kp.cold.iter().enumerate() {
            let t = Instant::now();
            d.fill(&mut p);
            black_box(solver.solve(black_box(&p), &s));
            cold[k].push(t.elapsed().as_secs_f64() * 1e6);
        }
        // Warm: walk each sequence from step 0 (untimed) so every timed solve starts from
        // the working set of the previous step; cold on the same problems for comparison.
        for (si, seq) in kp.drift.iter().enumerate() {
            seq[0].fill(&mut p);
            solver.solve(&p, &s);
            for (k, d) in seq.iter().enumerate().skip(1) {
                let t = Instant::now();
                d.fill(&mut p);
                black_box(solver.solve_warm(black_box(&p), &s));
                warm[si * (STEPS - 1) + k - 1].push(t.elapsed().as_secs_f64() * 1e6);
            }
        }
        for (si, seq) in kp.drift.iter().enumerate() {
            for (k, d) in seq.iter().enumerate().skip(1) {
                let t = Instant::now();
                d.fill(&mut p);
                black_box(solver.solve(black_box(&p), &s));
                drift_cold[si * (STEPS - 1) + k - 1].push(t.elapsed().as_secs_f64() * 1e6);
            }
        }
    }
    Timings {
        cold: median_of_medians(&mut cold),
        warm: median_of_medians(&mut warm),
        drift_cold: median_of_medians(&mut drift_cold),
    }
}

/// Clarabel medians (us): `(setup + solve, whole call)` on the cold pool and on every
/// `CLARABEL_DRIFT_STRIDE`-th step (from step 1) of the drift pool, a subset of the problems
/// the kernel's warm timing uses.
struct ClarabelTimings {
    cold: (f64, f64),
    cold_total: (f64, f64),
    drift: (f64, f64),
    mean_iters: f64,
}

fn time_clarabel(pools: &Pools) -> ClarabelTimings {
    let drift: Vec<&DenseQp> = pools
        .drift
        .iter()
        .flat_map(|s| s.iter().skip(1).step_by(CLARABEL_DRIFT_STRIDE))
        .collect();
    let mut cold = slots(POOL, REPS_CLARABEL);
    let mut cold_total = slots(POOL, REPS_CLARABEL);
    let mut dr = slots(drift.len(), REPS_CLARABEL);
    let mut iters = 0u64;
    for _ in 0..REPS_CLARABEL {
        for (k, qp) in pools.cold.iter().enumerate() {
            let t = Instant::now();
            let r = black_box(clarabel_qp::solve_with(black_box(qp), clarabel_settings!()));
            cold_total[k].push(t.elapsed().as_secs_f64() * 1e6);
            cold[k].push(r.solve_time_us);
            iters += u64::from(r.iterations);
        }
        for (k, qp) in drift.iter().enumerate() {
            let r = black_box(clarabel_qp::solve_with(black_box(qp), clarabel_settings!()));
            dr[k].push(r.solve_time_us);
        }
    }
    ClarabelTimings {
        cold: median_of_medians(&mut cold),
        cold_total: median_of_medians(&mut cold_total),
        drift: median_of_medians(&mut dr),
        mean_iters: iters as f64 / (REPS_CLARABEL * POOL) as f64,
    }
}

fn summary() {
    let mut out = String::new();
    let mut sanity_lines = Vec::new();
    let mut notes = Vec::new();
    let _ = writeln!(
        out,
        "QP benchmark summary: median over problems of each problem's median time, in \
         microseconds (p90 over problems in brackets).\n\
         Kernel: fill QpProblem from precomputed data + solve (cold) / solve_warm (warm, from \
         the previous drift step's working set).\n\
         Clarabel: DefaultSolver::new + solve (dense->CSC conversion excluded), Clarabel's \
         default tolerances (1e-8); no warm start, so 'warm' compares against Clarabel on the same drift problems.\n\
         Ratios: Clarabel time / kernel time (>1: kernel faster); DAQP and the other \
         solvers: benches/compare_solvers.sh. Kernel {REPS_KERNEL} runs, Clarabel \
         {REPS_CLARABEL} runs per problem; {POOL} cold problems, {SEQS}x{} warm steps per family (Clarabel: every \
         {CLARABEL_DRIFT_STRIDE}th).\nLoad average at the start: {}\n",
        STEPS - 1,
        load_average()
    );
    let _ = writeln!(
        out,
        "| problem | kernel cold | kernel warm | kernel cold (drift pool) | Clarabel cold | \
         Clarabel (drift pool) | Clarabel / kernel cold | Clarabel / kernel warm |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for spec in [N8, N40] {
        let pools = Pools::new(spec);
        let clar = time_clarabel(&pools);
        let rows: Vec<(String, Timings)> = if spec.n == 8 {
            let k64 = KernelPools::<f64>::new(&pools);
            let k32 = KernelPools::<f32>::new(&pools);
            sanity_lines.push(sanity::<f64, 8, 12>("n8_f64", &pools, &k64));
            sanity_lines.push(sanity::<f32, 8, 12>("n8_f32", &pools, &k32));
            vec![
                (
                    "n=8 f64 (4 eq, 8 ineq, box)".into(),
                    time_kernel::<f64, 8, 12>(&k64),
                ),
                (
                    "n=8 f32 (4 eq, 8 ineq, box)".into(),
                    time_kernel::<f32, 8, 12>(&k32),
                ),
            ]
        } else {
            let k64 = KernelPools::<f64>::new(&pools);
            sanity_lines.push(sanity::<f64, 40, 80>("n40_f64", &pools, &k64));
            vec![(
                "n=40 f64 (20 eq, 60 ineq, box)".into(),
                time_kernel::<f64, 40, 80>(&k64),
            )]
        };
        for (label, t) in rows {
            let _ = writeln!(
                out,
                "| {label} | {:.2} [{:.2}] | {:.2} [{:.2}] | {:.2} [{:.2}] | {:.1} [{:.1}] | \
                 {:.1} [{:.1}] | {:.1}x | {:.1}x |",
                t.cold.0,
                t.cold.1,
                t.warm.0,
                t.warm.1,
                t.drift_cold.0,
                t.drift_cold.1,
                clar.cold.0,
                clar.cold.1,
                clar.drift.0,
                clar.drift.1,
                clar.cold.0 / t.cold.0,
                clar.drift.0 / t.warm.0,
            );
        }
        notes.push(format!(
            "Clarabel {}: whole clarabel_qp::solve_with call (check + conversion + setup + solve) \
             {:.1} [{:.1}] us on the cold pool, mean {:.1} interior-point iterations",
            spec.label, clar.cold_total.0, clar.cold_total.1, clar.mean_iters
        ));
    }
    let _ = writeln!(out);
    for l in &notes {
        let _ = writeln!(out, "{l}");
    }
    let _ = writeln!(out, "Load average at the end: {}", load_average());
    let _ = writeln!(out, "\nSanity pass (untimed):");
    for l in &sanity_lines {
        let _ = writeln!(out, "  {l}");
    }
    common::publish(&out, "qp-bench-summary.txt");
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if bench_mode() {
        summary();
    }
}
