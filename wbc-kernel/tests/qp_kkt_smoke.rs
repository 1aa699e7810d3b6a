//! Quick KKT self-check of the solver on random problems: a point that satisfies the KKT
//! conditions of a convex QP is optimal, so this is a check independent of any other solver.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};

const N: usize = 12;
const M: usize = 24;

fn random_problem(rng: &mut SmallRng, n: usize, m: usize) -> Box<QpProblem<f64, N, M>> {
    let mut p = Box::new(QpProblem::<f64, N, M>::new(n, m).unwrap());
    // H = G'G + 0.1 I
    let g: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    for i in 0..n {
        for j in 0..=i {
            let mut v: f64 = (0..n).map(|k| g[k * n + i] * g[k * n + j]).sum();
            if i == j {
                v += 0.1;
            }
            p.set_hessian_sym(i, j, v).unwrap();
        }
        p.linear_mut()[i] = rng.random_range(-5.0..5.0);
    }
    // Rows around a known feasible point x_f.
    let xf: Vec<f64> = (0..n).map(|_| rng.random_range(-0.5..0.5)).collect();
    for i in 0..m {
        let a: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let ax: f64 = a.iter().zip(&xf).map(|(a, x)| a * x).sum();
        let kind = rng.random_range(0..4);
        let (lo, hi) = match kind {
            0 if i < n / 3 => (ax, ax),
            1 => (ax - rng.random_range(0.0..0.3), f64::INFINITY),
            2 => (f64::NEG_INFINITY, ax + rng.random_range(0.0..0.3)),
            _ => (
                ax - rng.random_range(0.0..0.3),
                ax + rng.random_range(0.0..0.3),
            ),
        };
        p.set_row(i, &a, lo, hi).unwrap();
    }
    for j in 0..n {
        p.set_var_bounds(
            j,
            xf[j] - rng.random_range(0.0..1.0),
            xf[j] + rng.random_range(0.0..1.0),
        )
        .unwrap();
    }
    p
}

#[test]
fn random_problems_satisfy_kkt() {
    let mut rng = SmallRng::seed_from_u64(7);
    let s = Settings::<f64>::default();
    let mut solver = Box::new(QpSolver::<f64, N, M>::new());
    let mut total_active = 0;
    for case in 0..500 {
        let n = 2 + case % (N - 1);
        let m = case % (M + 1);
        let p = random_problem(&mut rng, n, m);
        let info = solver.solve(&p, &s);
        assert_eq!(info.status, Status::Optimal, "case {case}");
        total_active += info.active;
        let x = solver.solution();
        let (yb, yr) = (solver.bound_multipliers(), solver.row_multipliers());
        // Stationarity H x + f + A'y_r + y_b = 0; 1e-8 covers round-off of O(n cond) eps.
        for i in 0..n {
            let mut g = p.linear()[i] + yb[i];
            for k in 0..n {
                g += p.hessian()[(i, k)] * x[k];
            }
            for r in 0..m {
                g += p.a(r, i).unwrap() * yr[r];
            }
            assert!(g.abs() < 1e-8, "case {case}: stationarity {g}");
        }
        assert!(
            info.max_violation < 1e-8,
            "case {case}: violation {}",
            info.max_violation
        );
        // Sign and complementarity.
        for r in 0..m {
            let ax: f64 = p.row(r).iter().zip(x).map(|(a, x)| a * x).sum();
            let (lo, hi) = p.row_bounds(r).unwrap();
            if yr[r] > 1e-12 {
                assert!(
                    (ax - hi).abs() < 1e-8,
                    "case {case}: row {r} upper mult but inactive"
                );
            }
            if yr[r] < -1e-12 {
                assert!(
                    (ax - lo).abs() < 1e-8,
                    "case {case}: row {r} lower mult but inactive"
                );
            }
        }
        for j in 0..n {
            let (lo, hi) = p.var_bounds(j).unwrap();
            assert!(
                yb[j] <= 1e-12 || (x[j] - hi).abs() < 1e-8,
                "case {case}: bound {j}"
            );
            assert!(
                yb[j] >= -1e-12 || (x[j] - lo).abs() < 1e-8,
                "case {case}: bound {j}"
            );
        }
        // Warm start from the same problem needs no further changes.
        let warm = solver.solve_warm(&p, &s);
        assert_eq!(warm.status, Status::Optimal);
        assert_eq!(warm.iterations, 0, "case {case}");
    }
    // The family must exercise the working set, not only unconstrained minima.
    assert!(
        total_active > 1000,
        "only {total_active} active constraints in all"
    );
}
