//! The `dexspace follow` command: it follows planned paths and plan files, and it
//! refuses bad maps, plans and options (the library's `trajectory::follow` is tested
//! in `trajectory`).

use super::trajectory::*;
use crate::common;

use common::png::{assert_default_figure, read_image};
use common::{dexterous_pair, exits, rejects, temp_dir};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::io::policy::Outputs;
use dexspace::kinematics::tool_pose;
use dexspace::math::{Real, Vector3, euler_zyx, rotation_distance};
use dexspace::model::builtin;
use dexspace::report::colormap::PALETTE;
use dexspace::trajectory::{self, AttitudePolicy, DEFAULT_MAX_JOINT_JUMP, TrajectoryError};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

struct SmallMap {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    path: String,
    map: DexterityMap,
}

impl SmallMap {
    /// `follow --map <this map> --start START --goal GOAL EXTRA…`.
    fn follow<'a>(&'a self, start: &'a str, goal: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
        [
            &["follow", "--map", &self.path, "--start", start, "--goal", goal][..],
            extra,
        ]
        .concat()
    }
}

/// One small map of the paper arm with joint 6 locked at 149°, shared by the CLI tests.
fn small_map() -> &'static SmallMap {
    static MAP: OnceLock<SmallMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let dir = temp_dir();
        let path = dir.path().join("j6.dexmap");
        common::build_small_j6_map(&path, &[]);
        let map = mapfile::load(&path).unwrap();
        SmallMap {
            dir: dir.path().to_path_buf(),
            _dir: dir,
            path: path.to_str().unwrap().to_string(),
            map,
        }
    })
}

fn text_point(p: [Real; 3]) -> String {
    format!("{},{},{}", p[0], p[1], p[2])
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

#[test]
fn cli_follows_a_planned_path_and_writes_the_trajectory() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let csv = small.dir.join("trajectory.csv");
    let png = small.dir.join("joints.png");
    let (start, goal) = (text_point(start), text_point(goal));
    let args = small.follow(
        &start,
        &goal,
        &[
            "--attitude",
            "best",
            "--out",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
            "--json",
        ],
    );
    let summary = json(&exits(&args, 0));
    assert_eq!(summary["followed"], true);
    assert_eq!(summary["outcome"]["status"], "followed");
    assert!(summary["max_position_error"].as_f64().unwrap() <= 1e-6);
    assert!(summary["max_joint_jump"].as_f64().unwrap() <= DEFAULT_MAX_JOINT_JUMP);
    assert_eq!(summary["within_limits"], true);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    // Every joint of the robot file by name, the locked one marked (docs/conventions.md).
    assert_eq!(
        lines.next(),
        Some("s,t,x,y,z,alpha,beta,gamma,j1,j2,j3,j4,j5,j6 (locked),j7")
    );
    let rows: Vec<Vec<Real>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, summary["samples"].as_u64().unwrap());
    assert!(rows.iter().all(|r| r.len() == 15));
    // The locked column holds the lock value of the command line (149°) on every row.
    assert!(rows.iter().all(|r| (r[13] - 149.0).abs() < 1e-9));
    // Times start at 0 and increase.
    assert_eq!(rows[0][1], 0.0);
    assert!(rows.windows(2).all(|w| w[1][1] > w[0][1]));
    // All seven angles in degrees, through FK of the healthy robot (which knows nothing of
    // the lock), reproduce the pose in the row; so do the six free ones on the locked arm.
    let (healthy, model) = (builtin::paper_7r(), locked_paper_arm());
    for row in [&rows[0], &rows[rows.len() / 2], &rows[rows.len() - 1]] {
        let full: Vec<Real> = row[8..].iter().map(|v| v.to_radians()).collect();
        let free: Vec<Real> = [&full[..5], &full[6..]].concat();
        for tool in [tool_pose(&healthy, &full), tool_pose(&model, &free)] {
            assert!((tool.translation.vector - Vector3::new(row[2], row[3], row[4])).norm() < 1e-6);
            let r = euler_zyx(row[5].to_radians(), row[6].to_radians(), row[7].to_radians());
            assert!(rotation_distance(&tool.rotation, &r) < 1e-6);
        }
    }
    // The JSON names every joint and gives the full start and end vectors.
    let joints = summary["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 7);
    assert_eq!(joints[5]["locked"], true);
    assert_eq!(summary["q_start"].as_array().unwrap().len(), 7);
    let end: Vec<Real> = summary["q_end"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!((end[5] - 149f64.to_radians()).abs() < 1e-12);
    assert!((rows.last().unwrap()[0] - summary["length"].as_f64().unwrap()).abs() < 1e-9);
    assert_default_figure(&png);
    // The plot draws every joint of the robot file, the locked one as a flat line:
    // seven series colours.
    let image = read_image(&png);
    for (k, colour) in PALETTE[..7].iter().enumerate() {
        assert!(image.count_near(*colour, 0) > 100, "joint {} is not drawn", k + 1);
    }
}

#[test]
fn cli_follows_a_plan_file_written_by_dexspace_plan() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let plan = small.dir.join("plan.csv");
    let (start, goal) = (text_point(start), text_point(goal));
    exits(
        &[
            "plan",
            "--map",
            &small.path,
            "--start",
            &start,
            "--goal",
            &goal,
            "--out",
            plan.to_str().unwrap(),
        ],
        0,
    );
    let from_file = json(&exits(
        &[
            "follow",
            "--map",
            &small.path,
            "--plan",
            plan.to_str().unwrap(),
            "--json",
        ],
        0,
    ));
    let planned = json(&exits(&small.follow(&start, &goal, &["--json"]), 0));
    for field in ["samples", "length", "max_joint_jump", "followed"] {
        assert_eq!(from_file[field], planned[field], "{field}");
    }
}

#[test]
fn cli_exits_1_where_the_map_reaches_no_attitude() {
    let small = small_map();
    let n = (0..small.map.len())
        .find(|&n| small.map.cell_dexterity(n) == 0.0)
        .expect("a boundary cube with D = 0");
    let at = text_point(point(&small.map.centre(small.map.cells()[n].key)));
    // Plain A* may start in a D = 0 cube; `best` has no attitude to choose there.
    let args = small.follow(&at, &at, &["--cost", "plain"]);
    let summary = json(&exits(&[&args[..], &["--json"]].concat(), 1));
    assert_eq!(summary["followed"], false);
    assert_eq!(summary["outcome"]["reason"]["kind"], "no-attitude");
    assert_eq!(summary["outcome"]["s"], 0.0);
    let text = exits(&args, 1);
    assert!(
        text.contains("cannot follow the path") && text.contains("no candidate attitude"),
        "{text}"
    );
}

#[test]
fn cli_rejects_a_plan_that_does_not_match_the_map() {
    // Errors name the file, the line (counted from 1, the header included) and the value.
    let small = small_map();
    let (start, _) = dexterous_pair(&small.map);
    let write = |name: &str, text: &str| {
        let path = small.dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let good = text_point(start);
    let off = write(
        "off.csv",
        &format!("x,y,z\n{good}\n{},{},{}\n", start[0] + 0.5, start[1], start[2]),
    );
    rejects(
        &["follow", "--map", &small.path, "--plan", &off],
        &["off.csv", "line 3", "not a cube centre", "0.5"],
    );
    let outside = write(
        "outside.csv",
        &format!(
            "x,y,z,D\n{good},{}\n100,100,100,0\n",
            small
                .map
                .dexterity(small.map.key_at_point(&Vector3::from(start)))
                .unwrap()
        ),
    );
    rejects(
        &["follow", "--map", &small.path, "--plan", &outside],
        &["outside.csv", "line 3", "not a workspace cube"],
    );
    // (file, content, what the one-line error names)
    let bad_plans: [(&str, String, &[&str]); 4] = [
        (
            "wrong_d.csv",
            format!("x,y,z,D\n{good},0.001\n"),
            &["line 2", "D = 0.001"],
        ),
        ("header.csv", format!("a,b,c\n{good}\n"), &["line 1", "a,b,c"]),
        ("text.csv", format!("x,y,z\n{good}\n1,two,3\n"), &["line 3", "two"]),
        ("empty.csv", "x,y,z\n".to_string(), &["no points"]),
    ];
    for (name, content, needles) in bad_plans {
        let plan = write(name, &content);
        rejects(
            &["follow", "--map", &small.path, "--plan", &plan],
            &[&[name][..], needles].concat(),
        );
    }
    rejects(
        &["follow", "--map", &small.path, "--plan", "/nonexistent/plan.csv"],
        &["/nonexistent/plan.csv"],
    );
}

#[test]
fn cli_rejects_bad_attitudes_and_options() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let (start, goal) = (text_point(start), text_point(goal));
    let base = [
        "follow",
        "--map",
        small.path.as_str(),
        "--start",
        start.as_str(),
        "--goal",
        goal.as_str(),
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        base.iter().chain(extra).copied().collect()
    }
    rejects(&with(&base, &["--attitude", "10,20"]), &["--attitude", "10,20"]);
    rejects(&with(&base, &["--attitude", "a,b,c"]), &["--attitude", "`a`"]);
    rejects(&with(&base, &["--attitude", "nan,0,0"]), &["--attitude", "not finite"]);
    rejects(&with(&base, &["--attitude", "0,inf,0"]), &["--attitude", "not finite"]);
    rejects(&with(&base, &["--step", "0"]), &["--step"]);
    rejects(&with(&base, &["--step", "-0.01"]), &["--step"]);
    rejects(&with(&base, &["--max-jump", "-1"]), &["--max-jump"]);
    rejects(
        &with(&base, &["--out", "/nonexistent/dir/t.csv"]),
        &["--out", "/nonexistent/dir"],
    );
    rejects(
        &["follow", "--map", &small.path, "--start", "0,0", "--goal", &goal],
        &["--start"],
    );
}

#[test]
fn cli_rejects_a_map_built_for_another_model() {
    let small = small_map();
    let mut header = small.map.header().clone();
    header.model_fingerprint = "0123456789abcdef".into();
    let cells = small
        .map
        .cells()
        .iter()
        .enumerate()
        .map(|(n, c)| (*c, small.map.cell_bits(n).to_vec()))
        .collect();
    let forged = DexterityMap::from_parts(header, small.map.stats().clone(), cells).unwrap();
    let path = small.dir.join("forged.dexmap");
    mapfile::save(&forged, Path::new(&path), &Outputs::default()).unwrap();
    let (start, goal) = dexterous_pair(&small.map);
    rejects(
        &[
            "follow",
            "--map",
            path.to_str().unwrap(),
            "--start",
            &text_point(start),
            "--goal",
            &text_point(goal),
        ],
        &["map was built for a different robot model", "forged.dexmap"],
    );
}

#[test]
fn map_candidates_are_the_attitudes_the_map_reached_at_each_cube() {
    let small = small_map();
    let map = &small.map;
    let (a, b) = dexterous_pair(map);
    let waypoints = [a, b];
    let candidates = trajectory::map_candidates(map, &waypoints).unwrap();
    assert_eq!(candidates.len(), 2);
    // The set the map was built with (uniform attitudes, rebuilt from the header text).
    let set = map.attitudes();
    for (w, list) in waypoints.iter().zip(&candidates) {
        let key = map.key_at_point(&Vector3::new(w[0], w[1], w[2]));
        // D is the fraction of the set reached: the candidate count is D · |set|.
        let d = map.dexterity(key).unwrap();
        assert_eq!(list.len(), (d * set.len() as Real).round() as usize);
        assert!(!list.is_empty(), "the most dexterous cubes reach some attitude");
        // Each candidate is a distinct member of the set, in set order.
        let indices: Vec<usize> = list
            .iter()
            .map(|r| {
                set.rotations()
                    .iter()
                    .position(|s| s == r)
                    .expect("a member of the set")
            })
            .collect();
        assert!(indices.windows(2).all(|p| p[0] < p[1]), "{indices:?}");
    }
    // The policy wraps exactly these lists.
    assert_eq!(
        AttitudePolicy::best_on_map(map, &waypoints).unwrap(),
        AttitudePolicy::Best {
            per_waypoint_candidates: candidates
        }
    );
    // A waypoint outside every workspace cube is an error naming it.
    let far = [40.0, 0.0, 0.0];
    let err = trajectory::map_candidates(map, &[a, far]).unwrap_err();
    assert!(
        matches!(err, TrajectoryError::OutsideMap { index: 1, value } if value == far),
        "{err}"
    );
}
