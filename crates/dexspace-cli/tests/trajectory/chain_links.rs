//! `--tip-link`/`--base-link` reach every command that takes `--robot`: the commands
//! that load a robot (`robot`, `fk`, `map`, ...) and those that reload a map's robot
//! (`follow`, `view`, `export --format mcap`). The Panda with its hand (pybullet_data's
//! file) ends at `panda_hand` by default; a map built to `panda_link8` (the flange,
//! 45° about z from the hand) is only followed, viewed and exported with that tip.
use crate::common;

use common::{fixture, json_of, rejects, s, succeeds};

#[test]
fn robot_and_fk_honour_the_tip_link_on_two_arms() {
    let arms = fixture("two_arms.urdf");
    rejects(&["fk", "--robot", s(&arms), "--q", "0,0"], &["not a serial chain"]);
    // The left mount (0, 0.2, 0.5) plus the 0.3 m upper arm along x (the fixture's numbers).
    let left = json_of(&[
        "fk",
        "--robot",
        s(&arms),
        "--tip-link",
        "left_hand",
        "--q",
        "0,0",
        "--json",
    ]);
    let p: Vec<f64> = serde_json::from_value(left["position"].clone()).unwrap();
    assert!(
        (p[0] - 0.3).abs() < 1e-12 && (p[1] - 0.2).abs() < 1e-12 && (p[2] - 0.5).abs() < 1e-12,
        "{p:?}"
    );
    let right = json_of(&[
        "fk",
        "--robot",
        s(&arms),
        "--tip-link",
        "right_hand",
        "--q",
        "0,0",
        "--json",
    ]);
    let p: Vec<f64> = serde_json::from_value(right["position"].clone()).unwrap();
    assert!((p[1] + 0.2).abs() < 1e-12, "{p:?}");
    let names = json_of(&["robot", "--robot", s(&arms), "--base-link", "right_upper", "--json"]);
    assert_eq!(names["dof"], 1);
    assert_eq!(names["joints"][0]["name"], "right_j2");
}

#[test]
fn robot_says_where_the_chain_of_a_hand_ends() {
    let panda = fixture("panda_with_hand.urdf");
    let text = succeeds(&["robot", "--robot", s(&panda)]);
    assert!(
        text.contains(
            "chain      chain ends at panda_hand: 2 finger branches (panda_finger_joint2 mimics panda_finger_joint1)"
        ),
        "{text}"
    );
    let json = json_of(&["robot", "--robot", s(&panda), "--json"]);
    assert_eq!(json["dof"], 7);
    assert!(
        json["chain"].as_str().unwrap().starts_with("chain ends at panda_hand"),
        "{json}"
    );
    let flange = json_of(&["robot", "--robot", s(&panda), "--tip-link", "panda_link8", "--json"]);
    assert!(flange["chain"].is_null(), "{flange}");
    assert_eq!(flange["described"], "URDF chain panda_link0 -> panda_link8");
}

#[test]
fn follow_view_and_export_reload_the_map_robot_with_its_tip_link() {
    let dir = common::temp_dir();
    let p = |name: &str| dir.path().join(name).display().to_string();
    let (map, plan, traj) = (p("panda8.dexmap"), p("plan.csv"), p("traj.csv"));
    let panda = fixture("panda_with_hand.urdf");
    let tip = ["--robot", s(&panda), "--tip-link", "panda_link8"];
    let with_tip = |args: &[&str]| -> Vec<String> { args.iter().chain(&tip).map(|a| a.to_string()).collect() };
    let run = |args: Vec<String>| succeeds(&args.iter().map(String::as_str).collect::<Vec<_>>());
    run(with_tip(&[
        "map",
        "--lock",
        "7=0",
        "--attitudes",
        "position",
        "--voxel",
        "0.3",
        "--samples",
        "5000",
        "--quiet",
        "--out",
        &map,
    ]));
    let ends = ["--start", "0.4,0.3,0.5", "--goal", "0.4,-0.3,0.5", "--snap"];
    let mut args = vec!["plan", "--map", &map, "--out", &plan];
    args.extend(ends);
    succeeds(&args);
    // Without the tip link the file's default chain (to panda_hand) is not the map's model.
    let other_model = ["different robot model"];
    rejects(
        &["follow", "--map", &map, "--plan", &plan, "--robot", s(&panda)],
        &other_model,
    );
    let followed = run(with_tip(&["follow", "--map", &map, "--plan", &plan, "--out", &traj]));
    assert!(followed.contains("followed the path"), "{followed}");

    let page = p("view.html");
    let view = ["view", "--map", &map, "--trajectory", &traj, "--out", &page];
    rejects(&[&view[..], &["--robot", s(&panda)]].concat(), &other_model);
    run(with_tip(&view));
    assert!(std::fs::metadata(&page).unwrap().len() > 0);

    let mcap = p("run.mcap");
    let export = [
        "export",
        "--format",
        "mcap",
        "--map",
        &map,
        "--trajectory",
        &traj,
        "--out",
        &mcap,
    ];
    rejects(&[&export[..], &["--robot", s(&panda)]].concat(), &other_model);
    run(with_tip(&export));
    assert!(std::fs::metadata(&mcap).unwrap().len() > 0);
    // The tip link is an option of the MCAP format only, as the robot is.
    rejects(
        &[
            "export",
            "--map",
            &map,
            "--out",
            &p("cubes.csv"),
            "--tip-link",
            "panda_link8",
        ],
        &["--tip-link"],
    );
}
