//! Timing of one control step of the 4-DoF arm (spec `arm4.md`, scenario A) with WQP-1 and
//! HQP-nullspace, in `f64` and `f32`, against Clarabel and a DAQP reference.
//!
//! # States
//!
//! Scenario A is run once per algorithm and scalar with `sim::arm::run_kernel` (10 000 cycles
//! of 1 ms, plant integrated in the controller's scalar), recording every cycle's state
//! `(q, qd)` and every QP the controller solved (`step_with`'s callback). The **pool** is
//! cycles `0..30` (the torque bounds bind there) and every 10th cycle from 30 to 9990:
//! 1027 states. Replaying a recorded state through the same controller reproduces the
//! recorded cycle exactly (the sanity pass checks this on the full run).
//!
//! # What is timed
//!
//! * **step cold** — `ArmController::step` (model, task stack, QP build, solve, torque
//!   clamp) by a controller that has not stepped before, so every QP is solved cold. A fresh
//!   controller is cloned for every measured step outside the timing
//!   (`iter_batched_ref`, batches of 16; in the summary `clone_from` before the timer).
//! * **step warm** — the same call by a controller that has just stepped the previous cycle
//!   of the recorded trajectory (a clone of the controller primed along cycles `0..k`), so
//!   every QP warm-starts from the previous cycle's working set, as in the closed loop.
//!   Cycle 0 has no previous cycle and is left out (1026 states).
//! * **QP cold / QP warm** — the kernel's `QpSolver::solve` / `solve_warm` on the QPs the
//!   controller exported for that cycle (one QP for WQP-1, one per level for HQP-nullspace:
//!   four, plus a retry when a level needed the widened-bounds fallback), summed over the
//!   cycle: the QP solve alone, without model, task stack, QP build or nullspace bases. Warm
//!   uses one solver per level, primed on the previous cycle's QPs.
//! * **Clarabel** — the same exported QPs (widened to `f64`) solved by
//!   `clarabel_qp::solve_with` at Clarabel's default accuracy (`1e-8`, like
//!   `benches/qp.rs`), summed over the cycle's QPs. The criterion group times the whole call;
//!   the summary counts Clarabel's *setup + solve* only (`DefaultSolver::new` + `solve`, the
//!   dense-to-CSC conversion excluded, which favours Clarabel). Clarabel has no warm start.
//!
//! # Summary
//!
//! In `cargo bench` mode (not `cargo test --benches` or `--list`), after the criterion
//! groups, a summary pass times with `std::time::Instant` (one timer per control step, so
//! the ~20-30 ns of the two clock reads is included; the overhead is printed):
//!
//! * every pool state `REPS` times, the per-state median, then the median and 90th
//!   percentile over the pool;
//! * `FULL_RUNS` replays of the full 10 000-cycle run (warm: one controller stepping the
//!   whole trajectory; cold: a fresh controller per step), reporting the **worst observed**
//!   step time (the maximum over all steps of all replays; on a shared machine this is mostly
//!   preemption and interrupt noise, not the algorithm) and the worst per-cycle median over
//!   the replays (closer to the slowest cycle's intrinsic cost);
//! * ratios Clarabel / kernel (> 1: kernel faster) and kernel / DAQP (< 1: kernel faster),
//!   DAQP 0.11 (C, setup + solve, cold) measured on this machine: 1.46 us median per WQP-1
//!   QP and about 0.5 us per HQP-nullspace level QP (2.0 us per four-level step, QP solves
//!   only, no model or bases).
//!
//! The table is printed and written to `target/arm-bench-summary.txt`. Nothing asserts on
//! timing.

mod common;
use common::{bench_mode, config, load_average, median_of_medians, slots, stats};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, BatchSize, Criterion};
use nalgebra::Vector4;
use wbc_host::clarabel_qp;
use wbc_host::dense::DenseQp;
use wbc_host::sim::arm::{run_kernel, SimOptions};
use wbc_host::sim::output::Summary;
use wbc_host::sim::scenario::{Algo, ScenarioA, ScenarioId};
use wbc_kernel::arm4_control::{
    ArmCommand, ArmController, ArmParams, Priority, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::{QpProblem, QpSolver, Settings};
use wbc_kernel::Real;

/// Cycles of scenario A.
const STEPS: usize = 10_000;
/// The first cycles (torque bounds binding), all in the pool.
const HEAD: usize = 30;
/// Pool stride after the head.
const STRIDE: usize = 10;
/// Criterion: measured steps per batch of `iter_batched_ref` (each needs a controller clone).
const BATCH: u64 = 16;
/// Summary: timed runs per pool state (kernel) and per pool state (Clarabel).
const REPS: usize = 15;
const REPS_CLARABEL: usize = 3;
/// Summary: replays of the full run for the worst case.
const FULL_RUNS: usize = 5;
/// DAQP 0.11 (C), setup + solve, cold, median on this machine: one WQP-1 QP, one HQP level QP.
const DAQP_WQP1_US: f64 = 1.46;
const DAQP_HQP_LEVEL_US: f64 = 0.5;
/// HQP-nullspace levels per scenario-A step.
const HQP_LEVELS: f64 = 4.0;
/// The aim for one whole HQP-nullspace control step.
const AIM_HQP_STEP_US: f64 = 1.5;

/// Clarabel's timing settings: `clarabel_qp::settings()` (silent, `max_iter` 500) with
/// Clarabel's default accuracy put back (the `DefaultSettings::default()` values), as in
/// `benches/qp.rs`. A macro because the root package does not depend on `clarabel`.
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

/// One QP solver per level, as in the controller's HQP workspace.
type Solvers<T> = [QpSolver<T, 8, 16>; ARM_LEVELS];
/// The QPs of one cycle: `(level, problem)` in the order the controller solved them.
type CycleQps<T> = Vec<(usize, QpProblem<T, 8, 16>)>;

/// An algorithm of the benchmark.
#[derive(Clone, Copy)]
struct Variant {
    label: &'static str,
    algo: Algo,
    /// DAQP's time for the same QPs of one step (microseconds).
    daqp_us: f64,
    daqp_note: &'static str,
}

const WQP1: Variant = Variant {
    label: "wqp1",
    algo: Algo::Wqp1,
    daqp_us: DAQP_WQP1_US,
    daqp_note: "DAQP 1.46 us/QP",
};
const HQP: Variant = Variant {
    label: "hqp_nullspace",
    algo: Algo::HqpNullspace,
    daqp_us: DAQP_HQP_LEVEL_US * HQP_LEVELS,
    daqp_note: "DAQP 4 x 0.5 us",
};

fn priority<T: Real>(algo: Algo) -> Priority<T> {
    match algo {
        Algo::Wqp1 => Priority::Weighted(ScenarioA::wqp1()),
        _ => Priority::Nullspace,
    }
}

fn scalar_name<T: Real>() -> &'static str {
    T::name()
}

/// Cycles `0..HEAD` and every `STRIDE`-th cycle after.
fn pool() -> Vec<usize> {
    (0..HEAD).chain((HEAD..STEPS).step_by(STRIDE)).collect()
}

/// A recorded scenario-A run with everything the timings need, in the controller's scalar.
struct Bench<T: Real> {
    prio: Priority<T>,
    reference: TcpReference<T>,
    q: Vec<Vector4<T>>,
    qd: Vec<Vector4<T>>,
    /// Recorded torques (replay check).
    tau: Vec<[f64; 4]>,
    qps: Vec<CycleQps<T>>,
    summary: Summary,
    /// Pool cycles; warm pool = pool without cycle 0.
    pool: Vec<usize>,
    warm_pool: Vec<usize>,
    fresh: ArmController<T>,
    /// `primed[i]` has stepped cycles `0..warm_pool[i]`.
    primed: Vec<ArmController<T>>,
    /// `primed_solvers[i]` has solved the QPs of cycles `0..warm_pool[i]`.
    primed_solvers: Vec<Solvers<T>>,
    s: Settings<T>,
}

impl<T: Real> Bench<T> {
    fn new(algo: Algo) -> Self {
        let mut qps: Vec<CycleQps<T>> = vec![Vec::new(); STEPS];
        let opts = SimOptions {
            steps: STEPS,
            ..SimOptions::default()
        };
        let r = run_kernel::<T>(ScenarioId::Fixed, algo, &opts, |k, lev, qp| {
            qps[k].push((lev, qp.clone()))
        })
        .expect("a kernel algorithm");
        let v4 = |a: &[f64; 4]| Vector4::new(T::c(a[0]), T::c(a[1]), T::c(a[2]), T::c(a[3]));
        let rows = &r.trajectory[..STEPS];
        let pool = pool();
        let warm_pool: Vec<usize> = pool.iter().copied().filter(|&k| k > 0).collect();
        let mut b = Self {
            prio: priority(algo),
            reference: ScenarioA::reference(),
            q: rows.iter().map(|s| v4(&s.q)).collect(),
            qd: rows.iter().map(|s| v4(&s.qd)).collect(),
            tau: rows.iter().map(|s| s.tau).collect(),
            qps,
            summary: r.summary,
            pool,
            warm_pool,
            fresh: ArmController::scenario_a(),
            primed: Vec::new(),
            primed_solvers: Vec::new(),
            s: Settings::default(),
        };
        let mut ctl = b.fresh.clone();
        let mut solvers = fresh_solvers::<T>();
        let mut next = 0;
        for k in 0..STEPS {
            if next < b.warm_pool.len() && b.warm_pool[next] == k {
                b.primed.push(ctl.clone());
                b.primed_solvers.push(solvers.clone());
                next += 1;
            }
            b.step(&mut ctl, k);
            solve_qps(&mut solvers, &b.qps[k], k > 0, &b.s);
        }
        b
    }

    #[inline]
    fn step(&self, ctl: &mut ArmController<T>, k: usize) -> ArmCommand<T> {
        ctl.step(self.prio, &self.q[k], &self.qd[k], &self.reference, None)
    }
}

fn fresh_solvers<T: Real>() -> Solvers<T> {
    core::array::from_fn(|_| QpSolver::new())
}

/// Solves a cycle's exported QPs, each level on its own solver; returns the working-set
/// changes.
#[inline]
fn solve_qps<T: Real>(
    solvers: &mut Solvers<T>,
    qps: &CycleQps<T>,
    warm: bool,
    s: &Settings<T>,
) -> u32 {
    let mut it = 0;
    for (lev, qp) in qps {
        let sv = &mut solvers[*lev];
        let info = if warm {
            sv.solve_warm(black_box(qp), s)
        } else {
            sv.solve(black_box(qp), s)
        };
        it += info.iterations;
    }
    it
}

/// The pool's QPs as `DenseQp`s for Clarabel, per pool cycle.
fn dense_pool<T: Real>(b: &Bench<T>) -> Vec<Vec<DenseQp>> {
    b.pool
        .iter()
        .map(|&k| {
            b.qps[k]
                .iter()
                .map(|(_, qp)| DenseQp::from_kernel(qp, None))
                .collect()
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Sanity pass (not timed).
// ---------------------------------------------------------------------------------------------

/// Replays the full run cold-started once and checks it against the recording; returns one
/// line for the summary.
fn sanity<T: Real>(v: Variant, b: &Bench<T>) -> String {
    let mut ctl = b.fresh.clone();
    let (mut same, mut it_ctl, mut it_qp) = (0usize, 0u64, 0u64);
    let mut solvers = fresh_solvers::<T>();
    for k in 0..STEPS {
        let cmd = b.step(&mut ctl, k);
        let tau = [0, 1, 2, 3].map(|i| cmd.tau[i].to_f64());
        if tau == b.tau[k] {
            same += 1;
        }
        it_ctl += u64::from(cmd.report.iterations);
        it_qp += u64::from(solve_qps(&mut solvers, &b.qps[k], k > 0, &b.s));
    }
    let (mut it_cold, mut it_warm) = (0u64, 0u64);
    for (i, &k) in b.warm_pool.iter().enumerate() {
        it_cold += u64::from(b.step(&mut b.fresh.clone(), k).report.iterations);
        it_warm += u64::from(b.step(&mut b.primed[i].clone(), k).report.iterations);
    }
    let params = ArmParams::<f64>::scenario_a();
    let binding = b
        .pool
        .iter()
        .filter(|&&k| (0..4).any(|i| b.tau[k][i].abs() >= params.tau_max[i] - 1e-7))
        .count();
    let qps: usize = b.qps.iter().map(|c| c.len()).sum();
    let s = &b.summary;
    let line = format!(
        "{}_{}: run {} non-optimal of {} cycles, torque bound active in {} cycles ({} of the \
         {} pool states), max {} working-set changes per QP, {} QPs ({:.2} per cycle); replay \
         reproduces the recorded torques bit for bit in {}/{} cycles; working-set changes of \
         the full run {} (controller) vs {} (exported QPs replayed); mean per pool step cold \
         {:.2}, warm {:.2}",
        v.label,
        scalar_name::<T>(),
        s.non_optimal_cycles,
        s.cycles,
        s.torque_limit_active_cycles,
        binding,
        b.pool.len(),
        s.max_iterations,
        qps,
        qps as f64 / STEPS as f64,
        same,
        STEPS,
        it_ctl,
        it_qp,
        it_cold as f64 / b.warm_pool.len() as f64,
        it_warm as f64 / b.warm_pool.len() as f64,
    );
    println!("{line}");
    line
}

// ---------------------------------------------------------------------------------------------
// Criterion groups.
// ---------------------------------------------------------------------------------------------

fn group<T: Real>(c: &mut Criterion, v: Variant, with_clarabel: bool) {
    let b = Bench::<T>::new(v.algo);
    let name = format!("arm/{}_{}", v.label, scalar_name::<T>());
    let mut g = c.benchmark_group(&name);

    let mut i = 0usize;
    g.bench_function("step_cold", |bn| {
        bn.iter_batched_ref(
            || {
                let k = b.pool[i % b.pool.len()];
                i += 1;
                (b.fresh.clone(), k)
            },
            |(ctl, k)| black_box(b.step(ctl, black_box(*k))),
            BatchSize::NumIterations(BATCH),
        )
    });

    let mut i = 0usize;
    g.bench_function("step_warm", |bn| {
        bn.iter_batched_ref(
            || {
                let j = i % b.warm_pool.len();
                i += 1;
                (b.primed[j].clone(), b.warm_pool[j])
            },
            |(ctl, k)| black_box(b.step(ctl, black_box(*k))),
            BatchSize::NumIterations(BATCH),
        )
    });

    let fresh = fresh_solvers::<T>();
    let mut i = 0usize;
    g.bench_function("qp_cold", |bn| {
        bn.iter_batched_ref(
            || {
                let k = b.pool[i % b.pool.len()];
                i += 1;
                (fresh.clone(), k)
            },
            |(sv, k)| black_box(solve_qps(sv, &b.qps[*k], false, &b.s)),
            BatchSize::NumIterations(BATCH),
        )
    });

    let mut i = 0usize;
    g.bench_function("qp_warm", |bn| {
        bn.iter_batched_ref(
            || {
                let j = i % b.warm_pool.len();
                i += 1;
                (b.primed_solvers[j].clone(), b.warm_pool[j])
            },
            |(sv, k)| black_box(solve_qps(sv, &b.qps[*k], true, &b.s)),
            BatchSize::NumIterations(BATCH),
        )
    });

    if with_clarabel {
        let dense = dense_pool(&b);
        g.sample_size(10);
        let mut i = 0usize;
        g.bench_function("clarabel", |bn| {
            bn.iter(|| {
                let qps = &dense[i % dense.len()];
                i += 1;
                for qp in qps {
                    black_box(clarabel_qp::solve_with(black_box(qp), clarabel_settings!()));
                }
            })
        });
    }
    g.finish();
}

fn bench_wqp1(c: &mut Criterion) {
    group::<f64>(c, WQP1, true);
    group::<f32>(c, WQP1, false);
}

fn bench_hqp(c: &mut Criterion) {
    group::<f64>(c, HQP, true);
    group::<f32>(c, HQP, false);
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_wqp1, bench_hqp
}

// ---------------------------------------------------------------------------------------------
// Summary with Instant.
// ---------------------------------------------------------------------------------------------

/// Microseconds since `t`.
#[inline]
fn us(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

/// Timings of one way of running a step (microseconds).
struct Row {
    what: &'static str,
    /// Median and p90 over the pool.
    pool: (f64, f64),
    /// Median over the full run of each cycle's median over the replays.
    full_median: f64,
    /// Largest single step time over all replays, and its cycle.
    worst: (f64, usize),
    /// Largest per-cycle median over the replays, and its cycle.
    worst_median: (f64, usize),
}

/// Builds a [`Row`] from pool times and full-run times `full[run][cycle]`.
fn row(what: &'static str, pool: &mut [Vec<f64>], full: &[Vec<f64>]) -> Row {
    let mut worst = (0.0f64, 0usize);
    for run in full {
        for (k, &t) in run.iter().enumerate() {
            if t > worst.0 {
                worst = (t, k);
            }
        }
    }
    let mut med: Vec<f64> = (0..STEPS)
        .map(|k| {
            let mut v: Vec<f64> = full.iter().map(|r| r[k]).collect();
            stats(&mut v).0
        })
        .collect();
    let worst_median =
        med.iter().enumerate().fold(
            (0.0f64, 0usize),
            |a, (k, &t)| if t > a.0 { (t, k) } else { a },
        );
    Row {
        what,
        pool: median_of_medians(pool),
        full_median: stats(&mut med).0,
        worst,
        worst_median,
    }
}

/// The step timings (cold, warm) of one variant.
fn time_steps<T: Real>(b: &Bench<T>) -> [Row; 2] {
    let mut ctl = b.fresh.clone();
    let mut cold = slots(b.pool.len(), REPS);
    let mut warm = slots(b.warm_pool.len(), REPS);
    for _ in 0..REPS {
        for (i, &k) in b.pool.iter().enumerate() {
            ctl.clone_from(&b.fresh);
            let t = Instant::now();
            black_box(b.step(&mut ctl, black_box(k)));
            cold[i].push(us(t));
        }
        for (i, &k) in b.warm_pool.iter().enumerate() {
            ctl.clone_from(&b.primed[i]);
            let t = Instant::now();
            black_box(b.step(&mut ctl, black_box(k)));
            warm[i].push(us(t));
        }
    }
    let mut full_cold = vec![vec![0.0; STEPS]; FULL_RUNS];
    let mut full_warm = vec![vec![0.0; STEPS]; FULL_RUNS];
    for r in 0..FULL_RUNS {
        for k in 0..STEPS {
            ctl.clone_from(&b.fresh);
            let t = Instant::now();
            black_box(b.step(&mut ctl, black_box(k)));
            full_cold[r][k] = us(t);
        }
        ctl.clone_from(&b.fresh);
        for k in 0..STEPS {
            let t = Instant::now();
            black_box(b.step(&mut ctl, black_box(k)));
            full_warm[r][k] = us(t);
        }
    }
    [
        row("step cold (model + build + solve)", &mut cold, &full_cold),
        row("step warm (model + build + solve)", &mut warm, &full_warm),
    ]
}

/// The exported-QP timings (cold, warm) of one variant.
fn time_qps<T: Real>(b: &Bench<T>) -> [Row; 2] {
    let fresh = fresh_solvers::<T>();
    let mut sv = fresh.clone();
    let mut cold = slots(b.pool.len(), REPS);
    let mut warm = slots(b.warm_pool.len(), REPS);
    for _ in 0..REPS {
        for (i, &k) in b.pool.iter().enumerate() {
            sv.clone_from(&fresh);
            let t = Instant::now();
            black_box(solve_qps(&mut sv, &b.qps[k], false, &b.s));
            cold[i].push(us(t));
        }
        for (i, &k) in b.warm_pool.iter().enumerate() {
            sv.clone_from(&b.primed_solvers[i]);
            let t = Instant::now();
            black_box(solve_qps(&mut sv, &b.qps[k], true, &b.s));
            warm[i].push(us(t));
        }
    }
    let mut full_cold = vec![vec![0.0; STEPS]; FULL_RUNS];
    let mut full_warm = vec![vec![0.0; STEPS]; FULL_RUNS];
    for r in 0..FULL_RUNS {
        for k in 0..STEPS {
            sv.clone_from(&fresh);
            let t = Instant::now();
            black_box(solve_qps(&mut sv, &b.qps[k], false, &b.s));
            full_cold[r][k] = us(t);
        }
        sv.clone_from(&fresh);
        for k in 0..STEPS {
            let t = Instant::now();
            black_box(solve_qps(&mut sv, &b.qps[k], k > 0, &b.s));
            full_warm[r][k] = us(t);
        }
    }
    [
        row("QP only cold (exported QPs)", &mut cold, &full_cold),
        row("QP only warm (exported QPs)", &mut warm, &full_warm),
    ]
}

/// Clarabel on the pool's exported QPs: median and p90 over the pool of the per-step sum of
/// setup + solve, answers not `"optimal"` (at the timed default accuracy and at the tight
/// cross-check accuracy of `clarabel_qp::solve`), mean interior-point iterations per QP, the
/// largest `|x_kernel - x_clarabel|_inf / (1 + |x_clarabel|_inf)` against both, and the
/// largest `(f_kernel - f_clarabel) / (1 + |f_clarabel|)` against the tight answer (kernel:
/// cold solve; objectives in `f64` on the widened QP).
struct ClarabelTimings {
    pool: (f64, f64),
    not_optimal: usize,
    not_optimal_tight: usize,
    qps: usize,
    mean_iters: f64,
    dx_default: f64,
    dx_tight: f64,
    dobj_tight: f64,
}

/// `|x - xc|_inf / (1 + |xc|_inf)`.
fn rel_dx<T: Real>(x: &[T], xc: &[f64]) -> f64 {
    let scale = 1.0 + xc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let d = x
        .iter()
        .zip(xc)
        .fold(0.0f64, |a, (k, c)| a.max((k.to_f64() - c).abs()));
    d / scale
}

fn time_clarabel<T: Real>(b: &Bench<T>) -> ClarabelTimings {
    let dense = dense_pool(b);
    let mut times = slots(dense.len(), REPS_CLARABEL);
    let mut c = ClarabelTimings {
        pool: (0.0, 0.0),
        not_optimal: 0,
        not_optimal_tight: 0,
        qps: 0,
        mean_iters: 0.0,
        dx_default: 0.0,
        dx_tight: 0.0,
        dobj_tight: f64::NEG_INFINITY,
    };
    let mut iters = 0u64;
    let mut sv = QpSolver::<T, 8, 16>::new();
    for rep in 0..REPS_CLARABEL {
        for (i, step) in dense.iter().enumerate() {
            let mut total = 0.0;
            for (j, qp) in step.iter().enumerate() {
                let r = clarabel_qp::solve_with(black_box(qp), clarabel_settings!());
                total += r.solve_time_us;
                if rep > 0 {
                    continue;
                }
                // Untimed checks, once per QP.
                c.qps += 1;
                iters += u64::from(r.iterations);
                if r.status != "optimal" {
                    c.not_optimal += 1;
                }
                sv.solve(&b.qps[b.pool[i]][j].1, &b.s);
                let x = sv.solution();
                if let Some(xc) = &r.x {
                    c.dx_default = c.dx_default.max(rel_dx(x, xc));
                }
                let tight = clarabel_qp::solve(qp);
                if tight.status != "optimal" {
                    c.not_optimal_tight += 1;
                }
                if let (Some(xc), Some(fc)) = (&tight.x, tight.objective) {
                    c.dx_tight = c.dx_tight.max(rel_dx(x, xc));
                    let xk: Vec<f64> = x.iter().map(|v| v.to_f64()).collect();
                    let df = (qp.objective(&xk) - fc) / (1.0 + fc.abs());
                    c.dobj_tight = c.dobj_tight.max(df);
                }
            }
            times[i].push(total);
        }
    }
    c.pool = median_of_medians(&mut times);
    c.mean_iters = iters as f64 / c.qps.max(1) as f64;
    c
}

/// Median cost of the two clock reads around a timed step.
fn instant_overhead_ns() -> f64 {
    let mut v: Vec<f64> = (0..10_001)
        .map(|_| {
            let t = Instant::now();
            black_box(());
            t.elapsed().as_secs_f64() * 1e9
        })
        .collect();
    stats(&mut v).0
}

/// What the summary collects: the table, sanity lines, notes, HQP step medians.
type Acc<'a> = (
    &'a mut String,
    &'a mut Vec<String>,
    &'a mut Vec<String>,
    &'a mut Vec<(String, f64)>,
);

/// The summary table's rows of one variant and scalar; pushes the sanity line and notes.
fn summarise<T: Real>(v: Variant, acc: &mut Acc<'_>) {
    let (out, sanity_lines, notes, hqp_steps) = acc;
    let b = Bench::<T>::new(v.algo);
    let name = format!("{} {}", v.label, scalar_name::<T>());
    sanity_lines.push(sanity(v, &b));
    let steps = time_steps(&b);
    let qps = time_qps(&b);
    let clar = time_clarabel(&b);
    for r in steps.iter().chain(&qps) {
        let _ = writeln!(
            out,
            "| {name} | {} | {:.2} [{:.2}] | {:.2} | {:.2} (cycle {}) | {:.2} (cycle {}) | \
             {:.0}x | {:.2} ({}) |",
            r.what,
            r.pool.0,
            r.pool.1,
            r.full_median,
            r.worst.0,
            r.worst.1,
            r.worst_median.0,
            r.worst_median.1,
            clar.pool.0 / r.pool.0,
            r.pool.0 / v.daqp_us,
            v.daqp_note,
        );
    }
    let _ = writeln!(
        out,
        "| {name} | Clarabel setup + solve (exported QPs, sum per step) | {:.1} [{:.1}] | | | | \
         1x | {:.1} ({}) |",
        clar.pool.0,
        clar.pool.1,
        clar.pool.0 / v.daqp_us,
        v.daqp_note,
    );
    notes.push(format!(
        "Clarabel {name}: {} QPs in the pool, mean {:.1} interior-point iterations per QP; not \
         'optimal': {} at default accuracy, {} at the tight cross-check accuracy; max |x_kernel \
         - x_clarabel|_inf / (1 + |x_clarabel|_inf) = {:.1e} vs default accuracy (weakly \
         curved directions, eps = 1e-6, are only resolved to ~sqrt(tol / eps)), {:.1e} vs \
         tight; max (f_kernel - f_clarabel) / (1 + |f_clarabel|) vs tight = {:.1e}",
        clar.qps,
        clar.mean_iters,
        clar.not_optimal,
        clar.not_optimal_tight,
        clar.dx_default,
        clar.dx_tight,
        clar.dobj_tight,
    ));
    if v.algo == Algo::HqpNullspace {
        hqp_steps.push((format!("{name} cold"), steps[0].pool.0));
        hqp_steps.push((format!("{name} warm"), steps[1].pool.0));
    }
}

fn summary() {
    let load_start = load_average();
    let overhead = instant_overhead_ns();
    let mut out = String::new();
    let mut sanity_lines = Vec::new();
    let mut notes = Vec::new();
    let mut hqp_steps = Vec::new();
    let _ = writeln!(
        out,
        "Arm control-step benchmark summary (scenario A, 4-DoF arm), microseconds per control \
         step.\n\
         Pool: {} states (cycles 0..{HEAD} and every {STRIDE}th cycle after; warm: without \
         cycle 0), each timed {REPS} times with Instant; median over the pool of each state's \
         median [p90 over the pool].\n\
         Full run: {FULL_RUNS} replays of all {STEPS} cycles (warm: one controller stepping the \
         trajectory; cold: a fresh controller per step); 'worst observed' = the largest single \
         step time of all replays (includes preemption/interrupt noise of a shared machine), \
         'worst median' = the largest per-cycle median over the replays.\n\
         Step: ArmController::step (model + task stack + QP build (+ nullspace bases) + solve). \
         QP only: QpSolver on the cycle's exported QPs, summed over the step's QPs.\n\
         Clarabel: DefaultSolver::new + solve at default accuracy (1e-8) on the same exported \
         QPs, summed over the step's QPs (dense->CSC conversion excluded), {REPS_CLARABEL} runs \
         per state; no warm start.\n\
         Ratios: Clarabel / kernel (>1: kernel faster), kernel / DAQP (<1: kernel faster); \
         DAQP 0.11 (C, setup + solve, cold, QP solves only) on this machine: {DAQP_WQP1_US} us \
         per WQP-1 QP, about {DAQP_HQP_LEVEL_US} us per HQP-nullspace level QP ({} us per \
         4-level step).\n\
         Timer overhead (two Instant reads, included in every number): {overhead:.0} ns.\n\
         Load average at the start: {load_start}\n",
        pool().len(),
        DAQP_HQP_LEVEL_US * HQP_LEVELS,
    );
    let _ = writeln!(
        out,
        "| variant | what | median [p90] over pool | full run median | worst observed | \
         worst median | Clarabel / kernel | kernel / DAQP |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    {
        let mut acc = (&mut out, &mut sanity_lines, &mut notes, &mut hqp_steps);
        summarise::<f64>(WQP1, &mut acc);
        summarise::<f32>(WQP1, &mut acc);
        summarise::<f64>(HQP, &mut acc);
        summarise::<f32>(HQP, &mut acc);
    }
    let _ = writeln!(out);
    for (name, t) in &hqp_steps {
        let _ = writeln!(
            out,
            "Aim: whole HQP-nullspace step under {AIM_HQP_STEP_US} us: {name} median {t:.2} us \
             ({})",
            if *t < AIM_HQP_STEP_US {
                "met"
            } else {
                "not met"
            }
        );
    }
    for l in &notes {
        let _ = writeln!(out, "{l}");
    }
    let _ = writeln!(out, "Load average at the end: {}", load_average());
    let _ = writeln!(out, "\nSanity pass (untimed):");
    for l in &sanity_lines {
        let _ = writeln!(out, "  {l}");
    }
    common::publish(&out, "arm-bench-summary.txt");
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if bench_mode() {
        summary();
    }
}
