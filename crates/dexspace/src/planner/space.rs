//! The planner's view of a dexterity map: an indexed set of cubes of the crate's one
//! lattice ([`crate::grid`]), with a dexterity each.

use crate::grid::{GridError, GridKey, VoxelGrid, VoxelSize};
use thiserror::Error;

/// Cubes of side [`voxel`](Self::voxel) on the lattice of [`crate::grid`] (centre
/// `key · l`, m, in the frame the map was built in, normally the robot base frame),
/// numbered by an index `0 .. cube_count()` that the space chooses.
///
/// The index covers at least every workspace cube (a cube with a dexterity); it may
/// cover more (a dense box indexes its empty cubes too). A search allocates a few bytes
/// per indexed cube, so its memory follows [`cube_count`](Self::cube_count), not the
/// bounding box of the cubes. The planner only reads a space through this trait, so any
/// map (dense, sparse, a constrained view) can be planned over.
pub trait DexteritySpace {
    /// Side length of every cube.
    fn voxel(&self) -> VoxelSize;

    /// Number of indexed cubes.
    fn cube_count(&self) -> usize;

    /// The key of indexed cube `n < cube_count()`; distinct indices have distinct keys.
    fn cube_key(&self, n: usize) -> GridKey;

    /// The index of cube `key`, or `None` if it is not indexed (then it is not part of
    /// the workspace). Inverse of [`cube_key`](Self::cube_key).
    fn cube_index(&self, key: GridKey) -> Option<usize>;

    /// Dexterity in `[0, 1]` of indexed cube `n`, or `None` if the cube is not part of
    /// the workspace.
    fn cube_dexterity(&self, n: usize) -> Option<f64>;

    /// An upper bound on the dexterity of indexed cube `n` that costs nothing to give,
    /// for a space that decides its cubes on demand (`recover`'s lazy space):
    /// `Some(bound)` while the cube is undecided, `None` once [`cube_dexterity`]
    /// would answer at once (the default: every cube is known). A* then enters an
    /// undecided cube at the penalty of its bound, a lower bound of the true one, and
    /// decides it only when it leaves the open list, so it decides few more cubes than
    /// it expands and still finds the optimal path.
    ///
    /// [`cube_dexterity`]: Self::cube_dexterity
    fn dexterity_bound(&self, n: usize) -> Option<f64> {
        let _ = n;
        None
    }

    /// Whether indexed cube `n` may be entered for reasons other than dexterity (e.g. an
    /// attitude constraint or an obstacle). Default `true`.
    fn cube_allowed(&self, n: usize) -> bool {
        let _ = n;
        true
    }

    /// Dexterity in `[0, 1]` of cube `key`, or `None` if it is not part of the workspace.
    fn dexterity(&self, key: GridKey) -> Option<f64> {
        self.cube_index(key).and_then(|n| self.cube_dexterity(n))
    }

    /// Whether cube `key` is indexed and may be entered for reasons other than dexterity.
    fn allowed(&self, key: GridKey) -> bool {
        self.cube_index(key).is_some_and(|n| self.cube_allowed(n))
    }
}

/// Errors building or editing a [`GridSpace`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpaceError {
    /// The value vector does not hold one entry per cube of the grid.
    #[error("dexterity vector has {got} entries but the grid has {expected} cubes")]
    LengthMismatch {
        /// Cubes of the grid.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A dexterity value is not in `[0, 1]`.
    #[error("dexterity {value} of cube {key} must lie in [0, 1]")]
    InvalidDexterity {
        /// The cube.
        key: GridKey,
        /// The rejected value.
        value: f64,
    },
    /// A key lies outside the grid.
    #[error("cube {key} lies outside the grid's keys {min} to {max}")]
    KeyOutside {
        /// The key asked for.
        key: GridKey,
        /// Smallest key of the grid.
        min: GridKey,
        /// Largest key of the grid.
        max: GridKey,
    },
    /// The grid itself is invalid.
    #[error(transparent)]
    Grid(#[from] GridError),
}

/// A dense [`VoxelGrid`] holding a dexterity (or "not in the workspace") per cube, plus an
/// `allowed` flag per cube (all `true` unless changed with [`set_allowed`](Self::set_allowed)).
/// Its cube index is the grid's linear index (`i` fastest).
#[derive(Debug, Clone, PartialEq)]
pub struct GridSpace {
    grid: VoxelGrid,
    dexterity: Vec<Option<f64>>,
    allowed: Vec<bool>,
}

impl GridSpace {
    /// A space over `grid` with values in the grid's linear-index order. Every `Some`
    /// value must lie in `[0, 1]`.
    pub fn new(grid: VoxelGrid, dexterity: Vec<Option<f64>>) -> Result<Self, SpaceError> {
        if dexterity.len() != grid.len() {
            return Err(SpaceError::LengthMismatch {
                expected: grid.len(),
                got: dexterity.len(),
            });
        }
        for (key, value) in grid.keys().zip(&dexterity) {
            if let Some(d) = *value {
                check_dexterity(key, d)?;
            }
        }
        let allowed = vec![true; grid.len()];
        Ok(Self {
            grid,
            dexterity,
            allowed,
        })
    }

    /// A space over `grid` whose cube `key` holds `dexterity(key)` (`None`: not in the
    /// workspace). `dexterity` is called once per cube in lexicographic key order
    /// (`i` slowest, `k` fastest).
    pub fn from_fn(grid: VoxelGrid, mut dexterity: impl FnMut(GridKey) -> Option<f64>) -> Result<Self, SpaceError> {
        let mut values = vec![None; grid.len()];
        let (lo, hi) = (grid.min_key(), grid.max_key());
        for i in lo.i..=hi.i {
            for j in lo.j..=hi.j {
                for k in lo.k..=hi.k {
                    let key = GridKey::new(i, j, k);
                    if let Some(index) = grid.index_of(key) {
                        values[index] = dexterity(key);
                    }
                }
            }
        }
        Self::new(grid, values)
    }

    /// A space where every cube of `grid` is in the workspace with dexterity `value`.
    pub fn filled(grid: VoxelGrid, value: f64) -> Result<Self, SpaceError> {
        Self::from_fn(grid, |_| Some(value))
    }

    /// The grid.
    pub fn grid(&self) -> &VoxelGrid {
        &self.grid
    }

    /// Dexterity of `key`; `None` when outside the grid or not in the workspace.
    pub fn get(&self, key: GridKey) -> Option<f64> {
        self.grid.index_of(key).and_then(|index| self.dexterity[index])
    }

    /// Sets the dexterity of `key` (`None`: not in the workspace).
    pub fn set(&mut self, key: GridKey, dexterity: Option<f64>) -> Result<(), SpaceError> {
        let index = self.index_or_error(key)?;
        if let Some(d) = dexterity {
            check_dexterity(key, d)?;
        }
        self.dexterity[index] = dexterity;
        Ok(())
    }

    /// Marks `key` as enterable or not, independently of its dexterity.
    pub fn set_allowed(&mut self, key: GridKey, allowed: bool) -> Result<(), SpaceError> {
        let index = self.index_or_error(key)?;
        self.allowed[index] = allowed;
        Ok(())
    }

    /// The values in the grid's linear-index order.
    pub fn values(&self) -> &[Option<f64>] {
        &self.dexterity
    }

    fn index_or_error(&self, key: GridKey) -> Result<usize, SpaceError> {
        self.grid.index_of(key).ok_or(SpaceError::KeyOutside {
            key,
            min: self.grid.min_key(),
            max: self.grid.max_key(),
        })
    }
}

/// The indexing methods of a [`DexteritySpace`] whose cells are every cube of its
/// field `grid` (a [`VoxelGrid`]), numbered by the grid's linear index.
macro_rules! every_cube_of_grid {
    () => {
        fn voxel(&self) -> $crate::grid::VoxelSize {
            self.grid.voxel_size()
        }

        fn cube_count(&self) -> usize {
            self.grid.len()
        }

        fn cube_key(&self, n: usize) -> $crate::grid::GridKey {
            // Callers pass n < cube_count(), for which the grid always has a key.
            self.grid.key_of(n).unwrap_or(self.grid.min_key())
        }

        fn cube_index(&self, key: $crate::grid::GridKey) -> Option<usize> {
            self.grid.index_of(key)
        }
    };
}
pub(crate) use every_cube_of_grid;

impl DexteritySpace for GridSpace {
    every_cube_of_grid!();

    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        self.dexterity[n]
    }

    fn cube_allowed(&self, n: usize) -> bool {
        self.allowed[n]
    }
}

fn check_dexterity(key: GridKey, value: f64) -> Result<(), SpaceError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(SpaceError::InvalidDexterity { key, value })
    }
}
