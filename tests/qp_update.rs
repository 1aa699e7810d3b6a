//! `QpSolver::solve_update` (the warm start that keeps the factors of `H` and of the working
//! set when only `f` and the bounds change) against `solve_warm` and `solve`, the two paths
//! that factor afresh.
//!
//! Asserted, on the drifting sequences of the QP benchmark families
//! ([`wbc_host::bench_families`]: `H` and `A` fixed along a sequence, `f` and the bounds
//! drifting), f64 and f32:
//! - every step `Optimal` on both paths, with no more working-set changes on the kept path
//!   than on `solve_warm` (issue 11: no problem may take more), and the same `x` as a cold
//!   solve to [`x_tol`];
//! - a caller that breaks the promise (`H` scaled, a working-set member's row tilted, an
//!   equality opened into an inequality, the sizes changed) still gets the cold solve's answer
//!   and status: the kept attempt fails its KKT certificate on the actual data and the solve
//!   is repeated as `solve_warm`;
//! - `set_working_set` and `clear_working_set` drop the kept factors.

use wbc_host::bench_families::{Size, N40, N8};
use wbc_host::dense::DenseQp;
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};
use wbc_kernel::Real;

const N: usize = 40;
const M: usize = 80;

/// `qp` in a boxed kernel problem of scalar `T`.
fn load<T: Real>(qp: &DenseQp) -> Box<QpProblem<T, N, M>> {
    let mut p = Box::new(QpProblem::<T, N, M>::empty());
    qp.fill_kernel(&mut *p)
        .expect("the family fits the capacity");
    p
}

/// Agreement of two certified solutions of the same strictly convex QP (`H = J'J + 1e-3 I`,
/// unique minimiser), relative to `1 + ||x||_inf`: each meets the KKT conditions to
/// `kkt_tol` (1e-8 in f64, 1e-4 in f32) relative to the size of the gradient's terms, and an
/// error `e` in the gradient moves `x` by up to `||H^-1|| e`, i.e. `1e3 e` for `H`'s smallest
/// eigenvalue `1e-3`, less on the members' subspace: `1e3 kkt_tol` bounds the distance.
fn x_tol<T: Real>() -> f64 {
    1e3 * Settings::<T>::default().kkt_tol.to_f64()
}

fn max_diff<T: Real>(a: &[T], b: &[T]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0, |m, (x, y)| m.max((x.to_f64() - y.to_f64()).abs()))
}

fn max_abs<T: Real>(a: &[T]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.to_f64().abs()))
}

/// One family's drifting sequences on both paths, and a cold solve for reference.
fn sequences_agree<T: Real>(size: Size, sequences: u64, steps: usize) {
    let s = Settings::<T>::default();
    let (mut warm, mut kept, mut cold) = (
        Box::new(QpSolver::<T, N, M>::new()),
        Box::new(QpSolver::<T, N, M>::new()),
        Box::new(QpSolver::<T, N, M>::new()),
    );
    let (mut warm_total, mut kept_total) = (0u32, 0u32);
    for k in 0..sequences {
        warm.clear_working_set();
        kept.clear_working_set();
        for (step, qp) in size
            .drift_sequence(size.drift_seed(k), steps)
            .iter()
            .enumerate()
        {
            let p = load::<T>(qp);
            let w = warm.solve_warm(&p, &s);
            let u = kept.solve_update(&p, &s);
            let c = cold.solve(&p, &s);
            let at = format!("{} sequence {k} step {step}", size.label);
            assert_eq!(w.status, Status::Optimal, "{at}: solve_warm");
            assert_eq!(u.status, Status::Optimal, "{at}: solve_update");
            assert_eq!(c.status, Status::Optimal, "{at}: solve");
            assert!(
                u.iterations <= w.iterations,
                "{at}: solve_update took {} working-set changes, solve_warm {}",
                u.iterations,
                w.iterations
            );
            let d = max_diff(kept.solution(), cold.solution());
            let scale = 1.0 + max_abs(cold.solution());
            assert!(
                d <= x_tol::<T>() * scale,
                "{at}: |x_update - x_cold| = {d:e} (tolerance {:e})",
                x_tol::<T>() * scale
            );
            warm_total += w.iterations;
            kept_total += u.iterations;
        }
    }
    // The sequences do move the working set (else the kept path would only be tested at
    // zero iterations).
    assert!(kept_total > 0 && warm_total > 0);
}

#[test]
fn update_agrees_with_warm_and_cold_along_the_n8_sequences() {
    sequences_agree::<f64>(N8, 8, 32);
    sequences_agree::<f32>(N8, 8, 32);
}

#[test]
fn update_agrees_with_warm_and_cold_along_the_n40_sequences() {
    sequences_agree::<f64>(N40, 4, 32);
    sequences_agree::<f32>(N40, 2, 32);
}

/// After an optimal solve of step 0, `change` breaks the promise on step 1's data; the
/// kept-factor solve must still answer as a cold solve does.
fn broken_promise<T: Real>(what: &str, change: impl Fn(&mut DenseQp, &QpSolver<T, N, M>)) {
    let s = Settings::<T>::default();
    let seq = N8.drift_sequence(N8.drift_seed(3), 2);
    let mut kept = Box::new(QpSolver::<T, N, M>::new());
    let mut cold = Box::new(QpSolver::<T, N, M>::new());
    assert_eq!(
        kept.solve_update(&load::<T>(&seq[0]), &s).status,
        Status::Optimal
    );
    assert!(
        !kept.working_set().is_empty(),
        "{what}: the test needs members"
    );
    let mut qp = seq[1].clone();
    change(&mut qp, &kept);
    let p = load::<T>(&qp);
    let u = kept.solve_update(&p, &s);
    let c = cold.solve(&p, &s);
    assert_eq!(u.status, c.status, "{what}: status");
    if c.status == Status::Optimal {
        let d = max_diff(kept.solution(), cold.solution());
        let tol = x_tol::<T>() * (1.0 + max_abs(cold.solution()));
        assert!(d <= tol, "{what}: |x_update - x_cold| = {d:e} > {tol:e}");
        // The answer itself holds on the changed data.
        let x: Vec<f64> = kept.solution().iter().map(|v| v.to_f64()).collect();
        let viol = qp.max_violation(&x);
        assert!(
            viol <= 1e3 * Settings::<T>::default().primal_tol.to_f64() * (1.0 + max_abs(&x)),
            "{what}: violation {viol:e} on the changed data"
        );
    }
}

/// The row of the first working-set member that is a row (not a bound).
fn member_row<T: Real>(qp: &DenseQp, solver: &QpSolver<T, N, M>) -> usize {
    solver
        .working_set()
        .iter()
        .map(|c| c.id as usize)
        .find(|&id| id >= qp.n)
        .map(|id| id - qp.n)
        .expect("a row in the working set")
}

fn broken_promises<T: Real>() {
    broken_promise::<T>("H scaled by 3", |qp, _| {
        for v in &mut qp.h {
            *v *= 3.0;
        }
    });
    broken_promise::<T>("H's diagonal raised", |qp, _| {
        for i in 0..qp.n {
            qp.h[i * qp.n + i] += 0.5;
        }
    });
    broken_promise::<T>("a member row tilted", |qp, solver| {
        let i = member_row(qp, solver);
        let n = qp.n;
        for j in 0..n {
            qp.a[i * n + j] += 0.3 * ((j % 3) as f64 - 1.0);
        }
    });
    broken_promise::<T>("an equality opened", |qp, solver| {
        let i = member_row(qp, solver);
        qp.bu[i] += 1.0;
    });
    broken_promise::<T>("the objective reversed", |qp, _| {
        for v in &mut qp.f {
            *v *= -10.0;
        }
    });
}

#[test]
fn a_broken_promise_gets_the_cold_answer() {
    broken_promises::<f64>();
    broken_promises::<f32>();
}

#[test]
fn other_sizes_and_an_infeasible_step_are_solved_afresh() {
    let s = Settings::<f64>::default();
    let seq = N8.drift_sequence(N8.drift_seed(1), 2);
    let mut kept = Box::new(QpSolver::<f64, N, M>::new());
    let mut cold = Box::new(QpSolver::<f64, N, M>::new());
    assert_eq!(
        kept.solve_update(&load::<f64>(&seq[0]), &s).status,
        Status::Optimal
    );
    // Another size: a different problem altogether.
    let other = N40.drift_sequence(N40.drift_seed(0), 1).remove(0);
    let p = load::<f64>(&other);
    assert_eq!(kept.solve_update(&p, &s).status, Status::Optimal);
    cold.solve(&p, &s);
    let tol = x_tol::<f64>() * (1.0 + max_abs(cold.solution()));
    assert!(max_diff(kept.solution(), cold.solution()) <= tol);
    // An infeasible step (a row's interval moved beyond a contradicting copy of itself).
    let mut bad = other.clone();
    let n = bad.n;
    let row: Vec<f64> = bad.a[(bad.m - 1) * n..].to_vec();
    bad.a[(bad.m - 2) * n..(bad.m - 1) * n].copy_from_slice(&row);
    let (lo, hi) = (bad.bl[bad.m - 1], bad.bu[bad.m - 1]);
    let beyond = if hi.is_finite() { hi + 1.0 } else { lo - 2.0 };
    assert!(beyond.is_finite(), "the last row has a finite side");
    (bad.bl[bad.m - 2], bad.bu[bad.m - 2]) = (beyond, beyond + 1.0);
    let p = load::<f64>(&bad);
    assert_eq!(cold.solve(&p, &s).status, Status::Infeasible);
    assert_eq!(kept.solve_update(&p, &s).status, Status::Infeasible);
    // And back: the next update after a failure factors afresh.
    let p = load::<f64>(&other);
    assert_eq!(kept.solve_update(&p, &s).status, Status::Optimal);
    cold.solve(&p, &s);
    let tol = x_tol::<f64>() * (1.0 + max_abs(cold.solution()));
    assert!(max_diff(kept.solution(), cold.solution()) <= tol);
}

#[test]
fn an_outside_working_set_drops_the_kept_factors() {
    let s = Settings::<f64>::default();
    let seq = N8.drift_sequence(N8.drift_seed(2), 3);
    let p0 = load::<f64>(&seq[0]);
    let p1 = load::<f64>(&seq[1]);
    let mut kept = Box::new(QpSolver::<f64, N, M>::new());
    let mut warm = Box::new(QpSolver::<f64, N, M>::new());
    assert_eq!(kept.solve_update(&p0, &s).status, Status::Optimal);
    assert_eq!(warm.solve(&p0, &s).status, Status::Optimal);
    // A working set from elsewhere (the other solver's, minus its last member): the kept
    // factors no longer describe it, and the update must install it as solve_warm does.
    let ws: Vec<_> = warm.working_set().to_vec();
    let fewer = &ws[..ws.len() - 1];
    kept.set_working_set(&p1, fewer)
        .expect("a valid working set");
    warm.set_working_set(&p1, fewer)
        .expect("a valid working set");
    let u = kept.solve_update(&p1, &s);
    let w = warm.solve_warm(&p1, &s);
    assert_eq!((u.status, u.iterations), (w.status, w.iterations));
    assert_eq!(kept.solution(), warm.solution());
    // clear_working_set: the update is a cold solve.
    kept.clear_working_set();
    warm.clear_working_set();
    let p2 = load::<f64>(&seq[2]);
    let u = kept.solve_update(&p2, &s);
    let c = warm.solve(&p2, &s);
    assert_eq!((u.status, u.iterations), (c.status, c.iterations));
    assert_eq!(kept.solution(), warm.solution());
}
