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
use super::seeds::CubeSeeds;
use super::{FILL_SALT, MapError, MapSettings, Progress, mix};
use crate::grid::{GridKey, NEIGHBOUR_OFFSETS};
use crate::ik::{IkOptions, TaskMask};
use crate::math::{Pose, Real, Rotation3, Translation3};
use crate::model::Model;
use std::collections::{HashMap, HashSet};

/// Random restarts per tested cube after its neighbours' configurations.
pub const FILL_RESTARTS: usize = 2;
/// Most neighbouring workspace cubes whose configurations seed a tested cube.
pub const FILL_NEIGHBOUR_SEEDS: usize = 4;

/// A stream code for a cube key (21 bits per axis, wrapping), for [`mix`].
fn key_code(key: GridKey) -> u64 {
    let part = |v: i32| (v as u32 as u64) & 0x1F_FFFF;
    part(key.i) | part(key.j) << 21 | part(key.k) << 42
}

/// Closes `cubes` (the sampled workspace cubes, in key order) under the fill and
/// returns how many cubes it added; `cubes` comes back sorted by `(k, j, i)`.
/// Added cubes have no samples and one seed configuration, the IK solution.
/// Fails only when the build is cancelled.
pub(super) fn fill(
    model: &Model,
    settings: &MapSettings,
    cubes: &mut Vec<CubeSeeds>,
    counters: &Counters,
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
