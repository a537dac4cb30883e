//! The named presets and constants that front ends list (`hexcpg._core` exports them).

use hexcpg_env::robot::{RobotModel, ROBOT_PRESETS};
use hexcpg_env::terrain::{paper_obstacle_heights, PAPER_HEIGHTS};

#[test]
fn every_listed_robot_preset_resolves_and_names_itself() {
    for name in ROBOT_PRESETS {
        let m = RobotModel::preset(name).unwrap();
        m.validate().unwrap();
        assert_eq!(m.name(), name);
    }
    assert!(RobotModel::preset("custom").is_err());
}

#[test]
fn obstacle_heights_are_the_paper_heights_without_flat_ground() {
    let h = paper_obstacle_heights();
    assert_eq!(h.len() + 1, PAPER_HEIGHTS.len());
    assert!(h.iter().all(|&x| x > 0.0 && PAPER_HEIGHTS.contains(&x)));
}
