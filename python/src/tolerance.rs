//! `tolerance`: which failures (joint × instant) a trajectory survives (docs/tolerance.md).

use crate::arrays::{float_array, require_finite};
use crate::collision::CollisionKw;
use crate::errors::{require_file, value_error};
use crate::plan::Trajectory;
use crate::robot::Robot;
use dexspace::dexterity::NoProgress;
use dexspace::planner::Threshold;
use dexspace::recover::{CELL_COLUMNS, RecoverError, ToleranceRequest, TrajectoryTable};
use dexspace::request::{self, RequestError};
use numpy::ndarray::{Array2, Ix2};
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::{Path, PathBuf};

/// Columns of `Tolerance.to_numpy()`: the numeric ones of the CSV.
const NUMERIC_COLUMNS: [&str; 8] = [
    "joint",
    "sample",
    "s",
    "lock_value",
    "recoverable",
    "length",
    "extra",
    "min_dexterity",
];

fn checked(e: RequestError) -> PyErr {
    value_error(format!("tolerance: {}", e.python_line()))
}

fn failed(e: RecoverError) -> PyErr {
    match e {
        RecoverError::Request(r) => checked(r),
        other => value_error(format!("tolerance: {other}")),
    }
}

/// A tolerance scan's answer: one cell per failing joint × instant, and the summary.
#[pyclass(frozen, module = "dexspace", name = "Tolerance")]
pub struct Tolerance {
    inner: dexspace::recover::Tolerance,
}

#[pymethods]
impl Tolerance {
    /// Recoverable cells over all cells.
    #[getter]
    fn surviving_fraction(&self) -> f64 {
        self.inner.summary.surviving_fraction
    }

    /// Recoverable cells.
    #[getter]
    fn survived(&self) -> usize {
        self.inner.summary.survived
    }

    /// The summary as `dexspace tolerance --json` prints it (without `estimate`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.summary).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// (N, 8) float64, one row per cell in the scan's order: joint (1-based), sample,
    /// s, lock_value (rad / m), recoverable (0 / 1), length (m), extra (m),
    /// min_dexterity; NaN where a cell has no value.
    fn to_numpy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let rows: Vec<f64> = self
            .inner
            .cells
            .iter()
            .flat_map(|c| {
                [
                    c.joint as f64,
                    c.sample as f64,
                    c.s,
                    c.lock_value,
                    f64::from(u8::from(c.recoverable)),
                    nan(c.length),
                    nan(c.extra),
                    nan(c.min_dexterity),
                ]
            })
            .collect();
        Array2::from_shape_vec((self.inner.cells.len(), NUMERIC_COLUMNS.len()), rows)
            .expect("N × 8")
            .into_pyarray(py)
    }

    /// The cells as a `pandas.DataFrame` with the CSV's columns (`lock_value` in rad /
    /// m, `reason` None when recoverable). Needs pandas (`pip install pandas`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            let missing = pyo3::exceptions::PyImportError::new_err(
                "Tolerance.to_pandas needs pandas, an optional dependency: pip install pandas (or use to_numpy())",
            );
            missing.set_cause(py, Some(e));
            missing
        })?;
        let cells = &self.inner.cells;
        let data = PyDict::new(py);
        data.set_item("joint", cells.iter().map(|c| c.joint).collect::<Vec<_>>())?;
        data.set_item("name", cells.iter().map(|c| c.name.clone()).collect::<Vec<_>>())?;
        data.set_item("sample", cells.iter().map(|c| c.sample).collect::<Vec<_>>())?;
        data.set_item("s", cells.iter().map(|c| c.s).collect::<Vec<_>>())?;
        data.set_item("lock_value", cells.iter().map(|c| c.lock_value).collect::<Vec<_>>())?;
        data.set_item("recoverable", cells.iter().map(|c| c.recoverable).collect::<Vec<_>>())?;
        data.set_item("reason", cells.iter().map(|c| c.reason).collect::<Vec<_>>())?;
        data.set_item("length", cells.iter().map(|c| c.length).collect::<Vec<_>>())?;
        data.set_item("extra", cells.iter().map(|c| c.extra).collect::<Vec<_>>())?;
        data.set_item(
            "min_dexterity",
            cells.iter().map(|c| c.min_dexterity).collect::<Vec<_>>(),
        )?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", CELL_COLUMNS.to_vec())?;
        pandas.getattr("DataFrame")?.call((data,), Some(&kwargs))
    }

    fn __len__(&self) -> usize {
        self.inner.cells.len()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.summary;
        format!(
            "Tolerance(cells={}, survived={}, surviving_fraction={:.4})",
            s.cells, s.survived, s.surviving_fraction
        )
    }
}

/// The trajectory as a table: a CSV path, a `Trajectory`, or an (S, source_dof) array.
fn table(robot: &Robot, trajectory: &Bound<'_, PyAny>) -> PyResult<(TrajectoryTable, PathBuf)> {
    if let Ok(t) = trajectory.cast::<Trajectory>() {
        let t = t.get();
        let rows = t
            .result
            .samples
            .iter()
            .map(|s| t.model.full_configuration(&s.q))
            .collect();
        return Ok((TrajectoryTable { rows }, PathBuf::from("trajectory")));
    }
    if trajectory.is_instance_of::<PyString>() || trajectory.hasattr("__fspath__")? {
        let path: PathBuf = trajectory.extract()?;
        require_file(&path, "trajectory CSV")?;
        let table = TrajectoryTable::read(&path, &robot.model).map_err(failed)?;
        return Ok((table, path));
    }
    let array = float_array(trajectory, "tolerance: trajectory")?;
    let view = array.as_array();
    require_finite(&view, "tolerance: trajectory")?;
    let dof = robot.model.source_dof();
    let q = view
        .view()
        .into_dimensionality::<Ix2>()
        .ok()
        .filter(|q| q.ncols() == dof)
        .ok_or_else(|| {
            value_error(format!(
                "tolerance: trajectory: expected shape (S, {dof}), got {:?}",
                view.shape()
            ))
        })?;
    let rows = q.rows().into_iter().map(|r| r.to_vec()).collect();
    Ok((TrajectoryTable { rows }, PathBuf::from("trajectory")))
}

/// Joint references from Python: 1-based numbers or names.
fn joint_refs(joints: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let mut out = Vec::new();
    for item in joints.try_iter()? {
        let item = item?;
        if let Ok(k) = item.extract::<i64>() {
            out.push(k.to_string());
        } else if item.is_instance_of::<PyString>() {
            out.push(item.extract()?);
        } else {
            return Err(value_error(format!(
                "tolerance: joints: {item} is not a 1-based joint number or a joint name"
            )));
        }
    }
    Ok(out)
}

/// Every joint of `robot` (or those of `joints`) failing at each instant of
/// `trajectory` (a path to a CSV as `follow` writes it, a `Trajectory`, or an (S,
/// source_dof) array, rad / m): each decided as `recover` decides it, to `goal` (m) with
/// `goal_attitude` (3×3), by default the last row's pose. `every`: an instant every N
/// rows (default at most 100 evenly spread). `collision`, `scene`, `floor`, `srdf`: the
/// recoveries' collision checks, as `tolerance --collision --scene --floor --srdf`.
#[pyfunction]
#[pyo3(signature = (robot, trajectory, goal=None, goal_attitude=None, *, every=None, joints=None, voxel=1.0, attitudes="euler:72", k=None, step=0.01, seed=1, collision=None, scene=None, floor=None, srdf=None))]
#[allow(clippy::too_many_arguments)]
pub fn tolerance(
    py: Python<'_>,
    robot: &Robot,
    trajectory: &Bound<'_, PyAny>,
    goal: Option<(f64, f64, f64)>,
    goal_attitude: Option<&Bound<'_, PyAny>>,
    every: Option<usize>,
    joints: Option<&Bound<'_, PyAny>>,
    voxel: f64,
    attitudes: &str,
    k: Option<f64>,
    step: f64,
    seed: u64,
    collision: Option<String>,
    scene: Option<PathBuf>,
    floor: Option<f64>,
    srdf: Option<PathBuf>,
) -> PyResult<Tolerance> {
    let checks = CollisionKw::new(collision, scene, floor, srdf);
    let (table, path) = table(robot, trajectory)?;
    let mut request = ToleranceRequest {
        goal: goal.map(|g| [g.0, g.1, g.2]),
        goal_attitude: goal_attitude
            .map(|a| crate::recover::attitude(a, "tolerance: goal_attitude"))
            .transpose()?,
        every,
        joints: joints.map(joint_refs).transpose()?,
        ..ToleranceRequest::default()
    };
    let r = &mut request.recover;
    r.voxel = request::voxel(voxel).map_err(checked)?;
    r.attitudes = request::attitudes(attitudes).map_err(checked)?;
    r.seed = seed;
    r.plan.k = k.map(Threshold::Fixed);
    r.follow.step = request::positive("step", step, "m").map_err(checked)?;
    r.follow.seed = seed;
    r.checker = checks.checker(robot, "tolerance")?;
    let model = &robot.model;
    let inner = py
        .detach(|| dexspace::recover::tolerance(model, &table, Path::new(&path), &request, &NoProgress))
        .map_err(failed)?;
    Ok(Tolerance { inner })
}
