//! The robot description loads with its 22 joints and 1.9 kg, and a broken
//! description is refused with a message that names the file and the fault.

use std::path::Path;

use fuzzy_nostd::Joint;
use gaitlab_sim::{RobotModel, SimError};

const URDF: &str = include_str!("../../robots/robovie-m.urdf");

fn load(text: &str) -> Result<RobotModel, SimError> {
    RobotModel::from_urdf_str(text, Path::new("test.urdf"))
}

fn message(text: &str) -> String {
    load(text)
        .expect_err("the broken URDF was accepted")
        .to_string()
}

#[test]
fn the_robot_has_the_joint_map_and_the_paper_mass() {
    let model = RobotModel::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../robots/robovie-m.urdf"
    )))
    .unwrap();
    let mut names: Vec<&str> = model.joint_names().collect();
    names.sort_unstable();
    let mut expected: Vec<&str> = Joint::ALL.iter().map(|j| j.name()).collect();
    expected.sort_unstable();
    assert_eq!(names, expected);
    assert_eq!(model.link_count(), 23);
    assert!(
        (model.total_mass() - 1.9).abs() < 1e-9,
        "{}",
        model.total_mass()
    );
    // The soles touch the floor when the pelvis is at its documented height.
    assert!((model.standing_root_height() - 0.212).abs() < 1e-6);
}

#[test]
fn malformed_xml_names_the_file() {
    let text = URDF.replacen("</robot>", "", 1);
    let m = message(&text);
    assert!(m.starts_with("robot description test.urdf:"), "{m}");
}

#[test]
fn a_joint_the_controller_does_not_know_is_refused_by_name() {
    let text = URDF.replace("\"left_elbow_pitch\"", "\"left_wrist\"");
    let m = message(&text);
    assert!(
        m.contains("joint `left_wrist` is not in the controller's joint map"),
        "{m}"
    );
    assert!(
        m.contains("left_elbow_pitch"),
        "the message lists the known names: {m}"
    );
}

#[test]
fn limits_that_disagree_with_the_joint_map_are_refused() {
    let original = "lower=\"-0.6\" upper=\"0.6\"";
    assert!(
        URDF.contains(original),
        "the fixture expects waist_roll's limits"
    );
    let text = URDF.replacen(original, "lower=\"-0.7\" upper=\"0.6\"", 1);
    let m = message(&text);
    assert!(
        m.contains("has limits [-0.7, 0.6] but the joint map says [-0.6, 0.6]"),
        "{m}"
    );
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let err = RobotModel::load(Path::new("no/such/robot.urdf")).unwrap_err();
    assert!(matches!(err, SimError::Io { .. }));
    assert!(
        err.to_string()
            .starts_with("cannot read no/such/robot.urdf"),
        "{err}"
    );
}

#[test]
fn the_links_the_simulator_needs_must_exist() {
    let text = URDF.replace("\"torso\"", "\"chest\"");
    let m = message(&text);
    assert!(m.contains("there is no link `torso`"), "{m}");
}
