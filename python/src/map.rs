//! `DexterityMap`: build, save, load, arrays and point queries.

use crate::arrays::{float_array, require_finite};
use crate::collision::CollisionKw;
use crate::errors::{named, require_file, require_parent_dir, value_error};
use crate::progress::{Display, Monitor, run_interruptible};
use crate::robot::Robot;
use dexspace::attitude::Task;
use dexspace::collision::Checker;
use dexspace::dexterity::mapfile;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapError, MapRequest};
use dexspace::formats::plan_csv;
use dexspace::io::policy::Outputs;
use dexspace::math::Vector3;
use dexspace::memory::MemoryLimit;
use dexspace::model::Model;
use dexspace::request::{self, RequestError};
use numpy::ndarray::{Array1, Array2, Array3, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyAny;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Queries of at least this many points run without the GIL on all cores.
const PARALLEL_POINTS: usize = 16_384;

/// A dexterity map: per workspace cube of side `voxel` (m), the attitudes reached at its centre.
#[pyclass(frozen, module = "dexspace", name = "DexterityMap")]
pub struct Map {
    pub map: Arc<DexterityMap>,
}

/// Python's `json.loads` of a serialisable value (headers become plain dicts).
pub fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(value_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The map request of the keyword arguments, each parsed and checked by the library
/// as the CLI's flags are.
#[allow(clippy::too_many_arguments)]
fn request(
    voxel: f64,
    attitudes: &str,
    samples: i64,
    seed: i64,
    workspace: &str,
    ik: &str,
    exhaustive: bool,
    max_memory: Option<&Bound<'_, PyAny>>,
    collision: Option<Arc<Checker>>,
) -> PyResult<MapRequest> {
    let checked = |e: RequestError| value_error(e.python_line());
    // Python ints are signed: a negative count is a ValueError naming its keyword,
    // not PyO3's OverflowError for an unsigned parameter.
    let samples = usize::try_from(samples).map_err(|_| {
        checked(RequestError::new(
            "samples",
            samples,
            "need at least one Monte Carlo sample",
        ))
    })?;
    let seed =
        u64::try_from(seed).map_err(|_| checked(RequestError::new("seed", seed, "must be a whole number ≥ 0")))?;
    Ok(MapRequest {
        voxel: request::voxel(voxel).map_err(checked)?,
        attitudes: request::attitudes(attitudes).map_err(checked)?,
        samples: request::samples(samples).map_err(checked)?,
        seed,
        workspace: named(workspace, "workspace")?,
        effort: if exhaustive {
            MapEffort::Exhaustive
        } else {
            MapEffort::Fast
        },
        ik: named(ik, "ik")?,
        max_memory: memory_limit(max_memory)?,
        collision,
    })
}

/// `max_memory=`: `None` (the available memory), a size as text (`"2G"`, `"512M"`)
/// or a whole number of bytes ≥ 1.
fn memory_limit(value: Option<&Bound<'_, PyAny>>) -> PyResult<MemoryLimit> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(MemoryLimit::Available);
    };
    if let Ok(text) = value.extract::<String>() {
        return request::max_memory(&text).map_err(|e| value_error(e.python_line()));
    }
    match value.extract::<i128>() {
        Ok(bytes) if bytes >= 1 => Ok(MemoryLimit::Bytes(u64::try_from(bytes).unwrap_or(u64::MAX))),
        Ok(bytes) => Err(value_error(format!("max_memory {bytes}: must be at least 1 byte"))),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(
            "max_memory: expected a size such as \"2G\" or a whole number of bytes",
        )),
    }
}

#[pymethods]
impl Map {
    /// Builds the map of `robot` (already locked, for a failed arm) on all cores without
    /// the GIL. `progress`: `False`, `True` (a bar on `sys.stderr`) or a callable
    /// `f(stage, done, total)`. Ctrl-C interrupts the build (`KeyboardInterrupt`).
    /// `collision`, `scene`, `floor`, `srdf`: the collision checks, as `map --collision
    /// --scene --floor --srdf` (docs/collision.md): a pair counts only with a
    /// collision-free solution.
    #[staticmethod]
    #[pyo3(signature = (robot, voxel=dexterity::DEFAULT_VOXEL, attitudes=dexterity::DEFAULT_ATTITUDES, samples=dexterity::DEFAULT_SAMPLES as i64, seed=1, workspace="filled", progress=None, exhaustive=false, ik="auto", max_memory=None, *, collision=None, scene=None, floor=None, srdf=None))]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        robot: &Robot,
        voxel: f64,
        attitudes: &str,
        samples: i64,
        seed: i64,
        workspace: &str,
        progress: Option<&Bound<'_, PyAny>>,
        exhaustive: bool,
        ik: &str,
        max_memory: Option<&Bound<'_, PyAny>>,
        collision: Option<String>,
        scene: Option<PathBuf>,
        floor: Option<f64>,
        srdf: Option<PathBuf>,
    ) -> PyResult<Map> {
        let model = &*robot.model;
        let checks = CollisionKw::new(collision, scene, floor, srdf);
        let checker = checks.checker(robot, "DexterityMap.build")?;
        let request = request(
            voxel, attitudes, samples, seed, workspace, ik, exhaustive, max_memory, checker,
        )?;
        let settings = request.settings_for(model).map_err(|e| value_error(e.python_line()))?;
        // Refused before anything is allocated when the estimate exceeds max_memory.
        request.check_memory(model).map_err(|r| value_error(r.python_line()))?;
        let display = match progress {
            Some(p) => Display::from_arg(p)?,
            None => Display::Quiet,
        };
        // As `dexspace map` prints it: a task the free joints cannot meet.
        let spell = |t: Task| format!("attitudes=\"{}\"", t.attitudes_hint());
        if let Some(warning) = dexterity::task_warning(model, settings.attitudes.task(), spell) {
            let message = std::ffi::CString::new(format!("DexterityMap.build: {warning}"))
                .map_err(|e| value_error(e.to_string()))?;
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)?;
        }
        let monitor = Monitor::default();
        let limit = request.max_memory;
        let map = run_interruptible(py, &monitor, &display, || {
            dexterity::build_within(model, &settings, limit, &monitor)
        })?
        .map_err(|e| match e {
            MapError::Memory(r) => value_error(r.python_line()),
            e => value_error(e),
        })?;
        Ok(Map { map: Arc::new(map) })
    }

    /// Reads a `.dexmap` file written by `save` or by `dexspace map`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Map> {
        require_file(&path, "map file")?;
        // Through the input policy, as the CLI reads it: size-bounded, and a FIFO or
        // device is never waited on (a directory, /dev/zero or a FIFO is a ValueError).
        let map = mapfile::load(&path).map_err(value_error)?;
        Ok(Map { map: Arc::new(map) })
    }

    /// Writes the map atomically as a `.dexmap` file (the CLI's format), over any
    /// file already there, as `numpy.save` does.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        require_parent_dir(&path)?;
        mapfile::save(&self.map, &path, &Outputs::overwriting())
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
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

    /// Per cube, the attitudes reached kinematically but blocked by collision `(N,)`, in
    /// the map's cell order; `None` for a map built without collision checks.
    #[getter]
    fn blocked<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u32>>> {
        self.map.blocked().map(|b| Array1::from(b.to_vec()).into_pyarray(py))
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

    /// `(N, 4)` float64, one row per workspace cube in the map's cell order (cubes of
    /// D = 0 included): columns `x, y, z` (cube centre, m, world frame) and `D` (0–1);
    /// the rows of `dexspace export` (CSV header `x,y,z,D`, `.npy` N×4 float64).
    fn to_numpy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        table(py, &self.map)
    }

    /// `to_numpy()` as a `pandas.DataFrame` with columns `x, y, z` (m) and `D`. Needs
    /// pandas (an optional dependency: `pip install pandas`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            let missing = pyo3::exceptions::PyImportError::new_err(
                "DexterityMap.to_pandas needs pandas, an optional dependency: pip install pandas \
                 (or use to_numpy(), columns x, y, z, D)",
            );
            missing.set_cause(py, Some(e));
            missing
        })?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("columns", plan_csv::COLUMNS.to_vec())?;
        pandas
            .getattr("DataFrame")?
            .call((table(py, &self.map),), Some(&kwargs))
    }

    /// The viewer of this map: the page `dexspace view` writes, drawn in a notebook
    /// cell (see `view`, which also draws plans and a trajectory).
    fn show(&self, py: Python<'_>) -> PyResult<crate::view::Viewer> {
        crate::view::viewer(py, &self.map, Vec::new(), None, None, None)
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

/// The `x, y, z, D` table of `map` (`to_numpy`).
fn table<'py>(py: Python<'py>, map: &DexterityMap) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<f64> = map.points().flat_map(|(p, d)| [p[0], p[1], p[2], d]).collect();
    Array2::from_shape_vec((map.len(), 4), rows)
        .expect("N × 4")
        .into_pyarray(py)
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
