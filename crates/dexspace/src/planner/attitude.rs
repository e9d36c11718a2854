//! A map seen through one tool attitude: only the cubes where the map reached it.

use super::space::DexteritySpace;
use crate::dexterity::DexterityMap;
use crate::grid::{GridKey, VoxelSize};

/// The cubes of `map` where attitude `attitude` (an index into the map's attitude set)
/// was reached: a plan over this space can hold that attitude all along. Every cube keeps
/// the map's dexterity `D` (so the cost models still prefer dexterous cubes); the cubes
/// where the attitude was not reached are not allowed ([`crate::planner::Blocked::NotAllowed`]).
#[derive(Debug, Clone, Copy)]
pub struct AttitudeConstrained<'a> {
    map: &'a DexterityMap,
    attitude: usize,
}

impl<'a> AttitudeConstrained<'a> {
    /// The view of `map` holding attitude index `attitude`, or `None` if the map has no
    /// such attitude.
    pub fn new(map: &'a DexterityMap, attitude: usize) -> Option<Self> {
        (attitude < map.attitude_count()).then_some(Self { map, attitude })
    }

    /// The map.
    pub fn map(&self) -> &'a DexterityMap {
        self.map
    }

    /// The attitude index held.
    pub fn attitude(&self) -> usize {
        self.attitude
    }
}

impl DexteritySpace for AttitudeConstrained<'_> {
    fn voxel(&self) -> VoxelSize {
        DexteritySpace::voxel(self.map)
    }
    fn cube_count(&self) -> usize {
        self.map.cube_count()
    }
    fn cube_key(&self, n: usize) -> GridKey {
        self.map.cube_key(n)
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        self.map.cube_index(key)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        self.map.cube_dexterity(n)
    }
    fn cube_allowed(&self, n: usize) -> bool {
        self.map.reached(self.map.cells()[n].key, self.attitude) == Some(true)
    }
}
