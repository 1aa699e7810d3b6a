//! Table 3's "continuous priority transition" row: over a sweep of the activation `alpha`
//! in `[0, 1]`, GHC (`Psi` of eqs. 33-34 left), RHP-1 (33-34 right) and WQP (joint-limit
//! weight `10^4 alpha`) change their solution without jumps; HQP, which can only add or
//! remove the task, jumps; and RHP-2 (38 -> 34 right) is continuous on `[0, 1)` but jumps at
//! `alpha = 1`.
//!
//! States: 24 seeded random states of the arm around scenario B's start (`q` within 0.6 rad
//! of `q0`, `qd` in `[-1, 1]` rad/s), random TCP targets around the workspace and a random
//! joint-limit target; each once with scenario B's torque limits (they bind at most of these
//! states) and once without (1e9 N m).
//!
//! **The test of "no jump".** A sweep of 256 steps gives the largest change of `x` between
//! neighbouring `alpha` values, `J`. The three intervals with the largest changes are then
//! zoomed into, five times, each time splitting the interval with the largest change into
//! 16 (a final resolution of `1/256/16^5 = 3.7e-9`). A continuous solution path changes over
//! the final interval by its slope times 3.7e-9; a jump keeps its size at every resolution.
//! Asserted: the final change is at most `1e-3 J + 1e-9`. Measured: the final changes are
//! `1e-5 J` to `4e-5 J` for the continuous methods, while a jump stays at `~J`.
//!
//! **Steep but continuous.** RHP and WQP have steep stretches (slopes measured up to 9.0e6 for
//! RHP-1 and 5.6e5 for WQP, per unit alpha, in the units of `x`; GHC's up to 2.7e3; printed
//! by the test): a
//! partly projected direction (`Lambda < 1`) is still reachable by the lower levels through
//! `P u` with a large `u`, which only `eps ||u||^2` restrains (a cost `eps / (1 - Lambda)^2`
//! per unit of motion), so with `eps = 1e-6` the limit's priority takes hold within a few
//! thousandths of `alpha = 1`; WQP's weight rises from 0 at a rate of 10^4 per unit alpha.
//!
//! **RHP-2's jump at alpha = 1** (a property of eq. 26 with these matrices, not of the
//! solver): on level 4 of the lerp of (38) and (34), the orientation task (entry `1 - alpha
//! -> 1`) shares the level with the posture task (entry `0 -> 1 - alpha`), whose intermediate
//! target `b_hat = Lambda b + (1 - Lambda) A x*` keeps `qdd` near its current value with full
//! weight however small `Lambda` is. The posture rows span the orientation row, so the two
//! conflict and the orientation is met only partly: the tracking error the paper reports for
//! RHP-2 (after eq. 38). At `alpha = 1` the posture entry no longer changes on that level, the
//! task leaves it, and the orientation is met fully: the solution jumps. Asserted on every
//! state without torque limits: the solution moves by more than 1e-2 between `alpha = 1 -
//! 1e-6` and `1` (in `x` units; measured 0.17 to 1.8e3) and the orientation task's squared
//! residual drops by more than 1e4 times there (measured from 0.012..6.8e5 to <= 4.4e-5,
//! the eps-level residual of a met task). (Where exactly:
//! at `1 - alpha = priority_tol`, below which the posture entry counts as unchanged.)

mod common;

use common::{rel, restack};
use nalgebra::{Vector3, Vector4};
use rand::{Rng, SeedableRng};
use wbc_host::formulation::priority::{GhcPriority, Psi, RhpPriority};
use wbc_host::sim::arm::{ArmGhc, ArmRhp, ARM_JOINTS};
use wbc_host::sim::scenario::ScenarioB;
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{
    build_tasks, ArmHqp, ArmParams, ArmTasks, ArmWqp, LimitTask, TcpReference, ARM_LEVELS,
};
use wbc_kernel::qp::Status;
use wbc_kernel::report::WbcSettings;

type P5 = Psi<f64, ARM_LEVELS, ARM_LEVELS>;

/// Final change over the zoomed interval, relative to the sweep's largest (module docs).
const ZOOM_RATIO: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Method {
    Ghc,
    Rhp1,
    Rhp2,
    Wqp,
}

struct State {
    q: Vector4<f64>,
    qd: Vector4<f64>,
    reference: TcpReference<f64>,
    limit_b: f64,
    /// Without torque limits.
    free: bool,
}

fn params(free: bool) -> ArmParams<f64> {
    let mut p = ScenarioB::params();
    if free {
        p.tau_max = Vector4::repeat(1e9);
    }
    p
}

fn tasks(st: &State, alpha: f64, weights: &[f64; ARM_LEVELS], with_limit: bool) -> ArmTasks<f64> {
    let arm = Arm4::<f64>::paper();
    let mut ts = ArmTasks::<f64>::with_full_width();
    let limit = with_limit.then_some(LimitTask {
        b: st.limit_b,
        alpha,
    });
    let mut w = *weights;
    w[4] *= alpha;
    build_tasks(
        &arm.model(&st.q, &st.qd),
        &st.q,
        &st.qd,
        &st.reference,
        &params(st.free),
        limit,
        &w,
        &mut ts,
    )
    .unwrap();
    ts
}

struct Solvers {
    ghc: Box<ArmGhc<f64>>,
    rhp: Box<ArmRhp<f64>>,
    wqp: Box<ArmWqp<f64>>,
}

impl Solvers {
    fn new() -> Self {
        Self {
            ghc: Box::new(ArmGhc::new(ARM_JOINTS)),
            rhp: Box::new(ArmRhp::new()),
            wqp: Box::new(ArmWqp::new()),
        }
    }
}

/// `x` of method `m` at `alpha`, and the task stack it solved.
fn solve(m: Method, st: &State, alpha: f64, sv: &mut Solvers) -> (Vec<f64>, ArmTasks<f64>) {
    let s = WbcSettings::<f64>::default();
    let lerp = |(a, b): (P5, P5)| a.lerp(&b, alpha).unwrap();
    let weights = if m == Method::Wqp {
        ScenarioB::wqp1()
    } else {
        [1.0; ARM_LEVELS]
    };
    let ts = tasks(st, alpha, &weights, true);
    let status = match m {
        Method::Ghc => {
            let psi = GhcPriority::new(lerp(ScenarioB::ghc_psi()), s.priority_tol).unwrap();
            sv.ghc.solve(&ts, &psi, &s, false).status
        }
        Method::Rhp1 | Method::Rhp2 => {
            let pair = if m == Method::Rhp1 {
                ScenarioB::rhp1_psi()
            } else {
                ScenarioB::rhp2_psi()
            };
            let psi = RhpPriority::new(lerp(pair), s.priority_tol).unwrap();
            sv.rhp.solve(&ts, &psi, &s, false).status
        }
        Method::Wqp => sv.wqp.solve(&ts, &s, false).status,
    };
    assert_eq!(status, Status::Optimal, "{m:?} at alpha {alpha}");
    let x = match m {
        Method::Ghc => sv.ghc.solution().to_vec(),
        Method::Rhp1 | Method::Rhp2 => sv.rhp.solution().to_vec(),
        Method::Wqp => sv.wqp.solution().to_vec(),
    };
    (x, ts)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The changes of `x` between neighbouring points of `n` equal steps over `[lo, hi]`.
fn steps(m: Method, st: &State, lo: f64, hi: f64, n: usize, sv: &mut Solvers) -> Vec<f64> {
    let at = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
    let mut prev = solve(m, st, at(0), sv).0;
    (1..=n)
        .map(|i| {
            let x = solve(m, st, at(i), sv).0;
            let d = dist(&x, &prev);
            prev = x;
            d
        })
        .collect()
}

/// `(J, worst final change)` over `[lo, hi]` (module docs).
fn zoomed(m: Method, st: &State, lo: f64, hi: f64, sv: &mut Solvers) -> (f64, f64) {
    let n = 256;
    let d = steps(m, st, lo, hi, n, sv);
    let j = d.iter().fold(0.0f64, |a, v| a.max(*v));
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| d[*b].total_cmp(&d[*a]));
    let w = (hi - lo) / n as f64;
    let mut final_worst = 0.0f64;
    for &i in order.iter().take(3) {
        let (mut a, mut b) = (lo + w * i as f64, lo + w * (i + 1) as f64);
        let mut last = d[i];
        for _ in 0..5 {
            let sub = steps(m, st, a, b, 16, sv);
            let (k, v) =
                sub.iter().enumerate().fold(
                    (0, 0.0f64),
                    |acc, (k, v)| if *v > acc.1 { (k, *v) } else { acc },
                );
            let h = (b - a) / 16.0;
            a += h * k as f64;
            b = a + h;
            last = v;
        }
        final_worst = final_worst.max(last);
    }
    (j, final_worst)
}

fn states() -> Vec<State> {
    let mut rng = rand::rngs::SmallRng::seed_from_u64(0xa1fa);
    let q0 = ScenarioB::q0::<f64>();
    (0..24)
        .flat_map(|_| {
            let q = q0 + Vector4::from_fn(|_, _| rng.random_range(-0.6..0.6));
            let qd = Vector4::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let reference = TcpReference::fixed(Vector3::new(
                rng.random_range(0.8..1.6),
                rng.random_range(-1.3..0.0),
                rng.random_range(-1.5..0.0),
            ));
            let limit_b = rng.random_range(-20.0..20.0);
            [false, true].map(|free| State {
                q,
                qd,
                reference,
                limit_b,
                free,
            })
        })
        .collect()
}

#[test]
fn ghc_rhp1_and_wqp_transitions_have_no_jumps() {
    let mut sv = Solvers::new();
    // Steepest slope seen (final change over the final interval), per method, for the README.
    let mut slope = [0.0f64; 3];
    let width = 1.0 / 256.0 / 16f64.powi(5);
    for (i, st) in states().iter().enumerate() {
        for (k, m) in [Method::Ghc, Method::Rhp1, Method::Wqp]
            .into_iter()
            .enumerate()
        {
            let (j, fin) = zoomed(m, st, 0.0, 1.0, &mut sv);
            assert!(
                fin <= ZOOM_RATIO * j + 1e-9,
                "state {i} (free {}), {m:?}: largest step {j:e}, still {fin:e} at 3.7e-9: a jump",
                st.free
            );
            slope[k] = slope[k].max(fin / width);
        }
    }
    eprintln!(
        "steepest slope per unit alpha: GHC {:.1e}, RHP-1 {:.1e}, WQP {:.1e}",
        slope[0], slope[1], slope[2]
    );
}

#[test]
fn rhp2_is_continuous_before_alpha_1_and_jumps_at_1() {
    let mut sv = Solvers::new();
    let mut jumps = (f64::INFINITY, 0.0f64);
    for (i, st) in states().iter().enumerate() {
        let (j, fin) = zoomed(Method::Rhp2, st, 0.0, 1.0 - 1e-3, &mut sv);
        assert!(
            fin <= ZOOM_RATIO * j + 1e-9,
            "state {i} (free {}): RHP-2 largest step {j:e}, still {fin:e}: a jump before 1",
            st.free
        );
        if !st.free {
            continue;
        }
        // Within `priority_tol` (1e-9) of 1 the posture entry already counts as unchanged.
        let (before, tb) = solve(Method::Rhp2, st, 1.0 - 1e-6, &mut sv);
        let (at, ta) = solve(Method::Rhp2, st, 1.0, &mut sv);
        let jump = dist(&before, &at);
        jumps = (jumps.0.min(jump), jumps.1.max(jump));
        assert!(
            jump > 1e-2,
            "state {i}: RHP-2 moves by {jump:e} at alpha = 1"
        );
        // The orientation task (level 2 of the stack) is met at 1 and only partly before.
        let (rb, ra) = (tb.level_residual(2, &before), ta.level_residual(2, &at));
        assert!(
            ra < 1e-4 * rb && rb > 1e-3,
            "state {i}: orientation residual {rb:e} before, {ra:e} at alpha = 1"
        );
    }
    eprintln!(
        "RHP-2's jump at alpha = 1: {:.2e} to {:.2e}",
        jumps.0, jumps.1
    );
}

/// HQP has no transition: the limit task is absent, or on the highest level, and nothing in
/// between. Its two states are RHP-1's end points (`Psi_0` of (33) is the strict hierarchy
/// without the limit, `Psi_1` of (34) the limit on top): equal to `1e-8` relative (the same
/// QPs in two parametrisations, see `transition_hierarchy.rs`; each solve is accurate to
/// about `n eps cond`, with `cond ~ 1 / regularization = 1e6` from the `1e-6` that curves
/// the directions no task sees: `8 * 2.2e-16 * 1e6 = 1.8e-9` per solve, so two solves
/// through different working-set orders may differ by twice that; measured up to `1.5e-9`),
/// while the switch between them
/// moves `x` by more than 1 at every state (measured 7.5 to 1.6e3).
#[test]
fn hqp_switch_is_a_jump_between_rhp1_end_points() {
    let mut sv = Solvers::new();
    let mut hqp = Box::new(ArmHqp::<f64>::new());
    let s = WbcSettings::<f64>::default();
    for (i, st) in states().iter().enumerate() {
        let without = tasks(st, 0.0, &[1.0; ARM_LEVELS], false);
        assert_eq!(hqp.solve(&without, &s, false).status, Status::Optimal);
        let off = hqp.solution().to_vec();
        let with = tasks(st, 1.0, &[1.0; ARM_LEVELS], true);
        let last = with.levels() - 1;
        let on_top = restack(&with, std::iter::once(last).chain(0..last));
        assert_eq!(hqp.solve(&on_top, &s, false).status, Status::Optimal);
        let on = hqp.solution().to_vec();
        let (r0, _) = solve(Method::Rhp1, st, 0.0, &mut sv);
        let (r1, _) = solve(Method::Rhp1, st, 1.0, &mut sv);
        assert!(
            rel(&off, &r0) <= 1e-8,
            "state {i}: HQP off vs RHP-1 at 0: {:e}",
            rel(&off, &r0)
        );
        assert!(
            rel(&on, &r1) <= 1e-8,
            "state {i}: HQP on vs RHP-1 at 1: {:e}",
            rel(&on, &r1)
        );
        let jump = dist(&off, &on);
        assert!(
            jump > 1.0,
            "state {i}: HQP's switch moves x by only {jump:e}"
        );
    }
}
