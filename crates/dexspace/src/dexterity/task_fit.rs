//! Whether a task fits an arm: the warning `map` prints (and Python raises as a
//! `UserWarning`) before building a map that would be all zero.

use crate::attitude::Task;
use crate::kinematics::effective::{EffectiveJoints, effective_joints};
use crate::math::Vector3;
use crate::model::{JointKind, Model};

/// The warning for a task with more constraints than `model` has free joints (or,
/// for the axis task, a roll joint that cannot count): it names the joints and the
/// task that fits, the map being all zero but for singular luck. `spell` writes a
/// task as the interface names it (`--task axis`, `task="axis"`). `None` when the
/// task fits.
pub fn task_warning(model: &Model, task: Task, spell: impl Fn(Task) -> String) -> Option<String> {
    let free = model.dof();
    if task == Task::Axis
        && free >= task.dimensions()
        && let Some(roll) = roll_joint(model)
        && free - 1 < task.dimensions()
    {
        return Some(format!(
            "`{}`: joint `{}` turns about the tool z axis through the tool origin, so under {} it moves \
             neither the tool position nor its z axis and only {} of the {free} free joints count; D would be 0 \
             almost everywhere; lock that joint instead, or {} (3 constraints) fits",
            model.name(),
            model.joints()[roll].name,
            spell(Task::Axis),
            free - 1,
            spell(Task::Position)
        ));
    }
    if free >= task.dimensions() {
        return degenerate_warning(model, task, &spell);
    }
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    let fits = match Task::fitting(free) {
        Some(t) => format!("{} ({} constraints) fits", spell(t), t.dimensions()),
        None => "no task fits".to_string(),
    };
    Some(format!(
        "`{}` has {free} free joints ({}) but {} has {} constraints, so D would be 0 almost everywhere; {fits}",
        model.name(),
        names.join(", "),
        spell(task),
        task.dimensions()
    ))
}

/// Largest misalignment (rad, and m of the tool origin off the axis) at which the
/// last joint still counts as the tool's roll joint.
const ROLL_AXIS_TOLERANCE: f64 = 1e-9;

/// The last free joint if it is revolute about the tool z axis through the tool
/// origin (a UR5's or an IRB 120's joint 6): it changes only the roll, which the
/// axis task leaves free.
fn roll_joint(model: &Model) -> Option<usize> {
    let last = model.dof().checked_sub(1)?;
    let joint = &model.joints()[last];
    if joint.kind != JointKind::Revolute {
        return None;
    }
    // In the last joint's frame: its axis, the tool z axis and the tool origin.
    let axis = joint.axis.into_inner();
    let tool = model.tool();
    let tool_z = tool.rotation * Vector3::z();
    let origin = tool.translation.vector;
    (axis.cross(&tool_z).norm() <= ROLL_AXIS_TOLERANCE && axis.cross(&origin).norm() <= ROLL_AXIS_TOLERANCE)
        .then_some(last)
}

/// Whether `model`'s chain is degenerate for `task`: a parallel group of free joints
/// outnumbers its span (collinear axes after a lock, as the paper arm's joints 5 and
/// 7 with joint 6 at 0°) and the task Jacobian's generic rank is below the task's
/// constraints. The poses the arm reaches then form a set of measure zero, and a map
/// decides every (cube, attitude) pair unreachable without searching ("proven by the
/// rank"). Arms that are rank-deficient by design with no degenerate group (a planar
/// arm, whose cube centres may lie in its plane) are left to the solver.
pub fn rank_decides(model: &Model, task: Task) -> bool {
    let e = effective_joints(model);
    !e.degenerate_groups.is_empty() && task_rank(&e, task) < task.dimensions()
}

/// The generic rank of `task`'s rows on `model` (see [`effective_joints`]).
fn task_rank(e: &EffectiveJoints, task: Task) -> usize {
    match task {
        Task::Pose => e.pose_rank,
        Task::Axis => e.axis_rank,
        Task::Position => e.position_rank,
    }
}

/// The warning for an arm with enough free joints whose chain still cannot meet
/// `task`: collinear axes (a lock such as the paper arm's joint 6 at 0° lines up
/// joints 5 and 7) or another drop of the Jacobian's generic rank.
fn degenerate_warning(model: &Model, task: Task, spell: &impl Fn(Task) -> String) -> Option<String> {
    let e = effective_joints(model);
    let rank = task_rank(&e, task);
    if rank >= task.dimensions() {
        return None;
    }
    let number = |i: usize| model.joints()[i].source_index + 1;
    let why = if e.degenerate_groups.is_empty() {
        format!("the chain's Jacobian has generic rank {rank}")
    } else {
        let groups: Vec<String> = e
            .degenerate_groups
            .iter()
            .map(|g| {
                let numbers: Vec<String> = g.joints.iter().map(|&i| number(i).to_string()).collect();
                format!(
                    "joints {} (parallel axes, {} joints with {} independent motions)",
                    numbers.join("∥"),
                    g.joints.len(),
                    g.span
                )
            })
            .collect();
        groups.join(" and ")
    };
    let fits = [Task::Pose, Task::Axis, Task::Position]
        .into_iter()
        .find(|&t| task_rank(&e, t) >= t.dimensions())
        .map_or("no task fits".to_string(), |t| {
            format!("{} ({} constraints) fits", spell(t), t.dimensions())
        });
    Some(format!(
        "`{}`: {why}: the {} free joints act as {rank} for {} ({} constraints), so D = 0 everywhere but on a set \
         of measure zero; {fits}",
        model.name(),
        model.dof(),
        spell(task),
        task.dimensions()
    ))
}
