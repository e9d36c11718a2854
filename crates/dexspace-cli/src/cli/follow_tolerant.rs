//! `follow --tolerant`: the tolerant lock ranges R_J at the path's goal, and among the
//! followed trajectories from several starts the one that keeps the joints inside them
//! most (`dexspace::trajectory::tolerant`; docs/tolerant-ranges.md).

use anyhow::{Result, bail};
use dexspace::attitude::Task;
use dexspace::collision::Checker;
use dexspace::ik::lock_range::LockScanOptions;
use dexspace::io::policy::Sink;
use dexspace::model::{JointKind, Model};
use dexspace::report::{self, JointPanel};
use dexspace::trajectory::tolerant::{self, TolerantFollow, TolerantRange};
use dexspace::trajectory::{AttitudePolicy, FollowOptions, FollowResult};
use serde_json::{Value, json};
use std::path::Path;

/// What `--tolerant` decided.
pub(crate) struct Tolerant {
    pub ranges: Vec<TolerantRange>,
    pub chosen: TolerantFollow,
}

/// R_J at `default`'s goal and the most tolerant trajectory (see the module docs).
/// `None` when `default` did not follow the path (there is no goal to keep). With
/// `checker` every candidate is followed with the same collision checks as `default`.
pub(crate) fn choose(
    model: &Model,
    task: Task,
    waypoints: &[[f64; 3]],
    policy: AttitudePolicy,
    (options, default): (&FollowOptions, FollowResult),
    checker: Option<&Checker>,
) -> Result<std::result::Result<Tolerant, FollowResult>> {
    if task != Task::Pose {
        bail!("--tolerant needs a map of the pose task (its goal is a tool pose); this map's task is {task}");
    }
    let Some(goal) = tolerant::goal_of(&default).filter(|_| default.followed()) else {
        return Ok(Err(default));
    };
    let scan = LockScanOptions {
        ik: options.ik.clone(),
        seed: options.seed,
        ..LockScanOptions::default()
    };
    let ranges = tolerant::tolerant_ranges(model, &goal, &scan)?;
    let chosen = tolerant::follow_tolerant(model, waypoints, policy, options, default, &ranges, checker)?;
    Ok(Ok(Tolerant { ranges, chosen }))
}

/// A value for people: degrees for revolute joints, metres for prismatic ones.
fn shown(kind: JointKind, v: f64) -> f64 {
    if kind == JointKind::Revolute { v.to_degrees() } else { v }
}

impl Tolerant {
    /// The text lines: each R_J, then the tolerant fractions.
    pub(crate) fn print(&self, model: &Model) {
        outln!("tolerant lock ranges R_J at the goal (lock values from which the locked arm still reaches it):");
        for (r, j) in self.ranges.iter().zip(model.joints()) {
            let unit = if j.kind == JointKind::Revolute { "°" } else { " m" };
            let text = if r.ranges.is_empty() {
                "none".to_string()
            } else {
                let parts: Vec<String> = r
                    .ranges
                    .iter()
                    .map(|[lo, hi]| format!("[{:.2}, {:.2}]{unit}", shown(j.kind, *lo), shown(j.kind, *hi)))
                    .collect();
                parts.join(" ∪ ")
            };
            outln!("  {} {}: {text}", r.joint, r.name);
        }
        let c = &self.chosen;
        outln!(
            "tolerant fraction (samples × joints inside R_J): default {:.1} %, tolerant {:.1} % (best of {} followed trajectories)",
            100.0 * c.default_fraction.overall,
            100.0 * c.tolerant_fraction.overall,
            c.candidates
        );
    }

    /// The `tolerant` object of `follow --json`.
    pub(crate) fn json(&self) -> Value {
        let c = &self.chosen;
        json!({
            "ranges": self.ranges,
            "default_fraction": c.default_fraction,
            "tolerant_fraction": c.tolerant_fraction,
            "candidates": c.candidates,
        })
    }

    /// Bands of R_J for the joint-angle figure, by its series (every joint of the robot
    /// file, in file order), in the figure's units.
    pub(crate) fn bands(&self, model: &Model) -> Vec<(usize, f64, f64)> {
        let mut out = Vec::new();
        for r in &self.ranges {
            let series = r.joint - 1;
            let kind = model.source_joints()[series].kind;
            for [lo, hi] in &r.ranges {
                out.push((series, shown(kind, *lo), shown(kind, *hi)));
            }
        }
        out
    }
}

/// [`report::joint_bands`] of `series` (every joint of the robot file, labelled),
/// each with its `bands` (series index, low, high).
pub(crate) fn series_with_bands(
    path: &Path,
    title: &str,
    xlabel: &str,
    series: &[(&str, &[(f64, f64)])],
    bands: &[(usize, f64, f64)],
    out: &impl Sink,
) -> Result<()> {
    let per: Vec<Vec<(f64, f64)>> = (0..series.len())
        .map(|k| bands.iter().filter(|b| b.0 == k).map(|b| (b.1, b.2)).collect())
        .collect();
    let panels: Vec<JointPanel<'_>> = series
        .iter()
        .zip(&per)
        .map(|((label, points), bands)| JointPanel { label, points, bands })
        .collect();
    let title = format!("{title}; shaded: tolerant lock ranges R_J");
    report::joint_bands(path, &title, xlabel, &panels, out)?;
    Ok(())
}
