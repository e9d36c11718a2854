//! What the early link tests' unit tests share (tests only; also the IK's tests of them): the shipped UR5 with
//! capsules and scenes from TOML text.

use crate::collision::{RobotGeometry, Scene, parse_scene, toml_geometry};
use crate::model::Model;

/// The project's `robots/` folder.
pub(crate) fn robots() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

/// `robots/ur5-collision.toml`: the model and its capsules.
pub(crate) fn ur5() -> (Model, RobotGeometry) {
    let path = robots().join("ur5-collision.toml");
    let model = Model::load(path.to_str().unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let g = toml_geometry(&text, "ur5-collision.toml", &model).unwrap().unwrap();
    (model, g)
}

/// A scene from TOML text.
pub(crate) fn scene(text: &str) -> Scene {
    parse_scene(text, "scene.toml", std::path::Path::new(".")).unwrap()
}
