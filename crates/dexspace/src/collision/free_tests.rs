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
