//! Timing of one arm control step per formulation (f64), split into build and QP solves.
//! The split is the paper's Fig. 9: building the WBC problem vs solving its QPs.
//!
//! # Algorithms and states
//!
//! Scenario A (`ScenarioId::Fixed`): WQP-1, HQP-nullspace, GHC, RHP and, as a host reference,
//! HQP-original. Scenario B (`ScenarioId::Transition`): WQP-1, GHC, RHP-1, RHP-2. Each is run
//! once with `sim::arm::run` (10 000 cycles of 1 ms, `SimOptions::default()`), recording every
//! cycle's `t`, `q`, `qd` and `tau`. The **pool** is cycles `0..30` (the torque bounds bind
//! there in scenario A) and every 10th cycle from 30 to 9990: 1027 states, as in
//! `benches/arm.rs`.
//!
//! # What is timed
//!
//! One step is `sim::arm::ArmControl::<f64>::step_clocked(t, q, qd, clock)`: the scenario's
//! reference (and in B the joint-limit task) at `t`, the arm model, the task stack, the
//! priority matrix (GHC, RHP: `GhcPriority::new` / `RhpPriority::new` on `Psi(alpha)`), the
//! formulation's build (projections, nullspace bases, QP assembly) and the QP solves. `clock`
//! returns nanoseconds since an `Instant` epoch; the step reads it before and after every QP
//! solve and adds the differences up (`ArmStep::solve_ticks`, **solve**); the step itself is
//! timed by the same clock read before and after the call, and the rest is **build**
//! (`total - solve`). The clock reads (two per QP solve, two around the step) are inside the
//! timed step; their cost is measured and printed.
//!
//! * **warm** — one controller steps the recorded trajectory in order, cycles `0..10000`,
//!   every step timed: as in the closed loop, cycle 0 solves cold and every later cycle
//!   warm-starts from the previous cycle's working sets. Before each replay the controller
//!   calls `forget_warm_start()`, so every replay starts like the recorded run (one caveat
//!   below).
//! * **cold** — the same controller steps the trajectory in order (untimed warm steps between
//!   pool states), and at each pool state calls `forget_warm_start()` and then takes the
//!   timed step: the step re-solves every QP without the previous working sets. The model,
//!   the task stack and the workspaces are the same objects as in the warm step (the
//!   controller is not `Clone`, so this is the cold step of a controller warmed to the
//!   previous cycle, not of a freshly created one).
//! * **HQP-original** (host reference, scenario A only) has no `ArmControl`: its step is
//!   `ScenarioA::tasks` (model + task stack) and `HqpOriginal::solve` on the kernel QP solver
//!   at its host capacity (32 variables, 96 rows); it allocates (`Vec`s, one `DenseQp` per
//!   level) and always solves cold, so its warm and cold rows time the same kind of step. Its
//!   solve is `LevelOutcome::solve_time` summed over the levels (an `Instant` inside
//!   `HqpOriginal`, around the dense-to-kernel copy and the solve).
//!
//! # Summary
//!
//! In `cargo bench` mode only (not `cargo test --benches` or `--list`), after the criterion
//! group, `REPLAYS` rounds, each of which runs the warm replay of every algorithm, then the
//! cold pass of every algorithm (round-robin, starting one algorithm later every round, so
//! that drift of the shared machine hits all of them). Reported per algorithm and scenario,
//! in microseconds:
//!
//! * warm: the median and 99th percentile over the 10 000 cycles of each cycle's median over
//!   the replays; the **worst** single step over all steps of all replays (on a shared machine
//!   this is mostly preemption and interrupts, not the algorithm);
//! * cold: the same over the 1027 pool states;
//! * the Fig. 9 split of the warm step: mean over the cycles of each cycle's median build and
//!   median solve over the replays, and the solve share;
//! * the ratio of the algorithm's median warm step to WQP-1's in the same scenario, from the
//!   medians above, and its range over the replays (each replay's own median ratio): the
//!   paper's Table 3 "computation efficiency" row.
//!
//! A sanity pass (untimed, fresh controllers) checks that the warm replay reproduces the
//! recorded torques bit for bit, and compares the cold pool steps with the recording; the
//! timed replays are checked too (each starts from `forget_warm_start()`, which also clears
//! the working set of an RHP level the next step skips, so a replay is the recorded run; the
//! summary lists any step that differs). The table is printed and written to
//! `target/formulations-bench-summary.txt`. Nothing asserts on timing.
//!
//! # Criterion
//!
//! One benchmark per algorithm and scenario, `formulations/<scenario>/<algo>/step_warm`: the
//! warm step over the pool states after cycle 0, each one after an untimed step of the
//! previous cycle (so it warm-starts from the previous cycle's working sets, as in the closed
//! loop), with the clock `|| 0` of `ArmControl::step` (no clock reads inside); `iter_custom`
//! times the measured steps only. HQP-original's row has no warm start (the untimed step
//! before is then only for symmetry).

#[allow(dead_code)] // `median_of_medians`, `slots`: used by the other benches
mod common;
use common::{bench_mode, config, load_average, stats};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use nalgebra::Vector4;
use wbc_host::formulation::hqp_original::{Backend, HqpOriginal};
use wbc_host::sim::arm::{run, ArmControl, SimOptions};
use wbc_host::sim::scenario::{Algo, ScenarioA, ScenarioId};
use wbc_kernel::arm4_control::{ArmParams, ArmTasks, ARM_LEVELS};
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;

/// Cycles of each run.
const STEPS: usize = 10_000;
/// The first cycles, all in the pool.
const HEAD: usize = 30;
/// Pool stride after the head.
const STRIDE: usize = 10;
/// Summary: rounds of (warm replay, cold pass) over all algorithms.
const REPLAYS: usize = 5;

/// The algorithms, in the order of the table: scenario A, then scenario B.
const CASES: [(ScenarioId, Algo); 9] = [
    (ScenarioId::Fixed, Algo::Wqp1),
    (ScenarioId::Fixed, Algo::HqpNullspace),
    (ScenarioId::Fixed, Algo::Ghc),
    (ScenarioId::Fixed, Algo::Rhp),
    (ScenarioId::Fixed, Algo::HqpOriginal),
    (ScenarioId::Transition, Algo::Wqp1),
    (ScenarioId::Transition, Algo::Ghc),
    (ScenarioId::Transition, Algo::Rhp1),
    (ScenarioId::Transition, Algo::Rhp2),
];

/// Cycles `0..HEAD` and every `STRIDE`-th cycle after.
fn pool() -> Vec<usize> {
    (0..HEAD).chain((HEAD..STEPS).step_by(STRIDE)).collect()
}

fn scenario_letter(sc: ScenarioId) -> &'static str {
    match sc {
        ScenarioId::Fixed => "A",
        ScenarioId::Transition => "B",
    }
}

/// A recorded run of one algorithm in one scenario.
struct Case {
    sc: ScenarioId,
    algo: Algo,
    t: Vec<f64>,
    q: Vec<Vector4<f64>>,
    qd: Vec<Vector4<f64>>,
    /// Recorded torques (replay check).
    tau: Vec<[f64; 4]>,
    /// Non-optimal cycles of the recorded run.
    non_optimal: usize,
    /// The recorded run's own mean build and solve (one run, `Sample::build_us`, `solve_us`).
    sim_split: (f64, f64),
}

impl Case {
    fn new(sc: ScenarioId, algo: Algo) -> Self {
        let r = run(sc, algo, &SimOptions::default()).expect("the scenario runs the algorithm");
        let rows = &r.trajectory[..STEPS];
        let mean = |f: fn(&wbc_host::sim::arm::Sample) -> f64| {
            rows.iter().map(f).sum::<f64>() / STEPS as f64
        };
        Self {
            sc,
            algo,
            t: rows.iter().map(|s| s.t).collect(),
            q: rows.iter().map(|s| Vector4::from(s.q)).collect(),
            qd: rows.iter().map(|s| Vector4::from(s.qd)).collect(),
            tau: rows.iter().map(|s| s.tau).collect(),
            non_optimal: r.summary.non_optimal_cycles,
            sim_split: (mean(|s| s.build_us), mean(|s| s.solve_us)),
        }
    }

    fn name(&self) -> String {
        format!("{} {}", scenario_letter(self.sc), self.algo.name())
    }
}

/// What one step hands back.
struct Out {
    tau: [f64; 4],
    solve_ns: u64,
    iterations: u32,
    optimal: bool,
}

/// One algorithm's controller: an `ArmControl`, or HQP-original's host pieces.
enum Stepper {
    Arm(Box<ArmControl<f64>>),
    HqpOriginal {
        hqp: Box<HqpOriginal>,
        ts: Box<ArmTasks<f64>>,
        settings: Box<WbcSettings<f64>>,
        tau_max: [f64; 4],
    },
}

impl Stepper {
    fn new(c: &Case) -> Self {
        match c.algo {
            Algo::HqpOriginal => Stepper::HqpOriginal {
                hqp: Box::new(HqpOriginal::new(Backend::Kernel)),
                ts: Box::new(ArmTasks::with_full_width()),
                settings: Box::default(),
                tau_max: ArmParams::<f64>::scenario_a().tau_max.into(),
            },
            _ => Stepper::Arm(Box::new(
                ArmControl::new(c.sc, c.algo).expect("an ArmControl algorithm"),
            )),
        }
    }

    /// The step of cycle `k` of `c`'s recording.
    #[inline]
    fn step(&mut self, c: &Case, k: usize, clock: &mut dyn FnMut() -> u64) -> Out {
        match self {
            Stepper::Arm(ctl) => {
                let s = ctl.step_clocked(c.t[k], &c.q[k], &c.qd[k], clock);
                Out {
                    tau: s.tau.into(),
                    solve_ns: s.solve_ticks,
                    iterations: s.iterations,
                    optimal: s.status == Status::Optimal,
                }
            }
            Stepper::HqpOriginal {
                hqp,
                ts,
                settings,
                tau_max,
            } => {
                if ScenarioA::tasks(&c.q[k], &c.qd[k], &[1.0; ARM_LEVELS], ts).is_err() {
                    return Out {
                        tau: [0.0; 4],
                        solve_ns: 0,
                        iterations: 0,
                        optimal: false,
                    };
                }
                let (x, levels) = hqp.solve(ts, settings, |_, _| {});
                let tau = [0, 1, 2, 3].map(|i| x[4 + i].clamp(-tau_max[i], tau_max[i]));
                Out {
                    tau,
                    solve_ns: levels.iter().map(|l| l.solve_time.as_nanos() as u64).sum(),
                    iterations: levels.iter().map(|l| l.iterations).max().unwrap_or(0),
                    optimal: levels.iter().all(|l| l.status == Status::Optimal),
                }
            }
        }
    }

    fn forget_warm_start(&mut self) {
        if let Stepper::Arm(ctl) = self {
            ctl.forget_warm_start();
        }
    }
}

/// The clock of the solve split: nanoseconds since `epoch`.
fn clock_of(epoch: Instant) -> impl FnMut() -> u64 {
    move || epoch.elapsed().as_nanos() as u64
}

// ---------------------------------------------------------------------------------------------
// Criterion.
// ---------------------------------------------------------------------------------------------

fn bench_formulations(c: &mut Criterion) {
    let warm_pool: Vec<usize> = pool().into_iter().filter(|&k| k > 0).collect();
    let mut g = c.benchmark_group("formulations");
    for (sc, algo) in CASES {
        let case = Case::new(sc, algo);
        let mut st = Stepper::new(&case);
        let mut i = 0usize;
        let id = format!("{}/{}/step_warm", sc.name(), algo.name());
        g.bench_function(id, |bn| {
            bn.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let k = warm_pool[i % warm_pool.len()];
                    i += 1;
                    if k == 1 {
                        st.forget_warm_start();
                    }
                    black_box(st.step(&case, k - 1, &mut || 0).tau);
                    let t = Instant::now();
                    black_box(st.step(&case, black_box(k), &mut || 0).tau);
                    total += t.elapsed();
                }
                total
            })
        });
    }
    g.finish();
}

criterion::criterion_group! {
    name = benches;
    config = config();
    targets = bench_formulations
}

// ---------------------------------------------------------------------------------------------
// Sanity pass (not timed).
// ---------------------------------------------------------------------------------------------

/// Replays `c` with a fresh controller (warm, in order) and, with a second fresh controller,
/// the cold pool steps; returns one line for the summary.
fn sanity(c: &Case, pool: &[usize]) -> String {
    let mut st = Stepper::new(c);
    let (mut same, mut optimal, mut it_warm) = (0usize, 0usize, 0u64);
    let mut it_warm_pool = 0u64;
    let mut in_pool = vec![false; STEPS];
    for &k in pool {
        in_pool[k] = true;
    }
    for k in 0..STEPS {
        let o = st.step(c, k, &mut || 0);
        same += usize::from(o.tau == c.tau[k]);
        optimal += usize::from(o.optimal);
        it_warm += u64::from(o.iterations);
        if in_pool[k] {
            it_warm_pool += u64::from(o.iterations);
        }
    }
    let mut st = Stepper::new(c);
    let (mut same_cold, mut it_cold, mut dtau) = (0usize, 0u64, 0.0f64);
    for k in 0..STEPS {
        if in_pool[k] {
            st.forget_warm_start();
        }
        let o = st.step(c, k, &mut || 0);
        if in_pool[k] {
            same_cold += usize::from(o.tau == c.tau[k]);
            it_cold += u64::from(o.iterations);
            dtau = (0..4).fold(dtau, |a, i| a.max((o.tau[i] - c.tau[k][i]).abs()));
        }
    }
    format!(
        "{}: recorded run {} non-optimal of {STEPS} cycles; warm replay {} optimal, reproduces \
         the recorded torques bit for bit in {same}/{STEPS} cycles, mean max working-set \
         changes per QP {:.2} (pool states {:.2}); cold pool steps reproduce the recorded \
         torques bit for bit in {same_cold}/{} (max |dtau| {dtau:.1e} N m), mean max \
         working-set changes per QP {:.2}; the recorded run's own mean build / solve (one run, \
         `Sample`) {:.2} / {:.2} us",
        c.name(),
        c.non_optimal,
        optimal,
        it_warm as f64 / STEPS as f64,
        it_warm_pool as f64 / pool.len() as f64,
        pool.len(),
        it_cold as f64 / pool.len() as f64,
        c.sim_split.0,
        c.sim_split.1,
    )
}

// ---------------------------------------------------------------------------------------------
// Summary with the Instant clock.
// ---------------------------------------------------------------------------------------------

/// `q`-quantile of a sorted, non-empty slice (nearest rank).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Times of one algorithm: `warm[replay][cycle]`, `cold[replay][pool state]`, as
/// `(total, solve)` in microseconds; the timed warm replays' steps whose torques differ from
/// the recording, as `(replay, cycle, max |dtau|)`.
struct Times {
    warm: Vec<Vec<(f64, f64)>>,
    cold: Vec<Vec<(f64, f64)>>,
    mismatch: Vec<(usize, usize, f64)>,
}

/// Per-series median over the replays of `f(time)`.
fn per_series_median(runs: &[Vec<(f64, f64)>], f: impl Fn((f64, f64)) -> f64) -> Vec<f64> {
    (0..runs[0].len())
        .map(|k| {
            let mut v: Vec<f64> = runs.iter().map(|r| f(r[k])).collect();
            stats(&mut v).0
        })
        .collect()
}

/// Median and p99 over the series of the per-series medians, and the worst single time.
fn dist(runs: &[Vec<(f64, f64)>]) -> (f64, f64, f64) {
    let mut med = per_series_median(runs, |t| t.0);
    med.sort_by(|a, b| a.total_cmp(b));
    let worst = runs
        .iter()
        .flatten()
        .fold(0.0f64, |a, t| if t.0 > a { t.0 } else { a });
    (quantile(&med, 0.5), quantile(&med, 0.99), worst)
}

/// The median of one replay's totals.
fn replay_median(run: &[(f64, f64)]) -> f64 {
    let mut v: Vec<f64> = run.iter().map(|t| t.0).collect();
    stats(&mut v).0
}

/// Cycles whose torques differ from the recording, with the largest difference.
type Mismatches = Vec<(usize, f64)>;

/// Warm replay of `c`: every cycle in order, timed; returns the times and the cycles whose
/// torques differ from the recording, with the largest difference.
fn warm_replay(
    c: &Case,
    st: &mut Stepper,
    clock: &mut dyn FnMut() -> u64,
) -> (Vec<(f64, f64)>, Mismatches) {
    st.forget_warm_start();
    let mut out = Vec::with_capacity(STEPS);
    let mut mismatch = Vec::new();
    for k in 0..STEPS {
        let t0 = clock();
        let o = st.step(c, black_box(k), clock);
        let total = clock().saturating_sub(t0);
        let solve = o.solve_ns.min(total);
        out.push((total as f64 * 1e-3, solve as f64 * 1e-3));
        if o.tau != c.tau[k] {
            let d = (0..4).fold(0.0f64, |a, i| a.max((o.tau[i] - c.tau[k][i]).abs()));
            mismatch.push((k, d));
        }
    }
    (out, mismatch)
}

/// Cold pass of `c`: in order, untimed warm steps between pool states, and at every pool
/// state `forget_warm_start` and a timed step.
fn cold_pass(
    c: &Case,
    st: &mut Stepper,
    in_pool: &[bool],
    clock: &mut dyn FnMut() -> u64,
) -> Vec<(f64, f64)> {
    st.forget_warm_start();
    let mut out = Vec::new();
    for (k, &timed) in in_pool.iter().enumerate() {
        if !timed {
            black_box(st.step(c, k, &mut || 0).tau);
            continue;
        }
        st.forget_warm_start();
        let t0 = clock();
        let o = st.step(c, black_box(k), clock);
        let total = clock().saturating_sub(t0);
        out.push((total as f64 * 1e-3, o.solve_ns.min(total) as f64 * 1e-3));
    }
    out
}

/// Median cost of one read of the split clock (nanoseconds).
fn clock_read_ns(clock: &mut dyn FnMut() -> u64) -> f64 {
    let mut v: Vec<f64> = (0..10_001)
        .map(|_| {
            let a = clock();
            let b = clock();
            b.saturating_sub(a) as f64
        })
        .collect();
    stats(&mut v).0
}

fn summary() {
    let load_start = load_average();
    let started = Instant::now();
    let epoch = Instant::now();
    let mut clock = clock_of(epoch);
    let read_ns = clock_read_ns(&mut clock);
    let pool = pool();
    let mut in_pool = vec![false; STEPS];
    for &k in &pool {
        in_pool[k] = true;
    }
    let cases: Vec<Case> = CASES.iter().map(|&(sc, a)| Case::new(sc, a)).collect();
    let sanity_lines: Vec<String> = cases.iter().map(|c| sanity(c, &pool)).collect();
    let mut steppers: Vec<Stepper> = cases.iter().map(Stepper::new).collect();
    let mut times: Vec<Times> = cases
        .iter()
        .map(|_| Times {
            warm: Vec::with_capacity(REPLAYS),
            cold: Vec::with_capacity(REPLAYS),
            mismatch: Vec::new(),
        })
        .collect();
    let n = cases.len();
    for r in 0..REPLAYS {
        for j in 0..n {
            let i = (r + j) % n;
            let (w, m) = warm_replay(&cases[i], &mut steppers[i], &mut clock);
            times[i].warm.push(w);
            times[i]
                .mismatch
                .extend(m.into_iter().map(|(k, d)| (r, k, d)));
        }
        for j in 0..n {
            let i = (r + j) % n;
            let cp = cold_pass(&cases[i], &mut steppers[i], &in_pool, &mut clock);
            times[i].cold.push(cp);
        }
    }
    let load_end = load_average();

    let mut out = String::new();
    let _ = writeln!(
        out,
        "Formulations benchmark summary: one arm control step (f64), microseconds.\n\
         Step: ArmControl::step_clocked (reference, model, task stack, priority matrix, \
         formulation build, QP solves); HQP-original: ScenarioA::tasks + HqpOriginal::solve \
         (host, allocates, always cold). solve = clock ticks inside the QP solves, build = step \
         - solve (the paper's Fig. 9 split).\n\
         Warm: one controller replays the recorded {STEPS} cycles in order (cycle 0 cold); \
         median [p99] over the cycles of each cycle's median over {REPLAYS} replays. Cold: \
         forget_warm_start() then the step, at the {} pool states (cycles 0..{HEAD}, every \
         {STRIDE}th after), same statistics. worst = largest single step of all {REPLAYS} \
         replays (on this shared machine mostly preemption/interrupts, not the algorithm).\n\
         Build / solve: mean over the cycles of the per-cycle medians (warm). Ratio: median \
         warm step / WQP-1's of the same scenario, this run [min-max of the per-replay \
         ratios]; replays interleaved round-robin across the algorithms.\n\
         Clock read (inside every step: 2 per QP solve + 2 around the step): {read_ns:.0} ns.\n\
         Load average: {load_start} at the start, {load_end} at the end.\n",
        pool.len(),
    );
    let _ = writeln!(
        out,
        "| scenario | algorithm | warm median [p99] | warm worst | cold median [p99] | cold worst \
         | build (warm) | solve (warm) | solve share | warm / WQP-1 |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    let mut notes = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let t = &times[i];
        let base = cases
            .iter()
            .position(|b| b.sc == c.sc && b.algo == Algo::Wqp1)
            .expect("every scenario has WQP-1");
        let (wm, wp, ww) = dist(&t.warm);
        let (cm, cp, cw) = dist(&t.cold);
        let build = per_series_median(&t.warm, |x| x.0 - x.1);
        let solve = per_series_median(&t.warm, |x| x.1);
        let build = build.iter().sum::<f64>() / build.len() as f64;
        let solve = solve.iter().sum::<f64>() / solve.len() as f64;
        let (bm, ..) = dist(&times[base].warm);
        let per_replay: Vec<f64> = (0..REPLAYS)
            .map(|r| replay_median(&t.warm[r]) / replay_median(&times[base].warm[r]))
            .collect();
        let lo = per_replay.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = per_replay.iter().copied().fold(0.0, f64::max);
        let _ = writeln!(
            out,
            "| {} | {} | {wm:.2} [{wp:.2}] | {ww:.1} | {cm:.2} [{cp:.2}] | {cw:.1} | {build:.2} | \
             {solve:.2} | {:.0} % | {:.2} [{lo:.2}-{hi:.2}] |",
            scenario_letter(c.sc),
            c.algo.name(),
            100.0 * solve / (build + solve),
            wm / bm,
        );
        if !t.mismatch.is_empty() {
            let at: Vec<String> = t
                .mismatch
                .iter()
                .take(8)
                .map(|(r, k, _)| format!("{}:{k}", r + 1))
                .collect();
            let d = t.mismatch.iter().fold(0.0f64, |a, m| a.max(m.2));
            notes.push(format!(
                "{}: the timed warm replays differ from the recording in {} of {} steps \
                 (replay:cycle {}{}), max |dtau| {d:.1e} N m (see the module doc: \
                 forget_warm_start() does not reset a level solver the next step skips)",
                c.name(),
                t.mismatch.len(),
                REPLAYS * STEPS,
                at.join(", "),
                if t.mismatch.len() > at.len() {
                    ", ..."
                } else {
                    ""
                },
            ));
        }
    }
    let _ = writeln!(out);
    if notes.is_empty() {
        let _ = writeln!(
            out,
            "Every timed warm replay reproduced the recorded torques bit for bit."
        );
    }
    for l in &notes {
        let _ = writeln!(out, "{l}");
    }
    let _ = writeln!(
        out,
        "Summary pass: {:.1} s (runs, sanity, {REPLAYS} rounds).",
        started.elapsed().as_secs_f64()
    );
    let _ = writeln!(out, "\nSanity pass (untimed, fresh controllers):");
    for l in &sanity_lines {
        let _ = writeln!(out, "  {l}");
    }
    common::publish(&out, "formulations-bench-summary.txt");
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if bench_mode() {
        summary();
    }
}
