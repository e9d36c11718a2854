//! The searches' view of a space: its cubes by index, the 26 moves of [`crate::grid`]
//! and a penalty cache, all sized by the space's cube count.

use super::cost::{Blocked, CostModel};
use super::space::DexteritySpace;
use super::{Plan, PlanError};
use crate::grid::{GridKey, VoxelSize};
use std::cmp::Ordering;

/// Most cubes a search indexes: parent links are `u32`, with `u32::MAX` meaning "none".
pub(crate) const MAX_INDEXED_CUBES: usize = u32::MAX as usize;

/// Penalty cache sentinel: not yet asked.
const UNKNOWN: f64 = f64::NEG_INFINITY;
/// Penalty cache sentinel: cannot be entered.
const BLOCKED: f64 = f64::INFINITY;

/// A non-NaN cost (m) with a total order, for the open list.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OrdCost(pub f64);

impl PartialEq for OrdCost {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for OrdCost {}
impl PartialOrd for OrdCost {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdCost {
    fn cmp(&self, other: &Self) -> Ordering {
        debug_assert!(!self.0.is_nan() && !other.0.is_nan());
        self.0.total_cmp(&other.0)
    }
}

/// A space with its cost model and a penalty cache, one entry per indexed cube.
pub(crate) struct Lattice<'a, S: ?Sized> {
    pub space: &'a S,
    pub cost: CostModel,
    pub voxel: VoxelSize,
    /// Indexed cubes of the space.
    pub len: usize,
    penalty: Vec<f64>,
    /// The goal's index: exempt from the dexterity rule ([`CostModel::endpoint_penalty`]).
    goal: Option<usize>,
}

/// Validates the cost model and the space's cube count.
pub(crate) fn check_space<S: DexteritySpace + ?Sized>(space: &S, cost: &CostModel) -> Result<(), PlanError> {
    cost.validate()?;
    let cubes = space.cube_count();
    if cubes > MAX_INDEXED_CUBES {
        return Err(PlanError::SpaceTooLarge {
            cubes,
            limit: MAX_INDEXED_CUBES,
        });
    }
    Ok(())
}

/// Dexterity and penalty (m) of entering indexed cube `n` under `cost`, or why it is
/// blocked. Errors on a dexterity outside `[0, 1]` (including NaN), so no NaN reaches a cost.
pub(crate) fn cube_status<S: DexteritySpace + ?Sized>(
    space: &S,
    cost: &CostModel,
    n: usize,
) -> Result<Result<(f64, f64), Blocked>, PlanError> {
    let Some(d) = space.cube_dexterity(n) else {
        return Ok(Err(Blocked::NotInWorkspace));
    };
    if !(0.0..=1.0).contains(&d) {
        return Err(PlanError::InvalidDexterity {
            key: space.cube_key(n),
            value: d,
        });
    }
    if !space.cube_allowed(n) {
        return Ok(Err(Blocked::NotAllowed));
    }
    Ok(cost.penalty(d, space.voxel().get()).map(|q| (d, q)))
}

/// Like [`cube_status`] for a start or goal cube: exempt from the dexterity rule, so only
/// "not in the workspace" and "not allowed" block it; the penalty is
/// [`CostModel::endpoint_penalty`].
pub(crate) fn endpoint_status<S: DexteritySpace + ?Sized>(
    space: &S,
    cost: &CostModel,
    n: usize,
) -> Result<Result<(f64, f64), Blocked>, PlanError> {
    Ok(match cube_status(space, cost, n)? {
        Err(blocked) if blocked.by_dexterity() => {
            // cube_status only reports dexterity reasons for a workspace cube with a valid D.
            let d = space.cube_dexterity(n).unwrap_or(0.0);
            cost.endpoint_penalty(d, space.voxel().get()).map(|q| (d, q))
        }
        other => other,
    })
}

/// The smallest and largest key component-wise over the space's indexed cubes, `None`
/// for a space without cubes. Scans every cube: for error reports.
pub(crate) fn key_bounds<S: DexteritySpace + ?Sized>(space: &S) -> Option<(GridKey, GridKey)> {
    let mut keys = (0..space.cube_count()).map(|n| space.cube_key(n));
    let first = keys.next()?;
    Some(keys.fold((first, first), |(lo, hi), k| {
        (
            GridKey::new(lo.i.min(k.i), lo.j.min(k.j), lo.k.min(k.k)),
            GridKey::new(hi.i.max(k.i), hi.j.max(k.j), hi.k.max(k.k)),
        )
    }))
}

impl<'a, S: DexteritySpace + ?Sized> Lattice<'a, S> {
    pub fn new(space: &'a S, cost: &CostModel) -> Result<Self, PlanError> {
        check_space(space, cost)?;
        let len = space.cube_count();
        Ok(Self {
            space,
            cost: *cost,
            voxel: space.voxel(),
            len,
            penalty: vec![UNKNOWN; len],
            goal: None,
        })
    }

    /// Marks indexed cube `goal` as the goal: entering it follows the endpoint rule.
    pub fn set_goal(&mut self, goal: usize) {
        self.goal = Some(goal);
        self.penalty[goal] = UNKNOWN;
    }

    /// The key of indexed cube `n`.
    #[inline]
    pub fn key(&self, n: usize) -> GridKey {
        self.space.cube_key(n)
    }

    /// The indexed neighbours of cube `key` with the step length (m), in
    /// [`crate::grid::NEIGHBOUR_OFFSETS`] order.
    #[inline]
    pub fn neighbours(&self, key: GridKey) -> impl Iterator<Item = (usize, GridKey, f64)> + '_ {
        self.voxel
            .neighbours26(key)
            .filter_map(|(next, length)| self.space.cube_index(next).map(|n| (n, next, length)))
    }

    /// Euclidean distance (m) between two cube centres.
    #[inline]
    pub fn distance(&self, a: GridKey, b: GridKey) -> f64 {
        self.voxel.distance(a, b)
    }

    /// Cached penalty (m) of entering indexed cube `n`, `None` if it cannot be entered.
    #[inline]
    pub fn penalty(&mut self, n: usize) -> Result<Option<f64>, PlanError> {
        let mut q = self.penalty[n];
        if q == UNKNOWN {
            let status = if self.goal == Some(n) {
                endpoint_status(self.space, &self.cost, n)?
            } else {
                cube_status(self.space, &self.cost, n)?
            };
            q = match status {
                Ok((_, q)) => q,
                Err(_) => BLOCKED,
            };
            self.penalty[n] = q;
        }
        Ok(if q == BLOCKED { None } else { Some(q) })
    }

    /// The penalty (m) A* may enter indexed cube `n` at now: the exact one
    /// ([`Lattice::penalty`], `exact` true), or for an undecided cube of a lazy space
    /// the penalty of its dexterity bound, a lower bound of the exact one (penalties do
    /// not increase with D); `None` when the cube cannot be entered.
    pub fn optimistic(&mut self, n: usize) -> Result<Option<(f64, bool)>, PlanError> {
        let bound = match self.space.dexterity_bound(n) {
            Some(b) if self.penalty[n] == UNKNOWN && self.goal != Some(n) => b,
            _ => return Ok(self.penalty(n)?.map(|q| (q, true))),
        };
        if !(0.0..=1.0).contains(&bound) {
            return Err(PlanError::InvalidDexterity {
                key: self.space.cube_key(n),
                value: bound,
            });
        }
        match self.cost.penalty(bound, self.voxel.get()) {
            Ok(q) => Ok(Some((q, false))),
            // Even the bound is blocked, so the cube is.
            Err(_) => {
                self.penalty[n] = BLOCKED;
                Ok(None)
            }
        }
    }

    /// Builds the plan through indexed cubes `path` (consecutive cubes are neighbours).
    /// Cost sums `|step| + Q(entered cube)` in path order, as the A* accumulates it.
    pub fn build_plan(&mut self, path: &[usize], expanded: usize) -> Result<Plan, PlanError> {
        let mut keys = Vec::with_capacity(path.len());
        let mut points = Vec::with_capacity(path.len());
        let mut dexterity = Vec::with_capacity(path.len());
        let (mut length, mut cost) = (0.0, 0.0);
        for (i, &n) in path.iter().enumerate() {
            let key = self.key(n);
            // Searches only step into traversable cubes, so a blocked one means the space
            // answered differently for the same cube.
            // Start and goal follow the endpoint rule, the cubes between the cost model.
            let status = if i == 0 || i + 1 == path.len() {
                endpoint_status(self.space, &self.cost, n)?
            } else {
                cube_status(self.space, &self.cost, n)?
            };
            let d = match status {
                Ok((d, _)) => d,
                Err(blocked) => return Err(PlanError::InconsistentSpace { key, blocked }),
            };
            if i > 0 {
                let step = self.distance(self.key(path[i - 1]), key);
                let q = self.penalty(n)?.unwrap_or(f64::INFINITY);
                length += step;
                cost = cost + step + q;
            }
            keys.push(key);
            let centre = self.voxel.centre(key);
            points.push([centre.x, centre.y, centre.z]);
            dexterity.push(d);
        }
        Ok(Plan {
            keys,
            points,
            dexterity,
            length,
            cost,
            expanded,
        })
    }
}
