//! The (degraded) workspace by Monte Carlo sampling (docs/conventions.md §3, paper §2.3.1).
//!
//! Each free joint of a [`Model`] is drawn uniformly within its limits,
//! `q_i = min_i + (max_i - min_i)·u`, `u ~ U[0, 1)`; forward kinematics gives the
//! tool position in the world frame (m). A locked joint is simply absent from a
//! locked model (see [`crate::fault::lock`]), so it stays at its lock value.
//!
//! Determinism: samples are generated in fixed chunks of [`CHUNK_SIZE`]; chunk `c`
//! draws from its own `Xoshiro256PlusPlus` seeded with
//! `seed ^ splitmix64(c)`, so the output depends only on `(model, samples, seed)`,
//! never on the number of threads or rayon's scheduling.

use crate::grid::{Bounds, GridKey, VoxelGrid};
use crate::kinematics::tool_pose;
use crate::math::{Real, Vector3};
use crate::model::Model;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

/// Samples per chunk; each chunk has its own random stream and makes one progress call.
pub const CHUNK_SIZE: usize = 4096;

/// Default number of seed configurations kept per occupied cube by [`occupied_voxels`].
pub const SEEDS_PER_VOXEL: usize = 8;

/// Why sampling was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorkspaceError {
    /// Zero samples were asked for.
    #[error("workspace sample count must be at least 1, got 0")]
    NoSamples,
    /// The sample arrays cannot be allocated.
    #[error(
        "workspace sampling: {samples} samples of a {dof}-joint model need {bytes} bytes, which cannot be allocated"
    )]
    OutOfMemory {
        /// Samples asked for.
        samples: usize,
        /// Joints per configuration.
        dof: usize,
        /// Bytes needed (saturated at `u128::MAX`).
        bytes: u128,
    },
}

/// Monte Carlo samples of a workspace: tool positions and the configurations that
/// reach them.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceSamples {
    /// Tool position of each sample (m, world frame).
    pub positions: Vec<Vector3<Real>>,
    /// Joint values (rad / m), row-major: sample `s` is
    /// `configurations[s·dof .. (s+1)·dof]`.
    pub configurations: Vec<Real>,
    /// Joints per configuration (the model's DOF).
    pub dof: usize,
    /// The smallest box holding every position (m, world frame).
    pub bounds: Bounds,
}

impl WorkspaceSamples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// `true` if there are no samples (never, for output of [`sample`]).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The joint values of sample `s`, if `s < len()`.
    pub fn configuration(&self, s: usize) -> Option<&[Real]> {
        let start = s.checked_mul(self.dof)?;
        self.configurations.get(start..start.checked_add(self.dof)?)
    }
}

/// SplitMix64's output function (Steele, Lea, Flood 2014): decorrelates chunk indices.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Draws `samples` configurations uniformly within the joint limits and their tool
/// positions, in parallel. Identical output for the same `(model, samples, seed)`
/// whatever the thread count.
pub fn sample(model: &Model, samples: usize, seed: u64) -> Result<WorkspaceSamples, WorkspaceError> {
    sample_with_progress(model, samples, seed, &|_| {})
}

/// [`sample`] with a progress hook: after each chunk (at most [`CHUNK_SIZE`]
/// samples) `progress(n)` is called with the number of samples that chunk just
/// finished, from whichever worker thread ran it (so it is an increment, e.g. for
/// `ProgressBar::inc`); the increments sum to `samples`.
pub fn sample_with_progress(
    model: &Model,
    samples: usize,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<WorkspaceSamples, WorkspaceError> {
    if samples == 0 {
        return Err(WorkspaceError::NoSamples);
    }
    let dof = model.dof();
    let out_of_memory = || WorkspaceError::OutOfMemory {
        samples,
        dof,
        bytes: (samples as u128).saturating_mul((dof as u128 + 3) * 8),
    };
    let config_len = samples.checked_mul(dof).ok_or_else(out_of_memory)?;
    let mut positions: Vec<Vector3<Real>> = Vec::new();
    positions.try_reserve_exact(samples).map_err(|_| out_of_memory())?;
    positions.resize(samples, Vector3::zeros());
    let mut configurations: Vec<Real> = Vec::new();
    configurations
        .try_reserve_exact(config_len)
        .map_err(|_| out_of_memory())?;
    configurations.resize(config_len, 0.0);

    let limits: Vec<(Real, Real)> = model
        .joints()
        .iter()
        .map(|j| (j.limits.lower, j.limits.span()))
        .collect();
    positions
        .par_chunks_mut(CHUNK_SIZE)
        .zip(configurations.par_chunks_mut(CHUNK_SIZE * dof))
        .enumerate()
        .for_each(|(chunk, (chunk_positions, chunk_configurations))| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ splitmix64(chunk as u64));
            for (position, q) in chunk_positions
                .iter_mut()
                .zip(chunk_configurations.chunks_exact_mut(dof))
            {
                for (qi, &(lower, span)) in q.iter_mut().zip(&limits) {
                    *qi = lower + span * rng.random::<Real>();
                }
                *position = tool_pose(model, q).translation.vector;
            }
            progress(chunk_positions.len() as u64);
        });
    let bounds = positions
        .par_iter()
        .fold_with(None::<Bounds>, |acc, p| match acc {
            None => Some(Bounds::at_point(p)),
            Some(mut b) => {
                b.grow(p);
                Some(b)
            }
        })
        .reduce(
            || None,
            |a, b| match (a, b) {
                (Some(a), Some(b)) => Some(a.union(&b)),
                (a, None) => a,
                (None, b) => b,
            },
        )
        .expect("at least one sample");
    Ok(WorkspaceSamples {
        positions,
        configurations,
        dof,
        bounds,
    })
}

/// A cube of a [`VoxelGrid`] that Monte Carlo samples fell into.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupiedVoxel {
    /// The cube.
    pub key: GridKey,
    /// Its linear index in the grid.
    pub index: usize,
    /// How many samples fell into it.
    pub count: usize,
    /// Indices (into the samples) of up to `max_seeds` samples in the cube, those
    /// nearest the cube centre first (ties: lower index first). Their
    /// configurations are good IK seeds for the centre.
    pub seeds: Vec<usize>,
}

/// The cubes hit by a set of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    /// Occupied cubes in increasing linear-index order.
    pub voxels: Vec<OccupiedVoxel>,
    /// Samples whose cube lies outside the grid.
    pub outside: usize,
}

impl Occupancy {
    /// The occupied cube `key`, if samples fell into it.
    pub fn get(&self, grid: &VoxelGrid, key: GridKey) -> Option<&OccupiedVoxel> {
        let index = grid.index_of(key)?;
        let at = self.voxels.binary_search_by_key(&index, |v| v.index).ok()?;
        self.voxels.get(at)
    }
}

/// The cubes of `grid` hit by `samples`, each with its sample count and up to
/// [`SEEDS_PER_VOXEL`] seed samples (see [`occupied_voxels_with_seeds`]).
pub fn occupied_voxels(samples: &WorkspaceSamples, grid: &VoxelGrid) -> Occupancy {
    occupied_voxels_with_seeds(samples, grid, SEEDS_PER_VOXEL)
}

/// The cubes of `grid` hit by `samples`, each with its sample count and the indices
/// of up to `max_seeds` samples in it, nearest the cube centre first. Deterministic;
/// parallel.
pub fn occupied_voxels_with_seeds(samples: &WorkspaceSamples, grid: &VoxelGrid, max_seeds: usize) -> Occupancy {
    // (cube index, sample index) pairs are unique, so an unstable sort is deterministic.
    let mut hits: Vec<(usize, usize)> = samples
        .positions
        .par_iter()
        .enumerate()
        .filter_map(|(s, p)| grid.index_of_point(p).map(|cube| (cube, s)))
        .collect();
    let outside = samples.positions.len() - hits.len();
    hits.par_sort_unstable();
    let mut groups: Vec<&[(usize, usize)]> = Vec::new();
    let mut rest = hits.as_slice();
    while let Some(&(cube, _)) = rest.first() {
        let end = rest.partition_point(|&(c, _)| c == cube);
        groups.push(&rest[..end]);
        rest = &rest[end..];
    }
    let voxels = groups
        .par_iter()
        .map(|group| {
            let index = group[0].0;
            let key = grid.key_of(index).expect("index from index_of_point");
            let centre = grid.centre(key);
            let mut by_distance: Vec<(Real, usize)> = group
                .iter()
                .map(|&(_, s)| ((samples.positions[s] - centre).norm_squared(), s))
                .collect();
            let keep = max_seeds.min(by_distance.len());
            let by_distance_then_index = |a: &(Real, usize), b: &(Real, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
            if keep > 0 && keep < by_distance.len() {
                by_distance.select_nth_unstable_by(keep - 1, by_distance_then_index);
            }
            by_distance.truncate(keep);
            by_distance.sort_unstable_by(by_distance_then_index);
            OccupiedVoxel {
                key,
                index,
                count: group.len(),
                seeds: by_distance.into_iter().map(|(_, s)| s).collect(),
            }
        })
        .collect();
    Occupancy { voxels, outside }
}

/// An upper bound on the distance from the base origin to the tool (m): the sum
/// of the base, joint-origin and tool translations plus the prismatic ranges.
pub fn max_reach(model: &Model) -> Real {
    let mut r = model.tool().translation.vector.norm();
    for j in model.joints() {
        r += j.origin.translation.vector.norm();
        if j.kind == crate::model::JointKind::Prismatic {
            r += j.limits.lower.abs().max(j.limits.upper.abs()) + j.offset.abs();
        }
    }
    r + model.base().translation.vector.norm()
}

#[cfg(test)]
mod reach_tests {
    use super::max_reach;
    use crate::model::file::parse_toml;

    /// A planar 2R arm with links 3 m and 2 m reaches exactly 5 m when stretched: the
    /// bound is tight there. A second joint made prismatic (0.8 m origin, travel to
    /// 1.2 m) adds its largest travel.
    #[test]
    fn the_reach_bound_is_the_sum_of_the_links() {
        let arm = |kind: &str, limits: &str| {
            let text = format!(
                "name = \"two\"\nconvention = \"modified-dh\"\n\n[[joints]]\na = 0.0\nalpha = 0.0\nd = 0.0\ntheta = 0.0\n\
                 limits = [-180, 180]\n\n[[joints]]\na = 3.0\nalpha = 0.0\nd = 0.0\ntheta = 0.0\n{kind}limits = {limits}\n\n\
                 [tool]\nxyz = [2, 0, 0]\n"
            );
            parse_toml(&text, "reach test").unwrap()
        };
        assert!((max_reach(&arm("", "[-180, 180]")) - 5.0).abs() < 1e-12);
        let prismatic = arm("type = \"prismatic\"\n", "[-0.5, 1.2]");
        assert!((max_reach(&prismatic) - 6.2).abs() < 1e-12, "{}", max_reach(&prismatic));
    }
}
