//! Timing of one rigid-body model evaluation (`RobotModel::evaluate`: mass matrix by CRBA,
//! bias by RNEA, tip pose, Jacobian and `Jdot qd`) of the shipped robots, in `f64` and `f32`:
//! the Franka Emika Panda (7 joints, its hand and fingers merged into link 7) and the UR5
//! (6 joints), each chain built from the `const` items `wbc codegen` wrote
//! (`examples/robots/*_model.rs`), and the 4-DoF arm's closed forms (`Arm4`) for scale.
//!
//! The states: 64 per robot, every joint swept by a sine of its own frequency around the
//! middle of its range (as the Panda firmware, `examples/firmware/src/bin/panda_model.rs`),
//! cycled through so that no state is cached. `cargo bench --bench model`; issue 12's aim
//! for the Panda is under 1 us on the host.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SVector, Vector4};
use std::hint::black_box;
use wbc_kernel::arm4::Arm4;
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::model::RobotModel;
use wbc_kernel::Real;

#[allow(dead_code)]
mod panda {
    include!("../examples/robots/panda_model.rs");
}
#[allow(dead_code)]
mod ur5 {
    include!("../examples/robots/ur5_model.rs");
}

fn states<T: Real, const N: usize>(
    lower: &[T; N],
    upper: &[T; N],
) -> Vec<(SVector<T, N>, SVector<T, N>)> {
    (0..64)
        .map(|k| {
            let t = k as f64 * 0.05;
            let q = SVector::from_fn(|i, _| {
                let lo = lower[i].to_f64().max(-3.0);
                let hi = upper[i].to_f64().min(3.0);
                T::c(0.5 * (lo + hi) + 0.8 * ((1.0 + 0.37 * i as f64) * t).sin())
            });
            let qd = SVector::from_fn(|i, _| {
                T::c(0.8 * (1.0 + 0.37 * i as f64) * ((1.0 + 0.37 * i as f64) * t).cos())
            });
            (q, qd)
        })
        .collect()
}

fn bench_chain<T: Real, const N: usize>(
    c: &mut Criterion,
    name: &str,
    chain: &Chain<T, N>,
    lower: &[T; N],
    upper: &[T; N],
) {
    let pool = states(lower, upper);
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (q, qd) = &pool[k % pool.len()];
            k += 1;
            black_box(chain.evaluate(black_box(q), black_box(qd)))
        })
    });
}

fn models(c: &mut Criterion) {
    let s64 = ModelSettings::<f64>::default();
    let s32 = ModelSettings::<f32>::default();
    let p64 = Chain::new(
        &panda::in_f64::JOINTS,
        &panda::in_f64::BODIES,
        &panda::in_f64::TIP,
        panda::in_f64::GRAVITY,
        &s64,
    )
    .unwrap();
    let p32 = Chain::new(
        &panda::in_f32::JOINTS,
        &panda::in_f32::BODIES,
        &panda::in_f32::TIP,
        panda::in_f32::GRAVITY,
        &s32,
    )
    .unwrap();
    let u64c = Chain::new(
        &ur5::in_f64::JOINTS,
        &ur5::in_f64::BODIES,
        &ur5::in_f64::TIP,
        ur5::in_f64::GRAVITY,
        &s64,
    )
    .unwrap();
    let u32c = Chain::new(
        &ur5::in_f32::JOINTS,
        &ur5::in_f32::BODIES,
        &ur5::in_f32::TIP,
        ur5::in_f32::GRAVITY,
        &s32,
    )
    .unwrap();
    bench_chain(
        c,
        "model/panda/f64",
        &p64,
        &panda::in_f64::LOWER,
        &panda::in_f64::UPPER,
    );
    bench_chain(
        c,
        "model/panda/f32",
        &p32,
        &panda::in_f32::LOWER,
        &panda::in_f32::UPPER,
    );
    bench_chain(
        c,
        "model/ur5/f64",
        &u64c,
        &ur5::in_f64::LOWER,
        &ur5::in_f64::UPPER,
    );
    bench_chain(
        c,
        "model/ur5/f32",
        &u32c,
        &ur5::in_f32::LOWER,
        &ur5::in_f32::UPPER,
    );
    let arm = Arm4::<f64>::paper();
    let lim = [-3.0; 4];
    let pool = states::<f64, 4>(&lim, &[3.0; 4]);
    let mut k = 0;
    c.bench_function("model/arm4-closed-form/f64", |b| {
        b.iter(|| {
            let (q, qd) = &pool[k % pool.len()];
            k += 1;
            black_box(arm.evaluate(black_box(&Vector4::from(*q)), black_box(qd)))
        })
    });
}

criterion_group!(benches, models);
criterion_main!(benches);
