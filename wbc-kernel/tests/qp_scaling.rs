//! Scale invariance of the QP solver's decisions (the dual active-set solve as a whole, cold
//! and warm, f64 and f32): every test that decides unboundedness, zero curvature, dependency,
//! redundancy, divergence or proximal convergence must be relative to the problem's own scale.
//!
//! Seven small base problems with answers known in closed form (a strictly convex QP with an
//! active row, a positive definite QP with an equality and mixed bounds, an LP with a
//! degenerate vertex, a rank-one semidefinite QP, an infeasible problem, an unbounded LP, and
//! duplicated equalities) are each scaled by `10^k` for every `k = -20..=20`:
//!
//! * `objective`: `H -> 10^k H`, `f -> 10^k f`; same `x*`;
//! * `variables`: `x = 10^k y`, so `H_y = 10^{2k} H`, `f_y = 10^k f`, `A_y = 10^k A`, the row
//!   bounds unchanged and the simple bounds `lb / 10^k`, `ub / 10^k`; `y* = x* / 10^k`;
//! * `rows`: every general row and its bounds by `10^k`; same `x*`;
//! * `rows_alternating`: row `i` and its bounds by `10^k` for even `i`, `10^-k` for odd `i`
//!   (rows of very different scales in one problem); same `x*`.
//!
//! Each scaled problem is solved cold (`solve`) and warm (`solve_warm` right after the solve
//! of the previous `k`, i.e. from the working set and iterate of a problem 10 times larger or
//! smaller; the first warm solve follows the base problem). The status must be the base one,
//! and an optimum must match `x*` (in the original units) to the stated tolerance. All
//! failures are collected and reported together, with a table of which `k` fail how.
//!
//! The f32 sweep covers the `k` at which every nonzero finite entry of the scaled data lies
//! in `[1e-15, 1e15]` (computed from the data): the f32 solver refuses entries above its
//! `max_abs_input = 1e15` by design, and below `1e-15` the data's squares approach f32's
//! underflow.
//!
//! Independently of the solver, `closed_forms_hold_at_every_scale` checks the test itself:
//! each closed-form answer is certified at `k = 0` and, transformed as above, on every scaled
//! problem (KKT point with multipliers, Farkas certificate, or feasible point plus ray).

use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

/// Variable capacity (the largest base problem has 4 variables).
const N: usize = 6;
/// Row capacity (the largest base problem has 3 rows).
const M: usize = 6;
const INF: f64 = f64::INFINITY;
/// The sweep: `10^k` for every `k` in `K_MIN..=K_MAX`.
const K_MIN: i32 = -20;
/// See [`K_MIN`].
const K_MAX: i32 = 20;

/// Solution tolerance in f64, relative: `max_j |x_j - x*_j| <= TOL_F64 * (1 + |x*|_inf)` in
/// the original units. The base problems have condition numbers below 10 and every scaling
/// is exact up to one rounding per entry (relative 1.1e-16), so a backward-stable solve
/// (Cholesky and Givens updates of the working set) lands within about `1e-15` of `x*`; an
/// LP vertex or the bounds' values are reproduced to a few ulps. The semidefinite and LP
/// problems go through proximal rounds, which stop at a step of `prox_tol = 1e-11` relative;
/// `1e-9` is a hundred times that, and still nine orders below the `O(|x*|)` shift of a wrong
/// working set (every pair of candidate working sets of these problems gives points at least
/// `0.25` apart).
const TOL_F64: f64 = 1e-9;
/// Solution tolerance in f32, same measure. The data are rounded to f32 (relative `6e-8`,
/// moving `x*` by at most about `cond * 6e-8 < 1e-6`), and the f32 defaults accept a
/// constraint within `primal_tol = 1e-5` and stop the proximal rounds at `prox_tol = 1e-6`;
/// `1e-3` leaves two orders of margin above those and is still far below the `0.25` gap of a
/// wrong working set.
const TOL_F32: f64 = 1e-3;
/// Relative tolerance of the solver-independent certificate checks on exact f64 data: the
/// scaled data and answers carry a few roundings each (`~1e-15`).
const TOL_CERT: f64 = 1e-12;
/// f32 sweep range: every nonzero finite entry of the scaled data within `[F32_MIN, F32_MAX]`.
const F32_MIN: f64 = 1e-15;
/// See [`F32_MIN`]; equal to the f32 default `Settings::max_abs_input`.
const F32_MAX: f64 = 1e15;
/// Failures listed in full in the assertion message (all are counted, and all appear in the
/// printed table).
const LIST: usize = 20;

/// A dense QP in f64: `min 1/2 x'Hx + f'x`, `lb <= x <= ub`, `bl <= A x <= bu`.
#[derive(Clone, Debug)]
struct Data {
    n: usize,
    /// `n x n`, row-major, symmetric.
    h: Vec<f64>,
    f: Vec<f64>,
    /// One entry per general row, each of length `n`.
    a: Vec<Vec<f64>>,
    bl: Vec<f64>,
    bu: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
}

/// What a base problem is, with a certificate that does not depend on the solver.
#[derive(Clone, Debug)]
enum Answer {
    /// The unique minimiser `x`, with multipliers in the solver's convention
    /// (`H x + f + A' yr + yb = 0`, positive at an active upper side, negative at an active
    /// lower side, zero when inactive).
    Optimal {
        x: Vec<f64>,
        yb: Vec<f64>,
        yr: Vec<f64>,
    },
    /// A Farkas certificate: `A' yr + yb = 0` and `sum over rows and bounds of y * (the side
    /// y selects) < 0`, so no point satisfies every constraint.
    Infeasible { yb: Vec<f64>, yr: Vec<f64> },
    /// A feasible point `x0` and a ray `d` with `H d = 0`, `f'd < 0`, and every row and
    /// bound allowing `d` (its side in the direction of `d` unbounded).
    Unbounded { x0: Vec<f64>, d: Vec<f64> },
}

impl Answer {
    /// The status the solver must report.
    fn status(&self) -> Status {
        match self {
            Answer::Optimal { .. } => Status::Optimal,
            Answer::Infeasible { .. } => Status::Infeasible,
            Answer::Unbounded { .. } => Status::Unbounded,
        }
    }
}

/// A named base problem and its closed-form answer.
struct Base {
    name: &'static str,
    data: Data,
    answer: Answer,
}

/// Builds [`Data`] from a row-major `H`, `f`, rows `(a, bl, bu)` and bounds `(lb, ub)`.
fn data(h: &[f64], f: &[f64], rows: &[(&[f64], f64, f64)], bounds: &[(f64, f64)]) -> Data {
    let n = f.len();
    assert_eq!(h.len(), n * n);
    assert_eq!(bounds.len(), n);
    Data {
        n,
        h: h.to_vec(),
        f: f.to_vec(),
        a: rows
            .iter()
            .map(|r| {
                assert_eq!(r.0.len(), n);
                r.0.to_vec()
            })
            .collect(),
        bl: rows.iter().map(|r| r.1).collect(),
        bu: rows.iter().map(|r| r.2).collect(),
        lb: bounds.iter().map(|b| b.0).collect(),
        ub: bounds.iter().map(|b| b.1).collect(),
    }
}

/// The seven base problems.
fn bases() -> Vec<Base> {
    vec![
        // 1. min 1/2 x'x - x1 - x2, x1 + x2 <= 2/3, 0 <= x <= 1.
        //    x* = (1/3, 1/3): the unconstrained minimiser (1, 1) violates the row, and on the
        //    row the symmetric point is the projection. H x* + f = (-2/3, -2/3) = -(2/3)(1, 1):
        //    row multiplier 2/3 (upper side), bounds inactive. Strictly convex: unique.
        Base {
            name: "1_box_qp_one_row",
            data: data(
                &[1.0, 0.0, 0.0, 1.0],
                &[-1.0, -1.0],
                &[(&[1.0, 1.0], -INF, 2.0 / 3.0)],
                &[(0.0, 1.0), (0.0, 1.0)],
            ),
            answer: Answer::Optimal {
                x: vec![1.0 / 3.0, 1.0 / 3.0],
                yb: vec![0.0, 0.0],
                yr: vec![2.0 / 3.0],
            },
        },
        // 2. H = [[2,1,0,0],[1,2,0,0],[0,0,1,0],[0,0,0,4]] (eigenvalues 1, 3, 1, 4),
        //    f = (-3, 0, -5, 1), x1 + x2 + x3 + x4 = 2, x1 - x3 <= 5,
        //    0 <= x1 <= 10, 0.5 <= x2 <= 10, x3 <= 1, x4 >= 0.25.
        //    x* = (0.25, 0.5, 1, 0.25): x2, x4 at their lower bounds, x3 at its upper bound,
        //    x1 from the equality (inside its box), x1 - x3 = -0.75 (inactive).
        //    H x* + f = (-2, 1.25, -4, 2); equality multiplier 2 cancels the free x1
        //    component, leaving bound multipliers (0, -3.25, 2, -4): strictly of the sign of
        //    the active side. Positive definite: unique.
        Base {
            name: "2_pd_equality_mixed_bounds",
            data: data(
                &[
                    2.0, 1.0, 0.0, 0.0, //
                    1.0, 2.0, 0.0, 0.0, //
                    0.0, 0.0, 1.0, 0.0, //
                    0.0, 0.0, 0.0, 4.0,
                ],
                &[-3.0, 0.0, -5.0, 1.0],
                &[
                    (&[1.0, 1.0, 1.0, 1.0], 2.0, 2.0),
                    (&[1.0, 0.0, -1.0, 0.0], -INF, 5.0),
                ],
                &[(0.0, 10.0), (0.5, 10.0), (-INF, 1.0), (0.25, INF)],
            ),
            answer: Answer::Optimal {
                x: vec![0.25, 0.5, 1.0, 0.25],
                yb: vec![0.0, -3.25, 2.0, -4.0],
                yr: vec![2.0, 0.0],
            },
        },
        // 3. LP (H = 0): min -x1 - 1.5 x2, x1 + 2 x2 <= 3, 2 x1 + x2 <= 3, x1 + x2 <= 2,
        //    0 <= x1 <= 1, 0 <= x2 <= 10 (a bounded polytope).
        //    x* = (1, 1), a degenerate vertex: all three rows and the bound x1 <= 1 are active
        //    (four active constraints in R^2). -f = (1, 1.5) = (2/3)(1, 2) + (1/6)(2, 1) is
        //    strictly inside the cone of the first two normals, so f'd > 0 for every
        //    direction d != 0 that keeps those two rows: the vertex is the unique optimum.
        Base {
            name: "3_lp_degenerate_vertex",
            data: data(
                &[0.0; 4],
                &[-1.0, -1.5],
                &[
                    (&[1.0, 2.0], -INF, 3.0),
                    (&[2.0, 1.0], -INF, 3.0),
                    (&[1.0, 1.0], -INF, 2.0),
                ],
                &[(0.0, 1.0), (0.0, 10.0)],
            ),
            answer: Answer::Optimal {
                x: vec![1.0, 1.0],
                yb: vec![0.0, 0.0],
                yr: vec![2.0 / 3.0, 1.0 / 6.0, 0.0],
            },
        },
        // 4. Semidefinite H = h h', h = (1, 1, 0) (rank 1 in R^3; zero curvature along
        //    (1, -1, 0) and (0, 0, 1)), f = (-1, -0.5, -1), x2 + x3 <= 1, x1 - x2 >= -4,
        //    0 <= x1 <= 2, 0 <= x2 <= 3, 0 <= x3 <= 2.
        //    x* = (1, 0, 1): H x* + f = (0, 0.5, -1); the row x2 + x3 <= 1 takes multiplier 1,
        //    leaving -1.5 on the lower bound of x2; x1 and the second row are inactive.
        //    Unique: a feasible direction has d2 >= 0, d2 + d3 <= 0, and the objective
        //    changes by exactly 0.5 d2 - d3 + 1/2 (d1 + d2)^2 >= 1.5 d2 + 1/2 (d1 + d2)^2,
        //    zero only for d = 0.
        Base {
            name: "4_semidefinite_rank_one",
            data: data(
                &[
                    1.0, 1.0, 0.0, //
                    1.0, 1.0, 0.0, //
                    0.0, 0.0, 0.0,
                ],
                &[-1.0, -0.5, -1.0],
                &[
                    (&[0.0, 1.0, 1.0], -INF, 1.0),
                    (&[1.0, -1.0, 0.0], -4.0, INF),
                ],
                &[(0.0, 2.0), (0.0, 3.0), (0.0, 2.0)],
            ),
            answer: Answer::Optimal {
                x: vec![1.0, 0.0, 1.0],
                yb: vec![0.0, -1.5, 0.0],
                yr: vec![1.0, 0.0],
            },
        },
        // 5. Infeasible: x1 >= 1, x2 >= 1, x1 + x2 <= 1 (three rows, pairwise consistent),
        //    H = I, f = (1, -1), -5 <= x <= 5. Certificate yr = (-1, -1, 1): A'yr = 0 and
        //    -1 * 1 - 1 * 1 + 1 * 1 = -1 < 0.
        Base {
            name: "5_infeasible_rows",
            data: data(
                &[1.0, 0.0, 0.0, 1.0],
                &[1.0, -1.0],
                &[
                    (&[1.0, 0.0], 1.0, INF),
                    (&[0.0, 1.0], 1.0, INF),
                    (&[1.0, 1.0], -INF, 1.0),
                ],
                &[(-5.0, 5.0), (-5.0, 5.0)],
            ),
            answer: Answer::Infeasible {
                yb: vec![0.0, 0.0],
                yr: vec![-1.0, -1.0, 1.0],
            },
        },
        // 6. Unbounded LP (H = 0): min -x1, x1 - 2 x2 <= 1, x1 + x2 >= 0, x2 >= 0, x1 free.
        //    x0 = (0, 0) is feasible; along d = (2, 1) the first row is constant (parallel),
        //    the second grows (upper side infinite), x2 grows (ub infinite), and f'd = -2 < 0.
        Base {
            name: "6_unbounded_lp",
            data: data(
                &[0.0; 4],
                &[-1.0, 0.0],
                &[(&[1.0, -2.0], -INF, 1.0), (&[1.0, 1.0], 0.0, INF)],
                &[(-INF, INF), (0.0, INF)],
            ),
            answer: Answer::Unbounded {
                x0: vec![0.0, 0.0],
                d: vec![2.0, 1.0],
            },
        },
        // 7. Duplicated equalities: min 1/2 x'x - 6 x3, (1, 2, -1) x = 6 twice (dependent,
        //    consistent), -5 <= x <= 5.
        //    x* = -f + lambda a with a'x* = 6: -6 + 6 lambda = 6, lambda = 2, x* = (2, 4, 4)
        //    (bounds inactive). Multipliers: the two rows share -2 (taken as (-2, 0)).
        //    Strictly convex: unique. The second row must be set aside as redundant, never
        //    reported infeasible.
        Base {
            name: "7_duplicated_equalities",
            data: data(
                &[
                    1.0, 0.0, 0.0, //
                    0.0, 1.0, 0.0, //
                    0.0, 0.0, 1.0,
                ],
                &[0.0, 0.0, -6.0],
                &[(&[1.0, 2.0, -1.0], 6.0, 6.0), (&[1.0, 2.0, -1.0], 6.0, 6.0)],
                &[(-5.0, 5.0), (-5.0, 5.0), (-5.0, 5.0)],
            ),
            answer: Answer::Optimal {
                x: vec![2.0, 4.0, 4.0],
                yb: vec![0.0, 0.0, 0.0],
                yr: vec![-2.0, 0.0],
            },
        },
    ]
}

/// The four ways a problem is scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scaling {
    Objective,
    Variables,
    Rows,
    RowsAlternating,
}

/// Every scaling, in report order.
const SCALINGS: [Scaling; 4] = [
    Scaling::Objective,
    Scaling::Variables,
    Scaling::Rows,
    Scaling::RowsAlternating,
];

impl Scaling {
    /// Its name in reports.
    fn name(self) -> &'static str {
        match self {
            Scaling::Objective => "objective",
            Scaling::Variables => "variables",
            Scaling::Rows => "rows",
            Scaling::RowsAlternating => "rows_alternating",
        }
    }
}

/// The factors of one scaled problem: objective times `c`, `x = u y` (with `u2 = u^2`
/// computed as `10^{2k}` directly), row `i` and its bounds times `s[i]`.
struct Scale {
    c: f64,
    u: f64,
    u2: f64,
    s: Vec<f64>,
}

/// `10^k`, the one power used for the data and for the check.
fn p10(k: i32) -> f64 {
    f64::powi(10.0, k)
}

/// The factors of `scaling` at `k` for a problem with `m` rows.
fn scale_of(scaling: Scaling, k: i32, m: usize) -> Scale {
    let one = Scale {
        c: 1.0,
        u: 1.0,
        u2: 1.0,
        s: vec![1.0; m],
    };
    match scaling {
        Scaling::Objective => Scale { c: p10(k), ..one },
        Scaling::Variables => Scale {
            u: p10(k),
            u2: p10(2 * k),
            ..one
        },
        Scaling::Rows => Scale {
            s: vec![p10(k); m],
            ..one
        },
        Scaling::RowsAlternating => Scale {
            s: (0..m)
                .map(|i| if i % 2 == 0 { p10(k) } else { p10(-k) })
                .collect(),
            ..one
        },
    }
}

/// `v * s` for a finite `v`; an infinite side stays the same infinity (`s > 0`).
fn mul(v: f64, s: f64) -> f64 {
    if v.is_finite() {
        v * s
    } else {
        v
    }
}

/// `v / s` for a finite `v`; an infinite side stays the same infinity (`s > 0`).
fn div(v: f64, s: f64) -> f64 {
    if v.is_finite() {
        v / s
    } else {
        v
    }
}

/// The scaled problem in the variables `y = x / u`: `H_y = c u^2 H`, `f_y = c u f`,
/// `A_y = diag(s) u A`, row bounds `s bl`, `s bu`, simple bounds `lb / u`, `ub / u`.
/// Factors equal to 1 leave the entries bit-identical; zeros stay zero.
fn apply(d: &Data, sc: &Scale) -> Data {
    let cu2 = sc.c * sc.u2;
    let cu = sc.c * sc.u;
    Data {
        n: d.n,
        h: d.h.iter().map(|&v| v * cu2).collect(),
        f: d.f.iter().map(|&v| v * cu).collect(),
        a: d.a
            .iter()
            .zip(&sc.s)
            .map(|(r, &s)| r.iter().map(|&v| v * s * sc.u).collect())
            .collect(),
        bl: d.bl.iter().zip(&sc.s).map(|(&v, &s)| mul(v, s)).collect(),
        bu: d.bu.iter().zip(&sc.s).map(|(&v, &s)| mul(v, s)).collect(),
        lb: d.lb.iter().map(|&v| div(v, sc.u)).collect(),
        ub: d.ub.iter().map(|&v| div(v, sc.u)).collect(),
    }
}

/// The base answer transformed to the scaled problem: `y* = x* / u`, row multipliers
/// `c yr / s`, bound multipliers `c u yb` (the scaled stationarity is `c u` times the base
/// one); Farkas multipliers `yr / s`, `u yb`; a ray and its point `/ u`.
fn scale_answer(ans: &Answer, sc: &Scale) -> Answer {
    let over_u = |v: &[f64]| v.iter().map(|&x| x / sc.u).collect::<Vec<_>>();
    match ans {
        Answer::Optimal { x, yb, yr } => Answer::Optimal {
            x: over_u(x),
            yb: yb.iter().map(|&y| y * sc.c * sc.u).collect(),
            yr: yr.iter().zip(&sc.s).map(|(&y, &s)| y * sc.c / s).collect(),
        },
        Answer::Infeasible { yb, yr } => Answer::Infeasible {
            yb: yb.iter().map(|&y| y * sc.u).collect(),
            yr: yr.iter().zip(&sc.s).map(|(&y, &s)| y / s).collect(),
        },
        Answer::Unbounded { x0, d } => Answer::Unbounded {
            x0: over_u(x0),
            d: over_u(d),
        },
    }
}

/// `|a - b| <= TOL_CERT * scale`.
fn near(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL_CERT * scale
}

/// `(sum_j r_j x_j, sum_j |r_j x_j|)`: a product and the size of its terms.
fn dot_scale(r: &[f64], x: &[f64]) -> (f64, f64) {
    let v = r.iter().zip(x).map(|(a, b)| a * b).sum();
    let s = r.iter().zip(x).map(|(a, b)| (a * b).abs()).sum();
    (v, s)
}

/// Row `j` of `H` (row-major storage).
fn h_row(d: &Data, j: usize) -> &[f64] {
    &d.h[j * d.n..(j + 1) * d.n]
}

/// `x` within every bound and row, relative to the size of each constraint's terms.
fn check_feasible(d: &Data, x: &[f64]) -> Result<(), String> {
    for j in 0..d.n {
        let sc = x[j].abs() + d.lb[j].abs().min(1e300) + d.ub[j].abs().min(1e300);
        if x[j] < d.lb[j] && !near(x[j], d.lb[j], sc) || x[j] > d.ub[j] && !near(x[j], d.ub[j], sc)
        {
            return Err(format!("x[{j}] = {} outside its bounds", x[j]));
        }
    }
    for (i, r) in d.a.iter().enumerate() {
        let (ax, s) = dot_scale(r, x);
        let (lo, hi) = (d.bl[i], d.bu[i]);
        if ax < lo && !near(ax, lo, s + lo.abs()) || ax > hi && !near(ax, hi, s + hi.abs()) {
            return Err(format!("row {i}: A x = {ax} outside [{lo}, {hi}]"));
        }
    }
    Ok(())
}

/// A multiplier `y` of a constraint with value `v` in `[lo, hi]` (terms of size `s`) is
/// complementary: positive only at `hi`, negative only at `lo`.
fn check_sign(what: &str, y: f64, v: f64, lo: f64, hi: f64, s: f64) -> Result<(), String> {
    if y > 0.0 && !near(v, hi, s + hi.abs().min(1e300)) {
        return Err(format!(
            "{what}: multiplier {y} > 0 but {v} below its upper side {hi}"
        ));
    }
    if y < 0.0 && !near(v, lo, s + lo.abs().min(1e300)) {
        return Err(format!(
            "{what}: multiplier {y} < 0 but {v} above its lower side {lo}"
        ));
    }
    Ok(())
}

/// Solver-independent certificate of `ans` on `d` (exact f64 data, relative tolerance
/// [`TOL_CERT`]).
fn certify(d: &Data, ans: &Answer) -> Result<(), String> {
    let n = d.n;
    match ans {
        Answer::Optimal { x, yb, yr } => {
            check_feasible(d, x)?;
            for j in 0..n {
                // Stationarity H x + f + A' yr + yb = 0, relative to its terms.
                let (hx, mut s) = dot_scale(h_row(d, j), x);
                let mut g = hx + d.f[j] + yb[j];
                s += d.f[j].abs() + yb[j].abs();
                for (r, &y) in d.a.iter().zip(yr) {
                    g += r[j] * y;
                    s += (r[j] * y).abs();
                }
                if !near(g, 0.0, s) {
                    return Err(format!("stationarity {j}: residual {g} (terms {s})"));
                }
                check_sign(
                    &format!("bound {j}"),
                    yb[j],
                    x[j],
                    d.lb[j],
                    d.ub[j],
                    x[j].abs(),
                )?;
            }
            for (i, r) in d.a.iter().enumerate() {
                let (ax, s) = dot_scale(r, x);
                check_sign(&format!("row {i}"), yr[i], ax, d.bl[i], d.bu[i], s)?;
            }
            Ok(())
        }
        Answer::Infeasible { yb, yr } => {
            // sigma = sum of y times the side it selects; every such side must be finite.
            let side = |y: f64, lo: f64, hi: f64| -> Result<(f64, f64), String> {
                let b = if y > 0.0 {
                    hi
                } else if y < 0.0 {
                    lo
                } else {
                    return Ok((0.0, 0.0));
                };
                if b.is_finite() {
                    Ok((y * b, (y * b).abs()))
                } else {
                    Err(format!("Farkas multiplier {y} on an infinite side"))
                }
            };
            let (mut sigma, mut size) = (0.0, 0.0);
            for j in 0..n {
                let (v, s) = side(yb[j], d.lb[j], d.ub[j])?;
                sigma += v;
                size += s;
                let mut g = yb[j];
                let mut gs = yb[j].abs();
                for (r, &y) in d.a.iter().zip(yr) {
                    g += r[j] * y;
                    gs += (r[j] * y).abs();
                }
                if !near(g, 0.0, gs) {
                    return Err(format!("Farkas: (A'yr + yb)[{j}] = {g} (terms {gs})"));
                }
            }
            for i in 0..d.a.len() {
                let (v, s) = side(yr[i], d.bl[i], d.bu[i])?;
                sigma += v;
                size += s;
            }
            if !(sigma < -1e-6 * size) {
                return Err(format!(
                    "Farkas: sigma = {sigma} not negative (terms {size})"
                ));
            }
            Ok(())
        }
        Answer::Unbounded { x0, d: ray } => {
            check_feasible(d, x0)?;
            let (fd, fs) = dot_scale(&d.f, ray);
            if !(fd < -1e-6 * fs) {
                return Err(format!("ray: f'd = {fd} not negative"));
            }
            for j in 0..n {
                let (hd, hs) = dot_scale(h_row(d, j), ray);
                if !near(hd, 0.0, hs) {
                    return Err(format!("ray: (H d)[{j}] = {hd} (terms {hs})"));
                }
                if ray[j] > 0.0 && d.ub[j] != INF || ray[j] < 0.0 && d.lb[j] != -INF {
                    return Err(format!("ray: bound {j} blocks d[{j}] = {}", ray[j]));
                }
            }
            for (i, r) in d.a.iter().enumerate() {
                let (ad, s) = dot_scale(r, ray);
                let slope = if near(ad, 0.0, s) { 0.0 } else { ad };
                if slope > 0.0 && d.bu[i] != INF || slope < 0.0 && d.bl[i] != -INF {
                    return Err(format!("ray: row {i} blocks it (a'd = {ad})"));
                }
            }
            Ok(())
        }
    }
}

/// The f32 sweep's range condition: every nonzero finite entry of `d` within
/// `[F32_MIN, F32_MAX]`.
fn in_f32_range(d: &Data) -> bool {
    let all =
        d.h.iter()
            .chain(&d.f)
            .chain(d.a.iter().flatten())
            .chain(&d.bl)
            .chain(&d.bu)
            .chain(&d.lb)
            .chain(&d.ub);
    all.filter(|v| v.is_finite() && **v != 0.0)
        .all(|v| (F32_MIN..=F32_MAX).contains(&v.abs()))
}

/// `d` as a kernel problem in `T` (each entry rounded once for f32; infinities stay).
fn build<T: Real>(d: &Data) -> Box<QpProblem<T, N, M>> {
    let n = d.n;
    let mut p = Box::new(QpProblem::<T, N, M>::new(n, d.a.len()).unwrap());
    for i in 0..n {
        for j in 0..=i {
            p.set_hessian_sym(i, j, T::c(d.h[i * n + j])).unwrap();
        }
        p.linear_mut()[i] = T::c(d.f[i]);
        p.set_var_bounds(i, T::c(d.lb[i]), T::c(d.ub[i])).unwrap();
    }
    for (i, r) in d.a.iter().enumerate() {
        let row: Vec<T> = r.iter().map(|&v| T::c(v)).collect();
        p.set_row(i, &row, T::c(d.bl[i]), T::c(d.bu[i])).unwrap();
    }
    p
}

/// The error of a solution `y` of the problem scaled with `x = u y`, in the original units
/// relative to the size of `x*`: `max_j |y_j - x*_j / u| * u / (1 + |x*|_inf)` (`y* = x* / u`
/// computed exactly as the bounds are). Infinite when `y` is not finite.
fn solution_error(y: &[f64], xstar: &[f64], u: f64) -> f64 {
    let size = 1.0 + xstar.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut err = 0.0_f64;
    for (&yj, &xj) in y.iter().zip(xstar) {
        if !yj.is_finite() {
            return INF;
        }
        err = err.max((yj - xj / u).abs() * u / size);
    }
    err
}

/// One solve of the sweep and how it compares with the answer.
#[derive(Clone, Debug)]
struct Outcome {
    problem: &'static str,
    scaling: &'static str,
    k: i32,
    mode: &'static str,
    status: Status,
    /// The solution error ([`solution_error`]) when the status is `Optimal`.
    err: Option<f64>,
    ok: bool,
}

impl Outcome {
    /// A short label of what happened (`ok`, the wrong status, or `wrong_x`).
    fn label(&self) -> String {
        if self.ok {
            "ok".into()
        } else if self.err.is_some() {
            "wrong_x".into()
        } else {
            self.status.to_string()
        }
    }
}

/// One scaled problem of the sweep: the base, the scaling, `k` and the variable factor `u`.
struct Case<'a> {
    base: &'a Base,
    scaling: Scaling,
    k: i32,
    u: f64,
}

/// Compares one solve (`mode` is `cold` or `warm`) of `case` with the expected status and,
/// for an optimum, `x*` scaled by `1 / u`.
fn judge<T: Real>(
    case: &Case,
    mode: &'static str,
    solver: &QpSolver<T, N, M>,
    status: Status,
    tol: f64,
) -> Outcome {
    let Case {
        base,
        scaling,
        k,
        u,
    } = *case;
    let want = base.answer.status();
    let err = match (&base.answer, status) {
        (Answer::Optimal { x, .. }, Status::Optimal) => {
            let y: Vec<f64> = solver.solution().iter().map(|v| v.to_f64()).collect();
            Some(solution_error(&y, x, u))
        }
        _ => None,
    };
    let ok = status == want && err.is_none_or(|e| e <= tol);
    Outcome {
        problem: base.name,
        scaling: scaling.name(),
        k,
        mode,
        status,
        err,
        ok,
    }
}

/// The `k` of the sweep for `T`: all of `K_MIN..=K_MAX` in f64, those with the scaled data
/// in [`in_f32_range`] in f32.
fn sweep_ks<T: Real>(base: &Base, scaling: Scaling) -> Vec<i32> {
    (K_MIN..=K_MAX)
        .filter(|&k| {
            !T::SINGLE || in_f32_range(&apply(&base.data, &scale_of(scaling, k, base.data.a.len())))
        })
        .collect()
}

/// Every base problem under every scaling at every `k` of [`sweep_ks`], cold and warm.
fn sweep<T: Real>(tol: f64) -> Vec<Outcome> {
    let s = Settings::<T>::default();
    let mut out = Vec::new();
    for base in bases() {
        let m = base.data.a.len();
        for scaling in SCALINGS {
            let mut cold = Box::new(QpSolver::<T, N, M>::new());
            let mut warm = Box::new(QpSolver::<T, N, M>::new());
            // The first warm solve follows the base problem.
            warm.solve(&build::<T>(&base.data), &s);
            for k in sweep_ks::<T>(&base, scaling) {
                let sc = scale_of(scaling, k, m);
                let p = build::<T>(&apply(&base.data, &sc));
                let case = Case {
                    base: &base,
                    scaling,
                    k,
                    u: sc.u,
                };
                let info = cold.solve(&p, &s);
                out.push(judge(&case, "cold", &cold, info.status, tol));
                let info = warm.solve_warm(&p, &s);
                out.push(judge(&case, "warm", &warm, info.status, tol));
            }
        }
    }
    out
}

/// `a..b` or `a` for a range of `k`.
fn k_range(a: i32, b: i32) -> String {
    if a == b {
        format!("{a}")
    } else {
        format!("{a}..{b}")
    }
}

/// Prints, per (problem, scaling, mode), the runs of consecutive `k` that fail with the same
/// label (and the largest error of a `wrong_x` run); then asserts that nothing failed,
/// listing the first [`LIST`] failures.
fn report(precision: &str, tol: f64, out: &[Outcome]) {
    let failed: Vec<&Outcome> = out.iter().filter(|o| !o.ok).collect();
    println!(
        "qp_scaling {precision}: {} of {} solves fail (tolerance {tol:e})",
        failed.len(),
        out.len()
    );
    let mut i = 0;
    while i < out.len() {
        let o = &out[i];
        // The outcomes of one group, in sweep order (every k is pushed cold then warm).
        let group: Vec<&Outcome> = out[i..]
            .iter()
            .take_while(|g| g.problem == o.problem && g.scaling == o.scaling)
            .collect();
        for mode in ["cold", "warm"] {
            let runs: Vec<&Outcome> = group.iter().copied().filter(|g| g.mode == mode).collect();
            let (ks_min, ks_max) = (runs[0].k, runs[runs.len() - 1].k);
            let mut parts = Vec::new();
            let mut r = 0;
            while r < runs.len() {
                let label = runs[r].label();
                let mut e = r;
                let mut worst = runs[r].err.unwrap_or(0.0);
                while e + 1 < runs.len() && runs[e + 1].label() == label {
                    e += 1;
                    worst = worst.max(runs[e].err.unwrap_or(0.0));
                }
                if label != "ok" {
                    let extra = if label == "wrong_x" {
                        format!(" (err up to {worst:.1e})")
                    } else {
                        String::new()
                    };
                    parts.push(format!(
                        "k={}: {label}{extra}",
                        k_range(runs[r].k, runs[e].k)
                    ));
                }
                r = e + 1;
            }
            if !parts.is_empty() {
                println!(
                    "  {:<28} {:<17} {mode} (k {}): {}",
                    o.problem,
                    o.scaling,
                    k_range(ks_min, ks_max),
                    parts.join("; ")
                );
            }
        }
        i += group.len();
    }
    if !failed.is_empty() {
        let list: Vec<String> = failed
            .iter()
            .take(LIST)
            .map(|o| {
                let err = o.err.map_or(String::from("-"), |e| format!("{e:.2e}"));
                format!(
                    "({}, {}, k={}, {}, status {}, err {err})",
                    o.problem, o.scaling, o.k, o.mode, o.status
                )
            })
            .collect();
        panic!(
            "{precision}: {} of {} scaled solves differ from the base answer (tolerance \
             {tol:e}); the first {}:\n  {}",
            failed.len(),
            out.len(),
            list.len(),
            list.join("\n  ")
        );
    }
}

/// The test's own data: each closed-form answer is certified on its base problem, and the
/// transformed answer on every scaled problem (so the scalings and the expected scaled
/// solutions are right independently of the solver). Also pins the f32 sweep's `k` ranges
/// as non-empty and containing `k = 0`.
#[test]
fn closed_forms_hold_at_every_scale() {
    let mut bad = Vec::new();
    for base in bases() {
        if let Err(e) = certify(&base.data, &base.answer) {
            bad.push(format!("{} (base): {e}", base.name));
        }
        for scaling in SCALINGS {
            for k in K_MIN..=K_MAX {
                let sc = scale_of(scaling, k, base.data.a.len());
                if let Err(e) = certify(&apply(&base.data, &sc), &scale_answer(&base.answer, &sc)) {
                    bad.push(format!("{} {} k={k}: {e}", base.name, scaling.name()));
                }
            }
            let ks = sweep_ks::<f32>(&base, scaling);
            if !ks.contains(&0) {
                bad.push(format!(
                    "{} {}: f32 range misses k = 0",
                    base.name,
                    scaling.name()
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "closed forms wrong:\n  {}",
        bad.join("\n  ")
    );
}

/// Each base problem (`k = 0`), cold, against its closed form, in `T` with tolerance `tol`.
fn base_problems<T: Real>(tol: f64) {
    let s = Settings::<T>::default();
    let mut solver = Box::new(QpSolver::<T, N, M>::new());
    let mut out = Vec::new();
    for base in bases() {
        let info = solver.solve(&build::<T>(&base.data), &s);
        let case = Case {
            base: &base,
            scaling: Scaling::Objective,
            k: 0,
            u: 1.0,
        };
        let o = judge(&case, "cold", &solver, info.status, tol);
        println!(
            "{} {}: {} (err {:?})",
            T::name(),
            base.name,
            o.status,
            o.err
        );
        out.push(o);
    }
    let failed: Vec<String> = out
        .iter()
        .filter(|o| !o.ok)
        .map(|o| format!("{}: status {}, err {:?}", o.problem, o.status, o.err))
        .collect();
    assert!(
        failed.is_empty(),
        "{} base problems differ from their closed forms:\n  {}",
        T::name(),
        failed.join("\n  ")
    );
}

/// f64, `k = 0`: every base problem gives its closed-form status and `x*`.
#[test]
fn base_problems_match_closed_form_f64() {
    base_problems::<f64>(TOL_F64);
}

/// f32, `k = 0`: every base problem gives its closed-form status and `x*`.
#[test]
fn base_problems_match_closed_form_f32() {
    base_problems::<f32>(TOL_F32);
}

/// f64: every problem, scaling and `k = -20..=20`, cold and warm, gives the base status and
/// the scaled `x*`.
#[test]
fn scaled_problems_keep_status_and_solution_f64() {
    report("f64", TOL_F64, &sweep::<f64>(TOL_F64));
}

/// f32: the same over the `k` whose scaled data stay within `[1e-15, 1e15]`.
#[test]
fn scaled_problems_keep_status_and_solution_f32() {
    report("f32", TOL_F32, &sweep::<f32>(TOL_F32));
}
