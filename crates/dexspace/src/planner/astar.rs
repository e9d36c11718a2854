//! A* over the 26-connected cube lattice, with the dexterity penalty either accumulated in
//! the path cost (optimal, the default) or added to the priority only (the paper's text).

use super::lattice::{Lattice, OrdCost};
use super::space::DexteritySpace;
use super::{PlanError, QIn, SearchResult};
use crate::grid::{GridKey, NEIGHBOUR_OFFSETS};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

const NO_PARENT: u32 = u32::MAX;

/// An open-list entry. Popped in order of smallest `f`, then smallest `h` (closer to the
/// goal), then smallest key in lexicographic order.
#[derive(PartialEq, Eq)]
struct Open {
    f: OrdCost,
    h: OrdCost,
    key: GridKey,
    index: u32,
    /// The node's push count when pushed: an entry of an older push is stale.
    version: u32,
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        other
            .f
            .cmp(&self.f)
            .then_with(|| other.h.cmp(&self.h))
            .then_with(|| other.key.cmp(&self.key))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A* from `start` to `goal` (both traversable). With [`QIn::Cost`], entering cube `m`
/// costs `|step| + Q(D(m))` and `g` accumulates it; the Euclidean heuristic never exceeds
/// the remaining cost (Q ≥ 0) and is consistent, so the first time the goal leaves the
/// open list its `g` is optimal. With [`QIn::Priority`], `g` sums step lengths only and
/// the priority is `g + h + Q(D(n))`; nodes are closed once and never reopened.
pub(crate) fn search<S: DexteritySpace + ?Sized>(
    lattice: &mut Lattice<'_, S>,
    start: usize,
    goal: usize,
    q_in: QIn,
) -> Result<SearchResult, PlanError> {
    let n = lattice.len;
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![NO_PARENT; n];
    let mut closed = vec![false; n];
    let mut version = vec![0u32; n];
    // The bound's penalty a node was entered at while undecided (NaN: exact).
    let mut pending = vec![f64::NAN; n];
    let mut open = BinaryHeap::new();
    let mut neighbours = Vec::with_capacity(NEIGHBOUR_OFFSETS.len());

    let (start_key, goal_key) = (lattice.key(start), lattice.key(goal));
    g[start] = 0.0;
    let h0 = lattice.distance(start_key, goal_key);
    open.push(Open {
        f: OrdCost(h0),
        h: OrdCost(h0),
        key: start_key,
        index: start as u32,
        version: 0,
    });

    let mut expanded = 0usize;
    while let Some(entry) = open.pop() {
        let (index, here) = (entry.index as usize, entry.key);
        if closed[index] || entry.version != version[index] {
            continue;
        }
        if !pending[index].is_nan() {
            // Entered at its bound's penalty: decide it now, and if it costs more,
            // queue it again at its true cost (the same for every parent).
            let q_bound = std::mem::replace(&mut pending[index], f64::NAN);
            let Some(q) = lattice.penalty(index)? else {
                closed[index] = true;
                continue;
            };
            if q > q_bound {
                if q_in == QIn::Cost {
                    g[index] += q - q_bound;
                }
                version[index] += 1;
                open.push(Open {
                    f: OrdCost(entry.f.0 + (q - q_bound)),
                    h: entry.h,
                    key: here,
                    index: index as u32,
                    version: version[index],
                });
                continue;
            }
        }
        closed[index] = true;
        expanded += 1;
        if index == goal {
            let mut path = Vec::new();
            let mut at = index;
            loop {
                path.push(at);
                if at == start {
                    break;
                }
                at = parent[at] as usize;
            }
            path.reverse();
            return Ok(SearchResult::Found(lattice.build_plan(&path, expanded)?));
        }
        let g_here = g[index];
        neighbours.clear();
        neighbours.extend(lattice.neighbours(here));
        for &(next_index, next, length) in &neighbours {
            if closed[next_index] {
                continue;
            }
            let Some((q, exact)) = lattice.optimistic(next_index)? else {
                continue;
            };
            let g_next = match q_in {
                QIn::Cost => g_here + length + q,
                QIn::Priority => g_here + length,
            };
            if g_next < g[next_index] {
                g[next_index] = g_next;
                parent[next_index] = index as u32;
                pending[next_index] = if exact { f64::NAN } else { q };
                version[next_index] += 1;
                let h = lattice.distance(next, goal_key);
                let f = match q_in {
                    QIn::Cost => g_next + h,
                    QIn::Priority => g_next + h + q,
                };
                open.push(Open {
                    f: OrdCost(f),
                    h: OrdCost(h),
                    key: next,
                    index: next_index as u32,
                    version: version[next_index],
                });
            }
        }
    }
    Ok(SearchResult::Unreachable { expanded })
}
