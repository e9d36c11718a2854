//! `bench ik --write-targets FILE.json`: the benchmark's targets for another solver
//! (scripts/compare-ik.py times EAIK on them): the healthy chain in product-of-
//! exponentials form with the locks as fixed axes, every target's generating
//! configuration and pose, and dexspace's analytic solutions where that solver applies.

use anyhow::Result;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::io::policy::{OutputKind, Outputs, Sink};
use dexspace::kinematics::poe::{ProductOfExponentials, product_of_exponentials};
use dexspace::math::Pose;
use dexspace::model::Model;
use serde::Serialize;
use std::path::Path;

/// The file's content (radians, metres, world frame; see docs/performance.md).
#[derive(Serialize)]
struct TargetsFile<'a> {
    robot: &'a str,
    /// The robot file's chain, every joint free.
    healthy: ProductOfExponentials,
    /// `[index, value]` of each locked joint (0-based in the robot file, rad or m).
    fixed_axes: Vec<(usize, f64)>,
    /// The robot file's index (0-based) of each free joint, in `q`'s order.
    free_joints: Vec<usize>,
    /// `[lower, upper]` of each free joint (rad or m).
    limits: Vec<(f64, f64)>,
    position_tolerance: f64,
    orientation_tolerance: f64,
    targets: Vec<Target>,
}

#[derive(Serialize)]
struct Target {
    /// The generating configuration of the free joints.
    q: Vec<f64>,
    /// The tool's position (m).
    position: [f64; 3],
    /// The tool's rotation (rows).
    rotation: [[f64; 3]; 3],
    /// dexspace's analytic solutions (free joints), or null where it has none.
    solutions: Option<Vec<Vec<f64>>>,
}

/// Writes the targets of a `bench ik` run to `path` through `out`.
pub(crate) fn write_targets(
    path: &Path,
    healthy: &Model,
    model: &Model,
    targets: &[(Vec<f64>, Pose)],
    tolerances: (f64, f64),
    out: &Outputs,
) -> Result<()> {
    let analytic = AnalyticIk::new(model);
    let mut set = SolutionSet::new();
    let targets = targets
        .iter()
        .map(|(q, pose)| {
            let solutions = analytic.as_ref().map(|ik| {
                ik.solve_all_near(pose, None, &mut set);
                set.solutions().iter().map(|s| s.to_vec()).collect()
            });
            let m = pose.rotation.matrix();
            Target {
                q: q.clone(),
                position: pose.translation.vector.into(),
                rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
                solutions,
            }
        })
        .collect();
    let file = TargetsFile {
        robot: model.name(),
        healthy: product_of_exponentials(healthy),
        fixed_axes: model.locks().iter().map(|l| (l.source_index(), l.value())).collect(),
        free_joints: model.joints().iter().map(|j| j.source_index).collect(),
        limits: model
            .joints()
            .iter()
            .map(|j| (j.limits.lower, j.limits.upper))
            .collect(),
        position_tolerance: tolerances.0,
        orientation_tolerance: tolerances.1,
        targets,
    };
    out.write(path, OutputKind::Json, |w| {
        serde_json::to_writer(&mut *w, &file)?;
        writeln!(w)
    })?;
    Ok(())
}
