//! The spellings of the enums a user types: every flag that names one takes the
//! README's and docs/conventions.md's names (written out here by hand), and the
//! library's `FromStr`/`Display` round-trip them.

use crate::common::{dexspace, stdout_of};

/// Every flag that names a library enum takes the spellings of the README and
/// docs/conventions.md (written out here by hand), lists them in `--help`, and
/// refuses anything else with one line naming the flag, the value and the list.
#[test]
fn named_flags_take_the_documented_spellings() {
    let cases: [(&[&str], &str, &[&str]); 7] = [
        (&["ik"], "--mask", &["full", "position", "axis"]),
        (&["ik"], "--ik", &["auto", "analytic", "numeric"]),
        (&["map"], "--workspace", &["sampled", "filled"]),
        (&["map"], "--ik", &["auto", "analytic", "numeric"]),
        (&["plan"], "--cost", &["plain", "paper-a", "paper-b"]),
        (&["plan"], "--q-in", &["cost", "priority"]),
        (&["plan"], "--search", &["astar", "greedy"]),
    ];
    for (command, flag, names) in cases {
        let help = stdout_of(&dexspace(&[command, &["--help"]].concat()));
        let listed = format!("[possible values: {}]", names.join(", "));
        assert!(help.contains(&listed), "{command:?} {flag}: {listed} not in\n{help}");
        let out = dexspace(&[command, &[flag, "nonsense"]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(flag) && stderr.contains("nonsense") && stderr.contains(&listed[1..listed.len() - 1]),
            "{stderr}"
        );
    }
    // `follow --ik` and `bench ik --ik` parse the same names.
    for command in [&["follow"][..], &["bench", "ik"][..]] {
        let help = stdout_of(&dexspace(&[command, &["--help"]].concat()));
        assert!(
            help.contains("[possible values: auto, analytic, numeric]"),
            "{command:?}"
        );
    }
}

/// Parses every spelling, writes it back, and refuses a wrong one with the list.
fn round_trip<T: dexspace::names::Named + PartialEq + std::fmt::Debug>(table: &[(&str, T)]) {
    assert_eq!(T::NAMES.len(), table.len(), "{:?}", T::NAMES);
    for (text, value) in table {
        assert_eq!(text.parse::<T>().unwrap(), *value, "{text}");
        assert_eq!(value.to_string(), *text);
        assert!(T::NAMES.contains(text), "{text}");
    }
    let e = "nonsense".parse::<T>().unwrap_err();
    for (text, _) in table {
        assert!(e.to_string().contains(text), "{e}");
    }
    assert!(e.to_string().starts_with("`nonsense`: expected "), "{e}");
}

// The spellings below are the CLI's (its former clap value names, the README and
// docs/conventions.md), written out by hand.
#[test]
fn every_user_typed_enum_round_trips_with_the_cli_spelling() {
    use dexspace::attitude::Task;
    use dexspace::dexterity::{MapEffort, WorkspaceMode};
    use dexspace::ik::{IkMethod, TaskMask};
    use dexspace::planner::{CostKind, QIn, SearchKind};
    round_trip(&[("pose", Task::Pose), ("axis", Task::Axis), ("position", Task::Position)]);
    round_trip(&[
        ("auto", IkMethod::Auto),
        ("analytic", IkMethod::Analytic),
        ("numeric", IkMethod::Numeric),
    ]);
    round_trip(&[
        ("full", TaskMask::Full),
        ("position", TaskMask::Position),
        ("axis", TaskMask::Axis),
    ]);
    round_trip(&[("sampled", WorkspaceMode::Sampled), ("filled", WorkspaceMode::Filled)]);
    round_trip(&[("fast", MapEffort::Fast), ("exhaustive", MapEffort::Exhaustive)]);
    round_trip(&[
        ("plain", CostKind::Plain),
        ("paper-a", CostKind::PaperA),
        ("paper-b", CostKind::PaperB),
    ]);
    round_trip(&[("cost", QIn::Cost), ("priority", QIn::Priority)]);
    round_trip(&[("astar", SearchKind::AStar), ("greedy", SearchKind::Greedy)]);
}

#[test]
fn unknown_names_list_the_accepted_ones() {
    let e = "lm".parse::<dexspace::ik::IkMethod>().unwrap_err();
    assert_eq!(e.to_string(), "`lm`: expected auto, analytic or numeric");
    assert_eq!(e.what, "solver");
}
