//! Judging solvers on the hard classes of [`crate::gen_hard`]: the tolerances, the verdict on
//! one answer, the kernel and Clarabel runners, the per-class table, and the "known answer"
//! lines that let other solvers (`benches/hard_classes.py`) be judged the same way.
//!
//! # The verdict
//!
//! An answer is **correct** when its status is the expected one and, for an optimal problem,
//! all of
//!
//! * **violation**: every bound and row holds within `violation` relative to the constraint's
//!   own scale: `viol / (1 + |b| + |x_j|)` for a bound, `viol / (||a||_2 + |b| + sum_j |a_j x_j|)`
//!   for a row. The denominator is what rounding in evaluating the constraint is relative to
//!   (`sum |a_j x_j|`) plus the data's own size; it is invariant under row scaling, and on the
//!   `1e14` problems it keeps the test meaningful where an absolute one could not be met.
//! * **objective**: `|q - q*| <= objective * sigma`, with `q*` the known optimum and
//!   `sigma = sum_j |f_j x*_j| + 1/2 sum_ij |x*_i H_ij x*_j|` the size of the terms that make up
//!   `q*` (so the test is invariant under objective scaling, and `sigma` bounds the rounding of
//!   evaluating `q`).
//! * **x**, when the solution is unique ([`Known::x`]): `max_j |u_j (x_j - x*_j)| / (1 +
//!   max_j |u_j x*_j|) <= max(x_base, x_kappa * kappa * u)`, `u_j` the variable's unit
//!   ([`Known::unit`]) and `u` the unit roundoff of the solver's scalar: an `x*` with
//!   condition number `kappa` ([`Known::kappa`]) is determined by rounded data only to about
//!   `kappa * u`.
//!
//! Otherwise the answer counts as a *wrong "optimal"* (optimal status on a problem that is
//! not optimal, or an optimal answer outside the tolerances), a *false infeasible*, a *false
//! unbounded*, an *iteration limit*, or *other* (a refusal or a numerical failure).
//!
//! # The tolerances ([`TOL_F64`], [`TOL_F32`]) and why
//!
//! * `violation` `1e-8` (f64) / `1e-4` (f32): ten times the kernel's own `primal_tol`
//!   (`1e-9` / `1e-5`, relative to `|b| + |a'x|` plus round-off, a smaller denominator than the
//!   one above), so
//!   a point that the kernel accepts within its documented tolerance passes, and Clarabel
//!   (feasibility `1e-12`) passes by far. Rounding the data to f32 moves each constraint by
//!   `u32 (|b| + sum |a_j x_j|) ~ 6e-8` of this scale, well inside `1e-4`.
//! * `objective` `1e-7` / `1e-3` of `sigma`: a point may violate each of up to 20 active
//!   constraints by the violation tolerance of the kernel, and gain `|y_i|` times that in the
//!   objective; with the generators' multipliers (`<= 10` in magnitude, the constraints of
//!   size `<~ sigma / |y|`) that is `20 * 1e-9 ~ 2e-8` of `sigma` in f64 (`2e-4` in f32), so the
//!   tolerance leaves a factor 5. A wrong active set or a stopped proximal iteration is off by
//!   far more (`1e-4` and up on these problems).
//! * `x_base` `1e-6` / `1e-3`, `x_kappa` `100`: the active-set answer solves its final KKT
//!   system directly, so its error is rounding, `~ kappa * n * u` for a backward-stable
//!   solve (`n <= 20`, the factor 100 covers `n` and a margin of 5); `x_base` is the floor
//!   for well-conditioned problems, where the near-dependent rows of class 1 (whose dropping
//!   moves `x*` by at most `1e-8 * 10 / lambda_min(H) = 1e-7`) set the size. In f32 the floor
//!   is `kappa * u32` for the classes run in f32 (`kappa <= 100`: `100 * 100 * 6e-8 = 6e-4`).

use crate::dense::DenseQp;
use crate::gen_hard::{Expected, HardQp, Known};
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

/// Variable capacity of the kernel solver the hard classes are run with (`n <= 20`).
pub const CAP_N: usize = 24;
/// Row capacity of the kernel solver the hard classes are run with (`m <= 40`).
pub const CAP_M: usize = 48;

/// The tolerances of the verdict (module docs for each and why).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Largest relative constraint violation of an optimal answer.
    pub violation: f64,
    /// Largest objective error, relative to `sigma`.
    pub objective: f64,
    /// Floor of the `x` tolerance.
    pub x_base: f64,
    /// Factor of `kappa * u` in the `x` tolerance.
    pub x_kappa: f64,
    /// Unit roundoff `u` of the scalar the solver computed in.
    pub unit_roundoff: f64,
}

impl Tolerances {
    /// The `x` tolerance for a problem of condition number `kappa`:
    /// `max(x_base, x_kappa * kappa * unit_roundoff)`.
    pub fn x_tol(&self, kappa: f64) -> f64 {
        self.x_base.max(self.x_kappa * kappa * self.unit_roundoff)
    }
}

/// Tolerances for answers computed in `f64` (the kernel in f64, Clarabel, DAQP, ...).
pub const TOL_F64: Tolerances = Tolerances {
    violation: 1e-8,
    objective: 1e-7,
    x_base: 1e-6,
    x_kappa: 100.0,
    unit_roundoff: f64::EPSILON / 2.0,
};

/// Tolerances for answers computed in `f32`.
pub const TOL_F32: Tolerances = Tolerances {
    violation: 1e-4,
    objective: 1e-3,
    x_base: 1e-3,
    x_kappa: 100.0,
    unit_roundoff: f32::EPSILON as f64 / 2.0,
};

/// A solver's reported status, in the categories the verdict needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Reported optimal.
    Optimal,
    /// Reported primal infeasible.
    Infeasible,
    /// Reported unbounded below (dual infeasible).
    Unbounded,
    /// Stopped at its iteration limit.
    IterationLimit,
    /// Anything else: a refusal, a numerical failure, an error.
    Other,
}

/// One solver's answer on one problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// The status.
    pub outcome: Outcome,
    /// The returned point, when the status comes with one.
    pub x: Option<Vec<f64>>,
    /// The solver's iterations (the kernel's working-set changes, Clarabel's interior-point
    /// iterations).
    pub iterations: u32,
    /// The solver's own status word, for the failure listing.
    pub detail: String,
}

/// The verdict on one answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Status as expected and, if optimal, within every tolerance.
    Correct,
    /// Optimal status on a problem that is not optimal, or an optimal answer outside the
    /// tolerances.
    WrongOptimal,
    /// Infeasible status on a feasible problem.
    FalseInfeasible,
    /// Unbounded status on a problem that is not unbounded.
    FalseUnbounded,
    /// The iteration limit (never the expected answer here).
    IterationLimit,
    /// A refusal, a numerical failure or another status.
    Other,
}

/// The largest violation of any bound or row at `x`, each relative to its constraint's scale
/// (module docs): `viol / (1 + |b| + |x_j|)` for a bound, `viol / (||a||_2 + |b| + sum_j |a_j
/// x_j|)` for a row. NaN in `x` gives infinity.
pub fn relative_violation(qp: &DenseQp, x: &[f64]) -> f64 {
    let n = qp.n;
    if x.len() != n || x.iter().any(|v| v.is_nan()) {
        return f64::INFINITY;
    }
    let one = |v: f64, lo: f64, hi: f64, scale: f64| -> f64 {
        let mut w = 0.0f64;
        if lo.is_finite() && v < lo {
            w = w.max((lo - v) / (scale + lo.abs()));
        }
        if hi.is_finite() && v > hi {
            w = w.max((v - hi) / (scale + hi.abs()));
        }
        w
    };
    let mut worst = 0.0f64;
    for j in 0..n {
        worst = worst.max(one(x[j], qp.lb[j], qp.ub[j], 1.0 + x[j].abs()));
    }
    for i in 0..qp.m {
        let row = &qp.a[i * n..(i + 1) * n];
        let v: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
        let terms: f64 = row.iter().zip(x).map(|(a, b)| (a * b).abs()).sum();
        let na = row.iter().map(|a| a * a).sum::<f64>().sqrt();
        worst = worst.max(one(v, qp.bl[i], qp.bu[i], na + terms));
    }
    worst
}

/// `sigma = sum_j |f_j x_j| + 1/2 sum_ij |x_i H_ij x_j|` at `x` (at least the smallest
/// positive `f64`): the scale the objective error is measured in.
pub fn objective_scale(qp: &DenseQp, x: &[f64]) -> f64 {
    let n = qp.n;
    let mut s = 0.0;
    for i in 0..n {
        s += (qp.f[i] * x[i]).abs();
        for j in 0..n {
            s += 0.5 * (x[i] * qp.h[i * n + j] * x[j]).abs();
        }
    }
    s.max(f64::MIN_POSITIVE)
}

/// `max_j |u_j (x_j - x*_j)| / (1 + max_j |u_j x*_j|)`: the error of `x` in the units of the
/// unscaled problem.
pub fn x_error(x: &[f64], xs: &[f64], unit: &[f64]) -> f64 {
    let d = (0..xs.len()).fold(0.0f64, |m, j| m.max((unit[j] * (x[j] - xs[j])).abs()));
    let s = (0..xs.len()).fold(0.0f64, |m, j| m.max((unit[j] * xs[j]).abs()));
    if x.iter().any(|v| v.is_nan()) {
        return f64::INFINITY;
    }
    d / (1.0 + s)
}

/// The verdict on `answer` for `qp` with known answer `known`, and why when not correct.
pub fn judge(qp: &DenseQp, known: &Known, answer: &Answer, tol: &Tolerances) -> (Verdict, String) {
    let ok = (Verdict::Correct, String::new());
    match (answer.outcome, known.expected) {
        (Outcome::Optimal, Expected::Optimal) => {
            let Some(x) = answer.x.as_deref().filter(|x| x.len() == qp.n) else {
                return (Verdict::WrongOptimal, "optimal without a point".into());
            };
            let v = relative_violation(qp, x);
            if !(v <= tol.violation) {
                return (Verdict::WrongOptimal, format!("violation {v:.1e}"));
            }
            let qs = known.objective.unwrap_or(f64::NAN);
            let q = qp.objective(x);
            let e = (q - qs).abs() / objective_scale(qp, &known.point);
            if !(e <= tol.objective) {
                return (
                    Verdict::WrongOptimal,
                    format!("objective {q:.6e} vs {qs:.6e} ({e:.1e} of sigma)"),
                );
            }
            if let Some(xs) = &known.x {
                let e = x_error(x, xs, &known.unit);
                let t = tol.x_tol(known.kappa);
                if !(e <= t) {
                    return (Verdict::WrongOptimal, format!("x error {e:.1e} > {t:.1e}"));
                }
            }
            ok
        }
        (Outcome::Optimal, e) => (
            Verdict::WrongOptimal,
            format!("optimal on an {} problem", e.name()),
        ),
        (Outcome::Infeasible, Expected::Infeasible) => ok,
        (Outcome::Infeasible, e) => (
            Verdict::FalseInfeasible,
            format!("infeasible on an {} problem", e.name()),
        ),
        (Outcome::Unbounded, Expected::Unbounded) => ok,
        (Outcome::Unbounded, e) => (
            Verdict::FalseUnbounded,
            format!("unbounded on an {} problem", e.name()),
        ),
        (Outcome::IterationLimit, _) => (Verdict::IterationLimit, answer.detail.clone()),
        (Outcome::Other, _) => (Verdict::Other, answer.detail.clone()),
    }
}

/// The kernel's status as an [`Outcome`].
pub fn kernel_outcome(s: &Status) -> Outcome {
    match s {
        Status::Optimal => Outcome::Optimal,
        Status::Infeasible => Outcome::Infeasible,
        Status::Unbounded => Outcome::Unbounded,
        Status::IterationLimit => Outcome::IterationLimit,
        _ => Outcome::Other,
    }
}

/// Solves every problem with the kernel in scalar `T` (`QpSolver<T, 24, 48>`, default
/// settings), in order; `warm` starts each solve from the previous problem's working set
/// ([`QpSolver::solve_warm`]), else every solve is cold. A problem that does not load
/// ([`DenseQp::fill_kernel`] refuses it) is answered [`Outcome::Other`].
pub fn run_kernel<T: Real>(problems: &[HardQp], warm: bool) -> Vec<Answer> {
    run_kernel_at::<T, CAP_N, CAP_M>(problems, warm)
}

/// [`run_kernel`] at the capacity `QpSolver<T, N, M>` (for problems larger than the hard
/// classes', e.g. [`crate::gen_hard::large_degenerate_family`] at `128 x 512`).
pub fn run_kernel_at<T: Real, const N: usize, const M: usize>(
    problems: &[HardQp],
    warm: bool,
) -> Vec<Answer> {
    let mut p = Box::new(QpProblem::<T, N, M>::empty());
    let mut s = Box::new(QpSolver::<T, N, M>::new());
    let settings = Settings::<T>::default();
    problems
        .iter()
        .map(|hp| {
            if let Err(e) = hp.qp.fill_kernel(&mut *p) {
                return Answer {
                    outcome: Outcome::Other,
                    x: None,
                    iterations: 0,
                    detail: format!("not loaded: {e}"),
                };
            }
            let info = if warm {
                s.solve_warm(&p, &settings)
            } else {
                s.solve(&p, &settings)
            };
            let outcome = kernel_outcome(&info.status);
            Answer {
                outcome,
                x: Some(s.solution().iter().map(|v| v.to_f64()).collect()),
                iterations: info.iterations,
                detail: info.status.name().to_string(),
            }
        })
        .collect()
}

/// Solves every problem with Clarabel ([`crate::clarabel_qp::solve`], tight tolerances with
/// its retries). Clarabel's `infeasible` whose message says "unbounded" (dual infeasible) is
/// [`Outcome::Unbounded`].
#[cfg(feature = "clarabel")]
pub fn run_clarabel(problems: &[HardQp]) -> Vec<Answer> {
    problems
        .iter()
        .map(|hp| {
            let r = crate::clarabel_qp::solve(&hp.qp);
            let outcome = match r.status {
                "optimal" => Outcome::Optimal,
                "infeasible" if r.message.contains("unbounded") => Outcome::Unbounded,
                "infeasible" => Outcome::Infeasible,
                "iteration_limit" => Outcome::IterationLimit,
                _ => Outcome::Other,
            };
            Answer {
                outcome,
                x: r.x,
                iterations: r.iterations,
                detail: r.message,
            }
        })
        .collect()
}

/// Counts of verdicts over a set of problems, with the iterations and the first failures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Problems judged.
    pub problems: usize,
    /// Correct answers.
    pub correct: usize,
    /// [`Verdict::WrongOptimal`] answers.
    pub wrong_optimal: usize,
    /// [`Verdict::FalseInfeasible`] answers.
    pub false_infeasible: usize,
    /// [`Verdict::FalseUnbounded`] answers.
    pub false_unbounded: usize,
    /// [`Verdict::IterationLimit`] answers.
    pub iteration_limit: usize,
    /// [`Verdict::Other`] answers.
    pub other: usize,
    /// Iterations of every answer, in order.
    pub iterations: Vec<u32>,
    /// `name: why` of every answer that is not correct, in order.
    pub failures: Vec<String>,
}

impl Tally {
    /// Adds one verdict.
    pub fn add(&mut self, name: &str, verdict: Verdict, why: &str, iterations: u32) {
        self.problems += 1;
        self.iterations.push(iterations);
        match verdict {
            Verdict::Correct => self.correct += 1,
            Verdict::WrongOptimal => self.wrong_optimal += 1,
            Verdict::FalseInfeasible => self.false_infeasible += 1,
            Verdict::FalseUnbounded => self.false_unbounded += 1,
            Verdict::IterationLimit => self.iteration_limit += 1,
            Verdict::Other => self.other += 1,
        }
        if verdict != Verdict::Correct {
            self.failures.push(format!("{name}: {verdict:?}: {why}"));
        }
    }

    /// Median of the iterations (the lower middle for an even count; 0 when empty).
    pub fn median_iterations(&self) -> u32 {
        let mut v = self.iterations.clone();
        v.sort_unstable();
        v.get(v.len().saturating_sub(1) / 2).copied().unwrap_or(0)
    }

    /// Largest iteration count (0 when empty).
    pub fn worst_iterations(&self) -> u32 {
        self.iterations.iter().copied().max().unwrap_or(0)
    }

    /// `true` when every answer is correct.
    pub fn all_correct(&self) -> bool {
        self.correct == self.problems
    }
}

/// Judges `answers[k]` on `problems[k]` with `tol`.
pub fn tally(problems: &[HardQp], answers: &[Answer], tol: &Tolerances) -> Tally {
    assert_eq!(problems.len(), answers.len());
    let mut t = Tally::default();
    for (p, a) in problems.iter().zip(answers) {
        let (v, why) = judge(&p.qp, &p.known, a, tol);
        t.add(p.qp.name.as_deref().unwrap_or(""), v, &why, a.iterations);
    }
    t
}

/// The header of the markdown table that [`table_row`] fills.
pub fn table_header() -> String {
    "| class | solver | problems | correct | wrong \"optimal\" | false infeasible | false unbounded | iteration limit | other | median it. | worst it. |\n\
     |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        .to_string()
}

/// One row of the markdown table.
pub fn table_row(class: &str, solver: &str, t: &Tally) -> String {
    format!(
        "| {class} | {solver} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        t.problems,
        t.correct,
        t.wrong_optimal,
        t.false_infeasible,
        t.false_unbounded,
        t.iteration_limit,
        t.other,
        t.median_iterations(),
        t.worst_iterations()
    )
}

/// One line of a class's `.known.jsonl`: what [`judge`] needs besides the problem, with the
/// f64 and f32 tolerances spelled out (`x_tol` already evaluated at the problem's `kappa`), so
/// another program judges exactly as this module does:
///
/// ```text
/// {"name": ..., "expected": "optimal", "objective": -0.55, "x": [..] or null,
///  "point": [..], "unit": [..], "kappa": 1.0, "f32": true,
///  "tol_f64": {"violation": 1e-8, "objective": 1e-7, "x": 1e-6}, "tol_f32": {...}}
/// ```
pub fn known_json(p: &HardQp) -> String {
    let k = &p.known;
    let tol = |t: &Tolerances| {
        serde_json::json!({
            "violation": t.violation,
            "objective": t.objective,
            "x": t.x_tol(k.kappa),
        })
    };
    serde_json::json!({
        "name": p.qp.name,
        "expected": k.expected.name(),
        "objective": k.objective,
        "x": k.x,
        "point": k.point,
        "unit": k.unit,
        "kappa": k.kappa,
        "f32": k.f32,
        "tol_f64": tol(&TOL_F64),
        "tol_f32": tol(&TOL_F32),
    })
    .to_string()
}

/// Every configuration of the kernel on `problems` of one class, judged: f64 cold and warm
/// (each warm start from the previous problem of the class), and f32 cold and warm on the
/// problems meaningful in f32 (`Known::f32`; none when no problem is). `(label, tally)`.
pub fn kernel_tallies(problems: &[HardQp]) -> Vec<(&'static str, Tally)> {
    let mut rows = vec![
        (
            "kernel f64 cold",
            tally(problems, &run_kernel::<f64>(problems, false), &TOL_F64),
        ),
        (
            "kernel f64 warm",
            tally(problems, &run_kernel::<f64>(problems, true), &TOL_F64),
        ),
    ];
    let f32_problems: Vec<HardQp> = problems.iter().filter(|p| p.known.f32).cloned().collect();
    if !f32_problems.is_empty() {
        let cold = run_kernel::<f32>(&f32_problems, false);
        let warm = run_kernel::<f32>(&f32_problems, true);
        rows.push(("kernel f32 cold", tally(&f32_problems, &cold, &TOL_F32)));
        rows.push(("kernel f32 warm", tally(&f32_problems, &warm, &TOL_F32)));
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gen_hard::HardClass;

    fn answer(outcome: Outcome, x: Option<Vec<f64>>) -> Answer {
        Answer {
            outcome,
            x,
            iterations: 3,
            detail: String::new(),
        }
    }

    /// The known answer is judged correct, and each kind of wrong answer is caught: a moved
    /// point, a wrong status of each kind.
    #[test]
    fn verdicts() {
        let p = &HardClass::ObjectiveScaling.problems()[20]; // base 0, k = 0
        let (qp, k) = (&p.qp, &p.known);
        let xs = k.x.clone().expect("unique");
        let good = answer(Outcome::Optimal, Some(xs.clone()));
        assert_eq!(judge(qp, k, &good, &TOL_F64).0, Verdict::Correct);
        // Inside the box and below the row, but not optimal: the objective and x catch it.
        let off = answer(Outcome::Optimal, Some(vec![xs[0] - 1e-3, xs[1]]));
        assert_eq!(judge(qp, k, &off, &TOL_F64).0, Verdict::WrongOptimal);
        // Optimal in objective to first order but violating the row by 1e-6.
        let out = answer(Outcome::Optimal, Some(vec![xs[0] + 1e-6, xs[1]]));
        let (v, why) = judge(qp, k, &out, &TOL_F64);
        assert_eq!(v, Verdict::WrongOptimal);
        assert!(why.starts_with("violation"), "{why}");
        assert_eq!(
            judge(qp, k, &answer(Outcome::Infeasible, None), &TOL_F64).0,
            Verdict::FalseInfeasible
        );
        assert_eq!(
            judge(qp, k, &answer(Outcome::Unbounded, None), &TOL_F64).0,
            Verdict::FalseUnbounded
        );
        assert_eq!(
            judge(qp, k, &answer(Outcome::IterationLimit, None), &TOL_F64).0,
            Verdict::IterationLimit
        );
        let inf = &HardClass::Inconsistent.problems()[0];
        let claim = answer(Outcome::Optimal, Some(inf.known.point.clone()));
        assert_eq!(
            judge(&inf.qp, &inf.known, &claim, &TOL_F64).0,
            Verdict::WrongOptimal
        );
        assert_eq!(
            judge(
                &inf.qp,
                &inf.known,
                &answer(Outcome::Infeasible, None),
                &TOL_F64
            )
            .0,
            Verdict::Correct
        );
    }

    /// Every optimal problem's own known point passes the judge at f64 tolerances (the
    /// tolerances are not tighter than the rounding of the generators' data).
    #[test]
    fn known_points_pass() {
        for class in HardClass::ALL {
            for p in class.problems() {
                if p.known.expected != Expected::Optimal {
                    continue;
                }
                let a = answer(Outcome::Optimal, Some(p.known.point.clone()));
                let (v, why) = judge(&p.qp, &p.known, &a, &TOL_F64);
                assert_eq!(v, Verdict::Correct, "{:?}: {why}", p.qp.name);
            }
        }
    }

    #[test]
    fn median_and_worst() {
        let mut t = Tally::default();
        for (k, it) in [5u32, 1, 9, 3].into_iter().enumerate() {
            t.add(&k.to_string(), Verdict::Correct, "", it);
        }
        assert_eq!((t.median_iterations(), t.worst_iterations()), (3, 9));
        assert!(t.all_correct());
        t.add("x", Verdict::Other, "why", 0);
        assert!(!t.all_correct());
        assert_eq!(t.failures, vec!["x: Other: why".to_string()]);
    }
}
