//! URDF loading (`wbc_host::urdf`): each feature vendors' files use, checked against an
//! equivalent description or a closed form, and one refused file per error.
//!
//! Tolerance `1e-12`: the compared models are the same unit-scale quantities computed along
//! different but short paths (a few dozen operations), so they agree to a few ulps.

use nalgebra::{Matrix3, Rotation3, SVector, Vector3};
use wbc_host::urdf::{load_str, UrdfError, URDF_GRAVITY};
use wbc_kernel::chain::{Body, Chain, Frame, Joint, JointKind, ModelSettings};
use wbc_kernel::model::RobotModel;

const TOL: f64 = 1e-12;

/// A 3-joint arm in vendor style: meshes by `package://`, visual and collision elements, a
/// material, a transmission, a fixed flange, a hand, and two fingers on prismatic joints
/// (the second a mimic of the first) off the chain. `EXTRA` is spliced into the robot.
fn arm(extra: &str, finger_joint: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="testarm">
  <material name="white"><color rgba="1 1 1 1"/></material>
  <link name="base">
    <visual><geometry><mesh filename="package://testarm/meshes/base.dae"/></geometry></visual>
    <inertial><mass value="4"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 -0.02 0.1" rpy="0.3 -0.2 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0015" izz="0.01"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://testarm/meshes/l1.dae"/></geometry><material name="white"/></visual>
    <collision><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/></inertial>
    <collision><geometry><box size="0.3 0.05 0.05"/></geometry></collision>
  </link>
  <link name="l3">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial>
  </link>
  <link name="flange"/>
  <link name="hand">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0004"/></inertial>
  </link>
  <link name="finger_left">
    <inertial><origin xyz="0 0.01 0.02" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="finger_right">
    <inertial><origin xyz="0 -0.01 0.02" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="tcp"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0"/><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="87" velocity="2.1"/>
  </joint>
  <joint name="j2" type="continuous">
    <origin xyz="0 0 0.2" rpy="-1.5707963267948966 0 0"/><parent link="l1"/><child link="l2"/>
    <axis xyz="0 0 1"/><limit effort="50" velocity="2.5"/>
  </joint>
  <joint name="j3" type="prismatic">
    <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/><parent link="l2"/><child link="l3"/>
    <axis xyz="0 0 2"/><limit lower="0" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <origin xyz="0 0 0.1" rpy="0 0 0.7"/><parent link="l3"/><child link="flange"/>
  </joint>
  <joint name="hand_joint" type="fixed">
    <origin xyz="0 0 0.01" rpy="0 0 -0.785"/><parent link="flange"/><child link="hand"/>
  </joint>
  <joint name="finger_joint1" type="{finger_joint}">
    <origin xyz="0 0 0.06" rpy="0 0 0"/><parent link="hand"/><child link="finger_left"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="finger_joint2" type="{finger_joint}">
    <origin xyz="0 0 0.06" rpy="0 0 0"/><parent link="hand"/><child link="finger_right"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="finger_joint1"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <origin xyz="0 0 0.1" rpy="0 0 0"/><parent link="hand"/><child link="tcp"/>
  </joint>
  <transmission name="j1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="j1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  {extra}
</robot>"#
    )
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= TOL)
}

#[test]
fn a_vendor_style_file_loads_with_names_limits_and_kinds() {
    let c = load_str(&arm("", "prismatic"), "tcp").unwrap();
    assert_eq!(c.robot, "testarm");
    assert_eq!(c.joint_names, ["j1", "j2", "j3"]);
    assert_eq!(c.dof(), 3);
    let kinds: Vec<_> = c.joints.iter().map(|j| j.kind).collect();
    assert_eq!(
        kinds,
        [
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Prismatic
        ]
    );
    assert_eq!(c.gravity, URDF_GRAVITY);
    assert_eq!((c.limits[0].lower, c.limits[0].upper), (-2.8, 2.8));
    assert_eq!((c.limits[0].effort, c.limits[0].velocity), (87.0, 2.1));
    // Continuous: no position limit.
    assert_eq!(
        (c.limits[1].lower, c.limits[1].upper),
        (f64::NEG_INFINITY, f64::INFINITY)
    );
    assert_eq!((c.limits[2].upper, c.limits[2].effort), (0.2, 100.0));
    // The base link's mass is not part of the chain.
    let total: f64 = c.bodies.iter().map(|b| b.mass).sum();
    assert!((total - (2.5 + 1.5 + 0.8 + 0.6 + 0.1)).abs() <= TOL);
    assert!(c.chain::<3>().is_some());
    assert!(c.chain::<4>().is_none());
}

/// Fingers on movable joints off the chain are locked at zero: the model equals the one in
/// which they hang on fixed joints. The tip through three fixed joints: the composed frame.
#[test]
fn joints_off_the_chain_are_locked_and_fixed_joints_compose() {
    let moving = load_str(&arm("", "prismatic"), "tcp").unwrap();
    let fixed = load_str(&arm("", "fixed"), "tcp").unwrap();
    let (a, b) = (moving.chain::<3>().unwrap(), fixed.chain::<3>().unwrap());
    let q = SVector::<f64, 3>::new(0.3, -0.7, 0.05);
    let qd = SVector::<f64, 3>::new(0.5, 1.1, -0.2);
    let (ma, mb) = (a.evaluate(&q, &qd), b.evaluate(&q, &qd));
    assert!(close(ma.mass.as_slice(), mb.mass.as_slice()));
    assert!(close(ma.bias.as_slice(), mb.bias.as_slice()));
    // Tip = l3's frame then flange (0 0 0.1, yaw 0.7), hand (0 0 0.01, yaw -0.785), tcp (0 0 0.1).
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner();
    let r_tip = rz(0.7) * rz(-0.785);
    let p_tip = Vector3::new(0.0, 0.0, 0.1)
        + rz(0.7) * Vector3::new(0.0, 0.0, 0.01)
        + r_tip * Vector3::new(0.0, 0.0, 0.1);
    let t = &moving.tip;
    assert!(close(&t.translation, p_tip.as_slice()));
    let rt = Matrix3::from_fn(|i, j| t.rotation[i][j]);
    assert!((rt - r_tip).abs().max() <= TOL);
}

/// The merged last body against the parallel-axis theorem written out here: l3, hand and the
/// two fingers (each inertia turned into l3's frame and moved to the common centre of mass).
#[test]
fn links_fixed_to_a_body_merge_their_inertia() {
    let c = load_str(&arm("", "prismatic"), "tcp").unwrap();
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner();
    let hand_r = rz(0.7) * rz(-0.785);
    let hand_p = Vector3::new(0.0, 0.0, 0.1) + rz(0.7) * Vector3::new(0.0, 0.0, 0.01);
    // (mass, COM in l3's frame, inertia about own COM in l3's axes)
    let parts = [
        (
            0.8,
            Vector3::new(0.0, 0.0, 0.05),
            Matrix3::from_diagonal(&Vector3::new(0.001, 0.001, 0.0005)),
        ),
        (
            0.6,
            hand_p + hand_r * Vector3::new(0.0, 0.0, 0.04),
            hand_r
                * Matrix3::from_diagonal(&Vector3::new(0.0008, 0.0006, 0.0004))
                * hand_r.transpose(),
        ),
        (
            0.05,
            hand_p + hand_r * Vector3::new(0.0, 0.01, 0.08),
            hand_r * Matrix3::from_diagonal(&Vector3::new(1e-5, 1e-5, 1e-5)) * hand_r.transpose(),
        ),
        (
            0.05,
            hand_p + hand_r * Vector3::new(0.0, -0.01, 0.08),
            hand_r * Matrix3::from_diagonal(&Vector3::new(1e-5, 1e-5, 1e-5)) * hand_r.transpose(),
        ),
    ];
    let m: f64 = parts.iter().map(|p| p.0).sum();
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / m;
    let mut i = Matrix3::zeros();
    for (mi, ci, ii) in &parts {
        let d = ci - com;
        i += ii + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *mi;
    }
    let b = &c.bodies[2];
    assert!((b.mass - m).abs() <= TOL);
    assert!(close(&b.com, com.as_slice()));
    let got = [
        b.inertia[0],
        b.inertia[1],
        b.inertia[2],
        b.inertia[3],
        b.inertia[4],
        b.inertia[5],
    ];
    let want = [
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)],
    ];
    assert!(close(&got, &want), "{got:?} vs {want:?}");
}

/// A rotated inertial frame with off-diagonal inertia equals the same inertia written out in
/// the link's axes (`R I R'`), and the axis `0 0 2` is normalised.
#[test]
fn rotated_inertial_frames_and_unnormalised_axes() {
    let c = load_str(&arm("", "prismatic"), "tcp").unwrap();
    let r = Frame::from_xyz_rpy([0.0; 3], [0.3, -0.2, 0.1]);
    let r = Matrix3::from_fn(|i, j| r.rotation[i][j]);
    let i0 = Matrix3::new(
        0.03, 0.001, -0.002, 0.001, 0.025, 0.0015, -0.002, 0.0015, 0.01,
    );
    let i = r * i0 * r.transpose();
    let b = &c.bodies[0];
    let got = b.inertia;
    let want = [
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)],
    ];
    assert!(close(&got, &want), "{got:?} vs {want:?}");
    assert!(close(&b.com, &[0.01, -0.02, 0.1]));
    // The chain normalises the axis: a unit slide of j3 moves the tip by 1.
    let ch = c.chain::<3>().unwrap();
    let z = SVector::<f64, 3>::zeros();
    let p0 = ch.evaluate(&z, &z).tip_position;
    let p1 = ch
        .evaluate(&SVector::<f64, 3>::new(0.0, 0.0, 0.1), &z)
        .tip_position;
    assert!(((p1 - p0).norm() - 0.1).abs() <= TOL);
}

/// The loaded chain equals the same robot written directly as kernel joints and bodies.
#[test]
fn a_minimal_file_equals_the_chain_written_by_hand() {
    let text = r#"<robot name="two">
      <link name="world"/>
      <link name="a"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0.1 0"/><mass value="2"/>
        <inertia ixx="0.04" ixy="0.001" ixz="0" iyy="0.05" iyz="0" izz="0.06"/></inertial></link>
      <joint name="ja" type="revolute"><parent link="world"/><child link="a"/>
        <origin xyz="0 0 0.5" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
      <joint name="jb" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.4 0 0"/><axis xyz="1 0 0"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
    </robot>"#;
    let c = load_str(text, "b").unwrap();
    let joints = [
        Joint {
            kind: JointKind::Revolute,
            origin: Frame::from_xyz_rpy([0.0, 0.0, 0.5], [0.1, 0.2, 0.3]),
            axis: [0.0, 1.0, 0.0],
        },
        Joint {
            kind: JointKind::Revolute,
            origin: Frame::from_xyz_rpy([0.4, 0.0, 0.0], [0.0; 3]),
            axis: [1.0, 0.0, 0.0],
        },
    ];
    let bodies = [
        Body {
            mass: 1.0,
            com: [0.2, 0.0, 0.0],
            inertia: [0.01, 0.02, 0.03, 0.0, 0.0, 0.0],
        },
        Body {
            mass: 2.0,
            com: [0.0, 0.1, 0.0],
            inertia: [0.04, 0.05, 0.06, 0.001, 0.0, 0.0],
        },
    ];
    let hand = Chain::new(
        &joints,
        &bodies,
        &Frame::identity(),
        [0.0, 0.0, -9.81],
        &ModelSettings::default(),
    )
    .unwrap();
    let loaded = c.chain::<2>().unwrap();
    for (q, qd) in [([0.3, -0.4], [1.0, 0.5]), ([-1.0, 0.9], [-0.2, 2.0])] {
        let (q, qd) = (SVector::from(q), SVector::from(qd));
        let (a, b) = (hand.evaluate(&q, &qd), loaded.evaluate(&q, &qd));
        assert!(close(a.mass.as_slice(), b.mass.as_slice()));
        assert!(close(a.bias.as_slice(), b.bias.as_slice()));
        assert!(close(a.jacobian.as_slice(), b.jacobian.as_slice()));
        assert!(close(a.jdot_qd.as_slice(), b.jdot_qd.as_slice()));
        assert!(close(a.tip_position.as_slice(), b.tip_position.as_slice()));
    }
}

#[test]
fn each_error_is_refused_naming_the_element() {
    let base = arm("", "prismatic");
    let err = |text: &str, tip: &str| load_str(text, tip).unwrap_err();
    let msg = |e: &UrdfError| e.to_string();
    // Malformed files.
    assert!(matches!(
        err("<robot name='x'><link name='a'>", "a"),
        UrdfError::Parse(_)
    ));
    assert!(matches!(err("not xml at all", "a"), UrdfError::Parse(_)));
    // A missing tip.
    let e = err(&base, "gripper_tcp");
    assert_eq!(e, UrdfError::MissingTip("gripper_tcp".into()));
    assert!(msg(&e).contains("gripper_tcp"));
    // A floating or planar joint on the chain.
    for kind in ["floating", "planar"] {
        let t = base.replace(
            r#"<joint name="j2" type="continuous">"#,
            &format!(r#"<joint name="j2" type="{kind}">"#),
        );
        let e = err(&t, "tcp");
        assert_eq!(
            e,
            UrdfError::JointType {
                joint: "j2".into(),
                kind: kind.into()
            }
        );
        assert!(msg(&e).contains("'j2'") && msg(&e).contains(kind));
    }
    // ... while off the chain it is locked like any other joint.
    let t = base.replace(
        r#"<joint name="finger_joint1" type="prismatic">"#,
        r#"<joint name="finger_joint1" type="floating">"#,
    );
    assert!(load_str(&t, "tcp").is_ok());
    // A mimic joint on the chain.
    let t = base.replace(
        r#"<child link="l3"/>"#,
        r#"<child link="l3"/><mimic joint="j2"/>"#,
    );
    assert_eq!(err(&t, "tcp"), UrdfError::MimicOnChain("j3".into()));
    // No movable joint between root and tip.
    assert_eq!(err(&base, "base"), UrdfError::NoJoints("base".into()));
    // Two roots, an unknown link, a link with two parents.
    let t = base.replace(
        "<link name=\"tcp\"/>",
        "<link name=\"tcp\"/><link name=\"stray\"/>",
    );
    assert!(matches!(err(&t, "tcp"), UrdfError::Root(r) if r.len() == 2));
    let t = base.replace(
        r#"<parent link="l2"/><child link="l3"/>"#,
        r#"<parent link="l9"/><child link="l3"/>"#,
    );
    assert_eq!(
        err(&t, "tcp"),
        UrdfError::UnknownLink {
            joint: "j3".into(),
            link: "l9".into()
        }
    );
    let t = arm(
        r#"<joint name="again" type="fixed"><parent link="l1"/><child link="l3"/></joint>"#,
        "prismatic",
    );
    assert_eq!(err(&t, "tcp"), UrdfError::TwoParents("l3".into()));
    // A zero axis, a negative mass: the chain's checks, naming the URDF element.
    let t = base.replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let e = err(&t, "tcp");
    assert!(msg(&e).contains("joint 'j3'"), "{e}");
    let t = base.replace(r#"<mass value="1.5"/>"#, r#"<mass value="-1.5"/>"#);
    let e = err(&t, "tcp");
    assert!(msg(&e).contains("link 'l2'"), "{e}");
}
