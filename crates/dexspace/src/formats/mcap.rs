//! A map, its plans and a trajectory as an MCAP file of ROS 2 messages, for Foxglove,
//! RViz 2 (through `ros2 bag play`) and `ros2 bag`: profile `ros2`, every message CDR
//! ([`super::cdr`]) with its `ros2msg` schema embedded ([`super::ros2`]), in one
//! uncompressed, indexed chunk ([`super::mcap_records`]).
//!
//! Topics (positions in metres, in the frame [`McapInput::frame_id`]):
//! - [`MAP_TOPIC`], `visualization_msgs/msg/MarkerArray`, once at time 0: one
//!   `CUBE_LIST` marker holding every cube of the map, D = 0 included, each a cube of
//!   [`CUBE_FILL`] × the voxel side at its centre, coloured by D with viridis over the
//!   colour range, which the marker's namespace names (`dexterity D 0..1`);
//! - [`PLANS_TOPIC`], `MarkerArray`, once at time 0 (only with plans): one `LINE_STRIP`
//!   per plan through its points, namespace `plan NAME`, id its index, a line
//!   [`PLAN_LINE_WIDTH`] × the voxel side wide, in the figures' palette;
//! - [`JOINT_STATES_TOPIC`], `sensor_msgs/msg/JointState` (only with a trajectory): one
//!   message per trajectory point, logged and stamped at its `time_from_start`, every
//!   joint of the robot file (locked ones at their lock values), rad or m;
//! - [`TRAJECTORY_TOPIC`], `trajectory_msgs/msg/JointTrajectory`, the whole trajectory
//!   once at time 0.

use super::cdr::CdrError;
use super::mcap_records as records;
use super::ros2::{self, Header, Marker};
use crate::dexterity::DexterityMap;
use crate::io::policy::{OutputKind, Sink};
use crate::io::{IoError, file_error};
use crate::model::{Model, ModelSource};
use crate::report::colormap;
use crate::trajectory::export::{JointTrajectory, RosTime};
use std::path::Path;

/// The map's topic.
pub const MAP_TOPIC: &str = "/dexspace/map";
/// The plans' topic.
pub const PLANS_TOPIC: &str = "/dexspace/plans";
/// The joint states' topic: ROS's usual name, so `robot_state_publisher` moves the arm.
pub const JOINT_STATES_TOPIC: &str = "/joint_states";
/// The trajectory's topic.
pub const TRAJECTORY_TOPIC: &str = "/dexspace/joint_trajectory";
/// The frame of a robot given as a DH table: the robot file's world frame.
pub const WORLD_FRAME: &str = "world";
/// A cube's edge as a fraction of the voxel side: the viewer's gap, so the grid shows.
pub const CUBE_FILL: f64 = 0.9;
/// A plan line's width as a fraction of the voxel side.
pub const PLAN_LINE_WIDTH: f64 = 0.1;
/// The MCAP profile of ROS 2 bags.
const PROFILE: &str = "ros2";
/// The message encoding of ROS 2 bags.
const MESSAGE_ENCODING: &str = "cdr";
/// The schema encoding of ROS 2 `.msg` definitions.
const SCHEMA_ENCODING: &str = "ros2msg";

/// A planned path to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct McapPlan {
    /// Shown in the marker's namespace (`plan NAME`).
    pub name: String,
    /// Cube centres along the path (m).
    pub points: Vec<[f64; 3]>,
}

/// What goes into the file.
#[derive(Debug, Clone)]
pub struct McapInput<'a> {
    /// The map.
    pub map: &'a DexterityMap,
    /// The `frame_id` of the markers: the frame the map's positions are in (see
    /// [`base_frame`]).
    pub frame_id: String,
    /// D at the two ends of the colour bar, `low < high` (the viewer's is `(0, 1)`).
    pub colour_range: (f64, f64),
    /// Plans to draw.
    pub plans: Vec<McapPlan>,
    /// A trajectory, every joint of the robot file (e.g. read from `follow --out`).
    pub trajectory: Option<JointTrajectory>,
}

/// How much was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct McapCounts {
    /// Cubes in the map's marker.
    pub cubes: usize,
    /// Plan markers.
    pub plans: usize,
    /// `JointState` messages.
    pub joint_states: usize,
    /// Messages on every topic.
    pub messages: usize,
}

/// The frame a model's positions are in: a URDF chain's base link, else
/// [`WORLD_FRAME`] (a DH table's world frame, its `[base]` applied).
pub fn base_frame(model: &Model) -> String {
    match model.source() {
        ModelSource::Urdf { base_link, .. } => base_link.clone(),
        ModelSource::Dh(_) | ModelSource::Explicit => WORLD_FRAME.to_string(),
    }
}

/// The map marker's namespace: `dexterity D LOW..HIGH`, the colour bar's range.
pub fn map_namespace(range: (f64, f64)) -> String {
    format!("dexterity D {}..{}", range.0, range.1)
}

/// An opaque colour as RGBA in `[0, 1]`.
fn rgba(c: plotters::style::RGBColor) -> [f32; 4] {
    let f = |v: u8| f32::from(v) / 255.0;
    [f(c.0), f(c.1), f(c.2), 1.0]
}

fn zero_header(frame_id: &str) -> Header {
    Header {
        stamp: RosTime { sec: 0, nanosec: 0 },
        frame_id: frame_id.to_string(),
    }
}

/// The `CUBE_LIST` marker of every cube of `map` (see the module docs).
pub fn map_marker(map: &DexterityMap, frame_id: &str, range: (f64, f64)) -> Marker {
    let (points, colors) = map
        .points()
        .map(|(centre, d)| (centre, rgba(colormap::viridis_scaled(d, range))))
        .unzip();
    let side = CUBE_FILL * map.voxel();
    Marker {
        header: zero_header(frame_id),
        ns: map_namespace(range),
        id: 0,
        kind: ros2::MARKER_CUBE_LIST,
        scale: [side; 3],
        color: [1.0; 4],
        points,
        colors,
    }
}

/// The `LINE_STRIP` markers of `plans` (see the module docs).
pub fn plan_markers(plans: &[McapPlan], voxel: f64, frame_id: &str) -> Vec<Marker> {
    plans
        .iter()
        .enumerate()
        .map(|(n, plan)| Marker {
            header: zero_header(frame_id),
            ns: format!("plan {}", plan.name),
            id: i32::try_from(n).unwrap_or(i32::MAX),
            kind: ros2::MARKER_LINE_STRIP,
            scale: [PLAN_LINE_WIDTH * voxel, 0.0, 0.0],
            color: rgba(colormap::palette(n)),
            points: plan.points.clone(),
            colors: Vec::new(),
        })
        .collect()
}

/// Nanoseconds of a ROS time (≥ 0 by construction of [`RosTime::from_seconds`]).
fn nanoseconds(t: RosTime) -> u64 {
    u64::try_from(t.sec).unwrap_or(0) * 1_000_000_000 + u64::from(t.nanosec)
}

/// One message to write.
struct Message {
    topic: &'static str,
    /// Its type, e.g. [`ros2::MARKER_ARRAY`].
    schema: &'static str,
    /// Log and publish time (ns).
    time: u64,
    /// The CDR bytes.
    bytes: Vec<u8>,
}

/// Every message of `input`, in log-time order within each topic.
fn messages(input: &McapInput<'_>) -> Result<Vec<Message>, CdrError> {
    let message = |topic, schema, time, bytes| Message {
        topic,
        schema,
        time,
        bytes,
    };
    let map = map_marker(input.map, &input.frame_id, input.colour_range);
    let mut out = vec![message(MAP_TOPIC, ros2::MARKER_ARRAY, 0, ros2::marker_array(&[map])?)];
    if !input.plans.is_empty() {
        let plans = plan_markers(&input.plans, input.map.voxel(), &input.frame_id);
        out.push(message(PLANS_TOPIC, ros2::MARKER_ARRAY, 0, ros2::marker_array(&plans)?));
    }
    if let Some(t) = &input.trajectory {
        out.push(message(
            TRAJECTORY_TOPIC,
            ros2::JOINT_TRAJECTORY,
            0,
            ros2::joint_trajectory(t)?,
        ));
        for p in &t.points {
            let header = Header {
                stamp: p.time_from_start,
                frame_id: String::new(),
            };
            let bytes = ros2::joint_state(&header, &t.joint_names, &p.positions, &p.velocities)?;
            let time = nanoseconds(p.time_from_start);
            out.push(message(JOINT_STATES_TOPIC, ros2::JOINT_STATE, time, bytes));
        }
    }
    Ok(out)
}

/// The MCAP bytes of `messages`, each topic a channel with its schema.
fn encode(messages: &[Message]) -> Result<Vec<u8>, String> {
    let definitions = messages
        .iter()
        .map(|m| ros2::definition(m.schema).ok_or_else(|| format!("no definition of {}", m.schema)))
        .collect::<Result<Vec<String>, String>>()?;
    let records: Vec<records::Record<'_>> = messages
        .iter()
        .zip(&definitions)
        .map(|(m, definition)| records::Record {
            topic: m.topic,
            schema: m.schema,
            definition,
            time: m.time,
            data: &m.bytes,
        })
        .collect();
    let library = format!("dexspace {}", env!("CARGO_PKG_VERSION"));
    let encodings = records::Encodings {
        profile: PROFILE,
        library: &library,
        message: MESSAGE_ENCODING,
        schema: SCHEMA_ENCODING,
    };
    records::encode(&records, &encodings)
}

/// Writes `input` to `path` as MCAP (see the module docs) through `out`, atomically.
pub fn write_mcap(path: &Path, input: &McapInput<'_>, out: &impl Sink) -> Result<McapCounts, IoError> {
    let (low, high) = input.colour_range;
    if !(low.is_finite() && high.is_finite() && low < high) {
        return Err(file_error(
            path,
            format!("colour range {low}..{high}: needs low < high"),
        ));
    }
    let messages = messages(input).map_err(|e| file_error(path, format!("cannot encode a ROS 2 message: {e}")))?;
    let bytes = encode(&messages).map_err(|e| file_error(path, format!("cannot encode MCAP: {e}")))?;
    out.write(path, OutputKind::Mcap, |w| w.write_all(&bytes))?;
    Ok(McapCounts {
        cubes: input.map.len(),
        plans: input.plans.len(),
        joint_states: input.trajectory.as_ref().map_or(0, |t| t.points.len()),
        messages: messages.len(),
    })
}

#[cfg(all(test, feature = "viewer"))]
mod tests {
    use super::*;
    use crate::trajectory::export::{JointTrajectoryPoint, RosHeader};

    /// The MCAP magic that starts and ends every file (MCAP specification).
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";

    fn trajectory() -> JointTrajectory {
        let point = |t: f64, q: f64| JointTrajectoryPoint {
            positions: vec![q, 0.5],
            velocities: Vec::new(),
            accelerations: Vec::new(),
            effort: Vec::new(),
            time_from_start: RosTime::from_seconds(t),
        };
        JointTrajectory {
            header: RosHeader {
                stamp: RosTime { sec: 0, nanosec: 0 },
                frame_id: String::new(),
            },
            joint_names: vec!["j1".into(), "j2".into()],
            points: vec![point(0.0, 0.1), point(0.25, 0.2), point(1.5, 0.3)],
        }
    }

    #[test]
    fn the_map_marker_holds_every_cube_coloured_by_viridis() {
        // The tiny map (l = 0.5 m): (0.5, 0, 0) with D = 3/27, (0, 1, -0.5) with D = 0,
        // (-1.5, 0, 2) with D = 1.
        let map = crate::view::tests::tiny_map();
        let m = map_marker(&map, "base", (0.0, 1.0));
        assert_eq!(m.ns, "dexterity D 0..1");
        assert_eq!(m.kind, 6, "CUBE_LIST");
        assert_eq!(m.header.frame_id, "base");
        assert_eq!(m.scale, [0.45; 3]);
        assert_eq!(m.points.len(), 3, "the D = 0 cube too");
        let at = |p: [f64; 3]| m.points.iter().position(|q| *q == p).unwrap();
        // viridis(0) = #440154, viridis(1) = #fde725 (matplotlib's table).
        let rgb = |c: [f32; 4]| [c[0], c[1], c[2]].map(|v| (v * 255.0).round() as u8);
        assert_eq!(rgb(m.colors[at([0.0, 1.0, -0.5])]), [0x44, 0x01, 0x54]);
        assert_eq!(rgb(m.colors[at([-1.5, 0.0, 2.0])]), [0xfd, 0xe7, 0x25]);
        assert!(m.colors.iter().all(|c| c[3] == 1.0));
        // A fitted range names itself and puts the least dexterous cube at its bottom.
        let fitted = map_marker(&map, "base", (1.0 / 9.0, 1.0));
        assert_eq!(fitted.ns, format!("dexterity D {}..1", 1.0 / 9.0));
        assert_eq!(rgb(fitted.colors[at([0.5, 0.0, 0.0])]), [0x44, 0x01, 0x54]);
    }

    #[test]
    fn plans_are_line_strips_in_the_palette() {
        let plans = vec![
            McapPlan {
                name: "a".into(),
                points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            },
            McapPlan {
                name: "b".into(),
                points: vec![[0.0, 1.0, 0.0]],
            },
        ];
        let markers = plan_markers(&plans, 2.0, "world");
        assert_eq!(markers.len(), 2);
        assert_eq!(
            (markers[1].ns.as_str(), markers[1].id, markers[1].kind),
            ("plan b", 1, 4)
        );
        assert_eq!(markers[0].points, plans[0].points);
        assert_eq!(markers[0].scale[0], 0.2);
        // tab10's first colour, #1f77b4.
        let c = markers[0].color;
        assert_eq!(
            [c[0], c[1], c[2]].map(|v| (v * 255.0).round() as u8),
            [0x1f, 0x77, 0xb4]
        );
    }

    #[test]
    fn writes_every_topic_and_stamps_joint_states_at_their_times() {
        let map = crate::view::tests::tiny_map();
        let input = McapInput {
            map: &map,
            frame_id: "world".into(),
            colour_range: (0.0, 1.0),
            plans: vec![McapPlan {
                name: "p".into(),
                points: vec![[0.5, 0.0, 0.0]],
            }],
            trajectory: Some(trajectory()),
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let counts = write_mcap(&path, &input, &crate::io::policy::Outputs::default()).unwrap();
        assert_eq!(
            counts,
            McapCounts {
                cubes: 3,
                plans: 1,
                joint_states: 3,
                messages: 6
            }
        );
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(MAGIC) && bytes.ends_with(MAGIC));
        let listed = messages(&input).unwrap();
        let states: Vec<u64> = listed
            .iter()
            .filter(|m| m.topic == JOINT_STATES_TOPIC)
            .map(|m| m.time)
            .collect();
        assert_eq!(states, [0, 250_000_000, 1_500_000_000]);
        // Every message is in the file once, after its channel (the layout itself is
        // tested in mcap_records; Foxglove's reader checks the decoding, in tests/external).
        for m in &listed {
            assert!(
                bytes.windows(m.topic.len()).any(|w| w == m.topic.as_bytes()),
                "{}",
                m.topic
            );
        }
        assert_eq!(listed.len(), 6);
    }

    #[test]
    fn a_bad_colour_range_writes_nothing() {
        let map = crate::view::tests::tiny_map();
        let input = McapInput {
            map: &map,
            frame_id: "world".into(),
            colour_range: (1.0, 1.0),
            plans: Vec::new(),
            trajectory: None,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let err = write_mcap(&path, &input, &crate::io::policy::Outputs::default()).unwrap_err();
        assert!(err.to_string().contains("colour range 1..1"), "{err}");
        assert!(!path.exists());
    }
}
