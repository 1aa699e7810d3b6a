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
//!
//! And one whole control step of the Panda (`controller::Controller::step`: the model, the
//! task rows, the formulation and its QPs), WQP and HQP-nullspace, `f64` and `f32`: the
//! firmware's reach (`examples/firmware/src/panda_setup.rs`: the buffer-zone limits of joints
//! 4 and 6, the pose 0.12 m and 0.3 rad away, the posture), on the 200 states of its own closed
//! loop from the ready posture (recorded first, then replayed in order, warm-started from the
//! step before as in the loop), where both limits stay outside their buffer zones, and
//! (`-limits`) from the firmware's second start inside both. Issue 12's aim for the HQP step
//! is under 5 us.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, SVector, Vector3, Vector4};
use std::hint::black_box;
use wbc_kernel::arm4::Arm4;
use wbc_kernel::arm4_control::{Gains, JointLimit};
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::controller::{Controller, Formulation};
use wbc_kernel::model::RobotModel;
use wbc_kernel::robot_tasks::{Task, TipReference};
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

/// The Panda's chain in `f64` and `f32`, from the generated `const` items.
fn panda_chains() -> (Chain<f64, 7>, Chain<f32, 7>) {
    let p64 = Chain::new(
        &panda::in_f64::JOINTS,
        &panda::in_f64::BODIES,
        &panda::in_f64::TIP,
        panda::in_f64::GRAVITY,
        &ModelSettings::default(),
    )
    .unwrap();
    let p32 = Chain::new(
        &panda::in_f32::JOINTS,
        &panda::in_f32::BODIES,
        &panda::in_f32::TIP,
        panda::in_f32::GRAVITY,
        &ModelSettings::default(),
    )
    .unwrap();
    (p64, p32)
}

fn models(c: &mut Criterion) {
    let s64 = ModelSettings::<f64>::default();
    let s32 = ModelSettings::<f32>::default();
    let (p64, p32) = panda_chains();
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

/// The Panda's controller at the firmware's capacities (7 joints, 16 task rows, 4 levels).
type PandaController<T> = Controller<T, 7, 14, 16, 4, 14, 32>;

/// The firmware's reach (`panda_setup.rs`), in `T`: tasks, effort limits, reference. (Written
/// again rather than included: the firmware's is `f32` only, with its own `sin_cos_f32`
/// rotation for bit-identical torques; this one is generic over the scalar.)
fn reach<T: Real>(
    chain: &Chain<T, 7>,
    lower: &[T; 7],
    upper: &[T; 7],
) -> (
    [Task<T, 7>; 4],
    SVector<T, 7>,
    TipReference<T>,
    SVector<T, 7>,
) {
    let q0 = SVector::<T, 7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785].map(T::c));
    let start = chain.forward_kinematics(&q0);
    let axis = Vector3::new(T::one(), T::one(), T::zero()).normalize();
    let turn =
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), T::c(0.3));
    let reference = TipReference::fixed(
        start.tip_position + Vector3::new(T::c(0.05), T::c(-0.1), T::c(-0.05)),
        Matrix3::from(turn) * start.tip_rotation,
    );
    let limit = |j: usize| Task::JointLimit {
        joint: j,
        limit: JointLimit {
            lo: lower[j],
            hi: upper[j],
            beta: T::c(0.1),
            kp: T::c(400.0),
            kv: T::c(40.0),
        },
    };
    let g = Gains {
        kp: T::c(100.0),
        kd: T::c(20.0),
    };
    let tasks = [
        limit(3),
        limit(5),
        Task::Pose {
            position: g,
            orientation: g,
        },
        Task::Posture {
            reference: q0,
            gains: Gains {
                kp: T::c(10.0),
                kd: T::c(6.0),
            },
        },
    ];
    (
        tasks,
        SVector::from(panda::in_f64::EFFORT.map(T::c)),
        reference,
        q0,
    )
}

fn bench_step<T: Real>(c: &mut Criterion, chain: &Chain<T, 7>, lower: &[T; 7], upper: &[T; 7]) {
    let (tasks, effort, reference, ready) = reach(chain, lower, upper);
    // The firmware's second start (`Q_LIMITS`): joints 4 and 6 0.05 rad above their lower
    // limits, inside both buffer zones, where both limit levels are active on every cycle.
    let mut limits = ready;
    for j in [3, 5] {
        limits[j] = lower[j] + T::c(0.05);
    }
    // The reach scenario's weights (`wbc_host::sim::reach`): 1 for the limits and the pose,
    // 1e-3 for the posture.
    let wqp = Formulation::Wqp([T::one(), T::one(), T::one(), T::c(1e-3)]);
    let hqp = Formulation::HqpNullspace;
    let cases = [
        ("wqp", "", ready, wqp),
        ("hqp-nullspace", "", ready, hqp),
        ("wqp", "-limits", limits, wqp),
        ("hqp-nullspace", "-limits", limits, hqp),
    ];
    for (name, start, q0, form) in cases {
        // The loop's states, recorded with the controller that is then timed.
        let mut ctrl = PandaController::<T>::new(&tasks, effort).unwrap();
        let (mut q, mut qd) = (q0, SVector::<T, 7>::zeros());
        let mut pool = Vec::new();
        for _ in 0..200 {
            pool.push((q, qd));
            let cmd = ctrl.step(chain, &q, &qd, &reference, form);
            let qdd = chain.forward_dynamics(&q, &qd, &cmd.tau).unwrap();
            qd += qdd * T::c(1e-3);
            q += qd * T::c(1e-3);
        }
        let mut ctrl = PandaController::<T>::new(&tasks, effort).unwrap();
        let mut k = 0;
        c.bench_function(&format!("step/panda/{name}{start}/{}", T::name()), |b| {
            b.iter(|| {
                let (q, qd) = &pool[k % pool.len()];
                k += 1;
                black_box(ctrl.step(chain, black_box(q), black_box(qd), &reference, form))
            })
        });
    }
}

fn steps(c: &mut Criterion) {
    let (p64, p32) = panda_chains();
    bench_step(c, &p64, &panda::in_f64::LOWER, &panda::in_f64::UPPER);
    bench_step(c, &p32, &panda::in_f32::LOWER, &panda::in_f32::UPPER);
}

criterion_group!(benches, models, steps);
criterion_main!(benches);
