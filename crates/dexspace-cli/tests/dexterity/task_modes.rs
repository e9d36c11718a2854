//! Task modes of a map: the target sets, the position task on an arm whose
//! workspace is known exactly, and the warning for arms with too few free joints.
use crate::common;

use common::{dexspace, map_json};
use dexspace::attitude::{AttitudeSet, Task, fibonacci_direction};
use dexspace::dexterity::{self, MapEffort, MapSettings, NoProgress, WorkspaceMode};
use dexspace::grid::VoxelSize;
use dexspace::model::file::parse_toml;

/// A Cartesian gantry, tool position `(q3, -q2, q1)`, each axis within ±1.6 m.
fn gantry() -> dexspace::model::Model {
    parse_toml(&common::gantry_text("gantry", 1.6), "gantry").unwrap()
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
        collision: None,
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

#[test]
fn too_few_free_joints_for_the_task_is_said_before_building() {
    let dir = common::temp_dir();
    let out = dir.path().join("ur5.dexmap");
    let small = "--robot ur5 --voxel 0.5 --samples 2000 --attitudes uniform:2";
    let (o, json) = map_json(&format!("{small} --lock 3=45"), &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning:")
            && stderr.contains("5 free joints")
            && stderr.contains("--attitudes euler:DEG|uniform:N has 6")
    );
    let w = json["warnings"][0].as_str().unwrap();
    assert!(w.contains("--attitudes directions:N (5 constraints) fits"), "{w}");
    assert_eq!(json["task"], "pose");
    // A healthy 6-axis arm gets no warning.
    let (_, json) = map_json(small, &out);
    assert_eq!(json["warnings"].as_array().unwrap().len(), 0);
}

/// `--attitudes` names the task with the set; a set that cannot be built is one line
/// naming the flag and the value (the former `--task`/`--directions` combinations are
/// gone with the flags).
#[test]
fn bad_attitude_sets_are_one_line_naming_the_flag_and_value() {
    for args in [
        &["--attitudes", "directions:0"][..],
        &["--attitudes", "uniform:0"][..],
        &["--attitudes", "euler:7"][..],
        &["--attitudes", "directions:x"][..],
        &["--attitudes", "drill:5"][..],
        &["--step", "7"][..],
    ] {
        let all = common::args_of("map --voxel 2 --samples 100 --out /nonexistent/x.dexmap", args);
        let o = dexspace(&all);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(stderr.trim().lines().count(), 1);
        // The line names the offending flag and its value.
        let (flag, value) = (args[args.len() - 2], args[args.len() - 1]);
        assert!(stderr.contains(&format!("{flag} {value}")), "{args:?}: {stderr}");
    }
    // `--step` is the former spelling of `--attitudes euler:DEG`: not both.
    let o = dexspace(&common::args_of(
        "map --voxel 2 --samples 100 --out /nonexistent/x.dexmap",
        &["--step", "72", "--attitudes", "uniform:5"],
    ));
    assert_eq!(o.status.code(), Some(2));
    // The removed flags are refused.
    for gone in ["--task", "--directions"] {
        let o = dexspace(&common::args_of(
            "map --voxel 2 --samples 100 --out /nonexistent/x.dexmap",
            &[gone, "5"],
        ));
        assert_eq!(o.status.code(), Some(2), "{gone}");
    }
}

fn axis_settings(voxel: f64, directions: usize, samples: usize, seed: u64) -> MapSettings {
    MapSettings {
        voxel: VoxelSize::new(voxel).unwrap(),
        attitudes: AttitudeSet::directions(directions).unwrap(),
        samples,
        workspace: WorkspaceMode::Sampled,
        seed,
        method: dexspace::ik::IkMethod::Numeric,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        collision: None,
    }
}

/// The gantry with a wrist (`common::gantry_wrist_urdf`) reaches, at every point
/// of its ±1.6 m box, exactly the directions within 60° of +z. Of 100 spherical
/// Fibonacci directions (`z_i = 1 - (2i + 1)/100`) those are i = 0..=24
/// (`z_24 = 0.51 ≥ 1/2 > z_25 = 0.49`), so D = 1/4 at the 27 cube centres inside
/// the box and 0 at the centres 2 m out.
#[test]
fn axis_task_on_the_gantry_wrist_reaches_exactly_the_directions_within_its_pitch_limit() {
    let model = common::gantry_wrist();
    let map = dexterity::build(&model, &axis_settings(1.0, 100, 3_000, 2), &NoProgress).unwrap();
    assert_eq!(map.header().task, Task::Axis);
    assert_eq!(map.attitudes().spec_string(), "directions:100");
    let limit = common::GANTRY_WRIST_PITCH_DEG.to_radians().cos();
    let expected: Vec<usize> = (0..100).filter(|&i| fibonacci_direction(i, 100).z >= limit).collect();
    assert_eq!(expected, (0..=24).collect::<Vec<_>>());
    let mut inner = 0;
    for c in map.cells() {
        let inside = [c.key.i, c.key.j, c.key.k].iter().all(|v| v.abs() <= 1);
        let reached = map.reached_attitudes(c.key).unwrap();
        if inside {
            inner += 1;
            assert_eq!(reached, expected, "cube {}", c.key);
            assert_eq!(map.dexterity(c.key), Some(0.25));
            // The reached directions are the set's own unit vectors.
            for (d, &i) in map.reached_directions(c.key).unwrap().iter().zip(&expected) {
                assert!((d - fibonacci_direction(i, 100)).norm() < 1e-12);
            }
        } else {
            assert!(reached.is_empty(), "cube {} outside the box", c.key);
        }
    }
    assert_eq!(inner, 27);
}

/// Lower bound from full-pose IK: where the analytic UR5 solver (a second,
/// independent implementation) reaches a pose with z along `d` for some sampled
/// roll, the axis task must reach `d`.
#[test]
fn axis_task_reaches_every_direction_full_pose_ik_reaches_for_some_roll() {
    use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
    use dexspace::math::{Pose, Rotation3, Translation3, Vector3};
    const ROLLS: usize = 12;
    let model = dexspace::model::builtin::ur5();
    let map = dexterity::build(&model, &axis_settings(0.3, 20, 5_000, 3), &NoProgress).unwrap();
    let analytic = AnalyticIk::new(&model).expect("the UR5 decomposes");
    let mut solutions = SolutionSet::new();
    let (mut bound_total, mut map_total) = (0, 0);
    for c in map.cells() {
        let centre = map.centre(c.key);
        let reached = map.reached_attitudes(c.key).unwrap();
        let mut bound = 0;
        for (a, r) in map.attitudes().iter().enumerate() {
            let by_pose = (0..ROLLS).any(|k| {
                let roll =
                    Rotation3::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::TAU / ROLLS as f64);
                analytic.solve_all(&Pose::from_parts(Translation3::from(centre), r * roll), &mut solutions);
                !solutions.is_empty()
            });
            if by_pose {
                bound += 1;
                assert!(
                    reached.contains(&a),
                    "cube {}: direction {a} reached by a full pose, not by the axis task",
                    c.key
                );
            }
        }
        assert!(reached.len() >= bound);
        bound_total += bound;
        map_total += reached.len();
    }
    // The bound is not empty (the test can fail) and the free roll adds directions.
    assert!(bound_total > 0 && map_total >= bound_total, "{bound_total} {map_total}");
}

/// A 6-axis arm with one joint locked has five free joints: full poses are out of
/// reach almost everywhere, the axis task is not — when the locked joint is the
/// UR5's joint 6, which turns about the tool z axis through the tool origin. (Any
/// other lock leaves joint 6 moving neither the tool position nor its z axis: four
/// useful joints for five constraints, and `map` warns.)
#[test]
fn a_locked_ur5_has_positive_dexterity_under_the_axis_task_and_query_lists_directions() {
    let dir = common::temp_dir();
    let out = dir.path().join("ur5-axis.dexmap");
    let (o, json) = map_json(
        "--robot ur5 --lock 6=0 --attitudes directions:30 --voxel 0.3 --samples 3000",
        &out,
    );
    assert!(o.stderr.is_empty(), "no warning for 5 joints and the axis task");
    assert_eq!(json["task"], "axis");
    assert_eq!(json["attitudes"], 30);
    assert!(json["mean_dexterity"].as_f64().unwrap() > 0.0, "{json}");
    let map = dexspace::dexterity::mapfile::load(&out).unwrap();
    assert_eq!(map.header().task, Task::Axis);
    let best = map.cells().iter().max_by_key(|c| c.reached).expect("a workspace cube");
    let centre = map.centre(best.key);
    let point = format!("{},{},{}", centre.x, centre.y, centre.z);
    let o = dexspace(&["query", "--map", out.to_str().unwrap(), "--point", &point, "--json"]);
    let answer: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(answer["task"], "axis");
    let indices = answer["reached_attitudes"].as_array().unwrap();
    let directions = answer["reached_directions"].as_array().unwrap();
    assert_eq!(indices.len(), directions.len());
    assert!(!indices.is_empty());
    for (i, d) in indices.iter().zip(directions) {
        let expected = fibonacci_direction(i.as_u64().unwrap() as usize, 30);
        let got: Vec<f64> = d.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert!((got[0] - expected.x).abs() < 1e-12 && (got[2] - expected.z).abs() < 1e-12);
    }
    let text =
        String::from_utf8(dexspace(&["query", "--map", out.to_str().unwrap(), "--point", &point]).stdout).unwrap();
    assert!(
        text.contains("task axis") && text.contains("tool z directions reached"),
        "{text}"
    );
}

/// With a joint other than joint 6 locked, the UR5's joint 6 only rolls the tool:
/// four useful joints for the axis task's five constraints. `map` says so.
#[test]
fn the_axis_task_warns_when_the_roll_joint_is_the_only_spare_joint() {
    let dir = common::temp_dir();
    let out = dir.path().join("ur5-axis-3.dexmap");
    let (o, json) = map_json(
        "--robot ur5 --lock 3=45 --attitudes directions:10 --voxel 0.5 --samples 1000",
        &out,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning:") && stderr.contains("wrist_3") && stderr.contains("only 4 of the 5"),
        "{stderr}"
    );
    assert_eq!(json["warnings"].as_array().unwrap().len(), 1);
}

/// The rows of a trajectory CSV: `s,t,x,y,z,alpha,beta,gamma` and the robot file's
/// joints (deg).
fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn follow_on_an_axis_map_tracks_the_tool_z_axis_with_the_roll_free() {
    use dexspace::kinematics::tool_pose_reference;
    use dexspace::math::{Vector3, euler_zyx};
    let dir = common::temp_dir();
    let m = dir.path().join("axis.dexmap");
    let line = "--robot ur5 --lock 6=0 --attitudes directions:20 --voxel 0.2 --samples 20000 --seed 1";
    map_json(line, &m);
    let map = dexspace::dexterity::mapfile::load(&m).unwrap();
    let (a, b) = common::dexterous_pair(&map);
    let (start, goal) = (
        format!("{},{},{}", a[0], a[1], a[2]),
        format!("{},{},{}", b[0], b[1], b[2]),
    );
    let csv = dir.path().join("traj.csv");
    let args = [
        "follow",
        "--map",
        common::s(&m),
        "--start",
        &start,
        "--goal",
        &goal,
        "--out",
        common::s(&csv),
        "--json",
    ];
    let out = dexspace(&args);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["followed"], true, "{summary}");
    // Every row by FK of the healthy UR5 at the row's full joint vector (joint 6 at 0):
    // the position and the tool z axis of the row's attitude (its roll is the one reached).
    let ur5 = dexspace::model::builtin::ur5();
    let rows = csv_rows(&csv);
    assert!(rows.len() > 2);
    for row in &rows {
        let q: Vec<f64> = row[8..].iter().map(|v| v.to_radians()).collect();
        let tool = tool_pose_reference(&ur5, &q);
        assert!(
            (tool.translation.vector - Vector3::new(row[2], row[3], row[4])).norm() < 1e-6,
            "{row:?}"
        );
        let r = euler_zyx(row[5].to_radians(), row[6].to_radians(), row[7].to_radians());
        assert!(dexspace::math::rotation_distance(&tool.rotation, &r) < 1e-6, "{row:?}");
    }
    // The first row's tool z axis is a direction of the map's set.
    let r0 = euler_zyx(
        rows[0][5].to_radians(),
        rows[0][6].to_radians(),
        rows[0][7].to_radians(),
    );
    let z0 = r0 * Vector3::z();
    let nearest = (0..20)
        .map(|i| fibonacci_direction(i, 20).angle(&z0))
        .fold(f64::INFINITY, f64::min);
    assert!(nearest < 1e-6, "start z axis {z0:?} is {nearest:e} rad from the set");
    // LM tracks the axis task; the analytic tracker is for poses.
    assert_eq!(summary["ik"], "numeric", "{summary}");
    common::rejects(
        &[&args[..7], &["--ik", "analytic"]].concat(),
        &["--ik analytic", "axis task", "--ik auto"],
    );
}
