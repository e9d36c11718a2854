//! The viewer in notebooks: `view`, `DexterityMap.show`, `Plan.show` and
//! `Trajectory.show` give a `Viewer` holding the page `dexspace view` writes (the
//! library's `view` module: one self-contained HTML document, three.js inlined). Its
//! `_repr_html_` puts the page in an iframe `srcdoc`, so Jupyter, VS Code and
//! nbconvert's HTML draw it with no server and no network.

use crate::errors::{require_parent_dir, value_error};
use crate::map::Map;
use crate::plan::{Plan, Trajectory, waypoints};
use dexspace::collision::CollisionRequest;
use dexspace::dexterity::DexterityMap;
use dexspace::io::policy::{Outputs, Sink};
use dexspace::view::{ArmTrajectory, CollisionView, PlanPath, ViewerInput, render_html};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// Height of the viewer's iframe in a notebook cell (CSS px); its width is the cell's.
pub const IFRAME_HEIGHT_PX: u32 = 600;

/// A viewer page: `html` is the self-contained document; a notebook shows it in the
/// cell (`_repr_html_`), `save` writes it as `dexspace view --out` does.
#[pyclass(frozen, module = "dexspace", name = "Viewer")]
pub struct Viewer {
    html: String,
    title: String,
}

#[pymethods]
impl Viewer {
    /// The page: one self-contained HTML document (three.js and the data inlined),
    /// the same as `dexspace view` writes. World frame, metres; angles in degrees.
    #[getter]
    fn html(&self) -> &str {
        &self.html
    }

    /// The page's heading, e.g. `paper-7r, joint 6 locked at 149°`.
    #[getter]
    fn title(&self) -> &str {
        &self.title
    }

    /// The page in an iframe (`srcdoc`, escaped for the attribute; 100 % wide,
    /// 600 px high), as notebooks draw it in the cell: no server, no network.
    fn _repr_html_(&self) -> String {
        format!(
            "<iframe srcdoc=\"{}\" title=\"dexspace viewer: {}\" style=\"width: 100%; height: {IFRAME_HEIGHT_PX}px; border: 0\"></iframe>",
            attribute_escape(&self.html),
            attribute_escape(&self.title)
        )
    }

    /// Writes the page to `path` (.html) atomically, over any file already there.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        require_parent_dir(&path)?;
        Outputs::overwriting()
            .write_atomic(&path, |w| w.write_all(self.html.as_bytes()))
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!("Viewer(title='{}', bytes={})", self.title, self.html.len())
    }
}

/// `text` safe inside a double-quoted HTML attribute: `&` first, then the quotes and
/// angle brackets (the HTML standard's escapes).
fn attribute_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            _ => out.push(c),
        }
    }
    out
}

/// `robot, joint 6 locked at 149°`: the map header's robot and locks.
fn map_title(map: &DexterityMap) -> String {
    let header = map.header();
    format!("{}, {}", header.robot, dexspace::fault::describe(&header.locks))
}

/// The drawing of trajectory `t`, which must be of `map`'s arm.
fn arm_trajectory(map: &DexterityMap, t: &Trajectory) -> PyResult<ArmTrajectory> {
    if !map.built_from(&t.model) {
        return Err(value_error(format!(
            "view: trajectory: of {} ({}), not of the map's arm ({}, {})",
            t.model.name(),
            dexspace::fault::describe_locks(&t.model),
            map.robot(),
            dexspace::fault::describe(&map.header().locks)
        )));
    }
    ArmTrajectory::from_follow(&t.healthy, &t.model, "trajectory", &t.result)
        .map_err(|e| value_error(format!("view: {e}")))
}

/// The plans of `plans=`: a sequence (named `plan 1`, `plan 2`, …) or a dict
/// `{name: plan}`, each a `Plan` or points `(P, 3)`.
fn plan_paths(plans: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<PlanPath>> {
    let Some(plans) = plans else {
        return Ok(Vec::new());
    };
    if let Ok(dict) = plans.cast::<PyDict>() {
        return dict
            .iter()
            .map(|(name, p)| {
                let name: String = name
                    .extract()
                    .map_err(|_| value_error("view: plans: dict keys must be names (str)"))?;
                let points = waypoints(&p, &format!("view: plans[{name:?}]"))?;
                Ok(PlanPath { name, points })
            })
            .collect();
    }
    if plans.is_instance_of::<PyString>() || plans.cast::<Plan>().is_ok() {
        return Err(value_error(
            "view: plans: expected a list of plans (or a dict {name: plan}), e.g. plans=[p]",
        ));
    }
    plans
        .try_iter()
        .map_err(|_| value_error("view: plans: expected a list of plans (or a dict {name: plan})"))?
        .enumerate()
        .map(|(i, p)| {
            let points = waypoints(&p?, &format!("view: plans[{i}]"))?;
            Ok(PlanPath {
                name: format!("plan {}", i + 1),
                points,
            })
        })
        .collect()
}

/// The viewer page of `map` with `plans` and the arm along `trajectory`.
pub fn viewer(
    py: Python<'_>,
    map: &DexterityMap,
    plans: Vec<PlanPath>,
    trajectory: Option<&Trajectory>,
    title: Option<String>,
    collision: Option<CollisionView>,
) -> PyResult<Viewer> {
    let trajectory = trajectory.map(|t| arm_trajectory(map, t)).transpose()?;
    let title = title.unwrap_or_else(|| map_title(map));
    let input = ViewerInput {
        map,
        title: title.clone(),
        plans,
        trajectory,
        colour_by_quality: false,
        collision,
    };
    let html = py
        .detach(|| render_html(&input))
        .map_err(|e| value_error(format!("view: {e}")))?;
    Ok(Viewer { html, title })
}

/// The viewer of map `m` (the page `dexspace view` writes) with `plans` drawn over it
/// (a list of `Plan`s or points `(P, 3)` in m, or a dict `{name: plan}`) and the arm
/// along `trajectory` (a `Trajectory` of the map's arm), and the obstacles of the scene
/// file `scene` and of a floor at height `floor` (m; world frame, docs/collision.md).
/// A notebook draws the result in the cell; `.html` is the page, `.save(path)` writes it.
#[pyfunction]
#[pyo3(signature = (m, plans=None, trajectory=None, *, title=None, scene=None, floor=None))]
pub fn view(
    py: Python<'_>,
    m: &Map,
    plans: Option<&Bound<'_, PyAny>>,
    trajectory: Option<&Trajectory>,
    title: Option<String>,
    scene: Option<String>,
    floor: Option<f64>,
) -> PyResult<Viewer> {
    let request = CollisionRequest {
        scene: scene.map(PathBuf::from),
        floor,
        ..CollisionRequest::default()
    };
    let obstacles = request.load_scene().map_err(|e| value_error(format!("view: {e}")))?;
    // Obstacles only: the link shapes need the robot file, which a map does not hold.
    let collision = (!obstacles.obstacles().is_empty()).then_some(CollisionView {
        geometry: None,
        arm: None,
        scene: obstacles,
    });
    viewer(py, &m.map, plan_paths(plans)?, trajectory, title, collision)
}
