//! The largest threshold `k` that still connects a start and a goal: a widest-path
//! (maximin bottleneck) search, and the `auto` threshold derived from it.

use super::PlanError;
use super::cost::{CostModel, DEFAULT_K};
use super::endpoint::{Endpoint, check_endpoint_key};
use super::lattice::{OrdCost, check_space, cube_status};
use super::space::DexteritySpace;
use crate::grid::GridKey;
use std::collections::BinaryHeap;

/// Largest `k` the `auto` threshold uses: the paper's [`DEFAULT_K`]. Below it the map
/// decides ([`auto_k`]).
pub const AUTO_K_CAP: f64 = DEFAULT_K;

/// The widest-path bottleneck between cubes `start` and `goal`: over every 26-connected
/// path through workspace cubes the space allows, the largest value of the smallest
/// dexterity `D` among the cubes **between** start and goal (both exempt, as in the
/// planner). A path exists under reading A with threshold `k` exactly when `k` ≤ this
/// value, so it is the largest `k` that still connects them.
///
/// `Ok(Some(1.0))` when no cube lies between (start equal or adjacent to goal: any `k`
/// works); `Ok(Some(0.0))` when every path crosses a cube of `D = 0` (no `k > 0` works);
/// `Ok(None)` when no path exists at all. Fails like [`super::plan`] when an endpoint is
/// not usable or the space is invalid.
///
/// A Dijkstra that maximises the bottleneck instead of minimising a sum: a max-heap on
/// the bottleneck so far; each cube is settled once, at its widest value. O(n log n).
/// An undecided cube of a lazy space ([`DexteritySpace::dexterity_bound`]) enters at its
/// bound and is decided when it leaves the heap, so only the cubes settled get decided.
pub fn widest_k<S: DexteritySpace + ?Sized>(
    space: &S,
    start: GridKey,
    goal: GridKey,
) -> Result<Option<f64>, PlanError> {
    let cost = CostModel::Plain;
    check_space(space, &cost)?;
    check_endpoint_key(space, Endpoint::Start, start, &cost)?;
    check_endpoint_key(space, Endpoint::Goal, goal, &cost)?;
    let (Some(start), Some(goal)) = (space.cube_index(start), space.cube_index(goal)) else {
        return Ok(None);
    };
    let voxel = space.voxel();
    let n = space.cube_count();
    let mut best = vec![f64::NEG_INFINITY; n];
    let mut settled = vec![false; n];
    // Entered at the bound of an undecided cube of a lazy space: decided when popped.
    let mut pending = vec![false; n];
    let mut open = BinaryHeap::new();
    // The empty minimum: no cube between yet. D ≤ 1, so 1 is the neutral value.
    best[start] = 1.0;
    open.push((OrdCost(1.0), std::cmp::Reverse(start)));
    while let Some((OrdCost(width), std::cmp::Reverse(here))) = open.pop() {
        // An entry below the cube's best is stale (a wider one came, or a decided D narrowed it).
        if settled[here] || width != best[here] {
            continue;
        }
        if std::mem::replace(&mut pending[here], false) {
            let Ok((d, _)) = cube_status(space, &cost, here)? else {
                settled[here] = true;
                continue;
            };
            if d < width {
                best[here] = d;
                open.push((OrdCost(d), std::cmp::Reverse(here)));
                continue;
            }
        }
        settled[here] = true;
        if here == goal {
            return Ok(Some(width));
        }
        for (next, _) in voxel.neighbours26(space.cube_key(here)) {
            let Some(m) = space.cube_index(next) else { continue };
            if settled[m] {
                continue;
            }
            // An undecided cube enters at its bound (D ≤ bound); the goal is decided at once.
            let (d, lazy) = match space.dexterity_bound(m).filter(|_| m != goal) {
                Some(bound) => (bound, true),
                None => match cube_status(space, &cost, m)? {
                    // Plain admits every workspace cube the space allows, whatever its D.
                    Ok((d, _)) => (d, false),
                    Err(_) => continue,
                },
            };
            // The goal is exempt: entering it does not narrow the path.
            let w = if m == goal { width } else { width.min(d) };
            if w > best[m] {
                best[m] = w;
                pending[m] = lazy;
                open.push((OrdCost(w), std::cmp::Reverse(m)));
            }
        }
    }
    Ok(None)
}

/// The `auto` threshold for a plan from `start` to `goal`: the paper's `k` =
/// [`AUTO_K_CAP`] when it connects them, otherwise the widest-path `k` ([`widest_k`]),
/// so reading A finds a path whenever one exists through cubes of `D > 0`. `Ok(None)`
/// when there is no such path (no `k > 0` connects them).
pub fn auto_k<S: DexteritySpace + ?Sized>(space: &S, start: GridKey, goal: GridKey) -> Result<Option<f64>, PlanError> {
    Ok(widest_k(space, start, goal)?
        .map(|w| w.min(AUTO_K_CAP))
        .filter(|&k| k > 0.0))
}
