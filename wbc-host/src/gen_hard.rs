//! Seeded generators of the hard QP classes of issue 10 ("the solver tells the truth on hard
//! problems"), each problem with what is known about its answer.
//!
//! Every problem is a pure function of its seed (a [`SmallRng`] seeded with
//! [`SeedableRng::seed_from_u64`], plain `f64` arithmetic), with `n <= 20` variables and
//! `m <= 40` rows, so it fits a `QpSolver<_, 24, 48>`. [`HardClass::problems`] lists a class in
//! a fixed order (the order in which the tests warm-start one problem from the one before).
//! One family outside the classes is larger: [`large_degenerate_family`] (issue 11's
//! degenerate problems with `~100` variables and `~2 n` rows).
//!
//! | class | what it builds | what is known about the answer |
//! |---|---|---|
//! | [`HardClass::NearDependent`] | `three_rows`: equalities `a1`, `a2 = a1 + 1e-8 p`, `a3` and a box; `cluster`: `2..=10` equalities `A = C B + delta E` of numerical rank `r < k` (`delta` in `[1e-12, 1e-8]`), `n = 4..=20`; both with right-hand sides `b = A x*` (so `x*` satisfies them to rounding, ~`1e-16`) and `H` positive definite | optimal; `x*` and the objective, built backwards from a KKT point with `O(1)` multipliers, so `x*` is also the answer when a solver treats the near-dependent rows as dependent |
//! | [`HardClass::Inconsistent`] | the same systems, every variable boxed, one right-hand side moved by `1e-3..1e-1` of the row's scale (`three_rows`: `b2`; `cluster`: along a vector `u` with `C'u = 0`) | infeasible: `u'A x = u'b` is impossible on the box, with a margin of at least `1e3` (certified by the generator) |
//! | [`HardClass::ObjectiveScaling`] | a well-posed box QP (base 0: `min 1/2 x'x - x1 - x2`, `x1 + x2 <= 2/3`, `0 <= x <= 1`, `x* = (1/3, 1/3)`; bases 1..7 random, built backwards) with `H` and `f` multiplied by `10^k`, `k = -20..=20` | optimal; the same `x*` for every `k`, objective `10^k q*` |
//! | [`HardClass::Scaling`] | a known-solution QP with variables scaled `x = D y` (`D = 10^e`, `e` in `-3..=3`), rows scaled by `10^s` (`s` in `-6..=6`), or both | optimal; `y* = D^-1 x*` (compared in the units of `x`), the objective unchanged |
//! | [`HardClass::Lp`] | `H = 0`: Klee-Minty cubes `n = 10..=18` (the `5^n` form and the `eps` form, variables and rows permuted, rows scaled by powers of two); random LPs with a degenerate optimal vertex (`n` independent active constraints with non-zero multipliers plus `1..=10` active ones with zero multiplier); unbounded LPs (a ray `d` that every constraint allows, `c'd < 0`); vertex LPs whose solution lies at `|x| = 2e12..1e14` (bounds there) | `5^n` cube: `x* = 5^n e_n`, objective `-5^n`; `eps` cube: objective `-1` at `x* = e_n` (unique, but its multipliers shrink like `eps^(n-j)`, so `x` is not judged); degenerate and far vertices: `x*` unique (the multipliers are non-zero on `n` independent constraints) and the objective; the rays: unbounded |
//! | [`HardClass::IllConditioned`] | positive definite `H`: diagonal with entries `1e6` and `1e-6` (and between, `n <= 20`), no constraints; `H = 1e-12 M` (`cond M <= 10`) with every variable boxed at `|x| <= 1e2..1e6`; `cond(H) = 1e6..1e12` with random constraints | optimal; `x* = -H^-1 f` (diagonal, exact to rounding), or built backwards from a KKT point |
//! | [`HardClass::Semidefinite`] | `H` with eigenvalue `1e-8` along one or two directions and a box; `H = h h'` (rank 1) with one equality; `H = J'J` of rank `1..n-1` with a box | optimal (every problem has a KKT point, built backwards, so the objective is bounded below); the objective; `x*` only for the weak-curvature kind, where `H` is still positive definite |
//!
//! Problems whose answer needs a positive definite `H` or exact data report it in [`Known`]:
//! [`Known::x`] is `Some` only when the solution is unique, [`Known::kappa`] bounds how much
//! the data's rounding moves it, and [`Known::f32`] says whether the problem keeps its answer
//! when its data are rounded to `f32` (see [`HardClass`] for which kinds do not, and why).
//!
//! All problems use the [`DenseQp`] conventions: row-major `H` and `A`, unbounded sides as
//! `-inf` / `+inf`, an equality row as `bl == bu`.

use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

use crate::dense::DenseQp;
use crate::gen::{dot, log_uniform, mat_vec, norm, normal, random_orthogonal, uniform};

const INF: f64 = f64::INFINITY;

/// What a correct solver answers on a problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expected {
    /// A minimiser exists.
    Optimal,
    /// The constraints have no common point.
    Infeasible,
    /// The constraints have common points, and the objective is unbounded below on them.
    Unbounded,
}

impl Expected {
    /// The exchange format's word: `optimal`, `infeasible`, `unbounded`.
    pub fn name(&self) -> &'static str {
        match self {
            Expected::Optimal => "optimal",
            Expected::Infeasible => "infeasible",
            Expected::Unbounded => "unbounded",
        }
    }
}

/// What is known about the answer of one generated problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Known {
    /// The status a correct solver reports.
    pub expected: Expected,
    /// The optimal objective `1/2 x*'Hx* + f'x*`, evaluated on the problem's own (rounded)
    /// data; `Some` exactly when `expected` is [`Expected::Optimal`].
    pub objective: Option<f64>,
    /// The minimiser, when it is unique (`H` positive definite, or an LP vertex with non-zero
    /// multipliers on `n` independent constraints).
    pub x: Option<Vec<f64>>,
    /// A point the generator built the problem around: the minimiser `x*` (also when it is not
    /// unique) for optimal problems, the feasible start of the ray for unbounded ones, the
    /// point the consistent system was built through for infeasible ones. `objective` is
    /// evaluated here.
    pub point: Vec<f64>,
    /// The natural unit of each variable (length `n`): `1` except for
    /// [`HardClass::Scaling`], whose variables are `y = D^-1 x`, so `unit = diag(D)` and
    /// `unit[j] * y[j]` is in the units of the unscaled problem, where the error of `x` is
    /// measured.
    pub unit: Vec<f64>,
    /// An upper estimate of the condition number of `x*` with respect to relative
    /// perturbations of the data (`cond(H)` for the problems built from a KKT point, `1` for a
    /// diagonal `H` or exact LP data): rounding the data moves `x*` by about `kappa * u`
    /// relative, `u` the unit roundoff. Meaningful only when `x` is `Some`.
    pub kappa: f64,
    /// Whether the problem keeps its answer when its data are rounded to `f32` (within the
    /// `f32` solver's input range and tolerances); see [`HardClass`].
    pub f32: bool,
}

/// A generated problem and what is known about its answer.
#[derive(Clone, Debug, PartialEq)]
pub struct HardQp {
    /// The problem; its `name` says class, kind, seed and size.
    pub qp: DenseQp,
    /// What a correct answer is.
    pub known: Known,
}

/// The seven classes of issue 10. [`HardClass::problems`] builds one.
///
/// Which kinds are meaningful in `f32` ([`Known::f32`]) and why not the others:
///
/// * `NearDependent`, `Inconsistent`: yes. The `1e-8` perturbation is below `f32`'s
///   resolution, so in `f32` the near-dependent rows become duplicates (to rounding) with
///   consistent right-hand sides, or with right-hand sides that differ by `1e-3` or more,
///   ten times the `f32` kernel's redundancy tolerance.
/// * `ObjectiveScaling`: where every entry of `H` and `f` is at most `1e15` (the `f32`
///   kernel's `max_abs_input`, chosen so that squares stay below `f32::MAX`), i.e. up to
///   `k = 13`; the larger `k` are refused as out of range by design.
/// * `Scaling`: no. `x = D y` with `D = 10^+-3` puts components of size `1e-3` next to `1e3`,
///   and the `f32` tolerances (`primal_tol = 1e-5` of a row's side and value, which the
///   large components dominate) are then as large as the small components, so an `f32`
///   answer cannot be held to the `1e-3` of the other classes.
/// * `Lp`: yes (the data are integers, powers of two or `O(1)` multiples of `1e14`, within
///   `f32`'s range; rounding moves the vertex by `u32` relative), except the `5^n` Klee-Minty
///   cubes with `n >= 12`: their right-hand sides run from `5` to `5^n`, a range `5^(n-1)`
///   beyond `1 / u32 ~ 1.7e7` from `n = 12` on, so at the iterates of size `5^n` the small
///   rows are below the resolution of `f32` (`u32 5^n > 5`) and the KKT conditions, checked
///   relative to the largest term, cannot tell the vertices apart.
/// * `IllConditioned`: no. With `cond(H)` up to `1e12`, far above `1 / u32 ~ 1.7e7`, the
///   `f32`-rounded data do not determine `x*` to any digit; and in the `H = 1e-12 M` kind the
///   interior components are fixed by gradients of `1e-12 |x|` against an `f` of `O(1)`, so a
///   point whose gradient is right to `f32` precision (`u32 |f|`) may be off by `6e-8 / 1e-12`
///   in them.
/// * `Semidefinite`: only the rank-deficient `J'J` kind with every variable boxed. The
///   `1e-8` curvature of the weak kind is below the `f32` rounding of `O(1)` entries, and
///   the rank-1 kind has no box, so its `f32`-rounded `H` (indefinite by about `u32 |H|`)
///   makes the rounded problem unbounded along the feasible null directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HardClass {
    /// 1: near-dependent, consistent equalities (300 problems).
    NearDependent,
    /// 2: near-dependent equalities with inconsistent right-hand sides (300 problems).
    Inconsistent,
    /// 3: one box QP with `H` and `f` scaled by `10^k`, `k = -20..=20` (328 problems).
    ObjectiveScaling,
    /// 4: variable scaling `10^+-3` and row scaling `10^+-6` (300 problems).
    Scaling,
    /// 5: linear programs: Klee-Minty, degenerate vertices, unbounded, far solutions (450).
    Lp,
    /// 6: ill-conditioned positive definite `H` (300 problems).
    IllConditioned,
    /// 7: positive semidefinite `H`, bounded problems (300 problems).
    Semidefinite,
}

impl HardClass {
    /// Every class, in the order.
    pub const ALL: [HardClass; 7] = [
        HardClass::NearDependent,
        HardClass::Inconsistent,
        HardClass::ObjectiveScaling,
        HardClass::Scaling,
        HardClass::Lp,
        HardClass::IllConditioned,
        HardClass::Semidefinite,
    ];

    /// A short name, also the file stem of the class's `.jsonl` (`near_dependent`, ...).
    pub fn name(self) -> &'static str {
        match self {
            HardClass::NearDependent => "near_dependent",
            HardClass::Inconsistent => "inconsistent",
            HardClass::ObjectiveScaling => "objective_scaling",
            HardClass::Scaling => "scaling",
            HardClass::Lp => "lp",
            HardClass::IllConditioned => "ill_conditioned",
            HardClass::Semidefinite => "semidefinite",
        }
    }

    /// The class named `name` ([`HardClass::name`]), if any.
    pub fn from_name(name: &str) -> Option<HardClass> {
        HardClass::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Every problem of the class, in a fixed order (deterministic).
    pub fn problems(self) -> Vec<HardQp> {
        match self {
            HardClass::NearDependent => (0..150)
                .map(near_three)
                .chain((0..150).map(near_cluster))
                .collect(),
            HardClass::Inconsistent => (0..150)
                .map(inconsistent_three)
                .chain((0..150).map(inconsistent_cluster))
                .collect(),
            HardClass::ObjectiveScaling => (0..8)
                .flat_map(|base| (-20..=20).map(move |k| objective_scaled(base, k)))
                .collect(),
            HardClass::Scaling => (0..100)
                .flat_map(|seed| (0..3).map(move |v| scaled(seed, v)))
                .collect(),
            HardClass::Lp => {
                let mut v: Vec<HardQp> = Vec::new();
                for n in 10..=18 {
                    for form in 0..2 {
                        v.extend((0..10).map(|s| klee_minty(n, form, s)));
                    }
                }
                v.extend((0..150).map(degenerate_lp));
                v.extend((0..60).map(unbounded_lp));
                v.extend((0..60).map(far_lp));
                v
            }
            HardClass::IllConditioned => (0..100)
                .map(diagonal)
                .chain((0..100).map(tiny_h))
                .chain((0..100).map(high_cond))
                .collect(),
            HardClass::Semidefinite => (0..100)
                .map(weak_curvature)
                .chain((0..100).map(rank_one))
                .chain((0..100).map(rank_deficient))
                .collect(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Building a QP backwards from a KKT point.
// ---------------------------------------------------------------------------------------------

/// One general row under construction: normal, `bl`, `bu`, multiplier at `x*`.
type Row = (Vec<f64>, f64, f64, f64);

/// A QP under construction around a chosen point `x`, with chosen multipliers; [`Build::finish`]
/// sets `f = -(H x + A'y_rows + y_bounds)`, so `x` is a KKT point (the kernel's sign
/// convention: positive multiplier at an active upper side, negative at a lower side).
struct Build {
    n: usize,
    h: Vec<f64>,
    x: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    yb: Vec<f64>,
    rows: Vec<Row>,
}

impl Build {
    fn new(h: Vec<f64>, x: Vec<f64>) -> Self {
        let n = x.len();
        Self {
            n,
            h,
            x,
            lb: vec![-INF; n],
            ub: vec![INF; n],
            yb: vec![0.0; n],
            rows: Vec::new(),
        }
    }

    /// `a'x = a'x*`, multiplier `y`.
    fn equality(&mut self, a: Vec<f64>, y: f64) {
        let v = dot(&a, &self.x);
        self.rows.push((a, v, v, y));
    }

    /// A row active at its upper (`upper`) or lower side, multiplier magnitude `mag`; the other
    /// side `slack * ||a||` away, or infinite.
    fn active_row(&mut self, a: Vec<f64>, upper: bool, mag: f64, slack: Option<f64>) {
        let v = dot(&a, &self.x);
        let na = norm(&a);
        if upper {
            let lo = slack.map_or(-INF, |s| v - s * na);
            self.rows.push((a, lo, v, mag));
        } else {
            let hi = slack.map_or(INF, |s| v + s * na);
            self.rows.push((a, v, hi, -mag));
        }
    }

    /// A row with slack `(0.05 + 0.5 s) ||a||`, `s` in `[0.1, 2]`, on each side (each side
    /// infinite with probability 0.3, not both).
    fn inactive_row(&mut self, rng: &mut SmallRng, a: Vec<f64>) {
        let v = dot(&a, &self.x);
        let na = norm(&a);
        let lo_inf = rng.random_bool(0.3);
        let hi_inf = !lo_inf && rng.random_bool(0.3);
        let lo = if lo_inf {
            -INF
        } else {
            v - (0.05 + 0.5 * uniform(rng, 0.1, 2.0)) * na
        };
        let hi = if hi_inf {
            INF
        } else {
            v + (0.05 + 0.5 * uniform(rng, 0.1, 2.0)) * na
        };
        self.rows.push((a, lo, hi, 0.0));
    }

    /// Variable `j` at its upper (`upper`) or lower bound, multiplier magnitude `mag`, the other
    /// bound `slack` away (or infinite).
    fn active_bound(&mut self, j: usize, upper: bool, mag: f64, slack: Option<f64>) {
        let v = self.x[j];
        if upper {
            self.ub[j] = v;
            self.lb[j] = slack.map_or(-INF, |s| v - s);
            self.yb[j] = mag;
        } else {
            self.lb[j] = v;
            self.ub[j] = slack.map_or(INF, |s| v + s);
            self.yb[j] = -mag;
        }
    }

    /// Bounds `x_j - lo .. x_j + hi` (either infinite when `None`), multiplier zero.
    fn boxed(&mut self, j: usize, lo: Option<f64>, hi: Option<f64>) {
        let v = self.x[j];
        self.lb[j] = lo.map_or(-INF, |s| v - s);
        self.ub[j] = hi.map_or(INF, |s| v + s);
        self.yb[j] = 0.0;
    }

    /// The QP (rows shuffled) and the objective at `x`.
    /// The rest of a near-dependent problem (class 1) after its equalities: `nb` variables,
    /// in random order, at an active bound, the others boxed around `x`, up to `n / 2`
    /// inactive rows; then the problem named `name`, optimal with the unique `x`.
    fn near_dependent_rest(
        mut self,
        rng: &mut SmallRng,
        nb: usize,
        name: String,
        cond: f64,
    ) -> HardQp {
        let n = self.x.len();
        let mut perm: Vec<usize> = (0..n).collect();
        perm.shuffle(rng);
        for (k, &j) in perm.iter().enumerate() {
            if k < nb {
                let (upper, m) = (rng.random_bool(0.5), mag(rng));
                self.active_bound(j, upper, m, Some(uniform(rng, 0.1, 2.0)));
            } else {
                let (lo, hi) = (uniform(rng, 0.1, 2.0), uniform(rng, 0.1, 2.0));
                self.boxed(j, Some(lo), Some(hi));
            }
        }
        for _ in 0..rng.random_range(0..=n / 2) {
            let a = gaussian(rng, n);
            self.inactive_row(rng, a);
        }
        self.optimal_problem(rng, name, cond, true)
    }

    /// [`Build::finish`] as an optimal problem whose `x` is the unique solution, with
    /// sensitivity `kappa` and the f32 flag.
    fn optimal_problem(self, rng: &mut SmallRng, name: String, kappa: f64, f32: bool) -> HardQp {
        let x = self.x.clone();
        let (qp, q) = self.finish(rng, name);
        HardQp {
            qp,
            known: optimal(x, q, true, kappa, f32),
        }
    }

    fn finish(mut self, rng: &mut SmallRng, name: String) -> (DenseQp, f64) {
        self.rows.shuffle(rng);
        let (n, m) = (self.n, self.rows.len());
        let mut a = Vec::with_capacity(m * n);
        let (mut bl, mut bu, mut y) = (Vec::new(), Vec::new(), Vec::new());
        for (r, l, u, yi) in &self.rows {
            a.extend_from_slice(r);
            bl.push(*l);
            bu.push(*u);
            y.push(*yi);
        }
        let hx = mat_vec(&self.h, n, n, &self.x);
        let f: Vec<f64> = (0..n)
            .map(|j| {
                let aty: f64 = (0..m).map(|i| a[i * n + j] * y[i]).sum();
                -(hx[j] + aty + self.yb[j])
            })
            .collect();
        let qp = DenseQp {
            name: Some(name),
            n,
            h: self.h,
            f,
            m,
            a,
            bl,
            bu,
            lb: self.lb,
            ub: self.ub,
        };
        let q = qp.objective(&self.x);
        (qp, q)
    }
}

/// A random sign.
fn sign(rng: &mut SmallRng) -> f64 {
    if rng.random_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

/// Multiplier magnitude of a strictly active constraint: log-uniform in `[0.1, 10]`.
fn mag(rng: &mut SmallRng) -> f64 {
    log_uniform(rng, 0.1, 10.0)
}

/// A Gaussian vector.
fn gaussian(rng: &mut SmallRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| normal(rng)).collect()
}

/// `U diag(s) U'` for a random orthogonal `U`, exactly symmetric.
fn with_spectrum(rng: &mut SmallRng, s: &[f64]) -> Vec<f64> {
    let n = s.len();
    let u = random_orthogonal(rng, n);
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let v: f64 = (0..n).map(|k| u[i * n + k] * s[k] * u[j * n + k]).sum();
            h[i * n + j] = v;
            h[j * n + i] = v;
        }
    }
    h
}

/// A positive definite `H` with eigenvalues log-spaced at random in `[lo, lo * cond]`, both
/// ends included when `n >= 2`: `cond(H) = cond`.
fn spd(rng: &mut SmallRng, n: usize, lo: f64, cond: f64) -> Vec<f64> {
    let s: Vec<f64> = (0..n)
        .map(|k| {
            let t = match k {
                0 => 0.0,
                1 => 1.0,
                _ => uniform(rng, 0.0, 1.0),
            };
            if n == 1 {
                lo
            } else {
                lo * cond.powf(t)
            }
        })
        .collect();
    with_spectrum(rng, &s)
}

/// `k` row normals that are linearly independent of each other and of the unit normals of
/// `bound_vars` (`k <= n - bound_vars.len()`), well conditioned: rows of a random orthogonal
/// matrix on the other variables, scaled by `[0.5, 2]`, plus `0.5 x` Gaussian entries on
/// `bound_vars`.
fn independent_normals(
    rng: &mut SmallRng,
    n: usize,
    bound_vars: &[usize],
    k: usize,
) -> Vec<Vec<f64>> {
    let free: Vec<usize> = (0..n).filter(|j| !bound_vars.contains(j)).collect();
    assert!(k <= free.len(), "independent_normals: {k} rows do not fit");
    let nf = free.len();
    let q = random_orthogonal(rng, nf);
    (0..k)
        .map(|r| {
            let scale = uniform(rng, 0.5, 2.0);
            let mut a = vec![0.0; n];
            for (c, &j) in free.iter().enumerate() {
                a[j] = scale * q[r * nf + c];
            }
            for &j in bound_vars {
                a[j] = 0.5 * normal(rng);
            }
            a
        })
        .collect()
}

/// A random active set around `b.x`: `active <= n` independent strictly active constraints
/// (equalities, bounds at either side, rows at either side, chosen at random), `inactive`
/// rows with slack, and every variable without an active bound boxed with slack `[0.1, 2]`
/// (when `box_all`, else with probability 0.5, each side then infinite with probability 0.2).
fn random_active_set(
    rng: &mut SmallRng,
    b: &mut Build,
    active: usize,
    inactive: usize,
    box_all: bool,
) {
    let n = b.n;
    assert!(active <= n);
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(rng);
    let nb = rng.random_range(0..=active);
    let bound_vars: Vec<usize> = perm[..nb].to_vec();
    for &j in &bound_vars {
        let upper = rng.random_bool(0.5);
        let m = mag(rng);
        let slack = Some(uniform(rng, 0.1, 2.0));
        b.active_bound(j, upper, m, slack);
    }
    for &j in &perm[nb..] {
        if box_all || rng.random_bool(0.5) {
            let side = |rng: &mut SmallRng| {
                if !box_all && rng.random_bool(0.2) {
                    None
                } else {
                    Some(uniform(rng, 0.1, 2.0))
                }
            };
            let (lo, hi) = (side(rng), side(rng));
            b.boxed(j, lo, hi);
        }
    }
    for a in independent_normals(rng, n, &bound_vars, active - nb) {
        match rng.random_range(0..3) {
            0 => {
                let y = sign(rng) * mag(rng);
                b.equality(a, y);
            }
            k => {
                let m = mag(rng);
                let slack = rng.random_bool(0.6).then(|| uniform(rng, 0.1, 2.0));
                b.active_row(a, k == 1, m, slack);
            }
        }
    }
    for _ in 0..inactive {
        let a = gaussian(rng, n);
        b.inactive_row(rng, a);
    }
}

/// A known optimal answer.
fn optimal(x: Vec<f64>, objective: f64, unique: bool, kappa: f64, f32: bool) -> Known {
    let n = x.len();
    Known {
        expected: Expected::Optimal,
        objective: Some(objective),
        x: unique.then(|| x.clone()),
        point: x,
        unit: vec![1.0; n],
        kappa,
        f32,
    }
}

/// Solves the small SPD system `G z = w` (`r x r`, row-major) by Cholesky.
fn spd_solve(g: &[f64], w: &[f64]) -> Vec<f64> {
    let r = w.len();
    let mut l = vec![0.0; r * r];
    for i in 0..r {
        for j in 0..=i {
            let s: f64 = g[i * r + j] - (0..j).map(|k| l[i * r + k] * l[j * r + k]).sum::<f64>();
            if i == j {
                assert!(s > 0.0, "spd_solve: not positive definite");
                l[i * r + i] = s.sqrt();
            } else {
                l[i * r + j] = s / l[j * r + j];
            }
        }
    }
    let mut z = w.to_vec();
    for i in 0..r {
        let s: f64 = (0..i).map(|k| l[i * r + k] * z[k]).sum();
        z[i] = (z[i] - s) / l[i * r + i];
    }
    for i in (0..r).rev() {
        let s: f64 = (i + 1..r).map(|k| l[k * r + i] * z[k]).sum();
        z[i] = (z[i] - s) / l[i * r + i];
    }
    z
}

// ---------------------------------------------------------------------------------------------
// 1 and 2: near-dependent equalities.
// ---------------------------------------------------------------------------------------------

/// The perturbation between the two near-dependent rows of `three_rows`.
pub const NEAR_DEPENDENT_DELTA: f64 = 1e-8;

/// `three_rows` data: `(H, x*, [a1, a2, a3])` with `a2 = a1 + 1e-8 p`, `||p|| = 1`; `H` with
/// eigenvalues in `[1, cond]`, `cond` log-uniform in `[1, 100]`.
fn three_rows_data(rng: &mut SmallRng, n: usize) -> (Vec<f64>, f64, Vec<f64>, [Vec<f64>; 3]) {
    let cond = log_uniform(rng, 1.0, 100.0);
    let h = spd(rng, n, 1.0, cond);
    let x: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    let a1 = gaussian(rng, n);
    let mut p = gaussian(rng, n);
    let np = norm(&p);
    p.iter_mut().for_each(|v| *v /= np);
    let a2: Vec<f64> = a1
        .iter()
        .zip(&p)
        .map(|(a, q)| a + NEAR_DEPENDENT_DELTA * q)
        .collect();
    let a3 = gaussian(rng, n);
    (h, cond, x, [a1, a2, a3])
}

/// Class 1, `three_rows`: `n = 3..=20`, three equalities (two nearly dependent) with
/// multipliers of either sign and magnitude `[0.1, 10]`, up to three active bounds, the other
/// variables boxed, up to `n / 2` inactive rows.
fn near_three(seed: u64) -> HardQp {
    let n = 3 + (seed % 18) as usize;
    let mut rng = SmallRng::seed_from_u64(0x1000 + seed);
    let (h, cond, x, [a1, a2, a3]) = three_rows_data(&mut rng, n);
    let mut b = Build::new(h, x);
    for a in [a1, a2, a3] {
        let y = sign(&mut rng) * mag(&mut rng);
        b.equality(a, y);
    }
    let nb = rng.random_range(0..=3.min(n - 3));
    b.near_dependent_rest(
        &mut rng,
        nb,
        format!("near_dependent/three_rows(seed={seed}, n={n})"),
        cond,
    )
}

/// `cluster` data: `k` rows `A = C B + delta E` (`B` `r x n`, `C` `k x r` Gaussian, `E` unit
/// Gaussian rows, `r < k`), returned with `C`.
struct Cluster {
    k: usize,
    r: usize,
    a: Vec<Vec<f64>>,
    c: Vec<f64>,
}

fn cluster_data(rng: &mut SmallRng, n: usize) -> Cluster {
    let k = rng.random_range(2..=n.min(10));
    let r = rng.random_range(1..k);
    let delta = log_uniform(rng, 1e-12, 1e-8);
    let bm: Vec<Vec<f64>> = (0..r).map(|_| gaussian(rng, n)).collect();
    let c: Vec<f64> = (0..k * r).map(|_| normal(rng)).collect();
    let a = (0..k)
        .map(|i| {
            let mut e = gaussian(rng, n);
            let ne = norm(&e);
            e.iter_mut().for_each(|v| *v /= ne);
            (0..n)
                .map(|j| {
                    let cb: f64 = (0..r).map(|t| c[i * r + t] * bm[t][j]).sum();
                    cb + delta * e[j]
                })
                .collect()
        })
        .collect();
    Cluster { k, r, a, c }
}

/// Class 1, `cluster`: `n = 4..=20`, `k` near-dependent equalities of numerical rank `r`,
/// multipliers `y = C (C'C)^-1 w` with `w` of magnitude `[0.1, 10]` (so `A'y = B'w + delta E'y`:
/// dropping any rows that a solver finds dependent changes the KKT residual by
/// `delta |E'y| <= 1e-7`), up to three active bounds, the other variables boxed.
fn near_cluster(seed: u64) -> HardQp {
    let n = 4 + (seed % 17) as usize;
    let mut rng = SmallRng::seed_from_u64(0x1100 + seed);
    let cond = log_uniform(&mut rng, 1.0, 100.0);
    let h = spd(&mut rng, n, 1.0, cond);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let cl = cluster_data(&mut rng, n);
    let (k, r) = (cl.k, cl.r);
    let w: Vec<f64> = (0..r).map(|_| sign(&mut rng) * mag(&mut rng)).collect();
    let mut ctc = vec![0.0; r * r];
    for s in 0..r {
        for t in 0..r {
            ctc[s * r + t] = (0..k).map(|i| cl.c[i * r + s] * cl.c[i * r + t]).sum();
        }
    }
    let z = spd_solve(&ctc, &w);
    let mut b = Build::new(h, x);
    for (i, a) in cl.a.into_iter().enumerate() {
        let y: f64 = (0..r).map(|t| cl.c[i * r + t] * z[t]).sum();
        b.equality(a, y);
    }
    let nb = rng.random_range(0..=3.min(n - k));
    b.near_dependent_rest(
        &mut rng,
        nb,
        format!("near_dependent/cluster(seed={seed}, n={n}, k={k}, r={r})"),
        cond,
    )
}

/// How far `t = u'b` lies outside the range of `w'x` over the box `lb <= x <= ub`
/// (`w = A'u`), as a multiple of that range's half-width plus `|t| 1e-15` (the rounding of
/// `t`): above 1 means no point of the box satisfies `u'A x = u'b`, so the rows `A x = b`
/// have no common point in the box.
pub fn box_certificate_margin(w: &[f64], t: f64, lb: &[f64], ub: &[f64]) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.0);
    for j in 0..w.len() {
        let (p, q) = (w[j] * lb[j], w[j] * ub[j]);
        lo += p.min(q);
        hi += p.max(q);
    }
    let gap = if t > hi {
        t - hi
    } else if t < lo {
        lo - t
    } else {
        return 0.0;
    };
    gap / (0.5 * (hi - lo) + 1e-15 * t.abs() + f64::MIN_POSITIVE)
}

/// The smallest margin a generated infeasible problem's certificate must have.
const MIN_MARGIN: f64 = 1e3;

/// An infeasible problem from equality rows `rows` (certificate `u` over them), every variable
/// boxed around `x0`, `H` positive definite with a Gaussian `f`, up to `n / 2` inactive rows.
fn infeasible_from(
    rng: &mut SmallRng,
    x0: Vec<f64>,
    h: Vec<f64>,
    rows: Vec<(Vec<f64>, f64)>,
    u: &[f64],
    name: String,
) -> HardQp {
    let n = x0.len();
    let lb: Vec<f64> = x0.iter().map(|v| v - uniform(rng, 0.1, 2.0)).collect();
    let ub: Vec<f64> = x0.iter().map(|v| v + uniform(rng, 0.1, 2.0)).collect();
    let w: Vec<f64> = (0..n)
        .map(|j| rows.iter().zip(u).map(|((a, _), ui)| ui * a[j]).sum())
        .collect();
    let t: f64 = rows.iter().zip(u).map(|((_, b), ui)| ui * b).sum();
    let margin = box_certificate_margin(&w, t, &lb, &ub);
    assert!(margin > MIN_MARGIN, "{name}: certificate margin {margin:e}");
    let mut all: Vec<(Vec<f64>, f64, f64)> = rows.into_iter().map(|(a, b)| (a, b, b)).collect();
    for _ in 0..rng.random_range(0..=n / 2) {
        let a = gaussian(rng, n);
        let v = dot(&a, &x0);
        let na = norm(&a);
        all.push((
            a,
            v - uniform(rng, 0.1, 1.0) * na,
            v + uniform(rng, 0.1, 1.0) * na,
        ));
    }
    all.shuffle(rng);
    let f = gaussian(rng, n);
    let qp = DenseQp {
        name: Some(name),
        n,
        h,
        f,
        m: all.len(),
        a: all.iter().flat_map(|r| r.0.iter().copied()).collect(),
        bl: all.iter().map(|r| r.1).collect(),
        bu: all.iter().map(|r| r.2).collect(),
        lb,
        ub,
    };
    HardQp {
        qp,
        known: Known {
            expected: Expected::Infeasible,
            objective: None,
            x: None,
            point: x0,
            unit: vec![1.0; n],
            kappa: 1.0,
            f32: true,
        },
    }
}

/// The relative size of the right-hand-side shift that makes a system inconsistent:
/// log-uniform in `[1e-3, 1e-1]`.
fn shift(rng: &mut SmallRng) -> f64 {
    sign(rng) * log_uniform(rng, 1e-3, 1e-1)
}

/// Class 2, `three_rows`: the rows of class 1's `three_rows` with
/// `b2 = a2'x0 + s (||a2|| + |a2'x0|)`, `|s|` in `[1e-3, 1e-1]`; certificate `u = (-1, 1, 0)`.
fn inconsistent_three(seed: u64) -> HardQp {
    let n = 3 + (seed % 18) as usize;
    let mut rng = SmallRng::seed_from_u64(0x2000 + seed);
    let (h, _, x0, [a1, a2, a3]) = three_rows_data(&mut rng, n);
    let b1 = dot(&a1, &x0);
    let v2 = dot(&a2, &x0);
    let b2 = v2 + shift(&mut rng) * (norm(&a2) + v2.abs());
    let b3 = dot(&a3, &x0);
    let rows = vec![(a1, b1), (a2, b2), (a3, b3)];
    infeasible_from(
        &mut rng,
        x0,
        h,
        rows,
        &[-1.0, 1.0, 0.0],
        format!("inconsistent/three_rows(seed={seed}, n={n})"),
    )
}

/// Class 2, `cluster`: the rows of class 1's `cluster` with `b = A x0 + s (1 + ||A x0||_inf) u`,
/// `u` a unit vector with `C'u = 0` (so `u'A = delta u'E` is tiny while `u'b` is not),
/// `|s|` in `[1e-3, 1e-1]`; certificate `u`.
fn inconsistent_cluster(seed: u64) -> HardQp {
    let n = 4 + (seed % 17) as usize;
    let mut rng = SmallRng::seed_from_u64(0x2100 + seed);
    let cond = log_uniform(&mut rng, 1.0, 100.0);
    let h = spd(&mut rng, n, 1.0, cond);
    let x0: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let cl = cluster_data(&mut rng, n);
    let (k, r) = (cl.k, cl.r);
    // u: a Gaussian vector with its part in range(C) removed (twice, for orthogonality to
    // working precision), normalised.
    let mut u = gaussian(&mut rng, k);
    let mut ctc = vec![0.0; r * r];
    for s in 0..r {
        for t in 0..r {
            ctc[s * r + t] = (0..k).map(|i| cl.c[i * r + s] * cl.c[i * r + t]).sum();
        }
    }
    for _pass in 0..2 {
        let ctu: Vec<f64> = (0..r)
            .map(|t| (0..k).map(|i| cl.c[i * r + t] * u[i]).sum())
            .collect();
        let z = spd_solve(&ctc, &ctu);
        for i in 0..k {
            u[i] -= (0..r).map(|t| cl.c[i * r + t] * z[t]).sum::<f64>();
        }
    }
    let nu = norm(&u);
    u.iter_mut().for_each(|v| *v /= nu);
    let ax: Vec<f64> = cl.a.iter().map(|a| dot(a, &x0)).collect();
    let scale = 1.0 + ax.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let s = shift(&mut rng);
    let rows: Vec<(Vec<f64>, f64)> =
        cl.a.into_iter()
            .zip(&ax)
            .zip(&u)
            .map(|((a, v), ui)| (a, v + s * scale * ui))
            .collect();
    infeasible_from(
        &mut rng,
        x0,
        h,
        rows,
        &u,
        format!("inconsistent/cluster(seed={seed}, n={n}, k={k}, r={r})"),
    )
}

// ---------------------------------------------------------------------------------------------
// 3: objective scaling.
// ---------------------------------------------------------------------------------------------

/// Base `base` of class 3, unscaled: `(qp, x*, cond(H))`.
fn objective_base(base: u64) -> (DenseQp, Vec<f64>, f64) {
    if base == 0 {
        // min 1/2 |x|^2 - x1 - x2  s.t.  x1 + x2 <= 2/3, 0 <= x <= 1: x* = (1/3, 1/3), the
        // row active with multiplier 2/3.
        let bu = 2.0 / 3.0;
        let qp = DenseQp {
            name: None,
            n: 2,
            h: vec![1.0, 0.0, 0.0, 1.0],
            f: vec![-1.0, -1.0],
            m: 1,
            a: vec![1.0, 1.0],
            bl: vec![-INF],
            bu: vec![bu],
            lb: vec![0.0, 0.0],
            ub: vec![1.0, 1.0],
        };
        return (qp, vec![bu / 2.0, bu / 2.0], 1.0);
    }
    let mut rng = SmallRng::seed_from_u64(0x3000 + base);
    let n = 2 + ((base * 3) % 9) as usize;
    let cond = log_uniform(&mut rng, 1.0, 100.0);
    let h = spd(&mut rng, n, 1.0, cond);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let active = rng.random_range(0..=n);
    random_active_set(&mut rng, &mut b, active, n / 2, true);
    let x = b.x.clone();
    let (qp, _) = b.finish(&mut rng, String::new());
    (qp, x, cond)
}

/// Class 3: base `base` (0..8) with `H` and `f` multiplied by `10^k`.
fn objective_scaled(base: u64, k: i32) -> HardQp {
    let (mut qp, x, cond) = objective_base(base);
    let s = 10f64.powi(k);
    qp.h.iter_mut().for_each(|v| *v *= s);
    qp.f.iter_mut().for_each(|v| *v *= s);
    qp.name = Some(format!("objective_scaling/base{base}(k={k}, n={})", qp.n));
    let q = qp.objective(&x);
    let largest = qp.h.iter().chain(&qp.f).fold(0.0f64, |m, v| m.max(v.abs()));
    HardQp {
        known: optimal(x, q, true, cond, largest <= 1e15),
        qp,
    }
}

// ---------------------------------------------------------------------------------------------
// 4: variable and row scaling.
// ---------------------------------------------------------------------------------------------

/// Integer exponents in `lo..=hi`, the two ends included when `k >= 2`, shuffled.
fn exponents(rng: &mut SmallRng, k: usize, lo: i32, hi: i32) -> Vec<i32> {
    let mut e: Vec<i32> = (0..k)
        .map(|i| match i {
            0 => lo,
            1 => hi,
            _ => rng.random_range(lo..=hi),
        })
        .collect();
    e.shuffle(rng);
    e
}

/// Class 4: a known-solution QP (`n = 2..=12`, `cond(H) <= 100`, a random active set with
/// up to `n` inactive rows) scaled: `variant` 0 the variables (`x = D y`, `D = 10^e`,
/// `e` in `-3..=3`), 1 the rows (`10^s`, `s` in `-6..=6`), 2 both.
fn scaled(seed: u64, variant: u32) -> HardQp {
    let n = 2 + (seed % 11) as usize;
    let mut rng = SmallRng::seed_from_u64(0x4000 + seed);
    let cond = log_uniform(&mut rng, 1.0, 100.0);
    let h = spd(&mut rng, n, 1.0, cond);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let active = rng.random_range(0..=n);
    let inactive = rng.random_range(0..=n);
    random_active_set(&mut rng, &mut b, active, inactive, false);
    let x = b.x.clone();
    let (mut qp, _) = b.finish(&mut rng, String::new());
    // Each variant draws its own exponents from its own stream.
    let mut srng = SmallRng::seed_from_u64(0x4100 + seed * 3 + variant as u64);
    let d: Vec<f64> = if variant != 1 {
        exponents(&mut srng, n, -3, 3)
            .into_iter()
            .map(|e| 10f64.powi(e))
            .collect()
    } else {
        vec![1.0; n]
    };
    let rs: Vec<f64> = if variant != 0 {
        exponents(&mut srng, qp.m, -6, 6)
            .into_iter()
            .map(|e| 10f64.powi(e))
            .collect()
    } else {
        vec![1.0; qp.m]
    };
    for i in 0..n {
        for j in 0..n {
            qp.h[i * n + j] *= d[i] * d[j];
        }
        qp.f[i] *= d[i];
        qp.lb[i] /= d[i];
        qp.ub[i] /= d[i];
    }
    for i in 0..qp.m {
        for j in 0..n {
            qp.a[i * n + j] *= rs[i] * d[j];
        }
        qp.bl[i] *= rs[i];
        qp.bu[i] *= rs[i];
    }
    let y: Vec<f64> = x.iter().zip(&d).map(|(v, dj)| v / dj).collect();
    let what = ["variables", "rows", "both"][variant as usize];
    qp.name = Some(format!("scaling/{what}(seed={seed}, n={n}, m={})", qp.m));
    let q = qp.objective(&y);
    let mut known = optimal(y, q, true, cond, false);
    known.unit = d;
    HardQp { qp, known }
}

// ---------------------------------------------------------------------------------------------
// 5: linear programs.
// ---------------------------------------------------------------------------------------------

/// Class 5, Klee-Minty cube of dimension `n`. `form` 0: `min -sum_j 2^(n-j) x_j` s.t.
/// `sum_{j<i} 2^(i-j+1) x_j + x_i <= 5^i` (`i = 1..n`), `x >= 0`; optimum `x* = 5^n e_n`,
/// objective `-5^n` (the objective is at most row `n`'s left side, which is at most `5^n`,
/// with equality only at `x*`). `form` 1: `min -x_n` s.t. `0 <= x_1 <= 1`,
/// `eps x_{j-1} <= x_j <= 1 - eps x_{j-1}` (`eps` in `[0.1, 0.4]`); optimum `x* = e_n`,
/// objective `-1` (`x_n = 1` forces `x_{n-1} = 0`, which forces `x_{n-2} = 0`, ...).
/// `seed` 0 is the textbook order; other seeds permute the variables and the rows and scale
/// each row by `2^s`, `s` in `-2..=2` (exact).
fn klee_minty(n: usize, form: u32, seed: u64) -> HardQp {
    let mut rng = SmallRng::seed_from_u64(0x5000 + seed * 64 + n as u64 * 2 + form as u64);
    let mut perm: Vec<usize> = (0..n).collect();
    if seed > 0 {
        perm.shuffle(&mut rng);
    }
    let mut rows: Vec<(Vec<f64>, f64, f64)> = Vec::new();
    let mut c = vec![0.0; n];
    let mut lb = vec![-INF; n];
    let mut ub = vec![INF; n];
    let mut x = vec![0.0; n];
    let objective;
    if form == 0 {
        for i in 0..n {
            let mut a = vec![0.0; n];
            for j in 0..i {
                a[perm[j]] = 2f64.powi((i - j + 1) as i32);
            }
            a[perm[i]] = 1.0;
            rows.push((a, -INF, 5f64.powi(i as i32 + 1)));
            c[perm[i]] = -(2f64.powi((n - 1 - i) as i32));
            lb[perm[i]] = 0.0;
        }
        x[perm[n - 1]] = 5f64.powi(n as i32);
        objective = -x[perm[n - 1]];
    } else {
        let eps = uniform(&mut rng, 0.1, 0.4);
        lb[perm[0]] = 0.0;
        ub[perm[0]] = 1.0;
        for j in 1..n {
            let mut lo = vec![0.0; n];
            lo[perm[j]] = 1.0;
            lo[perm[j - 1]] = -eps;
            rows.push((lo, 0.0, INF));
            let mut hi = vec![0.0; n];
            hi[perm[j]] = 1.0;
            hi[perm[j - 1]] = eps;
            rows.push((hi, -INF, 1.0));
        }
        c[perm[n - 1]] = -1.0;
        x[perm[n - 1]] = 1.0;
        objective = -1.0;
    }
    if seed > 0 {
        for r in &mut rows {
            let s = 2f64.powi(rng.random_range(-2..=2));
            r.0.iter_mut().for_each(|v| *v *= s);
            r.1 *= s;
            r.2 *= s;
        }
        rows.shuffle(&mut rng);
    }
    let what = ["five_pow", "eps"][form as usize];
    let qp = DenseQp {
        name: Some(format!("lp/klee_minty_{what}(n={n}, seed={seed})")),
        n,
        h: vec![0.0; n * n],
        f: c,
        m: rows.len(),
        a: rows.iter().flat_map(|r| r.0.iter().copied()).collect(),
        bl: rows.iter().map(|r| r.1).collect(),
        bu: rows.iter().map(|r| r.2).collect(),
        lb,
        ub,
    };
    debug_assert_eq!(qp.objective(&x), objective);
    // The eps form's multipliers at x* shrink like eps^(n - j) (down to 1e-17 here), so a
    // solver's dual tolerance accepts nearby vertices whose objective differs by less than
    // that: x* is unique in exact arithmetic but not within any tolerance, and only the
    // objective and feasibility are judged.
    HardQp {
        qp,
        // In f32 only while the sides' range 5^(n-1) stays below 1 / u32 (n <= 11).
        known: optimal(x, objective, form == 0, 1.0, form != 0 || n <= 11),
    }
}

/// A vertex LP built backwards around `x` (`H = 0`): `nb` variables at a bound and `n - nb`
/// rows active (independent normals), every multiplier non-zero (magnitude `[0.1, 10]`), so
/// `x` is the unique solution; `degenerate` more rows active at `x` with multiplier zero (a
/// third of them copies of an active row, scaled by `[0.5, 2]`, the others Gaussian);
/// `inactive` rows with slack `scale * (0.05 + 0.5 [0.1, 2]) ||a||`; the variables without an
/// active bound boxed with probability 0.5 at `scale * [0.1, 2]`.
fn vertex_lp(
    rng: &mut SmallRng,
    x: Vec<f64>,
    scale: f64,
    degenerate: usize,
    inactive: usize,
    name: String,
) -> HardQp {
    let n = x.len();
    let mut b = Build::new(vec![0.0; n * n], x);
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(rng);
    let nb = rng.random_range(0..=n);
    let bound_vars: Vec<usize> = perm[..nb].to_vec();
    for &j in &bound_vars {
        let (upper, m) = (rng.random_bool(0.5), mag(rng));
        let slack = rng.random_bool(0.7).then(|| scale * uniform(rng, 0.1, 2.0));
        b.active_bound(j, upper, m, slack);
    }
    for &j in &perm[nb..] {
        if rng.random_bool(0.5) {
            let (lo, hi) = (
                scale * uniform(rng, 0.1, 2.0),
                scale * uniform(rng, 0.1, 2.0),
            );
            b.boxed(j, Some(lo), Some(hi));
        }
    }
    let normals = independent_normals(rng, n, &bound_vars, n - nb);
    for a in &normals {
        let m = mag(rng);
        let slack = rng.random_bool(0.5).then(|| scale * uniform(rng, 0.1, 2.0));
        let upper = rng.random_bool(0.5);
        b.active_row(a.clone(), upper, m, slack);
    }
    for _ in 0..degenerate {
        let a = if !normals.is_empty() && rng.random_bool(1.0 / 3.0) {
            let s = uniform(rng, 0.5, 2.0);
            normals[rng.random_range(0..normals.len())]
                .iter()
                .map(|v| s * v)
                .collect()
        } else {
            gaussian(rng, n)
        };
        match rng.random_range(0..3) {
            0 => b.equality(a, 0.0),
            k => b.active_row(a, k == 1, 0.0, None),
        }
    }
    for _ in 0..inactive {
        let a = gaussian(rng, n);
        let v = dot(&a, &b.x);
        let na = norm(&a);
        let lo = v - scale * (0.05 + 0.5 * uniform(rng, 0.1, 2.0)) * na;
        let hi = v + scale * (0.05 + 0.5 * uniform(rng, 0.1, 2.0)) * na;
        match rng.random_range(0..3) {
            0 => b.rows.push((a, lo, INF, 0.0)),
            1 => b.rows.push((a, -INF, hi, 0.0)),
            _ => b.rows.push((a, lo, hi, 0.0)),
        }
    }
    b.optimal_problem(rng, name, 10.0, true)
}

/// Class 5, degenerate vertex: `n = 2..=20`, [`vertex_lp`] around `x` in `[-1, 1]^n` with
/// `1..=min(n, 10)` degenerate rows and up to `min(n, 40 - rows)` inactive rows.
///
/// `x*` satisfies every constraint to rounding (`1e-16` relative), but with more than `n`
/// constraints through one point (a degenerate equality among them) the rounded data's exact
/// feasible set can be empty by that much: the truth here is feasibility within tolerance,
/// which every solver's `primal_tol` grants.
fn degenerate_lp(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x5100 + seed);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let degenerate = rng.random_range(1..=n.min(10));
    let inactive = rng.random_range(0..=n.min(40 - n - degenerate));
    vertex_lp(
        &mut rng,
        x,
        1.0,
        degenerate,
        inactive,
        format!("lp/degenerate(seed={seed}, n={n}, extra_active={degenerate})"),
    )
}

/// Class 5, far vertex: `n = 2..=20`, [`vertex_lp`] around `x = B [-1, 1]^n` (bounds at
/// `x_j = B`, rows through `x`), `B` log-uniform in `[2e12, 1e14]`, no degenerate rows, up to
/// `n` inactive rows at distance `B` scale.
fn far_lp(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x5200 + seed);
    let big = log_uniform(&mut rng, 2e12, 1e14);
    let mut x: Vec<f64> = (0..n).map(|_| big * uniform(&mut rng, -1.0, 1.0)).collect();
    // At least one component at full scale, so |x*| >= 2e12 whatever the draws.
    x[0] = big * sign(&mut rng);
    let inactive = rng.random_range(0..=n);
    vertex_lp(
        &mut rng,
        x,
        big,
        0,
        inactive,
        format!("lp/far(seed={seed}, n={n}, scale={big:.1e})"),
    )
}

/// Class 5, unbounded: `n = 2..=20`, `H = 0`, a feasible `x0` and a ray `d`: each variable is
/// free (`d_j` Gaussian), bounded below only (`d_j >= 0`), above only (`d_j <= 0`) or boxed
/// (`d_j = 0`); `1..=2n` rows, each an equality with `a'd = 0` (probability 0.2) or one-sided
/// with the side that `d` moves away from; `c = g - ((g'd + t) / |d|^2) d` so `c'd = -t < 0`,
/// `t = [0.1, 1] |g| |d|`. So `x0 + s d` is feasible for every `s >= 0` and the objective
/// tends to `-inf` along it (the generator checks both).
fn unbounded_lp(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x5300 + seed);
    let x0: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut d = vec![0.0; n];
    let mut lb = vec![-INF; n];
    let mut ub = vec![INF; n];
    for j in 0..n {
        // Variable 0 always moves, so d != 0.
        let kind = if j == 0 {
            rng.random_range(0..2)
        } else {
            rng.random_range(0..4)
        };
        let s = uniform(&mut rng, 0.1, 2.0);
        match kind {
            0 => d[j] = normal(&mut rng),
            1 => {
                d[j] = normal(&mut rng).abs() + 0.1;
                lb[j] = x0[j] - s;
            }
            2 => {
                d[j] = -(normal(&mut rng).abs() + 0.1);
                ub[j] = x0[j] + s;
            }
            _ => {
                lb[j] = x0[j] - s;
                ub[j] = x0[j] + uniform(&mut rng, 0.1, 2.0);
            }
        }
    }
    let dd = dot(&d, &d);
    let m = rng.random_range(1..=2 * n);
    let mut rows: Vec<(Vec<f64>, f64, f64)> = Vec::new();
    for _ in 0..m {
        let mut a = gaussian(&mut rng, n);
        if rng.random_bool(0.2) {
            let c = dot(&a, &d) / dd;
            a.iter_mut().zip(&d).for_each(|(ai, di)| *ai -= c * di);
            let v = dot(&a, &x0);
            rows.push((a, v, v));
            continue;
        }
        let (v, s, na) = (dot(&a, &x0), dot(&a, &d), norm(&a));
        let slack = uniform(&mut rng, 0.0, 1.0) * na;
        if s > 0.0 {
            rows.push((a, v - slack, INF));
        } else {
            rows.push((a, -INF, v + slack));
        }
    }
    let g = gaussian(&mut rng, n);
    let t = uniform(&mut rng, 0.1, 1.0) * norm(&g) * dd.sqrt();
    let coef = (dot(&g, &d) + t) / dd;
    let c: Vec<f64> = g.iter().zip(&d).map(|(gi, di)| gi - coef * di).collect();
    // The certificate: x0 feasible, d in the recession cone (within rounding), c'd < 0.
    let tol = 1e-12;
    for (a, lo, hi) in &rows {
        let s = dot(a, &d);
        let scale = norm(a) * dd.sqrt();
        assert!(
            lo.is_infinite() || s >= -tol * scale,
            "unbounded_lp({seed}): row"
        );
        assert!(
            hi.is_infinite() || s <= tol * scale,
            "unbounded_lp({seed}): row"
        );
    }
    for j in 0..n {
        assert!(lb[j].is_infinite() || d[j] >= 0.0);
        assert!(ub[j].is_infinite() || d[j] <= 0.0);
    }
    // c'd = -t <= -0.1 |g| |d|, and |c| <= 3 |g| (|coef| |d| <= 2 |g|).
    assert!(dot(&c, &d) < -0.03 * norm(&c) * dd.sqrt());
    rows.shuffle(&mut rng);
    let qp = DenseQp {
        name: Some(format!("lp/unbounded(seed={seed}, n={n}, m={m})")),
        n,
        h: vec![0.0; n * n],
        f: c,
        m,
        a: rows.iter().flat_map(|r| r.0.iter().copied()).collect(),
        bl: rows.iter().map(|r| r.1).collect(),
        bu: rows.iter().map(|r| r.2).collect(),
        lb,
        ub,
    };
    debug_assert!(qp.max_violation(&x0) <= 1e-12);
    HardQp {
        qp,
        known: Known {
            expected: Expected::Unbounded,
            objective: None,
            x: None,
            point: x0,
            unit: vec![1.0; n],
            kappa: 1.0,
            f32: true,
        },
    }
}

// ---------------------------------------------------------------------------------------------
// 6: ill-conditioned positive definite H.
// ---------------------------------------------------------------------------------------------

/// Class 6, diagonal: `H = diag(10^e)`, no constraints. Seeds 0..40: `n = 2`, `e = (6, -6)`
/// in random order; others `n = 2..=20` with `e` uniform in `[-6, 6]`, both ends included.
/// Even seeds: `f` Gaussian (so `|x*|` reaches `1e6`); odd seeds: `f = -H x0`, `x0` in
/// `[-1, 1]^n`. `x*_j = -f_j / h_j`, exact to one rounding (`kappa = 1`: a diagonal system's
/// solution moves by relative perturbations of its entries only as much, componentwise).
fn diagonal(seed: u64) -> HardQp {
    let mut rng = SmallRng::seed_from_u64(0x6000 + seed);
    let n = if seed < 40 {
        2
    } else {
        2 + (seed % 19) as usize
    };
    let mut e: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => 6.0,
            1 => -6.0,
            _ => uniform(&mut rng, -6.0, 6.0),
        })
        .collect();
    e.shuffle(&mut rng);
    let hd: Vec<f64> = e.iter().map(|v| 10f64.powf(*v)).collect();
    let f: Vec<f64> = if seed % 2 == 0 {
        gaussian(&mut rng, n)
    } else {
        hd.iter()
            .map(|h| -h * uniform(&mut rng, -1.0, 1.0))
            .collect()
    };
    let x: Vec<f64> = f.iter().zip(&hd).map(|(fj, hj)| -fj / hj).collect();
    let mut h = vec![0.0; n * n];
    for j in 0..n {
        h[j * n + j] = hd[j];
    }
    let qp = DenseQp {
        name: Some(format!("ill_conditioned/diagonal(seed={seed}, n={n})")),
        n,
        h,
        f,
        m: 0,
        a: vec![],
        bl: vec![],
        bu: vec![],
        lb: vec![-INF; n],
        ub: vec![INF; n],
    };
    let q = qp.objective(&x);
    HardQp {
        qp,
        known: optimal(x, q, true, 1.0, false),
    }
}

/// Class 6, tiny `H`: `n = 2..=20`, `H = 1e-12 M` (`cond M` log-uniform in `[1, 10]`,
/// eigenvalues from 1), every variable boxed at `[-B, B]`, `B` log-uniform in `[1e2, 1e6]`;
/// `1..=n` variables at a bound with multiplier magnitude log-uniform in `[1e-3, 1]`, the others
/// inside at `B [-0.5, 0.5]`; `f` from stationarity.
fn tiny_h(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x6100 + seed);
    let cond = log_uniform(&mut rng, 1.0, 10.0);
    let h: Vec<f64> = spd(&mut rng, n, 1.0, cond)
        .into_iter()
        .map(|v| 1e-12 * v)
        .collect();
    let big = log_uniform(&mut rng, 1e2, 1e6);
    let nb = rng.random_range(1..=n);
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut rng);
    let mut x = vec![0.0; n];
    let mut upper = vec![false; n];
    for (k, &j) in perm.iter().enumerate() {
        if k < nb {
            upper[j] = rng.random_bool(0.5);
            x[j] = if upper[j] { big } else { -big };
        } else {
            x[j] = big * uniform(&mut rng, -0.5, 0.5);
        }
    }
    let mut b = Build::new(h, x);
    for (k, &j) in perm.iter().enumerate() {
        if k < nb {
            let m = log_uniform(&mut rng, 1e-3, 1.0);
            b.active_bound(j, upper[j], m, Some(2.0 * big));
        } else {
            let v = b.x[j];
            b.lb[j] = -big;
            b.ub[j] = big;
            debug_assert!(v > -big && v < big);
        }
    }
    b.optimal_problem(
        &mut rng,
        format!("ill_conditioned/tiny_h(seed={seed}, n={n}, bound={big:.1e})"),
        cond,
        false,
    )
}

/// Class 6, high condition: `n = 2..=20`, `cond(H)` log-uniform in `[1e6, 1e12]` (exactly
/// `1e12` for every fifth seed), eigenvalues in `[cond^-1/2, cond^1/2]`, a random active set
/// (at most `n`, up to `n` inactive rows), `x*` built backwards (`kappa = cond`).
fn high_cond(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x6200 + seed);
    let cond = if seed % 5 == 0 {
        1e12
    } else {
        log_uniform(&mut rng, 1e6, 1e12)
    };
    let h = spd(&mut rng, n, 1.0 / cond.sqrt(), cond);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let active = rng.random_range(0..=n);
    let inactive = rng.random_range(0..=n);
    random_active_set(&mut rng, &mut b, active, inactive, false);
    b.optimal_problem(
        &mut rng,
        format!("ill_conditioned/cond(seed={seed}, n={n}, cond={cond:.1e})"),
        cond,
        false,
    )
}

// ---------------------------------------------------------------------------------------------
// 7: positive semidefinite H.
// ---------------------------------------------------------------------------------------------

/// Class 7, weak curvature: `n = 2..=20`, `H = U diag(s) U'` with one eigenvalue `1e-8`
/// (two, with probability 0.3, when `n >= 3`) and the others log-uniform in `[0.1, 10]`,
/// every variable boxed, a random active set; `x*` unique (`H` is still positive definite,
/// `kappa = cond(H) <= 1e9`).
fn weak_curvature(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x7000 + seed);
    let weak = if n >= 3 && rng.random_bool(0.3) { 2 } else { 1 };
    let s: Vec<f64> = (0..n)
        .map(|k| {
            if k < weak {
                1e-8
            } else {
                log_uniform(&mut rng, 0.1, 10.0)
            }
        })
        .collect();
    let smax = s.iter().fold(0.0f64, |m, v| m.max(*v));
    let h = with_spectrum(&mut rng, &s);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let active = rng.random_range(0..=n);
    random_active_set(&mut rng, &mut b, active, n / 2, true);
    let x = b.x.clone();
    let (qp, q) = b.finish(
        &mut rng,
        format!("semidefinite/weak(seed={seed}, n={n}, weak={weak})"),
    );
    HardQp {
        qp,
        known: optimal(x, q, true, smax / 1e-8, false),
    }
}

/// Class 7, rank one: `n = 3..=20`, `H = h h'` (`h` Gaussian times `[0.3, 3]`), one equality
/// `a'x = a'x*` with multiplier of magnitude `[0.1, 10]`, `f = -(H x* + a y)` (so `f` lies in
/// `span(h, a)` and the problem is bounded below); each variable boxed with slack with
/// probability 0.3. The minimisers form `x* + (null(h') and null(a'))` near `x*`, not unique.
fn rank_one(seed: u64) -> HardQp {
    let n = 3 + (seed % 18) as usize;
    let mut rng = SmallRng::seed_from_u64(0x7100 + seed);
    let s = log_uniform(&mut rng, 0.3, 3.0);
    let hv: Vec<f64> = (0..n).map(|_| s * normal(&mut rng)).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            h[i * n + j] = hv[i] * hv[j];
        }
    }
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let a = gaussian(&mut rng, n);
    let y = sign(&mut rng) * mag(&mut rng);
    b.equality(a, y);
    for j in 0..n {
        if rng.random_bool(0.3) {
            let (lo, hi) = (uniform(&mut rng, 0.1, 2.0), uniform(&mut rng, 0.1, 2.0));
            b.boxed(j, Some(lo), Some(hi));
        }
    }
    let x = b.x.clone();
    let (qp, q) = b.finish(
        &mut rng,
        format!("semidefinite/rank_one(seed={seed}, n={n})"),
    );
    HardQp {
        qp,
        known: optimal(x, q, false, 1.0, false),
    }
}

/// Class 7, rank deficient: `n = 2..=20`, `H = J'J` with `J` Gaussian `r x n` (scaled by
/// `1/sqrt r`), rank `r` in `1..n`, every variable boxed, a random active set with up to
/// `n / 2` inactive rows. The minimiser is not unique in general (any direction of
/// `null(J)` along the optimal face keeps the objective).
fn rank_deficient(seed: u64) -> HardQp {
    let n = 2 + (seed % 19) as usize;
    let mut rng = SmallRng::seed_from_u64(0x7200 + seed);
    let r = rng.random_range(1..n);
    let js = 1.0 / (r as f64).sqrt();
    let j: Vec<f64> = (0..r * n).map(|_| js * normal(&mut rng)).collect();
    let mut h = vec![0.0; n * n];
    for p in 0..n {
        for q in p..n {
            let v: f64 = (0..r).map(|k| j[k * n + p] * j[k * n + q]).sum();
            h[p * n + q] = v;
            h[q * n + p] = v;
        }
    }
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    let active = rng.random_range(0..=n);
    random_active_set(&mut rng, &mut b, active, n / 2, true);
    let x = b.x.clone();
    let (qp, q) = b.finish(
        &mut rng,
        format!("semidefinite/rank_deficient(seed={seed}, n={n}, rank={r})"),
    );
    HardQp {
        qp,
        known: optimal(x, q, false, 1.0, true),
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 11's robustness family: large degenerate problems.
// ---------------------------------------------------------------------------------------------

/// Problems of [`large_degenerate_family`]: how many.
pub const LARGE_DEGENERATE_COUNT: u64 = 60;

/// The large degenerate family of issue 11 ("robustness may not regress"): `n = 90..=110`
/// variables and about `2 n` rows, the kind public QP test sets are full of: many weakly
/// active and redundant constraints at the optimum. Built backwards from a KKT point `x*`
/// (not part of [`HardClass`], whose problems fit a `QpSolver<_, 24, 48>`; these need
/// `QpSolver<_, 128, 512>`, the `wbc` tool's capacity):
///
/// * `H` positive definite, `cond(H) = 100`, so `x*` is unique;
/// * `n / 2` independent strictly active constraints (bounds, equalities, rows at either side;
///   multipliers log-uniform in `[0.1, 10]`), every other variable boxed with slack, `n`
///   inactive rows (`random_active_set`);
/// * `n / 4` weakly active rows: Gaussian normals through `x*` at one side, multiplier zero;
/// * `n / 5` redundant copies of active rows and equalities, scaled by `[0.5, 2]` (sides
///   scaled alike), multiplier zero: duplicated and dependent equalities among them;
/// * `n / 10` implied rows: the sum of two active constraints at the same side (or of two
///   equalities), whose side is the sum of theirs, multiplier zero.
///
/// So about `1.05 n` constraints are active at `x*`, more than `n`: the active normals are
/// linearly dependent (no LICQ), and a quarter of them have zero multipliers (no strict
/// complementarity). Known: optimal, the unique `x*` (sensitivity `kappa = 100`), and its
/// objective; meaningful in `f32` ([`Known::f32`]: `O(1)` data, `cond(H) = 100`).
pub fn large_degenerate_family() -> Vec<HardQp> {
    (0..LARGE_DEGENERATE_COUNT).map(large_degenerate).collect()
}

/// One problem of [`large_degenerate_family`].
fn large_degenerate(seed: u64) -> HardQp {
    let n = 90 + (seed % 21) as usize;
    let mut rng = SmallRng::seed_from_u64(0xB100 + seed);
    let h = spd(&mut rng, n, 1.0, 100.0);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let mut b = Build::new(h, x);
    random_active_set(&mut rng, &mut b, n / 2, n, true);
    // The strictly active rows so far (the inactive ones have multiplier zero and slack).
    let active: Vec<Row> = b.rows.iter().filter(|r| r.3 != 0.0).cloned().collect();
    for _ in 0..n / 4 {
        let a = gaussian(&mut rng, n);
        let upper = rng.random_bool(0.5);
        let slack = rng.random_bool(0.5).then(|| uniform(&mut rng, 0.1, 2.0));
        b.active_row(a, upper, 0.0, slack);
    }
    if !active.is_empty() {
        for _ in 0..n / 5 {
            let (a, l, u, _) = &active[rng.random_range(0..active.len())];
            let s = uniform(&mut rng, 0.5, 2.0);
            b.rows
                .push((a.iter().map(|v| s * v).collect(), s * l, s * u, 0.0));
        }
        for _ in 0..n / 10 {
            let (ai, li, ui, yi) = &active[rng.random_range(0..active.len())];
            let (ak, lk, uk, yk) = &active[rng.random_range(0..active.len())];
            let a: Vec<f64> = ai.iter().zip(ak).map(|(p, q)| p + q).collect();
            let (eq_i, eq_k) = (li == ui, lk == uk);
            let (lo, hi) = if eq_i && eq_k {
                (li + lk, ui + uk)
            } else if (eq_i || *yi > 0.0) && (eq_k || *yk > 0.0) {
                // Both hold `a x <= u` at x* with equality: so does their sum.
                (-INF, ui + uk)
            } else if (eq_i || *yi < 0.0) && (eq_k || *yk < 0.0) {
                (li + lk, INF)
            } else {
                continue;
            };
            b.rows.push((a, lo, hi, 0.0));
        }
    }
    let m = b.rows.len();
    b.optimal_problem(
        &mut rng,
        format!("large_degenerate(seed={seed}, n={n}, m={m})"),
        100.0,
        true,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inf_norm(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |a, x| a.max(x.abs()))
    }

    /// Every class: sizes fit `QpSolver<_, 24, 48>` (n <= 20, m <= 40), the vectors have the
    /// lengths `n` and `m` imply, `H` is exactly symmetric, no bound interval is empty, the
    /// problems are deterministic and the class has hundreds of them.
    #[test]
    fn sizes_shapes_and_determinism() {
        for class in HardClass::ALL {
            let a = class.problems();
            let b = class.problems();
            assert_eq!(a, b, "{class:?} is not deterministic");
            assert!(a.len() >= 300, "{class:?}: {} problems", a.len());
            for p in &a {
                let (qp, k) = (&p.qp, &p.known);
                let name = qp.name.clone().unwrap_or_default();
                assert!(qp.n >= 1 && qp.n <= 20 && qp.m <= 40, "{name}");
                qp.check_lengths().expect("lengths");
                assert_eq!(k.point.len(), qp.n, "{name}");
                assert_eq!(k.unit.len(), qp.n, "{name}");
                for i in 0..qp.n {
                    for j in 0..qp.n {
                        assert_eq!(qp.h[i * qp.n + j], qp.h[j * qp.n + i], "{name}");
                    }
                }
                assert!(qp.bl.iter().zip(&qp.bu).all(|(l, u)| l <= u), "{name}");
                assert!(qp.lb.iter().zip(&qp.ub).all(|(l, u)| l <= u), "{name}");
                assert!(qp.h.iter().chain(&qp.f).chain(&qp.a).all(|v| v.is_finite()));
                assert_eq!(k.objective.is_some(), k.expected == Expected::Optimal);
                assert!(k.x.is_none() || k.expected == Expected::Optimal);
            }
        }
    }

    /// The optimal problems' `x*` is feasible to rounding (`1e-12` relative to the row's
    /// scale), and the stored objective is the objective at `x*`.
    #[test]
    fn known_points_are_feasible() {
        for class in HardClass::ALL {
            for p in class.problems() {
                let (qp, k) = (&p.qp, &p.known);
                let name = qp.name.clone().unwrap_or_default();
                if k.expected == Expected::Infeasible {
                    continue;
                }
                let x = &k.point;
                let n = qp.n;
                for j in 0..n {
                    let s = 1e-12 * (1.0 + x[j].abs());
                    assert!(
                        x[j] >= qp.lb[j] - s && x[j] <= qp.ub[j] + s,
                        "{name} x[{j}]"
                    );
                }
                for i in 0..qp.m {
                    let row = &qp.a[i * n..(i + 1) * n];
                    let v = dot(row, x);
                    let s = 1e-12
                        * (norm(row) + row.iter().zip(x).map(|(a, b)| (a * b).abs()).sum::<f64>());
                    assert!(v >= qp.bl[i] - s && v <= qp.bu[i] + s, "{name} row {i}");
                }
                if let Some(q) = k.objective {
                    assert_eq!(q, qp.objective(x), "{name}");
                }
            }
        }
    }

    /// The diagonal kind's `x* = -f / h` is stationary to rounding: `h_j x*_j + f_j` carries
    /// the rounding of one division and one product, at most `2 u |f_j|` (`u = 2^-53`), so
    /// `|h_j x*_j + f_j| <= 2.3e-16 |f_j|`.
    #[test]
    fn diagonal_solution_is_stationary() {
        for seed in 0..100 {
            let p = diagonal(seed);
            let (qp, x) = (&p.qp, p.known.x.as_ref().expect("unique"));
            let r = mat_vec(&qp.h, qp.n, qp.n, x);
            for j in 0..qp.n {
                let g = r[j] + qp.f[j];
                assert!(g.abs() <= 2.3e-16 * qp.f[j].abs(), "seed {seed}: {g:e}");
            }
        }
    }

    /// The infeasible problems' certificates: rebuilt from the problem alone for
    /// `three_rows` (the two rows whose normals differ by about `1e-8`), margin above `1e3`.
    #[test]
    fn inconsistent_three_rows_certificate() {
        for seed in 0..150 {
            let p = inconsistent_three(seed);
            let qp = &p.qp;
            let n = qp.n;
            let eq: Vec<usize> = (0..qp.m).filter(|&i| qp.bl[i] == qp.bu[i]).collect();
            let mut found = false;
            for &i in &eq {
                for &k in &eq {
                    let (ai, ak) = (&qp.a[i * n..(i + 1) * n], &qp.a[k * n..(k + 1) * n]);
                    let w: Vec<f64> = ak.iter().zip(ai).map(|(p, q)| p - q).collect();
                    if i == k || inf_norm(&w) > 1e-6 {
                        continue;
                    }
                    let t = qp.bu[k] - qp.bu[i];
                    let margin = box_certificate_margin(&w, t, &qp.lb, &qp.ub);
                    assert!(margin > MIN_MARGIN, "seed {seed}: margin {margin:e}");
                    found = true;
                }
            }
            assert!(found, "seed {seed}: no near-dependent pair");
        }
    }

    /// The Klee-Minty optimum is a vertex: the `5^n` form's `x*` makes row `n` and the bounds
    /// `x_j >= 0` (`j < n`) active. (The `eps` form's `x*` is not handed out, since no
    /// tolerance pins it, see `klee_minty`: its objective is what the class judges.)
    #[test]
    fn klee_minty_vertices() {
        for n in 10..=18 {
            for form in 0..1 {
                for seed in 0..10 {
                    let p = klee_minty(n, form, seed);
                    let (qp, x) = (&p.qp, p.known.x.as_ref().expect("unique"));
                    let mut active = (0..n)
                        .filter(|&j| x[j] == qp.lb[j] || x[j] == qp.ub[j])
                        .count();
                    for i in 0..qp.m {
                        let v = dot(&qp.a[i * n..(i + 1) * n], x);
                        active += (v == qp.bl[i] || v == qp.bu[i]) as usize;
                    }
                    assert!(
                        active >= n,
                        "n {n} form {form} seed {seed}: {active} active"
                    );
                    assert_eq!(qp.max_violation(x), 0.0);
                }
            }
        }
    }
}
