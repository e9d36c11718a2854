//! Fuzzing on stable Rust: property tests that throw random and mutated input at
//! every parser — robot TOML, URDF, xacro (the expander, on mutated files and on
//! documents built from random macro, property and expression fragments), `.dexmap`
//! bytes (parsed in memory and read from a file through the input policy), plan CSV,
//! trajectory tables, collision inputs (TOML link capsules, scene TOML, SRDF, and STL
//! and OBJ meshes through a URDF), joint references and the
//! CLI's number, list, pose, joint-value, configuration and lock parsers — and
//! assert that each returns (a value or an error) without panicking.
//!
//! - **No hang:** every generated input is at most a few KiB (deep-nesting cases
//!   a few hundred KiB), so a parser that is linear returns at once; a hang shows
//!   as a test that never ends.
//! - **Bounded allocation:** the test process runs under `RLIMIT_DATA` of
//!   [`MEMORY_LIMIT`]: an allocation sized by a forged length aborts the run.
//!
//! A short pass runs with `cargo test`; a long one with e.g.
//! `PROPTEST_CASES=100000 cargo test --release --test fuzz` (cases per property).

use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::mapfile::{self, from_bytes, to_bytes};
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, NoProgress};
use dexspace::formats::plan_csv;
use dexspace::math::Fnv1a;
use dexspace::model::file::parse_toml;
use dexspace::model::urdf::parse_urdf;
use dexspace::model::{JointKind, JointRef, Model};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

// The CLI's pure parsers, compiled into this test as they are into the binary.
#[allow(dead_code, reason = "only the parsers of the module are fuzzed")]
#[path = "../src/cli/args.rs"]
mod args;

/// Address space for data the fuzzed process may use (bytes).
const MEMORY_LIMIT: u64 = 3 << 30;

/// A trajectory table as `follow --out traj.csv` writes it (paper-7r, joint 6 locked).
const TRAJECTORY_CSV: &str = "s,t,x,y,z,alpha,beta,gamma,j1,j2,j3,j4,j5,j6 (locked),j7\n\
    0,0,1.5,0,11.2,0,0,0,0,90,0,0,0,90,0\n\
    0.01,0.1,1.5,0.01,11.2,0,0,0,0.1,90,0,0,0,90,0\n";

fn limit_memory() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        let limit = rustix::process::Rlimit {
            current: Some(MEMORY_LIMIT),
            maximum: rustix::process::getrlimit(rustix::process::Resource::Data).maximum,
        };
        rustix::process::setrlimit(rustix::process::Resource::Data, limit).expect("RLIMIT_DATA can be lowered");
    });
}

const PAPER_7R: &str = include_str!("../robots/paper-7r.toml");
const FIXED_URDF: &str = include_str!("fixtures/fixed_joints.urdf");
const GENERAL_URDF: &str = include_str!("fixtures/general_axes.urdf");
const DIGIT_NAMES: &str = include_str!("fixtures/digit_names.toml");
const PLAN_CSV: &str = "x,y,z,D\n0,0,0,0.5\n0.1,0.2,0.3,1\n\n 1 , 2 , 3 , 0.25 \n";

const SMALL_ARM: &str = include_str!("fixtures/small_ppr.toml");
/// A DH arm with `[[links]]` capsules and a tool shape (the collision geometry's TOML).
const UR5_COLLISION: &str = include_str!("../robots/ur5-collision.toml");
/// A scene of every obstacle kind (docs/collision.md).
const SCENE: &str = "[[obstacles]]\nname = \"table\"\nkind = \"box\"\nsize = [1.0, 0.6, 0.05]\nxyz = [0.5, 0, 0.3]\nzyx = [90, 0, 0]\nmargin = 0.02\n\
    [[obstacles]]\nkind = \"sphere\"\nradius = 0.1\n[[obstacles]]\nkind = \"capsule\"\nradius = 0.1\nlength = 0.4\n\
    [[obstacles]]\nkind = \"cylinder\"\nradius = 0.1\nlength = 0.4\n[[obstacles]]\nkind = \"mesh\"\nfile = \"t.obj\"\nscale = [2, 2, 2]\n\
    [[obstacles]]\nkind = \"half-space\"\n";
/// An SRDF with the elements MoveIt writes.
const SRDF: &str = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n  <group name=\"arm\"><chain base_link=\"base\" tip_link=\"tool\"/></group>\n\
    <disable_collisions link1=\"base\" link2=\"link1\" reason=\"Adjacent\"/>\n  <disable_collisions link1=\"link1\" link2=\"link3\" reason=\"Never\"/>\n</robot>\n";
/// A one-joint URDF whose link's collision geometry is the mesh `m.EXT` beside it.
fn mesh_urdf(ext: &str) -> String {
    format!(
        "<robot name=\"m\"><link name=\"base\"/><link name=\"tip\"><collision><geometry><mesh filename=\"m.{ext}\" scale=\"1 1 1\"/></geometry></collision></link>\
         <joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"tip\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>"
    )
}
/// A binary STL of one triangle (80-byte header, count, normal, 3 vertices, attribute).
fn binary_stl() -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&1u32.to_le_bytes());
    for v in [0f32, 0., 1., 0., 0., 0., 1., 0., 0., 0., 1., 0.] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&[0, 0]);
    b
}
const ASCII_STL: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n";
const UR5_XACRO: &str = include_str!("../robots/ur5.urdf.xacro");
/// Most constructs of the expander in one small file.
const XACRO_MIX: &str = r#"<robot name="mix" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="n" default="3"/>
  <xacro:property name="w" value="${0.1 * $(arg n)}"/>
  <xacro:property name="blk"><origin xyz="0 0 ${w}"/></xacro:property>
  <xacro:macro name="seg" params="i parent *joint_origin len:=^|0.5">
    <link name="l${i}"/>
    <joint name="j${i}" type="revolute"><parent link="${parent}"/><child link="l${i}"/>
      <xacro:insert_block name="joint_origin"/><axis xyz="0 0 1"/>
      <limit lower="${-pi/2}" upper="${radians(90)}" effort="1" velocity="1"/></joint>
    <xacro:if value="${i &lt; 3}"><xacro:seg i="${i+1}" parent="l${i}"><origin xyz="${len} 0 0"/></xacro:seg></xacro:if>
  </xacro:macro>
  <link name="base"/>
  <xacro:seg i="1" parent="base"><xacro:insert_block name="blk"/></xacro:seg>
  <xacro:unless value="false"><xacro:element xacro:name="gazebo"><xacro:attribute name="a" value="$${x}"/></xacro:element></xacro:unless>
</robot>
"#;

/// Small bounds so that a fuzzed document that explodes stops at once.
fn fuzz_xacro_options() -> dexspace::model::xacro::XacroOptions {
    dexspace::model::xacro::XacroOptions {
        search_packages: false,
        limits: dexspace::model::xacro::Limits {
            steps: 200_000,
            elements: 20_000,
            bytes: 4 << 20,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Expands `text`; an error must be one line, an expansion within the bounds.
fn expand_checked(text: &str) -> Result<(), TestCaseError> {
    let opts = fuzz_xacro_options();
    match dexspace::model::xacro::expand_text(text, Path::new("/nonexistent/fuzz.urdf.xacro"), &opts) {
        Ok(e) => prop_assert!(
            e.urdf.len() as u64 <= dexspace::io::input::InputKind::Urdf.limit(),
            "{} bytes",
            e.urdf.len()
        ),
        Err(e) => prop_assert!(!e.to_string().contains('\n'), "not one line: {e}"),
    }
    Ok(())
}

/// A document of random fragments: properties that refer to each other, macros that
/// call each other (with blocks), expressions, conditions.
fn xacro_fragments() -> impl Strategy<Value = String> {
    let fragment = (0usize..11, 0usize..4, 0usize..4, "[-+*/%()0-9.a-z ]{0,12}").prop_map(|(kind, i, j, expr)| {
        let expr = expr.replace('<', "&lt;");
        match kind {
            0 => format!("<xacro:property name=\"p{i}\" value=\"${{p{j} {expr}}}\"/>"),
            1 => format!("<xacro:property name=\"p{i}\" value=\"{expr}\"/>"),
            2 => format!("<xacro:macro name=\"m{i}\" params=\"a:=1 *b\"><l v=\"${{a}}\"/><xacro:insert_block name=\"b\"/><xacro:m{j} a=\"${{a+1}}\"><x/></xacro:m{j}></xacro:macro>"),
            3 => format!("<xacro:macro name=\"m{i}\" params=\"a:=^ **b\"><xacro:insert_block name=\"b\"/></xacro:macro>"),
            4 => format!("<xacro:m{i} a=\"{expr}\"><y v=\"${{p{j}}}\"/></xacro:m{i}>"),
            5 => format!("<v x=\"${{{expr}}}\"/>"),
            6 => format!("<xacro:if value=\"${{p{i} {expr}}}\"><z/></xacro:if>"),
            7 => format!("<xacro:arg name=\"a{i}\" default=\"{expr}\"/><w v=\"$(arg a{j})\"/>"),
            8 => format!("<xacro:property name=\"b{i}\"><xacro:m{j}><q/></xacro:m{j}></xacro:property><xacro:insert_block name=\"b{j}\"/>"),
            9 => format!("<v x=\"$(eval {expr})\"/>"),
            _ => format!("<xacro:call macro=\"m{i}\"><r/></xacro:call>"),
        }
    });
    proptest::collection::vec(fragment, 0..14).prop_map(|parts| {
        format!(
            "<robot name=\"f\" xmlns:xacro=\"http://ros.org/wiki/xacro\">{}</robot>",
            parts.concat()
        )
    })
}

/// The bytes of a small built map (one bitset word per cube).
fn map_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let arm = parse_toml(SMALL_ARM, "small").unwrap();
        let settings = MapSettings {
            voxel: dexspace::grid::VoxelSize::new(1.0).unwrap(),
            attitudes: AttitudeSet::parse("euler:120").unwrap(),
            samples: 2_000,
            workspace: dexspace::dexterity::WorkspaceMode::Sampled,
            seed: 3,
            effort: MapEffort::Fast,
            ik: MapSettings::default_ik(),
            method: dexspace::ik::IkMethod::Numeric,
            collision: None,
        };
        let map: DexterityMap = dexterity::build(&arm, &settings, &NoProgress).unwrap();
        to_bytes(&map)
    })
}

/// Rewrites the trailing FNV-1a checksum of map bytes to match their body, so the
/// parser gets past the integrity check.
fn fix_checksum_of(bytes: &mut [u8]) {
    if bytes.len() >= 8 {
        let body = bytes.len() - 8;
        let mut h = Fnv1a::new();
        h.bytes(&bytes[..body]);
        bytes[body..].copy_from_slice(&h.finish().to_le_bytes());
    }
}

fn paper_7r() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| Model::load("paper-7r").unwrap())
}

fn digit_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| parse_toml(DIGIT_NAMES, "digit_names.toml").unwrap())
}

/// One edit of a text or byte string.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace `len` bytes at `at` (fractions of the length) by `with`.
    Splice { at: f64, len: usize, with: Vec<u8> },
    /// Duplicate a slice at `at` of `len` bytes `times` times.
    Repeat { at: f64, len: usize, times: usize },
    /// Cut the input at `at`.
    Truncate { at: f64 },
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0, 0usize..16, proptest::collection::vec(any::<u8>(), 0..16))
            .prop_map(|(at, len, with)| Edit::Splice { at, len, with }),
        (0.0..1.0, 1usize..64, 1usize..64).prop_map(|(at, len, times)| Edit::Repeat { at, len, times }),
        (0.0..1.0).prop_map(|at| Edit::Truncate { at }),
    ]
}

/// Tokens that matter to the text formats, to splice in.
fn token() -> impl Strategy<Value = Vec<u8>> {
    prop::sample::select(vec![
        "=",
        "[",
        "]",
        "[[joints]]",
        "\"",
        "'",
        "1e308",
        "-1e308",
        "nan",
        "inf",
        "-0",
        "1e-320",
        ",",
        "\n",
        "<",
        ">",
        "/>",
        "</",
        "<joint",
        "<link",
        "<!--",
        "-->",
        "<![CDATA[",
        "]]>",
        "<!DOCTYPE r [<!ENTITY e \"x\">]>",
        "&e;",
        "&amp;",
        "type=\"fixed\"",
        "type=\"prismatic\"",
        "xyz=\"1 2\"",
        "rpy=\"nan 0 0\"",
        "\u{0}",
        "\u{1b}",
        "é",
        "99999999999999999999999",
        "${",
        "}",
        "$(",
        ")",
        "$${",
        "$(arg x)",
        "$(find p)",
        "${p*2}",
        "${2**64}",
        "<xacro:property name=\"p\" value=\"${p}\"/>",
        "<xacro:macro name=\"m\" params=\"a:=^|1 *b\">",
        "</xacro:macro>",
        "<xacro:m a=\"1\"><x/></xacro:m>",
        "<xacro:insert_block name=\"b\"/>",
        "<xacro:if value=\"",
        "</xacro:if>",
        "<xacro:include filename=\"",
    ])
    .prop_map(|t| t.as_bytes().to_vec())
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let pos = |at: f64, len: usize| ((at * len as f64) as usize).min(len);
        match e {
            Edit::Splice { at, len, with } => {
                let start = pos(*at, bytes.len());
                let end = (start + len).min(bytes.len());
                bytes.splice(start..end, with.iter().copied());
            }
            Edit::Repeat { at, len, times } => {
                let start = pos(*at, bytes.len());
                let end = (start + len).min(bytes.len());
                let piece = bytes[start..end].to_vec();
                for _ in 0..*times {
                    bytes.splice(end..end, piece.iter().copied());
                }
            }
            Edit::Truncate { at } => bytes.truncate(pos(*at, bytes.len())),
        }
        // Keep every input small: a linear parser then answers at once.
        bytes.truncate(64 * 1024);
    }
    bytes
}

/// Edits mixing random bytes and format tokens.
fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let tokened = (0.0..1.0f64, 0usize..8, token()).prop_map(|(at, len, with)| Edit::Splice { at, len, with });
    proptest::collection::vec(prop_oneof![edit(), tokened], 1..8)
}

fn text(bytes: Vec<u8>) -> String {
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Text from the characters that the CLI's value syntax uses.
fn cli_text() -> impl Strategy<Value = String> {
    proptest::string::string_regex(
        "([0-9]{0,30}|[-+.eE,; =#:°]|rad|deg|m|nan|inf|name:|j[0-9]|best|initial|\u{1b}|é|[\t\n ]){0,12}",
    )
    .unwrap()
}

proptest! {
    #[test]
    fn robot_toml_never_panics(edits in edits(), base in prop::sample::select(vec![PAPER_7R, SMALL_ARM, DIGIT_NAMES, UR5_COLLISION])) {
        limit_memory();
        let _ = parse_toml(&text(apply(base.as_bytes().to_vec(), &edits)), "fuzz.toml");
    }

    #[test]
    fn arbitrary_text_as_toml_never_panics(s in "\\PC{0,400}") {
        limit_memory();
        let _ = parse_toml(&s, "fuzz.toml");
    }

    #[test]
    fn urdf_never_panics(edits in edits(), base in prop::sample::select(vec![FIXED_URDF, GENERAL_URDF])) {
        limit_memory();
        let _ = parse_urdf(&text(apply(base.as_bytes().to_vec(), &edits)), "fuzz.urdf", None, None);
    }

    #[test]
    fn urdf_nesting_of_any_depth_returns(depth in 0usize..60_000, open in prop::sample::select(vec!["<a>", "<link name=\"x\">", "<robot>", "<a b='>'>"])) {
        limit_memory();
        let body = open.repeat(depth);
        let _ = parse_urdf(&format!("<robot name=\"r\">{body}</robot>"), "deep.urdf", None, None);
    }

    #[test]
    fn xacro_never_panics(edits in edits(), base in prop::sample::select(vec![UR5_XACRO, XACRO_MIX])) {
        limit_memory();
        expand_checked(&text(apply(base.as_bytes().to_vec(), &edits)))?;
    }

    #[test]
    fn xacro_from_fragments_never_panics(doc in xacro_fragments()) {
        limit_memory();
        expand_checked(&doc)?;
    }

    #[test]
    fn xacro_expressions_never_panic(expr in "[-+*/%()0-9.a-z<>=!'\",\\[\\] ]{0,40}") {
        let escaped = expr.replace('&', "&amp;").replace('<', "&lt;").replace('"', "&quot;");
        expand_checked(&format!("<robot><v x=\"${{{escaped}}}\"/><t>${{{escaped}}}</t></robot>"))?;
    }

    #[test]
    fn map_bytes_never_panic(edits in proptest::collection::vec(edit(), 1..6), fix_checksum in any::<bool>()) {
        limit_memory();
        let mut bytes = apply(map_bytes().to_vec(), &edits);
        // With a valid checksum the parser gets past the integrity check and meets
        // the forged sizes and keys themselves.
        if fix_checksum {
            fix_checksum_of(&mut bytes);
        }
        let _ = from_bytes(&bytes, Path::new("fuzz.dexmap"));
    }

    #[test]
    fn random_bytes_as_a_map_never_panic(mut bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        limit_memory();
        if bytes.len() > 8 {
            bytes[..8].copy_from_slice(b"DEXMAP\r\n");
        }
        let _ = from_bytes(&bytes, Path::new("fuzz.dexmap"));
    }

    #[test]
    fn cli_number_parsers_never_panic(s in cli_text()) {
        let _ = args::split_list(&s);
        let _ = args::parse_numbers::<3>(&s, "--point");
        // `ik --pose` is `parse_numbers::<6>` plus a rotation of finite angles.
        if let Ok([x, y, z, a, b, g]) = args::parse_numbers::<6>(&s, "--pose") {
            prop_assert!([x, y, z, a, b, g].iter().all(|v| v.is_finite()));
        }
        for kind in [JointKind::Revolute, JointKind::Prismatic] {
            if let Ok(v) = args::parse_joint_value(&s, kind) {
                prop_assert!(v.is_finite());
            }
        }
        let _ = args::parse_configuration(paper_7r(), &s);
    }

    #[test]
    fn lock_and_joint_references_never_panic(specs in proptest::collection::vec(cli_text(), 0..4)) {
        for model in [paper_7r(), digit_model()] {
            if let Ok(locks) = args::parse_locks(model, &specs) {
                prop_assert!(locks.iter().all(|l| l.source_index() < model.dof() && l.value().is_finite()));
            }
            for s in &specs {
                if let Ok(r) = s.parse::<JointRef>() {
                    let _ = model.resolve_joint_ref(&r);
                }
            }
        }
    }

    #[test]
    fn plan_csv_never_panics(edits in edits(), base in prop::sample::select(vec![PLAN_CSV, "1,2,3\n4,5,6\n", "x,y,z\n0,0,0\n"])) {
        let text = text(apply(base.as_bytes().to_vec(), &edits));
        if let Ok(rows) = plan_csv::parse(&text, Path::new("fuzz.csv")) {
            // What parses is rows of finite numbers, 3 or 4 columns alike.
            prop_assert!(!rows.is_empty());
            prop_assert!(rows.iter().all(|r| r.point.iter().all(|v| v.is_finite())
                && r.dexterity.is_none_or(f64::is_finite)));
            prop_assert!(rows.iter().all(|r| r.dexterity.is_some() == rows[0].dexterity.is_some()));
            let map = from_bytes(map_bytes(), Path::new("m")).expect("the fuzz map loads");
            let _ = plan_csv::check_against_map(Path::new("fuzz.csv"), &rows, &map);
        }
    }

    #[test]
    fn arbitrary_text_as_plan_csv_never_panics(s in "\\PC{0,400}") {
        let _ = plan_csv::parse(&s, Path::new("fuzz.csv"));
    }

    #[test]
    fn trajectory_table_rows_never_panic(edits in edits(), row in 0usize..4) {
        let text = text(apply(TRAJECTORY_CSV.as_bytes().to_vec(), &edits));
        if let Ok(q) = dexspace::recover::parse_table_row(&text, Path::new("fuzz.csv"), paper_7r(), row) {
            prop_assert_eq!(q.len(), 7);
            prop_assert!(q.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn trajectory_tables_and_tolerance_tasks_never_panic(edits in edits(), every in 0usize..5) {
        let text = text(apply(TRAJECTORY_CSV.as_bytes().to_vec(), &edits));
        let path = Path::new("fuzz.csv");
        if let Ok(table) = dexspace::recover::TrajectoryTable::parse(&text, path, paper_7r()) {
            prop_assert!(table.rows.iter().all(|r| r.len() == 7 && r.iter().all(|v| v.is_finite())));
            let request = dexspace::recover::ToleranceRequest { every: Some(every), ..Default::default() };
            if let Ok(task) = request.task(paper_7r(), &table, path) {
                prop_assert!(!task.instants.is_empty() && task.instants.iter().all(|&t| t < table.rows.len()));
            }
        }
    }

    #[test]
    fn a_map_file_reads_as_its_bytes_parse(edits in proptest::collection::vec(edit(), 0..4), fix_checksum in any::<bool>()) {
        limit_memory();
        let mut bytes = apply(map_bytes().to_vec(), &edits);
        if fix_checksum {
            fix_checksum_of(&mut bytes);
        }
        // The streaming, size-checked file reader accepts exactly what the
        // in-memory parser accepts (a second reading of the same format).
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fuzz.dexmap");
        std::fs::write(&path, &bytes).unwrap();
        let from_file = mapfile::load(&path);
        let in_memory = from_bytes(&bytes, &path);
        prop_assert_eq!(from_file.is_ok(), in_memory.is_ok(), "file: {:?} memory: {:?}",
            from_file.as_ref().err().map(ToString::to_string), in_memory.as_ref().err().map(ToString::to_string));
    }

    #[test]
    fn toml_link_geometry_never_panics(edits in edits()) {
        let text = text(apply(UR5_COLLISION.as_bytes().to_vec(), &edits));
        let model = parse_toml(UR5_COLLISION, "ur5-collision.toml").unwrap();
        let _ = dexspace::collision::toml_geometry(&text, "fuzz.toml", &model);
    }

    #[test]
    fn scene_toml_never_panics(edits in edits()) {
        let text = text(apply(SCENE.as_bytes().to_vec(), &edits));
        if let Ok(scene) = dexspace::collision::parse_scene(&text, "fuzz.toml", Path::new("/nonexistent")) {
            prop_assert!(scene.obstacles().len() <= SCENE.len());
        }
    }

    #[test]
    fn srdf_never_panics(edits in edits()) {
        let text = text(apply(SRDF.as_bytes().to_vec(), &edits));
        if let Ok(pairs) = dexspace::collision::srdf::parse_srdf(&text, "fuzz.srdf") {
            prop_assert!(pairs.iter().all(|(a, b)| !a.is_empty() && !b.is_empty()));
        }
    }

    #[test]
    fn mesh_files_never_panic(edits in proptest::collection::vec(edit(), 0..6), kind in 0usize..3) {
        limit_memory();
        let (ext, base) = match kind {
            0 => ("stl", binary_stl()),
            1 => ("stl", ASCII_STL.as_bytes().to_vec()),
            _ => ("obj", OBJ.as_bytes().to_vec()),
        };
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(format!("m.{ext}")), apply(base, &edits)).unwrap();
        let urdf = dir.path().join("m.urdf");
        std::fs::write(&urdf, mesh_urdf(ext)).unwrap();
        let robot = urdf.to_str().unwrap();
        let model = Model::load(robot).unwrap();
        if let Ok(Some(g)) = dexspace::collision::load_geometry(robot, &model, &dexspace::collision::PackageResolver::new()) {
            prop_assert!(!g.links().is_empty());
        }
    }
}

/// The mesh fuzz's unmutated inputs load: its cases start from meshes that parse.
#[test]
fn the_mesh_fuzz_bases_load() {
    for (ext, base) in [
        ("stl", binary_stl()),
        ("stl", ASCII_STL.as_bytes().to_vec()),
        ("obj", OBJ.as_bytes().to_vec()),
    ] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(format!("m.{ext}")), base).unwrap();
        let urdf = dir.path().join("m.urdf");
        std::fs::write(&urdf, mesh_urdf(ext)).unwrap();
        let robot = urdf.to_str().unwrap();
        let model = Model::load(robot).unwrap();
        let g = dexspace::collision::load_geometry(robot, &model, &dexspace::collision::PackageResolver::new());
        assert!(matches!(g, Ok(Some(_))), "{ext}: {:?}", g.err().map(|e| e.to_string()));
    }
    assert!(
        dexspace::collision::parse_scene(
            SCENE.replace("\"mesh\"", "\"sphere\"\nradius = 1").as_str(),
            "s.toml",
            Path::new(".")
        )
        .is_ok()
    );
    assert_eq!(dexspace::collision::srdf::parse_srdf(SRDF, "s.srdf").unwrap().len(), 2);
}
