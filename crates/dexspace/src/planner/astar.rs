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
    let mut nodes = Nodes::new(lattice.len);
    let mut open = BinaryHeap::new();
    let mut neighbours = Vec::with_capacity(NEIGHBOUR_OFFSETS.len());

    let (start_key, goal_key) = (lattice.key(start), lattice.key(goal));
    nodes.g[start] = 0.0;
    let h0 = lattice.distance(start_key, goal_key);
    nodes.push(&mut open, start, start_key, h0, h0);

    let mut expanded = 0usize;
    while let Some(entry) = open.pop() {
        let (index, here) = (entry.index as usize, entry.key);
        if nodes.closed[index] || entry.version != nodes.version[index] {
            continue;
        }
        if !nodes.decided(lattice, &mut open, &entry, q_in)? {
            continue;
        }
        nodes.closed[index] = true;
        expanded += 1;
        if index == goal {
            let path = nodes.path_to(start, index);
            return Ok(SearchResult::Found(lattice.build_plan(&path, expanded)?));
        }
        let g_here = nodes.g[index];
        neighbours.clear();
        neighbours.extend(lattice.neighbours(here));
        for &(next_index, next, length) in &neighbours {
            if nodes.closed[next_index] {
                continue;
            }
            let Some((q, exact)) = lattice.optimistic(next_index)? else {
                continue;
            };
            let g_next = match q_in {
                QIn::Cost => g_here + length + q,
                QIn::Priority => g_here + length,
            };
            if g_next < nodes.g[next_index] {
                nodes.g[next_index] = g_next;
                nodes.parent[next_index] = index as u32;
                nodes.pending[next_index] = if exact { f64::NAN } else { q };
                let h = lattice.distance(next, goal_key);
                let f = match q_in {
                    QIn::Cost => g_next + h,
                    QIn::Priority => g_next + h + q,
                };
                nodes.push(&mut open, next_index, next, f, h);
            }
        }
    }
    Ok(SearchResult::Unreachable { expanded })
}

/// The search's per-node state, one entry per indexed cube.
struct Nodes {
    g: Vec<f64>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    /// Pushes of each node so far: an open-list entry of an older push is stale.
    version: Vec<u32>,
    /// The bound's penalty a node was entered at while undecided (NaN: exact).
    pending: Vec<f64>,
}

impl Nodes {
    fn new(n: usize) -> Nodes {
        Nodes {
            g: vec![f64::INFINITY; n],
            parent: vec![NO_PARENT; n],
            closed: vec![false; n],
            version: vec![0; n],
            pending: vec![f64::NAN; n],
        }
    }

    /// Queues node `index` (cube `key`) at priority `f`, heuristic `h`.
    fn push(&mut self, open: &mut BinaryHeap<Open>, index: usize, key: GridKey, f: f64, h: f64) {
        self.version[index] += 1;
        open.push(Open {
            f: OrdCost(f),
            h: OrdCost(h),
            key,
            index: index as u32,
            version: self.version[index],
        });
    }

    /// Whether the node of `entry` may be expanded now. A node entered at its bound's
    /// penalty is decided first: blocked, it is closed; dearer, it is queued again at
    /// its true cost (the same for every parent, so `g` shifts by the difference).
    fn decided<S: DexteritySpace + ?Sized>(
        &mut self,
        lattice: &mut Lattice<'_, S>,
        open: &mut BinaryHeap<Open>,
        entry: &Open,
        q_in: QIn,
    ) -> Result<bool, PlanError> {
        let index = entry.index as usize;
        if self.pending[index].is_nan() {
            return Ok(true);
        }
        let q_bound = std::mem::replace(&mut self.pending[index], f64::NAN);
        let Some(q) = lattice.penalty(index)? else {
            self.closed[index] = true;
            return Ok(false);
        };
        if q <= q_bound {
            return Ok(true);
        }
        if q_in == QIn::Cost {
            self.g[index] += q - q_bound;
        }
        self.push(open, index, entry.key, entry.f.0 + (q - q_bound), entry.h.0);
        Ok(false)
    }

    /// The nodes from `start` to `end` along the parent links.
    fn path_to(&self, start: usize, end: usize) -> Vec<usize> {
        let mut path = vec![end];
        let mut at = end;
        while at != start {
            at = self.parent[at] as usize;
            path.push(at);
        }
        path.reverse();
        path
    }
}
