//! What a plan is worth: length, node count, dexterity along it, and plain-vs-improved
//! comparisons (the paper's Figs. 10–11 numbers).

use super::Plan;
use serde::{Deserialize, Serialize};

/// Summary numbers of one plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanMetrics {
    /// Path length (m): sum of the distances between consecutive cube centres.
    pub length: f64,
    /// Cost (m) under the plan's cost model: `Σ (|step| + Q(entered cube))`.
    pub cost: f64,
    /// Number of cubes on the path, start and goal included.
    pub nodes: usize,
    /// Mean dexterity over the path's cubes, start and goal included.
    pub mean_dexterity: f64,
    /// Smallest dexterity over the path's cubes.
    pub min_dexterity: f64,
    /// Nodes the search expanded (closed, or walked from for the greedy walk).
    pub expanded: usize,
}

/// Dexterity at one cube of a path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathSample {
    /// Distance (m) travelled along the path from the start to this cube's centre.
    pub arc_length: f64,
    /// The cube's centre (m).
    pub point: [f64; 3],
    /// The cube's dexterity.
    pub dexterity: f64,
}

impl Plan {
    /// Number of cubes on the path, start and goal included.
    pub fn node_count(&self) -> usize {
        self.keys.len()
    }

    /// Mean dexterity over the path's cubes.
    pub fn mean_dexterity(&self) -> f64 {
        self.dexterity.iter().sum::<f64>() / self.dexterity.len() as f64
    }

    /// Smallest dexterity over the path's cubes.
    pub fn min_dexterity(&self) -> f64 {
        self.dexterity.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Dexterity against distance travelled, one sample per cube.
    pub fn dexterity_along(&self) -> Vec<PathSample> {
        let mut arc_length = 0.0;
        let mut samples = Vec::with_capacity(self.points.len());
        for (n, (&point, &dexterity)) in self.points.iter().zip(&self.dexterity).enumerate() {
            if n > 0 {
                let prev = self.points[n - 1];
                arc_length +=
                    ((point[0] - prev[0]).powi(2) + (point[1] - prev[1]).powi(2) + (point[2] - prev[2]).powi(2)).sqrt();
            }
            samples.push(PathSample {
                arc_length,
                point,
                dexterity,
            });
        }
        samples
    }

    /// The plan's summary numbers.
    pub fn metrics(&self) -> PlanMetrics {
        PlanMetrics {
            length: self.length,
            cost: self.cost,
            nodes: self.node_count(),
            mean_dexterity: self.mean_dexterity(),
            min_dexterity: self.min_dexterity(),
            expanded: self.expanded,
        }
    }
}

/// A plain plan against an improved one over the same endpoints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The plain plan's numbers.
    pub plain: PlanMetrics,
    /// The improved plan's numbers.
    pub improved: PlanMetrics,
    /// `100 · (improved − plain) / plain` of the length (%); `None` if the plain length is 0.
    pub length_change_pct: Option<f64>,
    /// Relative change of the mean dexterity (%); `None` if the plain mean is 0.
    pub mean_dexterity_change_pct: Option<f64>,
    /// Relative change of the minimum dexterity (%); `None` if the plain minimum is 0.
    pub min_dexterity_change_pct: Option<f64>,
    /// Improved minus plain node count.
    pub node_count_change: i64,
}

/// Relative change `100 · (new − base) / base` (%), `None` when `base` is 0.
pub fn percent_change(base: f64, new: f64) -> Option<f64> {
    if base == 0.0 {
        None
    } else {
        Some(100.0 * (new - base) / base)
    }
}

/// Compares a plain plan with an improved one (the paper reports length and mean
/// dexterity changes; minimum dexterity and node count are added).
pub fn compare(plain: &Plan, improved: &Plan) -> Comparison {
    let (p, i) = (plain.metrics(), improved.metrics());
    Comparison {
        plain: p,
        improved: i,
        length_change_pct: percent_change(p.length, i.length),
        mean_dexterity_change_pct: percent_change(p.mean_dexterity, i.mean_dexterity),
        min_dexterity_change_pct: percent_change(p.min_dexterity, i.min_dexterity),
        node_count_change: i.nodes as i64 - p.nodes as i64,
    }
}
