//! The workspace fill ([`super::WorkspaceMode::Filled`]); its hole count is
//! [`crate::grid::interior_holes`].
//!
//! Monte Carlo sampling misses cubes of a fine grid that lie inside the
//! workspace. The fill closes the sampled cube set: every cube that touches a
//! workspace cube (26-neighbourhood) and has not been tested yet is tested by
//! position-only IK at its centre, seeded with the configurations of its
//! workspace neighbours; the cubes it reaches form the next layer, whose own
//! neighbours are tested next, until a layer adds nothing. Each layer is one run
//! of the builder's stage driver over the layer's candidates in key order, and
//! each candidate's random stream derives from `(seed, cube key)`, so the result
//! does not depend on the thread count.

use super::driver::{Counters, run_stage};
use super::estimate::{MapEstimate, MemoryRefusal};
use super::seeds::CubeSeeds;
use super::{FILL_SALT, MapError, MapSettings, Progress, mix};
use crate::grid::{GridKey, NEIGHBOUR_OFFSETS};
use crate::ik::{IkOptions, TaskMask};
use crate::math::{Pose, Real, Rotation3, Translation3};
use crate::memory::Budget;
use crate::model::Model;
use std::collections::{HashMap, HashSet};

/// Random restarts per tested cube after its neighbours' configurations.
pub const FILL_RESTARTS: usize = 2;
/// Most neighbouring workspace cubes whose configurations seed a tested cube.
pub const FILL_NEIGHBOUR_SEEDS: usize = 4;

/// The fill's bound: the build's estimate and limit. After each layer the peak at
/// the fill's real counts must stay within the limit, so a wrong estimate (a reach
/// bound that does not hold) still cannot run away.
pub(super) struct FillGuard {
    pub(super) estimate: MapEstimate,
    pub(super) budget: Budget,
}

impl FillGuard {
    /// The same refusal as the estimate's, at `cubes` (of which `sampled` from
    /// samples) after `tested` fill tests, if they need more than the limit.
    fn check(&self, sampled: usize, cubes: usize, tested: usize) -> Result<(), MapError> {
        let peak = self.estimate.peak_at(sampled as u64, cubes as u64, tested as u64);
        if peak <= self.budget.bytes {
            return Ok(());
        }
        Err(MapError::Memory(Box::new(MemoryRefusal {
            estimate: MapEstimate {
                peak_bytes: peak,
                cubes: cubes as u64,
                tested: tested as u64,
                pairs: (cubes as u64).saturating_mul(self.estimate.attitudes as u64),
                ..self.estimate.clone()
            },
            budget: self.budget,
            fill_cubes: Some(cubes as u64),
        })))
    }
}

/// A stream code for a cube key (21 bits per axis, wrapping), for [`mix`].
fn key_code(key: GridKey) -> u64 {
    let part = |v: i32| (v as u32 as u64) & 0x1F_FFFF;
    part(key.i) | part(key.j) << 21 | part(key.k) << 42
}

/// Closes `cubes` (the sampled workspace cubes, in key order) under the fill and
/// returns how many cubes it added; `cubes` comes back sorted by `(k, j, i)`.
/// Added cubes have no samples and one seed configuration, the IK solution.
/// Fails when the build is cancelled, or when `guard` finds the cubes and tests so
/// far need more memory than its limit.
pub(super) fn fill(
    model: &Model,
    settings: &MapSettings,
    cubes: &mut Vec<CubeSeeds>,
    counters: &Counters,
    guard: &FillGuard,
    progress: &dyn Progress,
) -> Result<usize, MapError> {
    let voxel = settings.voxel;
    let dof = model.dof();
    let options = IkOptions {
        mask: TaskMask::Position,
        random_restarts: FILL_RESTARTS,
        ..settings.ik.clone()
    };
    let mut index: HashMap<GridKey, usize> = cubes.iter().enumerate().map(|(n, c)| (c.key, n)).collect();
    let mut tested: HashSet<GridKey> = HashSet::new();
    let mut layer: Vec<usize> = (0..cubes.len()).collect();
    let sampled = cubes.len();
    for round in 1.. {
        let candidates = next_candidates(cubes, &layer, &index, &mut tested);
        if candidates.is_empty() {
            break;
        }
        // Before the layer's IK: the cubes so far (the last layer's included) and
        // every cube tested, this layer's candidates included.
        guard.check(sampled, cubes.len(), tested.len())?;
        let (cubes_ref, index_ref) = (&*cubes, &index);
        let found = run_stage(
            model,
            counters,
            progress,
            &format!("workspace fill {round}"),
            candidates.len(),
            || (),
            |query, _, c| {
                let key = candidates[c];
                let (seeds, count) = neighbour_seeds(key, cubes_ref, index_ref, dof);
                let target = Pose::from_parts(Translation3::from(voxel.centre(key)), Rotation3::identity());
                let stream = mix(settings.seed ^ FILL_SALT, key_code(key), 0);
                let sol = query.solve(&target, &seeds[..count], &options, stream);
                sol.converged.then_some(sol.q)
            },
        )?;
        layer.clear();
        for (key, q) in candidates.into_iter().zip(found) {
            if let Some(q) = q {
                let rotation = crate::kinematics::tool_pose(model, &q).rotation;
                index.insert(key, cubes.len());
                layer.push(cubes.len());
                cubes.push(CubeSeeds {
                    key,
                    samples: 0,
                    configs: q,
                    rotations: vec![rotation],
                });
            }
        }
        if layer.is_empty() {
            break;
        }
    }
    cubes.sort_by_key(|c| (c.key.k, c.key.j, c.key.i));
    Ok(cubes.len() - sampled)
}

/// The untested cubes next to the cubes of `layer` that are not workspace cubes
/// yet, each marked tested, sorted by `(k, j, i)`.
fn next_candidates(
    cubes: &[CubeSeeds],
    layer: &[usize],
    index: &HashMap<GridKey, usize>,
    tested: &mut HashSet<GridKey>,
) -> Vec<GridKey> {
    let mut candidates: Vec<GridKey> = Vec::new();
    for &n in layer {
        let key = cubes[n].key;
        for &[di, dj, dk] in &NEIGHBOUR_OFFSETS {
            if let Some(k) = key.checked_offset(di, dj, dk)
                && !index.contains_key(&k)
                && tested.insert(k)
            {
                candidates.push(k);
            }
        }
    }
    candidates.sort_unstable_by_key(|k| (k.k, k.j, k.i));
    candidates
}

/// The first configurations (at most [`FILL_NEIGHBOUR_SEEDS`], in neighbour order) of
/// the workspace cubes next to `key`, and how many there are. On the stack: this runs
/// once per tested cube.
fn neighbour_seeds<'c>(
    key: GridKey,
    cubes: &'c [CubeSeeds],
    index: &HashMap<GridKey, usize>,
    dof: usize,
) -> ([&'c [Real]; FILL_NEIGHBOUR_SEEDS], usize) {
    let mut seeds: [&[Real]; FILL_NEIGHBOUR_SEEDS] = [&[]; FILL_NEIGHBOUR_SEEDS];
    let mut count = 0;
    for &[di, dj, dk] in &NEIGHBOUR_OFFSETS {
        if count == FILL_NEIGHBOUR_SEEDS {
            break;
        }
        if let Some(&m) = key.checked_offset(di, dj, dk).and_then(|k| index.get(&k)) {
            seeds[count] = &cubes[m].configs[..dof];
            count += 1;
        }
    }
    (seeds, count)
}

#[cfg(test)]
mod tests {
    use super::super::seeds::workspace_cubes;
    use super::super::{MapError, MapSettings, NoProgress, WorkspaceMode};
    use super::*;
    use crate::attitude::AttitudeSet;
    use crate::grid::VoxelSize;
    use crate::memory::BudgetSource;

    /// The guard stops the fill once its real cubes and tests need more than the
    /// limit, with the estimate's refusal, whatever the estimate said before: a limit
    /// the sampled cubes fit but not ten more cubes with their tests; under the
    /// estimate itself the same fill completes.
    #[test]
    fn the_guard_stops_a_fill_that_outgrows_its_limit() {
        let arm = crate::model::Model::load("paper-7r").unwrap();
        let locked = crate::fault::lock_one(&arm, 5, 149f64.to_radians()).unwrap();
        let settings = MapSettings {
            voxel: VoxelSize::new(1.0).unwrap(),
            attitudes: AttitudeSet::euler_grid(120.0).unwrap(),
            samples: 3000,
            workspace: WorkspaceMode::Filled,
            seed: 1,
            effort: super::super::MapEffort::Fast,
            ik: MapSettings::default_ik(),
            method: crate::ik::IkMethod::Auto,
            collision: None,
        };
        let (_, mut cubes) = workspace_cubes(&locked, &settings, &NoProgress).unwrap();
        let (_, mut again) = workspace_cubes(&locked, &settings, &NoProgress).unwrap();
        let sampled = cubes.len();
        let estimate = MapEstimate::of(&locked, &settings);
        let whole = FillGuard {
            estimate: estimate.clone(),
            budget: Budget {
                bytes: estimate.peak_bytes,
                source: BudgetSource::Given,
            },
        };
        let added = fill(
            &locked,
            &settings,
            &mut again,
            &Counters::default(),
            &whole,
            &NoProgress,
        )
        .unwrap();
        assert!(added > 10, "the fill adds cubes to 3000 samples at 1 m: {added}");
        let room = estimate.peak_at(sampled as u64, sampled as u64 + 10, 0);
        let guard = FillGuard {
            estimate,
            budget: Budget {
                bytes: room,
                source: BudgetSource::Given,
            },
        };
        let result = fill(
            &locked,
            &settings,
            &mut cubes,
            &Counters::default(),
            &guard,
            &NoProgress,
        );
        let Err(MapError::Memory(refusal)) = result else {
            panic!("the fill was not stopped: {:?}", result.map(|_| ()));
        };
        let stopped = refusal.fill_cubes.expect("a fill refusal");
        assert!(
            stopped >= sampled as u64 && stopped < (sampled + added) as u64,
            "{stopped} of {sampled}"
        );
        assert!(
            refusal.to_string().contains("map workspace fill stopped at"),
            "{refusal}"
        );
    }
}
