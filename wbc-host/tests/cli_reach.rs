//! `wbc sim --scenario reach` on the shipped Panda: the outputs the command promises, the
//! pose reached by HQP-nullspace (1 mm, 5 mrad after 2 s; the closed loop's PD settles in
//! about 0.6 s), no joint beyond its URDF limits, no torque beyond its effort, every cycle
//! optimal; and each usage error exits 2.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn panda() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/robots/panda.urdf")
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wbc-cli-reach-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn wbc(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

#[test]
fn the_panda_reaches_the_pose_within_its_limits() {
    let dir = out_dir("all");
    let urdf = panda();
    let (code, out, err) = wbc(&[
        "sim",
        "--scenario",
        "reach",
        "--robot",
        urdf.to_str().unwrap(),
        "--tip",
        "panda_hand_tcp",
        "--all",
        "--steps",
        "2000",
        "--plot",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for (line, algo) in lines.iter().zip(["wqp", "hqp-nullspace"]) {
        let sub = dir.join(algo);
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(sub.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(&summary, line, "the printed summary is the file's");
        assert_eq!(summary["algo"], algo);
        assert_eq!(summary["dof"], 7);
        assert_eq!(summary["steps"], 2000);
        assert_eq!(summary["non_optimal_cycles"], 0);
        assert_eq!(summary["max_joint_limit_violation"], 0.0);
        assert!(summary["max_torque_ratio"].as_f64().unwrap() <= 1.0);
        let csv = std::fs::read_to_string(sub.join("trajectory.csv")).unwrap();
        let mut rows = csv.lines();
        let head: Vec<&str> = rows.next().unwrap().split(',').collect();
        assert_eq!(head.len(), 1 + 3 * 7 + 3 + 5);
        assert_eq!(head[1], "q1");
        assert_eq!(rows.count(), 2001, "one row per cycle and the final state");
        for stem in ["reach_errors", "reach_joints"] {
            for ext in ["png", "svg"] {
                let f = sub.join("figures").join(format!("{stem}.{ext}"));
                assert!(
                    std::fs::metadata(&f)
                        .map(|m| m.len() > 1000)
                        .unwrap_or(false),
                    "{}",
                    f.display()
                );
            }
        }
    }
    let hqp = &lines[1];
    assert!(
        hqp["final_position_error"].as_f64().unwrap() <= 1e-3,
        "{hqp}"
    );
    assert!(
        hqp["final_orientation_error"].as_f64().unwrap() <= 5e-3,
        "{hqp}"
    );
    // WQP's posture term (weight 1e-3) pulls against the pose: within 1 cm.
    assert!(lines[0]["final_position_error"].as_f64().unwrap() <= 1e-2);
}

#[test]
fn usage_errors_exit_2() {
    let dir = out_dir("errors");
    let d = dir.to_str().unwrap();
    let urdf = panda();
    let u = urdf.to_str().unwrap();
    for (args, needle) in [
        (
            vec![
                "sim",
                "--scenario",
                "reach",
                "--algo",
                "hqp-nullspace",
                "--out",
                d,
            ],
            "--robot",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "fixed",
                "--robot",
                u,
                "--tip",
                "panda_hand_tcp",
                "--algo",
                "wqp1",
                "--out",
                d,
            ],
            "reach only",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "reach",
                "--robot",
                u,
                "--tip",
                "panda_hand_tcp",
                "--algo",
                "ghc",
                "--out",
                d,
            ],
            "does not run",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "reach",
                "--robot",
                u,
                "--tip",
                "nowhere",
                "--algo",
                "wqp",
                "--out",
                d,
            ],
            "'nowhere'",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "reach",
                "--robot",
                u,
                "--tip",
                "panda_hand_tcp",
                "--algo",
                "wqp",
                "--f32",
                "--out",
                d,
            ],
            "arm's scenarios",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "reach",
                "--robot",
                u,
                "--algo",
                "wqp",
                "--out",
                d,
            ],
            "--tip",
        ),
    ] {
        let (code, _, err) = wbc(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
