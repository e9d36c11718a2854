//! `plan` and `compare` through the binary: "no" results exit 1 with the widest k and a
//! command that works, malformed input exits 2, `--snap` moves endpoints and says so.

use crate::common;

use common::{exits, json_of, rejects, s, succeeds};
use dexspace::grid::VoxelSize;
use dexspace::planner::{self, DexteritySpace};
use serde_json::Value;
use std::path::Path;

const START: &str = "0,6,-3";
const GOAL: &str = "0,-3,1";

/// One small joint-6 map (2 m cubes, 27 attitudes) shared by the tests of this binary.
fn small_map() -> &'static Path {
    common::shared_small_j6_map()
}

fn plan_args<'a>(map: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["plan", "--map", map, "--start", START, "--goal", GOAL];
    args.extend_from_slice(extra);
    args
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// Dexterities of the cubes between start and goal of a plan's JSON path.
fn inner_dexterity(plan: &Value) -> Vec<f64> {
    let path = plan["path"].as_array().unwrap();
    path[1..path.len() - 1].iter().map(|p| p[3].as_f64().unwrap()).collect()
}

#[test]
fn default_k_is_auto_and_finds_a_path() {
    let map = s(small_map());
    let v = json_of(&plan_args(map, &["--json"]));
    assert_eq!(v["k_auto"], true);
    let k = v["k"].as_f64().unwrap();
    assert!(k > 0.0 && k <= planner::AUTO_K_CAP, "{k}");
    assert!(inner_dexterity(&v).iter().all(|&d| d >= k));
    // A fixed k is not auto.
    let v = json_of(&plan_args(map, &["--json", "--k", "0.2"]));
    assert_eq!((v["k_auto"].as_bool(), v["k"].as_f64()), (Some(false), Some(0.2)));
}

#[test]
fn no_path_above_k_exits_1_with_the_widest_k_and_a_command_that_works() {
    let map = s(small_map());
    let text = exits(&plan_args(map, &["--json", "--k", "0.95"]), 1);
    let no = json(&text);
    assert_eq!(no["outcome"], "no-path");
    let widest = no["widest_k"].as_f64().unwrap();
    assert!(widest > 0.0 && widest < 0.95, "{widest}");
    // The library agrees on the map file (the widest-path search itself is checked
    // against a brute force in tests/planner/planner_widest.rs).
    let loaded = dexspace::dexterity::mapfile::load(small_map()).unwrap();
    let key = |p: [f64; 3]| VoxelSize::new(2.0).unwrap().key_at_point(&p.into());
    let (sk, gk) = (key([0.0, 6.0, -3.0]), key([0.0, -3.0, 1.0]));
    assert!(loaded.cube_index(sk).is_some() && loaded.cube_index(gk).is_some());
    assert_eq!(planner::widest_k(&loaded, sk, gk).unwrap(), Some(widest));
    // The suggested command runs as printed and finds a path through cubes at D ≥ its k.
    let suggestion = no["suggestion"].as_str().unwrap();
    let words: Vec<&str> = suggestion.split_whitespace().collect();
    assert_eq!(words[0], "dexspace");
    let k: f64 = words[words.iter().position(|w| *w == "--k").unwrap() + 1]
        .parse()
        .unwrap();
    assert!(k <= widest && k > widest - 1e-3, "{k} vs {widest}");
    let v = json_of(&words[1..]);
    assert!(inner_dexterity(&v).iter().all(|&d| d >= k));
    // Just above the widest k there is no path.
    let above = format!("{}", widest + 1e-3);
    exits(&plan_args(map, &["--k", &above]), 1);
}

#[test]
fn compare_reports_plain_when_the_improved_planner_finds_nothing() {
    let map = s(small_map());
    let args = [
        "compare", "--map", map, "--start", START, "--goal", GOAL, "--k", "0.95", "--json",
    ];
    let v = json(&exits(&args, 1));
    assert!(v["plain"]["length"].as_f64().unwrap() > 0.0, "{v}");
    assert_eq!(v["improved"]["outcome"], "no-path");
    assert!(v["improved"]["widest_k"].as_f64().is_some());
    // The text form prints the plain row too.
    let text = exits(&args[..args.len() - 1], 1);
    assert!(text.contains("plain") && text.contains("no path"), "{text}");
    // And with a k that connects, exit 0 and both sides.
    let v = json_of(&["compare", "--map", map, "--start", START, "--goal", GOAL, "--json"]);
    assert!(v["improved"]["length"].as_f64().unwrap() >= v["plain"]["length"].as_f64().unwrap());
}

#[test]
fn an_endpoint_outside_the_workspace_is_a_no_result_and_snap_moves_it() {
    let map = s(small_map());
    let far = ["plan", "--map", map, "--start", "0,60,-3", "--goal", GOAL, "--json"];
    let no = json(&exits(&far, 1));
    assert_eq!(no["outcome"], "no-endpoint");
    let message = no["message"].as_str().unwrap();
    assert!(
        message.contains("nearest usable cube") && message.contains("--snap"),
        "{message}"
    );
    let mut snap = far.to_vec();
    snap.push("--snap");
    let v = json_of(&snap);
    let moved = v["snapped"].as_array().unwrap();
    assert_eq!(moved.len(), 1, "{v}");
    assert_eq!(moved[0]["role"], "start");
    // The start moved to the first cube of the path, at the reported distance.
    let centre: Vec<f64> = moved[0]["centre"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    let first: Vec<f64> = v["path"][0].as_array().unwrap()[..3]
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    assert_eq!(centre, first);
    let d = ((centre[0]).powi(2) + (centre[1] - 60.0).powi(2) + (centre[2] + 3.0).powi(2)).sqrt();
    assert!((moved[0]["moved"].as_f64().unwrap() - d).abs() < 1e-9);
    // compare and the text form report the move too.
    let text = succeeds(&["plan", "--map", map, "--start", "0,60,-3", "--goal", GOAL, "--snap"]);
    assert!(text.contains("moved to cube") && text.contains("by --snap"), "{text}");
    exits(&["compare", "--map", map, "--start", "0,60,-3", "--goal", GOAL], 1);
    succeeds(&["compare", "--map", map, "--start", "0,60,-3", "--goal", GOAL, "--snap"]);
}

#[test]
fn an_attitude_the_start_does_not_reach_is_a_no_result_not_bad_input() {
    let map = s(small_map());
    for attitude in ["0,0,0", "120,120,120"] {
        let out = common::dexspace(&plan_args(map, &["--attitude", attitude]));
        assert_ne!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
        let out = common::dexspace(&plan_args(map, &["--attitude", attitude, "--snap"]));
        assert_ne!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn malformed_planner_input_exits_2() {
    let map = s(small_map());
    rejects(&plan_args(map, &["--k", "abc"]), &["--k", "abc"]);
    rejects(&plan_args(map, &["--k", "1.5"]), &["k = 1.5"]);
    rejects(&plan_args(map, &["--lambda=-1"]), &["lambda = -1"]);
    rejects(
        &["plan", "--map", map, "--start", "1,2", "--goal", GOAL],
        &["--start", "1,2"],
    );
    rejects(
        &[
            "compare", "--map", map, "--start", START, "--goal", GOAL, "--cost", "plain",
        ],
        &["--cost plain"],
    );
}

/// `alpha,beta,gamma` (deg) of `r` for `--attitude` (R = Rz(alpha)·Ry(beta)·Rx(gamma)).
fn euler_text(r: &dexspace::math::Rotation3<f64>) -> String {
    let (gamma, beta, alpha) = r.euler_angles();
    format!(
        "{:.12},{:.12},{:.12}",
        alpha.to_degrees(),
        beta.to_degrees(),
        gamma.to_degrees()
    )
}

/// A direction (attitude index) two cubes of `map` reach, and those cubes' centres as
/// `plan --start` and `--goal` texts (`x,y,z`, m).
fn two_cubes_of_one_direction(map: &dexspace::dexterity::DexterityMap) -> (usize, String, String) {
    let (attitude, cubes) = (0..map.attitude_count())
        .map(|i| {
            let cubes: Vec<_> = map
                .cells()
                .iter()
                .filter(|c| map.reached(c.key, i) == Some(true))
                .collect();
            (i, cubes)
        })
        .find(|(_, cubes)| cubes.len() >= 2)
        .expect("a direction reached by two cubes");
    let text = |c: &dexspace::dexterity::MapCell| {
        let p = map.centre(c.key);
        format!("{},{},{}", p.x, p.y, p.z)
    };
    (attitude, text(cubes[0]), text(cubes[cubes.len() - 1]))
}

#[test]
fn on_an_axis_map_the_attitude_names_a_direction_whatever_its_roll() {
    use dexspace::math::{Rotation3, Vector3};
    let dir = common::temp_dir();
    let path = dir.path().join("axis.dexmap");
    let path = s(&path);
    common::ur5_axis_map("ur5", path, "3000");
    let map = dexspace::dexterity::mapfile::load(Path::new(path)).unwrap();
    let (attitude, start, goal) = two_cubes_of_one_direction(&map);
    let member = map.attitudes().rotations()[attitude];
    let z = member * Vector3::z();
    // The member itself, and the same z axis with the roll turned by 1 rad: one answer.
    let rolled = member * Rotation3::from_axis_angle(&Vector3::z_axis(), 1.0);
    let plan = |attitude: &str| -> Vec<String> {
        [
            "plan",
            "--map",
            path,
            "--start",
            &start,
            "--goal",
            &goal,
            "--attitude",
            attitude,
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |r: &Rotation3<f64>| {
        let a = euler_text(r);
        let args = [plan(&a), vec!["--json".into()]].concat();
        let out = common::dexspace(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_ne!(
            out.status.code(),
            Some(2),
            "{a}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        (out.status.code(), out.stdout)
    };
    assert_eq!(run(&member), run(&rolled));
    // A z axis 10° off that direction (and off every other: 8 directions are far apart) is refused.
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let across = dexspace::math::Unit::new_normalize(z.cross(&helper));
    let off = Rotation3::from_axis_angle(&across, 10f64.to_radians()) * member;
    assert!(((off * Vector3::z()).angle(&z) - 10f64.to_radians()).abs() < 1e-9);
    let refused = plan(&euler_text(&off));
    rejects(
        &refused.iter().map(String::as_str).collect::<Vec<_>>(),
        &[
            "--attitude",
            "not a direction of the map's set `directions:8`",
            "only the z axis counts",
        ],
    );
}
