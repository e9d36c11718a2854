//! `plan` and `follow`, with their results `Plan` and `Trajectory`.

use crate::arrays::{float_array, require_finite, rotation_from_matrix};
use crate::collision::CollisionKw;
use crate::errors::{named, value_error};
use crate::map::{Map, map_model, to_python};
use crate::robot::Robot;
use crate::view::{Viewer, viewer};
use dexspace::dexterity::DexterityMap;
use dexspace::fault::expand_configuration;
use dexspace::math::Matrix3;
use dexspace::model::Model;
use dexspace::planner::{
    self, CostKind, DEFAULT_K, DEFAULT_LAMBDA, ObstacleBlocked, PlanRequest, SearchOptions, Threshold,
};
use dexspace::request::{self, RequestError};
use dexspace::trajectory::{
    self, AttitudeChoice, AttitudePolicy, FollowOutcome, FollowRequest, FollowResult, JointRateLimits,
};
use dexspace::view::PlanPath;
use numpy::ndarray::{Array1, Array2, Array3, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;
use std::sync::Arc;

/// A path through cube centres (m, world frame) from start to goal, on the map it was
/// planned on.
#[pyclass(frozen, module = "dexspace", name = "Plan")]
pub struct Plan {
    pub plan: planner::Plan,
    /// The map searched (drawn by `show`).
    map: Arc<DexterityMap>,
}

#[pymethods]
impl Plan {
    /// Cube centres `(P, 3)` (m), start first.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = &self.plan.points;
        Array2::from_shape_fn((p.len(), 3), |(i, c)| p[i][c]).into_pyarray(py)
    }
    /// Cube keys `(P, 3)`.
    #[getter]
    fn keys<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i32>> {
        let k = &self.plan.keys;
        Array2::from_shape_fn((k.len(), 3), |(i, c)| [k[i].i, k[i].j, k[i].k][c]).into_pyarray(py)
    }
    /// Dexterity of each cube `(P,)`, 0–1 (reached attitudes / attitudes).
    #[getter]
    fn dexterity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.plan.dexterity.clone()).into_pyarray(py)
    }
    /// Length (m): sum of the step lengths.
    #[getter]
    fn length(&self) -> f64 {
        self.plan.length
    }
    /// Cubes on the path, start and goal included.
    #[getter]
    fn nodes(&self) -> usize {
        self.plan.node_count()
    }
    /// Cost (m) under the cost model searched with: Σ (|step| + Q(D)).
    #[getter]
    fn cost(&self) -> f64 {
        self.plan.cost
    }
    /// Nodes the search expanded.
    #[getter]
    fn expanded(&self) -> usize {
        self.plan.expanded
    }
    /// Mean dexterity over the path's cubes.
    #[getter]
    fn mean_dexterity(&self) -> f64 {
        self.plan.mean_dexterity()
    }
    /// Smallest dexterity over the path's cubes.
    #[getter]
    fn min_dexterity(&self) -> f64 {
        self.plan.min_dexterity()
    }
    /// `(P, 4)` float64, one row per cube, start first: columns `x, y, z` (cube
    /// centre, m, world frame) and `D` (its dexterity, 0–1); the rows of `dexspace plan --out`.
    fn to_numpy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = &self.plan;
        let rows: Vec<f64> = p
            .points
            .iter()
            .zip(&p.dexterity)
            .flat_map(|(c, d)| [c[0], c[1], c[2], *d])
            .collect();
        Array2::from_shape_vec((p.points.len(), 4), rows)
            .expect("P × 4")
            .into_pyarray(py)
    }
    /// The viewer of the map planned on with this path drawn over it (see `view`).
    fn show(&self, py: Python<'_>) -> PyResult<Viewer> {
        let path = PlanPath {
            name: "plan 1".to_string(),
            points: self.plan.points.clone(),
        };
        viewer(py, &self.map, vec![path], None, None, None)
    }
    fn __len__(&self) -> usize {
        self.plan.node_count()
    }
    fn __repr__(&self) -> String {
        format!(
            "Plan(nodes={}, length={:.4}, mean_dexterity={:.4}, min_dexterity={:.4})",
            self.plan.node_count(),
            self.plan.length,
            self.plan.mean_dexterity(),
            self.plan.min_dexterity()
        )
    }
}

/// A point `(3,)` (m).
fn point(value: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let array = float_array(value, what)?;
    let view = array.as_array();
    require_finite(&view, what)?;
    match view.as_slice() {
        Some(&[x, y, z]) => Ok([x, y, z]),
        _ if view.len() == 3 && view.ndim() == 1 => Ok([view[[0]], view[[1]], view[[2]]]),
        _ => Err(value_error(format!(
            "{what}: expected a point (x, y, z) in m, got shape {:?}",
            view.shape()
        ))),
    }
}

/// The search options of the keyword arguments: the CLI's planner request with k
/// fixed (`k` or [`DEFAULT_K`]), names parsed by the library.
fn search_options(cost: &str, lam: Option<f64>, k: Option<f64>, q_in: &str, search: &str) -> PyResult<SearchOptions> {
    let cost: CostKind = named(cost, "plan: cost")?;
    if cost == CostKind::Plain && (lam.is_some() || k.is_some()) {
        return Err(value_error(
            "plan: lam and k apply only to cost `paper-a` and `paper-b`, not `plain`",
        ));
    }
    let request = PlanRequest {
        cost,
        lambda: lam.unwrap_or(DEFAULT_LAMBDA),
        k: k.map(Threshold::Fixed),
        q_in: named(q_in, "plan: q_in")?,
        search: named(search, "plan: search")?,
    };
    request
        .fixed_options(DEFAULT_K)
        .map_err(|e| value_error(format!("plan: lam/k: {e}")))
}

/// Plans a tool path from `start` to `goal` (points, m) through map `m`, or `None` when
/// there is no path. `cost`: `plain`, `paper-a` (default) or `paper-b`; `lam` (voxel
/// lengths) and `k` default to the CLI's values. `scene` (a TOML file) and `floor` (m)
/// block the cubes whose centre lies inside an obstacle grown by its margin, as `plan
/// --scene --floor` does; `collision="none"|"self"` ignores them.
#[pyfunction]
#[pyo3(signature = (m, start, goal, cost="paper-a", lam=None, k=None, *, q_in="cost", search="astar", collision=None, scene=None, floor=None))]
#[allow(clippy::too_many_arguments)]
pub fn plan(
    py: Python<'_>,
    m: &Map,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    cost: &str,
    lam: Option<f64>,
    k: Option<f64>,
    q_in: &str,
    search: &str,
    collision: Option<String>,
    scene: Option<PathBuf>,
    floor: Option<f64>,
) -> PyResult<Option<Plan>> {
    let options = search_options(cost, lam, k, q_in, search)?;
    let (start, goal) = (point(start, "plan: start")?, point(goal, "plan: goal")?);
    let checks = CollisionKw::new(collision, scene, floor, None);
    let obstacles = checks.plan_scene("plan")?;
    let map = &*m.map;
    let result = py
        .detach(|| match &obstacles {
            Some(scene) => planner::plan_points(&ObstacleBlocked::new(map, scene), start, goal, &options),
            None => planner::plan_points(map, start, goal, &options),
        })
        .map_err(|e| value_error(format!("plan: {e}")))?;
    Ok(result.into_plan().map(|plan| Plan {
        plan,
        map: m.map.clone(),
    }))
}

/// A joint-space trajectory along a path, verified by FK.
#[pyclass(frozen, module = "dexspace", name = "Trajectory")]
pub struct Trajectory {
    pub result: FollowResult,
    /// The (locked) arm that follows.
    pub model: Arc<Model>,
    /// The robot as loaded, without locks, that `model` was locked from (the viewer
    /// draws its locked joints too).
    pub healthy: Arc<Model>,
    /// The map followed on (drawn by `show`); `None` for a recovered trajectory, whose
    /// dexterity was decided per cube, with no map.
    pub map: Option<Arc<DexterityMap>>,
}

#[pymethods]
impl Trajectory {
    /// Arc length of each sample `(S,)` (m).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.result.samples.iter().map(|s| s.s)).into_pyarray(py)
    }
    /// Every joint of the robot file `(S, source_dof)` (rad, or m for prismatic joints),
    /// locked joints at their lock values.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.model.source_dof();
        let flat: Vec<f64> = self
            .result
            .samples
            .iter()
            .flat_map(|s| expand_configuration(&self.model, &s.q))
            .collect();
        Array2::from_shape_vec((self.result.samples.len(), n), flat)
            .expect("S × n")
            .into_pyarray(py)
    }
    /// The free joints only `(S, dof)` (rad, or m for prismatic joints).
    #[getter]
    fn q_free<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.model.dof();
        let s = &self.result.samples;
        Array2::from_shape_fn((s.len(), n), |(i, j)| s[i].q[j]).into_pyarray(py)
    }
    /// Target tool positions `(S, 3)` (m).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = &self.result.samples;
        Array2::from_shape_fn((s.len(), 3), |(i, c)| s[i].position[c]).into_pyarray(py)
    }
    /// Target tool attitudes `(S, 3, 3)` (`world_from_tool` rotations).
    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let s = &self.result.samples;
        Array3::from_shape_fn((s.len(), 3, 3), |(k, i, j)| s[k].attitude.matrix()[(i, j)]).into_pyarray(py)
    }
    /// `True` when the whole path was followed.
    #[getter]
    fn followed(&self) -> bool {
        self.result.followed()
    }
    /// Where and why the arm could not go on, or `None`.
    #[getter]
    fn failure(&self) -> Option<String> {
        match &self.result.outcome {
            FollowOutcome::Followed => None,
            FollowOutcome::Failed {
                s,
                segment,
                point,
                reason,
                ..
            } => Some(format!(
                "at s = {s:.3} m on segment {segment}, point ({:.3}, {:.3}, {:.3}) m: {reason}",
                point[0], point[1], point[2]
            )),
        }
    }
    /// Path length (m).
    #[getter]
    fn length(&self) -> f64 {
        self.result.length
    }
    /// Largest FK position error over the samples (m).
    #[getter]
    fn max_position_error(&self) -> f64 {
        self.result.max_position_error
    }
    /// Largest FK orientation error over the samples (rad).
    #[getter]
    fn max_orientation_error(&self) -> f64 {
        self.result.max_orientation_error
    }
    /// Largest change of any joint between consecutive samples (rad or m).
    #[getter]
    fn max_joint_jump(&self) -> f64 {
        self.result.max_joint_jump
    }
    /// The collision check's result as a dict (`min_gap` m, the `sample` and `s` where it
    /// is smallest, the closest `pair`, whether the motions between samples are
    /// `certified` free, `swept_lower_bound` m, `evaluations`); `None` when nothing was
    /// checked (docs/collision.md "Trajectories and the swept bound").
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.result.clearance.as_ref().map(|c| to_python(py, c)).transpose()
    }
    /// The solver that tracked the samples: "analytic" or "numeric".
    #[getter]
    fn solver(&self) -> String {
        self.result.solver.to_string()
    }
    /// Index of the sample at each waypoint reached.
    #[getter]
    fn waypoint_samples(&self) -> Vec<usize> {
        self.result.waypoint_samples.clone()
    }
    /// The trajectory as a ROS `trajectory_msgs/JointTrajectory` dict, the one
    /// `dexspace follow --out traj.json` writes: `header`, `joint_names` (every joint
    /// of the robot file, locked ones included) and `points`, each with `positions`
    /// (rad, or m for prismatic joints), `velocities` (rad/s or m/s; locked joints 0)
    /// and `time_from_start` (`sec`, `nanosec`). Timed under `max_joint_speed` (rad/s)
    /// and `max_joint_acceleration` (rad/s²) for every joint, by default the robot
    /// file's limit per joint, else 60°/s and 180°/s².
    #[pyo3(signature = (*, max_joint_speed=None, max_joint_acceleration=None))]
    fn to_joint_trajectory<'py>(
        &self,
        py: Python<'py>,
        max_joint_speed: Option<f64>,
        max_joint_acceleration: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let checked = |field, v: Option<f64>, unit| {
            v.map(|v| request::positive(field, v, unit))
                .transpose()
                .map_err(|e: RequestError| value_error(format!("to_joint_trajectory: {}", e.python_line())))
        };
        let limits = JointRateLimits::of_model(
            &self.model,
            checked("max_joint_speed", max_joint_speed, "rad/s")?,
            checked("max_joint_acceleration", max_joint_acceleration, "rad/s²")?,
        );
        let timing = trajectory::time_samples(&self.model, &self.result.samples, &limits).map_err(value_error)?;
        let message = trajectory::export::ros_joint_trajectory(&self.model, &self.result, &timing);
        to_python(py, &message)
    }
    /// The viewer of the map followed on with the arm drawn along this trajectory
    /// (locked joints in red) and its path (see `view`).
    fn show(&self, py: Python<'_>) -> PyResult<Viewer> {
        let map = self.map.as_ref().ok_or_else(|| {
            value_error(
                "show: this trajectory was recovered without a map; draw it over one with view(m, trajectory=t)",
            )
        })?;
        viewer(py, map, Vec::new(), Some(self), None, None)
    }
    fn __len__(&self) -> usize {
        self.result.samples.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Trajectory(samples={}, length={:.4}, followed={})",
            self.result.samples.len(),
            self.result.length,
            if self.result.followed() { "True" } else { "False" }
        )
    }
}

/// Waypoints from a `Plan` or an array `(P, 3)` (m); `what` names the argument in errors.
pub fn waypoints(p: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 3]>> {
    if let Ok(plan) = p.cast::<Plan>() {
        return Ok(plan.get().plan.points.clone());
    }
    let array = float_array(p, what)?;
    let view = array.as_array();
    require_finite(&view, what)?;
    let rows = view
        .view()
        .into_dimensionality::<Ix2>()
        .ok()
        .filter(|r| r.ncols() == 3 && r.nrows() > 0)
        .ok_or_else(|| {
            value_error(format!(
                "{what}: expected a Plan or points (P, 3) in m, got shape {:?}",
                view.shape()
            ))
        })?;
    Ok(rows.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// `attitude="best"` or a 3×3 rotation held along the path.
fn policy(map: &Map, attitude: &Bound<'_, PyAny>, points: &[[f64; 3]]) -> PyResult<AttitudePolicy> {
    if attitude.is_instance_of::<PyString>() {
        let s: String = attitude.extract()?;
        let choice: AttitudeChoice = s.parse().map_err(|_| {
            value_error(format!(
                "follow: attitude `{s}`: expected \"best\" or a 3×3 rotation matrix"
            ))
        })?;
        return choice
            .policy(&map.map, points)
            .map_err(|e| value_error(format!("follow: {e}")));
    }
    let array = float_array(attitude, "follow: attitude")?;
    let view = array.as_array();
    require_finite(&view, "follow: attitude")?;
    let r = view
        .view()
        .into_dimensionality::<Ix2>()
        .ok()
        .filter(|r| r.dim() == (3, 3))
        .ok_or_else(|| {
            value_error(format!(
                "follow: attitude: expected \"best\" or a 3×3 rotation, got shape {:?}",
                view.shape()
            ))
        })?;
    let m = Matrix3::from_fn(|i, j| r[(i, j)]);
    Ok(AttitudePolicy::Fixed(rotation_from_matrix(&m, "follow: attitude")?))
}

/// Follows path `p` (a `Plan` or points `(P, 3)`, m) with `robot`: the (locked) model map
/// `m` was built for, or the healthy robot it was locked from. `attitude`: `"best"` (per waypoint, an attitude the map reached
/// there) or a 3×3 rotation. Returns a `Trajectory`, or `None` when the arm cannot follow
/// the whole path (`partial=True` returns the part it could follow instead). `ik`:
/// "auto" (every analytic solution where the chain has a closed form, else
/// warm-started LM), "analytic" (also the 1-D search; an error where the chain does
/// not decompose) or "numeric".
#[pyfunction]
#[pyo3(signature = (robot, m, p, attitude=None, *, step=trajectory::DEFAULT_STEP, max_jump=None, seed=1, partial=false, ik="auto", collision=None, scene=None, floor=None, srdf=None))]
#[allow(clippy::too_many_arguments)]
pub fn follow(
    py: Python<'_>,
    robot: &Robot,
    m: &Map,
    p: &Bound<'_, PyAny>,
    attitude: Option<&Bound<'_, PyAny>>,
    step: f64,
    max_jump: Option<f64>,
    seed: u64,
    partial: bool,
    ik: &str,
    collision: Option<String>,
    scene: Option<PathBuf>,
    floor: Option<f64>,
    srdf: Option<PathBuf>,
) -> PyResult<Option<Trajectory>> {
    let model = map_model(&m.map, robot)?;
    let checks = CollisionKw::new(collision, scene, floor, srdf);
    let checker = checks.follow_checker(robot, "follow")?;
    let request = FollowRequest {
        step,
        max_joint_jump: max_jump,
        seed,
        ik: named(ik, "ik")?,
    };
    // The map's task is the one tracked: the axis task leaves the roll free.
    let options = request
        .options_for(&model, m.map.attitudes().task())
        .map_err(|e| value_error(format!("follow: {}", e.python_line())))?;
    let points = waypoints(p, "follow: p")?;
    let policy = match attitude {
        Some(a) => policy(m, a, &points)?,
        None => policy(m, &PyString::new(py, "best").into_any(), &points)?,
    };
    let result = py
        .detach(|| trajectory::follow_checked(&model, &points, policy, &options, checker.as_deref()))
        .map_err(value_error)?;
    if !result.followed() && !partial {
        return Ok(None);
    }
    Ok(Some(Trajectory {
        result,
        model,
        healthy: robot.healthy.clone(),
        map: Some(m.map.clone()),
    }))
}
