//! `Robot`: a loaded (possibly locked) serial chain with FK and IK.

use crate::arrays::{float_array, pose_from_matrix, require_finite, write_pose};
use crate::errors::{named, not_found, value_error};
use crate::progress::{Display, Monitor, run_interruptible};
use dexspace::attitude::Task;
use dexspace::collision::PackageResolver;
use dexspace::fault::{self, LockedJoint};
use dexspace::ik::{IkOptions, IkSolver, TaskMask};
use dexspace::kinematics::measures::{TaskRows, measures};
use dexspace::kinematics::tool_pose;
use dexspace::math::Pose;
use dexspace::model::xacro::{self, XacroOptions};
use dexspace::model::{JointKind, Model, ModelError};
use numpy::ndarray::{Array1, Array2, Array3, ArrayView2, ArrayViewD, Axis, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Batches of at least this many rows are evaluated on all cores.
const PARALLEL_ROWS: usize = 8192;

/// Slack (rad or m) on joint limits for configurations given by a user, as on the CLI.
const LIMIT_SLACK: f64 = 1e-9;

/// A serial-chain robot (SI units: metres, radians). Immutable; `lock` returns a new robot.
#[pyclass(frozen, module = "dexspace", name = "Robot")]
pub struct Robot {
    pub model: Arc<Model>,
    /// The robot as loaded, without locks: `model` itself, or the robot it was locked
    /// from (the viewer draws an arm's locked joints on it).
    pub healthy: Arc<Model>,
    /// Where it was loaded from: its collision geometry is read from there.
    pub origin: Arc<Origin>,
}

/// The robot file a `Robot` was loaded from and the package folders its mesh paths
/// resolve through (`packages=`).
#[derive(Debug)]
pub struct Origin {
    /// The built-in name or the path, as given to `Robot.load`.
    pub robot: String,
    pub resolver: PackageResolver,
}

/// `ModelError` as a Python exception: missing files are `FileNotFoundError`.
pub fn model_error(robot: &str, e: ModelError) -> PyErr {
    match &e {
        ModelError::Input(dexspace::io::IoError::File { path, .. }) if !Path::new(path).exists() => {
            not_found(Path::new(path), &e)
        }
        ModelError::UnknownRobot(_) if robot.contains(std::path::MAIN_SEPARATOR) => not_found(Path::new(robot), &e),
        _ => value_error(e),
    }
}

/// Loads a robot as the CLI does: `base_link`/`tip_link` only for `.urdf` and
/// `.xacro` files; a `.xacro` file expanded with `xacro` (arguments, package folders).
pub fn load_model(
    robot: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    xacro: Option<&XacroOptions>,
) -> PyResult<Model> {
    let is_urdf = robot.to_ascii_lowercase().ends_with(".urdf");
    let is_xacro = xacro::is_xacro(robot);
    if (base_link.is_some() || tip_link.is_some()) && !is_urdf && !is_xacro {
        return Err(value_error(format!(
            "base_link/tip_link apply only to .urdf robots and .xacro files, not `{robot}`"
        )));
    }
    if xacro.is_some() && !is_xacro {
        return Err(value_error(format!(
            "xacro_args apply only to .xacro files, packages to .urdf and .xacro files, not `{robot}`"
        )));
    }
    let model = if is_urdf {
        dexspace::model::urdf::load_urdf(Path::new(robot), base_link, tip_link)
    } else if is_xacro {
        let defaults = XacroOptions::default();
        xacro::load_xacro(Path::new(robot), xacro.unwrap_or(&defaults), base_link, tip_link)
    } else {
        Model::load(robot)
    };
    model.map_err(|e| model_error(robot, e))
}

/// The expander's options from `xacro_args={NAME: value}` (values as `str()`) and
/// `packages={NAME: folder}`; `None` when neither is given.
fn xacro_options(
    args: Option<&Bound<'_, PyDict>>,
    packages: Option<&Bound<'_, PyDict>>,
) -> PyResult<Option<XacroOptions>> {
    if args.is_none() && packages.is_none() {
        return Ok(None);
    }
    let mut opts = XacroOptions::default();
    for (k, v) in args.into_iter().flat_map(|d| d.iter()) {
        let name: String = k
            .extract()
            .map_err(|_| value_error("xacro_args: names must be strings"))?;
        opts.args.insert(name, v.str()?.to_string());
    }
    for (k, v) in packages.into_iter().flat_map(|d| d.iter()) {
        let name: String = k
            .extract()
            .map_err(|_| value_error("packages: names must be strings"))?;
        let dir: PathBuf = v
            .extract()
            .map_err(|_| value_error(format!("packages: `{name}`: expected a folder (str or os.PathLike)")))?;
        opts.packages.insert(name, dir);
    }
    Ok(Some(opts))
}

/// A robot name or path given as `str` or `os.PathLike`.
fn robot_text(robot: &Bound<'_, PyAny>) -> PyResult<String> {
    if robot.is_instance_of::<PyString>() {
        return robot.extract();
    }
    let path: PathBuf = robot
        .extract()
        .map_err(|_| value_error("robot: expected a built-in name or a path to a .toml, .urdf or .xacro file"))?;
    Ok(path.to_string_lossy().into_owned())
}

impl Robot {
    /// A robot as loaded (no locks yet): its own healthy robot.
    pub fn new(model: Model, origin: Origin) -> Robot {
        let model = Arc::new(model);
        Robot {
            healthy: model.clone(),
            model,
            origin: Arc::new(origin),
        }
    }

    /// Checks one joint vector (length, finite, limits) with the CLI's message.
    fn check_q(&self, q: &[f64], what: &str) -> PyResult<()> {
        self.model
            .check_configuration(q, LIMIT_SLACK)
            .map_err(|e| value_error(format!("{what}: {e}")))
    }

    /// One joint vector from `value` (shape `(n,)`).
    pub fn joint_vector(&self, value: &ArrayViewD<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
        let q = value.view().into_dimensionality::<Ix1>().map_err(|_| {
            value_error(format!(
                "{what}: expected shape ({},), got {:?}",
                self.model.dof(),
                value.shape()
            ))
        })?;
        Ok(q.to_vec())
    }

    fn lock_one(&self, key: &Bound<'_, PyAny>, value: &Bound<'_, PyAny>) -> PyResult<LockedJoint> {
        let model = &self.model;
        let reference: String = if let Ok(k) = key.extract::<i64>() {
            k.to_string()
        } else if key.is_instance_of::<PyString>() {
            key.extract()?
        } else {
            return Err(value_error(format!(
                "lock: joint {key}: expected a 1-based joint number or a joint name"
            )));
        };
        let joint = model.resolve_joint(&reference).map_err(|err| {
            if !matches!(err, dexspace::model::JointRefError::Unknown { .. }) {
                return value_error(format!("lock: {err}"));
            }
            let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
            value_error(format!(
                "lock: unknown joint `{}` (robot `{}` has joints 1..={} named {}{})",
                reference.trim(),
                model.name(),
                model.source_dof(),
                names.join(", "),
                if model.locks().is_empty() { "" } else { " free" }
            ))
        })?;
        let value: f64 = value.extract().map_err(|_| {
            value_error(format!(
                "lock: joint `{reference}`: value {value} is not a number (rad, or m for prismatic joints)"
            ))
        })?;
        LockedJoint::new(model, model.joints()[joint].source_index, value).map_err(value_error)
    }
}

#[pymethods]
impl Robot {
    /// Loads a built-in robot (`paper-7r`, `ur5`, `panda`) or a `.toml` / `.urdf` /
    /// `.xacro` file; a xacro file is expanded with `xacro_args` (`$(arg NAME)`) and
    /// `packages` (`$(find NAME)` folders; others are searched above the file).
    #[staticmethod]
    #[pyo3(signature = (robot, *, tip_link=None, base_link=None, xacro_args=None, packages=None))]
    fn load(
        robot: &Bound<'_, PyAny>,
        tip_link: Option<&str>,
        base_link: Option<&str>,
        xacro_args: Option<&Bound<'_, PyDict>>,
        packages: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Robot> {
        let text = robot_text(robot)?;
        // `packages=` also resolves a URDF's `package://` mesh paths.
        let is_urdf = text.to_ascii_lowercase().ends_with(".urdf");
        let xacro = xacro_options(xacro_args, packages)?;
        let expander = if is_urdf && xacro_args.is_none() {
            None
        } else {
            xacro.as_ref()
        };
        let model = load_model(&text, base_link, tip_link, expander)?;
        let mut resolver = PackageResolver::new();
        for (name, dir) in xacro.iter().flat_map(|x| x.packages.iter()) {
            resolver.add(name, dir);
        }
        Ok(Robot::new(model, Origin { robot: text, resolver }))
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Number of free joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Number of joints of the robot file, locked ones included.
    #[getter]
    fn source_dof(&self) -> usize {
        self.model.source_dof()
    }

    /// Why a URDF chain ends where it does when a gripper chose its tip (e.g. `chain
    /// ends at panda_hand: 2 finger branches (panda_finger_joint2 mimics
    /// panda_finger_joint1)`), else `None`.
    #[getter]
    fn chain(&self) -> Option<&str> {
        self.model.chain_note()
    }

    /// Names of the free joints, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// 1-based numbers (robot-file numbering) of the free joints.
    #[getter]
    fn joint_numbers(&self) -> Vec<usize> {
        self.model.joints().iter().map(|j| j.source_index + 1).collect()
    }

    /// `True` per free joint that is prismatic (value in m) rather than revolute (rad).
    #[getter]
    fn prismatic(&self) -> Vec<bool> {
        self.model
            .joints()
            .iter()
            .map(|j| j.kind == JointKind::Prismatic)
            .collect()
    }

    /// Joint limits `(n, 2)`: lower, upper (rad, or m for prismatic joints).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let j = self.model.joints();
        Array2::from_shape_fn(
            (j.len(), 2),
            |(i, c)| if c == 0 { j[i].limits.lower } else { j[i].limits.upper },
        )
        .into_pyarray(py)
    }

    /// Locked joints: `{joint number (1-based): value (rad or m)}`.
    #[getter]
    fn locks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for l in self.model.locks() {
            d.set_item(l.number(), l.value())?;
        }
        Ok(d)
    }

    /// Named configurations of the free joints: `{name: (n,)}` (rad, or m for
    /// prismatic joints).
    #[getter]
    fn configurations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for c in self.model.configurations() {
            d.set_item(&c.name, Array1::from(c.q.clone()).into_pyarray(py))?;
        }
        Ok(d)
    }

    /// Tool pose(s) `world_from_tool` (world frame, translation in m): `q` `(n,)` (free
    /// joints, rad, or m for prismatic joints) gives `(4, 4)`, `Q` `(m, n)` gives `(m, 4, 4)`.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let array = float_array(q, "fk: q")?;
        let view = array.as_array();
        let model = &*self.model;
        match view.ndim() {
            1 => {
                let q = self.joint_vector(&view, "fk: q")?;
                self.check_q(&q, "fk: q")?;
                let mut out = [0.0; 16];
                write_pose(&tool_pose(model, &q), &mut out);
                // A copy into a numpy-owned array: cheaper than handing over a Vec.
                Ok(ArrayView2::from_shape((4, 4), &out[..])
                    .expect("4 × 4")
                    .into_dyn()
                    .to_pyarray(py))
            }
            2 => {
                let rows = view.view().into_dimensionality::<Ix2>().expect("2-D");
                let (m, n) = rows.dim();
                if n != model.dof() {
                    return Err(value_error(format!(
                        "fk: Q: expected shape (m, {}), got ({m}, {n})",
                        model.dof()
                    )));
                }
                let qs: Vec<f64> = rows.iter().copied().collect();
                // Validate every row; name the first bad one.
                if let Some(i) = qs
                    .chunks_exact(n)
                    .position(|q| model.check_configuration(q, LIMIT_SLACK).is_err())
                {
                    self.check_q(&qs[i * n..(i + 1) * n], &format!("fk: Q[{i}]"))?;
                }
                let mut out = Array3::<f64>::zeros((m, 4, 4));
                let slice = out.as_slice_mut().expect("contiguous");
                let one = |(q, o): (&[f64], &mut [f64])| write_pose(&tool_pose(model, q), o);
                if m >= PARALLEL_ROWS {
                    py.detach(|| qs.par_chunks(n).zip(slice.par_chunks_mut(16)).for_each(one));
                } else {
                    qs.chunks_exact(n).zip(slice.chunks_exact_mut(16)).for_each(one);
                }
                Ok(out.into_dyn().into_pyarray(py))
            }
            _ => Err(value_error(format!(
                "fk: q: expected shape ({0},) or (m, {0}), got {1:?}",
                model.dof(),
                view.shape()
            ))),
        }
    }

    /// The fault-tolerance measures at the free configuration `q` (rad, m for prismatic
    /// joints) on the Jacobian rows `rows` ("all", "position", "orientation" or a list
    /// such as "x,y"): `{"rows", "manipulability", "relative_manipulability" (one per
    /// free joint, NaN where w = 0), "fault_tolerance"}` (docs/fault-tolerance.md).
    #[pyo3(signature = (q, rows="all"))]
    fn measures<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, rows: &str) -> PyResult<Bound<'py, PyDict>> {
        let array = float_array(q, "measures: q")?;
        let q = self.joint_vector(&array.as_array(), "measures: q")?;
        self.check_q(&q, "measures: q")?;
        let rows: TaskRows = rows.parse().map_err(|e| value_error(format!("measures: {e}")))?;
        let m = measures(&self.model, &q, &rows);
        let d = PyDict::new(py);
        d.set_item("rows", m.rows)?;
        d.set_item("manipulability", m.manipulability)?;
        d.set_item("relative_manipulability", m.relative_manipulability.into_pyarray(py))?;
        d.set_item("fault_tolerance", m.fault_tolerance)?;
        Ok(d)
    }

    /// A new robot with the given joints held: `{joint: value}`, joint a 1-based number
    /// (robot-file numbering) or a name, value in rad (m for prismatic joints).
    fn lock(&self, locks: &Bound<'_, PyDict>) -> PyResult<Robot> {
        let locks = locks
            .iter()
            .map(|(k, v)| self.lock_one(&k, &v))
            .collect::<PyResult<Vec<_>>>()?;
        let locked = fault::lock(&self.model, &locks).map_err(value_error)?;
        Ok(Robot {
            model: Arc::new(locked),
            healthy: self.healthy.clone(),
            origin: self.origin.clone(),
        })
    }

    /// The full joint vector of the robot file `(source_dof,)` for free-joint values
    /// `q` `(n,)` (rad, or m for prismatic joints): locked joints at their lock values.
    fn expand<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let array = float_array(q, "expand: q")?;
        let q = self.joint_vector(&array.as_array(), "expand: q")?;
        self.check_q(&q, "expand: q")?;
        Ok(Array1::from(fault::expand_configuration(&self.model, &q)).into_pyarray(py))
    }

    /// Joint values putting the tool at `T` (4×4, m), or `None` if IK does not converge
    /// (tolerances 1e-6 m / 1e-6 rad). Tries `q0` first, then random restarts from `seed`.
    /// `task`: "pose" (all of `T`), "axis" (its position and tool z axis, the roll
    /// free: 5 constraints) or "position".
    #[pyo3(signature = (T, q0=None, seed=0, task="pose"))]
    #[allow(non_snake_case)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        T: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        seed: u64,
        task: &str,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let mask = task_mask(task, "ik")?;
        let target = float_array(T, "ik: T")?;
        let pose = pose_from_matrix(&target.as_array(), "ik: T")?;
        let seeds = self.seeds(q0, None, "ik: q0")?;
        let model = &*self.model;
        let solution = py.detach(|| solve(model, &pose, seeds.first().map(Vec::as_slice), seed, mask))?;
        Ok(solution.map(|q| Array1::from(q).into_pyarray(py)))
    }

    /// IK for each of `Ts` `(m, 4, 4)` on all cores: `(m, n)`, NaN rows where IK does not
    /// converge. Row `i` is `ik(Ts[i], q0, seed + i, task)`; `q0` is `(n,)` or `(m, n)`.
    #[pyo3(signature = (Ts, q0=None, seed=0, task="pose"))]
    #[allow(non_snake_case)]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        Ts: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        seed: u64,
        task: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mask = task_mask(task, "ik_batch")?;
        let targets = float_array(Ts, "ik_batch: Ts")?;
        let view = targets.as_array();
        if view.ndim() != 3 || view.shape()[1..] != [4, 4] {
            return Err(value_error(format!(
                "ik_batch: Ts: expected shape (m, 4, 4), got {:?}",
                view.shape()
            )));
        }
        let poses = view
            .axis_iter(Axis(0))
            .enumerate()
            .map(|(i, t)| pose_from_matrix(&t, &format!("ik_batch: Ts[{i}]")))
            .collect::<PyResult<Vec<Pose>>>()?;
        let m = poses.len();
        let seeds = self.seeds(q0, Some(m), "ik_batch: q0")?;
        let n = self.model.dof();
        let model = &*self.model;
        let monitor = Monitor::default();
        let mut out = vec![f64::NAN; m * n];
        run_interruptible(py, &monitor, &Display::Quiet, || {
            out.par_chunks_mut(n).enumerate().try_for_each(|(i, row)| {
                monitor.check();
                let q0 = seeds.get(if seeds.len() == 1 { 0 } else { i }).map(Vec::as_slice);
                if let Some(q) = solve(model, &poses[i], q0, seed.wrapping_add(i as u64), mask)? {
                    row.copy_from_slice(&q);
                }
                Ok::<(), PyErr>(())
            })
        })??;
        Ok(Array2::from_shape_vec((m, n), out).expect("m × n").into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot('{}', dof={}, {})",
            self.model.name(),
            self.model.dof(),
            fault::describe_locks(&self.model)
        )
    }
}

impl Robot {
    /// IK seeds from `q0`: none, one `(n,)` for every target, or (a batch of `count`
    /// targets) one row per target, `(count, n)`.
    fn seeds(&self, q0: Option<&Bound<'_, PyAny>>, batch: Option<usize>, what: &str) -> PyResult<Vec<Vec<f64>>> {
        let Some(q0) = q0.filter(|q| !q.is_none()) else {
            return Ok(Vec::new());
        };
        let array = float_array(q0, what)?;
        let view = array.as_array();
        require_finite(&view, what)?;
        let n = self.model.dof();
        match view.shape() {
            [k] if *k == n => Ok(vec![view.iter().copied().collect()]),
            [k, j] if Some(*k) == batch && *j == n => Ok(view
                .view()
                .into_dimensionality::<Ix2>()
                .expect("2-D")
                .rows()
                .into_iter()
                .map(|r| r.to_vec())
                .collect()),
            shape => Err(value_error(format!(
                "{what}: expected shape ({n},){}, got {shape:?}",
                batch.map_or(String::new(), |m| format!(" or ({m}, {n})"))
            ))),
        }
    }
}

/// The IK mask of a `task=` argument of `what`: the mask that tracks the task.
fn task_mask(task: &str, what: &str) -> PyResult<TaskMask> {
    Ok(dexspace::trajectory::task_mask(named::<Task>(
        task,
        &format!("{what}: task"),
    )?))
}

/// One IK query with the solver's default options: `Some(q)` when converged.
fn solve(model: &Model, target: &Pose, q0: Option<&[f64]>, seed: u64, mask: TaskMask) -> PyResult<Option<Vec<f64>>> {
    let seeds: Vec<&[f64]> = q0.into_iter().collect();
    let options = IkOptions {
        mask,
        ..IkOptions::default()
    };
    let solution = IkSolver::new(model)
        .solve_seeded(target, &seeds, &options, seed)
        .map_err(value_error)?;
    Ok(solution.converged.then_some(solution.q))
}
