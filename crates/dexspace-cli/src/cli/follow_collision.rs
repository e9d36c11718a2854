//! The collision side of `follow` and `recover` (docs/collision.md "Trajectories and
//! the swept bound"): the checker of a map's robot and the trajectory's clearance in
//! text and JSON.

use super::args::{ChainArgs, RobotArgs};
use super::collision::CollisionArgs;
use anyhow::Result;
use dexspace::collision::{Checker, Scene};
use dexspace::planner::{DexteritySpace, ObstacleBlocked};
use dexspace::text::terminal_safe;
use dexspace::trajectory::TrajectoryClearance;
use serde_json::{Value, json};

/// The checker of `robot` (a map's robot, as `follow` loads it with `chain`), for
/// the robot as loaded (`None` when nothing is checked, or when the robot has no
/// geometry and no `--collision` mode is named: then a scene only blocks the plan's
/// cubes).
pub(crate) fn checker_for(args: &CollisionArgs, robot: &str, chain: &ChainArgs) -> Result<Option<Checker>> {
    let robot = RobotArgs {
        robot: robot.to_string(),
        locks: Vec::new(),
        chain: chain.clone(),
    };
    let healthy = robot.load_healthy()?;
    // A scene without a mode on a robot without geometry: the plan avoids it (tool
    // positions), nothing else can be checked.
    if args.mode.is_none() && super::collision::geometry(&robot, &healthy)?.is_none() {
        return Ok(None);
    }
    args.checker(&robot, &healthy)
}

/// A length (m) for people; `∞` when nothing is checked.
fn metres(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4} m")
    } else {
        "∞ (nothing checked)".into()
    }
}

/// The text line of a trajectory's clearance.
pub(crate) fn clearance_line(c: &TrajectoryClearance) -> String {
    let pair = c
        .pair
        .as_deref()
        .map_or(String::new(), |p| format!(", {}", terminal_safe(p)));
    format!(
        "collision check: min clearance {} at sample {} (s = {:.3} m{pair}); motions between samples {} (swept lower bound {}; {} clearances computed)",
        metres(c.min_gap),
        c.sample,
        c.s,
        if c.certified { "certified free" } else { "NOT CERTIFIED" },
        metres(c.swept_lower_bound),
        c.evaluations
    )
}

/// The `clearance` object of `--json` (lengths in m; `null` for `∞`).
pub(crate) fn clearance_json(c: &TrajectoryClearance) -> Value {
    json!(c)
}

/// The scene a plan avoids (`plan`, `follow --start/--goal`): `--scene` and `--floor`
/// alone, no robot geometry needed (the cubes are tool positions); `None` without a
/// scene or with `--collision none|self`.
pub(crate) fn plan_scene(args: &CollisionArgs) -> Result<Option<Scene>> {
    let request = args.request();
    if !request.has_scene() || request.mode.is_some_and(|m| !m.checks_scene()) {
        return Ok(None);
    }
    Ok(Some(request.load_scene()?))
}

/// `space` with the cubes inside `args`'s scene blocked (`None` without a scene, see
/// [`plan_scene`]); with `print`, the line saying how many.
pub(crate) fn guarded_view<'a>(
    space: &'a dyn DexteritySpace,
    args: &CollisionArgs,
    print: bool,
) -> Result<Option<ObstacleBlocked<'a, dyn DexteritySpace + 'a>>> {
    let Some(scene) = plan_scene(args)? else {
        return Ok(None);
    };
    let view = ObstacleBlocked::new(space, &scene);
    if let (true, Some(count)) = (print, view.blocked()) {
        outln!("obstacles: {count} workspace cubes blocked (centre inside an obstacle grown by its margin)");
    }
    Ok(Some(view))
}
