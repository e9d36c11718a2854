//! The interactive 3D viewer: one self-contained HTML file that shows a dexterity map,
//! planned paths and the arm along a trajectory, and opens from `file://` without a
//! network.
//!
//! The page embeds three.js (a minified subset of three 0.187.0, MIT licence, built by
//! `scripts/build-three.sh` into `assets/three/`), the viewer's script and the data.
//! The data is one JSON object whose large arrays are base64 of little-endian float32
//! values or of bitsets, so the paper's maps stay well under a megabyte of data.
//!
//! What the page shows (world frame, metres; angles in degrees):
//! - every workspace cube as a box coloured by its dexterity D with viridis, and a
//!   colour bar; a D-threshold slider and x/y/z cut sliders that hide cubes by their
//!   centre, so the inside of the shell can be seen;
//! - on hover or click, a cube's centre, D, and the attitudes it reaches as Z-Y-X Euler
//!   angles `(alpha, beta, gamma)` (`R = Rz(alpha)·Ry(beta)·Rx(gamma)`); a click also
//!   draws each reached attitude's tool z-axis (approach direction) from the centre;
//! - each plan as a polyline of tubes with its start (green) and goal (red) marked;
//! - the arm at one sample of a trajectory, links as segments between the origins of
//!   consecutive joint frames ([`ArmTrajectory`]), locked joints in red, with a slider
//!   over the samples and the tool path.
//! - with [`CollisionView`] (docs/collision.md): the scene's obstacles (a half-space as a
//!   translucent square of its plane around the view, margins as faint shells) and the
//!   robot's link shapes on their frames, moving with the arm along the trajectory (or at
//!   the default configuration), with toggles. Only such pages carry the collision
//!   script; every other page is byte for byte the page of before.
//!
//! The URL fragment sets the initial state, e.g. `view.html#dmin=0.3&xmax=0&sample=40`
//! (keys `dmin`, `xmin`/`xmax`, `ymin`/`ymax`, `zmin`/`zmax`, `sample`, `pick` a cube
//! index, `click=X,Y` a click at window pixel X, Y). The page reports its state in `<body data-status>`: `ready` once drawn, or
//! `error` with the messages in `#errors`, which tests read.

mod arm;
mod collision;
mod encode;
mod hull;

pub use arm::{ArmSample, ArmTrajectory};
pub use collision::CollisionView;
pub use hull::{MAX_DRAWN_POINTS, hull_triangles};

use crate::attitude::AttitudeSet;
use crate::dexterity::DexterityMap;
use crate::io::IoError;
use crate::io::policy::Sink;
use crate::math::{Real, euler_zyx_from_rotation};
use serde::Serialize;
use std::path::Path;

/// Version of the embedded data object (`format` in the JSON).
pub const VIEWER_DATA_VERSION: u32 = 1;

/// The minified three.js subset (see the module docs).
const THREE_JS: &str = include_str!("../../assets/three/three-viewer.min.js");
/// The page around the data.
const TEMPLATE: &str = include_str!("viewer.html");
/// The viewer's own script.
const VIEWER_JS: &str = include_str!("viewer.js");
/// The collision part's script, put before [`VIEWER_JS`] on pages with collision data.
const COLLISION_JS: &str = include_str!("viewer_collision.js");
/// Lines of [`VIEWER_JS`] ending in this comment are the collision part's hooks: they
/// are dropped from pages without collision data, which stay as they were before it.
const COLLISION_HOOK: &str = " // @collision";

/// Placeholders of [`TEMPLATE`], each present once, in this order.
const SLOT_TITLE: &str = "@TITLE@";
const SLOT_THREE: &str = "/*@THREE@*/";
const SLOT_DATA: &str = "/*@DATA@*/";
const SLOT_VIEWER: &str = "/*@VIEWER@*/";

/// Why a viewer page could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The map's attitude set cannot be rebuilt from its header.
    #[error("map: {0}")]
    Attitudes(String),
    /// A plan is empty or holds non-finite points.
    #[error("plan {0}")]
    Plan(String),
    /// A trajectory does not fit the map's robot.
    #[error("trajectory {0}")]
    Trajectory(String),
    /// Writing the file failed.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// A planned path to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanPath {
    /// A label, e.g. `improved` or the file name.
    pub name: String,
    /// The waypoints in order (world frame, m): start first, goal last.
    pub points: Vec<[Real; 3]>,
}

/// Everything one viewer page shows.
#[derive(Debug, Clone)]
pub struct ViewerInput<'a> {
    /// The map.
    pub map: &'a DexterityMap,
    /// The page's heading, e.g. `paper-7r, joint 6 locked at 149°`.
    pub title: String,
    /// Paths drawn over the map.
    pub plans: Vec<PlanPath>,
    /// The arm along a trajectory, if any.
    pub trajectory: Option<ArmTrajectory>,
    /// Colour the cubes by the map's quality (`map --quality`) instead of D; D still
    /// filters them. Ignored for a map without a quality.
    pub colour_by_quality: bool,
    /// The robot's link shapes and the scene's obstacles, if any (with a trajectory,
    /// the shapes move with the arm).
    pub collision: Option<CollisionView>,
}

#[derive(Serialize)]
struct Payload<'a> {
    format: u32,
    title: &'a str,
    robot: &'a str,
    voxel: Real,
    mean_dexterity: Real,
    /// Lowest and highest cube centre (m).
    bounds: [[Real; 3]; 2],
    /// Viridis at equally spaced D from 0 to 1, `#rrggbb`.
    colormap: Vec<String>,
    attitudes: AttitudesPayload,
    cubes: CubesPayload,
    plans: Vec<PlanPayload<'a>>,
    trajectory: Option<TrajectoryPayload<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    collision: Option<collision::CollisionPayload>,
}

#[derive(Serialize)]
struct AttitudesPayload {
    spec: String,
    count: usize,
    /// `alpha, beta, gamma` per attitude (deg), float32.
    euler_deg: String,
    /// The tool z-axis per attitude (world frame), float32.
    tool_z: String,
}

#[derive(Serialize)]
struct CubesPayload {
    count: usize,
    /// Centres `x, y, z` per cube (m), float32.
    centres: String,
    /// D per cube, float32.
    dexterity: String,
    /// Reached attitudes: `bytes_per_cube` bytes per cube, attitude `a` in bit `a % 8`
    /// of byte `a / 8`.
    reached: String,
    bytes_per_cube: usize,
    /// Present when the cubes are coloured by the map's quality.
    #[serde(skip_serializing_if = "Option::is_none")]
    quality: Option<QualityPayload>,
}

/// The quality the cubes are coloured by: the colour bar spans `low`..`high`.
#[derive(Serialize)]
struct QualityPayload {
    /// `manipulability (rows all)`, …
    label: String,
    /// The colour bar's title: `w` (manipulability) or `k` (fault tolerance).
    symbol: &'static str,
    /// The value per cube, float32 (NaN: no IK solution at the cube).
    values: String,
    low: Real,
    high: Real,
}

#[derive(Serialize)]
struct PlanPayload<'a> {
    name: &'a str,
    points: &'a [[Real; 3]],
    /// Polyline length (m).
    length: Real,
}

#[derive(Serialize)]
struct TrajectoryPayload<'a> {
    name: &'a str,
    joint_labels: &'a [String],
    revolute: &'a [bool],
    locked: &'a [usize],
    samples: usize,
    points_per_sample: usize,
    /// Arc length per sample (m), float32.
    s: String,
    /// `points_per_sample` points `x, y, z` per sample (m), float32.
    points: String,
    /// Joint values per sample in display units (deg for revolute, m for prismatic), float32.
    q_display: String,
}

fn attitudes_payload(set: &AttitudeSet) -> AttitudesPayload {
    let euler: Vec<Real> = (0..set.len())
        .flat_map(|i| {
            // An Euler grid keeps its exact angles; other sets get them from the matrix.
            let (a, b, g) = set
                .euler(i)
                .unwrap_or_else(|| euler_zyx_from_rotation(&set.rotations()[i]));
            [a.to_degrees(), b.to_degrees(), g.to_degrees()]
        })
        .collect();
    let tool_z = set.rotations().iter().flat_map(|r| {
        let z = r.matrix().column(2);
        [z[0], z[1], z[2]]
    });
    AttitudesPayload {
        spec: set.spec_string(),
        count: set.len(),
        euler_deg: encode::base64_f32(euler),
        tool_z: encode::base64_f32(tool_z),
    }
}

fn quality_payload(map: &DexterityMap) -> Option<QualityPayload> {
    let q = map.quality()?;
    let (low, high) = crate::report::colormap::fit_range(q.values.iter().copied(), (0.0, 1.0));
    Some(QualityPayload {
        label: format!("{} (rows {})", q.spec.measure, q.spec.rows),
        symbol: match q.spec.measure {
            crate::dexterity::QualityMeasure::Manipulability => "w",
            crate::dexterity::QualityMeasure::FaultTolerance => "k",
        },
        values: encode::base64_f32(q.values.iter().copied()),
        low,
        high,
    })
}

fn cubes_payload(map: &DexterityMap, by_quality: bool) -> CubesPayload {
    let bytes_per_cube = map.attitude_count().div_ceil(8);
    let mut reached = Vec::with_capacity(map.len() * bytes_per_cube);
    for n in 0..map.len() {
        let bytes = map.cell_bits(n).iter().flat_map(|w| w.to_le_bytes());
        reached.extend(bytes.take(bytes_per_cube));
    }
    let centres = map.points().flat_map(|(p, _)| p);
    CubesPayload {
        count: map.len(),
        centres: encode::base64_f32(centres),
        dexterity: encode::base64_f32(map.points().map(|(_, d)| d)),
        reached: encode::base64(&reached),
        bytes_per_cube,
        quality: if by_quality { quality_payload(map) } else { None },
    }
}

fn bounds(map: &DexterityMap) -> [[Real; 3]; 2] {
    let mut b = [[Real::INFINITY; 3], [Real::NEG_INFINITY; 3]];
    for (p, _) in map.points() {
        for k in 0..3 {
            b[0][k] = b[0][k].min(p[k]);
            b[1][k] = b[1][k].max(p[k]);
        }
    }
    if map.is_empty() {
        b = [[0.0; 3], [0.0; 3]];
    }
    b
}

fn trajectory_payload(t: &ArmTrajectory) -> TrajectoryPayload<'_> {
    let q_display = t.samples.iter().flat_map(|s| {
        s.q.iter()
            .zip(&t.revolute)
            .map(|(v, &revolute)| if revolute { v.to_degrees() } else { *v })
    });
    TrajectoryPayload {
        name: &t.name,
        joint_labels: &t.joint_labels,
        revolute: &t.revolute,
        locked: &t.locked,
        samples: t.samples.len(),
        points_per_sample: t.points_per_sample(),
        s: encode::base64_f32(t.samples.iter().map(|s| s.s)),
        points: encode::base64_f32(t.samples.iter().flat_map(|s| s.points.iter().flatten().copied())),
        q_display: encode::base64_f32(q_display),
    }
}

/// Number of colour-bar stops sent to the page (it interpolates linearly between them).
const COLORMAP_STOPS: usize = 33;

fn payload<'a>(input: &'a ViewerInput<'a>) -> Result<Payload<'a>, ViewError> {
    let map = input.map;
    let set = map.attitudes();
    let mut plans = Vec::with_capacity(input.plans.len());
    for plan in &input.plans {
        if plan.points.is_empty() || plan.points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ViewError::Plan(format!(
                "`{}`: needs at least one point, all finite",
                plan.name
            )));
        }
        let length = plan
            .points
            .windows(2)
            .map(|w| (0..3).map(|k| (w[1][k] - w[0][k]).powi(2)).sum::<Real>().sqrt())
            .sum();
        plans.push(PlanPayload {
            name: &plan.name,
            points: &plan.points,
            length,
        });
    }
    let colormap = (0..COLORMAP_STOPS)
        .map(|i| {
            let c = crate::report::colormap::viridis(i as Real / (COLORMAP_STOPS - 1) as Real);
            format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
        })
        .collect();
    Ok(Payload {
        format: VIEWER_DATA_VERSION,
        title: &input.title,
        robot: map.robot(),
        voxel: map.voxel(),
        mean_dexterity: map.mean_dexterity(),
        bounds: bounds(map),
        colormap,
        attitudes: attitudes_payload(set),
        cubes: cubes_payload(map, input.colour_by_quality),
        plans,
        trajectory: input.trajectory.as_ref().map(trajectory_payload),
        collision: input
            .collision
            .as_ref()
            .map(|c| collision::collision_payload(c, input.trajectory.as_ref()))
            .transpose()?,
    })
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The viewer's script: with the collision part and its hooks, or without both.
fn viewer_script(with_collision: bool) -> String {
    let mut out = String::with_capacity(VIEWER_JS.len() + COLLISION_JS.len());
    if with_collision {
        out.push_str(COLLISION_JS);
    }
    for line in VIEWER_JS.split_inclusive('\n') {
        match line.trim_end_matches('\n').strip_suffix(COLLISION_HOOK) {
            Some(hook) if with_collision => {
                out.push_str(hook);
                out.push('\n');
            }
            Some(_) => {}
            None => out.push_str(line),
        }
    }
    out
}

/// The page: [`TEMPLATE`] with its slots filled, in order.
fn fill(title: &str, data_json: &str, with_collision: bool) -> String {
    let script = viewer_script(with_collision);
    let mut html = String::with_capacity(TEMPLATE.len() + THREE_JS.len() + script.len() + data_json.len());
    let mut rest = TEMPLATE;
    for (slot, value) in [
        (SLOT_TITLE, html_escape(title).as_str()),
        (SLOT_THREE, THREE_JS),
        (SLOT_DATA, data_json),
        (SLOT_VIEWER, script.as_str()),
    ] {
        let (before, after) = rest.split_once(slot).expect("the template holds every slot, in order");
        html.push_str(before);
        html.push_str(value);
        rest = after;
    }
    html.push_str(rest);
    html
}

/// The viewer page for `input`, as one self-contained HTML document.
pub fn render_html(input: &ViewerInput) -> Result<String, ViewError> {
    let payload = payload(input)?;
    let json = serde_json::to_string(&payload).expect("plain data always serializes");
    // Inside <script>, `</` could end the element early and `<!--` change how it is
    // parsed; `<\/` and `\u003c` are the same JSON strings.
    let json = json.replace("</", "<\\/").replace("<!--", "\\u003c!--");
    Ok(fill(&input.title, &json, input.collision.is_some()))
}

/// Writes the viewer page for `input` to `path` atomically, to `out`.
pub fn write_html(path: &Path, input: &ViewerInput, out: &impl Sink) -> Result<(), ViewError> {
    let html = render_html(input)?;
    out.write_atomic(path, |w| w.write_all(html.as_bytes()))?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests;
