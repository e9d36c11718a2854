//! `recover`: a joint fails where the arm stands; the trajectory from there to the goal.

use crate::arrays::{float_array, require_finite, rotation_from_matrix};
use crate::collision::CollisionKw;
use crate::errors::value_error;
use crate::plan::Trajectory;
use crate::robot::Robot;
use dexspace::math::Matrix3;
use dexspace::planner::Threshold;
use dexspace::recover::{Failure, RecoverError, RecoverRequest};
use dexspace::request::{self, RequestError};
use numpy::ndarray::{Ix1, Ix2};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;
use std::sync::Arc;

fn checked(e: RequestError) -> PyErr {
    value_error(format!("recover: {}", e.python_line()))
}

fn failed(e: RecoverError) -> PyErr {
    match e {
        RecoverError::Request(r) => checked(r),
        other => value_error(format!("recover: {other}")),
    }
}

/// Joint `fail` (a 1-based number or a name) of `robot` fails where the arm stands, at
/// `q` (every joint of the robot file, rad / m); it locks at `q[fail]`. Returns the
/// trajectory of the locked arm from `q` itself to `goal` (m) with `goal_attitude` (a 3×3
/// rotation; default the tool's attitude at `q`), planned over the degraded dexterity
/// decided per cube on first use (`voxel` m, `attitudes` as for maps, `k` None = auto),
/// or `None` when the failure cannot be recovered from (`dexspace recover` says why).
/// `collision`, `scene`, `floor`, `srdf`: the collision checks of every sample and of
/// the motion between samples, as `recover --collision --scene --floor --srdf`.
#[pyfunction]
#[pyo3(signature = (robot, q, fail, goal, goal_attitude=None, *, voxel=1.0, attitudes="euler:72", k=None, step=0.01, seed=1, collision=None, scene=None, floor=None, srdf=None))]
#[allow(clippy::too_many_arguments)]
pub fn recover(
    py: Python<'_>,
    robot: &Robot,
    q: &Bound<'_, PyAny>,
    fail: &Bound<'_, PyAny>,
    goal: (f64, f64, f64),
    goal_attitude: Option<&Bound<'_, PyAny>>,
    voxel: f64,
    attitudes: &str,
    k: Option<f64>,
    step: f64,
    seed: u64,
    collision: Option<String>,
    scene: Option<PathBuf>,
    floor: Option<f64>,
    srdf: Option<PathBuf>,
) -> PyResult<Option<Trajectory>> {
    let model = &robot.model;
    let checks = CollisionKw::new(collision, scene, floor, srdf);
    let array = float_array(q, "recover: q")?;
    let view = array.as_array();
    require_finite(&view, "recover: q")?;
    let q = view.view().into_dimensionality::<Ix1>().map_err(|_| {
        value_error(format!(
            "recover: q: expected shape ({},), got {:?}",
            model.source_dof(),
            view.shape()
        ))
    })?;
    let reference: String = if let Ok(k) = fail.extract::<i64>() {
        k.to_string()
    } else if fail.is_instance_of::<PyString>() {
        fail.extract()?
    } else {
        return Err(value_error(format!(
            "recover: fail {fail}: expected a 1-based joint number or a joint name"
        )));
    };
    let joint = model
        .resolve_joint(&reference)
        .map_err(|e| value_error(format!("recover: fail: {e}")))?;
    let goal_attitude = goal_attitude
        .map(|a| attitude(a, "recover: goal_attitude"))
        .transpose()?;
    let mut request = RecoverRequest {
        voxel: request::voxel(voxel).map_err(checked)?,
        attitudes: request::attitudes(attitudes).map_err(checked)?,
        seed,
        checker: checks.checker(robot, "recover")?,
        ..RecoverRequest::default()
    };
    request.plan.k = k.map(Threshold::Fixed);
    request.follow.step = step;
    request.follow.seed = seed;
    let failure = Failure {
        q: q.to_vec(),
        joint,
        goal: [goal.0, goal.1, goal.2],
        goal_attitude,
    };
    let recovery = py
        .detach(|| dexspace::recover::recover(model, &failure, &request))
        .map_err(failed)?;
    Ok(match recovery.outcome {
        Ok(found) => Some(Trajectory {
            result: found.follow,
            model: Arc::new(recovery.failed),
            healthy: robot.healthy.clone(),
            map: None,
        }),
        Err(_) => None,
    })
}

/// A 3×3 rotation from a Python array; `what` names it in errors.
pub(crate) fn attitude(value: &Bound<'_, PyAny>, what: &str) -> PyResult<dexspace::math::Rotation3<f64>> {
    let array = float_array(value, what)?;
    let view = array.as_array();
    require_finite(&view, what)?;
    let r = view
        .view()
        .into_dimensionality::<Ix2>()
        .ok()
        .filter(|r| r.dim() == (3, 3))
        .ok_or_else(|| value_error(format!("{what}: expected a 3×3 rotation, got shape {:?}", view.shape())))?;
    rotation_from_matrix(&Matrix3::from_fn(|i, j| r[(i, j)]), what)
}
