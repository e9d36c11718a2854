//! The voxel grid that rasterises a workspace (docs/conventions.md §5, paper Eq. 4).
//!
//! Space (world frame, metres) is cut into cubes of side `l`. A cube is named by
//! an integer [`GridKey`] `(i, j, k)`; its **centre** is `(i·l, j·l, k·l)`, so cube
//! centres sit on multiples of `l` and the world origin is a cube centre (the
//! paper's scenario: `l = 1 m`, centres on integer coordinates). Cube `(i, j, k)`
//! spans `centre ± l/2` on each axis, half-open: `[(i - ½)·l, (i + ½)·l)`. A point
//! is assigned by `key = floor(x / l + ½)` per axis, so a point exactly on a face
//! belongs to the cube on its **positive** side (`x = l/2` → key 1, `x = -l/2` →
//! key 0), the same rule everywhere in space.
//!
//! A [`VoxelGrid`] is a finite box of keys `min_key ..= max_key` (geometry only; it
//! stores no per-cube values). Its cubes are numbered by a linear index with `i`
//! fastest: `index = di + nx·(dj + ny·dk)`, `d* = key - min_key`. Keys and world
//! points are distinct types: [`VoxelGrid::key_at_point`] goes one way,
//! [`VoxelGrid::centre`] the other. [`interior_holes`] counts the enclosed empty
//! cubes of a cube set.

use crate::math::{Real, Vector3};
use std::fmt;

/// Grids with more cubes than this are refused (a per-cube value map would not fit
/// in memory, and the per-cube IK would take days).
pub const MAX_CUBES: u64 = 50_000_000;

/// Memory estimate used in [`GridError::TooLarge`]: one 8-byte value per cube.
const BYTES_PER_CUBE: u64 = 8;

/// An axis-aligned box in the world frame (m), `min ≤ max` component-wise;
/// [`Bounds::contains`] includes the faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// The corner with the smallest coordinates (m).
    pub min: Vector3<Real>,
    /// The corner with the largest coordinates (m).
    pub max: Vector3<Real>,
}

impl Bounds {
    /// The box with corners `min` and `max` (m). The caller keeps `min ≤ max`.
    pub fn new(min: Vector3<Real>, max: Vector3<Real>) -> Bounds {
        Bounds { min, max }
    }

    /// The degenerate box holding only `point`.
    pub fn at_point(point: &Vector3<Real>) -> Bounds {
        Bounds {
            min: *point,
            max: *point,
        }
    }

    /// The smallest box holding every point; `None` if there are none.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vector3<Real>>) -> Option<Bounds> {
        let mut points = points.into_iter();
        let mut bounds = Bounds::at_point(points.next()?);
        for p in points {
            bounds.grow(p);
        }
        Some(bounds)
    }

    /// Enlarges the box to hold `point`.
    pub fn grow(&mut self, point: &Vector3<Real>) {
        self.min = self.min.inf(point);
        self.max = self.max.sup(point);
    }

    /// The smallest box holding both boxes.
    pub fn union(&self, other: &Bounds) -> Bounds {
        Bounds {
            min: self.min.inf(&other.min),
            max: self.max.sup(&other.max),
        }
    }

    /// The box grown by `margin` (m) on every side.
    pub fn padded(&self, margin: Real) -> Bounds {
        let m = Vector3::repeat(margin);
        Bounds {
            min: self.min - m,
            max: self.max + m,
        }
    }

    /// `true` if `point` lies inside or on the box.
    pub fn contains(&self, point: &Vector3<Real>) -> bool {
        (0..3).all(|a| point[a] >= self.min[a] && point[a] <= self.max[a])
    }

    /// Edge lengths `max - min` (m).
    pub fn size(&self) -> Vector3<Real> {
        self.max - self.min
    }

    /// The centre `(min + max) / 2` (m).
    pub fn centre(&self) -> Vector3<Real> {
        (self.min + self.max) * 0.5
    }
}

/// The integer name of a cube; its centre is `key · l` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct GridKey {
    /// Index along x.
    pub i: i32,
    /// Index along y.
    pub j: i32,
    /// Index along z.
    pub k: i32,
}

impl GridKey {
    /// The key `(i, j, k)`.
    pub const fn new(i: i32, j: i32, k: i32) -> GridKey {
        GridKey { i, j, k }
    }

    /// The key shifted by `(di, dj, dk)`, or `None` if that leaves the `i32` range.
    pub fn checked_offset(&self, di: i32, dj: i32, dk: i32) -> Option<GridKey> {
        Some(GridKey {
            i: self.i.checked_add(di)?,
            j: self.j.checked_add(dj)?,
            k: self.k.checked_add(dk)?,
        })
    }
}

impl fmt::Display for GridKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {}, {})", self.i, self.j, self.k)
    }
}

impl From<[i32; 3]> for GridKey {
    fn from([i, j, k]: [i32; 3]) -> GridKey {
        GridKey { i, j, k }
    }
}

/// The 26 neighbour offsets of a cube (faces, edges, corners), in a fixed order:
/// `dk` outermost, then `dj`, then `di`, each `-1, 0, 1`, skipping `(0, 0, 0)`.
pub const NEIGHBOUR_OFFSETS: [[i32; 3]; 26] = {
    let mut offsets = [[0; 3]; 26];
    let mut n = 0;
    let mut dk = -1;
    while dk <= 1 {
        let mut dj = -1;
        while dj <= 1 {
            let mut di = -1;
            while di <= 1 {
                if di != 0 || dj != 0 || dk != 0 {
                    offsets[n] = [di, dj, dk];
                    n += 1;
                }
                di += 1;
            }
            dj += 1;
        }
        dk += 1;
    }
    offsets
};

/// A validated cube side `l` (m): finite and greater than 0. Parsed once at the edge
/// (file, command line, Python) and trusted downstream; every grid is built from one.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct VoxelSize(Real);

impl VoxelSize {
    /// `l` (m), or [`GridError::InvalidVoxel`] when it is zero, negative or not finite.
    pub fn new(metres: Real) -> Result<VoxelSize, GridError> {
        if metres.is_finite() && metres > 0.0 {
            Ok(VoxelSize(metres))
        } else {
            Err(GridError::InvalidVoxel(metres))
        }
    }

    /// The side in metres.
    pub fn get(self) -> Real {
        self.0
    }

    /// The key of the cube holding `point` (m, world frame): `floor(x / l + ½)` per
    /// axis, the one point→key rule of the crate. Defined for every point; coordinates
    /// beyond the `i32` range saturate and NaN maps to 0.
    pub fn key_at_point(self, point: &Vector3<Real>) -> GridKey {
        let key = |x: Real| (x / self.0 + 0.5).floor() as i32;
        GridKey::new(key(point.x), key(point.y), key(point.z))
    }

    /// The centre of cube `key` (m, world frame): `key · l`. Defined for every key.
    pub fn centre(self, key: GridKey) -> Vector3<Real> {
        Vector3::new(key.i as Real, key.j as Real, key.k as Real) * self.0
    }

    /// The 26 neighbours of `key` (in [`NEIGHBOUR_OFFSETS`] order) with the distance
    /// between centres (m): `l` across a face, `l·√2` across an edge, `l·√3` across a
    /// corner. Ones that would overflow `i32` are skipped.
    pub fn neighbours26(self, key: GridKey) -> impl Iterator<Item = (GridKey, Real)> {
        let lengths = [0.0, self.0, self.0 * std::f64::consts::SQRT_2, self.0 * 3f64.sqrt()];
        NEIGHBOUR_OFFSETS.iter().filter_map(move |&[di, dj, dk]| {
            let moved_axes = (di != 0) as usize + (dj != 0) as usize + (dk != 0) as usize;
            key.checked_offset(di, dj, dk).map(|n| (n, lengths[moved_axes]))
        })
    }

    /// The distance (m) between the centres of cubes `a` and `b`: `l · |a − b|`.
    pub fn distance(self, a: GridKey, b: GridKey) -> Real {
        let d = |x: i32, y: i32| (i64::from(x) - i64::from(y)) as Real;
        let (di, dj, dk) = (d(a.i, b.i), d(a.j, b.j), d(a.k, b.k));
        self.0 * (di * di + dj * dj + dk * dk).sqrt()
    }
}

impl TryFrom<Real> for VoxelSize {
    type Error = GridError;
    fn try_from(metres: Real) -> Result<Self, GridError> {
        VoxelSize::new(metres)
    }
}

impl From<VoxelSize> for Real {
    fn from(size: VoxelSize) -> Real {
        size.0
    }
}

impl fmt::Display for VoxelSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} m", self.0)
    }
}

impl std::str::FromStr for VoxelSize {
    type Err = String;
    /// Metres, e.g. `0.5`; the message names the value (for clap's value parser).
    fn from_str(text: &str) -> Result<Self, String> {
        let metres: Real = text
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not a number of metres"))?;
        VoxelSize::new(metres).map_err(|e| e.to_string())
    }
}

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// The voxel side is zero, negative or not finite.
    #[error("voxel size {0} m must be a finite length greater than 0")]
    InvalidVoxel(Real),
    /// The bounds are not finite or have `min > max`.
    #[error("grid bounds min {min:?} m, max {max:?} m are not a finite box with min <= max")]
    InvalidBounds {
        /// The bounds' min corner (m).
        min: [Real; 3],
        /// The bounds' max corner (m).
        max: [Real; 3],
    },
    /// A key would leave the `i32` range.
    #[error("grid bounds min {min:?} m, max {max:?} m are too far from the origin for voxel size {voxel} m")]
    OutOfRange {
        /// The bounds' min corner (m).
        min: [Real; 3],
        /// The bounds' max corner (m).
        max: [Real; 3],
        /// The voxel side (m).
        voxel: Real,
    },
    /// The grid would hold more than [`MAX_CUBES`] cubes.
    #[error(
        "a grid of voxel size {voxel} m over {size:?} m would have {cubes} cubes ({dims}), needing at least {memory} \
         at 8 bytes per cube; the limit is {limit} cubes: use a larger voxel size"
    )]
    TooLarge {
        /// The voxel side (m).
        voxel: Real,
        /// The bounds' edge lengths (m).
        size: [Real; 3],
        /// Number of cubes the grid would have.
        cubes: u128,
        /// `nx × ny × nz`.
        dims: String,
        /// Memory estimate, e.g. `491.9 MiB`.
        memory: String,
        /// [`MAX_CUBES`].
        limit: u64,
    },
}

/// Formats a byte count with binary units (`KiB`, `MiB`, …), one decimal.
fn format_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// A finite box of cubes of side `voxel` (m) with keys `min_key ..= max_key`. See
/// the module docs for the key, centre and index conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelGrid {
    voxel: VoxelSize,
    min_key: GridKey,
    max_key: GridKey,
    dims: [usize; 3],
}

impl VoxelGrid {
    /// The smallest grid of cubes of side `voxel` (m) whose cubes cover `bounds`:
    /// `min_key = key_at_point(bounds.min)`, `max_key = key_at_point(bounds.max)`.
    /// Because centres are pinned to multiples of `voxel`, each axis may have one
    /// cube more than `⌈size / voxel⌉` (docs/conventions.md §5's count).
    pub fn new(bounds: &Bounds, voxel: Real) -> Result<VoxelGrid, GridError> {
        let voxel = VoxelSize::new(voxel)?.get();
        let (min, max) = (bounds.min, bounds.max);
        let as_array = |v: Vector3<Real>| [v.x, v.y, v.z];
        let finite = min.iter().chain(max.iter()).all(|v| v.is_finite());
        if !finite || (0..3).any(|a| min[a] > max[a]) {
            return Err(GridError::InvalidBounds {
                min: as_array(min),
                max: as_array(max),
            });
        }
        // Keys in f64 first: the i32 cast would saturate silently.
        let key_f = |x: Real| (x / voxel + 0.5).floor();
        let (lo, hi) = (min.map(key_f), max.map(key_f));
        let limit = i32::MAX as Real / 2.0;
        if lo.iter().chain(hi.iter()).any(|v| v.abs() > limit) {
            return Err(GridError::OutOfRange {
                min: as_array(min),
                max: as_array(max),
                voxel,
            });
        }
        let dims_f = hi - lo + Vector3::repeat(1.0);
        let cubes = dims_f.x as u128 * dims_f.y as u128 * dims_f.z as u128;
        if cubes > MAX_CUBES as u128 {
            return Err(GridError::TooLarge {
                voxel,
                size: as_array(bounds.size()),
                cubes,
                dims: format!("{} × {} × {}", dims_f.x, dims_f.y, dims_f.z),
                memory: format_bytes(cubes * BYTES_PER_CUBE as u128),
                limit: MAX_CUBES,
            });
        }
        let min_key = GridKey::new(lo.x as i32, lo.y as i32, lo.z as i32);
        let max_key = GridKey::new(hi.x as i32, hi.y as i32, hi.z as i32);
        VoxelGrid::from_keys(voxel, min_key, max_key)
    }

    /// The grid of cubes of side `voxel` (m) with keys `min_key ..= max_key` (each
    /// component of `min_key` at most that of `max_key`).
    pub fn from_keys(voxel: Real, min_key: GridKey, max_key: GridKey) -> Result<VoxelGrid, GridError> {
        VoxelGrid::from_size_keys(VoxelSize::new(voxel)?, min_key, max_key)
    }

    /// As [`VoxelGrid::from_keys`], for an already validated cube side.
    pub fn from_size_keys(size: VoxelSize, min_key: GridKey, max_key: GridKey) -> Result<VoxelGrid, GridError> {
        let voxel = size.get();
        let corner = |key: GridKey| [key.i as Real * voxel, key.j as Real * voxel, key.k as Real * voxel];
        let span = |lo: i32, hi: i32| i64::from(hi) - i64::from(lo) + 1;
        let spans = [
            span(min_key.i, max_key.i),
            span(min_key.j, max_key.j),
            span(min_key.k, max_key.k),
        ];
        if spans.iter().any(|s| *s < 1) {
            return Err(GridError::InvalidBounds {
                min: corner(min_key),
                max: corner(max_key),
            });
        }
        let cubes = spans.iter().map(|s| *s as u128).product::<u128>();
        if cubes > MAX_CUBES as u128 {
            let (lo, hi) = (corner(min_key), corner(max_key));
            return Err(GridError::TooLarge {
                voxel,
                size: [hi[0] - lo[0] + voxel, hi[1] - lo[1] + voxel, hi[2] - lo[2] + voxel],
                cubes,
                dims: format!("{} × {} × {}", spans[0], spans[1], spans[2]),
                memory: format_bytes(cubes * BYTES_PER_CUBE as u128),
                limit: MAX_CUBES,
            });
        }
        Ok(VoxelGrid {
            voxel: size,
            min_key,
            max_key,
            dims: [spans[0] as usize, spans[1] as usize, spans[2] as usize],
        })
    }

    /// The cube side `l` (m).
    pub fn voxel(&self) -> Real {
        self.voxel.get()
    }

    /// The cube side, as the validated type.
    pub fn voxel_size(&self) -> VoxelSize {
        self.voxel
    }

    /// The smallest key of the grid.
    pub fn min_key(&self) -> GridKey {
        self.min_key
    }

    /// The largest key of the grid.
    pub fn max_key(&self) -> GridKey {
        self.max_key
    }

    /// Number of cubes along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Number of cubes.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Always `false`: a grid holds at least one cube.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The box covered by the grid's cubes (outer faces, m).
    pub fn bounds(&self) -> Bounds {
        let half = Vector3::repeat(0.5 * self.voxel.get());
        Bounds {
            min: self.centre(self.min_key) - half,
            max: self.centre(self.max_key) + half,
        }
    }

    /// The key of the cube holding `point` (m, world frame); see
    /// [`VoxelSize::key_at_point`].
    pub fn key_at_point(&self, point: &Vector3<Real>) -> GridKey {
        self.voxel.key_at_point(point)
    }

    /// The centre of cube `key` (m, world frame): `key · l`. Defined for every key.
    pub fn centre(&self, key: GridKey) -> Vector3<Real> {
        self.voxel.centre(key)
    }

    /// `true` if `key` is one of the grid's cubes.
    pub(crate) fn contains_key(&self, key: GridKey) -> bool {
        (self.min_key.i..=self.max_key.i).contains(&key.i)
            && (self.min_key.j..=self.max_key.j).contains(&key.j)
            && (self.min_key.k..=self.max_key.k).contains(&key.k)
    }

    /// The linear index of `key` (`i` fastest), or `None` if it is outside the grid.
    pub fn index_of(&self, key: GridKey) -> Option<usize> {
        if !self.contains_key(key) {
            return None;
        }
        let di = (i64::from(key.i) - i64::from(self.min_key.i)) as usize;
        let dj = (i64::from(key.j) - i64::from(self.min_key.j)) as usize;
        let dk = (i64::from(key.k) - i64::from(self.min_key.k)) as usize;
        Some(di + self.dims[0] * (dj + self.dims[1] * dk))
    }

    /// The linear index of the cube holding `point` (m), or `None` if that cube is
    /// outside the grid or the point is not finite.
    pub fn index_of_point(&self, point: &Vector3<Real>) -> Option<usize> {
        if !point.iter().all(|v| v.is_finite()) {
            return None;
        }
        self.index_of(self.key_at_point(point))
    }

    /// The key of linear index `index`, or `None` if `index ≥ len()`.
    pub fn key_of(&self, index: usize) -> Option<GridKey> {
        if index >= self.len() {
            return None;
        }
        let di = index % self.dims[0];
        let dj = (index / self.dims[0]) % self.dims[1];
        let dk = index / (self.dims[0] * self.dims[1]);
        // Every offset is below a dimension, which fits in i32 (checked at construction).
        Some(GridKey::new(
            self.min_key.i + di as i32,
            self.min_key.j + dj as i32,
            self.min_key.k + dk as i32,
        ))
    }

    /// Every key of the grid in linear-index order.
    pub fn keys(&self) -> impl Iterator<Item = GridKey> + '_ {
        (0..self.len()).filter_map(|index| self.key_of(index))
    }

    /// The 26 neighbours of `key` (see [`VoxelSize::neighbours26`]). Neighbours
    /// outside the grid are included (filter with [`VoxelGrid::index_of`]).
    pub fn neighbours26(&self, key: GridKey) -> impl Iterator<Item = (GridKey, Real)> + '_ {
        self.voxel.neighbours26(key)
    }
}

/// The interior holes of a cube set: the cubes not in `cubes` that no path of
/// face-adjacent non-members connects to the outside of the set's bounding box
/// (grown by one cube), counted in cubes.
pub fn interior_holes(cubes: &[GridKey]) -> usize {
    let Some(first) = cubes.first() else {
        return 0;
    };
    let (lo, hi) = cubes.iter().fold((*first, *first), |(lo, hi), c| {
        (
            GridKey::new(lo.i.min(c.i), lo.j.min(c.j), lo.k.min(c.k)),
            GridKey::new(hi.i.max(c.i), hi.j.max(c.j), hi.k.max(c.k)),
        )
    });
    // The box grown by one cube: its shell is empty and connected, the "outside".
    let (lo, hi) = (
        GridKey::new(lo.i - 1, lo.j - 1, lo.k - 1),
        GridKey::new(hi.i + 1, hi.j + 1, hi.k + 1),
    );
    let dims = [
        (hi.i - lo.i + 1) as usize,
        (hi.j - lo.j + 1) as usize,
        (hi.k - lo.k + 1) as usize,
    ];
    let at = |i: usize, j: usize, k: usize| (k * dims[1] + j) * dims[0] + i;
    // One byte per cell (empty, member, outside) and a depth-first stack of cell
    // indices: a fine map's box holds tens of millions of cells.
    const EMPTY: u8 = 0;
    const MEMBER: u8 = 1;
    const OUTSIDE: u8 = 2;
    let mut state = vec![EMPTY; dims[0] * dims[1] * dims[2]];
    for c in cubes {
        state[at((c.i - lo.i) as usize, (c.j - lo.j) as usize, (c.k - lo.k) as usize)] = MEMBER;
    }
    let mut stack = vec![0usize];
    state[0] = OUTSIDE;
    while let Some(n) = stack.pop() {
        let (i, j, k) = (n % dims[0], n / dims[0] % dims[1], n / (dims[0] * dims[1]));
        let steps: [[isize; 3]; 6] = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
        for [di, dj, dk] in steps {
            let (ni, nj, nk) = (i as isize + di, j as isize + dj, k as isize + dk);
            if ni < 0 || nj < 0 || nk < 0 {
                continue;
            }
            let (ni, nj, nk) = (ni as usize, nj as usize, nk as usize);
            if ni >= dims[0] || nj >= dims[1] || nk >= dims[2] {
                continue;
            }
            let m = at(ni, nj, nk);
            if state[m] == EMPTY {
                state[m] = OUTSIDE;
                stack.push(m);
            }
        }
    }
    state.iter().filter(|&&s| s == EMPTY).count()
}
