//! Helpers shared by the integration tests: running the binary, its exit-code and
//! one-line-error conventions, temporary folders, fixture robots, a few small oracles.
//! Each test binary uses a different subset, hence the module-wide `dead_code` allowance.
#![allow(dead_code)]

pub mod planner;
pub mod png;

use dexspace::math::Real;
use dexspace::model::Model;

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `dexspace ARGS`, asserting it never panics or prints a backtrace.
pub fn dexspace(args: &[&str]) -> Output {
    dexspace_in(None, args)
}

/// [`dexspace`] with the working directory set to `dir`.
pub fn dexspace_in(dir: Option<&Path>, args: &[&str]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_dexspace"));
    command.args(args).env_remove("RUST_BACKTRACE");
    if let Some(dir) = dir {
        command.current_dir(dir);
    }
    let out = command.output().expect("the dexspace binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace") && !stderr.contains("RUST_BACKTRACE"),
        "{args:?}: stderr shows a panic: {stderr}"
    );
    out
}

/// The command's stdout as text.
pub fn stdout_of(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("stdout is UTF-8")
}

/// The words of `line` split at white space: an argument list written on one line
/// (for values without spaces; paths go in as separate arguments).
pub fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// `words(line)` followed by `rest`.
pub fn args_of<'a>(line: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    let mut args = words(line);
    args.extend_from_slice(rest);
    args
}

/// The small map of the paper arm with joint 6 locked at 149° that the CLI tests plan
/// and follow on: 2 m cubes, 20 000 samples (seconds to build).
pub const SMALL_J6_MAP: &str = "map --lock 6=149 --voxel 2 --samples 20000 --quiet";

/// Builds [`SMALL_J6_MAP`] with the extra arguments `extra` (e.g. `--step 120`) at `path`.
pub fn build_small_j6_map(path: &Path, extra: &[&str]) {
    let mut args = args_of(SMALL_J6_MAP, extra);
    args.extend(["--out", s(path)]);
    succeeds(&args);
}

/// [`SMALL_J6_MAP`] at the 120° Euler step (27 attitudes, none repeated), built once
/// per test binary in a folder that lives as long as the binary.
pub fn shared_small_j6_map() -> &'static Path {
    static MAP: std::sync::OnceLock<(tempfile::TempDir, PathBuf)> = std::sync::OnceLock::new();
    let (_, path) = MAP.get_or_init(|| {
        let dir = temp_dir();
        let path = dir.path().join("j6.dexmap");
        build_small_j6_map(&path, &["--step", "120"]);
        (dir, path)
    });
    path
}

/// Runs `map ARGS --quiet --json --out OUT`, which must succeed: the run's output
/// (for its stderr) and its JSON.
pub fn map_json(line: &str, out: &Path) -> (Output, Value) {
    let mut args = args_of("map", &words(line));
    args.extend(["--quiet", "--json", "--out", s(out)]);
    let o = dexspace(&args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    let json = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e})"));
    (o, json)
}

/// Runs a command that must exit with `code`; returns its stdout.
pub fn exits(args: &[&str], code: i32) -> String {
    let out = dexspace(args);
    assert_eq!(
        out.status.code(),
        Some(code),
        "{args:?}: stdout {} stderr {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    stdout_of(&out)
}

/// Runs a successful command (exit 0) and returns its stdout.
pub fn succeeds(args: &[&str]) -> String {
    exits(args, 0)
}

/// The UR5 with collision capsules and its example cell (robots/, docs/collision.md).
pub const UR5_COLLISION: &str = "robots/ur5-collision.toml";
pub const CELL_SCENE: &str = "robots/cell-scene.toml";

/// Writes a small, fast map of the capsule UR5 to `map` (wrist 3 locked, 8 tool axes,
/// 0.3 m cubes, `samples` workspace samples).
pub fn ur5_collision_map(map: &str, samples: &str) {
    ur5_axis_map(UR5_COLLISION, map, samples);
}

/// Writes a small, fast map of `robot` (a UR5 file or `ur5`) to `map`: joint 6 locked
/// at 0, 8 tool axes, 0.3 m cubes, `samples` workspace samples.
pub fn ur5_axis_map(robot: &str, map: &str, samples: &str) {
    succeeds(&[
        "map",
        "--robot",
        robot,
        "--lock",
        "6=0",
        "--attitudes",
        "directions:8",
        "--voxel",
        "0.3",
        "--samples",
        samples,
        "--quiet",
        "--out",
        map,
    ]);
}

/// Runs a successful command and parses its stdout as JSON.
pub fn json_of(args: &[&str]) -> Value {
    let text = succeeds(args);
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {text}"))
}

/// Asserts exit code 2, nothing on stdout, exactly one stderr line `dexspace: error: …`
/// containing every one of `needles`, and no file at any of `no_files`.
pub fn rejects_leaving(args: &[&str], needles: &[&str], no_files: &[&Path]) {
    let out = dexspace(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}: stdout {}", stdout_of(&out));
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: stderr is not one line: {stderr}");
    assert!(lines[0].starts_with("dexspace: error: "), "{args:?}: {stderr}");
    for needle in needles {
        assert!(lines[0].contains(needle), "{args:?}: `{needle}` not in: {stderr}");
    }
    for f in no_files {
        assert!(!f.exists(), "{args:?}: left {}", f.display());
    }
}

/// [`rejects_leaving`] with no files to check.
pub fn rejects(args: &[&str], needles: &[&str]) {
    rejects_leaving(args, needles, &[]);
}

/// The test venv's Python, `.venv-test` at the repository root, made by
/// scripts/install-test-deps.sh (`$DEXSPACE_TEST_PYTHON` overrides it). The path
/// whether or not it exists.
pub fn test_venv_python_path() -> PathBuf {
    std::env::var_os("DEXSPACE_TEST_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv-test/bin/python"))
}

/// [`test_venv_python_path`], which must exist: `part` names the install part of
/// scripts/install-test-deps.sh that makes it with the packages the test needs.
pub fn test_venv_python(part: &str) -> PathBuf {
    let path = test_venv_python_path();
    assert!(
        path.is_file(),
        "{} is missing: run scripts/install-test-deps.sh {part} to make the test venv",
        path.display()
    );
    path
}

/// A fresh temporary folder, removed when the value drops.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// A path as `&str`, for argument lists.
pub fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// Writes `text` to `dir/name` and returns the path as a string.
pub fn write_file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write a test input");
    path.to_str().expect("UTF-8 path").to_string()
}

/// The path of `tests/fixtures/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// The text of `tests/fixtures/NAME`.
pub fn fixture_text(name: &str) -> String {
    std::fs::read_to_string(fixture(name)).unwrap_or_else(|e| panic!("fixture {name}: {e}"))
}

/// Loads the robot `tests/fixtures/NAME`.
pub fn fixture_robot(name: &str) -> Model {
    Model::load(fixture(name).to_str().expect("UTF-8 path")).unwrap_or_else(|e| panic!("fixture {name}: {e}"))
}

/// Runs `f` in a rayon pool of `threads` threads (determinism tests).
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
        .install(f)
}

/// 64-bit FNV-1a, the checksum of `.dexmap` files and attitude-set fingerprints
/// (checked against the published test vectors in tests/dexterity/mapfile.rs).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |hash, byte| (hash ^ u64::from(*byte)).wrapping_mul(PRIME))
}

/// Degrees to radians, element by element (configurations written in degrees).
pub fn deg(v: &[Real]) -> Vec<Real> {
    v.iter().map(|x| x.to_radians()).collect()
}

/// `model` with its joint `joint` (0-based, in the robot as first loaded) locked at `degrees`.
pub fn locked(model: &Model, joint: usize, degrees: Real) -> Model {
    dexspace::fault::lock_one(model, joint, degrees.to_radians()).expect("a valid lock")
}

/// Map settings of a sampled workspace (`samples` random configurations, `seed`),
/// `voxel` m cubes, the attitude set `attitudes` (e.g. `euler:120`), the default IK
/// budget, no collision checks.
pub fn sampled_settings(
    voxel: Real,
    attitudes: &str,
    samples: usize,
    seed: u64,
    effort: dexspace::dexterity::MapEffort,
    method: dexspace::ik::IkMethod,
) -> dexspace::dexterity::MapSettings {
    dexspace::dexterity::MapSettings {
        voxel: dexspace::grid::VoxelSize::new(voxel).unwrap(),
        attitudes: dexspace::attitude::AttitudeSet::parse(attitudes).unwrap(),
        samples,
        workspace: dexspace::dexterity::WorkspaceMode::Sampled,
        seed,
        effort,
        ik: dexspace::dexterity::MapSettings::default_ik(),
        method,
        collision: None,
    }
}

/// A configuration drawn uniformly within the model's joint limits.
pub fn random_q(model: &Model, rng: &mut Xoshiro256PlusPlus) -> Vec<Real> {
    model
        .joints()
        .iter()
        .map(|joint| rng.random_range(joint.limits.lower..=joint.limits.upper))
        .collect()
}

/// The TOML of a Cartesian gantry named `name`: prismatic joints z, then -y, then x in
/// modified DH (tool position `(q3, -q2, q1)` at the identity attitude), each within
/// `±half_range` (m). Further joints and a `[tool]` table may be appended.
pub fn gantry_text(name: &str, half_range: Real) -> String {
    let joint = |joint: &str, alpha: Real, theta: Real| {
        format!(
            "[[joints]]\nname = \"{joint}\"\ntype = \"prismatic\"\na = 0.0\nalpha = {alpha}\nd = 0.0\n\
             theta = {theta}\nlimits = [{}, {half_range}]\n",
            -half_range
        )
    };
    format!(
        "name = \"{name}\"\nconvention = \"modified-dh\"\n{}{}{}",
        joint("z", 0.0, 0.0),
        joint("minus-y", 90.0, 90.0),
        joint("x", 90.0, 0.0)
    )
}

/// The TOML of a planar 2R arm in the x-y plane: links `l1`, `l2` (m), revolute
/// joints about z with the given limits (deg).
pub fn planar_2r_text(l1: Real, l2: Real, limits_deg: [[Real; 2]; 2]) -> String {
    format!(
        r#"name = "planar-2r"
convention = "modified-dh"

[[joints]]
a = 0.0
alpha = 0.0
d = 0.0
theta = 0.0
limits = [{}, {}]

[[joints]]
a = {l1}
alpha = 0.0
d = 0.0
theta = 0.0
limits = [{}, {}]

[tool]
xyz = [{l2}, 0, 0]
"#,
        limits_deg[0][0], limits_deg[0][1], limits_deg[1][0], limits_deg[1][1]
    )
}

/// A planar 2R arm (see [`planar_2r_text`]).
pub fn planar_2r(l1: Real, l2: Real, limits_deg: [[Real; 2]; 2]) -> Model {
    dexspace::model::file::parse_toml(&planar_2r_text(l1, l2, limits_deg), "planar-2r test robot")
        .expect("a valid planar 2R arm")
}

/// The most dexterous cube of `map` and its most dexterous neighbour (cell order breaks
/// ties): centres (m) of a short, well-reachable path.
pub fn dexterous_pair(map: &dexspace::dexterity::DexterityMap) -> ([Real; 3], [Real; 3]) {
    let best = |cells: &mut dyn Iterator<Item = usize>| {
        cells.fold(None, |acc: Option<usize>, n| match acc {
            Some(a) if map.cell_dexterity(a) >= map.cell_dexterity(n) => Some(a),
            _ => Some(n),
        })
    };
    let first = best(&mut (0..map.len())).unwrap();
    let key = map.cells()[first].key;
    let mut neighbours = dexspace::grid::NEIGHBOUR_OFFSETS
        .iter()
        .filter_map(|o| key.checked_offset(o[0], o[1], o[2]))
        .filter_map(|k| map.cell_index(k));
    let second = best(&mut neighbours).unwrap();
    let centre = |n: usize| {
        let c = map.centre(map.cells()[n].key);
        [c.x, c.y, c.z]
    };
    (centre(first), centre(second))
}

/// Pitch limit (deg) of [`gantry_wrist`]: the tool z axis reaches exactly the
/// directions within this angle of world +z.
pub const GANTRY_WRIST_PITCH_DEG: Real = 60.0;

/// The URDF of a 5-joint "gantry with a wrist": prismatic x, y, z (each within
/// ±1.6 m) carrying a yaw joint about z (±179.99°) and a pitch joint about y
/// (±[`GANTRY_WRIST_PITCH_DEG`]), all at one point. Tool position `(x, y, z)`, tool
/// z axis `Rz(yaw)·Ry(pitch)·ẑ = (cos yaw·sin p, sin yaw·sin p, cos p)`: every
/// direction `d` with `d_z ≥ cos 60° = 1/2` is reached at every point of the box,
/// with the roll about it fixed by the two angles, and no other direction.
pub fn gantry_wrist_urdf() -> String {
    let pitch = GANTRY_WRIST_PITCH_DEG.to_radians();
    let yaw = 179.99_f64.to_radians();
    let joint = |name: &str, kind: &str, parent: &str, child: &str, axis: &str, limit: Real| {
        format!(
            r#"  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="{axis}"/><limit lower="{}" upper="{limit}" effort="1" velocity="1"/></joint>
"#,
            -limit
        )
    };
    let mut text = String::from("<robot name=\"gantry-wrist\">\n");
    for link in ["base", "l1", "l2", "l3", "l4", "tool"] {
        text.push_str(&format!("  <link name=\"{link}\"/>\n"));
    }
    text.push_str(&joint("x", "prismatic", "base", "l1", "1 0 0", 1.6));
    text.push_str(&joint("y", "prismatic", "l1", "l2", "0 1 0", 1.6));
    text.push_str(&joint("z", "prismatic", "l2", "l3", "0 0 1", 1.6));
    text.push_str(&joint("yaw", "revolute", "l3", "l4", "0 0 1", yaw));
    text.push_str(&joint("pitch", "revolute", "l4", "tool", "0 1 0", pitch));
    text.push_str("</robot>\n");
    text
}

/// The model of [`gantry_wrist_urdf`].
pub fn gantry_wrist() -> Model {
    dexspace::model::urdf::parse_urdf(&gantry_wrist_urdf(), "gantry-wrist test robot", None, None)
        .expect("a valid gantry with a wrist")
}
