//! Planner test helpers: keys as arrays, grid spaces, and the independent reference —
//! Q from the formulas of docs/conventions.md §6 and an O(n²) array Dijkstra written
//! from scratch (the expected values of the search tests).

// Re-exported for the planner test binaries, each of which uses a different subset
// (and the other binaries none).
#![allow(unused_imports)]

pub use dexspace::grid::{GridKey, VoxelGrid, VoxelSize};
pub use dexspace::planner::{
    self, Blocked, CostError, CostModel, DEFAULT_K, DEFAULT_LAMBDA, DexteritySpace, Endpoint, EndpointError, GridSpace,
    Location, PlanError, QIn, SearchKind, SearchOptions, SearchResult, SpaceError, StuckReason,
};
pub use rand::{Rng, SeedableRng};
pub use rand_xoshiro::Xoshiro256PlusPlus;

pub const SQRT2: f64 = std::f64::consts::SQRT_2;

/// The tests write keys as arrays; the planner takes [`GridKey`]s.
pub type Key = [i32; 3];

pub fn gk(key: Key) -> GridKey {
    GridKey::from(key)
}

pub fn arr(key: GridKey) -> Key {
    [key.i, key.j, key.k]
}

/// The keys of a plan's path as arrays.
pub fn path_keys(plan: &planner::Plan) -> Vec<Key> {
    plan.keys.iter().map(|&k| arr(k)).collect()
}

/// The grid of side `voxel` with `dims` cubes per axis from `min`.
pub fn grid_of(voxel: f64, min: Key, dims: [usize; 3]) -> Result<VoxelGrid, SpaceError> {
    let max = [0, 1, 2].map(|a| min[a] + dims[a] as i32 - 1);
    Ok(VoxelGrid::from_keys(voxel, gk(min), gk(max))?)
}

pub fn space_from_fn(
    voxel: f64,
    min: Key,
    dims: [usize; 3],
    mut dexterity: impl FnMut(Key) -> Option<f64>,
) -> Result<GridSpace, SpaceError> {
    GridSpace::from_fn(grid_of(voxel, min, dims)?, |k| dexterity(arr(k)))
}

pub fn filled(voxel: f64, min: Key, dims: [usize; 3], value: f64) -> Result<GridSpace, SpaceError> {
    GridSpace::filled(grid_of(voxel, min, dims)?, value)
}

/// [`planner::plan`] between two array keys.
pub fn search(
    space: &(impl DexteritySpace + ?Sized),
    start: Key,
    goal: Key,
    options: &SearchOptions,
) -> Result<SearchResult, PlanError> {
    planner::plan(space, gk(start), gk(goal), options)
}

/// The key box `(min, max)` of a grid space.
pub fn bounds(space: &GridSpace) -> (Key, Key) {
    (arr(space.grid().min_key()), arr(space.grid().max_key()))
}

pub fn paper_a(lambda: f64, k: f64) -> CostModel {
    CostModel::PaperA { lambda, k }
}

pub fn paper_b(lambda: f64, k: f64) -> CostModel {
    CostModel::PaperB { lambda, k }
}

pub fn greedy(cost: CostModel) -> SearchOptions {
    SearchOptions {
        search: SearchKind::Greedy,
        ..SearchOptions::with_cost(cost)
    }
}

// ---------------------------------------------------------------------------------------
// Independent reference: Q from the formulas of docs/conventions.md §6, and an O(n²) array Dijkstra.

/// Q (m) of entering a cube, or None if it cannot be entered; written from docs/conventions.md §6.
pub fn reference_q(model: &CostModel, d: Option<f64>, allowed: bool, voxel: f64) -> Option<f64> {
    let d = d?;
    if !allowed {
        return None;
    }
    match *model {
        CostModel::Plain => Some(0.0),
        CostModel::PaperA { lambda, k } => (d >= k).then(|| lambda * voxel / d),
        CostModel::PaperB { lambda, k } => {
            if d >= k {
                Some(lambda * voxel)
            } else if d > 0.0 {
                Some(lambda * voxel / d)
            } else {
                None
            }
        }
    }
}

/// Q (m) of entering a cube as the goal: start and goal are exempt from the dexterity
/// rule, and a goal it would block costs Q at the threshold (λ·l/k in reading A, λ·l in B).
pub fn reference_goal_q(model: &CostModel, d: Option<f64>, allowed: bool, voxel: f64) -> Option<f64> {
    d?;
    if !allowed {
        return None;
    }
    reference_q(model, d, allowed, voxel).or(match *model {
        CostModel::Plain => None,
        CostModel::PaperA { lambda, k } => Some(lambda * voxel / k),
        CostModel::PaperB { lambda, .. } => Some(lambda * voxel),
    })
}

pub struct RefGrid {
    pub voxel: f64,
    pub min: Key,
    pub dims: [usize; 3],
    pub q: Vec<Option<f64>>,
    /// Q of entering each cube as the goal; `Some` exactly for usable endpoints.
    pub goal_q: Vec<Option<f64>>,
}

impl RefGrid {
    pub fn new(grid: &GridSpace, model: &CostModel) -> Self {
        let (min, max) = bounds(grid);
        let dims = [0, 1, 2].map(|a| (max[a] - min[a] + 1) as usize);
        let (mut q, mut goal_q) = (Vec::new(), Vec::new());
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    let key = [min[0] + i as i32, min[1] + j as i32, min[2] + k as i32];
                    let voxel = grid.grid().voxel();
                    q.push(reference_q(model, grid.get(gk(key)), grid.allowed(gk(key)), voxel));
                    goal_q.push(reference_goal_q(model, grid.get(gk(key)), grid.allowed(gk(key)), voxel));
                }
            }
        }
        Self {
            voxel: grid.grid().voxel(),
            min,
            dims,
            q,
            goal_q,
        }
    }

    #[expect(clippy::needless_range_loop, reason = "axis a indexes key, min and dims alike")]
    pub fn index(&self, key: Key) -> Option<usize> {
        let mut index = 0;
        for a in 0..3 {
            let l = key[a] - self.min[a];
            if l < 0 || l as usize >= self.dims[a] {
                return None;
            }
            index = index * self.dims[a] + l as usize;
        }
        Some(index)
    }

    pub fn key(&self, index: usize) -> Key {
        let [_, ny, nz] = self.dims;
        [
            self.min[0] + (index / (ny * nz)) as i32,
            self.min[1] + ((index / nz) % ny) as i32,
            self.min[2] + (index % nz) as i32,
        ]
    }

    /// Least `Σ (|step| + Q(entered))` from start to goal, None if unreachable.
    pub fn dijkstra(&self, start: Key, goal: Key) -> Option<f64> {
        let n = self.q.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[self.index(start)?] = 0.0;
        let goal_index = self.index(goal)?;
        loop {
            let mut best = None;
            for i in 0..n {
                if !done[i] && dist[i].is_finite() && best.is_none_or(|b: usize| dist[i] < dist[b]) {
                    best = Some(i);
                }
            }
            let u = best?;
            if self.key(u) == goal {
                return Some(dist[u]);
            }
            done[u] = true;
            let ku = self.key(u);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if (dx, dy, dz) == (0, 0, 0) {
                            continue;
                        }
                        let Some(v) = self.index([ku[0] + dx, ku[1] + dy, ku[2] + dz]) else {
                            continue;
                        };
                        let entered = if v == goal_index { self.goal_q[v] } else { self.q[v] };
                        let Some(q) = entered else { continue };
                        let step = self.voxel * ((dx * dx + dy * dy + dz * dz) as f64).sqrt();
                        if dist[u] + step + q < dist[v] {
                            dist[v] = dist[u] + step + q;
                        }
                    }
                }
            }
        }
    }

    /// Checks a plan's path independently and returns its cost and length.
    pub fn check_path(&self, plan: &planner::Plan, start: Key, goal: Key) -> (f64, f64) {
        let keys = path_keys(plan);
        assert_eq!(keys.first(), Some(&start));
        assert_eq!(keys.last(), Some(&goal));
        assert_eq!(plan.points.len(), keys.len());
        assert_eq!(plan.dexterity.len(), keys.len());
        let (mut cost, mut length) = (0.0, 0.0);
        for (n, key) in keys.iter().enumerate() {
            let index = self.index(*key).expect("path key inside the grid");
            let endpoint = n == 0 || n + 1 == keys.len();
            let q = if endpoint { self.goal_q[index] } else { self.q[index] };
            assert!(q.is_some(), "path enters blocked cube {key:?}");
            for (p, k) in plan.points[n].iter().zip(key) {
                assert!((p - *k as f64 * self.voxel).abs() < 1e-12);
            }
            if n > 0 {
                let prev = keys[n - 1];
                let d: Vec<i32> = (0..3).map(|a| key[a] - prev[a]).collect();
                assert!(
                    d.iter().all(|v| v.abs() <= 1) && d.iter().any(|&v| v != 0),
                    "{prev:?} -> {key:?}"
                );
                let step = self.voxel * (d.iter().map(|v| v * v).sum::<i32>() as f64).sqrt();
                length += step;
                cost = cost + step + q.unwrap();
            }
        }
        (cost, length)
    }
}

pub fn random_grid(rng: &mut Xoshiro256PlusPlus, dims: [usize; 3], voxel: f64, hole: f64) -> GridSpace {
    let min = [
        rng.random_range(-3..=3),
        rng.random_range(-3..=3),
        rng.random_range(-3..=3),
    ];
    let mut grid = space_from_fn(voxel, min, dims, |_| {
        let u: f64 = rng.random();
        if u < hole {
            None
        } else if u < hole + 0.05 {
            Some(0.0)
        } else {
            Some(rng.random())
        }
    })
    .unwrap();
    let (lo, hi) = bounds(&grid);
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            for k in lo[2]..=hi[2] {
                if rng.random::<f64>() < 0.05 {
                    grid.set_allowed(gk([i, j, k]), false).unwrap();
                }
            }
        }
    }
    grid
}

/// A random key of the grid, traversable under the reference's model four times in five
/// (when there is one), so both successful searches and endpoint errors occur.
pub fn random_key(rng: &mut Xoshiro256PlusPlus, reference: &RefGrid) -> Key {
    let open: Vec<usize> = (0..reference.q.len()).filter(|&i| reference.q[i].is_some()).collect();
    if !open.is_empty() && rng.random::<f64>() < 0.8 {
        reference.key(open[rng.random_range(0..open.len())])
    } else {
        reference.key(rng.random_range(0..reference.q.len()))
    }
}

/// A 5 × 9 × 5 box of D = 1 with a 3 × 3 patch of D = 0.1 across the straight line
/// from (0, 0, 0) to (0, 8, 0) at y = 4.
pub fn slab_grid() -> GridSpace {
    space_from_fn(1.0, [-2, 0, -2], [5, 9, 5], |[x, y, z]| {
        Some(if y == 4 && x.abs() <= 1 && z.abs() <= 1 {
            0.1
        } else {
            1.0
        })
    })
    .unwrap()
}
