//! The demo's failure section (issue 22): the healthy arm's path of the paper scenario,
//! joint 6 failing half-way along it and recovered, and which failures (joint × instant)
//! the path survives. Its files are its own (`failure.md`, `failure.json`, …): the
//! paper part's outputs stay byte for byte what they were.

use super::follow::{plot_joints, plot_joints_with, write_timed_trajectory, write_trajectory};
use super::follow_tolerant::Tolerant;
use super::tolerance::write_cells;
use anyhow::{Context, Result};
use dexspace::dexterity::{DexterityMap, NoProgress};
use dexspace::io::policy::{OutputSet, Sink};
use dexspace::math::Rotation3;
use dexspace::model::Model;
use dexspace::planner::{PlanRequest, Snapping, plan_between};
use dexspace::recover::{self, Failure, RecoverRequest, Tolerance, ToleranceRequest, TrajectoryTable};
use dexspace::report::{FigureOptions, tolerance_map};
use dexspace::trajectory::{self, AttitudePolicy, FollowOptions, FollowOutcome, FollowResult};
use serde_json::{Value, json};
use std::path::Path;

/// The failed joint of the section (1-based), the paper's.
const FAILED_JOINT: usize = 6;
/// Instants of each tolerance scan (every joint fails at each): half of `tolerance`'s
/// default, so the demo's two scans cost what one default scan does.
const SCAN_INSTANTS: usize = 50;

/// One progress line on stderr, as the demo's other stages print them.
fn stage(quiet: bool, text: &str) {
    if !quiet {
        errln!("[demo] {text}");
    }
}

/// On the healthy arm's map (`map`, saved at `map_path`), follows the paper scenario's
/// path with the healthy arm, fails joint 6 half-way and recovers, scans the path's tolerance; writes the
/// section's files into `dir` through `set` (`seed`: the follower's). A scenario the healthy arm cannot follow
/// writes only `failure.md`, saying so.
pub(crate) fn failure_part(
    arm: &Model,
    (map, map_path): (&DexterityMap, &Path),
    (start, goal): ([f64; 3], [f64; 3]),
    (dir, quiet, seed): (&Path, bool, u64),
    set: &OutputSet,
) -> Result<()> {
    let Some((healthy, tolerant)) = healthy_paths(arm, (map, map_path), (start, goal), seed)? else {
        let text = "# A joint failing mid-task\n\nThe healthy arm cannot follow the paper scenario's path with these settings: no failure to show.\n";
        set.write_atomic(&dir.join("failure.md"), |w| w.write_all(text.as_bytes()))?;
        return Ok(());
    };
    write_trajectory(&dir.join("trajectory_healthy.csv"), arm, &healthy, set)?;
    let attitude = healthy.samples.last().expect("a followed path has samples").attitude;
    let scan = scan_part(arm, &healthy, (goal, attitude), (dir, "", quiet), set)?;
    write_trajectory(
        &dir.join("trajectory_tolerant.csv"),
        arm,
        &tolerant.chosen.tolerant,
        set,
    )?;
    let bands = tolerant.bands(arm);
    let tolerant_png = dir.join("tolerant_joint_angles.png");
    plot_joints_with(&tolerant_png, arm, &tolerant.chosen.tolerant, Some(bands), set)?;
    let tolerant_scan = scan_part(
        arm,
        &tolerant.chosen.tolerant,
        (goal, attitude),
        (dir, "_tolerant", quiet),
        set,
    )?;
    // Half-way, or the recoverable failure of joint 6 nearest it (the scan says which).
    let half = healthy
        .samples
        .iter()
        .position(|s| s.s >= healthy.length / 2.0)
        .unwrap_or(0);
    let nearest = scan
        .cells
        .iter()
        .filter(|c| c.joint == FAILED_JOINT && c.recoverable)
        .min_by(|a, b| (a.s - 0.5).abs().total_cmp(&(b.s - 0.5).abs()))
        .map(|c| c.sample);
    let halfway = recover_part(arm, &healthy, half, (goal, attitude), None)?;
    let chosen = match (halfway["recovery"]["recovered"] == true, nearest) {
        (false, Some(sample)) => Some(recover_part(arm, &healthy, sample, (goal, attitude), Some((dir, set)))?),
        (true, _) => Some(recover_part(arm, &healthy, half, (goal, attitude), Some((dir, set)))?),
        (false, None) => None,
    };
    let summary = json!({
        "healthy": {"samples": healthy.samples.len(), "length": healthy.length},
        "halfway": halfway,
        "recovered": chosen,
        "tolerance": scan.summary,
        "tolerant": {
            "trajectory": tolerant.json(),
            "samples": tolerant.chosen.tolerant.samples.len(),
            "length": tolerant.chosen.tolerant.length,
            "tolerance": tolerant_scan.summary,
        },
    });
    let text = serde_json::to_string_pretty(&summary).context("failure.json")?;
    set.write_atomic(&dir.join("failure.json"), |w| w.write_all(text.as_bytes()))?;
    let report = markdown(&summary);
    set.write_atomic(&dir.join("failure.md"), |w| w.write_all(report.as_bytes()))?;
    Ok(())
}

/// The healthy arm's default trajectory along the paper scenario's plan and the most
/// tolerant one (`follow --tolerant`); `None` when the healthy arm cannot follow it.
fn healthy_paths(
    arm: &Model,
    (map, map_path): (&DexterityMap, &Path),
    (start, goal): ([f64; 3], [f64; 3]),
    seed: u64,
) -> Result<Option<(FollowResult, Tolerant)>> {
    let Ok(planned) = plan_between(map, start, goal, &PlanRequest::default(), Snapping::Refuse { hint: "" })? else {
        return Ok(None);
    };
    let points = &planned.plan.points;
    let policy = AttitudePolicy::best_on_map(map, points).with_context(|| format!("map `{}`", map_path.display()))?;
    let options = FollowOptions {
        seed,
        ..FollowOptions::default()
    };
    let healthy = trajectory::follow(arm, points, policy.clone(), &options)?;
    if !matches!(healthy.outcome, FollowOutcome::Followed) {
        return Ok(None);
    }
    let task = map.attitudes().task();
    match super::follow_tolerant::choose(arm, task, points, policy, (&options, healthy), None)? {
        Ok(tolerant) => Ok(Some((tolerant.chosen.default.clone(), tolerant))),
        Err(_) => Ok(None),
    }
}

/// Joint 6 failing at row `sample` of the healthy path and recovered to `goal`; with
/// `write`, the recovered trajectory and its joint angles go into that folder.
fn recover_part(
    arm: &Model,
    healthy: &FollowResult,
    sample: usize,
    goal: ([f64; 3], Rotation3<f64>),
    write: Option<(&Path, &OutputSet)>,
) -> Result<Value> {
    let at = &healthy.samples[sample];
    let failure = Failure {
        q: arm.full_configuration(&at.q),
        joint: FAILED_JOINT - 1,
        goal: goal.0,
        goal_attitude: Some(goal.1),
    };
    let recovery = recover::recover(arm, &failure, &RecoverRequest::default())?;
    let outcome = match &recovery.outcome {
        Ok(found) => {
            if let Some((dir, set)) = write {
                let failed = &recovery.failed;
                write_timed_trajectory(&dir.join("recovered_j6.csv"), failed, &found.follow, &found.timing, set)?;
                plot_joints(&dir.join("recovered_j6_joint_angles.png"), failed, &found.follow, set)?;
            }
            json!({"recovered": true, "samples": found.follow.samples.len(), "length": found.follow.length, "duration": found.timing.duration()})
        }
        Err(no) => json!({"recovered": false, "reason": no.kind(), "message": no.to_string()}),
    };
    Ok(json!({
        "joint": FAILED_JOINT,
        "sample": sample,
        "s": at.s,
        "lock_value_deg": recovery.lock.value().to_degrees(),
        "recovery": outcome,
    }))
}

/// Every joint failing at about [`SCAN_INSTANTS`] instants of `path` (the healthy or
/// the tolerant trajectory): the cells' CSV and the heat map, their names ending in `suffix`.
fn scan_part(
    arm: &Model,
    path: &FollowResult,
    goal: ([f64; 3], Rotation3<f64>),
    (dir, suffix, quiet): (&Path, &str, bool),
    set: &OutputSet,
) -> Result<Tolerance> {
    let which = if suffix.is_empty() { "healthy" } else { "tolerant" };
    stage(
        quiet,
        &format!("which failures the {which} path survives: every joint × {SCAN_INSTANTS} instants"),
    );
    let table = TrajectoryTable {
        rows: path.samples.iter().map(|s| arm.full_configuration(&s.q)).collect(),
    };
    let request = ToleranceRequest {
        goal: Some(goal.0),
        goal_attitude: Some(goal.1),
        every: Some(table.rows.len().div_ceil(SCAN_INSTANTS).max(1)),
        ..ToleranceRequest::default()
    };
    let source = format!("trajectory{}.csv", if suffix.is_empty() { "_healthy" } else { suffix });
    let scan = recover::tolerance(arm, &table, Path::new(&source), &request, &NoProgress)
        .map_err(super::recover::recover_error)?;
    write_cells(&dir.join(format!("tolerance{suffix}_cells.csv")), arm, &scan.cells, set)?;
    tolerance_map(
        dir.join(format!("tolerance{suffix}.png")),
        &scan,
        &FigureOptions::default(),
        set,
    )?;
    Ok(scan)
}

/// The section's Markdown: what failed where, the recovery, the tolerance scan.
fn markdown(summary: &Value) -> String {
    let t = &summary["tolerance"];
    let failure = |f: &Value| {
        let r = &f["recovery"];
        let what = if r["recovered"] == true {
            format!(
                "recovered from where the arm stood: {} samples, tool path {:.3} m, {:.2} s under the rate limits \
                 ([recovered_j6.csv](recovered_j6.csv), [joint angles](recovered_j6_joint_angles.png))",
                r["samples"],
                r["length"].as_f64().unwrap_or(0.0),
                r["duration"].as_f64().unwrap_or(0.0)
            )
        } else {
            format!("not recoverable: {}", r["message"].as_str().unwrap_or(""))
        };
        format!(
            "**Joint {} fails at sample {}** (s = {:.3} m), locked at {:.2}°: {what}.",
            f["joint"],
            f["sample"],
            f["s"].as_f64().unwrap_or(0.0),
            f["lock_value_deg"].as_f64().unwrap_or(0.0)
        )
    };
    let mut failures = vec![format!("Half-way: {}", failure(&summary["halfway"]))];
    match &summary["recovered"] {
        Value::Null => failures.push("No failure of joint 6 along the path is recoverable.".to_string()),
        chosen if chosen["sample"] != summary["halfway"]["sample"] => {
            failures.push(format!(
                "The recoverable failure of joint 6 nearest half-way: {}",
                failure(chosen)
            ));
        }
        _ => {}
    }
    let per_joint: Vec<String> = t["joints"]
        .as_array()
        .map(|joints| {
            joints
                .iter()
                .map(|j| {
                    format!(
                        "| {} ({}) | {} of {} | {:.1} % |",
                        j["joint"],
                        j["name"].as_str().unwrap_or(""),
                        j["survived"],
                        j["cells"],
                        100.0 * j["surviving_fraction"].as_f64().unwrap_or(0.0)
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    format!(
        "# A joint failing mid-task (issue 22)\n\n\
         The healthy paper-7r follows the paper scenario's path from (0, 6, −3) to (0, −3, 1) \
         ([trajectory_healthy.csv](trajectory_healthy.csv): {} samples, {:.3} m of tool path).\n\n{}\n\n\
         **Which failures the path survives** (docs/tolerance.md): every joint failing at each of {} instants, \
         {} of {} failures survived ({:.1} %). [The heat map](tolerance.png) colours each failure by its \
         recovery's extra length, the unrecoverable ones red; [the cells](tolerance_cells.csv).\n\n\
         | joint | survived | fraction |\n|---|---|---|\n{}\n\n{}\n",
        summary["healthy"]["samples"],
        summary["healthy"]["length"].as_f64().unwrap_or(0.0),
        failures.join("\n\n"),
        t["instants"],
        t["survived"],
        t["cells"],
        100.0 * t["surviving_fraction"].as_f64().unwrap_or(0.0),
        per_joint.join("\n"),
        tolerant_paragraph(&summary["tolerant"], t)
    )
}

/// The Markdown paragraph of the tolerant trajectory against the default one.
fn tolerant_paragraph(tolerant: &Value, default_scan: &Value) -> String {
    let fraction = |v: &Value| 100.0 * v["overall"].as_f64().unwrap_or(0.0);
    let traj = &tolerant["trajectory"];
    let scan = &tolerant["tolerance"];
    format!(
        "**Following tolerantly** (docs/tolerant-ranges.md): of {} trajectories of the healthy arm along the same \
         path, the one whose joints stay longest inside their tolerant lock ranges R_J (the lock values from which \
         the goal stays reachable) keeps {:.1} % of (joint, sample) pairs inside them, the default {:.1} % \
         ([joint angles with R_J shaded](tolerant_joint_angles.png), [trajectory_tolerant.csv](trajectory_tolerant.csv)). \
         Its failures: {} of {} survived ({:.1} %), against the default path's {:.1} % \
         ([heat map](tolerance_tolerant.png), [cells](tolerance_tolerant_cells.csv)).",
        traj["candidates"],
        fraction(&traj["tolerant_fraction"]),
        fraction(&traj["default_fraction"]),
        scan["survived"],
        scan["cells"],
        100.0 * scan["surviving_fraction"].as_f64().unwrap_or(0.0),
        100.0 * default_scan["surviving_fraction"].as_f64().unwrap_or(0.0),
    )
}
