//! `dexspace export --format reuleaux` (issue "See it in 3D and take it to ROS"): the
//! HDF5 file is read back by an independent reader, h5py in the test venv
//! (`.venv-test`, made by scripts/install-test-deps.sh), and checked by
//! tests/reuleaux_check.py against the map's CSV export, the Euler grid rebuilt from
//! its formula and `dexspace query` answers for a few cubes.
//!
//! Without the venv the test fails (it does not skip): run scripts/install-test-deps.sh.
//! Only `scripts/test` skips it, by `DEXSPACE_SKIP_H5PY=1`, where it cannot make the
//! venv (never under `CI=true`).
use crate::common;

use common::{dexspace, succeeds};
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// Euler-grid step of the test map (deg): 27 attitudes, none duplicated (120° does
/// not divide 180°), so each pose names one grid member.
const STEP_DEG: &str = "120";
const VOXEL: &str = "2";

/// The test venv's Python, with the packages of install part `h5py`.
fn python() -> PathBuf {
    common::test_venv_python("h5py")
}

#[test]
fn reuleaux_export_reads_back_in_h5py_with_the_maps_values() {
    if crate::skipped(crate::SKIP_H5PY, "the h5py venv") {
        return;
    }
    let python = python();
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (map, csv, h5, spots) = (p("j6.dexmap"), p("j6.csv"), p("j6.h5"), p("spots.json"));
    succeeds(&[
        "map",
        "--lock",
        "6=149",
        "--voxel",
        VOXEL,
        "--step",
        STEP_DEG,
        "--samples",
        "20000",
        "--quiet",
        "--out",
        &map,
    ]);
    succeeds(&["export", "--map", &map, "--out", &csv]);
    let said = succeeds(&["export", "--map", &map, "--format", "reuleaux", "--out", &h5]);
    assert!(said.contains("Reuleaux HDF5 layout"), "{said}");

    // A few cubes' reached attitudes from `query`: the first and last rows of the
    // CSV, the most dexterous cube and a D = 0 cube if there is one.
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let best = rows.iter().max_by(|a, b| a[3].total_cmp(&b[3])).unwrap();
    let mut picks = vec![&rows[0], &rows[rows.len() - 1], best];
    picks.extend(rows.iter().find(|r| r[3] == 0.0));
    let spot_values: Vec<Value> = picks
        .iter()
        .map(|r| {
            let point = format!("{},{},{}", r[0], r[1], r[2]);
            let v: Value =
                serde_json::from_str(&succeeds(&["query", "--map", &map, "--point", &point, "--json"])).unwrap();
            serde_json::json!({"centre": v["centre"], "reached": v["reached_attitudes"]})
        })
        .collect();
    std::fs::write(&spots, serde_json::to_string(&spot_values).unwrap()).unwrap();

    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reuleaux_check.py");
    let out = Command::new(&python)
        .arg(&script)
        .args([&h5, &csv, STEP_DEG, VOXEL, &spots])
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "h5py check failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("ok: "), "{text}");
    eprintln!("{text}");
}

/// Synthetic tables written through the library (the CLI's maps are small): no row,
/// one partial and one full chunk, and more chunks (71) than one chunk B-tree node
/// holds (64), so the index has two levels. Values follow the formulas of
/// `reuleaux_check.py tables`.
#[test]
fn reuleaux_tables_of_every_size_read_back_in_h5py() {
    if crate::skipped(crate::SKIP_H5PY, "the h5py venv") {
        return;
    }
    use dexspace::formats::h5::{POSE_CHUNK_ROWS, POSE_COLUMNS, reuleaux_bytes};
    let python = python();
    let dir = tempfile::tempdir().unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reuleaux_check.py");
    let chunk = POSE_CHUNK_ROWS as usize;
    for (spheres, poses) in [(0, 0), (3, 1000), (1, chunk), (5, 70 * chunk + 17)] {
        let sphere_rows: Vec<[f64; 4]> = (0..spheres)
            .map(|s| std::array::from_fn(|c| (4 * s + c) as f64 + 0.5))
            .collect();
        let pose_rows: Vec<[f32; POSE_COLUMNS]> = (0..poses)
            .map(|r| std::array::from_fn(|c| (POSE_COLUMNS * r + c) as f32))
            .collect();
        let bytes = reuleaux_bytes(&sphere_rows, &pose_rows, 0.25).unwrap();
        let h5 = dir.path().join(format!("t{poses}.h5"));
        std::fs::write(&h5, bytes).unwrap();
        let out = Command::new(&python)
            .arg(&script)
            .arg("tables")
            .arg(&h5)
            .args([spheres.to_string(), poses.to_string(), "0.25".to_string()])
            .output()
            .expect("python runs");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.starts_with("ok: "),
            "h5py check of {spheres} spheres, {poses} poses failed:\n{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{text}");
    }
}

/// A map whose only cubes have D = 0 (written through the library: `map` always
/// reaches some cube) exports to a valid file of empty tables.
#[test]
fn a_map_without_reached_cubes_exports_empty_tables() {
    if crate::skipped(crate::SKIP_H5PY, "the h5py venv") {
        return;
    }
    use dexspace::dexterity::{DexterityMap, MapCell, MapEffort, MapHeader, MapSettings, MapStats, WorkspaceMode};
    let model = dexspace::model::Model::load("paper-7r").unwrap();
    let settings = MapSettings {
        voxel: dexspace::grid::VoxelSize::new(0.5).unwrap(),
        attitudes: dexspace::attitude::AttitudeSet::euler_grid(120.0).unwrap(),
        samples: 1,
        seed: 1,
        effort: MapEffort::Fast,
        workspace: WorkspaceMode::Sampled,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Numeric,
        collision: None,
    };
    let cell = MapCell {
        key: dexspace::grid::GridKey::new(1, 0, 0),
        samples: 1,
        reached: 0,
    };
    let header = MapHeader::expected(&model, &settings);
    let map = DexterityMap::from_parts(header, MapStats::default(), vec![(cell, vec![0])]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (map_path, h5) = (dir.path().join("empty.dexmap"), dir.path().join("empty.h5"));
    dexspace::dexterity::mapfile::save(&map, &map_path, &dexspace::io::policy::Outputs::default()).unwrap();
    let said = succeeds(&[
        "export",
        "--map",
        map_path.to_str().unwrap(),
        "--format",
        "reuleaux",
        "--out",
        h5.to_str().unwrap(),
    ]);
    assert!(said.contains("0 spheres and 0 poses"), "{said}");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reuleaux_check.py");
    let out = Command::new(python())
        .arg(&script)
        .args(["tables", h5.to_str().unwrap(), "0", "0", "0.5"])
        .output()
        .expect("python runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.starts_with("ok: 0 spheres"),
        "h5py check of the empty map failed:\n{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn bad_reuleaux_output_is_refused_without_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("no/such/dir/m.h5");
    let out_text = out_path.to_str().unwrap();
    let missing = dir.path().join("missing.dexmap");
    let out = dexspace(&[
        "export",
        "--map",
        missing.to_str().unwrap(),
        "--format",
        "reuleaux",
        "--out",
        out_text,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.dexmap"));
    let out = dexspace(&["export", "--map", "m.dexmap", "--format", "hdf4", "--out", "m.h5"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("hdf4"));
    assert!(!out_path.exists());
}
