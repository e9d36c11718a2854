//! The ROS 2 messages of the MCAP export: their definitions (the `ros2msg` schema
//! text rosbag2 embeds) and their CDR encodings ([`super::cdr`]).
//!
//! The definitions are the fields of the ROS 2 interfaces (Humble and later:
//! `visualization_msgs/msg/Marker` with its texture and mesh-file fields), without the
//! comments of the `.msg` files. A complete definition is the top-level text, then
//! each message it needs, recursively, once, after a line of 80 `=` and a line
//! `MSG: pkg/msg/Type` (rosbag2's `docs/message_definition_encoding.md`).

use super::cdr::{CdrError, CdrWriter};
use crate::trajectory::export::{JointTrajectory, RosTime};

/// One `.msg` definition: its full name, its field lines and the messages it names.
struct MsgDef {
    name: &'static str,
    text: &'static str,
    needs: &'static [&'static str],
}

/// The line between definitions.
const SEPARATOR: &str = "================================================================================";

const DEFINITIONS: [MsgDef; 16] = [
    MsgDef {
        name: "builtin_interfaces/msg/Time",
        text: "int32 sec\nuint32 nanosec\n",
        needs: &[],
    },
    MsgDef {
        name: "builtin_interfaces/msg/Duration",
        text: "int32 sec\nuint32 nanosec\n",
        needs: &[],
    },
    MsgDef {
        name: "std_msgs/msg/Header",
        text: "builtin_interfaces/Time stamp\nstring frame_id\n",
        needs: &["builtin_interfaces/msg/Time"],
    },
    MsgDef {
        name: "std_msgs/msg/ColorRGBA",
        text: "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
        needs: &[],
    },
    MsgDef {
        name: "geometry_msgs/msg/Point",
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        needs: &[],
    },
    MsgDef {
        name: "geometry_msgs/msg/Vector3",
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        needs: &[],
    },
    MsgDef {
        name: "geometry_msgs/msg/Quaternion",
        text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
        needs: &[],
    },
    MsgDef {
        name: "geometry_msgs/msg/Pose",
        text: "Point position\nQuaternion orientation\n",
        needs: &["geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion"],
    },
    MsgDef {
        name: "sensor_msgs/msg/CompressedImage",
        text: "std_msgs/Header header\nstring format\nuint8[] data\n",
        needs: &["std_msgs/msg/Header"],
    },
    MsgDef {
        name: "visualization_msgs/msg/UVCoordinate",
        text: "float32 u\nfloat32 v\n",
        needs: &[],
    },
    MsgDef {
        name: "visualization_msgs/msg/MeshFile",
        text: "string filename\nuint8[] data\n",
        needs: &[],
    },
    MsgDef {
        name: "visualization_msgs/msg/Marker",
        text: MARKER_TEXT,
        needs: &[
            "std_msgs/msg/Header",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/Vector3",
            "std_msgs/msg/ColorRGBA",
            "builtin_interfaces/msg/Duration",
            "geometry_msgs/msg/Point",
            "sensor_msgs/msg/CompressedImage",
            "visualization_msgs/msg/UVCoordinate",
            "visualization_msgs/msg/MeshFile",
        ],
    },
    MsgDef {
        name: "visualization_msgs/msg/MarkerArray",
        text: "Marker[] markers\n",
        needs: &["visualization_msgs/msg/Marker"],
    },
    MsgDef {
        name: "sensor_msgs/msg/JointState",
        text: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        needs: &["std_msgs/msg/Header"],
    },
    MsgDef {
        name: "trajectory_msgs/msg/JointTrajectoryPoint",
        text: "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\
               builtin_interfaces/Duration time_from_start\n",
        needs: &["builtin_interfaces/msg/Duration"],
    },
    MsgDef {
        name: "trajectory_msgs/msg/JointTrajectory",
        text: "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
        needs: &["std_msgs/msg/Header", "trajectory_msgs/msg/JointTrajectoryPoint"],
    },
];

const MARKER_TEXT: &str = "\
int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ARROW_STRIP=12
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
UVCoordinate[] uv_coordinates
string text
string mesh_resource
MeshFile mesh_file
bool mesh_use_embedded_materials
";

/// `visualization_msgs/msg/MarkerArray`.
pub const MARKER_ARRAY: &str = "visualization_msgs/msg/MarkerArray";
/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
/// `trajectory_msgs/msg/JointTrajectory`.
pub const JOINT_TRAJECTORY: &str = "trajectory_msgs/msg/JointTrajectory";

/// Marker `type`: a line through `points`.
pub const MARKER_LINE_STRIP: i32 = 4;
/// Marker `type`: one cube of size `scale` at each of `points`, coloured by `colors`.
pub const MARKER_CUBE_LIST: i32 = 6;
/// Marker `action`: add or replace the marker of this `ns` and `id`.
pub const MARKER_ADD: i32 = 0;

/// The complete `ros2msg` definition of `name` (e.g. [`MARKER_ARRAY`]), or `None` for a
/// message this module does not define.
pub fn definition(name: &str) -> Option<String> {
    let find = |n: &str| DEFINITIONS.iter().find(|d| d.name == n);
    let top = find(name)?;
    // Depth first, each message once, in the order the fields name them.
    let mut order: Vec<&MsgDef> = Vec::new();
    let mut stack: Vec<&str> = top.needs.iter().rev().copied().collect();
    while let Some(n) = stack.pop() {
        let def = find(n)?;
        if order.iter().any(|d| d.name == n) {
            continue;
        }
        order.push(def);
        stack.extend(def.needs.iter().rev());
    }
    let mut text = top.text.to_string();
    for def in order {
        text.push_str(SEPARATOR);
        text.push_str("\nMSG: ");
        text.push_str(def.name);
        text.push('\n');
        text.push_str(def.text);
    }
    Some(text)
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The time the data stands for.
    pub stamp: RosTime,
    /// The frame its positions are in (empty: none).
    pub frame_id: String,
}

/// The fields of `visualization_msgs/msg/Marker` the export sets; the others are
/// empty (no texture, text or mesh), the pose is the identity and the lifetime 0
/// (forever).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Header: zero stamp (RViz then uses the latest transform) and the frame.
    pub header: Header,
    /// Namespace: with `id`, the marker's name.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// `type`: [`MARKER_CUBE_LIST`], [`MARKER_LINE_STRIP`], …
    pub kind: i32,
    /// Scale (m): the cube size, or `x` the line width.
    pub scale: [f64; 3],
    /// Colour of the whole marker, RGBA in `[0, 1]`.
    pub color: [f32; 4],
    /// Points (m, in `header.frame_id`).
    pub points: Vec<[f64; 3]>,
    /// One colour per point, or none.
    pub colors: Vec<[f32; 4]>,
}

fn write_time(w: &mut CdrWriter, t: RosTime) {
    w.i32(t.sec);
    w.u32(t.nanosec);
}

fn write_header(w: &mut CdrWriter, h: &Header) -> Result<(), CdrError> {
    write_time(w, h.stamp);
    w.string(&h.frame_id)
}

fn write_marker(w: &mut CdrWriter, m: &Marker) -> Result<(), CdrError> {
    write_header(w, &m.header)?;
    w.string(&m.ns)?;
    w.i32(m.id);
    w.i32(m.kind);
    w.i32(MARKER_ADD);
    // pose: position 0, orientation the identity quaternion (x, y, z, w).
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0].into_iter().for_each(|v| w.f64(v));
    m.scale.iter().for_each(|&v| w.f64(v));
    m.color.iter().for_each(|&v| w.f32(v));
    write_time(w, RosTime { sec: 0, nanosec: 0 }); // lifetime: forever
    w.bool(false); // frame_locked
    w.sequence_len(m.points.len(), "marker points")?;
    m.points.iter().flatten().for_each(|&v| w.f64(v));
    w.sequence_len(m.colors.len(), "marker colors")?;
    m.colors.iter().flatten().for_each(|&v| w.f32(v));
    w.string("")?; // texture_resource
    // texture (sensor_msgs/CompressedImage): empty header, format and data.
    write_header(
        w,
        &Header {
            stamp: RosTime { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
    )?;
    w.string("")?;
    w.u8_sequence(&[])?;
    w.sequence_len(0, "uv_coordinates")?;
    w.string("")?; // text
    w.string("")?; // mesh_resource
    w.string("")?; // mesh_file.filename
    w.u8_sequence(&[])?; // mesh_file.data
    w.bool(false); // mesh_use_embedded_materials
    Ok(())
}

/// A `visualization_msgs/msg/MarkerArray` of `markers`, CDR-encoded.
pub fn marker_array(markers: &[Marker]) -> Result<Vec<u8>, CdrError> {
    let mut w = CdrWriter::new();
    w.sequence_len(markers.len(), "markers")?;
    markers.iter().try_for_each(|m| write_marker(&mut w, m))?;
    Ok(w.into_bytes())
}

/// A `sensor_msgs/msg/JointState` at `header.stamp`: `names` and `positions` (rad or
/// m), `velocities` empty or one per name, no efforts; CDR-encoded.
pub fn joint_state(
    header: &Header,
    names: &[String],
    positions: &[f64],
    velocities: &[f64],
) -> Result<Vec<u8>, CdrError> {
    let mut w = CdrWriter::new();
    write_header(&mut w, header)?;
    w.string_sequence(names)?;
    w.f64_sequence(positions)?;
    w.f64_sequence(velocities)?;
    w.f64_sequence(&[])?;
    Ok(w.into_bytes())
}

/// A `trajectory_msgs/msg/JointTrajectory`, CDR-encoded.
pub fn joint_trajectory(t: &JointTrajectory) -> Result<Vec<u8>, CdrError> {
    let mut w = CdrWriter::new();
    write_time(&mut w, t.header.stamp);
    w.string(&t.header.frame_id)?;
    w.string_sequence(&t.joint_names)?;
    w.sequence_len(t.points.len(), "trajectory points")?;
    for p in &t.points {
        w.f64_sequence(&p.positions)?;
        w.f64_sequence(&p.velocities)?;
        w.f64_sequence(&p.accelerations)?;
        w.f64_sequence(&p.effort)?;
        write_time(&mut w, p.time_from_start);
    }
    Ok(w.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::export::{JointTrajectoryPoint, RosHeader};

    #[test]
    fn every_named_message_is_defined_and_every_field_type_is_included() {
        for top in [MARKER_ARRAY, JOINT_STATE, JOINT_TRAJECTORY] {
            let text = definition(top).unwrap();
            let sections: Vec<&str> = text.split(&format!("{SEPARATOR}\n")).collect();
            let included: Vec<&str> = sections[1..]
                .iter()
                .map(|s| s.lines().next().unwrap().strip_prefix("MSG: ").unwrap())
                .collect();
            // Each dependency once.
            let mut unique = included.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), included.len(), "{top}: {included:?}");
            // Every non-primitive field type of every section is among them, named
            // `pkg/Type` or, within its own package, `Type`.
            let packages: Vec<&str> = std::iter::once(top).chain(included.iter().copied()).collect();
            for (section, owner) in sections.iter().zip(&packages) {
                let package = owner.split('/').next().unwrap();
                for line in section.lines().filter(|l| !l.starts_with("MSG: ") && !l.contains('=')) {
                    let ty = line.split_whitespace().next().unwrap().trim_end_matches("[]");
                    let primitive = ["bool", "uint8", "int32", "uint32", "float32", "float64", "string"];
                    if primitive.contains(&ty) {
                        continue;
                    }
                    let full = match ty.split_once('/') {
                        Some((p, t)) => format!("{p}/msg/{t}"),
                        None => format!("{package}/msg/{ty}"),
                    };
                    assert!(included.contains(&full.as_str()), "{top}: {full} of `{line}` missing");
                }
            }
        }
        assert!(definition("std_msgs/msg/String").is_none());
    }

    #[test]
    fn the_definition_text_follows_rosbag2s_layout() {
        let text = definition(JOINT_STATE).unwrap();
        let want = format!(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
             {}\nMSG: std_msgs/msg/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
             {}\nMSG: builtin_interfaces/msg/Time\nint32 sec\nuint32 nanosec\n",
            "=".repeat(80),
            "=".repeat(80)
        );
        assert_eq!(text, want);
    }

    #[test]
    fn a_joint_state_has_the_hand_worked_layout() {
        let header = Header {
            stamp: RosTime { sec: 2, nanosec: 5 },
            frame_id: "b".into(),
        };
        let bytes = joint_state(&header, &["j1".into()], &[0.5], &[]).unwrap();
        // Offsets after the 4-byte encapsulation header:
        // 0 sec 2 | 4 nanosec 5 | 8 frame_id: len 2, 'b', NUL | 14 pad 2 |
        // 16 name count 1 | 20 len 3 "j1" NUL | 27 pad 1 | 28 position count 1 |
        // 32 0.5 | 40 velocity count 0 | 44 effort count 0.
        let mut want = vec![0, 1, 0, 0];
        want.extend([2, 0, 0, 0, 5, 0, 0, 0, 2, 0, 0, 0, b'b', 0, 0, 0]);
        want.extend([1, 0, 0, 0, 3, 0, 0, 0, b'j', b'1', 0, 0, 1, 0, 0, 0]);
        want.extend(0.5f64.to_le_bytes());
        want.extend([0, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(bytes, want);
    }

    #[test]
    fn a_marker_array_has_the_hand_worked_layout() {
        let marker = Marker {
            header: Header {
                stamp: RosTime { sec: 0, nanosec: 0 },
                frame_id: String::new(),
            },
            ns: String::new(),
            id: 3,
            kind: MARKER_CUBE_LIST,
            scale: [1.0, 1.0, 1.0],
            color: [1.0, 1.0, 1.0, 1.0],
            points: vec![[1.0, 2.0, 3.0]],
            colors: vec![[0.5, 0.5, 0.5, 1.0]],
        };
        let bytes = marker_array(&[marker]).unwrap();
        let body = &bytes[4..];
        let u32_at = |o: usize| u32::from_le_bytes(body[o..o + 4].try_into().unwrap());
        let f64_at = |o: usize| f64::from_le_bytes(body[o..o + 8].try_into().unwrap());
        // 0 count 1 | 4 stamp | 12 frame_id "" (5) | 17 pad | 20 ns "" (5) | 25 pad |
        // 28 id | 32 type | 36 action | 40 pose (7 × f64) | 96 scale | 120 colour |
        // 136 lifetime | 144 frame_locked | 145 pad | 148 points count | 152 point |
        // 176 colors count | 180 colour | 196 texture_resource ""…
        assert_eq!(u32_at(0), 1);
        assert_eq!(u32_at(12), 1);
        assert_eq!(u32_at(20), 1);
        assert_eq!((u32_at(28), u32_at(32), u32_at(36)), (3, 6, 0));
        assert_eq!(f64_at(88), 1.0, "orientation w");
        assert_eq!(f64_at(96), 1.0, "scale x");
        assert_eq!(body[144], 0, "frame_locked");
        assert_eq!(u32_at(148), 1);
        assert_eq!((f64_at(152), f64_at(160), f64_at(168)), (1.0, 2.0, 3.0));
        assert_eq!(u32_at(176), 1);
        assert_eq!(&body[180..184], &0.5f32.to_le_bytes());
        // texture_resource "", texture: stamp (pad to 204), frame "", format "",
        // data [], uv [], text, mesh_resource, mesh filename, mesh data, bool.
        assert_eq!(u32_at(196), 1);
        let tail = 196 + 5 + 3 + 8 + 5 + 3 + 5 + 3 + 4 + 4 + 5 + 3 + 5 + 3 + 5 + 3 + 4 + 1;
        assert_eq!(body.len(), tail);
    }

    #[test]
    fn a_joint_trajectory_carries_every_point() {
        let t = JointTrajectory {
            header: RosHeader {
                stamp: RosTime { sec: 0, nanosec: 0 },
                frame_id: String::new(),
            },
            joint_names: vec!["a".into()],
            points: vec![JointTrajectoryPoint {
                positions: vec![0.25],
                velocities: vec![],
                accelerations: vec![],
                effort: vec![],
                time_from_start: RosTime { sec: 1, nanosec: 500 },
            }],
        };
        let bytes = joint_trajectory(&t).unwrap();
        let body = &bytes[4..];
        // 0 stamp | 8 "" (5) | 13 pad | 16 names 1 | 20 "a" (6) | 26 pad | 28 points 1 |
        // 32 positions 1 | 36 pad | 40 0.25 | 48, 52, 56 three empty sequences |
        // 60 sec 1 | 64 nanosec 500.
        assert_eq!(&body[40..48], &0.25f64.to_le_bytes());
        assert_eq!(&body[60..68], &[1, 0, 0, 0, 0xf4, 0x01, 0, 0]);
        assert_eq!(body.len(), 68);
    }
}
