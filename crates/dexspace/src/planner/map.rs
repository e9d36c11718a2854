//! A dexterity map is a space to plan over: its cells are the indexed cubes.

use super::space::DexteritySpace;
use crate::dexterity::DexterityMap;
use crate::grid::{GridKey, VoxelSize};

impl DexteritySpace for DexterityMap {
    fn voxel(&self) -> VoxelSize {
        self.grid().voxel_size()
    }
    fn cube_count(&self) -> usize {
        self.len()
    }
    fn cube_key(&self, n: usize) -> GridKey {
        self.cells()[n].key
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        self.cell_index(key)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        Some(self.cell_dexterity(n))
    }
}
