//! The dexterity map: workspace cubes of a voxel grid with their reached-attitude
//! bitsets, and the questions asked of it.

use super::MapError;
use super::header::{MapHeader, MapStats, Provenance, WorkspaceCounts, model_fingerprint};
use super::quality_spec::MapQuality;
use crate::attitude::AttitudeSet;
use crate::fault;
use crate::grid::{GridKey, VoxelGrid, VoxelSize};
use crate::math::{Real, Rotation3, Vector3};
use crate::model::Model;

/// One workspace cube of a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapCell {
    /// The cube's key; its centre is `key · voxel`.
    pub key: GridKey,
    /// Monte Carlo samples that fell in the cube.
    pub samples: u32,
    /// Attitudes reached at the centre.
    pub reached: u32,
}

/// A dexterity map: workspace cubes with their reached-attitude bitsets. It owns
/// its grid (the bounding box of its cubes, with the cube side), its attitude set
/// and its provenance; [`DexterityMap::header`] is derived from them.
#[derive(Debug, Clone)]
pub struct DexterityMap {
    provenance: Provenance,
    attitudes: AttitudeSet,
    stats: MapStats,
    grid: VoxelGrid,
    lookup: Vec<u32>,
    cells: Vec<MapCell>,
    words: usize,
    bits: Vec<u64>,
    /// The optional per-cube quality (`map --quality`), cell order.
    quality: Option<MapQuality>,
    /// With collision checks: per cube (cell order), the attitudes reached
    /// kinematically but only in collision.
    blocked: Option<Vec<u32>>,
}

const NONE: u32 = u32::MAX;

fn bit(bits: &[u64], attitude: usize) -> bool {
    bits[attitude / 64] >> (attitude % 64) & 1 == 1
}

impl DexterityMap {
    /// Assembles a map from a header (as read from a file: its attitude set is
    /// rebuilt and checked against the recorded count and fingerprint), cells (any
    /// order) and their bitsets (`words` per cell, attitude `a` is bit `a % 64` of
    /// word `a / 64`).
    pub fn from_parts(
        header: MapHeader,
        stats: MapStats,
        cells_bits: Vec<(MapCell, Vec<u64>)>,
    ) -> Result<DexterityMap, MapError> {
        // The cube counts are derived from the cells; the header's copy is informational.
        let (provenance, voxel, attitudes, _counts) = header.into_parts()?;
        DexterityMap::assemble(provenance, voxel, attitudes, stats, cells_bits)
    }

    /// [`DexterityMap::from_parts`] with the attitude set already in hand.
    pub(crate) fn assemble(
        provenance: Provenance,
        voxel: VoxelSize,
        attitudes: AttitudeSet,
        stats: MapStats,
        mut cells_bits: Vec<(MapCell, Vec<u64>)>,
    ) -> Result<DexterityMap, MapError> {
        let words = bitset_words(&attitudes)?;
        cells_bits.sort_by_key(|(c, _)| (c.key.k, c.key.j, c.key.i));
        let mut cells = Vec::with_capacity(cells_bits.len());
        let mut bits = Vec::with_capacity(cells_bits.len() * words);
        for (cell, b) in cells_bits {
            if b.len() != words {
                return Err(MapError::Settings {
                    field: "cells",
                    message: format!("bitset of {} words, expected {words}", b.len()),
                });
            }
            cells.push(cell);
            bits.extend_from_slice(&b);
        }
        DexterityMap::assemble_sorted(provenance, voxel, attitudes, stats, cells, bits)
    }

    /// [`DexterityMap::assemble`] from cells sorted by `(k, j, i)` and their bits in one
    /// vector (`words` per cell, cell order): no bitset per cell, for fine maps.
    pub(crate) fn assemble_sorted(
        provenance: Provenance,
        voxel: VoxelSize,
        attitudes: AttitudeSet,
        stats: MapStats,
        mut cells: Vec<MapCell>,
        bits: Vec<u64>,
    ) -> Result<DexterityMap, MapError> {
        let count = attitudes.len();
        let words = bitset_words(&attitudes)?;
        let bad = |message: String| MapError::Settings {
            field: "cells",
            message,
        };
        if bits.len() != cells.len() * words {
            return Err(bad(format!(
                "{} bit words for {} cells of {words}",
                bits.len(),
                cells.len()
            )));
        }
        let order = |c: &MapCell| (c.key.k, c.key.j, c.key.i);
        if let Some(w) = cells.windows(2).find(|w| order(&w[0]) >= order(&w[1])) {
            return Err(bad(format!("cube {} appears twice", w[1].key)));
        }
        let (lo, hi) = match cells.first() {
            None => (GridKey::new(0, 0, 0), GridKey::new(0, 0, 0)),
            Some(first) => cells.iter().fold((first.key, first.key), |(lo, hi), c| {
                (
                    GridKey::new(lo.i.min(c.key.i), lo.j.min(c.key.j), lo.k.min(c.key.k)),
                    GridKey::new(hi.i.max(c.key.i), hi.j.max(c.key.j), hi.k.max(c.key.k)),
                )
            }),
        };
        let grid = VoxelGrid::from_keys(voxel.get(), lo, hi)?;
        let mut lookup = vec![NONE; grid.len()];
        // Bits past the last attitude must be clear (they would count towards D).
        let spare = words * 64 - count;
        for (n, cell) in cells.iter_mut().enumerate() {
            let b = &bits[n * words..(n + 1) * words];
            lookup[grid.index_of(cell.key).expect("key inside its own bounds")] = n as u32;
            cell.reached = b.iter().map(|w| w.count_ones()).sum();
            if spare > 0 && b[words - 1] >> (64 - spare) != 0 {
                return Err(bad(format!("cube {} has bits beyond the attitude count", cell.key)));
            }
        }
        Ok(DexterityMap {
            provenance,
            attitudes,
            stats,
            grid,
            lookup,
            cells,
            words,
            bits,
            quality: None,
            blocked: None,
        })
    }

    /// The map with `quality` attached (one value per cube, cell order).
    pub fn with_quality(mut self, quality: MapQuality) -> Result<DexterityMap, MapError> {
        if quality.values.len() != self.cells.len() {
            return Err(MapError::Settings {
                field: "quality",
                message: format!("{} values for {} cubes", quality.values.len(), self.cells.len()),
            });
        }
        self.quality = Some(quality);
        Ok(self)
    }

    /// The map with per-cube counts of the attitudes blocked by collision (cell order).
    pub fn with_blocked(mut self, blocked: Vec<u32>) -> Result<DexterityMap, MapError> {
        if blocked.len() != self.cells.len() {
            return Err(MapError::Settings {
                field: "blocked",
                message: format!("{} counts for {} cubes", blocked.len(), self.cells.len()),
            });
        }
        if let Some(n) =
            (0..self.cells.len()).find(|&n| self.cells[n].reached + blocked[n] > self.attitude_count() as u32)
        {
            return Err(MapError::Settings {
                field: "blocked",
                message: format!(
                    "cube {}: reached and blocked exceed the attitude count",
                    self.cells[n].key
                ),
            });
        }
        self.blocked = Some(blocked);
        Ok(self)
    }

    /// Per cube (cell order), the attitudes the arm reaches only in collision: `None`
    /// for a map built without collision checks (or merged from shards, which keep
    /// only the total, [`MapStats::collision_blocked`]).
    pub fn blocked(&self) -> Option<&[u32]> {
        self.blocked.as_deref()
    }

    /// The attitudes blocked by collision at cube `key` (see [`DexterityMap::blocked`]).
    pub fn cell_blocked(&self, key: GridKey) -> Option<u32> {
        Some(self.blocked.as_ref()?[self.cell_index(key)?])
    }

    /// The per-cube quality, if the map carries one.
    pub fn quality(&self) -> Option<&MapQuality> {
        self.quality.as_ref()
    }

    /// The quality of cube `key`: `None` outside the workspace or without a quality
    /// section; NaN for a cube with no solution.
    pub fn cell_quality(&self, key: GridKey) -> Option<Real> {
        Some(self.quality.as_ref()?.values[self.cell_index(key)?])
    }

    /// The header, derived from the map's grid, attitude set and provenance.
    pub fn header(&self) -> MapHeader {
        MapHeader::assemble(
            &self.provenance,
            self.voxel_size(),
            &self.attitudes,
            self.workspace_counts(),
        )
    }
    /// A map with these cells' bitsets instead (same cubes, `bits[n]` for cell `n`)
    /// and a failure-tolerant provenance (`tolerant`).
    pub(crate) fn tolerant_from(
        &self,
        healthy: &Model,
        spec: super::header::TolerantSpec,
        bits: Vec<Vec<u64>>,
    ) -> Result<DexterityMap, MapError> {
        let cells = self.cells.iter().copied().zip(bits).collect();
        let provenance = self.provenance.clone().tolerant(healthy, spec);
        DexterityMap::assemble(
            provenance,
            self.voxel_size(),
            self.attitudes.clone(),
            self.stats.clone(),
            cells,
        )
    }

    /// Workspace cubes by origin: sampled (with Monte Carlo samples) and added by
    /// the workspace fill (without).
    pub fn workspace_counts(&self) -> WorkspaceCounts {
        let sampled = self.cells.iter().filter(|c| c.samples > 0).count();
        WorkspaceCounts {
            sampled,
            added: self.cells.len() - sampled,
        }
    }
    /// Interior holes of the workspace (see [`crate::grid::interior_holes`]).
    pub fn interior_holes(&self) -> usize {
        let keys: Vec<GridKey> = self.cells.iter().map(|c| c.key).collect();
        crate::grid::interior_holes(&keys)
    }
    /// Build statistics.
    pub fn stats(&self) -> &MapStats {
        &self.stats
    }
    /// The attitude set (checked against the header when the map was loaded).
    pub fn attitudes(&self) -> &AttitudeSet {
        &self.attitudes
    }
    /// Cube side.
    pub fn voxel_size(&self) -> VoxelSize {
        VoxelSize::new(self.grid.voxel()).expect("the grid was built from a VoxelSize")
    }
    /// Cube side (m).
    pub fn voxel(&self) -> Real {
        self.grid.voxel()
    }
    /// The bounding grid of the workspace cubes.
    pub fn grid(&self) -> &VoxelGrid {
        &self.grid
    }
    /// Name of the robot the map was built for.
    pub fn robot(&self) -> &str {
        self.provenance.robot()
    }
    /// Number of workspace cubes.
    pub fn len(&self) -> usize {
        self.cells.len()
    }
    /// `true` if the map has no cubes.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
    /// Number of attitudes.
    pub fn attitude_count(&self) -> usize {
        self.attitudes.len()
    }
    /// The workspace cubes, ordered by (k, j, i).
    pub fn cells(&self) -> &[MapCell] {
        &self.cells
    }
    /// The bitset of cell `n` (index into [`DexterityMap::cells`]).
    pub fn cell_bits(&self, n: usize) -> &[u64] {
        &self.bits[n * self.words..(n + 1) * self.words]
    }
    /// Words per bitset.
    pub fn words_per_cell(&self) -> usize {
        self.words
    }
    /// Index into [`DexterityMap::cells`] of the cube `key`, if it is a workspace cube.
    pub fn cell_index(&self, key: GridKey) -> Option<usize> {
        let i = self.grid.index_of(key)?;
        let n = self.lookup[i];
        (n != NONE).then_some(n as usize)
    }
    /// The cube holding `point` (m).
    pub fn key_at_point(&self, point: &Vector3<Real>) -> GridKey {
        self.grid.key_at_point(point)
    }
    /// The centre of cube `key` (m).
    pub fn centre(&self, key: GridKey) -> Vector3<Real> {
        self.grid.centre(key)
    }
    /// Dexterity of cube `key` in `[0, 1]`, or `None` outside the workspace.
    pub fn dexterity(&self, key: GridKey) -> Option<Real> {
        self.cell_index(key).map(|n| self.cell_dexterity(n))
    }
    /// Dexterity of cell `n`.
    pub fn cell_dexterity(&self, n: usize) -> Real {
        self.cells[n].reached as Real / self.attitudes.len() as Real
    }
    /// Whether attitude `attitude` was reached at cube `key` (`None` outside the
    /// workspace or for an attitude index out of range).
    pub fn reached(&self, key: GridKey, attitude: usize) -> Option<bool> {
        if attitude >= self.attitudes.len() {
            return None;
        }
        let n = self.cell_index(key)?;
        Some(bit(self.cell_bits(n), attitude))
    }
    /// The indices (into [`DexterityMap::attitudes`]) of the attitudes reached at
    /// cube `key`, ascending; `None` outside the workspace.
    pub fn reached_attitudes(&self, key: GridKey) -> Option<Vec<usize>> {
        let bits = self.cell_bits(self.cell_index(key)?);
        Some((0..self.attitudes.len()).filter(|&a| bit(bits, a)).collect())
    }
    /// The rotations reached at cube `key`, in attitude order; `None` outside the
    /// workspace.
    pub fn reached_rotations(&self, key: GridKey) -> Option<Vec<Rotation3<Real>>> {
        let rotations = self.attitudes.rotations();
        Some(self.reached_attitudes(key)?.into_iter().map(|a| rotations[a]).collect())
    }
    /// The tool z axes (unit vectors, world frame) of the targets reached at cube
    /// `key`, in target order; `None` outside the workspace. For a map of the axis
    /// task these are the reached directions.
    pub fn reached_directions(&self, key: GridKey) -> Option<Vec<Vector3<Real>>> {
        let rotations = self.attitudes.rotations();
        Some(
            self.reached_attitudes(key)?
                .into_iter()
                .map(|a| rotations[a].matrix().column(2).into_owned())
                .collect(),
        )
    }
    /// Cubes with `D > 0`.
    pub fn reachable_cells(&self) -> usize {
        self.cells.iter().filter(|c| c.reached > 0).count()
    }
    /// Mean dexterity over all workspace cubes (0 for an empty map).
    pub fn mean_dexterity(&self) -> Real {
        if self.cells.is_empty() {
            return 0.0;
        }
        (0..self.cells.len()).map(|n| self.cell_dexterity(n)).sum::<Real>() / self.cells.len() as Real
    }
    /// `(centre, D)` of every workspace cube, in cell order.
    pub fn points(&self) -> impl Iterator<Item = ([Real; 3], Real)> + '_ {
        self.cells.iter().enumerate().map(|(n, c)| {
            let p = self.grid.centre(c.key);
            ([p.x, p.y, p.z], self.cell_dexterity(n))
        })
    }

    /// `true` if the map was built from `model` (same fingerprint).
    pub fn built_from(&self, model: &Model) -> bool {
        self.provenance.model_fingerprint() == model_fingerprint(model)
    }

    /// The model the map was built from: `healthy` (the robot as first loaded, as
    /// named by [`DexterityMap::robot`]) with the map's locks applied, checked
    /// against the map's model fingerprint.
    pub fn model_from(&self, healthy: &Model) -> Result<Model, MapError> {
        let locks = self.provenance.locks();
        if let Some(l) = locks.iter().find(|l| l.source_index() >= healthy.dof()) {
            return Err(MapError::Settings {
                field: "locks",
                message: format!(
                    "joint {} does not exist on robot `{}` ({} joints)",
                    l.number(),
                    healthy.name(),
                    healthy.dof()
                ),
            });
        }
        let model = if locks.is_empty() {
            healthy.clone()
        } else {
            fault::lock(healthy, locks)?
        };
        if !self.built_from(&model) {
            return Err(MapError::WrongModel {
                map: self.provenance.model_fingerprint().to_string(),
                model: model_fingerprint(&model),
                robot: healthy.name().to_string(),
            });
        }
        Ok(model)
    }
}

/// The `u64` words of one cube's bitset over `attitudes`; a map of no attitudes is
/// refused.
fn bitset_words(attitudes: &AttitudeSet) -> Result<usize, MapError> {
    let count = attitudes.len();
    if count == 0 {
        return Err(MapError::Settings {
            field: "attitudes",
            message: "is empty".into(),
        });
    }
    Ok(count.div_ceil(64))
}
