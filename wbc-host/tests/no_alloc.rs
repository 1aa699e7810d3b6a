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
//! paths. Then the host's GHC, RHP and no-priority steps (task stack, a new `Psi` built by
//! interpolation and validated every cycle, solve) along scenario A's and scenario B's closed
//! loops (B: the joint-limit task and its activation, so `Psi` changes every cycle once the
//! joint enters the buffer), warm-started, and from the same hostile states.

use std::alloc::System;

use nalgebra::{Vector3, Vector4};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use wbc_host::formulation::priority::{GhcPriority, RhpPriority};
use wbc_host::sim::arm::{ArmGhc, ArmNoPriority, ArmRhp, ARM_JOINTS};
use wbc_host::sim::scenario::{ScenarioB, ScenarioId};
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{
    build_tasks, ArmController, ArmTasks, Priority, TcpReference, ARM_LEVELS,
};
use wbc_kernel::report::WbcSettings;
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

/// The host formulations' workspaces, created once.
struct HostWs {
    ghc: Box<ArmGhc<f64>>,
    rhp: Box<ArmRhp<f64>>,
    np: Box<ArmNoPriority<f64>>,
    ts: Box<ArmTasks<f64>>,
}

#[derive(Clone, Copy)]
enum HostAlgo {
    Ghc,
    Rhp1,
    NoPriority,
}

/// `steps` closed-loop cycles of scenario `sc` with a host formulation, then the hostile
/// states; returns the torque checksum and the optimal cycles.
fn drive_host(ws: &mut HostWs, sc: ScenarioId, algo: HostAlgo, steps: usize) -> (f64, usize) {
    let arm = Arm4::<f64>::paper();
    let params = sc.params::<f64>();
    let limit = sc.limit::<f64>();
    let s = WbcSettings::<f64>::default();
    let (g0, g1) = ScenarioB::ghc_psi::<f64>();
    let (r0, r1) = ScenarioB::rhp1_psi::<f64>();
    let strict_g = GhcPriority::<f64, ARM_LEVELS>::strict(4).unwrap();
    let strict_r = RhpPriority::<f64, ARM_LEVELS, ARM_LEVELS>::strict(4).unwrap();
    let mut q = sc.q0::<f64>();
    let mut qd = Vector4::zeros();
    let (mut sum, mut optimal) = (0.0, 0);
    let mut step = |q: &Vector4<f64>, qd: &Vector4<f64>, k: usize, warm: bool| {
        let reference = sc.reference::<f64>(k as f64 * 1e-3);
        let lt = limit.map(|l| l.task(q[0], qd[0]));
        let alpha = lt.map(|l| l.alpha).unwrap_or(0.0);
        let model = arm.model(q, qd);
        if build_tasks(
            &model,
            q,
            qd,
            &reference,
            &params,
            lt,
            &[1.0; ARM_LEVELS],
            &mut ws.ts,
        )
        .is_err()
        {
            return (Vector4::zeros(), false);
        }
        let (rep_ok, x) = match (algo, lt.is_some()) {
            (HostAlgo::Ghc, false) => {
                let ok = ws
                    .ghc
                    .solve(&ws.ts, &strict_g, &s, warm)
                    .status
                    .is_optimal();
                (ok, ws.ghc.solution())
            }
            (HostAlgo::Ghc, true) => {
                let psi = GhcPriority::new(g0.lerp(&g1, alpha).unwrap(), s.priority_tol).unwrap();
                let ok = ws.ghc.solve(&ws.ts, &psi, &s, warm).status.is_optimal();
                (ok, ws.ghc.solution())
            }
            (HostAlgo::Rhp1, false) => {
                let ok = ws
                    .rhp
                    .solve(&ws.ts, &strict_r, &s, warm)
                    .status
                    .is_optimal();
                (ok, ws.rhp.solution())
            }
            (HostAlgo::Rhp1, true) => {
                let psi = RhpPriority::new(r0.lerp(&r1, alpha).unwrap(), s.priority_tol).unwrap();
                let ok = ws.rhp.solve(&ws.ts, &psi, &s, warm).status.is_optimal();
                (ok, ws.rhp.solution())
            }
            (HostAlgo::NoPriority, _) => {
                let rep = ws.np.solve_clocked(&ws.ts, &s, |_, _| {}, || 0);
                (rep.status.is_optimal(), ws.np.solution())
            }
        };
        let mut tau = Vector4::zeros();
        for i in 0..4 {
            tau[i] = x
                .get(4 + i)
                .copied()
                .unwrap_or(0.0)
                .clamp(-params.tau_max[i], params.tau_max[i]);
        }
        (tau, rep_ok)
    };
    for k in 0..steps {
        let (tau, ok) = step(&q, &qd, k, k > 0);
        optimal += usize::from(ok);
        sum += tau.sum();
        let qdd = arm
            .model(&q, &qd)
            .forward_dynamics(&tau)
            .unwrap_or_else(Vector4::zeros);
        qd += qdd * 1e-3;
        q += qd * 1e-3;
    }
    let nan = Vector4::new(f64::NAN, 0.0, 0.0, 0.0);
    let huge = Vector4::repeat(1e3);
    let zero = Vector4::zeros();
    for (q, qd) in [
        (nan, zero),
        (zero, zero),
        (sc.q0::<f64>(), huge),
        (zero, nan),
    ] {
        sum += step(&q, &qd, 0, true).0.sum();
    }
    (sum, optimal)
}

fn host_steps_do_not_allocate() {
    let mut ws = HostWs {
        ghc: Box::new(ArmGhc::new(ARM_JOINTS)),
        rhp: Box::new(ArmRhp::new()),
        np: Box::new(ArmNoPriority::new(ARM_JOINTS)),
        ts: Box::new(ArmTasks::with_full_width()),
    };
    // Scenario B enters the buffer after ~3.1 s: run long enough for Psi to change.
    let plan = [
        (ScenarioId::Fixed, HostAlgo::Ghc, 300),
        (ScenarioId::Fixed, HostAlgo::Rhp1, 300),
        (ScenarioId::Fixed, HostAlgo::NoPriority, 300),
        (ScenarioId::Transition, HostAlgo::Ghc, 3600),
        (ScenarioId::Transition, HostAlgo::Rhp1, 3600),
    ];
    // Allocated before the measured region.
    let mut results: Vec<(f64, usize)> = Vec::with_capacity(plan.len());
    let steps = Region::new(GLOBAL);
    for (sc, algo, n) in plan {
        results.push(drive_host(&mut ws, sc, algo, n));
    }
    let during = steps.change();
    assert_eq!(
        (
            during.allocations,
            during.reallocations,
            during.deallocations
        ),
        (0, 0, 0),
        "the host formulations' steps touched the heap: {during:?}"
    );
    for ((sum, optimal), (_, _, n)) in results.iter().zip(plan) {
        assert!(sum.is_finite());
        assert_eq!(*optimal, n, "every closed-loop cycle optimal");
    }
}

fn main() {
    control_steps_do_not_allocate();
    println!("test control_steps_do_not_allocate ... ok");
    host_steps_do_not_allocate();
    println!("test host_steps_do_not_allocate ... ok");
}
