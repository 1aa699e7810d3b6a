//! `wbc codegen`: the shipped generated models (`examples/robots/*_model.rs`) are what the
//! generator writes today (so they are never stale), they compile as `const` items, and the
//! chains built from them are the chains loaded from the URDF files: bit for bit in `f64`
//! (the literals are shortest round-trip), and within f32 round-off in `f32`.

use std::path::PathBuf;
use std::process::Command;

use nalgebra::SVector;
use wbc_host::codegen::render;
use wbc_host::urdf::load_file;
use wbc_kernel::chain::{Chain, ModelSettings};
use wbc_kernel::model::RobotModel;

#[allow(dead_code)] // the test reads some of the generated items
mod panda {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/robots/panda_model.rs"
    ));
}
#[allow(dead_code)]
mod ur5 {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/robots/ur5_model.rs"
    ));
}

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/robots")
}

#[test]
fn the_shipped_models_are_current() {
    for (urdf, tip, model) in [
        ("panda.urdf", "panda_hand_tcp", "panda_model.rs"),
        ("ur5.urdf", "tool0", "ur5_model.rs"),
    ] {
        let chain = load_file(&robots().join(urdf), tip).unwrap();
        let want = render(&chain, &format!("wbc codegen --urdf {urdf} --tip {tip}"));
        let have = std::fs::read_to_string(robots().join(model)).unwrap();
        assert!(
            have == want,
            "{model} is stale: regenerate with `wbc codegen --urdf examples/robots/{urdf} --tip {tip} --out examples/robots/{model}`"
        );
        // The tool writes the same text.
        let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
            .args(["codegen", "--urdf"])
            .arg(robots().join(urdf))
            .args(["--tip", tip])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0));
        assert_eq!(String::from_utf8(out.stdout).unwrap(), want);
    }
}

#[test]
fn the_generated_chains_equal_the_loaded_ones() {
    let s = ModelSettings::default();
    let loaded = load_file(&robots().join("panda.urdf"), "panda_hand_tcp").unwrap();
    assert_eq!(panda::DOF, 7);
    assert_eq!(panda::JOINT_NAMES.as_slice(), loaded.joint_names.as_slice());
    let a = loaded.chain::<7>().unwrap();
    let g = Chain::new(
        &panda::in_f64::JOINTS,
        &panda::in_f64::BODIES,
        &panda::in_f64::TIP,
        panda::in_f64::GRAVITY,
        &s,
    )
    .unwrap();
    let g32 = Chain::new(
        &panda::in_f32::JOINTS,
        &panda::in_f32::BODIES,
        &panda::in_f32::TIP,
        panda::in_f32::GRAVITY,
        &ModelSettings::default(),
    )
    .unwrap();
    for (i, l) in loaded.limits.iter().enumerate() {
        assert_eq!(
            [
                panda::in_f64::LOWER[i],
                panda::in_f64::UPPER[i],
                panda::in_f64::VELOCITY[i],
                panda::in_f64::EFFORT[i]
            ],
            [l.lower, l.upper, l.velocity, l.effort]
        );
    }
    let q = SVector::<f64, 7>::from([0.1, -0.5, 0.3, -1.8, 0.2, 1.4, -0.6]);
    let qd = SVector::<f64, 7>::from([0.4, -0.2, 0.1, 0.6, -0.9, 0.3, 1.0]);
    let (x, y) = (a.evaluate(&q, &qd), g.evaluate(&q, &qd));
    assert_eq!(x, y, "f64: bit for bit");
    // f32: the same model to single precision (relative 1e-4 of each quantity's scale: a few
    // hundred f32 operations at u = 6e-8).
    let z = g32.evaluate(&q.map(|v| v as f32), &qd.map(|v| v as f32));
    let close = |a: &[f64], b: &[f32]| {
        let scale = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .zip(b)
            .all(|(p, q)| (p - *q as f64).abs() <= 1e-4 * scale)
    };
    assert!(close(x.mass.as_slice(), z.mass.as_slice()));
    assert!(close(x.bias.as_slice(), z.bias.as_slice()));
    assert!(close(x.jacobian.as_slice(), z.jacobian.as_slice()));
    assert!(close(x.tip_position.as_slice(), z.tip_position.as_slice()));
    let u = load_file(&robots().join("ur5.urdf"), "tool0")
        .unwrap()
        .chain::<6>()
        .unwrap();
    let gu = Chain::new(
        &ur5::in_f64::JOINTS,
        &ur5::in_f64::BODIES,
        &ur5::in_f64::TIP,
        ur5::in_f64::GRAVITY,
        &s,
    )
    .unwrap();
    let q6 = SVector::<f64, 6>::new(0.3, -1.2, 1.5, -0.4, 0.8, 2.0);
    assert_eq!(u.evaluate(&q6, &q6), gu.evaluate(&q6, &q6));
}
