//! The paper's STEP 1–3 taken literally: a greedy walk that always steps to the neighbour
//! with the smallest `f = g + h + Q`, never looking back.

use super::lattice::{Lattice, OrdCost};
use super::space::DexteritySpace;
use super::{PlanError, SearchResult, StuckReason};
use crate::grid::{GridKey, NEIGHBOUR_OFFSETS};

/// Walks from `start` towards `goal` (both traversable). At each cube it considers every
/// traversable neighbour not yet on the walk (the paper's closed list), scores it with
/// `f = g + |step| + h + Q(D)` (`g` = length walked so far, `h` = Euclidean distance to the
/// goal) and steps to the smallest `f`, ties to the smaller `h`, then to the smaller key.
///
/// Since no cube is visited twice the walk ends after at most as many steps as there are
/// cubes: at the goal, stuck with every neighbour visited or blocked, or at `step_limit`.
pub(crate) fn walk<S: DexteritySpace + ?Sized>(
    lattice: &mut Lattice<'_, S>,
    start: usize,
    goal: usize,
    step_limit: Option<usize>,
) -> Result<SearchResult, PlanError> {
    let mut visited = vec![false; lattice.len];
    let mut path = vec![start];
    visited[start] = true;
    let goal_key = lattice.key(goal);
    let mut neighbours = Vec::with_capacity(NEIGHBOUR_OFFSETS.len());
    let mut walked = 0.0;
    let mut expanded = 0usize;
    loop {
        let here = *path.last().unwrap_or(&start);
        if here == goal {
            return Ok(SearchResult::Found(lattice.build_plan(&path, expanded)?));
        }
        if let Some(limit) = step_limit.filter(|&limit| path.len() > limit) {
            let walked = lattice.build_plan(&path, expanded)?;
            return Ok(SearchResult::Stuck {
                walked,
                reason: StuckReason::StepLimit { limit },
            });
        }
        expanded += 1;
        neighbours.clear();
        neighbours.extend(lattice.neighbours(lattice.key(here)));
        let mut best: Option<(OrdCost, OrdCost, GridKey, usize, f64)> = None;
        for &(next_index, next, length) in &neighbours {
            if visited[next_index] {
                continue;
            }
            let Some(q) = lattice.penalty(next_index)? else {
                continue;
            };
            let h = lattice.distance(next, goal_key);
            let f = walked + length + h + q;
            if best.is_none_or(|(bf, bh, bk, _, _)| (OrdCost(f), OrdCost(h), next) < (bf, bh, bk)) {
                best = Some((OrdCost(f), OrdCost(h), next, next_index, length));
            }
        }
        let Some((_, _, _, next, length)) = best else {
            let walked = lattice.build_plan(&path, expanded)?;
            return Ok(SearchResult::Stuck {
                walked,
                reason: StuckReason::DeadEnd,
            });
        };
        visited[next] = true;
        walked += length;
        path.push(next);
    }
}
