//! The workspace cubes of a build with their IK seeds: the Monte Carlo
//! configurations that landed in each cube (or the fill's solution), and each
//! cube's neighbours.

use super::{MapError, MapSettings, Progress, SEEDS_PER_CUBE};
use crate::grid::{GridError, GridKey, NEIGHBOUR_OFFSETS, VoxelGrid};
use crate::math::{Real, Rotation3};
use crate::model::Model;
use crate::workspace;
use rayon::prelude::*;

/// Per-cube IK seeds: Monte Carlo configurations, or the fill's solution.
pub(super) struct CubeSeeds {
    pub(super) key: GridKey,
    pub(super) samples: u32,
    pub(super) configs: Vec<Real>,
    pub(super) rotations: Vec<Rotation3<Real>>,
}

/// Samples the workspace and returns its grid and its cubes with their seed
/// configurations (nearest the centre first), in linear-index order.
pub(super) fn workspace_cubes(
    model: &Model,
    settings: &MapSettings,
    progress: &dyn Progress,
) -> Result<(VoxelGrid, Vec<CubeSeeds>), MapError> {
    progress.start("workspace samples", settings.samples as u64);
    let report = |n: u64| progress.advance(n);
    let samples = workspace::sample_with_progress(model, settings.samples, settings.seed, &report)?;
    progress.finish();
    let grid = VoxelGrid::new(&samples.bounds, settings.voxel.get()).map_err(|e| match e {
        GridError::TooLarge { .. } => MapError::Settings {
            field: "voxel",
            message: format!(
                "{} is too small for this workspace: the grid would not fit in memory ({e})",
                settings.voxel
            ),
        },
        e => MapError::Grid(e),
    })?;
    let occupancy = workspace::occupied_voxels_with_seeds(&samples, &grid, SEEDS_PER_CUBE);
    let dof = model.dof();
    // Occupancy is in linear-index order, i.e. sorted by (k, j, i): deterministic.
    let cubes = occupancy
        .voxels
        .par_iter()
        .map(|v| {
            let mut configs = Vec::with_capacity(v.seeds.len() * dof);
            let mut rotations = Vec::with_capacity(v.seeds.len());
            for &s in &v.seeds {
                let q = samples.configuration(s).expect("seed index from occupancy");
                configs.extend_from_slice(q);
                rotations.push(crate::kinematics::tool_pose(model, q).rotation);
            }
            CubeSeeds {
                key: v.key,
                samples: v.count.min(u32::MAX as usize) as u32,
                configs,
                rotations,
            }
        })
        .collect();
    Ok((grid, cubes))
}

/// Per cube, the indices of its neighbouring workspace cubes, face neighbours
/// first (they are the best continuation seeds).
pub(super) fn neighbour_table(grid: &VoxelGrid, cubes: &[CubeSeeds]) -> Vec<Vec<u32>> {
    const NONE: u32 = u32::MAX;
    let mut slot = vec![NONE; grid.len()];
    for (n, c) in cubes.iter().enumerate() {
        slot[grid.index_of(c.key).expect("a cube of the grid")] = n as u32;
    }
    let cell_of_key = |key: GridKey| -> Option<u32> {
        let i = grid.index_of(key)?;
        (slot[i] != NONE).then_some(slot[i])
    };
    let mut offsets = NEIGHBOUR_OFFSETS;
    offsets.sort_by_key(|o| o.iter().map(|v| v.abs()).sum::<i32>());
    cubes
        .iter()
        .map(|c| {
            offsets
                .iter()
                .filter_map(|&[di, dj, dk]| c.key.checked_offset(di, dj, dk).and_then(cell_of_key))
                .collect()
        })
        .collect()
}
