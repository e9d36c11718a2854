//! A broad phase per IK target: the links fixed to the tool (the tool frame and
//! the last joint's frame, which moves rigidly with it) sit where the target puts
//! them, whatever the solution. When one of them touches an obstacle, every
//! solution of the target collides: no IK branch needs placing or checking.
//! Maps ask this once per (cube, attitude) before they solve.

use super::checker::Checker;
use super::distance::gap_until;
use crate::math::{Pose, Real, Vector3};

/// Slack (m) added to [`TargetCheck::clear_around`]'s sphere: far above the
/// rounding of the links' placement (≈1e-15 m) and the contact shortcuts' 1e-9 m
/// band, so a clear sphere means every [`TargetCheck::blocks`] there answers no.
const CLEAR_SLACK: Real = 1e-6;

/// The tool-fixed links of a checker's robot and where they sit relative to the tool.
#[derive(Debug, Clone)]
pub struct TargetCheck {
    /// (link, `tool_from_link_frame`).
    links: Vec<(usize, Pose)>,
    /// The radius (m) about the tool point holding every tool-fixed link, plus
    /// [`CLEAR_SLACK`].
    reach: Real,
    /// The obstacles any tool-fixed link is checked against.
    obstacles: Vec<usize>,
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
        let reach = links
            .iter()
            .map(|(li, tool_from_link)| {
                let (c, r) = g.links()[*li].bound();
                (tool_from_link * nalgebra::Point3::from(c)).coords.norm() + r
            })
            .fold(0.0, Real::max)
            + CLEAR_SLACK;
        let mut obstacles: Vec<usize> = links
            .iter()
            .flat_map(|(li, _)| checker.obstacles_of(*li).to_vec())
            .collect();
        obstacles.sort_unstable();
        obstacles.dedup();
        (!links.is_empty()).then_some(TargetCheck {
            links,
            reach,
            obstacles,
        })
    }

    /// Whether every tool-fixed link is apart from the scene for any tool
    /// attitude at the tool point `point` (world): the sphere about it holding
    /// them is apart from each of their obstacles (margins included). Then
    /// [`TargetCheck::blocks`] is false at every target there (a map's cube: asked
    /// once for all its attitudes).
    pub fn clear_around(&self, checker: &Checker, point: &Vector3<Real>) -> bool {
        let obstacles = checker.scene().obstacles();
        self.obstacles
            .iter()
            .all(|&oi| super::checker::sphere_apart(point, self.reach, &obstacles[oi]))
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

    /// Where the sphere about the tool point is clear, the tool-fixed links placed
    /// by FK at random configurations are apart from every non-exempt obstacle by
    /// GJK's gaps, and the per-target test never blocks; both verdicts occur, and
    /// blocked targets too, so the test can fail. By hand: 2 m above the base is
    /// clear, 1 cm over the table top is not.
    #[test]
    fn a_clear_sphere_about_the_tool_point_means_no_tool_link_touches() {
        use crate::collision::test_fixtures::{robots, scene, ur5};
        use rand::{Rng, SeedableRng};
        let (model, g) = ur5();
        let cell = std::fs::read_to_string(robots().join("cell-scene.toml")).unwrap();
        let c = Checker::new(
            &model,
            Some(g),
            None,
            scene(&cell),
            crate::collision::CollisionMode::All,
        )
        .unwrap()
        .unwrap();
        let t = TargetCheck::new(&c).unwrap();
        assert!(t.clear_around(&c, &Vector3::new(0.0, 0.0, 2.0)));
        assert!(!t.clear_around(&c, &Vector3::new(0.3, 0.0, 0.01)));
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2428);
        let mut s = c.scratch();
        let dof = model.dof();
        let (mut clear, mut near, mut blocked) = (0, 0, 0);
        for _ in 0..5000 {
            let q: Vec<Real> = (0..dof).map(|_| rng.random_range(-3.1..3.1)).collect();
            s.place(c.geometry(), &model, &q);
            let tool = s.frames()[dof + 1];
            if !t.clear_around(&c, &tool.translation.vector) {
                near += 1;
                blocked += usize::from(t.blocks(&c, &tool));
                continue;
            }
            clear += 1;
            assert!(!t.blocks(&c, &tool), "q = {q:?}");
            for (li, link) in c.geometry().links().iter().enumerate() {
                if link.frame() < dof {
                    continue;
                }
                for (oi, o) in c.scene().obstacles().iter().enumerate() {
                    if c.exempt().contains(&(li, oi)) {
                        continue;
                    }
                    for bi in 0..link.bodies().len() {
                        let body = &link.bodies()[bi];
                        let gap = crate::collision::signed_gap(
                            &body.shape,
                            s.body_pose(c.geometry(), li, bi),
                            &o.shape,
                            &o.pose,
                        );
                        assert!(gap - o.margin > 0.0, "q = {q:?}: link {li}, obstacle {oi}, gap {gap}");
                    }
                }
            }
        }
        assert!(
            clear >= 1000 && near >= 200 && blocked >= 50,
            "{clear} clear, {near} near, {blocked} blocked"
        );
    }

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
