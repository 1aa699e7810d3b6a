//! The formulations' entry bound (`Wqp::qp_entry_bound`, `HqpNullspace::qp_entry_bound`):
//! the solver skips its pass over the entries of a reduced QP when the bound its build summed
//! is within half of `max_abs_input`, so the bound must hold for every entry the build wrote.
//! Checked here against the entries themselves (the independent reference: the QP as built)
//! on random stacks whose weights and row scales span nine decades, in f64 and f32; and the
//! skip must never let an out-of-range QP through (such a cycle is refused, as before).
//!
//! Tolerance: the bound and the entries are both sums of the same kind of rounded products;
//! each side is within `k u` relative of its exact value for `k <= 2 NX = 16` terms in a
//! chain (`u` the unit round-off), so an entry may exceed the computed bound by at most
//! about `32 u` relative when the bound is tight. The test allows `64 u`.

use nalgebra::{SMatrix, SVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use wbc_kernel::hqp::HqpNullspace;
use wbc_kernel::qp::QpProblem;
use wbc_kernel::report::WbcSettings;
use wbc_kernel::tasks::TaskStack;
use wbc_kernel::wqp::Wqp;
use wbc_kernel::Real;

const N: usize = 8;
type Ts<T> = TaskStack<T, N, 24, 8, 2>;

/// `10^e` for `e` uniform in `[lo, hi]`.
fn decades(rng: &mut SmallRng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.random_range(lo..hi))
}

/// Dynamics-like hard equalities `[M, -I] x = -c` (4 of them), a hard inequality row, box
/// bounds on every variable, then two levels of equality tasks and soft inequalities on the
/// first four variables with weights in `[1e-3, 1e6]` and row scales in `[1e-2, 1e1]`.
fn stack<T: Real>(rng: &mut SmallRng) -> Ts<T> {
    let mut ts = Ts::<T>::new(N).unwrap();
    for k in 0..4 {
        let mut c = SMatrix::<T, 1, N>::zeros();
        for j in 0..4 {
            c[j] = T::c(rng.random_range(-1.0..1.0) + if j == k { 2.0 } else { 0.0 });
        }
        c[4 + k] = -T::one();
        let d = SVector::<T, 1>::new(T::c(rng.random_range(-5.0..5.0)));
        ts.add_hard(&c, &d, &d).unwrap();
    }
    let c = SMatrix::<T, 1, N>::from_fn(|_, _| T::c(rng.random_range(-1.0..1.0)));
    let hi = SVector::<T, 1>::new(T::c(rng.random_range(0.5..5.0)));
    ts.add_hard(&c, &SVector::<T, 1>::new(-T::INFINITY), &hi)
        .unwrap();
    for j in 0..N {
        ts.set_bounds(j, T::c(-50.0), T::c(50.0)).unwrap();
    }
    for _ in 0..2 {
        ts.begin_level().unwrap();
        for _ in 0..rng.random_range(1..=5) {
            let scale = decades(rng, -2.0, 1.0);
            let a = SMatrix::<T, 1, 4>::from_fn(|_, _| T::c(scale * rng.random_range(-1.0..1.0)));
            let b = SVector::<T, 1>::new(T::c(scale * rng.random_range(-3.0..3.0)));
            let w = T::c(decades(rng, -3.0, 6.0));
            if rng.random_bool(0.3) {
                let lo = SVector::<T, 1>::new(b[0] - T::one());
                ts.add_soft_inequality(&a, &lo, &b, w).unwrap();
            } else {
                ts.add_task(&a, &b, w).unwrap();
            }
        }
    }
    ts
}

/// The largest magnitude among the leading blocks of `H`, `f` and `A`.
fn max_entry<T: Real, const NQ: usize, const MQ: usize>(p: &QpProblem<T, NQ, MQ>) -> f64 {
    let (n, m) = (p.n(), p.m());
    let mut big = 0f64;
    for i in 0..n {
        for j in 0..n {
            big = big.max(p.hessian()[(i, j)].to_f64().abs());
        }
        big = big.max(p.linear()[i].to_f64().abs());
    }
    for i in 0..m {
        for &v in &p.row(i)[..n] {
            big = big.max(v.to_f64().abs());
        }
    }
    big
}

fn bound_holds<T: Real>(seed: u64) {
    let mut rng = SmallRng::seed_from_u64(seed);
    // Every HQP level built as a QP (none solved directly), so that the last one is there.
    let s = WbcSettings::<T> {
        direct_solves: false,
        ..WbcSettings::default()
    };
    let slack = 1.0 + 64.0 * T::EPSILON.to_f64() * 0.5;
    let mut checked = 0;
    for case in 0..300 {
        let ts = stack::<T>(&mut rng);
        let mut wqp = Wqp::<T, N, 16, 24>::new();
        wqp.solve(&ts, &s, false);
        let mut hqp = HqpNullspace::<T, N, 16, 24, 2>::new();
        hqp.solve(&ts, &s, false);
        for (name, qp, bound) in [
            ("WQP", wqp.qp(), wqp.qp_entry_bound()),
            ("HQP", hqp.qp(), hqp.qp_entry_bound()),
        ] {
            let (Some(qp), Some(bound)) = (qp, bound) else {
                continue;
            };
            let (entry, bound) = (max_entry(qp), bound.to_f64());
            assert!(bound.is_finite(), "case {case} {name}: bound {bound}");
            assert!(
                entry <= bound * slack,
                "case {case} {name}: entry {entry:e} > bound {bound:e}"
            );
            checked += 1;
        }
    }
    // Every draw builds both QPs (nothing here is refused): the check is not vacuous.
    assert_eq!(checked, 600);
}

#[test]
fn the_bound_holds_for_every_entry_f64() {
    bound_holds::<f64>(3);
}

#[test]
fn the_bound_holds_for_every_entry_f32() {
    bound_holds::<f32>(4);
}

/// An equality task whose Gram entries exceed `max_abs_input` (f32: `1e15`; weight `1e14` on
/// a row of norm 10 gives `H ~ 1e16`): the bound is then above half the limit, the entries
/// are checked one by one, and the cycle is refused (naming `H`), by both formulations
/// (HQP's direct levels leave such a level to the QP: the one-row level here would otherwise
/// be solved without forming `H`).
#[test]
fn an_out_of_range_qp_is_still_refused() {
    let mut ts = Ts::<f32>::new(N).unwrap();
    ts.begin_level().unwrap();
    let a = SMatrix::<f32, 1, 4>::new(10.0, 0.0, 0.0, 0.0);
    ts.add_task(&a, &SVector::<f32, 1>::new(1.0), 1e14).unwrap();
    let s = WbcSettings::<f32>::default();
    let mut wqp = Wqp::<f32, N, 16, 24>::new();
    let rep = wqp.solve(&ts, &s, false);
    let e = rep.status.input_error().expect("WQP refused");
    assert_eq!(e.field, "H", "{e:?}");
    let mut hqp = HqpNullspace::<f32, N, 16, 24, 2>::new();
    let rep = hqp.solve(&ts, &s, false);
    let e = rep.status.input_error().expect("HQP refused");
    assert_eq!(e.field, "H", "{e:?}");
}
