//! Damped least squares (eq. 3) against the push-through closed form
//! `J'(J J' + w_r I)^-1 xd`, computed here by a different factorisation (LU of the task-space
//! matrix), for f32 and f64.

use nalgebra::{Matrix3x4, SMatrix, Vector3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::dls::damped_least_squares;
use wbc_kernel::Real;

fn check<T: Real>(tol: f64) {
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..500 {
        let j64 = Matrix3x4::<f64>::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let xd64 = Vector3::<f64>::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let w = rng.random_range(1e-3..1.0);
        let reference = {
            let mut jj = j64 * j64.transpose();
            for i in 0..3 {
                jj[(i, i)] += w;
            }
            j64.transpose() * jj.lu().solve(&xd64).unwrap()
        };
        let j: SMatrix<T, 3, 4> = j64.map(T::c);
        let xd = xd64.map(T::c);
        let qd = damped_least_squares(&j, &xd, T::c(w)).expect("positive damping");
        for i in 0..4 {
            let e = (qd[i].to_f64() - reference[i]).abs();
            // cond(J'J + w I) <= (4 + w) / w <= 4e3 for w >= 1e-3: f64 error ~1e-12,
            // f32 ~ 4e3 * 6e-8 = 2.4e-4 relative to |qd| <= ||xd|| / (2 sqrt(w)) ~ 30.
            assert!(e <= tol * (1.0 + reference.norm()), "{e:e}");
        }
    }
}

#[test]
fn matches_push_through_form_f64() {
    check::<f64>(1e-10);
}

#[test]
fn matches_push_through_form_f32() {
    check::<f32>(5e-4);
}

#[test]
fn refuses_bad_input() {
    let j = Matrix3x4::<f64>::zeros();
    // Zero damping with a rank-deficient J: not positive definite.
    assert!(damped_least_squares(&j, &Vector3::zeros(), 0.0).is_none());
    assert!(damped_least_squares(&j, &Vector3::new(f64::NAN, 0.0, 0.0), 0.1).is_none());
    assert!(damped_least_squares(&j, &Vector3::zeros(), -1.0).is_none());
    let qd = damped_least_squares(&j, &Vector3::new(1.0, 0.0, 0.0), 0.1).unwrap();
    assert!(
        qd.iter().all(|v| *v == 0.0),
        "a zero Jacobian gives no motion"
    );
}
