//! What a map build will need, estimated before anything is allocated: how many
//! workspace cubes, (cube, attitude) pairs and bytes at the peak
//! ([`MapEstimate`]), and the refusal when that exceeds the memory limit
//! ([`MemoryRefusal`]).
//!
//! **Cubes.** The tool stays within [`max_reach`] of the base origin (the reach
//! about the base is that sum without the base's own translation). A workspace
//! cube's centre lies within `l·√3/2` of a reachable point, and a ball of radius
//! `ρ` (in cube sides) holds at most `4/3·π·(ρ + √3/2)³` lattice points (each
//! point's unit cube lies inside the ball grown by `√3/2`), so at most
//! `4/3·π·(R/l + √3)³` cubes, and at most the bounding box's `(⌊2R/l⌋ + 2)³`.
//! The sampled workspace has at most one cube per sample. The flood fill tests the
//! neighbours of workspace cubes: at most `4/3·π·(R/l + 2√3)³`.
//!
//! **Bytes.** Per sample, per sampled cube, per cube, per tested cube and per pair,
//! from the sizes of the build's own data structures (`size_of`), glibc's heap
//! chunk rounding and the growth slack of vectors and hash tables; the peak is the
//! largest of the build's phases (sampling, fill, merge, stages, assembly, the
//! saved map with its hole count), each summing
//! what is alive in it, plus [`PROCESS_BASELINE`] and the sample arrays (freed
//! before the fill, but their pages may stay with the allocator). Saving the map
//! comes after the build's state is dropped and needs less than the assembly.
//!
//! **Error.** An upper bound up to the reach bound: for the paper arm (whose
//! workspace nearly fills its reach ball) the estimate is 1.2–3× the measured
//! peak (max RSS) of analytic maps (3× at l = 0.1 m, where the fill's layers,
//! counted as if they held every cube, are thinnest) and 2–4× for numeric maps, whose per-pair
//! update lists are counted as if every pair were reached in one pass
//! (docs/files-and-safety.md has the measurements). A workspace much smaller
//! than its reach ball (a planar arm) is overestimated more; the limit can be
//! raised, and the fill is guarded by the same limit at its real counts.

use super::driver::STAGE_CHUNK;
use super::keybits::{FILL_BOX_MARGIN, KeyBits};
use super::map::MapCell;
use super::mapfile::SAVE_BUFFER;
use super::seeds::CubeSeeds;
use super::{MapSettings, SEEDS_PER_CUBE, WorkspaceMode, solver};
use crate::grid::GridKey;
use crate::ik::IkMethod;
use crate::io::input::fmt_bytes;
use crate::math::{Real, Rotation3, Vector3};
use crate::memory::Budget;
use crate::model::Model;
use crate::workspace::{OccupiedVoxel, max_reach};
use std::mem::size_of;

/// glibc malloc: bytes of a chunk's size field before the user's bytes.
const MALLOC_HEADER: usize = 8;
/// glibc malloc: chunks are multiples of 16 bytes on 64-bit targets.
const MALLOC_ALIGN: usize = 16;
/// glibc malloc: the smallest chunk (bytes); also bounds a chunk's overhead over its bytes.
const MALLOC_MIN_CHUNK: usize = 32;
/// A vector grown by pushes (or collected by rayon from an unindexed iterator, in
/// pieces appended at the end) holds at most twice its length.
const VEC_SLACK: usize = 2;
/// The process before any map: `dexspace map --voxel 4 --samples 1000` (122
/// cubes) peaks at 7.6 MB (max RSS): the binary, its libraries, rayon's threads.
pub const PROCESS_BASELINE: u64 = 8 << 20;
/// A cube's neighbour list (at most 26) grows by pushes from 4 to 32 entries.
const NEIGHBOUR_CAPACITY: usize = 32;

const REAL: usize = size_of::<Real>();
/// A cube's key and its sample count in the build's compact cube lists.
const KEY: usize = size_of::<GridKey>();
const SAMPLES: usize = size_of::<u32>();
const POSITION: usize = size_of::<Vector3<Real>>();
const ROTATION: usize = size_of::<Rotation3<Real>>();
const VEC: usize = size_of::<Vec<u8>>();
const WORD: usize = size_of::<u64>();
const INDEX: usize = size_of::<usize>();
/// A grid cell's slot in the neighbour table's index and in the map's lookup.
const LOOKUP: usize = size_of::<u32>();
/// Occupancy: a (cube, sample) hit, a cube's slice of hits, a (distance, sample) pair.
const HIT: usize = size_of::<(usize, usize)>();
const GROUP: usize = size_of::<&[(usize, usize)]>();
const DISTANCE: usize = size_of::<(Real, usize)>();
/// Numeric stages, per pair: the reached, fresh and boundary flags and the try count
/// ([`super::stages`]'s `State`), and a solution in `f32` per joint.
const STATE_FLAGS: usize = 3 * size_of::<bool>() + size_of::<u8>();
const STATE_SOLUTION: usize = size_of::<f32>();
/// Numeric stages, per pair and pass: an update (attitude, solution) and a try record.
const UPDATE: usize = size_of::<(usize, Vec<Real>)>();
const TRY: usize = size_of::<(usize, u8)>();
/// Numeric stages, per cube and pass: the cube's updates and try records.
const PASS_CELL: usize = size_of::<(Vec<(usize, Vec<Real>)>, Vec<(usize, u8)>)>();

/// The heap chunk glibc's malloc takes for `bytes` (its `request2size`).
const fn chunk(bytes: usize) -> usize {
    let c = (bytes + MALLOC_HEADER).div_ceil(MALLOC_ALIGN) * MALLOC_ALIGN;
    if c < MALLOC_MIN_CHUNK { MALLOC_MIN_CHUNK } else { c }
}

/// A map build's size, estimated from the voxel, the reach, the workspace mode and
/// the settings before anything is allocated (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MapEstimate {
    /// Bound on the tool's distance from the base origin (m).
    pub reach: Real,
    /// Cube side (m).
    pub voxel: Real,
    /// At most this many workspace cubes.
    pub cubes: u64,
    /// At most this many cubes tested by the flood fill (0 for the sampled workspace).
    pub tested: u64,
    /// At most this many cells in the grid's bounding box.
    pub grid_cells: u64,
    /// Attitudes per cube.
    pub attitudes: usize,
    /// Attitudes built at once (all, or a shard's or checkpoint block's share).
    pub block_attitudes: usize,
    /// `cubes × attitudes`.
    pub pairs: u64,
    /// Whether the numeric stages decide the pairs (per-pair state) or the analytic solver.
    pub numeric: bool,
    /// Peak memory (bytes) of the build with those counts.
    pub peak_bytes: u64,
    pub(super) dof: usize,
    pub(super) samples: u64,
    pub(super) filled: bool,
}

/// Counts the bytes are computed for: the bounds, or the fill's real counts.
#[derive(Debug, Clone, Copy)]
struct Counts {
    sampled: u64,
    cubes: u64,
    tested: u64,
    grid_cells: u64,
}

/// Lattice points within `radius` (in cube sides) of any point: the ball's volume
/// grown by the half diagonal `√3/2` (saturating).
fn lattice_ball(radius: f64) -> u64 {
    let r = radius + 3f64.sqrt() / 2.0;
    (4.0 / 3.0 * std::f64::consts::PI * r * r * r).ceil() as u64
}

impl MapEstimate {
    /// The estimate of building every attitude of `settings` for `model`.
    pub fn of(model: &Model, settings: &MapSettings) -> MapEstimate {
        MapEstimate::of_block(model, settings, settings.attitudes.len())
    }

    /// The estimate when `block` attitudes are built at once (a shard's share, or a
    /// checkpoint's blocks); the assembled map still holds every attitude.
    pub fn of_block(model: &Model, settings: &MapSettings, block: usize) -> MapEstimate {
        let voxel = settings.voxel.get();
        let reach = (max_reach(model) - model.base().translation.vector.norm()).max(0.0);
        let r = reach / voxel;
        let half_diagonal = 3f64.sqrt() / 2.0;
        let side = |grow: f64| ((2.0 * r).floor() + 2.0 + grow).min(u64::MAX as f64) as u64;
        let grid_cells = side(0.0).saturating_pow(3);
        let samples = settings.samples as u64;
        let filled = settings.workspace == WorkspaceMode::Filled;
        let mut cubes = lattice_ball(r + half_diagonal).min(grid_cells);
        let tested = if filled {
            lattice_ball(r + 3.0 * half_diagonal).min(side(2.0).saturating_pow(3))
        } else {
            cubes = cubes.min(samples);
            0
        };
        let attitudes = settings.attitudes.len();
        let mut estimate = MapEstimate {
            reach,
            voxel,
            cubes,
            tested,
            grid_cells,
            attitudes,
            block_attitudes: block.min(attitudes),
            pairs: cubes.saturating_mul(attitudes as u64),
            numeric: solver::decided_by(model, settings) == IkMethod::Numeric,
            peak_bytes: 0,
            dof: model.dof(),
            samples,
            filled,
        };
        estimate.peak_bytes = estimate.peak(estimate.bound_counts());
        estimate
    }

    fn bound_counts(&self) -> Counts {
        Counts {
            sampled: self.cubes.min(self.samples),
            cubes: self.cubes,
            tested: self.tested,
            grid_cells: self.grid_cells,
        }
    }

    /// The peak (bytes) of the same build with `cubes` workspace cubes of which
    /// `sampled` from samples, after `tested` fill tests: the fill's guard.
    pub fn peak_at(&self, sampled: u64, cubes: u64, tested: u64) -> u64 {
        self.peak(Counts {
            sampled,
            cubes,
            tested,
            grid_cells: self.grid_cells,
        })
    }

    /// Whether the estimate fits `budget`.
    pub fn check(&self, budget: &Budget) -> Result<(), Box<MemoryRefusal>> {
        if self.peak_bytes <= budget.bytes {
            return Ok(());
        }
        Err(Box::new(MemoryRefusal {
            estimate: self.clone(),
            budget: *budget,
            fill_cubes: None,
        }))
    }

    /// One line: `≤ 614500 cubes × 125 attitudes (7.7e7 pairs), peak ≈ 419.0 MiB`.
    pub fn summary(&self) -> String {
        format!(
            "at most {} cubes × {} attitudes ({:.2e} pairs, {} IK), peak about {}",
            self.cubes,
            self.attitudes,
            self.pairs as f64,
            if self.numeric { "numeric" } else { "analytic" },
            fmt_bytes(self.peak_bytes)
        )
    }

    fn peak(&self, c: Counts) -> u64 {
        let d = self.dof as u128;
        let samples = self.samples as u128;
        let arrays = samples * (POSITION as u128 + d * REAL as u128);
        let occupancy = samples * (HIT * VEC_SLACK + DISTANCE + INDEX) as u128
            + c.sampled as u128 * ((GROUP + size_of::<OccupiedVoxel>()) * VEC_SLACK + MALLOC_MIN_CHUNK) as u128;
        let phases = [
            occupancy + self.seeds(c),
            self.fill(c),
            self.merge(c),
            self.stages(c),
            self.finish(c),
            self.save(c),
        ];
        let peak = PROCESS_BASELINE as u128 + arrays + phases.into_iter().max().unwrap_or(0);
        u64::try_from(peak).unwrap_or(u64::MAX)
    }

    /// The sampled cubes with their seed configurations (and, for the numeric
    /// stages, their rotations): [`SEEDS_PER_CUBE`] per cube for the numeric stages,
    /// the fill's one otherwise.
    fn seeds(&self, c: Counts) -> u128 {
        let (per_cube, rotation) = if self.numeric {
            (SEEDS_PER_CUBE, ROTATION)
        } else {
            (1, 0)
        };
        let kept = (self.samples as u128).min(c.sampled as u128 * per_cube as u128);
        kept * (self.dof * REAL + rotation) as u128
            + c.sampled as u128 * (size_of::<CubeSeeds>() + 2 * MALLOC_MIN_CHUNK) as u128
    }

    /// Every workspace cube's key and sample count, and for the numeric stages its
    /// seeds (the fill's one configuration and rotation per added cube) and its
    /// neighbour list.
    fn kept_cubes(&self, c: Counts) -> u128 {
        let cubes = c.cubes as u128;
        let compact = cubes * (KEY + SAMPLES) as u128;
        if !self.numeric {
            return compact;
        }
        let added = c.cubes.saturating_sub(c.sampled) as u128;
        compact
            + self.seeds(c)
            + cubes * size_of::<CubeSeeds>() as u128
            + added * (chunk(self.dof * REAL) + chunk(ROTATION)) as u128
            + cubes * (VEC + chunk(NEIGHBOUR_CAPACITY * LOOKUP)) as u128
    }

    /// A configuration of the fill (its layers, its added cubes' solutions).
    fn config(&self) -> usize {
        self.dof * REAL
    }

    /// The flood fill: the sampled cubes with their seeds and the start's copy of
    /// their keys and first seeds, its two bit sets over the reach box, the last and
    /// the next layer (disjoint: at most every cube, grown by pushes), one round's
    /// candidates, one chunk of results, and the added keys (and solutions, for the
    /// numeric stages) with their sort.
    fn fill(&self, c: Counts) -> u128 {
        if !self.filled {
            return 0;
        }
        let (cubes, added) = (c.cubes as u128, c.cubes.saturating_sub(c.sampled) as u128);
        let layer = (KEY + self.config()) * VEC_SLACK;
        let solution = if self.numeric {
            self.config() * (VEC_SLACK + 1) + INDEX
        } else {
            0
        };
        let box_bits = 2 * KeyBits::bytes(self.fill_box_cells()) as u128;
        let chunk_items = c.tested.min(STAGE_CHUNK as u64) as u128;
        let chunk_results = chunk_items * (size_of::<Option<Vec<Real>>>() * VEC_SLACK + chunk(self.config())) as u128;
        self.seeds(c)
            + c.sampled as u128 * (KEY + self.config()) as u128
            + box_bits
            + cubes * layer as u128
            + c.tested as u128 * (KEY * VEC_SLACK) as u128
            + chunk_results
            + added * (KEY * VEC_SLACK + solution) as u128
    }

    /// Cells of the fill's box: the reach ball's box grown by [`FILL_BOX_MARGIN`] on each side.
    fn fill_box_cells(&self) -> u64 {
        let r = self.reach / self.voxel;
        let side = ((2.0 * r).floor() + 2.0 + 2.0 * FILL_BOX_MARGIN as f64).min(u64::MAX as f64) as u64;
        side.saturating_pow(3)
    }

    /// The merge of the sampled and the added cubes: both inputs and the result.
    fn merge(&self, c: Counts) -> u128 {
        if !self.filled {
            return 0;
        }
        let added = c.cubes.saturating_sub(c.sampled) as u128;
        let solutions = if self.numeric { self.config() as u128 } else { 0 };
        self.seeds(c) + added * (KEY as u128 + solutions) + self.kept_cubes(c)
    }

    /// The stages of one attitude block: the cubes and centres, the numeric stages'
    /// seeds and neighbours (their grid index while the table is built), and the
    /// analytic bits (one chunk of cells' own bitsets at a time) or the numeric
    /// state with one pass's updates and tries.
    fn stages(&self, c: Counts) -> u128 {
        let cubes = c.cubes as u128;
        let block_words = self.block_attitudes.div_ceil(64);
        let block = if self.numeric {
            self.build_state(c.cubes) as u128
                + cubes * (PASS_CELL * VEC_SLACK + VEC + block_words * WORD * VEC_SLACK) as u128
        } else {
            cubes * (block_words * WORD) as u128
                + cubes.min(STAGE_CHUNK as u128) * (VEC * VEC_SLACK + chunk(block_words * WORD)) as u128
        };
        let index = if self.numeric {
            c.grid_cells as u128 * LOOKUP as u128
        } else {
            0
        };
        self.kept_cubes(c) + (cubes * POSITION as u128 + block).max(index)
    }

    /// The numeric stages' per-pair build state of `cubes` (0 for an analytic map):
    /// flags, solution and one pass's update and try per pair of the block.
    pub fn build_state(&self, cubes: u64) -> u64 {
        if !self.numeric {
            return 0;
        }
        let pairs = cubes as u128 * self.block_attitudes as u128;
        let per_pair =
            STATE_FLAGS + self.dof * STATE_SOLUTION + UPDATE * VEC_SLACK + chunk(self.dof * REAL) + TRY * VEC_SLACK;
        u64::try_from(pairs * per_pair as u128).unwrap_or(u64::MAX)
    }

    /// The assembly (`finish`): the cubes' keys and counts, the blocks' bits and
    /// the map's (a copy unless one block holds every attitude), and the map's cells
    /// and grid lookup.
    fn finish(&self, c: Counts) -> u128 {
        let words = self.attitudes.div_ceil(64);
        let copies = if self.block_attitudes < self.attitudes { 2 } else { 1 };
        let per_cube = KEY + SAMPLES + copies * words * WORD + size_of::<MapCell>();
        c.cubes as u128 * per_cube as u128 + c.grid_cells as u128 * LOOKUP as u128
    }

    /// After the build: the map (cells, bits, lookup) with one buffer of the file's
    /// writer, or with its hole count's keys, one byte per cell of its box grown by
    /// one cube, and that flood's stack (at most every cell, grown by pushes).
    fn save(&self, c: Counts) -> u128 {
        let words = self.attitudes.div_ceil(64);
        let map =
            c.cubes as u128 * (size_of::<MapCell>() + words * WORD) as u128 + c.grid_cells as u128 * LOOKUP as u128;
        let r = self.reach / self.voxel;
        let grown = ((2.0 * r).floor() + 4.0).min(u64::MAX as f64) as u128;
        let holes = c.cubes as u128 * KEY as u128 + grown.saturating_pow(3) * (1 + INDEX * VEC_SLACK) as u128;
        map + holes.max(SAVE_BUFFER as u128)
    }
}

/// A build refused because its memory estimate (or, during the flood fill, its
/// real cube count) exceeds the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.line("voxel", &|size| format!("max_memory {size}")))]
pub struct MemoryRefusal {
    /// The estimate (for a fill refusal, the peak at the fill's counts).
    pub estimate: MapEstimate,
    /// The limit it exceeds.
    pub budget: Budget,
    /// The cubes the flood fill had reached when it stopped (`None`: refused before starting).
    pub fill_cubes: Option<u64>,
}

impl MemoryRefusal {
    /// The message with the voxel field and the limit spelled by the caller
    /// (`--voxel` / `--max-memory 22G` for the CLI).
    pub fn line(&self, voxel: &str, limit: &dyn Fn(&str) -> String) -> String {
        let e = &self.estimate;
        let mut detail = format!("voxel {} m, reach {:.3} m", e.voxel, e.reach);
        let state = e.build_state(e.cubes);
        if state > 0 {
            detail += &format!("; the numeric build state of the pairs about {}", fmt_bytes(state));
        }
        let peak = fmt_bytes(e.peak_bytes);
        let what = match self.fill_cubes {
            None => format!(
                "needs about {peak} for at most {} cubes × {} attitudes ({:.2e} pairs; {detail})",
                e.cubes, e.attitudes, e.pairs as f64
            ),
            Some(n) => format!("workspace fill stopped at {n} cubes, which need about {peak} ({detail})"),
        };
        format!(
            "map {what}, more than the memory limit of {}; use a larger {voxel}, or {} to allow it",
            self.budget,
            limit(&suggested_size(e.peak_bytes))
        )
    }

    /// The message as the command line spells it.
    pub fn cli_line(&self) -> String {
        self.line("--voxel", &|size| format!("--max-memory {size}"))
    }

    /// The message as Python's keyword arguments spell it.
    pub fn python_line(&self) -> String {
        self.line("voxel", &|size| format!("max_memory=\"{size}\""))
    }
}

/// A limit that admits `bytes`: whole GiB (`22G`), or whole MiB below 1 GiB.
fn suggested_size(bytes: u64) -> String {
    const MIB: u64 = 1 << 20;
    const GIB: u64 = 1 << 30;
    if bytes >= GIB {
        format!("{}G", bytes.div_ceil(GIB))
    } else {
        format!("{}M", bytes.div_ceil(MIB).max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// glibc's chunk sizes: 24 bytes fit the 32-byte minimum, 48 bytes take 64.
    #[test]
    fn heap_chunks_round_as_glibc() {
        assert_eq!(chunk(0), 32);
        assert_eq!(chunk(24), 32);
        assert_eq!(chunk(25), 48);
        assert_eq!(chunk(48), 64);
        assert_eq!(chunk(72), 80);
    }

    /// Lattice points of a ball: radius 0 (at a lattice point) holds one, within
    /// the bound; radius 10 holds 4169 (counted), under 4/3·π·(10 + √3/2)³ ≈ 5374.
    #[test]
    fn the_ball_bound_holds_the_lattice_points() {
        let count = |r: f64| {
            let n = r.ceil() as i64;
            let mut c = 0u64;
            for i in -n..=n {
                for j in -n..=n {
                    for k in -n..=n {
                        c += u64::from(((i * i + j * j + k * k) as f64).sqrt() <= r);
                    }
                }
            }
            c
        };
        assert_eq!(count(10.0), 4169);
        assert!(lattice_ball(10.0) >= 4169 && lattice_ball(10.0) < 5400);
        assert!(lattice_ball(0.0) >= count(0.0));
        assert!(lattice_ball(2.5) >= count(2.5));
    }

    #[test]
    fn suggestions_round_up() {
        assert_eq!(suggested_size(21 * (1 << 30) + 1), "22G");
        assert_eq!(suggested_size(300 << 20), "300M");
        assert_eq!(suggested_size(1), "1M");
    }
}
