//! The map commands of the `dexspace` binary (issue "Dexterity space"): `workspace`,
//! `map`, `query`, `export`, `plot` and `bench map`. Results go to files that are
//! read back here by independent parsers (CSV by hand, the `.npy` header byte by
//! byte); bad input exits 2 with one line on stderr and leaves no output file.
//! Maps are small (2 m cubes, 27 attitudes, 20 000 samples) so each run is quick.

use crate::common;

use common::{exits, fixture_text, fnv1a, json_of, rejects_leaving, s, succeeds, temp_dir};
use serde_json::Value;
use std::path::{Path, PathBuf};

const SMALL: [&str; 6] = ["--voxel", "2", "--samples", "20000", "--step", "120"];

fn small_map(dir: &Path, name: &str, extra: &[&str]) -> (PathBuf, Value) {
    let out = dir.join(name);
    let mut args = vec!["map"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--quiet", "--json", "--out", s(&out)]);
    let summary = json_of(&args);
    (out, summary)
}

/// `x,y,z,D` rows of an exported CSV, parsed by hand.
fn read_csv(path: &Path, columns: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(columns));
    let width = columns.split(',').count();
    lines
        .map(|l| {
            let row: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(row.len(), width, "{l}");
            row
        })
        .collect()
}

/// Parses a version-1 `.npy` file by hand: magic, header dict, then little-endian f64s.
fn read_npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "npy magic");
    assert_eq!(b[6], 1, "npy major version");
    let header_len = u16::from_le_bytes([b[8], b[9]]) as usize;
    let data_start = 10 + header_len;
    assert_eq!(data_start % 64, 0, "npy data is 64-byte aligned");
    let header = std::str::from_utf8(&b[10..data_start]).unwrap();
    assert!(header.ends_with('\n'));
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape_at = header.find("'shape': (").expect("shape key") + "'shape': (".len();
    let shape_end = shape_at + header[shape_at..].find(')').unwrap();
    let shape: Vec<usize> = header[shape_at..shape_end]
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect();
    let data: Vec<f64> = b[data_start..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!((b.len() - data_start) % 8, 0);
    assert_eq!(data.len(), shape.iter().product::<usize>());
    (shape, data)
}

#[test]
fn map_json_reports_its_summary() {
    let dir = temp_dir();
    let (out, j) = small_map(dir.path(), "m.dexmap", &["--lock", "6=149"]);
    for key in ["voxels", "reachable_voxels", "mean_dexterity", "seconds", "ik_queries"] {
        assert!(j.get(key).is_some(), "missing `{key}` in {j}");
    }
    let voxels = j["voxels"].as_u64().unwrap();
    let reachable = j["reachable_voxels"].as_u64().unwrap();
    assert!(voxels > 100 && reachable > 0 && reachable <= voxels, "{j}");
    let d = j["mean_dexterity"].as_f64().unwrap();
    assert!(d > 0.0 && d < 1.0, "{j}");
    assert!(j["seconds"].as_f64().unwrap() >= 0.0);
    // Joint 6 locked has a closed form: `--ik auto` decides every (cube, attitude)
    // pair analytically, and the IK queries are the workspace fill's.
    assert_eq!(j["ik"], "analytic", "{j}");
    assert_eq!(j["analytic_pairs"].as_u64().unwrap(), voxels * 27, "{j}");
    // The numerical solver makes at least one IK query per pair.
    let (_, numeric) = small_map(dir.path(), "n.dexmap", &["--lock", "6=149", "--ik", "numeric"]);
    assert_eq!(numeric["ik"], "numeric", "{numeric}");
    assert_eq!(numeric["analytic_pairs"].as_u64().unwrap(), 0, "{numeric}");
    assert!(numeric["ik_queries"].as_u64().unwrap() >= voxels * 27, "{numeric}");
    assert!(out.is_file());
    // Without --json the text summary names the robot, the lock and the file.
    let out2 = dir.path().join("m2.dexmap");
    let mut args = vec!["map"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(&["--lock", "6=149", "--quiet", "--out", s(&out2)]);
    let text = succeeds(&args);
    assert!(
        text.contains("paper-7r") && text.contains("joint 6 locked at 149°") && text.contains("m2.dexmap"),
        "{text}"
    );
    // The same settings give the same map (the stats block aside).
    let (a, b) = (std::fs::read(&out).unwrap(), std::fs::read(&out2).unwrap());
    let cells = |v: &[u8]| {
        let json_len = u64::from_le_bytes(v[12..20].try_into().unwrap()) as usize;
        v[20 + json_len..v.len() - 8].to_vec()
    };
    assert_eq!(cells(&a), cells(&b));
}

#[test]
fn query_export_and_npy_agree() {
    let dir = temp_dir();
    let (map, j) = small_map(dir.path(), "m.dexmap", &["--lock", "6=149"]);
    let csv = dir.path().join("m.csv");
    let text = succeeds(&["export", "--map", s(&map), "--out", s(&csv)]);
    assert!(text.contains("rows"), "{text}");
    let rows = read_csv(&csv, "x,y,z,D");
    assert_eq!(rows.len() as u64, j["voxels"].as_u64().unwrap(), "one row per cube");
    let mean = rows.iter().map(|r| r[3]).sum::<f64>() / rows.len() as f64;
    assert!((mean - j["mean_dexterity"].as_f64().unwrap()).abs() < 1e-12);
    for r in &rows {
        // Centres on multiples of the voxel; D a multiple of 1/27.
        for c in &r[..3] {
            assert!((c / 2.0 - (c / 2.0).round()).abs() < 1e-12, "{r:?}");
        }
        assert!(
            (r[3] * 27.0 - (r[3] * 27.0).round()).abs() < 1e-9 && (0.0..=1.0).contains(&r[3]),
            "{r:?}"
        );
    }
    // Query a point off-centre in a few cubes: same cube, same D as the CSV row.
    for r in rows.iter().step_by(rows.len() / 7) {
        let point = format!("{},{},{}", r[0] + 0.9, r[1] - 0.6, r[2] + 0.3);
        let q = json_of(&["query", "--map", s(&map), "--point", &point, "--json"]);
        let cube: Vec<f64> = q["cube"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() * 2.0)
            .collect();
        assert_eq!(cube, r[..3].to_vec(), "{q}");
        assert!((q["dexterity"].as_f64().unwrap() - r[3]).abs() < 1e-15, "{q}");
        assert_eq!(q["in_workspace"], true);
        let listed = q["reached_attitudes"].as_array().unwrap().len();
        assert!((listed as f64 / 27.0 - r[3]).abs() < 1e-15);
    }
    // Outside the workspace is a "no" result: the answer on stdout, exit 1.
    let far = exits(&["query", "--map", s(&map), "--point", "500,-500,0", "--json"], 1);
    let far: Value = serde_json::from_str(&far).unwrap();
    assert_eq!(far["in_workspace"], false);
    assert!(far["dexterity"].is_null());
    // The .npy holds the same rows.
    let npy = dir.path().join("m.npy");
    succeeds(&["export", "--map", s(&map), "--out", s(&npy)]);
    let (shape, data) = read_npy(&npy);
    assert_eq!(shape, vec![rows.len(), 4]);
    let flat: Vec<f64> = rows.concat();
    assert_eq!(data, flat);
}

#[test]
fn gantry_map_through_the_cli_is_exact() {
    let dir = temp_dir();
    let robot = dir.path().join("gantry.toml");
    std::fs::write(&robot, fixture_text("gantry_zyz.toml")).unwrap();
    let map = dir.path().join("g.dexmap");
    let j = json_of(&[
        "map",
        "--robot",
        s(&robot),
        "--voxel",
        "1",
        "--samples",
        "20000",
        "--attitudes",
        "uniform:20",
        "--quiet",
        "--json",
        "--out",
        s(&map),
    ]);
    assert_eq!(j["reachable_voxels"], 27, "{j}");
    let csv = dir.path().join("g.csv");
    succeeds(&["export", "--map", s(&map), "--out", s(&csv)]);
    for r in read_csv(&csv, "x,y,z,D") {
        let inside = r[..3].iter().all(|c| c.abs() <= 1.6);
        assert_eq!(r[3], if inside { 1.0 } else { 0.0 }, "{r:?}");
    }
    let q = json_of(&["query", "--map", s(&map), "--point", "0.3,-0.2,-1.4", "--json"]);
    assert_eq!(q["cube"], serde_json::json!([0, 0, -1]));
    assert_eq!(q["centre"], serde_json::json!([0.0, 0.0, -1.0]));
    assert_eq!(q["dexterity"], 1.0);
    let text = succeeds(&["query", "--map", s(&map), "--point", "0.3,-0.2,-1.4"]);
    assert!(text.contains("D = 1.0000") && text.contains("20 of 20"), "{text}");
}

#[test]
fn workspace_points_to_csv_and_npy() {
    let dir = temp_dir();
    let robot = dir.path().join("gantry.toml");
    std::fs::write(&robot, fixture_text("gantry_zyz.toml")).unwrap();
    let csv = dir.path().join("pts.csv");
    let j = json_of(&[
        "workspace",
        "--robot",
        s(&robot),
        "--samples",
        "3000",
        "--out",
        s(&csv),
        "--json",
    ]);
    assert_eq!(j["samples"], 3000);
    let rows = read_csv(&csv, "x,y,z");
    assert_eq!(rows.len(), 3000);
    // The gantry's tool position is its prismatic joint values: uniform in the box.
    for r in &rows {
        assert!(r.iter().all(|c| c.abs() <= 1.6), "{r:?}");
    }
    for axis in 0..3 {
        let mean = rows.iter().map(|r| r[axis]).sum::<f64>() / 3000.0;
        // Uniform on [-1.6, 1.6]: standard deviation 0.92, of the mean 0.017.
        assert!(mean.abs() < 0.1, "axis {axis}: mean {mean}");
        let lo = rows.iter().map(|r| r[axis]).fold(f64::INFINITY, f64::min);
        let hi = rows.iter().map(|r| r[axis]).fold(f64::NEG_INFINITY, f64::max);
        assert!(lo < -1.55 && hi > 1.55, "axis {axis}: [{lo}, {hi}]");
        // serde_json's default float parser may be 1 ulp off; the printed values are exact.
        let (b_lo, b_hi) = (
            j["bounds_min"][axis].as_f64().unwrap(),
            j["bounds_max"][axis].as_f64().unwrap(),
        );
        assert!(
            (b_lo - lo).abs() < 1e-15 && (b_hi - hi).abs() < 1e-15,
            "axis {axis}: {b_lo} {b_hi} vs [{lo}, {hi}]"
        );
    }
    let npy = dir.path().join("pts.npy");
    succeeds(&["workspace", "--robot", s(&robot), "--samples", "3000", "--out", s(&npy)]);
    let (shape, data) = read_npy(&npy);
    assert_eq!(shape, vec![3000, 3]);
    assert_eq!(data, rows.concat(), "same seed, same points");
    // Paper arm with a lock: still N×3.
    let npy7 = dir.path().join("p7.npy");
    succeeds(&["workspace", "--lock", "6=149", "--samples", "500", "--out", s(&npy7)]);
    assert_eq!(read_npy(&npy7).0, vec![500, 3]);
}

#[test]
fn plot_and_bench_map_run_on_a_small_map() {
    let dir = temp_dir();
    let (map, _) = small_map(dir.path(), "m.dexmap", &[]);
    let figures = dir.path().join("fig");
    std::fs::create_dir(&figures).unwrap();
    let text = succeeds(&["plot", "--map", s(&map), "--out", s(&figures)]);
    let written: Vec<PathBuf> = std::fs::read_dir(&figures)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(written.len() >= 4, "{text}");
    for f in &written {
        let bytes = std::fs::read(f).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", f.display());
        assert!(text.contains(s(f)), "{text}");
    }
    // A missing folder is created, as `demo` creates its own; names start with the map's stem.
    let missing = dir.path().join("missing").join("figs");
    succeeds(&["plot", "--map", s(&map), "--out", s(&missing)]);
    assert!(missing.join("m_dexterity_space.png").is_file());
    assert!(missing.join("m_section_z0.png").is_file());

    let mut args = vec!["bench", "map"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(&[
        "--lock",
        "6=149",
        "--audit-cubes",
        "10",
        "--audit-restarts",
        "20",
        "--quiet",
        "--json",
    ]);
    let j = json_of(&args);
    for key in [
        "voxels",
        "mean_dexterity",
        "seconds",
        "ik_queries",
        "cubes_per_second",
        "ik_queries_per_second",
    ] {
        assert!(j.get(key).is_some(), "missing `{key}` in {j}");
    }
    let a = &j["audit"];
    assert_eq!(a["cubes"], 10);
    assert_eq!(a["queries"], 270);
    let rate = a["false_negative_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate), "{j}");
    let (reached, missed) = (a["map_reached"].as_f64().unwrap(), a["missed"].as_f64().unwrap());
    if reached + missed > 0.0 {
        assert!((rate - missed / (reached + missed)).abs() < 1e-12);
    }
}

#[test]
fn bad_map_settings_exit_2_and_write_nothing() {
    let dir = temp_dir();
    let out = dir.path().join("bad.dexmap");
    let o = s(&out);
    rejects_leaving(
        &["map", "--voxel", "0", "--samples", "100", "--out", o],
        &["--voxel 0", "> 0"],
        &[&out],
    );
    rejects_leaving(
        &["map", "--voxel", "-1", "--samples", "100", "--out", o],
        &["--voxel -1"],
        &[&out],
    );
    rejects_leaving(
        &["map", "--voxel", "inf", "--samples", "100", "--out", o],
        &["--voxel inf"],
        &[&out],
    );
    rejects_leaving(
        &["map", "--voxel", "1e-4", "--samples", "2000", "--out", o],
        &["voxel", "memory"],
        &[&out],
    );
    rejects_leaving(
        &["map", "--step", "7", "--samples", "100", "--out", o],
        &["--step 7", "does not divide 360"],
        &[&out],
    );
    rejects_leaving(&["map", "--samples", "0", "--out", o], &["--samples 0"], &[&out]);
    rejects_leaving(
        &["map", "--attitudes", "uniform:0", "--samples", "100", "--out", o],
        &["uniform:0"],
        &[&out],
    );
    rejects_leaving(
        &["map", "--lock", "6=149", "--lock", "6=10", "--out", o],
        &["twice"],
        &[&out],
    );
    let nowhere = dir.path().join("no/such/dir/m.dexmap");
    rejects_leaving(
        &["map", "--samples", "100", "--out", s(&nowhere)],
        &["does not exist"],
        &[&nowhere],
    );
    rejects_leaving(
        &["workspace", "--samples", "0", "--out", s(&dir.path().join("p.csv"))],
        &["--samples 0"],
        &[&dir.path().join("p.csv")],
    );
    let txt = dir.path().join("p.txt");
    rejects_leaving(
        &["workspace", "--samples", "10", "--out", s(&txt)],
        &[".csv or .npy"],
        &[&txt],
    );
    // Nothing at all was left in the directory, not even a temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// Many samples in tiny cubes with a huge attitude set: the build state (terabytes)
/// is refused with a message instead of an allocation abort. Only where the kernel
/// refuses such an allocation (heuristic overcommit, mode 0); with mode 1 it would be
/// granted and the zero-fill would exhaust memory.
#[test]
fn build_state_too_large_for_memory_is_an_error() {
    let mode = std::fs::read_to_string("/proc/sys/vm/overcommit_memory").unwrap_or_default();
    if mode.trim() != "0" {
        eprintln!("skipped: overcommit mode `{}`", mode.trim());
        return;
    }
    let robot_dir = temp_dir();
    let robot = robot_dir.path().join("gantry.toml");
    std::fs::write(&robot, fixture_text("gantry_zyz.toml")).unwrap();
    let dir = temp_dir();
    let out = dir.path().join("huge.dexmap");
    rejects_leaving(
        &[
            "map",
            "--robot",
            s(&robot),
            "--samples",
            "200000",
            "--voxel",
            "0.02",
            "--attitudes",
            "uniform:1000000",
            "--quiet",
            "--out",
            s(&out),
        ],
        &["build state", "memory"],
        &[&out],
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// Writes to `copy` the map file `map` with the next format version, its checksum
/// recomputed (valid); returns `copy` and that version.
fn future_version_copy(map: &Path, copy: &Path) -> (PathBuf, u32) {
    let mut bytes = std::fs::read(map).unwrap();
    let future = dexspace::dexterity::MAP_FORMAT_VERSION + 1;
    bytes[8..12].copy_from_slice(&future.to_le_bytes());
    let body = bytes.len() - 8;
    let sum = fnv1a(&bytes[..body]);
    bytes[body..].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(copy, &bytes).unwrap();
    (copy.to_path_buf(), future)
}

#[test]
fn bad_map_files_exit_2_and_write_nothing() {
    let dir = temp_dir();
    let (good, _) = small_map(dir.path(), "good.dexmap", &[]);
    let csv = dir.path().join("out.csv");

    let missing = dir.path().join("missing.dexmap");
    rejects_leaving(
        &["query", "--map", s(&missing), "--point", "0,0,0"],
        &["missing.dexmap", "cannot read map"],
        &[],
    );
    rejects_leaving(
        &["export", "--map", s(&missing), "--out", s(&csv)],
        &["cannot read map"],
        &[&csv],
    );

    let foreign = dir.path().join("robot.toml");
    std::fs::write(&foreign, fixture_text("gantry_zyz.toml")).unwrap();
    for cmd in [
        vec!["query", "--map", s(&foreign), "--point", "0,0,0"],
        vec!["export", "--map", s(&foreign), "--out", s(&csv)],
        vec!["plot", "--map", s(&foreign), "--out", s(dir.path())],
    ] {
        rejects_leaving(&cmd, &["robot.toml", "not a dexspace map file"], &[&csv]);
    }

    let (v2, future) = future_version_copy(&good, &dir.path().join("v2.dexmap"));
    let version = format!("version {future}");
    rejects_leaving(
        &["query", "--map", s(&v2), "--point", "0,0,0"],
        &[&version, "not supported"],
        &[],
    );
    rejects_leaving(&["export", "--map", s(&v2), "--out", s(&csv)], &[&version], &[&csv]);

    // A corrupted byte and a truncated file.
    let mut bytes = std::fs::read(&good).unwrap();
    let mid = bytes.len() - 20;
    bytes[mid] ^= 1;
    let corrupt = dir.path().join("corrupt.dexmap");
    std::fs::write(&corrupt, &bytes).unwrap();
    rejects_leaving(
        &["export", "--map", s(&corrupt), "--out", s(&csv)],
        &["checksum"],
        &[&csv],
    );
    let truncated = dir.path().join("cut.dexmap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    rejects_leaving(
        &["query", "--map", s(&truncated), "--point", "0,0,0"],
        &["cut.dexmap"],
        &[],
    );

    // Bad query points and export targets.
    rejects_leaving(
        &["query", "--map", s(&good), "--point", "1,2"],
        &["--point", "3 numbers"],
        &[],
    );
    rejects_leaving(
        &["query", "--map", s(&good), "--point", "1,x,2"],
        &["--point", "`x`"],
        &[],
    );
    let txt = dir.path().join("out.txt");
    rejects_leaving(
        &["export", "--map", s(&good), "--out", s(&txt)],
        &[".csv or .npy"],
        &[&txt],
    );
    // The good map is still loadable after all this.
    succeeds(&["query", "--map", s(&good), "--point", "0,0,0"]);
}

/// One spelling of the target set: `--attitudes euler:120` is the map `--step 120`
/// builds (byte for byte), `uniform:N` has N attitudes, `directions:N` is the axis
/// task and `position` the position task (one target).
#[test]
fn attitudes_name_the_set_and_the_task() {
    let dir = temp_dir();
    let (stepped, _) = small_map(dir.path(), "step.dexmap", &[]);
    let out = dir.path().join("euler.dexmap");
    let args = ["map", "--voxel", "2", "--samples", "20000", "--attitudes", "euler:120"];
    let euler = json_of(&[&args[..], &["--quiet", "--json", "--out", s(&out)]].concat());
    assert_eq!(std::fs::read(&stepped).unwrap(), std::fs::read(&out).unwrap());
    // (360/120)^3 = 27 attitudes of the pose task.
    assert_eq!(
        (euler["attitudes"].as_u64(), euler["task"].as_str()),
        (Some(27), Some("pose"))
    );
    for (set, count, task) in [
        ("uniform:5", 5, "pose"),
        ("directions:7", 7, "axis"),
        ("position", 1, "position"),
    ] {
        let out = dir.path().join("set.dexmap");
        let args = [
            "map",
            "--voxel",
            "2",
            "--samples",
            "2000",
            "--attitudes",
            set,
            "--quiet",
            "--json",
            "--out",
            s(&out),
        ];
        let json = json_of(&args);
        assert_eq!(
            (json["attitudes"].as_u64(), json["task"].as_str()),
            (Some(count), Some(task)),
            "{set}"
        );
    }
}
