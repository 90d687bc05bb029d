//! The bundled scenarios (`crates/vs-sim/scenarios/`): the paper's experiments
//! (section IV) with the UR5, and free-flying variants.

use std::path::PathBuf;

/// The names of the bundled scenarios, in the order the suite runs them.
pub const BUNDLED: [&str; 8] = [
    "paper-a-reference",
    "paper-b-fov-image-correction",
    "paper-b-fov-pose-correction",
    "paper-b-sheet",
    "paper-c-eye-to-hand-grasp",
    "free-a-reference",
    "free-b-fov-image-correction",
    "free-b-fov-pose-correction",
];

/// The directory of the bundled scenarios.
pub fn scenarios_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios"))
}

/// The path of a bundled scenario.
pub fn bundled_path(name: &str) -> PathBuf {
    scenarios_dir().join(format!("{name}.toml"))
}
