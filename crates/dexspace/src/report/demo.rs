//! The results of `dexspace demo` (the paper's §4 experiment end to end) as values:
//! serialised they are the demo's `summary.json`, rendered by
//! [`super::markdown::demo`] its `report.md`. Fields marked "report only" are not in
//! the JSON. Units: m, s; dexterity D in [0, 1]; changes in %.

use crate::planner::{Plan, PlanMetrics};
use crate::survey::Survey;
use crate::trajectory::{FollowOutcome, FollowResult};
use serde::Serialize;

/// The whole demo.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    /// Wall time of the whole demo (s).
    pub seconds: f64,
    /// Monte Carlo samples per map.
    pub samples: usize,
    /// Seed of every random process.
    pub seed: u64,
    /// The map with joint 4 locked at 75° (Figs. 5–9).
    pub joint4_map: MapSummary,
    /// The map with joint 6 locked at 149° (path planning, Figs. 10–11).
    pub joint6_map: MapSummary,
    /// The improved planner's cost model, e.g. `paper-a (lambda = 0.25 voxel, k = 0.25)`.
    pub cost_model: String,
    /// Its coefficient k (report only).
    #[serde(skip)]
    pub k: f64,
    /// Plain A*.
    pub plain: PlanSummary,
    /// A* under the improved cost model.
    pub improved: PlanSummary,
    /// Improved against plain (%), `None` when the plain value is 0.
    pub length_change_pct: Option<f64>,
    /// Change of the mean dexterity (%).
    pub mean_dexterity_change_pct: Option<f64>,
    /// Change of the minimum dexterity (%).
    pub min_dexterity_change_pct: Option<f64>,
    /// Improved minus plain node count (report only).
    #[serde(skip)]
    pub node_count_change: i64,
    /// The numbers the paper reports.
    pub paper: PaperNumbers,
    /// Following the improved path in joint space.
    pub trajectory: TrajectorySummary,
    /// The interactive 3D viewer page (map, both plans, the arm along the trajectory),
    /// a file name in the output folder.
    pub viewer: String,
    /// The fault-tolerance survey of the healthy arm.
    pub survey: SurveySummary,
    /// The improved planner at other search coefficients λ.
    pub lambda_sweep: Vec<SweepRow>,
}

/// One dexterity map of the demo.
#[derive(Debug, Clone, Serialize)]
pub struct MapSummary {
    /// The locked robot's name (report only).
    #[serde(skip)]
    pub robot: String,
    /// Its locks as `, joint 4 locked at 75°` (empty when healthy; report only).
    #[serde(skip)]
    pub locks: String,
    /// Workspace cubes.
    pub cubes: usize,
    /// Cubes with D > 0.
    pub reachable_cubes: usize,
    /// Mean D over the workspace cubes.
    pub mean_dexterity: f64,
    /// Time to build or load it (s).
    pub build_seconds: f64,
    /// Loaded from an earlier run instead of built.
    pub reused: bool,
    /// IK queries the build made.
    pub ik_queries: u64,
}

/// One plan: its metrics and its cubes.
#[derive(Debug, Clone, Serialize)]
pub struct PlanSummary {
    /// Length, cost, nodes, dexterity and expansions.
    #[serde(flatten)]
    pub metrics: PlanMetrics,
    /// Per cube `[x, y, z, D]` (m), start to goal.
    pub path: Vec<[f64; 4]>,
}

impl PlanSummary {
    /// The summary of `plan`.
    pub fn of(plan: &Plan) -> PlanSummary {
        PlanSummary {
            metrics: plan.metrics(),
            path: plan
                .points
                .iter()
                .zip(&plan.dexterity)
                .map(|(p, d)| [p[0], p[1], p[2], *d])
                .collect(),
        }
    }
}

/// The paper's reported numbers (§4.3, Figs. 10–11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperNumbers {
    /// Plain A* path length (m).
    pub plain_length: f64,
    /// Plain A* mean dexterity.
    pub plain_mean_dexterity: f64,
    /// Improved A* path length (m).
    pub improved_length: f64,
    /// Improved A* mean dexterity.
    pub improved_mean_dexterity: f64,
}

impl PaperNumbers {
    /// The values printed in the paper.
    pub const PUBLISHED: PaperNumbers = PaperNumbers {
        plain_length: 10.66,
        plain_mean_dexterity: 0.3992,
        improved_length: 11.32,
        improved_mean_dexterity: 0.624,
    };
}

/// Where and why a trajectory stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct StopPoint {
    /// Arc length (m).
    pub s: f64,
    /// Target position (m).
    pub point: [f64; 3],
    /// Why, as a sentence.
    pub reason: String,
}

impl StopPoint {
    /// `None` for a followed path.
    pub fn of(outcome: &FollowOutcome) -> Option<StopPoint> {
        match outcome {
            FollowOutcome::Followed => None,
            FollowOutcome::Failed { s, point, reason, .. } => Some(StopPoint {
                s: *s,
                point: *point,
                reason: reason.to_string(),
            }),
        }
    }
}

/// One fixed attitude tried along the whole path.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedAttitudeTry {
    /// Z-Y-X Euler angles (rad) of the attitude, when known.
    pub euler: Option<(f64, f64, f64)>,
    /// Where it stopped; `None` when held along the whole path.
    pub stop: Option<StopPoint>,
}

/// Following the improved path in joint space.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectorySummary {
    /// The whole path was followed with the attitude chosen per cube.
    pub followed_with_best_attitude: bool,
    /// Accepted samples.
    pub samples: usize,
    /// Largest FK position error (m).
    pub max_position_error: f64,
    /// Largest FK orientation error (rad).
    pub max_orientation_error: f64,
    /// Largest joint step between samples (rad or m).
    pub max_joint_jump: f64,
    /// Every sample within the joint limits.
    pub within_limits: bool,
    /// The outcome in Rust debug notation.
    pub outcome: String,
    /// Attitudes the map reaches at every cube of the path.
    pub fixed_attitudes_reached_on_every_cube: usize,
    /// Of those, the ones held continuously along the path.
    pub fixed_attitudes_followed: usize,
    /// Path length (m; report only).
    #[serde(skip)]
    pub length: f64,
    /// Where the best-attitude trajectory stopped (report only).
    #[serde(skip)]
    pub stop: Option<StopPoint>,
    /// Every fixed attitude tried (report only).
    #[serde(skip)]
    pub fixed: Vec<FixedAttitudeTry>,
}

impl TrajectorySummary {
    /// The summary of the best-attitude trajectory `best` and the fixed-attitude tries.
    pub fn new(best: &FollowResult, fixed: Vec<FixedAttitudeTry>) -> TrajectorySummary {
        TrajectorySummary {
            followed_with_best_attitude: best.followed(),
            samples: best.samples.len(),
            max_position_error: best.max_position_error,
            max_orientation_error: best.max_orientation_error,
            max_joint_jump: best.max_joint_jump,
            within_limits: best.within_limits,
            outcome: format!("{:?}", best.outcome),
            fixed_attitudes_reached_on_every_cube: fixed.len(),
            fixed_attitudes_followed: fixed.iter().filter(|f| f.stop.is_none()).count(),
            length: best.length,
            stop: StopPoint::of(&best.outcome),
            fixed,
        }
    }
}

/// The fault-tolerance survey of the healthy arm.
#[derive(Debug, Clone, Serialize)]
pub struct SurveySummary {
    /// Its wall time (s).
    pub seconds: f64,
    /// Mean D of the healthy arm.
    pub healthy_mean_dexterity: f64,
    /// The failure costing the most mean D, e.g. `joint 2 at -45.00°`.
    pub costliest: Option<String>,
    /// Its mean D.
    pub costliest_mean_dexterity: f64,
    /// The whole survey (report only).
    #[serde(skip)]
    pub survey: Survey,
}

impl SurveySummary {
    /// The summary of `survey`, computed in `seconds`.
    pub fn new(survey: Survey, seconds: f64) -> SurveySummary {
        let costliest = survey.costliest_case();
        SurveySummary {
            seconds,
            healthy_mean_dexterity: survey.healthy.mean_dexterity,
            costliest: costliest
                .lock
                .as_ref()
                .map(|l| format!("{} at {}", l.label(), l.value_text())),
            costliest_mean_dexterity: costliest.mean_dexterity,
            survey,
        }
    }
}

/// The improved planner at one search coefficient.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SweepRow {
    /// λ (voxel lengths).
    pub lambda: f64,
    /// The plan's metrics, `None` when there is no path.
    pub metrics: Option<PlanMetrics>,
}
