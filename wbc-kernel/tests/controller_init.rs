//! `ArmController::zeroed` + `configure` (the in-place construction firmware uses for a
//! controller in `.bss`) must be exactly `ArmController::new`, and an unconfigured controller
//! must refuse to step rather than panic or return a number.

use nalgebra::{Vector3, Vector4};
use wbc_kernel::arm4::{deg2rad, Arm4};
use wbc_kernel::arm4_control::{ArmController, ArmParams, Priority, TcpReference};

fn run(ctl: &mut ArmController<f32>, pr: Priority<f32>, steps: usize) -> Vec<[f32; 4]> {
    let mut q = Vector4::new(
        deg2rad(90.0),
        deg2rad(-45.0),
        deg2rad(-45.0),
        deg2rad(-45.0),
    );
    let mut qd = Vector4::zeros();
    let reference = TcpReference::fixed(Vector3::new(1.0, 0.6, 0.0));
    let mut out = Vec::new();
    for _ in 0..steps {
        let cmd = ctl.step(pr, &q, &qd, &reference, None);
        let qdd = ctl.arm.model(&q, &qd).forward_dynamics(&cmd.tau).unwrap();
        qd += qdd * 1e-3;
        q += qd * 1e-3;
        out.push([cmd.tau[0], cmd.tau[1], cmd.tau[2], cmd.tau[3]]);
    }
    out
}

const PRIORITIES: [Priority<f32>; 2] = [
    Priority::Weighted([1000.0, 100.0, 10.0, 1.0, 0.0]),
    Priority::Nullspace,
];

#[test]
fn zeroed_then_configured_is_new_bit_for_bit() {
    for pr in PRIORITIES {
        let mut fresh = ArmController::<f32>::new(Arm4::paper(), ArmParams::scenario_a());
        let mut inplace = ArmController::<f32>::zeroed();
        inplace.configure(Arm4::paper(), ArmParams::scenario_a());
        assert_eq!(run(&mut fresh, pr, 50), run(&mut inplace, pr, 50));
        // Reconfiguring a used controller forgets its warm start: a fresh run again.
        inplace.configure(Arm4::paper(), ArmParams::scenario_a());
        let mut fresh = ArmController::<f32>::new(Arm4::paper(), ArmParams::scenario_a());
        assert_eq!(run(&mut fresh, pr, 50), run(&mut inplace, pr, 50));
    }
}

#[test]
fn an_unconfigured_controller_refuses_to_step() {
    for pr in PRIORITIES {
        let mut ctl = ArmController::<f32>::zeroed();
        let q = Vector4::new(0.3, -0.2, 0.1, 0.0);
        let cmd = ctl.step(
            pr,
            &q,
            &Vector4::zeros(),
            &TcpReference::fixed(Vector3::zeros()),
            None,
        );
        // The task stack over no variables refuses the 8-column dynamics rows first.
        assert!(cmd.report.status.is_refused(), "{:?}", cmd.report.status);
        // And the zeroed settings would be refused by name if a stack got through.
        let e = ctl.settings.validate().expect_err("zeroed settings");
        assert_eq!(e.field, "settings.qp.max_iterations", "{e}");
        assert_eq!(cmd.tau, Vector4::zeros());
        assert_eq!(cmd.qdd, Vector4::zeros());
    }
}
