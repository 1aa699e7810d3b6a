//! Direct solves (`WbcSettings::direct_solves`). HQP-nullspace: a level of equality rows is
//! solved first in closed form (through the system of its rows when they are fewer than the
//! freedom left, else through its Hessian); when that point leaves an interval, the most
//! violated constraint is held at its side and the point solved again in closed form, up to
//! a few held constraints, a dual active-set pass without drops. The point is taken, with no
//! QP built, only when it is the level QP's optimum by the QP's own tests. Checked here
//! against the QP solver on the QPs the same hierarchy builds with the setting off, on
//! seeded random hierarchies (hard equalities, a hard inequality, bounds that bind in half
//! of them, a soft row whose slack later levels freeze, levels of one, two and three
//! equality rows, so the one-row formula, the Cholesky path of order 2 and the Hessian path
//! all run), each over a warm-started sequence of drifting cycles:
//!
//! - a level taken directly satisfies the KKT conditions of that level's QP with the
//!   multipliers it reports (inside every interval, stationary with `A' y`, every non-zero
//!   multiplier of the sign of the side its row is at, and that row at that side), and
//!   equals the QP solver's answer;
//! - every level with equality rows only (not the first, whose soft row makes it ineligible)
//!   whose QP answer lies strictly inside every interval is taken directly (the acceptance
//!   tests are not stricter than they need to be), and levels whose answer has active
//!   constraints are taken too, in numbers; the report's `direct` flag says which;
//! - the hierarchy's solution and every level's status agree with the setting off.
//!
//! Deterministically (`held_cases`, both precisions): one constraint held, two, and as many
//! as the freedom left (the point is then the held constraints' alone), each taken directly
//! and equal to the QP solver's point.
//!
//! WQP (its one QP solved the same way): against the setting off on random stacks of
//! equality tasks, the same checks on the QP it replaced. (The arm's WQP-1 is compared with
//! Clarabel on eq. 8 on all 10 000 cycles of scenario A, direct or not, in
//! `wbc-host/tests/scenario_a_crosscheck.rs`.)

use nalgebra::{SMatrix, SVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::{QpProblem, Status};
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;
use wbc_kernel::Real;

const NX: usize = 8;
type Ts<T> = TaskStack<T, NX, 12, 4, 5>;
type Hqp<T> = HqpNullspace<T, NX, 10, 16, 5>;
type Qp<T> = QpProblem<T, 10, 16>;

/// Rows per level: a soft inequality row and an equality row, then 1, 2, 1 and 3 equality
/// rows. After the two hard equalities 6 directions are free, so levels 1 (1 row in 5), 2 (2
/// rows in 4), 3 (1 row in 2) and 4 (3 rows in 1: the Hessian path) are eligible; level 0 (a
/// soft row) never is.
const EQ_ROWS: [usize; 5] = [1, 1, 2, 1, 3];

/// The random data of one hierarchy; `drift` moves the task targets (a sequence of cycles).
struct Problem {
    hard: [[f64; NX]; 3],
    x0: [f64; NX],
    /// Half-widths: the bounds, the hard inequality's interval and the soft row's band.
    widths: [f64; 3],
    tasks: Vec<[f64; NX]>,
    targets: Vec<f64>,
    soft: [f64; NX],
}

fn problem(rng: &mut SmallRng) -> Problem {
    let mut row = || -> [f64; NX] { core::array::from_fn(|_| rng.random_range(-1.0..1.0)) };
    let hard = [row(), row(), row()];
    let soft = row();
    let tasks: Vec<[f64; NX]> = (0..EQ_ROWS.iter().sum::<usize>()).map(|_| row()).collect();
    let x0 = core::array::from_fn(|_| rng.random_range(-0.2..0.2));
    // Bounds and a hard interval of a random width in 0.3..3 (|x0| <= 0.2 keeps them
    // feasible) bind at some level on most cycles, from the first (which exempts every level
    // below from direct solves) to the last; wide ones never (the targets are within 5.6 of 0
    // for rows of entries within 1). The soft band is wide in every problem.
    let widths = if rng.random_bool(0.5) {
        let b = rng.random_range(0.3..3.0);
        [b, b, 50.0]
    } else {
        [50.0, 50.0, 50.0]
    };
    let targets = (0..tasks.len())
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    Problem {
        hard,
        x0,
        widths,
        tasks,
        targets,
        soft,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn stack<T: Real>(p: &Problem, drift: f64) -> Ts<T> {
    let c = |v: f64| T::c(v);
    let row = |r: &[f64; NX]| SMatrix::<T, 1, NX>::from_fn(|_, j| c(r[j]));
    let one = |v: f64| SVector::<T, 1>::new(c(v));
    let mut ts = Ts::<T>::new(NX).unwrap();
    for h in &p.hard[..2] {
        let b = dot(h, &p.x0);
        ts.add_hard(&row(h), &one(b), &one(b)).unwrap();
    }
    let v = dot(&p.hard[2], &p.x0);
    let [bound, band, soft] = p.widths;
    ts.add_hard(&row(&p.hard[2]), &one(v - band), &one(v + band))
        .unwrap();
    for j in 0..NX {
        ts.set_bounds(j, c(-bound), c(bound)).unwrap();
    }
    let mut t = 0;
    for (level, &n) in EQ_ROWS.iter().enumerate() {
        ts.begin_level().unwrap();
        if level == 0 {
            let s = dot(&p.soft, &p.x0);
            ts.add_soft_inequality(&row(&p.soft), &one(s - soft), &one(s + soft), T::one())
                .unwrap();
        }
        for _ in 0..n {
            // The last level's targets reach further (its Hessian path must meet bounds too).
            let reach = if level + 1 == EQ_ROWS.len() { 4.0 } else { 1.0 };
            let target = reach * p.targets[t] * (1.0 + drift) + 0.3 * drift;
            ts.add_task(&row(&p.tasks[t]), &one(target), T::one())
                .unwrap();
            t += 1;
        }
    }
    ts
}

/// One cycle's outcome: the solution, per level its status, the QP solver's (or the direct)
/// solution and the QP passed to `on_qp` (`None`: not built).
struct Cycle<T: Real> {
    x: Vec<T>,
    status: Vec<Status>,
    sol: Vec<Vec<T>>,
    qp: Vec<Option<Qp<T>>>,
    /// Per level the row multipliers reported (`HqpNullspace::level_multipliers`).
    mult: Vec<Vec<T>>,
    /// The report's per-level working-set size and direct flag.
    active: Vec<u8>,
    direct: Vec<bool>,
}

fn solve<T: Real>(h: &mut Hqp<T>, ts: &Ts<T>, s: &WbcSettings<T>, warm: bool) -> Cycle<T> {
    let mut qp: Vec<Option<Qp<T>>> = vec![None; EQ_ROWS.len()];
    let rep = h.solve_with(ts, s, warm, |lev, p| qp[lev] = Some(p.clone()));
    Cycle {
        x: h.solution().to_vec(),
        status: rep.level[..EQ_ROWS.len()]
            .iter()
            .map(|l| l.status)
            .collect(),
        sol: (0..EQ_ROWS.len())
            .map(|k| h.level_solution(k).to_vec())
            .collect(),
        mult: (0..EQ_ROWS.len())
            .map(|k| h.level_multipliers(k).to_vec())
            .collect(),
        qp,
        active: rep.level[..EQ_ROWS.len()]
            .iter()
            .map(|l| l.active)
            .collect(),
        direct: rep.level[..EQ_ROWS.len()]
            .iter()
            .map(|l| l.direct)
            .collect(),
    }
}

/// Row `i`'s value `a_i'z` of the QP, in f64.
fn row_value<T: Real>(p: &Qp<T>, i: usize, z: &[T]) -> f64 {
    p.row(i)
        .iter()
        .zip(z)
        .map(|(a, x)| a.to_f64() * x.to_f64())
        .sum()
}

/// Smallest distance of `z`'s constraint values to the sides of their intervals (negative:
/// violated), in the units of each row.
fn margin<T: Real>(p: &Qp<T>, z: &[T]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..p.m() {
        let (lo, hi) = p.row_bounds(i).unwrap();
        let v = row_value(p, i, z);
        m = m.min(v - lo.to_f64()).min(hi.to_f64() - v);
    }
    for (j, &zj) in z.iter().enumerate().take(p.n()) {
        let (lo, hi) = p.var_bounds(j).unwrap();
        m = m
            .min(zj.to_f64() - lo.to_f64())
            .min(hi.to_f64() - zj.to_f64());
    }
    m
}

/// `max |H z + f + A' y|` and the size of its terms, `max_i (sum_j |H_ij z_j| + |f_i| +
/// sum_k |A_ki y_k|)`: the QP solver's certificate (`Settings::kkt_tol`), which also covers
/// the rounding of `H`'s entries (at most `n u` of that size). `y` are the row multipliers
/// reported for the solve (its held constraints'; the QP's variables have no bounds here:
/// a level without soft rows has no slack).
fn stationarity<T: Real>(p: &Qp<T>, z: &[T], y: &[T]) -> (f64, f64) {
    let (h, f) = (p.hessian(), p.linear());
    assert_eq!(y.len(), p.m(), "one multiplier per row");
    let (mut res, mut size) = (0.0f64, 0.0f64);
    for i in 0..p.n() {
        let hz: f64 = (0..p.n()).map(|j| h[(i, j)].to_f64() * z[j].to_f64()).sum();
        let ay: f64 = (0..p.m())
            .map(|k| p.row(k)[i].to_f64() * y[k].to_f64())
            .sum();
        let terms: f64 = (0..p.n())
            .map(|j| (h[(i, j)].to_f64() * z[j].to_f64()).abs())
            .sum::<f64>()
            + (0..p.m())
                .map(|k| (p.row(k)[i].to_f64() * y[k].to_f64()).abs())
                .sum::<f64>();
        res = res.max((hz + ay + f[i].to_f64()).abs());
        size = size.max(terms + f[i].to_f64().abs());
    }
    (res, size)
}

/// Dual feasibility and complementarity of `y` at `z`: every non-zero multiplier is positive
/// at a row at its upper side and negative at one at its lower side, within `feas` of that
/// side (the rows' units). Returns the number of non-zero multipliers.
fn signs<T: Real>(p: &Qp<T>, z: &[T], y: &[T], feas: f64, at: &str) -> usize {
    let mut held = 0;
    for (i, &yi) in y.iter().enumerate() {
        let yi = yi.to_f64();
        if yi == 0.0 {
            continue;
        }
        held += 1;
        let (lo, hi) = p.row_bounds(i).unwrap();
        let v = row_value(p, i, z);
        let gap = if yi > 0.0 {
            hi.to_f64() - v
        } else {
            v - lo.to_f64()
        };
        assert!(
            gap.abs() <= feas * (1.0 + v.abs()),
            "{at}: row {i} multiplier {yi:e}, {gap:e} from its side"
        );
    }
    held
}

/// Tallies of one scalar type's run.
#[derive(Default, Debug)]
struct Tally {
    /// Levels solved directly, of those the ones checked on the very QP they replaced, and of
    /// those the ones with held constraints (an active side).
    direct: usize,
    direct_exact: usize,
    direct_held: usize,
    /// Eligible levels left to the QP, whose answer touches a side.
    declined: usize,
    /// Largest differences from the QP run (relative to `1 + |.|_inf`): a direct level's `u`,
    /// the hierarchy's solution.
    du: f64,
    dx: f64,
}

/// Tolerances of [`check`].
struct Tol {
    /// Stationarity, relative to the size of the terms (the QP settings' `kkt_tol`).
    kkt: f64,
    /// Largest violation of a direct point on the QP it replaced (the rounding difference of
    /// `c'(N u)` and `(N'c)'u`).
    feas: f64,
    /// Agreement with the QP run, of the direct levels' `u` and of the solution; `None`: not
    /// checked (f32, below).
    agree: Option<f64>,
    /// A QP answer inside every interval by more than this must have been taken directly;
    /// `None`: not checked (f32, below).
    inside: Option<f64>,
}

fn rel_diff<T: Real>(a: &[T], b: &[T]) -> f64 {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, v| m.max(v.to_f64().abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x.to_f64() - y.to_f64()).abs()))
        / scale
}

/// The checks of the header over `problems` hierarchies of `cycles` cycles each, in `T`, run
/// with the setting on and off side by side. A direct level is checked on the QP of the
/// other run at the same level, which is the QP it replaced exactly while every level above
/// returned the same bits in both runs (`x*` and `N` are then the same); below a level
/// whose answers differ in the last bits the QPs differ by as much.
fn check<T: Real>(seed: u64, problems: usize, cycles: usize, tol: &Tol) -> Tally {
    let mut rng = SmallRng::seed_from_u64(seed);
    let on = WbcSettings::<T>::default();
    assert!(on.direct_solves, "direct levels are the default");
    let off = WbcSettings::<T> {
        direct_solves: false,
        ..on
    };
    let mut tally = Tally::default();
    for n in 0..problems {
        let p = problem(&mut rng);
        let (mut h_on, mut h_off) = (Hqp::<T>::new(), Hqp::<T>::new());
        for k in 0..cycles {
            let ts = stack::<T>(&p, 0.05 * k as f64);
            let a = solve(&mut h_on, &ts, &on, k > 0);
            let b = solve(&mut h_off, &ts, &off, k > 0);
            let at = format!("problem {n} cycle {k}");
            assert_eq!(a.status, b.status, "{at}: level statuses");
            let dx = rel_diff(&a.x, &b.x);
            tally.dx = tally.dx.max(dx);
            if let Some(agree) = tol.agree {
                assert!(dx <= agree, "{at}: x differs by {dx:e}");
            }
            let mut exact = true;
            for lev in 0..EQ_ROWS.len() {
                let Some(qp) = &b.qp[lev] else {
                    // Not built with the setting off either (no freedom left).
                    assert!(
                        a.qp[lev].is_none(),
                        "{at} level {lev}: built only with direct"
                    );
                    continue;
                };
                let eligible = lev > 0;
                let taken = a.qp[lev].is_none();
                assert_eq!(taken, a.direct[lev], "{at} level {lev}: the report's flag");
                let z = &a.sol[lev];
                if taken {
                    assert!(eligible, "{at} level {lev}: taken directly, not eligible");
                    tally.direct += 1;
                    let du = rel_diff(z, &b.sol[lev]);
                    tally.du = tally.du.max(du);
                    if let Some(agree) = tol.agree {
                        assert!(du <= agree, "{at} level {lev}: u differs by {du:e}");
                    }
                    if exact {
                        tally.direct_exact += 1;
                        let m = margin(qp, z);
                        assert!(m >= -tol.feas, "{at} level {lev}: outside by {m:e}");
                        let y = &a.mult[lev];
                        let (res, size) = stationarity(qp, z, y);
                        assert!(
                            res <= tol.kkt * size,
                            "{at} level {lev}: stationarity {res:e} of {size:e}"
                        );
                        let held = signs(qp, z, y, tol.feas, &format!("{at} level {lev}"));
                        assert_eq!(held, a.active[lev] as usize, "{at} level {lev}: held");
                        if held > 0 {
                            tally.direct_held += 1;
                        }
                    }
                } else if eligible {
                    // Declined: the QP's answer touches a side (its optimum is not the
                    // unconstrained minimiser; a margin within round-off of zero counts).
                    let m_qp = margin(qp, &b.sol[lev]);
                    if let Some(inside) = tol.inside.filter(|_| exact) {
                        assert!(
                            m_qp <= inside,
                            "{at} level {lev}: declined, the QP's answer inside by {m_qp:e}"
                        );
                    }
                    tally.declined += 1;
                }
                exact &= z
                    .iter()
                    .zip(&b.sol[lev])
                    .all(|(x, y)| x.to_f64() == y.to_f64());
            }
        }
    }
    tally
}

/// The bounds of the f64 test's comment, for both scalar types.
fn assert_tally(t: &Tally) {
    assert!(
        t.direct_exact > 300 && t.direct_held > 20 && t.declined > 100,
        "{t:?}"
    );
}

/// f64: `kkt_tol` 1e-8 (the default); violations within 1e-12 of unit-scale data. Agreement
/// 1e-8: both points minimise the same strictly convex QP, the QP's Cholesky of `H`
/// (condition up to `|a|^2 / eps ~ 1e6` here) and the direct `k x k` solve each backward
/// stable, so each is within `cond * n * u ~ 1e6 * 8 * 1.1e-16 ~ 1e-9` of the minimiser
/// (measured 5.0e-10). Margins below 1e-9 count as touching a side (the QP solver's answer at
/// an active side lies within its round-off of it).
#[test]
fn direct_solves_agree_with_the_qp_solver_f64() {
    let tol = Tol {
        kkt: 1e-8,
        feas: 1e-12,
        agree: Some(1e-8),
        inside: Some(1e-9),
    };
    let t = check::<f64>(7, 300, 6, &tol);
    // Every outcome must occur in numbers, or the checks prove little: the wide problems'
    // levels are taken, in the tight ones a level's unconstrained step meets a bound (held,
    // or declined past the pass's reach). Measured 1 793 levels taken before any level's
    // answer differed in a bit (`direct_exact`), 82 of them with held constraints, and 578
    // declined (f64; 1 789, 75 and 843 in f32): the bounds are a fifth to a quarter of that.
    // (Few held levels are checked exactly: a held point differs from the QP's in the last
    // bits, which ends exact checking for the levels below it.)
    assert_tally(&t);
}

/// f32: `kkt_tol` 1e-4 (the default), violations within 1e-5. The QP solver's own answer is
/// no reference here: a one-row level in 5 free directions has curvature `eps = 1e-6` in 4
/// of them, where the f32 rounding of `H`'s entries (`6e-8 |a|^2`) moves the QP's minimiser
/// by `6e-8 / eps`, a few percent, while the direct formula `u = -a e / (|a|^2 + eps)` has
/// no such term. So agreement and the completeness of the acceptance are checked in f64
/// only, and f32 checks that every direct point is a KKT point of the QP it replaced.
#[test]
fn direct_solves_agree_with_the_qp_solver_f32() {
    let tol = Tol {
        kkt: 1e-4,
        feas: 1e-5,
        agree: None,
        inside: None,
    };
    let t = check::<f32>(8, 300, 6, &tol);
    assert_tally(&t);
}

/// WQP on stacks of the random hierarchies without their soft row (all 8 equality rows in 6
/// free directions: the Hessian path), each over a warm sequence: a cycle solved directly
/// (the report's flag, no QP) has a KKT point of the QP the setting off builds for it (the
/// same `x*` and `N`: the hard equalities are the same) with the multipliers it reports,
/// that agrees with the QP solver's, and a declined one has a QP answer that touches a side.
/// Tolerances as for HQP above (f64).
#[test]
fn wqp_direct_solves_agree_with_the_qp_solver() {
    let mut rng = SmallRng::seed_from_u64(9);
    let on = WbcSettings::<f64>::default();
    let off = WbcSettings::<f64> {
        direct_solves: false,
        ..on
    };
    let (mut taken, mut held, mut declined) = (0, 0, 0);
    for n in 0..600 {
        let mut p = problem(&mut rng);
        p.soft = [0.0; NX];
        let (mut w_on, mut w_off) = (Wqp::<f64, NX, 10, 16>::new(), Wqp::<f64, NX, 10, 16>::new());
        for k in 0..6 {
            let mut ts = stack::<f64>(&p, 0.05 * k as f64);
            // The soft row out: a stack of equality rows only.
            ts = without_soft(&ts);
            let a = w_on.solve(&ts, &on, k > 0);
            let b = w_off.solve(&ts, &off, k > 0);
            let at = format!("problem {n} cycle {k}");
            assert_eq!(a.status, b.status, "{at}");
            let dx = rel_diff(w_on.solution(), w_off.solution());
            assert!(dx <= 1e-8, "{at}: x differs by {dx:e}");
            let qp = w_off.qp().expect("built with the setting off");
            let direct = a.level[0].direct;
            assert_eq!(direct, w_on.qp().is_none(), "{at}: the flag and the QP");
            if direct {
                taken += 1;
                let z = w_on.qp_solution();
                let m = margin(qp, z);
                assert!(m >= -1e-12, "{at}: outside by {m:e}");
                let y = w_on.qp_multipliers();
                let (res, size) = stationarity(qp, z, y);
                assert!(res <= 1e-8 * size, "{at}: stationarity {res:e} of {size:e}");
                let h = signs(qp, z, y, 1e-12, &at);
                assert_eq!(h, a.level[0].active as usize, "{at}: held");
                held += usize::from(h > 0);
                let du = rel_diff(z, w_off.qp_solution());
                assert!(du <= 1e-8, "{at}: u differs by {du:e}");
            } else {
                // Declined: the QP's answer touches a side (more sides than the direct pass
                // holds, or one it would have had to release).
                let m = margin(qp, w_off.qp_solution());
                assert!(m <= 1e-9, "{at}: declined, the QP's answer inside by {m:e}");
                declined += 1;
            }
        }
    }
    // Every outcome in numbers: measured 3 314 taken, 1 094 of them with held constraints,
    // 286 declined; the bounds are about a fifth of that.
    assert!(
        taken > 600 && held > 200 && declined > 50,
        "taken {taken}, held {held}, declined {declined}"
    );
}

/// `ts` without its soft inequality rows (the random hierarchies' first level has one).
fn without_soft(ts: &Ts<f64>) -> Ts<f64> {
    use wbc_kernel::tasks::RowKind;
    let mut out = Ts::<f64>::new(NX).unwrap();
    for r in 0..ts.hard_rows() {
        let (lo, hi) = ts.hard_bounds(r).unwrap();
        let row = SMatrix::<f64, 1, NX>::from_row_slice(ts.hard_row(r));
        out.add_hard(
            &row,
            &SVector::<f64, 1>::new(lo),
            &SVector::<f64, 1>::new(hi),
        )
        .unwrap();
    }
    for j in 0..NX {
        let (lo, hi) = ts.bounds(j).unwrap();
        out.set_bounds(j, lo, hi).unwrap();
    }
    for lev in 0..ts.levels() {
        out.begin_level().unwrap();
        for r in ts.level_rows(lev) {
            let (kind, w, lo, _) = ts.task_row_info(r).unwrap();
            if kind == RowKind::Equality {
                let row = SMatrix::<f64, 1, NX>::from_row_slice(ts.task_row(r));
                out.add_task(&row, &SVector::<f64, 1>::new(lo), w).unwrap();
            }
        }
    }
    out
}

/// Held constraints, deterministically, in both precisions: the three ways a direct solve
/// ends with constraints at their sides, each against the same hierarchy solved as QPs
/// (`direct_solves` off). Over `nx` variables with no hard rows (`r = nx` free directions),
/// one level of equality rows and bounds that its minimiser violates:
///
/// - `x_j = 5` for j = 0, 1 over 2 variables, bounds `[-1, 1]` (2 rows in 2 directions:
///   the Hessian path): the minimiser, about (5, 5), leaves both upper bounds, so both are
///   held, as many as the freedom: the point is theirs alone (`vertex`), (1, 1);
/// - `x_0 + x_1 + x_2 = 9` over 3 variables, `x_0 <= 1`, `x_1 >= 3.5` and `x_2` free (1 row
///   in 3: the rows' path): the minimiser (3, 3, 3) leaves both bounds; the most violated,
///   `x_0 <= 1` (by 2), is held, and the point (1, 4, 4) is inside `x_1 >= 3.5`: one held;
/// - the same row with `x_0 <= 1` and `x_1 <= 2`: (1, 4, 4) then leaves `x_1 <= 2`, both
///   are held (2 of 3 directions) and the point is (1, 2, 6).
///
/// Each is taken directly (the level reports `direct` and the held count as `active`) and
/// equals the QP solver's point to `tol` (the two solve the same regularised QP; `1e-9` in
/// f64, `1e-4` in f32, about `1e3` times each precision's unit round-off for values of
/// order 5, as in the random tests above), and the exact answer above to `1e-5`: the
/// regularisation (`WbcSettings::regularization`, `1e-6`) pulls the free entries towards 0
/// by about `1e-6` of their size (measured 2e-6 at 4).
fn held_cases<T: Real>(tol: f64) {
    type Small<T> = TaskStack<T, 3, 4, 1, 2>;
    type SmallHqp<T> = HqpNullspace<T, 3, 4, 8, 2>;
    let c = |v: f64| T::c(v);
    // (nx, rows, targets, bounds, the expected point, held)
    type Case = (
        usize,
        Vec<[f64; 3]>,
        Vec<f64>,
        [(f64, f64); 3],
        [f64; 3],
        u8,
    );
    let inf = f64::INFINITY;
    let cases: [Case; 3] = [
        (
            2,
            vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![5.0, 5.0],
            [(-1.0, 1.0), (-1.0, 1.0), (-inf, inf)],
            [1.0, 1.0, 0.0],
            2,
        ),
        (
            3,
            vec![[1.0, 1.0, 1.0]],
            vec![9.0],
            [(-inf, 1.0), (3.5, inf), (-inf, inf)],
            [1.0, 4.0, 4.0],
            1,
        ),
        (
            3,
            vec![[1.0, 1.0, 1.0]],
            vec![9.0],
            [(-inf, 1.0), (-inf, 2.0), (-inf, inf)],
            [1.0, 2.0, 6.0],
            2,
        ),
    ];
    for (n, (nx, rows, targets, bounds, want, held)) in cases.into_iter().enumerate() {
        let mut ts = Small::<T>::new(nx).unwrap();
        for (j, &(lo, hi)) in bounds.iter().enumerate().take(nx) {
            ts.set_bounds(j, c(lo), c(hi)).unwrap();
        }
        ts.begin_level().unwrap();
        for (a, &b) in rows.iter().zip(&targets) {
            let row = SMatrix::<T, 1, 3>::from_fn(|_, j| c(a[j]));
            ts.add_task(&row.columns(0, nx), &SVector::<T, 1>::new(c(b)), T::one())
                .unwrap();
        }
        let mut points = Vec::new();
        for direct in [true, false] {
            let s = WbcSettings::<T> {
                direct_solves: direct,
                ..WbcSettings::default()
            };
            let mut h = SmallHqp::<T>::new();
            let rep = h.solve(&ts, &s, false);
            assert_eq!(rep.status, Status::Optimal, "case {n} direct {direct}");
            let l = &rep.level[0];
            assert_eq!(l.direct, direct, "case {n}: direct solve taken");
            if direct {
                assert_eq!(l.active, held, "case {n}: constraints held");
                assert_eq!(l.iterations, 0, "case {n}");
            }
            points.push(h.solution().iter().map(|v| v.to_f64()).collect::<Vec<_>>());
        }
        for j in 0..nx {
            let (d, q) = (points[0][j], points[1][j]);
            assert!(
                (d - q).abs() <= tol && (d - want[j]).abs() <= 1e-5,
                "case {n} x[{j}]: direct {d}, QP {q}, expected {}",
                want[j]
            );
        }
    }
}

#[test]
fn held_constraints_match_the_qp_f64() {
    held_cases::<f64>(1e-9);
}

#[test]
fn held_constraints_match_the_qp_f32() {
    held_cases::<f32>(1e-4);
}
