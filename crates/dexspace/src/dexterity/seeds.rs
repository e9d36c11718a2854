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
/// configurations (nearest the centre first), in linear-index order. `numeric`: the
/// numeric stages will search from them, so each cube keeps up to
/// [`SEEDS_PER_CUBE`] with their tool rotations; else only the first seed (the
/// fill's), and no rotation.
pub(super) fn workspace_cubes(
    model: &Model,
    settings: &MapSettings,
    numeric: bool,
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
    let kept = if numeric { SEEDS_PER_CUBE } else { 1 };
    let occupancy = workspace::occupied_voxels_with_seeds(&samples, &grid, kept);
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
                if numeric {
                    rotations.push(crate::kinematics::tool_pose(model, q).rotation);
                }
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
pub(super) fn neighbour_table(grid: &VoxelGrid, keys: &[GridKey]) -> Vec<Vec<u32>> {
    const NONE: u32 = u32::MAX;
    let mut slot = vec![NONE; grid.len()];
    for (n, &key) in keys.iter().enumerate() {
        slot[grid.index_of(key).expect("a cube of the grid")] = n as u32;
    }
    let cell_of_key = |key: GridKey| -> Option<u32> {
        let i = grid.index_of(key)?;
        (slot[i] != NONE).then_some(slot[i])
    };
    let mut offsets = NEIGHBOUR_OFFSETS;
    offsets.sort_by_key(|o| o.iter().map(|v| v.abs()).sum::<i32>());
    keys.iter()
        .map(|key| {
            offsets
                .iter()
                .filter_map(|&[di, dj, dk]| key.checked_offset(di, dj, dk).and_then(cell_of_key))
                .collect()
        })
        .collect()
}

/// The cubes the fill added, sorted by `(k, j, i)`, and (if asked for) each one's IK
/// solution, `dof` values each in the same order.
pub(super) struct Added {
    pub(super) keys: Vec<GridKey>,
    pub(super) solutions: Vec<Real>,
}

/// The workspace cubes of a build in `(k, j, i)` order: keys and sample counts, and
/// the numeric stages' seeds (empty when no numeric stage will run).
pub(super) struct Cubes {
    pub(super) keys: Vec<GridKey>,
    pub(super) samples: Vec<u32>,
    pub(super) seeds: Vec<CubeSeeds>,
}

impl Cubes {
    /// The sampled cubes (in linear-index order of their grid, i.e. `(k, j, i)`).
    pub(super) fn sampled(cubes: Vec<CubeSeeds>, numeric: bool) -> Cubes {
        Cubes {
            keys: cubes.iter().map(|c| c.key).collect(),
            samples: cubes.iter().map(|c| c.samples).collect(),
            seeds: if numeric { cubes } else { Vec::new() },
        }
    }

    /// The sampled cubes and the fill's, merged in `(k, j, i)` order; an added cube's
    /// seed is its fill solution, with its tool rotation.
    pub(super) fn merged(model: &Model, sampled: Vec<CubeSeeds>, added: Added, numeric: bool) -> Cubes {
        let order = |k: &GridKey| (k.k, k.j, k.i);
        let dof = model.dof();
        let total = sampled.len() + added.keys.len();
        let mut cubes = Cubes {
            keys: Vec::with_capacity(total),
            samples: Vec::with_capacity(total),
            seeds: Vec::with_capacity(if numeric { total } else { 0 }),
        };
        let mut fill = added.keys.iter().enumerate().peekable();
        let push_fill = |cubes: &mut Cubes, n: usize, key: GridKey| {
            cubes.keys.push(key);
            cubes.samples.push(0);
            if numeric {
                let q = &added.solutions[n * dof..(n + 1) * dof];
                cubes.seeds.push(CubeSeeds {
                    key,
                    samples: 0,
                    configs: q.to_vec(),
                    rotations: vec![crate::kinematics::tool_pose(model, q).rotation],
                });
            }
        };
        for s in sampled {
            while let Some(&(n, &key)) = fill.peek().filter(|(_, k)| order(k) < order(&s.key)) {
                push_fill(&mut cubes, n, key);
                fill.next();
            }
            cubes.keys.push(s.key);
            cubes.samples.push(s.samples);
            if numeric {
                cubes.seeds.push(s);
            }
        }
        for (n, &key) in fill {
            push_fill(&mut cubes, n, key);
        }
        cubes
    }

    /// The smallest key on each axis.
    pub(super) fn lo(&self) -> GridKey {
        self.keys.iter().fold(self.keys[0], |lo, c| {
            GridKey::new(lo.i.min(c.i), lo.j.min(c.j), lo.k.min(c.k))
        })
    }

    /// The largest key on each axis.
    pub(super) fn hi(&self) -> GridKey {
        self.keys.iter().fold(self.keys[0], |hi, c| {
            GridKey::new(hi.i.max(c.i), hi.j.max(c.j), hi.k.max(c.k))
        })
    }
}
