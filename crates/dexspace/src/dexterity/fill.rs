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

use super::driver::{Counters, STAGE_CHUNK, Stage};
use super::estimate::{MapEstimate, MemoryRefusal};
use super::keybits::{FILL_BOX_MARGIN, KeyBits};
use super::seeds::Added;
use super::{FILL_SALT, MapError, MapSettings, Progress, mix};
use crate::grid::{GridKey, NEIGHBOUR_OFFSETS};
use crate::ik::{IkOptions, TaskMask};
use crate::math::{Pose, Real, Rotation3, Translation3};
use crate::memory::Budget;
use crate::model::Model;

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

/// The box of keys the fill may reach: every workspace cube's centre lies within
/// `reach + l` of the base origin (a sample's cube holds the sample, a fill cube's
/// centre is reached within the IK tolerance), so the reach ball's box grown by
/// [`FILL_BOX_MARGIN`] cubes holds every workspace cube and every candidate next to
/// one; grown further to hold `sampled` whatever the reach bound says.
fn fill_box(model: &Model, voxel: Real, reach: Real, sampled: &[GridKey]) -> (GridKey, GridKey) {
    let base = model.base().translation.vector;
    let key = |v: Real| {
        (v / voxel)
            .round()
            .clamp(i32::MIN as Real / 2.0, i32::MAX as Real / 2.0) as i32
    };
    let m = FILL_BOX_MARGIN;
    let mut lo = GridKey::new(
        key(base.x - reach) - m,
        key(base.y - reach) - m,
        key(base.z - reach) - m,
    );
    let mut hi = GridKey::new(
        key(base.x + reach) + m,
        key(base.y + reach) + m,
        key(base.z + reach) + m,
    );
    for c in sampled {
        lo = GridKey::new(lo.i.min(c.i - m), lo.j.min(c.j - m), lo.k.min(c.k - m));
        hi = GridKey::new(hi.i.max(c.i + m), hi.j.max(c.j + m), hi.k.max(c.k + m));
    }
    (lo, hi)
}

/// The sampled workspace the fill starts from.
pub(super) struct FillStart<'a> {
    /// The sampled cubes, sorted by `(k, j, i)`.
    pub(super) keys: &'a [GridKey],
    /// Each sampled cube's first seed configuration (nearest its centre), `dof` values each.
    pub(super) first_seeds: &'a [Real],
    /// Whether the added cubes' IK solutions are returned (the numeric stages' seeds).
    pub(super) keep_solutions: bool,
}

/// A layer of the fill: its cubes in `(k, j, i)` order and their seed configurations.
#[derive(Default)]
struct Layer {
    keys: Vec<GridKey>,
    configs: Vec<Real>,
}

/// Closes the sampled workspace `start` under the fill and returns the cubes it added.
/// Only the last layer's configurations are kept: a candidate of round `r` is next to
/// a cube of layer `r - 1` and to none of an earlier layer (it would have been a
/// candidate, and tested, before), so its workspace neighbours are all in layer `r - 1`.
/// Fails when the build is cancelled, or when `guard` finds the cubes and tests so
/// far need more memory than its limit.
pub(super) fn fill(
    model: &Model,
    settings: &MapSettings,
    start: &FillStart<'_>,
    counters: &Counters,
    guard: &FillGuard,
    progress: &dyn Progress,
) -> Result<Added, MapError> {
    let voxel = settings.voxel;
    let dof = model.dof();
    let options = IkOptions {
        mask: TaskMask::Position,
        random_restarts: FILL_RESTARTS,
        ..settings.ik.clone()
    };
    let (lo, hi) = fill_box(model, voxel.get(), guard.estimate.reach, start.keys);
    let mut workspace = KeyBits::new(lo, hi);
    let mut tested = KeyBits::new(lo, hi);
    for &k in start.keys {
        workspace.insert(k);
    }
    let mut layer = Layer {
        keys: start.keys.to_vec(),
        configs: start.first_seeds.to_vec(),
    };
    let (mut added, mut solutions) = (Vec::new(), Vec::new());
    let (sampled, mut tested_count) = (start.keys.len(), 0);
    let stage = Stage {
        model,
        counters,
        progress,
    };
    for round in 1.. {
        let candidates = next_candidates(&layer.keys, &workspace, &mut tested);
        if candidates.is_empty() {
            break;
        }
        tested_count += candidates.len();
        // Before the layer's IK: the cubes so far (the last layer's included) and
        // every cube tested, this layer's candidates included.
        guard.check(sampled, sampled + added.len(), tested_count)?;
        let mut next = Layer::default();
        let (last, workspace_ref) = (&layer, &workspace);
        stage.run(
            &format!("workspace fill {round}"),
            candidates.len(),
            STAGE_CHUNK,
            || (),
            |query, _, c| {
                let key = candidates[c];
                let (seeds, count) = neighbour_seeds(key, last, workspace_ref, dof);
                let target = Pose::from_parts(Translation3::from(voxel.centre(key)), Rotation3::identity());
                let stream = mix(settings.seed ^ FILL_SALT, key_code(key), 0);
                let sol = query.solve(&target, &seeds[..count], &options, stream);
                sol.converged.then_some(sol.q)
            },
            |first, found| {
                for (c, q) in found.into_iter().enumerate() {
                    if let Some(q) = q {
                        next.keys.push(candidates[first + c]);
                        next.configs.extend_from_slice(&q);
                    }
                }
            },
        )?;
        if next.keys.is_empty() {
            break;
        }
        for &k in &next.keys {
            workspace.insert(k);
        }
        added.extend_from_slice(&next.keys);
        if start.keep_solutions {
            solutions.extend_from_slice(&next.configs);
        }
        layer = next;
    }
    Ok(sorted_added(added, solutions, dof))
}

/// `keys` (and their `dof`-value solutions, if any) sorted by `(k, j, i)`.
fn sorted_added(keys: Vec<GridKey>, solutions: Vec<Real>, dof: usize) -> Added {
    let order_key = |k: &GridKey| (k.k, k.j, k.i);
    if solutions.is_empty() {
        let mut keys = keys;
        keys.sort_unstable_by_key(order_key);
        return Added { keys, solutions };
    }
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.sort_unstable_by_key(|&n| order_key(&keys[n]));
    Added {
        keys: order.iter().map(|&n| keys[n]).collect(),
        solutions: order
            .iter()
            .flat_map(|&n| solutions[n * dof..(n + 1) * dof].iter().copied())
            .collect(),
    }
}

/// The untested cubes next to the cubes of `layer` that are not workspace cubes
/// yet, each marked tested, sorted by `(k, j, i)`.
fn next_candidates(layer: &[GridKey], workspace: &KeyBits, tested: &mut KeyBits) -> Vec<GridKey> {
    let mut candidates: Vec<GridKey> = Vec::new();
    for &key in layer {
        for &[di, dj, dk] in &NEIGHBOUR_OFFSETS {
            if let Some(k) = key.checked_offset(di, dj, dk)
                && !workspace.contains(k)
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
/// the workspace cubes next to `key` (all of them in `layer`), and how many there
/// are. On the stack: this runs once per tested cube.
fn neighbour_seeds<'c>(
    key: GridKey,
    layer: &'c Layer,
    workspace: &KeyBits,
    dof: usize,
) -> ([&'c [Real]; FILL_NEIGHBOUR_SEEDS], usize) {
    let mut seeds: [&[Real]; FILL_NEIGHBOUR_SEEDS] = [&[]; FILL_NEIGHBOUR_SEEDS];
    let mut count = 0;
    for &[di, dj, dk] in &NEIGHBOUR_OFFSETS {
        if count == FILL_NEIGHBOUR_SEEDS {
            break;
        }
        let Some(k) = key.checked_offset(di, dj, dk).filter(|&k| workspace.contains(k)) else {
            continue;
        };
        if let Ok(m) = layer.keys.binary_search_by_key(&(k.k, k.j, k.i), |c| (c.k, c.j, c.i)) {
            seeds[count] = &layer.configs[m * dof..(m + 1) * dof];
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
        let (_, cubes) = workspace_cubes(&locked, &settings, false, &NoProgress).unwrap();
        let keys: Vec<GridKey> = cubes.iter().map(|c| c.key).collect();
        let first_seeds: Vec<Real> = cubes.iter().flat_map(|c| c.configs.iter().copied()).collect();
        let start = FillStart {
            keys: &keys,
            first_seeds: &first_seeds,
            keep_solutions: false,
        };
        let sampled = cubes.len();
        let estimate = MapEstimate::of(&locked, &settings);
        let whole = FillGuard {
            estimate: estimate.clone(),
            budget: Budget {
                bytes: estimate.peak_bytes,
                source: BudgetSource::Given,
            },
        };
        let added = fill(&locked, &settings, &start, &Counters::default(), &whole, &NoProgress)
            .unwrap()
            .keys
            .len();
        assert!(added > 10, "the fill adds cubes to 3000 samples at 1 m: {added}");
        let room = estimate.peak_at(sampled as u64, sampled as u64 + 10, 0);
        let guard = FillGuard {
            estimate,
            budget: Budget {
                bytes: room,
                source: BudgetSource::Given,
            },
        };
        let result = fill(&locked, &settings, &start, &Counters::default(), &guard, &NoProgress);
        let Err(MapError::Memory(refusal)) = result else {
            panic!("the fill was not stopped: {:?}", result.map(|a| a.keys.len()));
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
