//! The reference re-check of a map's unreached attitudes (its false-negative rate).

use super::{AUDIT_SALT, DexterityMap, MapError, MapSettings, mix};
use crate::ik::{IkOptions, IkSolver};
use crate::math::{Pose, Real, Translation3};
use crate::model::Model;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The result of re-checking a map's unreached attitudes with a large budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Audit {
    /// Cubes re-checked.
    pub cubes: usize,
    /// (cube, attitude) queries in those cubes.
    pub queries: usize,
    /// Queries the map marks reached.
    pub map_reached: usize,
    /// Queries the map marks unreached that the reference solved (false negatives).
    pub missed: usize,
    /// `missed / (map_reached + missed)`: the fraction of truly reachable queries the map lost.
    pub false_negative_rate: Real,
}

/// Re-checks `cubes` cubes of `map` (spread evenly over the map): every attitude the
/// map marks unreached gets `restarts` random IK restarts of the reference search
/// ([`MapSettings::reference_ik`]), without the fast mode's early exits. Converged
/// solutions are verified by FK, so the reference has no false positives and every
/// solution it finds is a false negative of the map (with collision checks in
/// `settings`, a collision-free one). `settings` gives the seed, IK tolerances and
/// collision checks; the attitudes are the map's own.
pub fn audit(
    model: &Model,
    map: &DexterityMap,
    settings: &MapSettings,
    cubes: usize,
    restarts: usize,
) -> Result<Audit, MapError> {
    if !map.built_from(model) {
        return Err(MapError::Settings {
            field: "model",
            message: "does not match the map's model".into(),
        });
    }
    let n = map.len();
    let take = cubes.min(n);
    let picked: Vec<usize> = (0..take).map(|i| i * n / take.max(1)).collect();
    let rotations = map.attitudes().rotations();
    let options = IkOptions {
        random_restarts: restarts,
        mask: super::task_mask(map.header().task, settings.ik.mask),
        ..MapSettings::reference_ik(&settings.ik)
    };
    let per_cell: Vec<(usize, usize, usize)> = picked
        .par_iter()
        .map_init(
            || (IkSolver::new(model), settings.collision.as_ref().map(|c| c.scratch())),
            |(solver, col), &cell| {
                let key = map.cells()[cell].key;
                let centre = map.centre(key);
                let (mut queries, mut reached, mut missed) = (0, 0, 0);
                for (a, r) in rotations.iter().enumerate() {
                    queries += 1;
                    if map.reached(key, a) == Some(true) {
                        reached += 1;
                        continue;
                    }
                    let target = Pose::from_parts(Translation3::from(centre), *r);
                    let stream = mix(settings.seed ^ AUDIT_SALT, cell as u64, a as u64);
                    let mut rng = Xoshiro256PlusPlus::seed_from_u64(stream);
                    let sol = solver.solve(&target, &[], &options, &mut rng).expect("validated input");
                    // With collision checks a colliding solution is no miss.
                    let free = match (settings.collision.as_deref(), col.as_mut()) {
                        (Some(c), Some(s)) => sol.converged && c.collides(s, model, &sol.q).is_none(),
                        _ => sol.converged,
                    };
                    missed += free as usize;
                }
                (queries, reached, missed)
            },
        )
        .collect();
    let (queries, map_reached, missed) = per_cell
        .iter()
        .fold((0, 0, 0), |acc, x| (acc.0 + x.0, acc.1 + x.1, acc.2 + x.2));
    let truly = map_reached + missed;
    Ok(Audit {
        cubes: take,
        queries,
        map_reached,
        missed,
        false_negative_rate: if truly == 0 {
            0.0
        } else {
            missed as Real / truly as Real
        },
    })
}
