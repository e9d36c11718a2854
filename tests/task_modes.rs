//! Task modes of a map: the target sets, the position task on an arm whose
//! workspace is known exactly, and the warning for arms with too few free joints.
use dexspace::attitude::{AttitudeSet, Task, fibonacci_direction};
use dexspace::dexterity::{self, MapEffort, MapSettings, NoProgress, WorkspaceMode};
use dexspace::grid::VoxelSize;
use dexspace::model::file::parse_toml;
use std::process::Command;

/// A Cartesian gantry, tool position `(q3, -q2, q1)`, each axis within ±1.6 m.
fn gantry() -> dexspace::model::Model {
    let joint = |name: &str, alpha: f64, theta: f64| {
        format!(
            "[[joints]]\nname = \"{name}\"\ntype = \"prismatic\"\na = 0.0\nalpha = {alpha}\nd = 0.0\ntheta = {theta}\nlimits = [-1.6, 1.6]\n"
        )
    };
    let text = format!(
        "name = \"gantry\"\nconvention = \"modified-dh\"\n{}{}{}",
        joint("z", 0.0, 0.0),
        joint("minus-y", 90.0, 90.0),
        joint("x", 90.0, 0.0)
    );
    parse_toml(&text, "gantry").unwrap()
}

#[test]
fn directions_are_the_spherical_fibonacci_set_as_tool_z_axes() {
    let set = AttitudeSet::directions(100).unwrap();
    assert_eq!(set.len(), 100);
    assert_eq!(set.task(), Task::Axis);
    assert_eq!(set.spec_string(), "directions:100");
    for (i, r) in set.iter().enumerate() {
        let d = fibonacci_direction(i, 100);
        // Hand formula: z_i = 1 - (2i + 1)/N.
        assert!((d.z - (1.0 - (2.0 * i as f64 + 1.0) / 100.0)).abs() < 1e-15);
        assert!((d.norm() - 1.0).abs() < 1e-12);
        let m = r.matrix();
        assert!(
            (m.column(2) - d).norm() < 1e-12,
            "z column of target {i} is its direction"
        );
        assert!((m.transpose() * m - nalgebra::Matrix3::identity()).norm() < 1e-12);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }
    assert_eq!(AttitudeSet::parse("directions:7").unwrap().len(), 7);
    assert!(AttitudeSet::directions(0).is_err());
    let p = AttitudeSet::parse("position").unwrap();
    assert_eq!((p.len(), p.task()), (1, Task::Position));
}

#[test]
fn fitting_task_follows_the_free_joint_count() {
    assert_eq!(Task::fitting(7), Some(Task::Pose));
    assert_eq!(Task::fitting(6), Some(Task::Pose));
    assert_eq!(Task::fitting(5), Some(Task::Axis));
    assert_eq!(Task::fitting(4), Some(Task::Position));
    assert_eq!(Task::fitting(3), Some(Task::Position));
    assert_eq!(Task::fitting(2), None);
}

/// Position task on the gantry: with a 1 m voxel every cube centre with all
/// |coordinates| ≤ 1 m lies in the box (D = 1), centres at ±2 m do not (D = 0).
#[test]
fn position_task_on_the_gantry_is_one_inside_the_box_and_zero_outside() {
    let settings = MapSettings {
        voxel: VoxelSize::new(1.0).unwrap(),
        attitudes: AttitudeSet::position(),
        samples: 3_000,
        workspace: WorkspaceMode::Sampled,
        seed: 2,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Numeric,
    };
    let map = dexterity::build(&gantry(), &settings, &NoProgress).unwrap();
    assert_eq!(map.header().task, Task::Position);
    // The 27 inner cubes hold most of the box, so 3000 samples hit each of them.
    let inner = map
        .cells()
        .iter()
        .filter(|c| [c.key.i, c.key.j, c.key.k].iter().all(|v| v.abs() <= 1));
    assert_eq!(inner.count(), 27);
    for (n, c) in map.cells().iter().enumerate() {
        let inside = [c.key.i, c.key.j, c.key.k].iter().all(|v| v.abs() <= 1);
        assert_eq!(map.cell_bits(n)[0] == 1, inside, "cube {}", c.key);
    }
}

fn dexspace(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn too_few_free_joints_for_the_task_is_said_before_building() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ur5.dexmap");
    let o = dexspace(&[
        "map",
        "--robot",
        "ur5",
        "--lock",
        "3=45",
        "--voxel",
        "0.5",
        "--samples",
        "2000",
        "--attitudes",
        "uniform:2",
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("warning:") && stderr.contains("5 free joints") && stderr.contains("--task pose has 6"));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = json["warnings"][0].as_str().unwrap();
    assert!(w.contains("--task position"), "{w}");
    assert_eq!(json["task"], "pose");
    // A healthy 6-axis arm gets no warning.
    let o = dexspace(&[
        "map",
        "--robot",
        "ur5",
        "--voxel",
        "0.5",
        "--samples",
        "2000",
        "--attitudes",
        "uniform:2",
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["warnings"].as_array().unwrap().len(), 0);
}

#[test]
fn position_task_rejects_attitude_options_and_pose_rejects_target_sets() {
    for args in [
        &["--task", "position", "--step", "72"][..],
        &["--task", "position", "--attitudes", "uniform:5"][..],
        &["--attitudes", "directions:10"][..],
    ] {
        let mut all = vec![
            "map",
            "--voxel",
            "2",
            "--samples",
            "100",
            "--out",
            "/nonexistent/x.dexmap",
        ];
        all.extend_from_slice(args);
        let o = dexspace(&all);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(String::from_utf8_lossy(&o.stderr).trim().lines().count(), 1);
    }
}
