//! `DexterityMap`: build, save, load, arrays and point queries.

use crate::arrays::{float_array, require_finite};
use crate::errors::{io_error, require_file, require_parent_dir, value_error};
use crate::progress::{Display, Monitor, run_interruptible};
use crate::robot::Robot;
use dexspace::attitude::{AttitudeSet, Task};
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapError, MapSettings, WorkspaceMode};
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::dexterity::mapfile;
use dexspace::math::Vector3;
use dexspace::model::Model;
use numpy::ndarray::{Array1, Array2, Array3, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyAny;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Queries of at least this many points run without the GIL on all cores.
const PARALLEL_POINTS: usize = 16_384;

/// The IK tasks a map can be built for (the CLI's `--task`).
const TASKS: [&str; 3] = ["pose", "axis", "position"];

/// A dexterity map: per workspace cube of side `voxel` (m), the attitudes reached at its centre.
#[pyclass(frozen, module = "dexspace", name = "DexterityMap")]
pub struct Map {
    pub map: Arc<DexterityMap>,
}

/// Python's `json.loads` of a serialisable value (headers become plain dicts).
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(value_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Directions of the axis task when `directions` is not given (the CLI's default).
const DEFAULT_DIRECTIONS: usize = 100;

/// The attitude set of the pose task when `attitudes` is not given (the CLI's default).
const DEFAULT_ATTITUDES: &str = "euler:72";

/// The targets of `task` from the `attitudes` and `directions` keywords, with the
/// CLI's checks and messages (keywords in place of its flags).
fn targets(task: &str, attitudes: Option<&str>, directions: Option<usize>) -> PyResult<AttitudeSet> {
    if !TASKS.contains(&task) {
        return Err(value_error(format!(
            "task `{task}`: expected one of {}",
            TASKS.join(", ")
        )));
    }
    if let Some(n) = directions
        && task != "axis"
    {
        return Err(value_error(format!(
            "directions {n}: only task axis has directions (the pose task takes attitudes)"
        )));
    }
    match (task, attitudes) {
        ("axis", Some(spec)) => Err(value_error(format!(
            "attitudes {spec}: task axis takes directions=N, not attitudes"
        ))),
        ("axis", None) => {
            let n = directions.unwrap_or(DEFAULT_DIRECTIONS);
            AttitudeSet::directions(n).map_err(|e| value_error(format!("directions {n}: {e}")))
        }
        ("position", Some(_)) => Err(value_error("task position tests no attitudes: drop attitudes")),
        ("position", None) => Ok(AttitudeSet::position()),
        (_, spec) => {
            let spec = spec.unwrap_or(DEFAULT_ATTITUDES);
            let set = AttitudeSet::parse(spec).map_err(|e| value_error(format!("attitudes {spec}: {e}")))?;
            if set.task() != Task::Pose {
                return Err(value_error(format!(
                    "attitudes {spec}: not an attitude set of the pose task (use euler:DEG or uniform:N)"
                )));
            }
            Ok(set)
        }
    }
}

/// The solver named by an `ik=` argument: "auto", "analytic" or "numeric".
pub(crate) fn ik_method(ik: &str) -> PyResult<IkMethod> {
    match ik {
        "auto" => Ok(IkMethod::Auto),
        "analytic" => Ok(IkMethod::Analytic),
        "numeric" => Ok(IkMethod::Numeric),
        m => Err(value_error(format!("ik `{m}`: expected auto, analytic or numeric"))),
    }
}

/// The map settings from the keyword arguments, with the CLI's checks and messages.
#[allow(clippy::too_many_arguments)]
fn settings(
    voxel: f64,
    attitudes: Option<&str>,
    directions: Option<usize>,
    samples: usize,
    seed: u64,
    task: &str,
    workspace: &str,
    ik: &str,
    exhaustive: bool,
) -> PyResult<MapSettings> {
    let method = ik_method(ik)?;
    let workspace = match workspace {
        "filled" => WorkspaceMode::Filled,
        "sampled" => WorkspaceMode::Sampled,
        w => return Err(value_error(format!("workspace `{w}`: expected filled or sampled"))),
    };
    let attitudes = targets(task, attitudes, directions)?;
    let voxel =
        VoxelSize::new(voxel).map_err(|_| value_error(format!("voxel {voxel}: must be a finite length > 0 (m)")))?;
    if samples == 0 {
        return Err(value_error("samples 0: need at least one Monte Carlo sample"));
    }
    Ok(MapSettings {
        voxel,
        attitudes,
        samples,
        workspace,
        seed,
        effort: if exhaustive {
            MapEffort::Exhaustive
        } else {
            MapEffort::Fast
        },
        ik: MapSettings::default_ik(),
        method,
    })
}

#[pymethods]
impl Map {
    /// Builds the map of `robot` (already locked, for a failed arm) on all cores without
    /// the GIL. `progress`: `False`, `True` (a bar on `sys.stderr`) or a callable
    /// `f(stage, done, total)`. Ctrl-C interrupts the build (`KeyboardInterrupt`).
    #[staticmethod]
    #[pyo3(signature = (robot, voxel=1.0, attitudes=None, samples=200_000, seed=1, task="pose", workspace="filled", progress=None, exhaustive=false, directions=None, ik="auto"))]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        robot: &Robot,
        voxel: f64,
        attitudes: Option<&str>,
        samples: usize,
        seed: u64,
        task: &str,
        workspace: &str,
        progress: Option<&Bound<'_, PyAny>>,
        exhaustive: bool,
        directions: Option<usize>,
        ik: &str,
    ) -> PyResult<Map> {
        let settings = settings(
            voxel, attitudes, directions, samples, seed, task, workspace, ik, exhaustive,
        )?;
        let display = match progress {
            Some(p) => Display::from_arg(p)?,
            None => Display::Quiet,
        };
        let model = &*robot.model;
        // As `dexspace map` prints it: a task the free joints cannot meet.
        let spell = |t: Task| format!("task=\"{}\"", t.name());
        if let Some(warning) = dexterity::task_warning(model, settings.attitudes.task(), spell) {
            let message = std::ffi::CString::new(format!("DexterityMap.build: {warning}"))
                .map_err(|e| value_error(e.to_string()))?;
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)?;
        }
        let monitor = Monitor::default();
        let map = run_interruptible(py, &monitor, &display, || dexterity::build(model, &settings, &monitor))?
            .map_err(value_error)?;
        Ok(Map { map: Arc::new(map) })
    }

    /// Reads a `.dexmap` file written by `save` or by `dexspace map`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Map> {
        require_file(&path, "map file")?;
        let bytes = std::fs::read(&path)
            .map_err(|e| io_error(&path, &e, format!("{}: cannot read map: {e}", path.display())))?;
        let map = mapfile::from_bytes(&bytes, &path).map_err(value_error)?;
        Ok(Map { map: Arc::new(map) })
    }

    /// Writes the map atomically as a `.dexmap` file (the CLI's format).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        require_parent_dir(&path)?;
        mapfile::save(&self.map, &path).map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
    }

    /// Cube side (m).
    #[getter]
    fn voxel(&self) -> f64 {
        self.map.voxel()
    }

    /// The header (robot, fingerprint, locks, settings) as a dict.
    #[getter]
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.map.header())
    }

    /// Build statistics (seconds, IK queries, …) as a dict.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, self.map.stats())
    }

    /// Cube centres `(N, 3)` (m), in the map's cell order.
    #[getter]
    fn centres<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = &self.map;
        Array2::from_shape_fn((m.len(), 3), |(n, c)| m.centre(m.cells()[n].key)[c]).into_pyarray(py)
    }

    /// Integer cube keys `(N, 3)`: centre = key · voxel.
    #[getter]
    fn keys<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i32>> {
        let cells = self.map.cells();
        Array2::from_shape_fn((cells.len(), 3), |(n, c)| {
            let k = cells[n].key;
            [k.i, k.j, k.k][c]
        })
        .into_pyarray(py)
    }

    /// Dexterity `(N,)` in [0, 1]: reached attitudes / attitudes.
    #[getter]
    fn dexterity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_shape_fn(self.map.len(), |n| self.map.cell_dexterity(n)).into_pyarray(py)
    }

    /// `(N, K)` bool: attitude `a` reached at cube `n`.
    #[getter]
    fn reached<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let m = &self.map;
        Array2::from_shape_fn((m.len(), m.attitude_count()), |(n, a)| {
            m.cell_bits(n)[a / 64] >> (a % 64) & 1 == 1
        })
        .into_pyarray(py)
    }

    /// The attitudes `(K, 3, 3)` (`world_from_tool` rotations) tested at every cube.
    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let r = self.map.attitudes().rotations();
        Ok(Array3::from_shape_fn((r.len(), 3, 3), |(a, i, j)| r[a].matrix()[(i, j)]).into_pyarray(py))
    }

    /// The tool z axes `(K, 3)` of the targets (world frame): for a map of the axis
    /// task, its directions.
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let r = self.map.attitudes().rotations();
        Array2::from_shape_fn((r.len(), 3), |(a, i)| r[a].matrix()[(i, 2)]).into_pyarray(py)
    }

    /// The map's task: `pose`, `axis` or `position`.
    #[getter]
    fn task(&self) -> &'static str {
        self.map.header().task.name()
    }

    /// Dexterity at `points` `(M, 3)` (m): `(M,)`, NaN outside the map's workspace
    /// cubes. A single point `(3,)` gives a float.
    fn query<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let array = float_array(points, "query: points")?;
        let view = array.as_array();
        require_finite(&view, "query: points")?;
        let map = &*self.map;
        let d = |p: &[f64]| {
            map.dexterity(map.key_at_point(&Vector3::new(p[0], p[1], p[2])))
                .unwrap_or(f64::NAN)
        };
        if let Ok(p) = view.view().into_dimensionality::<Ix1>()
            && p.len() == 3
        {
            return Ok(d(&p.to_vec()).into_pyobject(py)?.into_any());
        }
        let rows = view
            .view()
            .into_dimensionality::<Ix2>()
            .ok()
            .filter(|r| r.ncols() == 3)
            .ok_or_else(|| {
                value_error(format!(
                    "query: points: expected shape (M, 3) or (3,), got {:?}",
                    view.shape()
                ))
            })?;
        let flat: Vec<f64> = rows.iter().copied().collect();
        let out: Vec<f64> = if flat.len() / 3 >= PARALLEL_POINTS {
            py.detach(|| flat.par_chunks_exact(3).map(d).collect())
        } else {
            flat.chunks_exact(3).map(d).collect()
        };
        Ok(Array1::from(out).into_pyarray(py).into_any())
    }

    /// Number of workspace cubes.
    fn __len__(&self) -> usize {
        self.map.len()
    }

    /// Number of attitudes `K`.
    #[getter]
    fn attitude_count(&self) -> usize {
        self.map.attitude_count()
    }

    /// Mean dexterity over the workspace cubes.
    #[getter]
    fn mean_dexterity(&self) -> f64 {
        self.map.mean_dexterity()
    }

    fn __repr__(&self) -> String {
        let h = self.map.header();
        format!(
            "DexterityMap(robot='{}', dof={}, voxel={}, attitudes='{}', cubes={}, mean_dexterity={:.4})",
            h.robot,
            h.dof,
            h.voxel.get(),
            h.attitudes,
            self.map.len(),
            self.map.mean_dexterity()
        )
    }
}

/// The model `map` was built for, from `robot`: that model itself, or the healthy robot
/// it was locked from (the map's locks are then applied to it).
pub fn map_model(map: &DexterityMap, robot: &Robot) -> PyResult<Arc<Model>> {
    if map.built_from(&robot.model) {
        return Ok(robot.model.clone());
    }
    if robot.model.locks().is_empty()
        && let Ok(model) = map.model_from(&robot.model)
    {
        return Ok(Arc::new(model));
    }
    Err(value_error(MapError::WrongModel {
        map: map.header().model_fingerprint,
        model: format!("{:016x}", robot.model.fingerprint()),
        robot: format!(
            "{} ({})",
            robot.model.name(),
            dexspace::fault::describe_locks(&robot.model)
        ),
    }))
}
