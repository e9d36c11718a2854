//! The collision checker every command shares (issue 24): a robot's geometry, its
//! allowed-collision matrix and a scene, validated once into an immutable
//! [`Checker`] (`Sync`, shared by the worker threads), with a per-thread
//! [`Scratch`]. IK, maps, plans, `follow` and `recover` ask it the same question:
//! is this configuration free, and by how much.
//!
//! Links in contact with an obstacle at the default configuration (every joint at 0,
//! clamped into its limits) are exempt from that obstacle: the base that stands on
//! the floor or the table, as the allowed-collision matrix exempts pairs in contact
//! there. [`Checker::exempt`] lists them, and `robot --collision` prints them.

use super::matrix::{self, CollisionMatrix};
use super::robot::{Body, RobotGeometry, Scratch};
use super::scene::Scene;
use super::shape::Shape;
use super::shortcut::obstacle_contact;
use crate::math::{Fnv1a, Pose, Real, Vector3};
use crate::model::Model;

/// What a [`Checker`] checks (`--collision`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CollisionMode {
    /// Nothing: the kinematic answer alone.
    None,
    /// The robot against itself (the enabled pairs of the matrix).
    #[serde(rename = "self")]
    SelfOnly,
    /// The robot against the scene's obstacles.
    Scene,
    /// Both.
    All,
}

crate::names::named_enum!(CollisionMode, "collision mode", {
    CollisionMode::None => "none",
    CollisionMode::SelfOnly => "self",
    CollisionMode::Scene => "scene",
    CollisionMode::All => "all",
});

impl CollisionMode {
    /// The mode used when the user names none: `all` when there is something to
    /// check (the robot file has geometry, or a scene is given), else `none`.
    pub fn default_for(has_geometry: bool, has_scene: bool) -> CollisionMode {
        if has_geometry || has_scene {
            CollisionMode::All
        } else {
            CollisionMode::None
        }
    }

    /// Whether the robot is checked against itself.
    pub fn checks_self(self) -> bool {
        matches!(self, CollisionMode::SelfOnly | CollisionMode::All)
    }

    /// Whether the robot is checked against the scene.
    pub fn checks_scene(self) -> bool {
        matches!(self, CollisionMode::Scene | CollisionMode::All)
    }
}

/// Why a configuration is not free.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Contact {
    /// Two links of the robot touch (indices into [`RobotGeometry::links`]).
    SelfCollision {
        /// First link.
        a: usize,
        /// Second link.
        b: usize,
    },
    /// A link touches an obstacle (its margin included).
    Obstacle {
        /// The link.
        link: usize,
        /// The obstacle (index into [`Scene::obstacles`]).
        obstacle: usize,
    },
}

/// The clearance of one configuration: the smallest gap (m; ≤ 0 in contact) over
/// the checked pairs, and the pair.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Clearance {
    /// The smallest gap (m), `∞` when nothing is checked.
    pub gap: Real,
    /// The pair that has it.
    pub pair: Option<Contact>,
}

/// Why a checker could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckerError {
    /// Checks were asked for on a robot without link geometry.
    #[error(
        "`{robot}` has no collision geometry, so `--collision {mode}` cannot check it: give its links shapes \
         (URDF `<collision>`, TOML `[[links]]`) or use `--collision none`"
    )]
    NoGeometry {
        /// The robot's name.
        robot: String,
        /// The mode asked for.
        mode: CollisionMode,
    },
}

/// A robot's geometry, its allowed-collision matrix and a scene, with the mode:
/// immutable, shared by threads; each thread places the robot in its own [`Scratch`].
#[derive(Debug, Clone)]
pub struct Checker {
    geometry: RobotGeometry,
    matrix: CollisionMatrix,
    scene: Scene,
    mode: CollisionMode,
    /// (link, obstacle) pairs in contact at the default configuration: not checked.
    exempt: Vec<(usize, usize)>,
    /// Per obstacle, the links checked against it.
    checked: Vec<Vec<usize>>,
    /// Per link, the obstacles it is checked against ([`Checker::is_free`]).
    obstacles_of: Vec<Vec<usize>>,
    fingerprint: u64,
}

impl Checker {
    /// The checker for `geometry` (the robot as loaded), its `matrix`, `scene` and
    /// `mode`; `None` when `mode` is [`CollisionMode::None`]. A mode other than
    /// `none` on a robot without geometry is an error.
    pub fn new(
        model: &Model,
        geometry: Option<RobotGeometry>,
        matrix: Option<CollisionMatrix>,
        scene: Scene,
        mode: CollisionMode,
    ) -> Result<Option<Checker>, CheckerError> {
        if mode == CollisionMode::None {
            return Ok(None);
        }
        let Some(geometry) = geometry else {
            return Err(CheckerError::NoGeometry {
                robot: model.name().to_string(),
                mode,
            });
        };
        let matrix = matrix
            .unwrap_or_else(|| CollisionMatrix::build(&geometry, matrix::DEFAULT_SAMPLES, matrix::DEFAULT_SEED, &[]));
        let mut scratch = Scratch::new(&geometry);
        let healthy = geometry.model().clone();
        let default: Vec<Real> = healthy.joints().iter().map(|j| j.limits.clamp(0.0)).collect();
        scratch.place(&geometry, &healthy, &default);
        let mut exempt = Vec::new();
        let mut checked = vec![Vec::new(); scene.obstacles().len()];
        for (oi, o) in scene.obstacles().iter().enumerate() {
            for li in 0..geometry.links().len() {
                if link_obstacle_gap(&geometry, &scratch, li, o, Gap::Contact) <= 0.0 {
                    exempt.push((li, oi));
                } else {
                    checked[oi].push(li);
                }
            }
        }
        let mut obstacles_of = vec![Vec::new(); geometry.links().len()];
        for (oi, links) in checked.iter().enumerate() {
            for &li in links {
                obstacles_of[li].push(oi);
            }
        }
        let fingerprint = fingerprint(&geometry, &matrix, &scene, mode, &exempt);
        Ok(Some(Checker {
            geometry,
            matrix,
            scene,
            mode,
            exempt,
            checked,
            obstacles_of,
            fingerprint,
        }))
    }

    /// The robot's geometry.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The allowed-collision matrix.
    pub fn matrix(&self) -> &CollisionMatrix {
        &self.matrix
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// What is checked.
    pub fn mode(&self) -> CollisionMode {
        self.mode
    }

    /// The obstacles link `li` is checked against (indices into [`Scene::obstacles`]).
    pub(crate) fn obstacles_of(&self, li: usize) -> &[usize] {
        &self.obstacles_of[li]
    }

    /// (link, obstacle) pairs in contact at the default configuration, not checked.
    pub fn exempt(&self) -> &[(usize, usize)] {
        &self.exempt
    }

    /// A stable 64-bit fingerprint of what is checked: the geometry, the enabled
    /// pairs, the obstacles with their margins, the exemptions and the mode. Map
    /// headers record it.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Scratch for one thread.
    pub fn scratch(&self) -> Scratch {
        Scratch::new(&self.geometry)
    }

    /// The first contact at `q`, a configuration of `model` (the robot as loaded or
    /// a locked model of it), or `None` when it is free. Self pairs first, then
    /// obstacles; bounding spheres skip pairs that are apart.
    pub fn collides(&self, scratch: &mut Scratch, model: &Model, q: &[Real]) -> Option<Contact> {
        scratch.place(&self.geometry, model, q);
        self.contact_placed(scratch)
    }

    /// Whether `q` is free: `collides(…).is_none()`, decided with less work. Links
    /// are placed lazily from the base ([`Scratch::begin`]) and each is checked
    /// against the scene as it is placed, so the first contact ends the test before
    /// the rest of the arm is placed; frames of leading joints that repeat the last
    /// configuration's values are kept (IK branches share their first joints); body
    /// poses are computed only where a bounding sphere does not settle the pair.
    /// The same placements and tests, bit for bit, as [`Checker::collides`]: only
    /// their order and the work skipped differ. Afterwards `scratch` holds a partial
    /// placement: the `*_placed` methods need a [`Scratch::place`] first.
    pub fn is_free(&self, scratch: &mut Scratch, model: &Model, q: &[Real]) -> bool {
        let g = &self.geometry;
        scratch.begin(g, model, q);
        let n = g.links().len();
        if self.mode.checks_scene() {
            for li in 0..n {
                scratch.place_sphere(g, li);
                for &oi in &self.obstacles_of[li] {
                    let o = &self.scene.obstacles()[oi];
                    let (c, r) = scratch.sphere(li);
                    if sphere_apart(&c, r, o) {
                        continue;
                    }
                    scratch.place_bodies(g, li);
                    if bodies_obstacle_gap(scratch.placed_bodies(g, li), o, Gap::Contact) <= 0.0 {
                        return false;
                    }
                }
            }
        }
        if self.mode.checks_self() {
            for li in 0..n {
                scratch.place_sphere(g, li);
            }
            for &(a, b) in self.matrix.enabled() {
                if scratch.sphere_gap(a, b) <= 0.0 {
                    scratch.place_bodies(g, a);
                    scratch.place_bodies(g, b);
                    if scratch.links_touch(g, a, b) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// [`Checker::collides`] for the configuration last placed in `scratch`. The scene
    /// is checked before the self pairs: a link against a floor or a box is a bounding
    /// sphere and one plane or box test, cheaper than the matrix's pairs, and where a
    /// scene blocks a pair it blocks most of the branches tried.
    pub fn contact_placed(&self, scratch: &Scratch) -> Option<Contact> {
        if self.mode.checks_scene() {
            for (oi, o) in self.scene.obstacles().iter().enumerate() {
                for &li in &self.checked[oi] {
                    if link_obstacle_gap(&self.geometry, scratch, li, o, Gap::Contact) <= 0.0 {
                        return Some(Contact::Obstacle { link: li, obstacle: oi });
                    }
                }
            }
        }
        if self.mode.checks_self()
            && let Some((a, b)) = matrix::self_collision(&self.geometry, &self.matrix, scratch)
        {
            return Some(Contact::SelfCollision { a, b });
        }
        None
    }

    /// The clearance at `q` (see [`Clearance`]).
    pub fn clearance(&self, scratch: &mut Scratch, model: &Model, q: &[Real]) -> Clearance {
        scratch.place(&self.geometry, model, q);
        self.clearance_placed(scratch)
    }

    /// [`Checker::clearance`] for the configuration last placed in `scratch`.
    pub fn clearance_placed(&self, scratch: &Scratch) -> Clearance {
        let mut best = Clearance {
            gap: Real::INFINITY,
            pair: None,
        };
        if self.mode.checks_self() {
            let (gap, pair) = matrix::self_clearance(&self.geometry, &self.matrix, scratch);
            if let Some((a, b)) = pair {
                best = Clearance {
                    gap,
                    pair: Some(Contact::SelfCollision { a, b }),
                };
            }
        }
        if self.mode.checks_scene() {
            for (oi, o) in self.scene.obstacles().iter().enumerate() {
                for &li in &self.checked[oi] {
                    let gap = link_obstacle_gap(&self.geometry, scratch, li, o, Gap::Until(best.gap));
                    if gap < best.gap {
                        best = Clearance {
                            gap,
                            pair: Some(Contact::Obstacle { link: li, obstacle: oi }),
                        };
                    }
                }
            }
        }
        best
    }

    /// The contact in words: `links `hand` and `link1``, `link `hand` and obstacle `box``.
    pub fn describe(&self, contact: &Contact) -> String {
        let links = self.geometry.links();
        let name = |i: usize| crate::text::terminal_safe(links[i].name());
        match *contact {
            Contact::SelfCollision { a, b } => format!("links `{}` and `{}`", name(a), name(b)),
            Contact::Obstacle { link, obstacle } => format!(
                "link `{}` and obstacle `{}`",
                name(link),
                crate::text::terminal_safe(&self.scene.obstacles()[obstacle].name)
            ),
        }
    }
}

/// What [`link_obstacle_gap`] is asked.
#[derive(Clone, Copy)]
enum Gap {
    /// Only whether they touch: any value ≤ 0 for yes, > 0 for no.
    Contact,
    /// The gap, exact up to this value (above it a lower bound exceeding it).
    Until(Real),
}

impl Gap {
    /// The gap above which the answer need not be exact.
    fn stop_above(self) -> Real {
        match self {
            Gap::Contact => 0.0,
            Gap::Until(v) => v,
        }
    }
}

/// The gap (m) between link `li` placed in `scratch` and obstacle `o`, its margin
/// subtracted, as `ask` asks for it. The link's bounding sphere answers first when
/// it is apart.
fn link_obstacle_gap(
    geometry: &RobotGeometry,
    scratch: &Scratch,
    li: usize,
    o: &super::scene::Obstacle,
    ask: Gap,
) -> Real {
    let stop_above = ask.stop_above();
    let (lc, lr) = scratch.sphere(li);
    let bound = sphere_obstacle_bound(&lc, lr, o);
    if bound > stop_above {
        return bound;
    }
    bodies_obstacle_gap(scratch.placed_bodies(geometry, li), o, ask)
}

/// The gap (m) between `bodies` (each with its world pose) and obstacle `o`, its
/// margin subtracted, as `ask` asks for it: [`link_obstacle_gap`] without its
/// bounding-sphere test.
fn bodies_obstacle_gap<'b>(
    bodies: impl Iterator<Item = (&'b Body, &'b Pose)>,
    o: &super::scene::Obstacle,
    ask: Gap,
) -> Real {
    let stop_above = ask.stop_above();
    let mut best = Real::INFINITY;
    for (body, pose) in bodies {
        if matches!(ask, Gap::Contact)
            && let Some(contact) = obstacle_contact(&body.shape, pose, o)
        {
            if contact {
                return 0.0;
            }
            continue;
        }
        let stop = best.min(stop_above) + o.margin;
        let gap = super::distance::gap_until(&body.shape, pose, &o.shape, &o.pose, stop) - o.margin;
        best = best.min(gap);
    }
    best
}

/// A lower bound (m) on the gap between any point within `radius` of `centre`
/// (world frame) and obstacle `o`, its margin subtracted: exact for the sphere
/// itself against a half-space or a box (the point's distance to the box, which a
/// box's bounding sphere would overstate badly for a flat table), else through the
/// obstacle's bounding sphere.
#[inline]
pub(crate) fn sphere_obstacle_bound(centre: &Vector3<Real>, radius: Real, o: &super::scene::Obstacle) -> Real {
    let gap = match &o.shape {
        Shape::HalfSpace => {
            let n = o.pose.rotation.matrix().column(2).into_owned();
            n.dot(&(centre - o.pose.translation.vector)) - radius
        }
        Shape::Cuboid { half } => {
            let local = o.pose.inverse_transform_point(&nalgebra::Point3::from(*centre)).coords;
            let outside = local.abs() - half;
            outside.sup(&Vector3::zeros()).norm() - radius
        }
        shape => {
            let (oc, or) = shape.bounding_sphere();
            let c = o.pose * nalgebra::Point3::from(oc);
            (centre - c.coords).norm() - radius - or
        }
    };
    gap - o.margin
}

/// `sphere_obstacle_bound(centre, radius, o) > 0`, for a box without the square
/// root: the point's squared distance to the box against the squared reach.
#[inline]
pub(crate) fn sphere_apart(centre: &Vector3<Real>, radius: Real, o: &super::scene::Obstacle) -> bool {
    match &o.shape {
        Shape::Cuboid { half } => {
            let local = o.pose.inverse_transform_point(&nalgebra::Point3::from(*centre)).coords;
            let reach = radius + o.margin;
            (local.abs() - half).sup(&Vector3::zeros()).norm_squared() > reach * reach
        }
        _ => sphere_obstacle_bound(centre, radius, o) > 0.0,
    }
}

fn hash_pose(h: &mut Fnv1a, p: &crate::math::Pose) {
    for v in p.rotation.matrix().iter().chain(p.translation.vector.iter()) {
        h.f64(*v);
    }
}

fn hash_shape(h: &mut Fnv1a, s: &Shape) {
    h.bytes(s.kind().as_bytes());
    match s {
        Shape::Sphere { radius } => h.f64(*radius),
        Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
            h.f64(*radius);
            h.f64(*half_length);
        }
        Shape::Cuboid { half } => half.iter().for_each(|v| h.f64(*v)),
        Shape::Convex { points } => points.iter().flat_map(|p| p.iter()).for_each(|v| h.f64(*v)),
        Shape::HalfSpace => {}
    }
}

fn fingerprint(
    geometry: &RobotGeometry,
    matrix: &CollisionMatrix,
    scene: &Scene,
    mode: CollisionMode,
    exempt: &[(usize, usize)],
) -> u64 {
    let mut h = Fnv1a::new();
    h.bytes(mode.name().as_bytes());
    for link in geometry.links() {
        h.bytes(link.name().as_bytes());
        h.bytes(&(link.frame() as u64).to_le_bytes());
        for body in link.bodies() {
            hash_shape(&mut h, &body.shape);
            hash_pose(&mut h, &body.pose);
        }
    }
    for &(a, b) in matrix.enabled() {
        h.bytes(&(a as u64).to_le_bytes());
        h.bytes(&(b as u64).to_le_bytes());
    }
    for o in scene.obstacles() {
        h.bytes(o.name.as_bytes());
        hash_shape(&mut h, &o.shape);
        hash_pose(&mut h, &o.pose);
        h.f64(o.margin);
    }
    for &(l, o) in exempt {
        h.bytes(&(l as u64).to_le_bytes());
        h.bytes(&(o as u64).to_le_bytes());
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{Body, LinkSpec, parse_scene};
    use crate::math::{Pose, Translation3};
    use std::f64::consts::FRAC_PI_2;

    /// The planar 3R arm with unit links (in the plane z = 0, along x at q = 0) with
    /// a sphere of radius 0.1 on its base and one on its tool.
    fn arm() -> (Model, RobotGeometry) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3r-unit.toml");
        let model = Model::load(path.to_str().unwrap()).expect("the planar 3R fixture");
        let sphere = || Body {
            shape: Shape::sphere(0.1).unwrap(),
            pose: Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), Default::default()),
        };
        let links = vec![
            LinkSpec {
                name: "base".into(),
                frame: 0,
                bodies: vec![sphere()],
                parent: None,
            },
            LinkSpec {
                name: "tip".into(),
                frame: model.dof() + 1,
                bodies: vec![sphere()],
                parent: Some(0),
            },
        ];
        let g = RobotGeometry::new(&model, links).unwrap();
        (model, g)
    }

    fn scene(text: &str) -> Scene {
        parse_scene(text, "scene.toml", std::path::Path::new(".")).unwrap()
    }

    /// The arm's checker of the scene `text` in `mode`.
    fn arm_checker(text: &str, mode: CollisionMode) -> (Model, Checker) {
        let (model, g) = arm();
        let c = Checker::new(&model, Some(g), None, scene(text), mode).unwrap().unwrap();
        (model, c)
    }

    #[test]
    fn modes_spell_as_the_cli_does_and_default_to_all_with_something_to_check() {
        for m in ["none", "self", "scene", "all"] {
            assert_eq!(m.parse::<CollisionMode>().unwrap().name(), m);
        }
        assert!("both".parse::<CollisionMode>().is_err());
        assert_eq!(CollisionMode::default_for(false, false), CollisionMode::None);
        assert_eq!(CollisionMode::default_for(true, false), CollisionMode::All);
        assert_eq!(CollisionMode::default_for(false, true), CollisionMode::All);
    }

    #[test]
    fn no_geometry_is_an_error_unless_nothing_is_checked() {
        let (model, _) = arm();
        let none = Checker::new(&model, None, None, Scene::default(), CollisionMode::None).unwrap();
        assert!(none.is_none());
        let e = Checker::new(&model, None, None, Scene::default(), CollisionMode::All).unwrap_err();
        assert!(e.to_string().contains("no collision geometry"), "{e}");
    }

    #[test]
    fn a_wall_behind_the_base_exempts_the_base_and_stops_the_tip() {
        // The half-space x ≤ -0.05 (z ≤ 0 of a frame turned 90° about y): the base
        // sphere reaches x = -0.1 at every q, so it is exempt; the tip is checked.
        let wall = "[[obstacles]]\nkind = \"half-space\"\nxyz = [-0.05, 0, 0]\nzyx = [0, 90, 0]\n";
        let (model, c) = arm_checker(wall, CollisionMode::Scene);
        assert_eq!(c.exempt(), &[(0, 0)]);
        let mut s = c.scratch();
        assert_eq!(c.collides(&mut s, &model, &[0.0; 3]), None);
        // Pointing back: the tip at (-3, 0, 0).
        let back = [std::f64::consts::PI, 0.0, 0.0];
        assert_eq!(
            c.collides(&mut s, &model, &back),
            Some(Contact::Obstacle { link: 1, obstacle: 0 })
        );
        // Straight up y: the tip sphere (x ∈ [-0.1, 0.1]) crosses x = -0.05.
        assert!(c.collides(&mut s, &model, &[FRAC_PI_2, 0.0, 0.0]).is_some());
        // Tip at (1, 1, 0) + (1, 0, 0) = (2, 1, 0): 2 + 0.05 - 0.1 = 1.95 m clear.
        let cl = c.clearance(&mut s, &model, &[FRAC_PI_2, -FRAC_PI_2, 0.0]);
        assert!((cl.gap - 1.95).abs() < 1e-9, "{cl:?}");
        // Only the scene is checked in `scene` mode; `self` mode ignores the wall.
        let (model, c) = arm_checker("", CollisionMode::SelfOnly);
        assert_eq!(c.collides(&mut c.scratch(), &model, &back), None);
    }

    #[test]
    fn clearance_to_a_box_is_the_hand_computed_gap() {
        // A 0.2 m cube centred at (0, 2, 0).
        let cube = "[[obstacles]]\nname = \"cube\"\nkind = \"box\"\nsize = [0.2, 0.2, 0.2]\nxyz = [0, 2, 0]\n";
        let (model, c) = arm_checker(cube, CollisionMode::All);
        let mut s = c.scratch();
        // Tip at (0, 3, 0): 3 - 0.1 (sphere) - 2.1 (the cube's face) = 0.8 m.
        let cl = c.clearance(&mut s, &model, &[FRAC_PI_2, 0.0, 0.0]);
        assert!((cl.gap - 0.8).abs() < 1e-9, "{cl:?}");
        assert_eq!(cl.pair, Some(Contact::Obstacle { link: 1, obstacle: 0 }));
        // q = (30°, 120°, -60°): (cos 30°, 1/2), then 150° to (0, 1), then 90° to
        // (0, 2): the tip is inside the cube.
        let q = [30f64.to_radians(), 120f64.to_radians(), -60f64.to_radians()];
        let hit = c.collides(&mut s, &model, &q).expect("inside the cube");
        assert_eq!(c.describe(&hit), "link `tip` and obstacle `cube`");
        assert!(c.clearance(&mut s, &model, &q).gap <= 0.0);
    }

    #[test]
    fn the_fingerprint_changes_with_the_scene_and_the_mode() {
        let (_, a) = arm_checker("", CollisionMode::All);
        let sphere = "[[obstacles]]\nkind = \"sphere\"\nradius = 0.1\nxyz = [5, 0, 0]\n";
        let (_, b) = arm_checker(sphere, CollisionMode::All);
        let (_, c) = arm_checker("", CollisionMode::SelfOnly);
        assert_ne!(a.fingerprint(), b.fingerprint());
        assert_ne!(a.fingerprint(), c.fingerprint());
    }
}
