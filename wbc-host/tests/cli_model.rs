//! `wbc model` (`wbc_host::cli_model`): the printed model is the loaded chain's evaluation
//! (bit for bit: full-precision JSON), in the documented shape; bad input exits 2 with a
//! message naming the file, line or element.

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::SVector;
use serde_json::Value;
use wbc_host::urdf::load_file;
use wbc_kernel::model::RobotModel;

fn panda() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/robots/panda.urdf")
}

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wbc-cli-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn wbc(urdf: &Path, tip: &str, states: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(["model", "--urdf"])
        .arg(urdf)
        .args(["--tip", tip, "--states"])
        .arg(states)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not numbers: {v}"),
    }
}

#[test]
fn prints_the_chain_model_for_every_state() {
    let states = tmp(
        "states.jsonl",
        "{\"q\": [0.1, -0.3, 0.2, -1.5, 0.4, 1.2, -0.7], \"qd\": [0.5, 0.1, -0.2, 0.3, 1.0, -0.4, 0.2]}\n\n\
         {\"q\": [0, 0, 0, -0.1, 0, 0.1, 0], \"qd\": [0, 0, 0, 0, 0, 0, 0]}\n",
    );
    let (code, out, err) = wbc(&panda(), "panda_hand_tcp", &states);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    let chain = load_file(&panda(), "panda_hand_tcp").unwrap();
    let kernel = chain.chain::<7>().unwrap();
    let qs = [
        (
            [0.1, -0.3, 0.2, -1.5, 0.4, 1.2, -0.7],
            [0.5, 0.1, -0.2, 0.3, 1.0, -0.4, 0.2],
        ),
        ([0.0, 0.0, 0.0, -0.1, 0.0, 0.1, 0.0], [0.0; 7]),
    ];
    for (l, (q, qd)) in lines.iter().zip(qs) {
        assert_eq!(l["dof"], 7);
        assert_eq!(l["joint_names"][6], "panda_joint7");
        let s = kernel.evaluate(&SVector::from(q), &SVector::from(qd));
        // Rows as printed, entry for entry.
        let m = floats(&l["M"]);
        assert_eq!(m.len(), 49);
        for i in 0..7 {
            for j in 0..7 {
                assert_eq!(m[7 * i + j], s.mass[(i, j)]);
                assert_eq!(m[7 * i + j], m[7 * j + i], "M symmetric");
            }
        }
        assert_eq!(floats(&l["bias"]), s.bias.as_slice());
        assert_eq!(floats(&l["tip_position"]), s.tip_position.as_slice());
        let r = floats(&l["tip_rotation"]);
        let j = floats(&l["jacobian"]);
        assert_eq!(j.len(), 42);
        for a in 0..3 {
            for b in 0..3 {
                assert_eq!(r[3 * a + b], s.tip_rotation[(a, b)]);
            }
        }
        for a in 0..6 {
            for b in 0..7 {
                assert_eq!(j[7 * a + b], s.jacobian[(a, b)]);
            }
        }
        assert_eq!(floats(&l["jdot_qd"]), s.jdot_qd.as_slice());
    }
}

#[test]
fn bad_input_exits_2_naming_what_is_wrong() {
    let good = tmp(
        "good.jsonl",
        "{\"q\": [0,0,0,0,0,0,0], \"qd\": [0,0,0,0,0,0,0]}\n",
    );
    // A state of the wrong length: its line number, and the chain's joints.
    let short = tmp(
        "short.jsonl",
        "{\"q\": [0,0,0,0,0,0,0], \"qd\": [0,0,0,0,0,0,0]}\n{\"q\": [0,0], \"qd\": [0,0]}\n",
    );
    let (code, out, err) = wbc(&panda(), "panda_hand_tcp", &short);
    assert_eq!(code, 2);
    assert_eq!(out.lines().count(), 1, "the good line before it is printed");
    assert!(
        err.contains("short.jsonl:2") && err.contains("panda_joint1"),
        "{err}"
    );
    // Not a state line.
    let bad = tmp("bad.jsonl", "{\"q\": [0,0,0,0,0,0,0]}\n");
    let (code, _, err) = wbc(&panda(), "panda_hand_tcp", &bad);
    assert_eq!(code, 2);
    assert!(err.contains("bad.jsonl:1"), "{err}");
    // A tip the file does not have; a file that is not URDF; a missing states file.
    let (code, _, err) = wbc(&panda(), "gripper", &good);
    assert_eq!(code, 2);
    assert!(err.contains("'gripper'"), "{err}");
    let junk = tmp("junk.urdf", "<robot><link name='a'>");
    let (code, _, err) = wbc(&junk, "a", &good);
    assert_eq!(code, 2);
    assert!(
        err.contains("junk.urdf") && err.contains("not a URDF"),
        "{err}"
    );
    let (code, _, err) = wbc(
        &panda(),
        "panda_hand_tcp",
        Path::new("/nonexistent/states.jsonl"),
    );
    assert_eq!(code, 2);
    assert!(err.contains("states.jsonl"), "{err}");
}
