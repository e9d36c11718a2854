//! Path planning over a dexterity space (docs/conventions.md §6, paper §3.2).
//!
//! The space is a set of cubes of the crate's lattice ([`crate::grid`]: side `l` (m),
//! centres `key · l`), each with a dexterity `D ∈ [0, 1]` ([`DexteritySpace`]), indexed
//! so that a search's memory follows the number of cubes, not their bounding box. Moves
//! are 26-connected ([`crate::grid::NEIGHBOUR_OFFSETS`]), of length `l · {1, √2, √3}`;
//! diagonal moves may cut past the corners of cubes they do not enter.
//! The heuristic is the Euclidean distance (m) to the goal's centre.
//!
//! - [`CostModel`] says what entering a cube of dexterity `D` costs besides the step:
//!   `Plain` (nothing, plain A*), `PaperA` / `PaperB` (the two readings of Eq. 7).
//! - [`SearchOptions`] picks the search: by default a true A* whose step cost into cube
//!   `m` is `|step| + Q(D(m))`, which is optimal for that cost; or the paper's literal
//!   variants (Q in the priority only, [`QIn::Priority`]; a greedy walk, [`SearchKind::Greedy`]).
//! - [`plan`] returns a [`SearchResult`]: a [`Plan`], "unreachable", or (greedy walk) where
//!   it got stuck. Start and goal are exempt from the dexterity rule. Errors are for bad
//!   input and unusable endpoints; [`snap_point`] turns a world point into its cube and
//!   says why it cannot be used (with the nearest usable cube) if so; [`snap_endpoint`]
//!   moves it there instead.
//! - [`widest_k`] is the largest threshold that still connects start and goal (a
//!   widest-path search); [`auto_k`] the `auto` threshold derived from it.
//! - [`compare`] gives the paper's plain-versus-improved numbers.
//!
//! Costs are totally ordered floats (NaN cannot arise: dexterities are checked to lie in
//! `[0, 1]` and penalties to be finite). Ties in the open list go to the smaller `f`,
//! then the smaller `h`, then the smaller key in lexicographic order, so the same input
//! always gives the same path.
//!
//! ```
//! use dexspace::grid::{GridKey, VoxelGrid};
//! use dexspace::planner::{self, GridSpace, SearchOptions};
//! // 1 m cubes, every one fully dexterous: the plain path for displacement (0, 9, 4) is
//! // 4 diagonal moves in the y-z plane and 5 straight ones, 5 + 4√2 m.
//! let grid = VoxelGrid::from_keys(1.0, GridKey::new(-1, -1, -1), GridKey::new(1, 10, 5)).unwrap();
//! let space = GridSpace::filled(grid, 1.0).unwrap();
//! let (start, goal) = (GridKey::new(0, 0, 0), GridKey::new(0, 9, 4));
//! let result = planner::plan(&space, start, goal, &SearchOptions::plain()).unwrap();
//! let plan = result.plan().unwrap();
//! assert!((plan.length - (5.0 + 4.0 * 2f64.sqrt())).abs() < 1e-12);
//! assert_eq!(plan.node_count(), 10);
//! ```

mod astar;
mod attitude;
mod between;
mod cost;
mod endpoint;
mod greedy;
mod lattice;
mod map;
mod metrics;
mod obstacles;
mod request;
mod space;
mod widest;

pub use attitude::AttitudeConstrained;
pub use between::{NoPlan, Planned, Snapping, k_text, plan_between, point_text};
pub use cost::{Blocked, CostError, CostKind, CostModel, DEFAULT_K, DEFAULT_LAMBDA, MAX_LAMBDA};
pub use endpoint::{
    Endpoint, EndpointError, Location, Nearest, Snapped, nearest_traversable, nearest_usable, snap_endpoint, snap_point,
};
pub use metrics::{Comparison, PathSample, PlanMetrics, compare, percent_change};
pub use obstacles::ObstacleBlocked;
pub use request::{PlanRequest, PlanRequestError, Threshold};
pub(crate) use space::every_cube_of_grid;
pub use space::{DexteritySpace, GridSpace, SpaceError};
pub use widest::{AUTO_K_CAP, auto_k, widest_k};

use crate::grid::GridKey;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Where the dexterity penalty `Q` enters the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QIn {
    /// Entering cube `m` costs `|step| + Q(D(m))`, accumulated in `g`: A* then finds the
    /// path of least total cost (the default).
    #[default]
    Cost,
    /// The paper's literal Eq. 6: `g` sums step lengths only and the open list is ordered
    /// by `f = g + h + Q(D(n))`. Not optimal for any fixed cost; for reproducing the paper.
    Priority,
}

/// Which search runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SearchKind {
    /// A* with an open list and a closed list (the default).
    #[default]
    AStar,
    /// The paper's STEP 1–3 literally: from the current cube, step to the unvisited
    /// neighbour with the smallest `f = g + h + Q`. May get stuck; [`QIn`] makes no
    /// difference to it (every neighbour shares the same `g` so far).
    Greedy,
}

crate::names::named_enum!(QIn, "place of Q", {
    QIn::Cost => "cost",
    QIn::Priority => "priority",
});

crate::names::named_enum!(SearchKind, "search", {
    SearchKind::AStar => "astar",
    SearchKind::Greedy => "greedy",
});

/// How to search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchOptions {
    /// Dexterity penalty model.
    pub cost: CostModel,
    /// Where the penalty enters the search.
    pub q_in: QIn,
    /// A* or the greedy walk.
    pub search: SearchKind,
    /// Greedy walk only: give up after this many steps (`None`: no limit beyond the
    /// number of cubes, which a walk that never revisits cannot exceed).
    pub greedy_step_limit: Option<usize>,
}

impl Default for SearchOptions {
    /// The improved planner: optimal A* with the default improved cost model
    /// ([`CostModel::improved`]).
    fn default() -> Self {
        Self {
            cost: CostModel::improved(),
            q_in: QIn::Cost,
            search: SearchKind::AStar,
            greedy_step_limit: None,
        }
    }
}

impl SearchOptions {
    /// Plain A* (shortest path, dexterity ignored).
    pub fn plain() -> Self {
        Self {
            cost: CostModel::Plain,
            ..Self::default()
        }
    }

    /// Optimal A* with the given cost model.
    pub fn with_cost(cost: CostModel) -> Self {
        Self {
            cost,
            ..Self::default()
        }
    }
}

/// A path from start to goal through cube centres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Cube keys, start first, goal last; consecutive keys are lattice neighbours.
    pub keys: Vec<GridKey>,
    /// Cube centres (m).
    pub points: Vec<[f64; 3]>,
    /// Dexterity of each cube.
    pub dexterity: Vec<f64>,
    /// Length (m): sum of the step lengths.
    pub length: f64,
    /// Cost (m) under the search's cost model, `Σ (|step| + Q(D(entered cube)))` over the
    /// steps (the start cube is not entered). Equal to `length` for [`CostModel::Plain`];
    /// the optimum for the default A*; the same measure, not minimised, for the literal
    /// variants.
    pub cost: f64,
    /// Nodes the search expanded: closed by A*, walked from by the greedy walk.
    pub expanded: usize,
}

/// Why the greedy walk stopped before the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum StuckReason {
    /// Every neighbour of the last cube is visited already or cannot be entered.
    DeadEnd,
    /// The walk reached [`SearchOptions::greedy_step_limit`].
    StepLimit {
        /// The limit (steps).
        limit: usize,
    },
}

/// What a search found. "No path" and "stuck" are results, not errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "kebab-case")]
pub enum SearchResult {
    /// A path from start to goal.
    Found(Plan),
    /// A* exhausted every cube reachable from the start without meeting the goal.
    Unreachable {
        /// Nodes expanded before giving up.
        expanded: usize,
    },
    /// The greedy walk stopped short of the goal.
    Stuck {
        /// The walk so far; its last key is where it got stuck.
        walked: Plan,
        /// Why it stopped.
        reason: StuckReason,
    },
}

impl SearchResult {
    /// The plan, if the goal was reached.
    pub fn plan(&self) -> Option<&Plan> {
        match self {
            SearchResult::Found(plan) => Some(plan),
            _ => None,
        }
    }

    /// The plan, if the goal was reached.
    pub fn into_plan(self) -> Option<Plan> {
        match self {
            SearchResult::Found(plan) => Some(plan),
            _ => None,
        }
    }

    /// Nodes the search expanded.
    pub fn expanded(&self) -> usize {
        match self {
            SearchResult::Found(plan) => plan.expanded,
            SearchResult::Unreachable { expanded } => *expanded,
            SearchResult::Stuck { walked, .. } => walked.expanded,
        }
    }
}

/// Bad input to the planner.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The cost model's parameters are out of range.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// The space indexes more cubes than a search can number.
    #[error("dexterity space indexes {cubes} cubes, more than the planner's limit of {limit}")]
    SpaceTooLarge {
        /// Cubes indexed.
        cubes: usize,
        /// The limit.
        limit: usize,
    },
    /// The space returned a dexterity outside `[0, 1]` (or NaN).
    #[error("dexterity space returned dexterity {value} for cube {key}; it must lie in [0, 1]")]
    InvalidDexterity {
        /// The cube.
        key: GridKey,
        /// The value returned.
        value: f64,
    },
    /// The space answered differently for the same cube during one search.
    #[error("dexterity space changed its answer for cube {key} during the search: it now {blocked}")]
    InconsistentSpace {
        /// The cube.
        key: GridKey,
        /// What it answered the second time.
        blocked: Blocked,
    },
    /// The start or the goal cannot be used.
    #[error("{role} {error}")]
    Endpoint {
        /// Start or goal.
        role: Endpoint,
        /// What is wrong with it (boxed: it is much larger than the other variants).
        error: Box<EndpointError>,
    },
}

impl PlanError {
    /// The endpoint and its problem, if this error is about the start or the goal.
    pub fn endpoint(&self) -> Option<(Endpoint, &EndpointError)> {
        match self {
            PlanError::Endpoint { role, error } => Some((*role, error)),
            _ => None,
        }
    }
}

/// Plans from cube `start` to cube `goal` over `space`.
///
/// The start and the goal are exempt from the dexterity rule: the threshold `k` (and, in
/// reading B, `D = 0`) forbids only the cubes in between; entering the goal costs
/// [`CostModel::endpoint_penalty`]. Fails (with the nearest usable cube and its
/// distance) when an endpoint is not a workspace cube of the space or is not allowed, and
/// on invalid cost parameters or an invalid space. `start == goal` gives a one-cube plan of length 0.
///
/// Deterministic: the same input gives the same path. Memory is O(number of cubes the
/// space indexes), whatever their bounding box.
pub fn plan<S: DexteritySpace + ?Sized>(
    space: &S,
    start: GridKey,
    goal: GridKey,
    options: &SearchOptions,
) -> Result<SearchResult, PlanError> {
    endpoint::check_endpoint_key(space, Endpoint::Start, start, &options.cost)?;
    endpoint::check_endpoint_key(space, Endpoint::Goal, goal, &options.cost)?;
    let mut lattice = lattice::Lattice::new(space, &options.cost)?;
    // Both keys were just checked to be traversable cubes of the space.
    let (Some(start), Some(goal)) = (space.cube_index(start), space.cube_index(goal)) else {
        return Err(PlanError::InconsistentSpace {
            key: start,
            blocked: Blocked::NotInWorkspace,
        });
    };
    lattice.set_goal(goal);
    match options.search {
        SearchKind::AStar => astar::search(&mut lattice, start, goal, options.q_in),
        SearchKind::Greedy => greedy::walk(&mut lattice, start, goal, options.greedy_step_limit),
    }
}

/// Plans between two world points (m): each is snapped to its cube with [`snap_point`].
pub fn plan_points<S: DexteritySpace + ?Sized>(
    space: &S,
    start: [f64; 3],
    goal: [f64; 3],
    options: &SearchOptions,
) -> Result<SearchResult, PlanError> {
    let start = snap_point(space, Endpoint::Start, start, &options.cost)?;
    let goal = snap_point(space, Endpoint::Goal, goal, &options.cost)?;
    plan(space, start, goal, options)
}
