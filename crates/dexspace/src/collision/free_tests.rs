//! [`Checker::is_free`] against [`Checker::collides`] (the exact checker) on the
//! ur5-collision arm: random configurations, and runs that repeat leading joint
//! values as IK branches do (the lazy placement keeps those frames), on a floor,
//! in the README's cell and against itself only.

use super::{Checker, CollisionMode, PackageResolver, Scene, load_geometry, parse_scene};
use crate::math::Real;
use crate::model::Model;
use rand::{Rng, SeedableRng};

fn root(rel: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

fn checker(scene: Scene, mode: CollisionMode) -> (Model, Checker) {
    let robot = root("robots/ur5-collision.toml");
    let model = Model::load(&robot).unwrap();
    let g = load_geometry(&robot, &model, &PackageResolver::new()).unwrap();
    let c = Checker::new(&model, g, None, scene, mode).unwrap().unwrap();
    (model, c)
}

#[test]
fn the_lazy_test_gives_the_exact_checkers_answer() {
    let floor = parse_scene(
        "[[obstacles]]\nkind = \"half-space\"\n",
        "floor.toml",
        std::path::Path::new("."),
    )
    .unwrap();
    let cell_path = root("robots/cell-scene.toml");
    let cell = super::load_scene(std::path::Path::new(&cell_path)).unwrap();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(24);
    for (scene, mode) in [
        (floor, CollisionMode::All),
        (cell, CollisionMode::All),
        (Scene::default(), CollisionMode::SelfOnly),
    ] {
        let (model, c) = checker(scene, mode);
        let (mut lazy, mut exact) = (c.scratch(), c.scratch());
        let mut q: Vec<Real> = vec![0.0; model.dof()];
        let (mut free, mut blocked) = (0, 0);
        for _ in 0..20_000 {
            // Keep a random number of leading joints (0 to all), redraw the rest.
            let keep = rng.random_range(0..=model.dof());
            for v in &mut q[keep..] {
                *v = rng.random_range(-3.2..3.2);
            }
            let want = c.collides(&mut exact, &model, &q).is_none();
            assert_eq!(c.is_free(&mut lazy, &model, &q), want, "{mode:?} at {q:?}");
            if want {
                free += 1;
            } else {
                blocked += 1;
            }
        }
        // Both answers are exercised.
        assert!(
            free > 1_000 && blocked > 1_000,
            "{mode:?}: {free} free, {blocked} blocked"
        );
    }
}

/// Points on a capsule's surface (rings and caps) plus a few inside: its polytope
/// stand-in, so every self pair goes through GJK.
fn hull_of(shape: &super::Shape, rng: &mut impl Rng) -> super::Shape {
    use crate::math::Vector3;
    let (r, h) = match *shape {
        super::Shape::Capsule { radius, half_length } => (radius, half_length),
        super::Shape::Sphere { radius } => (radius, 0.0),
        ref other => return other.clone(),
    };
    let mut pts = Vec::new();
    for k in 0..16 {
        let t = k as Real * std::f64::consts::TAU / 16.0;
        for (z, s) in [(h, 1.0), (-h, 1.0), (h + 0.7 * r, 0.71), (-h - 0.7 * r, 0.71)] {
            pts.push(Vector3::new(r * s * t.cos(), r * s * t.sin(), z));
        }
    }
    pts.push(Vector3::new(0.0, 0.0, h + r));
    pts.push(Vector3::new(0.0, 0.0, -h - r));
    for _ in 0..40 {
        pts.push(Vector3::new(
            rng.random_range(-0.5..0.5) * r,
            rng.random_range(-0.5..0.5) * r,
            rng.random_range(-1.0..1.0) * h,
        ));
    }
    super::Shape::convex(&pts).unwrap()
}

#[test]
fn the_lazy_test_with_kept_separating_directions_gives_the_exact_answer_on_polytopes() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(6);
    let robot = root("robots/ur5-collision.toml");
    let model = Model::load(&robot).unwrap();
    let capsules = load_geometry(&robot, &model, &PackageResolver::new()).unwrap().unwrap();
    let specs: Vec<super::LinkSpec> = (capsules.links().iter().enumerate())
        .map(|(i, l)| super::LinkSpec {
            name: l.name().to_string(),
            frame: l.frame(),
            bodies: (l.bodies().iter())
                .map(|b| super::Body {
                    shape: hull_of(&b.shape, &mut rng),
                    pose: b.pose,
                })
                .collect(),
            parent: i.checked_sub(1),
        })
        .collect();
    let g = super::RobotGeometry::new(&model, specs).unwrap();
    let c = Checker::new(&model, Some(g), None, Scene::default(), CollisionMode::SelfOnly)
        .unwrap()
        .unwrap();
    let (mut lazy, mut exact) = (c.scratch(), c.scratch());
    let mut q: Vec<Real> = vec![0.0; model.dof()];
    let (mut free, mut blocked) = (0, 0);
    for _ in 0..20_000 {
        // Redraw the trailing joints: at random, or nudged (as the next attitude
        // moves them), so kept directions both hold and fail.
        let keep = rng.random_range(0..=model.dof());
        let nudge = rng.random_bool(0.5);
        for v in &mut q[keep..] {
            *v = if nudge {
                *v + rng.random_range(-0.1..0.1)
            } else {
                rng.random_range(-3.2..3.2)
            };
        }
        let want = c.collides(&mut exact, &model, &q).is_none();
        assert_eq!(c.is_free(&mut lazy, &model, &q), want, "at {q:?}");
        if want {
            free += 1;
        } else {
            blocked += 1;
        }
    }
    assert!(free > 1_000 && blocked > 1_000, "{free} free, {blocked} blocked");
}
