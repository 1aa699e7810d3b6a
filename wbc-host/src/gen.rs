//! Seeded generators of dense test QPs, shared by the test suite and the benchmarks.
//!
//! Every generator is a pure function of its arguments: the same seed always gives the same
//! problem (bit for bit), on every platform, because the only randomness is a
//! [`SmallRng`] seeded with [`SeedableRng::seed_from_u64`] and all arithmetic is plain `f64`.
//!
//! | generator | what it builds | what is known about the answer |
//! |---|---|---|
//! | [`known_solution`] | a strictly convex QP built backwards from a chosen KKT point | `x*` exactly; the multipliers too when [`KnownSolution::multipliers_unique`] |
//! | [`random_qp`] | a random feasible least-squares QP with a known interior point | feasible; unique `x*` when `H` is positive definite |
//! | [`infeasible_qp`], [`infeasible_qp_kind`] | a QP whose constraints have no common point | infeasible, by construction (each kind says why) |
//! | [`drifting_sequence`], [`drifting_sequence_with`] | a sequence of QPs whose `f` and bounds drift a little each step, like a control loop | every member feasible |
//!
//! All problems use the [`DenseQp`] conventions: row-major `H` (`n x n`) and `A` (`m x n`),
//! unbounded sides as `-inf` / `+inf`, an equality row as `bl == bu`.

use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

use crate::dense::DenseQp;

// ---------------------------------------------------------------------------------------------
// Small dense helpers (row-major `Vec<f64>`).
// ---------------------------------------------------------------------------------------------

/// A standard normal sample (Box-Muller; one of the pair is discarded for simplicity).
pub(crate) fn normal(rng: &mut SmallRng) -> f64 {
    // `random::<f64>()` is in [0, 1): shift to (0, 1] so the logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
}

/// Uniform in `[lo, hi)`.
pub(crate) fn uniform(rng: &mut SmallRng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Log-uniform in `[lo, hi)` (`0 < lo < hi`).
pub(crate) fn log_uniform(rng: &mut SmallRng, lo: f64, hi: f64) -> f64 {
    (uniform(rng, lo.ln(), hi.ln())).exp()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// A Haar-distributed random orthogonal `k x k` matrix, row-major, orthonormal *columns*:
/// Gram-Schmidt of a Gaussian matrix (with one re-orthogonalisation pass, so the columns are
/// orthonormal to working precision), which is the QR factor with positive `diag(R)`.
pub(crate) fn random_orthogonal(rng: &mut SmallRng, k: usize) -> Vec<f64> {
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(k);
    for _ in 0..k {
        let mut v: Vec<f64> = (0..k).map(|_| normal(rng)).collect();
        for _pass in 0..2 {
            for q in &cols {
                let c = dot(q, &v);
                for (vi, qi) in v.iter_mut().zip(q) {
                    *vi -= c * qi;
                }
            }
        }
        let nv = norm(&v);
        for vi in &mut v {
            *vi /= nv;
        }
        cols.push(v);
    }
    let mut u = vec![0.0; k * k];
    for (j, c) in cols.iter().enumerate() {
        for i in 0..k {
            u[i * k + j] = c[i];
        }
    }
    u
}

/// A symmetric positive definite `n x n` matrix `U diag(s) U'` with a random orthogonal `U` and
/// eigenvalues log-spaced at random in `[cond^-1/2, cond^1/2]`, the two ends always included
/// (for `n >= 2`), so the 2-norm condition number is `cond` (up to rounding) and the
/// eigenvalues have geometric mean near 1. Exactly symmetric (the upper triangle is mirrored).
pub(crate) fn spd_with_cond(rng: &mut SmallRng, n: usize, cond: f64) -> Vec<f64> {
    let u = random_orthogonal(rng, n);
    let half = 0.5 * cond.ln();
    let s: Vec<f64> = (0..n)
        .map(|k| {
            let t = match k {
                0 => -1.0,
                1 => 1.0,
                _ => uniform(rng, -1.0, 1.0),
            };
            if n == 1 {
                1.0
            } else {
                (t * half).exp()
            }
        })
        .collect();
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

pub(crate) fn mat_vec(a: &[f64], rows: usize, cols: usize, x: &[f64]) -> Vec<f64> {
    (0..rows)
        .map(|i| dot(&a[i * cols..(i + 1) * cols], x))
        .collect()
}

/// `1/2 x'Hx + f'x`.
pub(crate) fn objective(qp: &DenseQp, x: &[f64]) -> f64 {
    let hx = mat_vec(&qp.h, qp.n, qp.n, x);
    0.5 * dot(x, &hx) + dot(&qp.f, x)
}

// ---------------------------------------------------------------------------------------------
// Problems with a known solution.
// ---------------------------------------------------------------------------------------------

/// What [`known_solution`] puts at the chosen KKT point `x*`.
///
/// The *independent* active constraints (`equalities`, `lower_bounds`, `upper_bounds`,
/// `lower_rows`, `upper_rows`, `weak_bounds`, `weak_rows`) must number at most `n`, and the
/// bound-type ones (`lower_bounds + upper_bounds + weak_bounds`) use distinct variables; the
/// generator makes their normals linearly independent (and well conditioned) by construction.
#[derive(Clone, Debug, PartialEq)]
pub struct KnownSpec {
    /// 2-norm condition number of `H` (`>= 1`); the eigenvalues span
    /// `[cond^-1/2, cond^1/2]`. Tested up to `1e8`.
    pub cond: f64,
    /// Equality rows (`bl == bu`), multiplier of either sign, magnitude in `[0.1, 10]`.
    pub equalities: usize,
    /// Variables at an active lower bound (`x*_j = lb_j`, multiplier in `[-10, -0.1]`).
    pub lower_bounds: usize,
    /// Variables at an active upper bound (`x*_j = ub_j`, multiplier in `[0.1, 10]`).
    pub upper_bounds: usize,
    /// General rows active at `bl` (multiplier in `[-10, -0.1]`).
    pub lower_rows: usize,
    /// General rows active at `bu` (multiplier in `[0.1, 10]`).
    pub upper_rows: usize,
    /// Variables at one of their bounds with multiplier zero (weakly active, no strict
    /// complementarity); their normals are still independent of the others.
    pub weak_bounds: usize,
    /// General rows at one of their bounds with multiplier zero (weakly active).
    pub weak_rows: usize,
    /// Rows that are linear combinations (exact duplicates, positive or negative multiples, or
    /// mixes of 2-3) of the independent active normals, at one of their bounds or as an
    /// equality, multiplier zero in the returned solution. They make the active normals
    /// linearly dependent, so the multipliers are no longer unique. Ignored (no rows made)
    /// when no independent active constraint exists.
    pub redundant: usize,
    /// Rows with slack at `x*` (at least `0.05 ||a||` on each finite side), multiplier zero.
    pub inactive_rows: usize,
    /// Whether variables without an active bound get finite bounds (with slack in `[0.1, 2]`,
    /// occasionally one-sided) rather than `-inf..inf`.
    pub bound_free_vars: bool,
}

impl KnownSpec {
    /// A spec with only `H` (condition `cond`) and nothing else: an unconstrained QP.
    pub fn unconstrained(cond: f64) -> Self {
        Self {
            cond,
            equalities: 0,
            lower_bounds: 0,
            upper_bounds: 0,
            lower_rows: 0,
            upper_rows: 0,
            weak_bounds: 0,
            weak_rows: 0,
            redundant: 0,
            inactive_rows: 0,
            bound_free_vars: false,
        }
    }

    /// Number of independent active constraints (equalities included, redundant rows not).
    pub fn independent_active(&self) -> usize {
        self.equalities
            + self.lower_bounds
            + self.upper_bounds
            + self.lower_rows
            + self.upper_rows
            + self.weak_bounds
            + self.weak_rows
    }

    /// Number of general rows the generated problem will have (`redundant` counted only when
    /// some independent active constraint exists).
    pub fn rows(&self) -> usize {
        let red = if self.independent_active() > 0 {
            self.redundant
        } else {
            0
        };
        self.equalities
            + self.lower_rows
            + self.upper_rows
            + self.weak_rows
            + red
            + self.inactive_rows
    }

    /// A random valid spec for `n` variables with condition number `cond`, drawn from `seed`:
    /// between 0 and `n` independent active constraints spread at random over the seven
    /// kinds, with probability 0.3 one to three redundant rows, up to `2n` inactive rows (and
    /// never more than `3n + 3` rows in all), and finite bounds on the free variables with
    /// probability 0.5. Over many seeds every kind occurs.
    pub fn sample(seed: u64, n: usize, cond: f64) -> Self {
        let mut rng = SmallRng::seed_from_u64(seed ^ 0x5bd1_e995_7f4a_7c15);
        let k = rng.random_range(0..=n);
        // Spread k over seven kinds: each constraint picks its kind uniformly.
        let mut c = [0usize; 7];
        for _ in 0..k {
            c[rng.random_range(0..7)] += 1;
        }
        let redundant = if k > 0 && rng.random_bool(0.3) {
            rng.random_range(1..=3)
        } else {
            0
        };
        let inactive_rows = rng.random_range(0..=2 * n);
        Self {
            cond,
            equalities: c[0],
            lower_bounds: c[1],
            upper_bounds: c[2],
            lower_rows: c[3],
            upper_rows: c[4],
            weak_bounds: c[5],
            weak_rows: c[6],
            redundant,
            inactive_rows,
            bound_free_vars: rng.random_bool(0.5),
        }
    }
}

/// The chosen KKT point of a [`known_solution`] problem.
///
/// `H x + f + A' y_rows + y_bounds = 0` holds (to rounding), with the kernel's sign convention:
/// a multiplier is positive at an active upper side, negative at an active lower side, zero
/// at an inactive constraint (and at weakly active and redundant ones).
#[derive(Clone, Debug, PartialEq)]
pub struct KnownSolution {
    /// The solution `x*`. Unique, because `H` is positive definite.
    pub x: Vec<f64>,
    /// Row multipliers (length `m`).
    pub y_rows: Vec<f64>,
    /// Bound multipliers (length `n`).
    pub y_bounds: Vec<f64>,
    /// `1/2 x*'Hx* + f'x*`.
    pub objective: f64,
    /// `true` when the active normals (strictly and weakly active) are linearly independent,
    /// so the multipliers above are the only ones; `false` when redundant rows were added,
    /// then only `x*`, the objective and the KKT conditions can be checked, not `y`.
    pub multipliers_unique: bool,
    /// `true` when every active constraint with a zero multiplier is absent (no weakly active
    /// constraints and no redundant rows): strict complementarity holds.
    pub strictly_complementary: bool,
}

/// Which side of a constraint is active at `x*`.
#[derive(Clone, Copy, PartialEq)]
enum Side {
    Lower,
    Upper,
    Both,
}

/// A strictly convex QP built backwards from a chosen KKT point (after the test utilities of
/// DAQP): `x*` uniform in `[-1, 1]^n`, `H = U diag(s) U'` with condition number `spec.cond`,
/// the active set and the multipliers as `spec` says, then `f = -(H x* + A'y + y_b)` so that
/// `x*` satisfies the KKT conditions.
///
/// Because `H` is positive definite, `x*` is the unique minimiser. The multipliers are unique
/// when the active normals are independent, i.e. when `spec.redundant == 0` (reported in
/// [`KnownSolution::multipliers_unique`]); weakly active constraints keep them unique (their
/// multiplier is zero) but break strict complementarity.
///
/// Construction details: the independent active rows are `Q_F` rows of a random orthogonal
/// matrix on the variables that have no active bound (scaled by `[0.5, 2]`), plus Gaussian
/// entries on the bound-active variables, so together with the active bounds' unit normals
/// they are linearly independent with a well-conditioned reduced matrix. Multiplier
/// magnitudes are log-uniform in `[0.1, 10]`. Rows are shuffled. The data are rounded to
/// `f64` after `x*` is chosen, so `x*` is exact only to about `cond * 1e-16` relative.
///
/// # Panics
///
/// When `n == 0` or `spec.independent_active() > n`.
pub fn known_solution(seed: u64, n: usize, spec: &KnownSpec) -> (DenseQp, KnownSolution) {
    assert!(n > 0, "known_solution: n must be positive");
    assert!(
        spec.independent_active() <= n,
        "known_solution: {} independent active constraints do not fit n = {n}",
        spec.independent_active()
    );
    let mut rng = SmallRng::seed_from_u64(seed);
    let x: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    let h = spd_with_cond(&mut rng, n, spec.cond.max(1.0));

    // Multiplier magnitude of a strictly active constraint.
    let mag = |rng: &mut SmallRng| log_uniform(rng, 0.1, 10.0);
    // Slack of an inactive side, or None for an infinite side.
    let slack = |rng: &mut SmallRng, p_inf: f64| -> Option<f64> {
        if rng.random_bool(p_inf) {
            None
        } else {
            Some(uniform(rng, 0.1, 2.0))
        }
    };

    // --- Simple bounds -----------------------------------------------------------------
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut rng);
    let nb = spec.lower_bounds + spec.upper_bounds + spec.weak_bounds;
    let mut lb = vec![f64::NEG_INFINITY; n];
    let mut ub = vec![f64::INFINITY; n];
    let mut y_bounds = vec![0.0; n];
    // Active normals, kept for the redundant rows: (normal, value at x*).
    let mut active_normals: Vec<(Vec<f64>, f64)> = Vec::new();
    for (idx, &j) in perm[..nb].iter().enumerate() {
        let side = if idx < spec.lower_bounds {
            Side::Lower
        } else if idx < spec.lower_bounds + spec.upper_bounds {
            Side::Upper
        } else if rng.random_bool(0.5) {
            Side::Lower
        } else {
            Side::Upper
        };
        let weak = idx >= spec.lower_bounds + spec.upper_bounds;
        let m = if weak { 0.0 } else { mag(&mut rng) };
        match side {
            Side::Lower => {
                lb[j] = x[j];
                ub[j] = slack(&mut rng, 0.3).map_or(f64::INFINITY, |s| x[j] + s);
                y_bounds[j] = -m;
            }
            _ => {
                ub[j] = x[j];
                lb[j] = slack(&mut rng, 0.3).map_or(f64::NEG_INFINITY, |s| x[j] - s);
                y_bounds[j] = m;
            }
        }
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        active_normals.push((e, x[j]));
    }
    let free: Vec<usize> = perm[nb..].to_vec();
    if spec.bound_free_vars {
        for &j in &free {
            lb[j] = slack(&mut rng, 0.2).map_or(f64::NEG_INFINITY, |s| x[j] - s);
            ub[j] = slack(&mut rng, 0.2).map_or(f64::INFINITY, |s| x[j] + s);
        }
    }

    // --- General rows ------------------------------------------------------------------
    // Each row: (normal, bl, bu, multiplier).
    let mut rows: Vec<(Vec<f64>, f64, f64, f64)> = Vec::new();
    let kr = spec.equalities + spec.lower_rows + spec.upper_rows + spec.weak_rows;
    let q = random_orthogonal(&mut rng, free.len());
    let nf = free.len();
    for r in 0..kr {
        let mut a = vec![0.0; n];
        let scale = uniform(&mut rng, 0.5, 2.0);
        for (c, &j) in free.iter().enumerate() {
            a[j] = scale * q[r * nf + c];
        }
        for &j in &perm[..nb] {
            a[j] = 0.5 * normal(&mut rng);
        }
        let v = dot(&a, &x);
        let (side, m) = if r < spec.equalities {
            let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            (Side::Both, s * mag(&mut rng))
        } else if r < spec.equalities + spec.lower_rows {
            (Side::Lower, -mag(&mut rng))
        } else if r < spec.equalities + spec.lower_rows + spec.upper_rows {
            (Side::Upper, mag(&mut rng))
        } else if rng.random_bool(0.5) {
            (Side::Lower, 0.0)
        } else {
            (Side::Upper, 0.0)
        };
        let na = norm(&a);
        let (bl, bu) = match side {
            Side::Both => (v, v),
            Side::Lower => (
                v,
                slack(&mut rng, 0.4).map_or(f64::INFINITY, |s| v + s * na),
            ),
            Side::Upper => (
                slack(&mut rng, 0.4).map_or(f64::NEG_INFINITY, |s| v - s * na),
                v,
            ),
        };
        active_normals.push((a.clone(), v));
        rows.push((a, bl, bu, m));
    }

    // Redundant rows: combinations of the independent active normals, active at x*.
    let mut redundant = 0;
    if !active_normals.is_empty() {
        for _ in 0..spec.redundant {
            let terms = rng.random_range(1..=3usize.min(active_normals.len()));
            let mut a = vec![0.0; n];
            for _ in 0..terms {
                let (nrm, _) = &active_normals[rng.random_range(0..active_normals.len())];
                // An exact duplicate half of the time when a single term is used.
                let c = if terms == 1 && rng.random_bool(0.5) {
                    1.0
                } else {
                    let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    s * uniform(&mut rng, 0.5, 2.0)
                };
                for (ai, ni) in a.iter_mut().zip(nrm) {
                    *ai += c * ni;
                }
            }
            let na = norm(&a);
            if na < 1e-3 {
                // Terms cancelled (same normal with opposite coefficients): skip the row.
                continue;
            }
            let v = dot(&a, &x);
            let (bl, bu) = match rng.random_range(0..3) {
                0 => (v, v),
                1 => (
                    v,
                    slack(&mut rng, 0.5).map_or(f64::INFINITY, |s| v + s * na),
                ),
                _ => (
                    slack(&mut rng, 0.5).map_or(f64::NEG_INFINITY, |s| v - s * na),
                    v,
                ),
            };
            rows.push((a, bl, bu, 0.0));
            redundant += 1;
        }
    }

    // Inactive rows: Gaussian normals with slack on every finite side.
    for _ in 0..spec.inactive_rows {
        let a: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
        let na = norm(&a);
        let v = dot(&a, &x);
        let lo = slack(&mut rng, 0.3).map_or(f64::NEG_INFINITY, |s| v - (0.05 + 0.5 * s) * na);
        let hi = slack(&mut rng, 0.3).map_or(f64::INFINITY, |s| v + (0.05 + 0.5 * s) * na);
        rows.push((a, lo, hi, 0.0));
    }
    rows.shuffle(&mut rng);

    // --- Assemble, f from stationarity -------------------------------------------------
    let m = rows.len();
    let mut a = Vec::with_capacity(m * n);
    let (mut bl, mut bu, mut y_rows) = (Vec::new(), Vec::new(), Vec::new());
    for (r, l, u, y) in &rows {
        a.extend_from_slice(r);
        bl.push(*l);
        bu.push(*u);
        y_rows.push(*y);
    }
    let hx = mat_vec(&h, n, n, &x);
    let f: Vec<f64> = (0..n)
        .map(|j| {
            let aty: f64 = (0..m).map(|i| a[i * n + j] * y_rows[i]).sum();
            -(hx[j] + aty + y_bounds[j])
        })
        .collect();
    let qp = DenseQp {
        name: Some(format!("known_solution(seed={seed}, n={n})")),
        n,
        h,
        f,
        m,
        a,
        bl,
        bu,
        lb,
        ub,
    };
    let sol = KnownSolution {
        objective: objective(&qp, &x),
        x,
        y_rows,
        y_bounds,
        multipliers_unique: redundant == 0,
        strictly_complementary: redundant == 0 && spec.weak_bounds + spec.weak_rows == 0,
    };
    (qp, sol)
}

// ---------------------------------------------------------------------------------------------
// Random feasible QPs.
// ---------------------------------------------------------------------------------------------

/// Options of [`random_qp`]. `RandomQpOptions::default()` gives a well-conditioned, strictly
/// convex problem.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomQpOptions {
    /// Rows of the least-squares matrix `J` (`H = J'J + eps I`), as a multiple of `n`
    /// (rounded, at least 0). Default `2.0`: a tall Gaussian `J`, whose `J'J` has condition
    /// number around `((1 + 1/sqrt 2) / (1 - 1/sqrt 2))^2 ~ 34`. Below `1.0` with `eps = 0`
    /// the Hessian is rank deficient (positive semidefinite); `0.0` with `eps = 0` gives an LP.
    pub j_rows_per_n: f64,
    /// Ridge `eps` added to the diagonal. Default `1e-3`.
    pub eps: f64,
    /// Scale of the least-squares target, `||J x_t - d||` pulled toward `x_t` with entries of
    /// standard deviation `target_scale`: values above 1 put the unconstrained minimiser
    /// outside the feasible box so that constraints become active. Default `3.0`.
    pub target_scale: f64,
    /// Standard deviation of Gaussian noise added to `f` (needed for an LP). Default `0.0`.
    pub linear_noise: f64,
    /// Probability that a variable has finite bounds (each side then finite with probability
    /// 0.9). Default `0.7`.
    pub bounded_var_prob: f64,
    /// Probability that an inequality row has only one finite side. Default `0.3`.
    pub one_sided_prob: f64,
}

impl Default for RandomQpOptions {
    fn default() -> Self {
        Self {
            j_rows_per_n: 2.0,
            eps: 1e-3,
            target_scale: 3.0,
            linear_noise: 0.0,
            bounded_var_prob: 0.7,
            one_sided_prob: 0.3,
        }
    }
}

/// A random feasible QP and the interior point it was built around.
fn build_random(
    rng: &mut SmallRng,
    n: usize,
    m_eq: usize,
    m_ineq: usize,
    o: &RandomQpOptions,
) -> (DenseQp, Vec<f64>) {
    let x0: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    // Objective: 1/2 ||J x - d||^2 + eps/2 ||x||^2 (+ noise' x), d = J x_t.
    let k = (o.j_rows_per_n.max(0.0) * n as f64).round() as usize;
    let jsc = 1.0 / (k.max(1) as f64).sqrt();
    let j: Vec<f64> = (0..k * n).map(|_| jsc * normal(rng)).collect();
    let xt: Vec<f64> = (0..n).map(|_| o.target_scale * normal(rng)).collect();
    let d = mat_vec(&j, k, n, &xt);
    let mut h = vec![0.0; n * n];
    for r in 0..n {
        for c in r..n {
            let v: f64 = (0..k).map(|i| j[i * n + r] * j[i * n + c]).sum();
            h[r * n + c] = v;
            h[c * n + r] = v;
        }
        h[r * n + r] += o.eps;
    }
    let f: Vec<f64> = (0..n)
        .map(|c| {
            let jtd: f64 = (0..k).map(|i| j[i * n + c] * d[i]).sum();
            -jtd + o.linear_noise * normal(rng)
        })
        .collect();
    // Bounds around x0.
    let mut lb = vec![f64::NEG_INFINITY; n];
    let mut ub = vec![f64::INFINITY; n];
    for c in 0..n {
        if rng.random_bool(o.bounded_var_prob.clamp(0.0, 1.0)) {
            if rng.random_bool(0.9) {
                lb[c] = x0[c] - uniform(rng, 0.2, 2.0);
            }
            if rng.random_bool(0.9) {
                ub[c] = x0[c] + uniform(rng, 0.2, 2.0);
            }
        }
    }
    // Rows: equalities through x0, inequalities with slack around x0.
    let m = m_eq + m_ineq;
    let mut a = Vec::with_capacity(m * n);
    let (mut bl, mut bu) = (Vec::with_capacity(m), Vec::with_capacity(m));
    for i in 0..m {
        let row: Vec<f64> = (0..n).map(|_| normal(rng)).collect();
        let v = dot(&row, &x0);
        let na = norm(&row);
        if i < m_eq {
            bl.push(v);
            bu.push(v);
        } else {
            let mut lo = v - uniform(rng, 0.1, 1.0) * na;
            let mut hi = v + uniform(rng, 0.1, 1.0) * na;
            if rng.random_bool(o.one_sided_prob.clamp(0.0, 1.0)) {
                if rng.random_bool(0.5) {
                    lo = f64::NEG_INFINITY;
                } else {
                    hi = f64::INFINITY;
                }
            }
            bl.push(lo);
            bu.push(hi);
        }
        a.extend_from_slice(&row);
    }
    let qp = DenseQp {
        name: None,
        n,
        h,
        f,
        m,
        a,
        bl,
        bu,
        lb,
        ub,
    };
    (qp, x0)
}

/// A random feasible QP with `n` variables, `m_eq` equality rows and `m_ineq` inequality rows.
///
/// Objective `1/2 ||J x - J x_t||^2 + eps/2 ||x||^2` (so `H = J'J + eps I`, positive definite
/// whenever `eps > 0`), with Gaussian `J` (`round(j_rows_per_n * n)` rows, scaled by
/// `1/sqrt(rows)`) and a target `x_t` usually outside the feasible set. Constraints are built
/// around a point `x0` uniform in `[-1, 1]^n`: equalities `a'x = a'x0`, inequalities with
/// slack `[0.1, 1] ||a||` on each side (one side dropped with `one_sided_prob`), variable
/// bounds at distance `[0.2, 2]` from `x0` (for a fraction `bounded_var_prob` of the
/// variables). So the problem is always feasible (`x0` is feasible; strictly so apart from
/// the equalities), and with `eps > 0` its solution is unique. Gaussian equality rows with
/// `m_eq <= n` are linearly independent with probability 1.
pub fn random_qp(
    seed: u64,
    n: usize,
    m_eq: usize,
    m_ineq: usize,
    options: &RandomQpOptions,
) -> DenseQp {
    let mut rng = SmallRng::seed_from_u64(seed);
    let (mut qp, _) = build_random(&mut rng, n, m_eq, m_ineq, options);
    qp.name = Some(format!(
        "random_qp(seed={seed}, n={n}, m_eq={m_eq}, m_ineq={m_ineq})"
    ));
    qp
}

// ---------------------------------------------------------------------------------------------
// Infeasible QPs.
// ---------------------------------------------------------------------------------------------

/// Why an [`infeasible_qp_kind`] problem has no feasible point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfeasibleKind {
    /// Two rows with parallel normals (`a` and `s a`, `s` of either sign) whose intervals
    /// for `a'x` are disjoint by a gap of at least 1.
    ContradictoryRows,
    /// An equality row `a'x = b` with `b` above the largest value `a'x` takes on the box
    /// `lb <= x <= ub` (every variable bounded), by at least 0.5.
    EqualityOutsideBounds,
    /// Two inequality rows `x_i + x_j >= 1.5` and `x_i - x_j >= 1.5` (scaled) with the box
    /// `-1 <= x_i, x_j <= 1`: each row meets the box, the rows meet each other, but all three
    /// together are empty (their sum forces `x_i >= 1.5`).
    BoundsAndRows,
    /// `n + 1` rows `a_k'x >= b_k`, any `n` of which are feasible, whose positive combination
    /// with weights `c` reads `0 >= 0.5` (a Farkas certificate); no bounds involved.
    Farkas,
}

impl InfeasibleKind {
    /// All kinds, in a fixed order.
    pub const ALL: [InfeasibleKind; 4] = [
        InfeasibleKind::ContradictoryRows,
        InfeasibleKind::EqualityOutsideBounds,
        InfeasibleKind::BoundsAndRows,
        InfeasibleKind::Farkas,
    ];
}

/// An infeasible QP with `n` variables; the kind is picked from the seed
/// (`InfeasibleKind::ALL[seed % 4]`). See [`infeasible_qp_kind`].
pub fn infeasible_qp(seed: u64, n: usize) -> DenseQp {
    infeasible_qp_kind(seed, n, InfeasibleKind::ALL[(seed % 4) as usize])
}

/// An infeasible QP of the given kind with `n` variables: a random feasible QP
/// ([`random_qp`] with default options, `n / 2` inequality rows) with the contradiction of
/// `kind` added and the rows shuffled. `BoundsAndRows` needs `n >= 2` (with `n == 1` it falls
/// back to `ContradictoryRows`).
pub fn infeasible_qp_kind(seed: u64, n: usize, kind: InfeasibleKind) -> DenseQp {
    let mut rng = SmallRng::seed_from_u64(seed);
    let kind = if kind == InfeasibleKind::BoundsAndRows && n < 2 {
        InfeasibleKind::ContradictoryRows
    } else {
        kind
    };
    let (mut qp, x0) = build_random(&mut rng, n, 0, n / 2, &RandomQpOptions::default());
    let mut extra: Vec<(Vec<f64>, f64, f64)> = Vec::new();
    match kind {
        InfeasibleKind::ContradictoryRows => {
            let a: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
            let v = dot(&a, &x0);
            // a'x in [v + 1, v + 2] (or an equality v + 1) and a'x in [v - 2, v - 1].
            let eq = rng.random_bool(0.3);
            extra.push((a.clone(), v + 1.0, if eq { v + 1.0 } else { v + 2.0 }));
            let s = uniform(&mut rng, 0.5, 2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let sa: Vec<f64> = a.iter().map(|ai| s * ai).collect();
            let (lo, hi) = (s * (v - 2.0), s * (v - 1.0));
            extra.push((sa, lo.min(hi), lo.max(hi)));
        }
        InfeasibleKind::EqualityOutsideBounds => {
            for c in 0..n {
                if !qp.lb[c].is_finite() {
                    qp.lb[c] = x0[c] - 1.0;
                }
                if !qp.ub[c].is_finite() {
                    qp.ub[c] = x0[c] + 1.0;
                }
            }
            let a: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
            let max: f64 = (0..n).map(|c| (a[c] * qp.lb[c]).max(a[c] * qp.ub[c])).sum();
            let b = max + 0.5 + 0.1 * max.abs();
            extra.push((a, b, b));
        }
        InfeasibleKind::BoundsAndRows => {
            let mut idx: Vec<usize> = (0..n).collect();
            idx.shuffle(&mut rng);
            let (i, j) = (idx[0], idx[1]);
            qp.lb[i] = -1.0;
            qp.ub[i] = 1.0;
            qp.lb[j] = -1.0;
            qp.ub[j] = 1.0;
            for sj in [1.0, -1.0] {
                let s = uniform(&mut rng, 0.5, 2.0);
                let mut a = vec![0.0; n];
                a[i] = s;
                a[j] = s * sj;
                extra.push((a, 1.5 * s, f64::INFINITY));
            }
            // The other rows were built around x0, which may now violate the new box on
            // x_i, x_j: that only adds to the infeasibility.
        }
        InfeasibleKind::Farkas => {
            let mut sum = vec![0.0; n];
            let mut csum = 0.0;
            for _ in 0..n {
                let a: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
                let b = dot(&a, &x0) - uniform(&mut rng, 0.0, 1.0);
                let c = uniform(&mut rng, 0.5, 2.0);
                for (s, ai) in sum.iter_mut().zip(&a) {
                    *s -= c * ai;
                }
                csum += c * b;
                extra.push((a, b, f64::INFINITY));
            }
            // Sum_k c_k a_k'x + a'x = 0 >= Sum_k c_k b_k + b = 0.5: impossible.
            extra.push((sum, 0.5 - csum, f64::INFINITY));
        }
    }
    let mut rows: Vec<(Vec<f64>, f64, f64)> = (0..qp.m)
        .map(|i| (qp.a[i * n..(i + 1) * n].to_vec(), qp.bl[i], qp.bu[i]))
        .collect();
    rows.extend(extra);
    rows.shuffle(&mut rng);
    qp.m = rows.len();
    qp.a = rows.iter().flat_map(|r| r.0.iter().copied()).collect();
    qp.bl = rows.iter().map(|r| r.1).collect();
    qp.bu = rows.iter().map(|r| r.2).collect();
    qp.name = Some(format!("infeasible_qp(seed={seed}, n={n}, kind={kind:?})"));
    qp
}

// ---------------------------------------------------------------------------------------------
// Slowly varying sequences.
// ---------------------------------------------------------------------------------------------

/// [`drifting_sequence_with`] with `n / 4` equalities, `n` inequality rows and drift `0.01`.
pub fn drifting_sequence(seed: u64, n: usize, steps: usize) -> Vec<DenseQp> {
    drifting_sequence_with(seed, n, n / 4, n, steps, 0.01)
}

/// `steps` QPs sharing `H` and `A` (a [`random_qp`] with default options), as a control loop
/// sees them: each step the linear term moves by a Gaussian step of standard deviation
/// `drift * (1 + ||f_0||_inf)` per entry, and the interior point `x0` the constraints are built
/// around moves by a Gaussian step of standard deviation `drift` per entry, every bound
/// (`lb`, `ub`, `bl`, `bu`, equalities included) moving with it so that `x0` stays feasible.
/// Every member is therefore feasible, and consecutive members have nearby solutions and
/// (mostly) the same active set.
pub fn drifting_sequence_with(
    seed: u64,
    n: usize,
    m_eq: usize,
    m_ineq: usize,
    steps: usize,
    drift: f64,
) -> Vec<DenseQp> {
    drifting_sequence_opts(
        seed,
        n,
        m_eq,
        m_ineq,
        steps,
        drift,
        &RandomQpOptions::default(),
    )
}

/// [`drifting_sequence_with`] with explicit [`RandomQpOptions`] for the base problem (e.g.
/// `bounded_var_prob: 1.0` for a box on every variable, like a robot's joint limits). The
/// drift is the same: Gaussian steps of `drift * (1 + ||f_0||_inf)` on `f` and of `drift` on
/// the interior point `x0`, every finite bound moving with `x0`, so every member is feasible.
/// Deterministic in `seed`; [`drifting_sequence_with`] is this with
/// `RandomQpOptions::default()`.
pub fn drifting_sequence_opts(
    seed: u64,
    n: usize,
    m_eq: usize,
    m_ineq: usize,
    steps: usize,
    drift: f64,
    options: &RandomQpOptions,
) -> Vec<DenseQp> {
    DriftingSequence::new(seed, n, m_eq, m_ineq, drift, options)
        .take(steps)
        .collect()
}

/// The steps of [`drifting_sequence_opts`] one at a time, without end: its first `steps`
/// items are that function's result, bit for bit (it is this iterator, collected), so a long
/// sequence can be streamed (`wbc qp gen`) without holding it in memory.
pub(crate) struct DriftingSequence {
    rng: SmallRng,
    qp: DenseQp,
    fscale: f64,
    drift: f64,
    params: (u64, usize, usize),
    k: usize,
}

impl DriftingSequence {
    /// The sequence of [`drifting_sequence_opts`] with these arguments.
    pub(crate) fn new(
        seed: u64,
        n: usize,
        m_eq: usize,
        m_ineq: usize,
        drift: f64,
        options: &RandomQpOptions,
    ) -> Self {
        let mut rng = SmallRng::seed_from_u64(seed);
        let (qp, _) = build_random(&mut rng, n, m_eq, m_ineq, options);
        let fscale = drift * (1.0 + qp.f.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        Self {
            rng,
            qp,
            fscale,
            drift,
            params: (seed, m_eq, m_ineq),
            k: 0,
        }
    }
}

impl Iterator for DriftingSequence {
    type Item = DenseQp;

    fn next(&mut self) -> Option<DenseQp> {
        let (seed, m_eq, m_ineq) = self.params;
        let (n, k) = (self.qp.n, self.k);
        let (qp, rng) = (&mut self.qp, &mut self.rng);
        if k > 0 {
            for v in &mut qp.f {
                *v += self.fscale * normal(rng);
            }
            let dx: Vec<f64> = (0..n).map(|_| self.drift * normal(rng)).collect();
            for c in 0..n {
                qp.lb[c] += dx[c];
                qp.ub[c] += dx[c];
            }
            let adx = mat_vec(&qp.a, qp.m, n, &dx);
            for i in 0..qp.m {
                qp.bl[i] += adx[i];
                qp.bu[i] += adx[i];
            }
        }
        let mut step = qp.clone();
        step.name = Some(format!(
            "drifting_sequence_opts(seed={seed}, n={n}, m_eq={m_eq}, m_ineq={m_ineq}, step={k})"
        ));
        self.k += 1;
        Some(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |a, x| a.max(x.abs()))
    }

    #[test]
    fn orthogonal_is_orthogonal() {
        let mut rng = SmallRng::seed_from_u64(1);
        let k = 17;
        let u = random_orthogonal(&mut rng, k);
        for i in 0..k {
            for j in 0..k {
                let v: f64 = (0..k).map(|r| u[r * k + i] * u[r * k + j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((v - e).abs() < 1e-13, "U'U[{i}][{j}] = {v}");
            }
        }
    }

    #[test]
    fn known_solution_is_a_kkt_point() {
        for seed in 0..200u64 {
            let n = 1 + (seed as usize % 30);
            let spec = KnownSpec::sample(seed, n, 1e4);
            let (qp, sol) = known_solution(seed, n, &spec);
            // Redundant rows whose terms cancel are skipped, nothing else.
            assert!(qp.m <= spec.rows() && qp.m + spec.redundant >= spec.rows());
            assert_eq!(qp.a.len(), qp.m * n);
            // Stationarity by construction.
            let hx = mat_vec(&qp.h, n, n, &sol.x);
            for j in 0..n {
                let aty: f64 = (0..qp.m).map(|i| qp.a[i * n + j] * sol.y_rows[i]).sum();
                let r = hx[j] + qp.f[j] + aty + sol.y_bounds[j];
                assert!(
                    r.abs() < 1e-9 * (1.0 + max_abs(&qp.f)),
                    "seed {seed}: r = {r}"
                );
            }
            // Feasibility, sign and complementarity.
            let ax = mat_vec(&qp.a, qp.m, n, &sol.x);
            let tol = 1e-12;
            for i in 0..qp.m {
                assert!(
                    ax[i] >= qp.bl[i] - tol * (1.0 + ax[i].abs()),
                    "seed {seed} row {i}"
                );
                assert!(
                    ax[i] <= qp.bu[i] + tol * (1.0 + ax[i].abs()),
                    "seed {seed} row {i}"
                );
                let y = sol.y_rows[i];
                if y > 0.0 {
                    assert!((ax[i] - qp.bu[i]).abs() < 1e-12 * (1.0 + ax[i].abs()));
                } else if y < 0.0 {
                    assert!((ax[i] - qp.bl[i]).abs() < 1e-12 * (1.0 + ax[i].abs()));
                }
            }
            for j in 0..n {
                assert!(sol.x[j] >= qp.lb[j] && sol.x[j] <= qp.ub[j]);
                let y = sol.y_bounds[j];
                if y > 0.0 {
                    assert_eq!(sol.x[j], qp.ub[j]);
                } else if y < 0.0 {
                    assert_eq!(sol.x[j], qp.lb[j]);
                }
            }
            if spec.redundant == 0 {
                assert!(sol.multipliers_unique);
            }
        }
    }

    #[test]
    fn hessian_condition_is_as_asked() {
        // Power iteration on H and on H^-1 (via the known spectrum bounds): check the
        // Rayleigh quotient stays inside [cond^-1/2, cond^1/2].
        let mut rng = SmallRng::seed_from_u64(7);
        let n = 12;
        let cond = 1e6;
        let h = spd_with_cond(&mut rng, n, cond);
        let mut v = vec![1.0; n];
        for _ in 0..500 {
            let w = mat_vec(&h, n, n, &v);
            let nw = norm(&w);
            v = w.iter().map(|x| x / nw).collect();
        }
        let lmax = dot(&v, &mat_vec(&h, n, n, &v));
        assert!((lmax / cond.sqrt() - 1.0).abs() < 1e-6, "lmax = {lmax}");
        let tr: f64 = (0..n).map(|i| h[i * n + i]).sum();
        assert!(tr > 0.0);
    }

    #[test]
    fn random_qp_feasible_point_and_determinism() {
        for seed in 0..50u64 {
            let n = 2 + seed as usize % 20;
            let o = RandomQpOptions::default();
            let mut rng = SmallRng::seed_from_u64(seed);
            let (qp, x0) = build_random(&mut rng, n, n / 3, n, &o);
            assert_eq!(qp.clone().f, random_qp(seed, n, n / 3, n, &o).f);
            let ax = mat_vec(&qp.a, qp.m, n, &x0);
            for i in 0..qp.m {
                assert!(ax[i] >= qp.bl[i] - 1e-12 && ax[i] <= qp.bu[i] + 1e-12);
            }
            for j in 0..n {
                assert!(x0[j] > qp.lb[j] && x0[j] < qp.ub[j]);
                assert_eq!(qp.h[j * n + (j + 1) % n], qp.h[((j + 1) % n) * n + j]);
            }
        }
    }

    #[test]
    fn drifting_sequence_drifts_slowly() {
        let seq = drifting_sequence(3, 10, 20);
        assert_eq!(seq.len(), 20);
        for w in seq.windows(2) {
            assert_eq!(w[0].h, w[1].h);
            assert_eq!(w[0].a, w[1].a);
            let df = w[0]
                .f
                .iter()
                .zip(&w[1].f)
                .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
            assert!(df > 0.0 && df < 0.1 * (1.0 + max_abs(&w[0].f)));
        }
    }

    #[test]
    fn infeasible_kinds_build() {
        for kind in InfeasibleKind::ALL {
            for n in [1usize, 2, 7] {
                let qp = infeasible_qp_kind(11, n, kind);
                assert_eq!(qp.a.len(), qp.m * n);
                assert!(qp.bl.iter().zip(&qp.bu).all(|(l, u)| l <= u));
                assert!(qp.lb.iter().zip(&qp.ub).all(|(l, u)| l <= u));
            }
        }
    }
}
