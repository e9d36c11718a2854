//! `survey`: what every single failure (or, with `pairs=True`, every double failure)
//! costs the arm, as `dexspace survey` computes it (docs/survey.md).

use crate::errors::value_error;
use crate::robot::Robot;
use dexspace::dexterity::NoProgress;
use dexspace::request::{self, RequestError};
use dexspace::survey::pairs::{self, PairSurvey};
use dexspace::survey::{self as lib, Survey, SurveyLock, SurveyRequest};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn checked(e: RequestError) -> PyErr {
    value_error(format!("survey: {}", e.python_line()))
}

/// The survey of `robot` (its locks included: the survey asks what a further failure
/// costs). Every free joint is locked in turn at `angles` values, the midpoints of
/// `angles` equal bins of its limits; with `pairs=True` every pair of joints is locked
/// together at `angles` × `angles` values instead. Each case is a dexterity map of cubes
/// of `voxel` m, `attitudes` as for maps, `samples` Monte Carlo samples, `seed`.
/// Returns a dict: the settings, `healthy_mean_dexterity`, and `cases`, one dict per
/// case with its lock(s) (`joint` 1-based, `value` rad or m) and `mean_dexterity`,
/// `volume_m3`, `cubes` (single failures also `workspace_kept` and `degenerate`; double
/// failures `warning`, and `pairs`, per joint pair the `angles` × `angles` grid of mean D).
#[pyfunction]
#[pyo3(signature = (robot, *, angles=4, voxel=1.5, attitudes="uniform:64", samples=200_000, seed=1, pairs=false))]
#[allow(clippy::too_many_arguments)]
pub fn survey<'py>(
    py: Python<'py>,
    robot: &Robot,
    angles: usize,
    voxel: f64,
    attitudes: &str,
    samples: usize,
    seed: u64,
    pairs: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let request = SurveyRequest {
        angles: lib::angles(angles).map_err(checked)?,
        voxel: request::voxel(voxel).map_err(checked)?,
        attitudes: request::attitudes(attitudes).map_err(checked)?,
        samples: request::samples(samples).map_err(checked)?,
        seed,
        max_memory: dexspace::memory::MemoryLimit::Available,
    };
    let settings = request.settings();
    let model = &robot.model;
    let failed = |e: lib::SurveyError| value_error(e.to_string());
    if pairs {
        let result = py
            .detach(|| pairs::survey_pairs(model, &settings, &NoProgress, &|_, _, _| {}))
            .map_err(failed)?;
        pairs_dict(py, &result)
    } else {
        if model.dof() < 2 {
            return Err(value_error(format!(
                "survey: `{}` has {} free joint(s); the survey locks one joint at a time and needs at least 2",
                model.name(),
                model.dof()
            )));
        }
        let result = py
            .detach(|| lib::survey(model, &settings, &NoProgress))
            .map_err(failed)?;
        single_dict(py, &result)
    }
}

fn lock_dict<'py>(py: Python<'py>, l: &SurveyLock) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("joint", l.number)?;
    d.set_item("name", &l.name)?;
    d.set_item("angle_index", l.angle_index)?;
    d.set_item("value", l.value)?;
    Ok(d)
}

fn single_dict<'py>(py: Python<'py>, s: &Survey) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", &s.robot)?;
    d.set_item("angles", s.angles)?;
    d.set_item("voxel", s.voxel)?;
    d.set_item("attitudes", &s.attitudes)?;
    d.set_item("samples", s.samples)?;
    d.set_item("seed", s.seed)?;
    d.set_item("healthy_mean_dexterity", s.healthy.mean_dexterity)?;
    let cases = PyList::empty(py);
    for c in &s.cases {
        let e = PyDict::new(py);
        let lock = c.lock.as_ref().expect("single-joint cases have a lock");
        e.set_item("lock", lock_dict(py, lock)?)?;
        e.set_item("mean_dexterity", c.mean_dexterity)?;
        e.set_item("volume_m3", c.volume)?;
        e.set_item("cubes", c.cubes)?;
        e.set_item("workspace_kept", c.workspace_kept)?;
        e.set_item("degenerate", c.degenerate.as_deref())?;
        cases.append(e)?;
    }
    d.set_item("cases", cases)?;
    Ok(d)
}

fn pairs_dict<'py>(py: Python<'py>, s: &PairSurvey) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", &s.robot)?;
    d.set_item("angles", s.angles)?;
    d.set_item("voxel", s.voxel)?;
    d.set_item("attitudes", &s.attitudes)?;
    d.set_item("samples", s.samples)?;
    d.set_item("seed", s.seed)?;
    d.set_item("healthy_mean_dexterity", s.healthy_mean_dexterity)?;
    let grids = PyList::empty(py);
    for p in 0..s.pairs().len() {
        let grid = s.grid(p);
        let g = PyDict::new(py);
        g.set_item("joints", (grid[0][0].a.number, grid[0][0].b.number))?;
        g.set_item("values_a", grid.iter().map(|r| r[0].a.value).collect::<Vec<f64>>())?;
        g.set_item("values_b", grid[0].iter().map(|c| c.b.value).collect::<Vec<f64>>())?;
        let mean: Vec<Vec<f64>> = grid
            .iter()
            .map(|r| r.iter().map(|c| c.mean_dexterity).collect())
            .collect();
        g.set_item("mean_dexterity", mean)?;
        grids.append(g)?;
    }
    d.set_item("pairs", grids)?;
    let cases = PyList::empty(py);
    for c in &s.cases {
        let e = PyDict::new(py);
        e.set_item("a", lock_dict(py, &c.a)?)?;
        e.set_item("b", lock_dict(py, &c.b)?)?;
        e.set_item("mean_dexterity", c.mean_dexterity)?;
        e.set_item("volume_m3", c.volume)?;
        e.set_item("cubes", c.cubes)?;
        e.set_item("warning", c.warning.as_deref())?;
        cases.append(e)?;
    }
    d.set_item("cases", cases)?;
    Ok(d)
}
