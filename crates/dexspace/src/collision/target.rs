//! A broad phase per IK target: the links fixed to the tool (the tool frame and
//! the last joint's frame, which moves rigidly with it) sit where the target puts
//! them, whatever the solution. When one of them touches an obstacle, every
//! solution of the target collides: no IK branch needs placing or checking.
//! Maps ask this once per (cube, attitude) before they solve.

use super::checker::Checker;
use super::distance::gap_until;
use crate::math::{Pose, Real};

/// The tool-fixed links of a checker's robot and where they sit relative to the tool.
#[derive(Debug, Clone)]
pub struct TargetCheck {
    /// (link, `tool_from_link_frame`).
    links: Vec<(usize, Pose)>,
}

impl TargetCheck {
    /// The check for `checker`; `None` when it checks no scene or no link is fixed
    /// to the tool.
    pub fn new(checker: &Checker) -> Option<TargetCheck> {
        if !checker.mode().checks_scene() || checker.scene().obstacles().is_empty() {
            return None;
        }
        let g = checker.geometry();
        let model = g.model();
        let dof = model.dof();
        let mut scratch = checker.scratch();
        let q: Vec<Real> = model.joints().iter().map(|j| j.limits.clamp(0.0)).collect();
        scratch.place(g, model, &q);
        let tool_inv = scratch.frames()[dof + 1].inverse();
        let links: Vec<(usize, Pose)> = g
            .links()
            .iter()
            .enumerate()
            .filter(|(_, l)| l.frame() >= dof && l.frame() > 0)
            .map(|(li, l)| (li, tool_inv * scratch.frames()[l.frame()]))
            .collect();
        (!links.is_empty()).then_some(TargetCheck { links })
    }

    /// Whether a link fixed to the tool touches an obstacle (its margin included)
    /// when the tool is at `world_from_tool`: then every solution collides.
    pub fn blocks(&self, checker: &Checker, world_from_tool: &Pose) -> bool {
        let g = checker.geometry();
        let obstacles = checker.scene().obstacles();
        // Each link placed once; its non-exempt obstacles in turn (any contact
        // blocks, so the order does not matter).
        for (li, tool_from_link) in &self.links {
            let frame = world_from_tool * tool_from_link;
            let (c, r) = g.links()[*li].bound();
            let centre = (frame * nalgebra::Point3::from(c)).coords;
            for o in checker.obstacles_of(*li).iter().map(|&oi| &obstacles[oi]) {
                if super::checker::sphere_apart(&centre, r, o) {
                    continue;
                }
                for body in g.links()[*li].bodies() {
                    let pose = frame * body.pose;
                    if let Some(contact) = super::shortcut::obstacle_contact(&body.shape, &pose, o) {
                        if contact {
                            return true;
                        }
                        continue;
                    }
                    if gap_until(&body.shape, &pose, &o.shape, &o.pose, o.margin) - o.margin <= 0.0 {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{Body, LinkSpec, RobotGeometry, Shape, parse_scene};
    use crate::math::Translation3;
    use crate::model::Model;

    #[test]
    fn a_tool_sphere_below_the_floor_blocks_every_solution() {
        // The planar 3R arm (unit links in z = 0) with a 0.1 m sphere on its tool.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3r-unit.toml");
        let model = Model::load(path.to_str().unwrap()).unwrap();
        let links = vec![LinkSpec {
            name: "tip".into(),
            frame: model.dof() + 1,
            bodies: vec![Body {
                shape: Shape::sphere(0.1).unwrap(),
                pose: Pose::identity(),
            }],
            parent: None,
        }];
        let g = RobotGeometry::new(&model, links).unwrap();
        let floor = parse_scene(
            "[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.05]\n",
            "scene.toml",
            std::path::Path::new("."),
        )
        .unwrap();
        // A floor at z = -0.05 touches the sphere (z ∈ [-0.1, 0.1]) at q = 0: exempt.
        let c = Checker::new(
            &model,
            Some(g.clone()),
            None,
            floor,
            crate::collision::CollisionMode::Scene,
        )
        .unwrap()
        .unwrap();
        assert_eq!(c.exempt(), &[(0, 0)]);
        let t = TargetCheck::new(&c).unwrap();
        assert!(!t.blocks(&c, &Pose::identity()), "exempt link");
        let low = parse_scene(
            "[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.5]\n",
            "scene.toml",
            std::path::Path::new("."),
        )
        .unwrap();
        let c = Checker::new(&model, Some(g), None, low, crate::collision::CollisionMode::Scene)
            .unwrap()
            .unwrap();
        let t = TargetCheck::new(&c).unwrap();
        let at = |z: Real| Pose::from_parts(Translation3::new(2.0, 0.0, z), Default::default());
        // A floor at z = -0.5; the sphere spans [z - 0.1, z + 0.1].
        assert!(t.blocks(&c, &at(-0.45)));
        assert!(!t.blocks(&c, &at(-0.35)));
    }
}
