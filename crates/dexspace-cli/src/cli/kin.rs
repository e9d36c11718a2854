//! `robot` and `fk`.

use super::args::{RobotArgs, parse_configuration, task_warning};
use crate::cli::out;
use anyhow::Result;
use dexspace::attitude::Task;
use dexspace::ik::analytic::axis::AxisChain;
use dexspace::ik::analytic::{AnalyticIk, describe_model_axes};
use dexspace::ik::redundant::RedundantChain;
use dexspace::kinematics::measures::{TaskRows, measures};
use dexspace::kinematics::{Data, forward_kinematics};
use dexspace::math::{Pose, euler_zyx_from_rotation};
use dexspace::model::{JointKind, JointValue, Model};
use serde_json::json;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct RobotCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Print the collision geometry and the allowed-collision matrix instead, each
    /// pair with the rule that decided it (docs/collision.md).
    #[arg(long)]
    collision: bool,
    #[command(flatten)]
    matrix: super::collision::MatrixArgs,
}

impl RobotCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        if self.collision {
            super::collision::print_matrix(&self.robot, &self.matrix, self.json)?;
            return Ok(ExitCode::SUCCESS);
        }
        let model = self.robot.load()?;
        if self.json {
            out::json(&robot_json(&model), true)?;
            return Ok(ExitCode::SUCCESS);
        }
        outln!("robot      {}", model.name());
        outln!("described  {}", model.source());
        if let Some(note) = model.chain_note() {
            outln!("chain      {note}");
        }
        outln!("dof        {} (of {} joints)", model.dof(), model.source_dof());
        for l in model.locks() {
            outln!("locked     joint {} `{}` at {}", l.number(), l.name(), l.joint_value());
        }
        outln!("ik         {}", ik_structure(&model));
        if let Some(axis) = axis_task_structure(&model) {
            outln!("ik axis    {axis}");
        }
        if let Some(map) = redundant_map_structure(&model) {
            outln!("map        {map}");
        }
        if let Some(w) = degenerate_warning(&model) {
            outln!("warning    {w}");
        }
        outln!();
        outln!(
            "{:>3}  {:<12} {:<10} {:>12} {:>12} {:>10}",
            "#",
            "name",
            "type",
            "lower",
            "upper",
            "offset"
        );
        for j in model.joints() {
            outln!(
                "{:>3}  {:<12} {:<10} {:>12} {:>12} {:>10}",
                j.source_index + 1,
                j.name,
                j.kind.to_string(),
                JointValue::new(j.kind, j.limits.lower).to_string(),
                JointValue::new(j.kind, j.limits.upper).to_string(),
                JointValue::new(j.kind, j.offset).to_string()
            );
        }
        let t = model.tool().translation.vector;
        outln!(
            "\ntool       flange_from_tool translation ({:.4}, {:.4}, {:.4}) m",
            t.x,
            t.y,
            t.z
        );
        for c in model.configurations() {
            let vals: Vec<String> = model
                .joints()
                .iter()
                .zip(&c.q)
                .map(|(j, v)| JointValue::new(j.kind, *v).to_string())
                .collect();
            outln!("config     {:<10} ({})", c.name, vals.join(", "));
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// How `ik --ik auto` solves the chain: the analytic decomposition (closed form
/// or 1-D search) or the numeric solver, with the relations of consecutive axes.
fn ik_structure(model: &Model) -> String {
    let axes = describe_model_axes(model)
        .map(|a| format!("; axes {a}"))
        .unwrap_or_default();
    match AnalyticIk::new(model) {
        Some(ik) => format!("analytic: {}{axes}", ik.describe()),
        None if axes.is_empty() => format!("numeric ({} free joints, not a 6R chain)", model.dof()),
        None => format!("numeric (no analytic decomposition){axes}"),
    }
}

/// How the axis task (tool z direction, roll free) of a 5-joint chain is solved
/// by `--ik auto`: analytically on the 6R chain with a virtual roll appended
/// ([`AxisChain`]), else numerically; `None` for other joint counts.
fn axis_task_structure(model: &Model) -> Option<String> {
    if model.dof() != 5 {
        return None;
    }
    Some(match axis_decomposition(model) {
        Some(text) => format!("analytic: {text}"),
        None => "numeric (no analytic decomposition with a virtual roll)".into(),
    })
}

/// The decomposition of a 5-joint chain's axis task in words (joints numbered as
/// in the robot file, the virtual roll after them), `None` without one.
pub(crate) fn axis_decomposition(model: &Model) -> Option<String> {
    let chain = AxisChain::new(model)?;
    let ik = AnalyticIk::new(chain.model())?;
    // The roll is numbered after the robot file's joints.
    let roll = model.source_dof() + 1;
    let number = |m: usize| match model.joints().get(m) {
        Some(j) => j.source_index + 1,
        None => roll,
    };
    let text = ik.classification().describe_with(number);
    Some(format!("{text} (axis {roll}: the virtual tool roll)"))
}

/// How a healthy 7R arm's pose maps are decided when an end joint's lock leaves
/// a closed form ([`RedundantChain`]); `None` for other chains.
fn redundant_map_structure(model: &Model) -> Option<String> {
    RedundantChain::new(model).map(|c| {
        let methods = if c.chosen_by_auto() {
            "auto or analytic"
        } else {
            "analytic"
        };
        format!("with --ik {methods}: {} (pose maps, no collision checks)", c.describe())
    })
}

/// The warning for a chain that cannot do the task its free-joint count promises
/// (a lock that lines up axes), as `map` prints it.
fn degenerate_warning(model: &Model) -> Option<String> {
    Task::fitting(model.dof()).and_then(|task| task_warning(model, task))
}

fn robot_json(model: &Model) -> serde_json::Value {
    json!({
        "ik": ik_structure(model),
        "warning": degenerate_warning(model),
        "ik_axis": axis_task_structure(model),
        "map": redundant_map_structure(model),
        "name": model.name(),
        "described": model.source().to_string(),
        "chain": model.chain_note(),
        "dof": model.dof(),
        "source_dof": model.source_dof(),
        "locks": model.locks().iter().map(|l| json!({"joint": l.number(), "name": l.name(), "kind": l.kind(), "value": l.value()})).collect::<Vec<_>>(),
        "joints": model.joints().iter().map(|j| json!({
            "index": j.source_index + 1, "name": j.name, "type": j.kind.to_string(),
            "lower": j.limits.lower, "upper": j.limits.upper, "offset": j.offset,
            "units": if j.kind == JointKind::Revolute { "rad" } else { "m" },
        })).collect::<Vec<_>>(),
        "configurations": model.configurations().iter().map(|c| json!({"name": c.name, "q": c.q})).collect::<Vec<_>>(),
    })
}

#[derive(Debug, clap::Args)]
pub(crate) struct FkCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Joint values, comma separated, degrees (suffix `rad` allowed; metres for prismatic
    /// joints): one per free joint, or on a locked model one per joint of the robot file
    /// (locked ones at their lock values); or a configuration name such as `initial`.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Print JSON: {"position":[x,y,z],"rotation":[[..],..],"quaternion":[w,x,y,z],"q":[every
    /// joint, rad/m],"joints":[{name,kind,locked,lock_value}],"rows","manipulability",
    /// "relative_manipulability":[one per free joint],"fault_tolerance"}.
    #[arg(long)]
    json: bool,
    /// The task rows of the Jacobian the measures use: all, position, orientation, or a
    /// list of x, y, z, rx, ry, rz (e.g. x,y for a planar arm).
    #[arg(long, default_value = "all")]
    rows: TaskRows,
}

/// `{"position","rotation","quaternion","euler_zyx_deg"}` of a pose.
pub(crate) fn pose_json(p: &Pose) -> serde_json::Value {
    let t = p.translation.vector;
    let r = p.rotation.matrix();
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation);
    let (a, b, g) = euler_zyx_from_rotation(&p.rotation);
    json!({
        "position": [t.x, t.y, t.z],
        "rotation": (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
        "quaternion": [q.w, q.i, q.j, q.k],
        "euler_zyx_deg": [a.to_degrees(), b.to_degrees(), g.to_degrees()],
    })
}

/// Prints a pose as a readable block.
pub(crate) fn print_pose(p: &Pose) {
    let t = p.translation.vector;
    let r = p.rotation.matrix();
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation);
    let (a, b, g) = euler_zyx_from_rotation(&p.rotation);
    outln!("position    ({:.6}, {:.6}, {:.6}) m", t.x, t.y, t.z);
    outln!("rotation    [{:>9.6} {:>9.6} {:>9.6}]", r[(0, 0)], r[(0, 1)], r[(0, 2)]);
    outln!("            [{:>9.6} {:>9.6} {:>9.6}]", r[(1, 0)], r[(1, 1)], r[(1, 2)]);
    outln!("            [{:>9.6} {:>9.6} {:>9.6}]", r[(2, 0)], r[(2, 1)], r[(2, 2)]);
    outln!("quaternion  (w {:.6}, x {:.6}, y {:.6}, z {:.6})", q.w, q.i, q.j, q.k);
    outln!(
        "euler zyx   alpha {:.4}°, beta {:.4}°, gamma {:.4}°  (R = Rz(alpha)·Ry(beta)·Rx(gamma))",
        a.to_degrees(),
        b.to_degrees(),
        g.to_degrees()
    );
}

impl FkCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let q = parse_configuration(&model, &self.q)?;
        let mut data = Data::new(&model);
        let tool = forward_kinematics(&model, &mut data, &q);
        if self.json {
            let mut out = pose_json(&tool);
            // Every joint of the robot file, locked ones at their lock values.
            out["q"] = json!(model.full_configuration(&q));
            out["joints"] = json!(model.source_joints());
            let m = measures(&model, &q, &self.rows);
            out["rows"] = json!(m.rows);
            out["manipulability"] = json!(m.manipulability);
            out["relative_manipulability"] = json!(m.relative_manipulability);
            out["fault_tolerance"] = json!(m.fault_tolerance);
            out::json(&out, false)?;
            return Ok(ExitCode::SUCCESS);
        }
        outln!("robot `{}`, {} free joints", model.name(), model.dof());
        print_pose(&tool);
        let m = measures(&model, &q, &self.rows);
        let rho: Vec<String> = m.relative_manipulability.iter().map(|r| format!("{r:.4}")).collect();
        outln!(
            "measures    rows {}: manipulability {:.6}, fault tolerance {:.6}, relative manipulability [{}]",
            m.rows,
            m.manipulability,
            m.fault_tolerance,
            rho.join(", ")
        );
        outln!("\njoint frame origins (world, m):");
        for (j, f) in model.joints().iter().zip(&data.joint_frames) {
            let t = f.translation.vector;
            outln!(
                "  {:>2} {:<10} ({:>10.6}, {:>10.6}, {:>10.6})",
                j.source_index + 1,
                j.name,
                t.x,
                t.y,
                t.z
            );
        }
        Ok(ExitCode::SUCCESS)
    }
}
