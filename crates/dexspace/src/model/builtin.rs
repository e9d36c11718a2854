//! Robots shipped with dexspace. Each is a file in `robots/` (embedded at build
//! time); `robots/SOURCES.md` says where every parameter came from.

use super::{Model, ModelError, file::parse_toml, urdf::parse_urdf};

/// The format of a built-in robot's file.
enum Format {
    /// A dexspace TOML robot file.
    Toml,
    /// A URDF file, read with the default base and tip links.
    Urdf,
}

/// `(name, format, file text)` of every built-in robot.
const ROBOTS: &[(&str, Format, &str)] = &[
    (
        "paper-7r",
        Format::Toml,
        include_str!("../../../../robots/paper-7r.toml"),
    ),
    ("ur5", Format::Toml, include_str!("../../../../robots/ur5.toml")),
    ("panda", Format::Toml, include_str!("../../../../robots/panda.toml")),
    (
        "abb-irb120",
        Format::Urdf,
        include_str!("../../../../robots/abb_irb120.urdf"),
    ),
];

/// Names of the built-in robots.
pub const NAMES: &[&str] = &["paper-7r", "ur5", "panda", "abb-irb120"];

/// The built-in robot `name`, if there is one.
pub fn get(name: &str) -> Option<Result<Model, ModelError>> {
    ROBOTS.iter().find(|(n, ..)| *n == name).map(|(n, format, text)| {
        let shown = format!("built-in robot `{n}`");
        match format {
            Format::Toml => parse_toml(text, &shown),
            Format::Urdf => parse_urdf(text, &shown, None, None),
        }
    })
}

/// The paper's 7R arm (docs/conventions.md §1), for tests, examples and benchmarks.
pub fn paper_7r() -> Model {
    get("paper-7r")
        .expect("paper-7r is built in")
        .expect("the built-in paper-7r file is valid")
}

/// The Universal Robots UR5 (CB3), standard DH from UR's published parameters.
pub fn ur5() -> Model {
    get("ur5")
        .expect("ur5 is built in")
        .expect("the built-in ur5 file is valid")
}

/// The Franka Emika Panda (flange frame as tool), modified DH from Franka's
/// published parameters.
pub fn panda() -> Model {
    get("panda")
        .expect("panda is built in")
        .expect("the built-in panda file is valid")
}

/// The ABB IRB 120-3/0.58, from its ROS-Industrial URDF (tool frame `tool0`).
pub fn abb_irb120() -> Model {
    get("abb-irb120")
        .expect("abb-irb120 is built in")
        .expect("the built-in abb-irb120 file is valid")
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_builtin_loads_and_names_match() {
        assert_eq!(super::NAMES.len(), super::ROBOTS.len());
        for (name, ..) in super::ROBOTS {
            assert!(super::NAMES.contains(name));
            let m = super::get(name).unwrap().unwrap();
            assert!(m.dof() > 0);
        }
    }
}
