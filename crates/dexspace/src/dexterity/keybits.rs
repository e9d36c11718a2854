//! A set of grid cubes as one bit per cell of a box: the workspace fill's sets.

use crate::grid::GridKey;

/// Cubes the fill's box extends past the reach ball's box on each side.
pub(super) const FILL_BOX_MARGIN: i32 = 3;

/// Cubes of a box of the grid as one bit each (`k`, then `j`, then `i` fastest):
/// the fill's workspace and tested sets, 1 bit per cell of the reach box instead of
/// a hash entry per cube.
pub(super) struct KeyBits {
    lo: GridKey,
    dims: [usize; 3],
    words: Vec<u64>,
}

impl KeyBits {
    /// An empty set over the box `lo ..= hi`.
    pub(super) fn new(lo: GridKey, hi: GridKey) -> KeyBits {
        let side = |a: i32, b: i32| (b as i64 - a as i64 + 1).max(0) as usize;
        let dims = [side(lo.i, hi.i), side(lo.j, hi.j), side(lo.k, hi.k)];
        let cells = dims[0] * dims[1] * dims[2];
        KeyBits {
            lo,
            dims,
            words: vec![0; cells.div_ceil(64)],
        }
    }

    fn index(&self, key: GridKey) -> Option<usize> {
        let at = |v: i32, lo: i32, n: usize| {
            let d = v as i64 - lo as i64;
            (d >= 0 && (d as usize) < n).then_some(d as usize)
        };
        let (i, j, k) = (
            at(key.i, self.lo.i, self.dims[0])?,
            at(key.j, self.lo.j, self.dims[1])?,
            at(key.k, self.lo.k, self.dims[2])?,
        );
        Some((k * self.dims[1] + j) * self.dims[0] + i)
    }

    /// Whether `key` is in the set (never, outside the box).
    pub(super) fn contains(&self, key: GridKey) -> bool {
        self.index(key).is_some_and(|n| self.words[n / 64] >> (n % 64) & 1 == 1)
    }

    /// Adds `key`; `true` if it was not in the set. A key outside the box is never added.
    pub(super) fn insert(&mut self, key: GridKey) -> bool {
        let Some(n) = self.index(key) else {
            return false;
        };
        let (word, bit) = (&mut self.words[n / 64], 1u64 << (n % 64));
        let fresh = *word & bit == 0;
        *word |= bit;
        fresh
    }

    /// Bytes of a set over `cells` cells.
    pub(super) fn bytes(cells: u64) -> u64 {
        cells.div_ceil(64) * 8
    }
}
