//! Every bad input gives an `Err` naming the file, link, joint or value.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use vs_geom::Pose;
use vs_geom::Twist;
use vs_robot::{
    BundledRobot, Chain, ChainData, EyeInHand, EyeToHand, JacobianFrame, RigData, RobotError,
    robots_dir,
};

const TWO_LINKS: &str = r#"<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
  <joint name="j2" type="JOINT_TYPE"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="AXIS"/></joint>
</robot>"#;

fn xml(joint_type: &str, axis: &str) -> String {
    TWO_LINKS
        .replace("JOINT_TYPE", joint_type)
        .replace("AXIS", axis)
}

#[test]
fn missing_file_names_the_file() {
    let e = Chain::from_urdf_file("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(
        matches!(&e, RobotError::Io { path, .. } if path == &PathBuf::from("/nonexistent/robot.urdf")),
        "{e:?}"
    );
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
}

#[test]
fn malformed_xml_names_the_file() {
    let dir = std::env::temp_dir().join(format!("vs-robot-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.urdf");
    std::fs::write(&path, "<robot name=\"r\"><link name=\"a\"></robot>").unwrap();
    let e = Chain::from_urdf_file(&path, "a", "a").unwrap_err();
    assert!(
        matches!(&e, RobotError::Parse { source_name, .. } if source_name.contains("broken.urdf")),
        "{e:?}"
    );
    let e = Chain::from_urdf_str("not xml at all <<<", "a", "b").unwrap_err();
    assert!(
        matches!(&e, RobotError::Parse { source_name, .. } if source_name == "<string>"),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_link_is_named() {
    let e = Chain::from_urdf_file(BundledRobot::Ur5.path(), "base_link", "tool9").unwrap_err();
    match &e {
        RobotError::UnknownLink {
            link,
            source_name,
            known,
        } => {
            assert_eq!(link, "tool9");
            assert!(source_name.ends_with("ur5_robot.urdf"));
            assert!(known.contains("tool0"));
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("tool9"));
}

#[test]
fn no_path_between_links() {
    // two separate trees in one file
    let xml = r#"<robot name="r"><link name="a"/><link name="b"/><link name="x"/><link name="y"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="k" type="fixed"><parent link="x"/><child link="y"/></joint></robot>"#;
    let e = Chain::from_urdf_str(xml, "b", "y").unwrap_err();
    assert!(
        matches!(&e, RobotError::NoPath { base, tip, .. } if base == "b" && tip == "y"),
        "{e:?}"
    );
}

#[test]
fn unsupported_joint_types_on_the_path() {
    for t in ["floating", "planar"] {
        let e = Chain::from_urdf_str(&xml(t, "0 0 1"), "a", "c").unwrap_err();
        assert!(
            matches!(&e, RobotError::UnsupportedJoint { joint, kind, .. } if joint == "j2" && kind == t),
            "{e:?}"
        );
        // not on the path: fine
        assert_eq!(
            Chain::from_urdf_str(&xml(t, "0 0 1"), "a", "b")
                .unwrap()
                .dof(),
            1
        );
    }
    // a mimic joint on the path (the Panda's second finger)
    let e = Chain::from_urdf_file(
        BundledRobot::Panda.path(),
        "panda_link0",
        "panda_rightfinger",
    )
    .unwrap_err();
    assert!(
        matches!(&e, RobotError::UnsupportedJoint { joint, kind, .. } if joint == "panda_finger_joint2" && kind == "mimic"),
        "{e:?}"
    );
}

#[test]
fn zero_axis_on_a_moving_joint_but_not_on_a_fixed_one() {
    let e = Chain::from_urdf_str(&xml("continuous", "0 0 0"), "a", "c").unwrap_err();
    assert!(
        matches!(&e, RobotError::InvalidJoint { joint, .. } if joint == "j2"),
        "{e:?}"
    );
    let chain = Chain::from_urdf_str(&xml("fixed", "0 0 0"), "a", "c").unwrap();
    assert_eq!(chain.dof(), 1);
    let e = Chain::from_urdf_str(&xml("revolute", "0 nan 1"), "a", "c").unwrap_err();
    assert!(
        matches!(&e, RobotError::InvalidJoint { joint, .. } if joint == "j2"),
        "{e:?}"
    );
}

#[test]
fn malformed_trees() {
    let two_parents = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>
      <joint name="k" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#;
    let e = Chain::from_urdf_str(two_parents, "a", "c").unwrap_err();
    assert!(
        matches!(&e, RobotError::MalformedTree { reason, .. } if reason.contains("'j'") && reason.contains("'k'")),
        "{e:?}"
    );
    let undeclared = r#"<robot name="r"><link name="a"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="ghost"/></joint></robot>"#;
    let e = Chain::from_urdf_str(undeclared, "a", "a").unwrap_err();
    assert!(
        matches!(&e, RobotError::MalformedTree { reason, .. } if reason.contains("ghost")),
        "{e:?}"
    );
    let cycle = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    let e = Chain::from_urdf_str(cycle, "a", "b").unwrap_err();
    assert!(
        matches!(&e, RobotError::MalformedTree { reason, .. } if reason.contains("cycle")),
        "{e:?}"
    );
}

#[test]
fn wrong_q_length_and_non_finite_q() {
    let chain = BundledRobot::Ur5.chain().unwrap();
    let mut data = ChainData::new(&chain);
    let e = chain.forward_kinematics(&mut data, &[0.0; 5]).unwrap_err();
    assert!(
        matches!(
            e,
            RobotError::DimensionMismatch {
                expected: 6,
                got: 5,
                ..
            }
        ),
        "{e:?}"
    );
    let e = chain
        .jacobian(
            &mut data,
            &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
            JacobianFrame::Tip,
        )
        .unwrap_err();
    assert!(
        matches!(&e, RobotError::NonFiniteJoint { index: 2, joint, .. } if joint == "elbow_joint"),
        "{e:?}"
    );
    assert!(e.to_string().contains("elbow_joint"));
    let e = chain
        .check_limits(&[0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        matches!(e, RobotError::NonFiniteJoint { index: 1, .. }),
        "{e:?}"
    );
    // a workspace built for another chain
    let panda = BundledRobot::Panda.chain().unwrap();
    let mut other = ChainData::new(&panda);
    let e = chain.forward_kinematics(&mut other, &[0.0; 6]).unwrap_err();
    assert!(
        matches!(
            e,
            RobotError::DimensionMismatch {
                expected: 6,
                got: 7,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn rig_bad_inputs() {
    let rig = EyeInHand::new(BundledRobot::Ur5.chain().unwrap(), Pose::identity());
    let mut data = RigData::new(&rig.chain);
    let q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
    let mut q_dot = [0.0; 6];
    let bad = Twist::new([0.0, f64::NAN, 0.0], [0.0; 3]);
    assert!(matches!(
        rig.joint_velocity(&mut data, &q, &bad, &mut q_dot),
        Err(RobotError::Geom(_))
    ));
    let mut short = [0.0; 5];
    assert!(matches!(
        rig.joint_velocity(&mut data, &q, &Twist::zero(), &mut short),
        Err(RobotError::DimensionMismatch {
            expected: 6,
            got: 5,
            ..
        })
    ));
    assert!(matches!(
        rig.camera_twist(&mut data, &q, &[0.0, 0.0, 0.0, 0.0, 0.0, f64::NAN]),
        Err(RobotError::NonFiniteJoint { index: 5, .. })
    ));
    let mut bad_damping = rig.clone();
    bad_damping.damping.max_damping = -1.0;
    assert!(matches!(
        bad_damping.joint_velocity(&mut data, &q, &Twist::zero(), &mut q_dot),
        Err(RobotError::InvalidParameter { .. })
    ));
    let e2h = EyeToHand::new(
        BundledRobot::Ur5.chain().unwrap(),
        Pose::identity(),
        Pose::identity(),
    );
    assert!(matches!(
        e2h.c_m_o(&mut data, &[0.0; 3]),
        Err(RobotError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        e2h.joint_velocity(&mut data, &q, &bad, &mut q_dot),
        Err(RobotError::Geom(_))
    ));
}

#[test]
fn robots_dir_holds_the_bundled_files_and_licences() {
    for robot in BundledRobot::ALL {
        assert!(robot.path().is_file(), "{:?}", robot.path());
    }
    assert!(robots_dir().join("SOURCES.md").is_file());
    for l in [
        "example-robot-data.LICENSE",
        "panda_description.LICENSE",
        "iiwa_stack.LICENSE.txt",
        "drake_models_iiwa_description.LICENSE.TXT",
    ] {
        assert!(robots_dir().join("licenses").join(l).is_file(), "{l}");
    }
}

#[test]
fn compiled_in_urdfs_are_the_files() {
    for robot in BundledRobot::ALL {
        let file = std::fs::read_to_string(robot.path()).unwrap();
        assert_eq!(robot.urdf(), file, "{robot:?}");
        assert_eq!(BundledRobot::from_name(robot.name()), Some(robot));
        let from_file =
            Chain::from_urdf_file(robot.path(), robot.base_link(), robot.tip_link()).unwrap();
        assert_eq!(robot.chain().unwrap().dof(), from_file.dof());
    }
    let e = BundledRobot::Ur5
        .chain_between("base_link", "tool9")
        .unwrap_err();
    assert!(e.to_string().contains("bundled ur5_robot.urdf"), "{e}");
}

/// `n` `<link>` elements nested inside `<robot>`: `n + 1` levels.
fn nested(n: usize) -> String {
    let mut s = String::from("<robot name=\"r\">");
    for _ in 0..n {
        s.push_str("<link name=\"a\">");
    }
    for _ in 0..n {
        s.push_str("</link>");
    }
    s.push_str("</robot>");
    s
}

/// 20,000 nested elements overflowed the stack inside urdf-rs's reader (the
/// process aborted). They are refused before parsing, naming the source; this
/// test thread has the default 2 MiB stack, so a file that reached the parser
/// would abort the test binary.
#[test]
fn deep_nesting_is_refused_before_parsing() {
    let xml = nested(20_000);
    let e = Chain::from_urdf_str(&xml, "a", "a").unwrap_err();
    assert!(
        matches!(&e, RobotError::TooLarge { source_name, reason }
            if source_name == "<string>" && reason.contains("64")),
        "{e:?}"
    );
    let dir = std::env::temp_dir().join(format!("vs-robot-deep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("deep.urdf");
    std::fs::write(&path, &xml).unwrap();
    let e = Chain::from_urdf_file(&path, "a", "a").unwrap_err();
    assert!(e.to_string().contains("deep.urdf"), "{e}");
    assert!(matches!(e, RobotError::TooLarge { .. }), "{e:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The depth bound is exact: 64 levels reach the parser (which reads the
/// outer link and skips what it nests), 65 do not.
#[test]
fn depth_bound_is_exact() {
    assert_eq!(vs_robot::MAX_URDF_DEPTH, 64);
    let chain = Chain::from_urdf_str(&nested(63), "a", "a").unwrap();
    assert_eq!(chain.dof(), 0);
    let e = Chain::from_urdf_str(&nested(64), "a", "a").unwrap_err();
    assert!(matches!(e, RobotError::TooLarge { .. }), "{e:?}");
}

/// A file above the size bound is refused from its metadata, before it is
/// read (a sparse file: no 16 MiB written).
#[test]
fn oversized_file_is_refused_before_reading() {
    let dir = std::env::temp_dir().join(format!("vs-robot-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.urdf");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(vs_robot::MAX_URDF_BYTES + 1).unwrap();
    drop(f);
    let e = Chain::from_urdf_file(&path, "a", "a").unwrap_err();
    assert!(
        matches!(&e, RobotError::TooLarge { source_name, reason }
            if source_name.contains("big.urdf") && reason.contains("16777217")),
        "{e:?}"
    );
    let text = " ".repeat(vs_robot::MAX_URDF_BYTES as usize + 1);
    let e = Chain::from_urdf_str(&text, "a", "a").unwrap_err();
    assert!(matches!(e, RobotError::TooLarge { .. }), "{e:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every bundled URDF passes the guard.
#[test]
fn bundled_urdfs_pass_the_guard() {
    for r in BundledRobot::ALL {
        r.chain().unwrap();
    }
}

/// A joint origin beyond the bounds (1e300 m, a typed-in 1e3 rad) is refused
/// naming the joint, instead of a chain whose poses are all rounding.
#[test]
fn origins_out_of_range_name_the_joint() {
    for (from, to) in [
        (
            r#"<origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>"#,
            r#"<origin xyz="1e300 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>"#,
        ),
        (
            r#"<origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>"#,
            r#"<origin xyz="0 0 1" rpy="0 1000 0"/><axis xyz="0 0 1"/>"#,
        ),
    ] {
        let text = xml("revolute", "0 0 1").replacen(from, to, 1);
        let err = Chain::from_urdf_str(&text, "a", "c").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("j1") && msg.contains("out of range"), "{msg}");
    }
}

/// A FIFO given as the URDF is refused at once (`open` would block until a
/// writer came).
#[cfg(unix)]
#[test]
fn a_fifo_is_not_opened() {
    let dir = std::env::temp_dir().join(format!("vs-robot-fifo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("robot.urdf");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let err = Chain::from_urdf_file(&fifo, "a", "c").unwrap_err();
    assert!(err.to_string().contains("not a regular file"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
