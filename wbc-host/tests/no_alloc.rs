//! The arm controller's control step never touches the heap.
//!
//! This test binary installs a counting global allocator: `stats_alloc`'s `StatsAlloc<System>`,
//! a wrapper around the system allocator that bumps `AtomicUsize` counters on every
//! allocation, reallocation and deallocation (the workspace forbids `unsafe_code`, and an
//! `unsafe impl GlobalAlloc` of our own would need it, hence the small dev-dependency). The
//! counters are process-wide, and libtest's main thread allocates while it blocks waiting for
//! a test's result (observed: 2 to 4 allocations, 144 bytes for two, at a nondeterministic
//! moment), so this binary runs without the libtest harness (`harness = false` in
//! `Cargo.toml`): `main` runs the check on the only thread there is, and a failed assertion
//! panics, which exits non-zero and fails `cargo test`.
//!
//! Construction of the controllers is measured on its own (it allocates nothing but the two
//! `Box`es the test puts them in); the guarantee checked is the step's. Inside the region: a few
//! hundred `ArmController::step` / `step_with` calls for WQP (both weight sets) and
//! HQP-nullspace, in `f64` and `f32`, along a closed loop of scenario A (so the torque bounds
//! bind in the first cycles, the working sets change and warm starts are used), plus steps
//! from hostile states (NaN, singular, huge velocity) that take the refusal and fallback
//! paths.

use std::alloc::System;

use nalgebra::{Vector3, Vector4};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use wbc_kernel::arm4::deg2rad;
use wbc_kernel::arm4_control::{ArmController, Priority, TcpReference};
use wbc_kernel::Real;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Scenario A's start `deg2rad([90, -45, -45, -45])`.
fn q0<T: Real>() -> Vector4<T> {
    Vector4::new(
        deg2rad(T::c(90.0)),
        deg2rad(T::c(-45.0)),
        deg2rad(T::c(-45.0)),
        deg2rad(T::c(-45.0)),
    )
}

/// Runs `steps` closed-loop cycles of scenario A with `priority` (semi-implicit Euler, 1 ms),
/// then a handful of hostile states. Returns a checksum of the torques so that nothing is
/// optimised away, and the number of cycles whose status was optimal.
fn drive<T: Real>(ctl: &mut ArmController<T>, priority: Priority<T>, steps: usize) -> (f64, usize) {
    let reference = TcpReference::fixed(Vector3::new(T::c(0.6), T::c(0.9), T::zero()));
    let dt = T::c(1e-3);
    let mut q = q0::<T>();
    let mut qd = Vector4::<T>::zeros();
    let mut sum = 0.0;
    let mut optimal = 0;
    let mut seen = 0usize;
    for _ in 0..steps {
        let cmd = ctl.step_with(priority, &q, &qd, &reference, None, |_, p| {
            seen += p.n();
        });
        if cmd.report.status.is_optimal() {
            optimal += 1;
        }
        let model = ctl.arm.model(&q, &qd);
        let qdd = model
            .forward_dynamics(&cmd.tau)
            .unwrap_or_else(Vector4::zeros);
        qd += qdd * dt;
        q += qd * dt;
        sum += cmd.tau.iter().map(|t| t.to_f64()).sum::<f64>();
    }
    let nan = Vector4::new(T::c(f64::NAN), T::zero(), T::zero(), T::zero());
    let huge = Vector4::repeat(T::c(1e3));
    let zero = Vector4::<T>::zeros();
    for (q, qd) in [(nan, zero), (zero, zero), (q0::<T>(), huge), (zero, nan)] {
        let cmd = ctl.step(priority, &q, &qd, &reference, None);
        sum += cmd.tau.iter().map(|t| t.to_f64()).sum::<f64>();
    }
    (sum + seen as f64 * 1e-9, optimal)
}

fn control_steps_do_not_allocate() {
    // The counter works: a heap allocation inside a region is seen.
    let probe = Region::new(GLOBAL);
    let v: Vec<u64> = Vec::with_capacity(16);
    assert!(
        probe.change().allocations >= 1,
        "counting allocator inactive"
    );
    drop(v);

    // Construction (measured on its own; not part of the step's guarantee, but also heap-free).
    let build = Region::new(GLOBAL);
    let mut c64 = Box::new(ArmController::<f64>::scenario_a());
    let mut c32 = Box::new(ArmController::<f32>::scenario_a());
    let built = build.change();
    // The two `Box`es above are the only heap use: the controllers themselves are plain data.
    assert_eq!(built.allocations, 2, "construction allocated: {built:?}");
    assert_eq!(built.reallocations, 0, "{built:?}");

    let w1_64 = Priority::Weighted([1000.0, 100.0, 10.0, 1.0, 0.0]);
    let w2_64 = Priority::Weighted([15.0, 10.0, 5.0, 1.0, 0.0]);
    let w1_32 = Priority::Weighted([1000.0f32, 100.0, 10.0, 1.0, 0.0]);
    let w2_32 = Priority::Weighted([15.0f32, 10.0, 5.0, 1.0, 0.0]);

    let steps = Region::new(GLOBAL);
    let checks = [
        drive(&mut c64, w1_64, 300),
        drive(&mut c64, w2_64, 200),
        drive(&mut c64, Priority::Nullspace, 300),
        drive(&mut c32, w1_32, 300),
        drive(&mut c32, w2_32, 200),
        drive(&mut c32, Priority::Nullspace, 300),
    ];
    let during = steps.change();

    assert_eq!(
        (
            during.allocations,
            during.reallocations,
            during.deallocations
        ),
        (0, 0, 0),
        "the control steps touched the heap: {during:?}"
    );
    // The steps did real work: every scenario-A cycle was solved to optimality.
    let expected = [300, 200, 300, 300, 200, 300];
    for ((sum, optimal), want) in checks.iter().zip(expected) {
        assert!(sum.is_finite());
        assert_eq!(*optimal, want);
    }
}

fn main() {
    control_steps_do_not_allocate();
    println!("test control_steps_do_not_allocate ... ok");
}
