//! A broad phase per wrist group of a 6R arm's IK branches: the links carried by
//! the last two joints' predecessors (frames `dof - 2` and `dof - 1`, the UR5's
//! wrist 1 and wrist 2 links) sit where the target and the last two joint values
//! put them, whatever the first four joints are. When one of them touches an
//! obstacle, every branch of the group (both elbow solutions of a UR5's shoulder
//! and wrist choice) collides, so the IK need not work out the group's other
//! angles. The links fixed to the tool are [`super::TargetCheck`]'s.
//!
//! The frames are placed from the tool, while [`Checker::is_free`] places them
//! from the base: a candidate that meets the IK's tolerances puts them within
//! `position + orientation · lever` of each other (the lever bounding the link's
//! distance from the tool). The test shrinks every margin by that slack, so it
//! never reports a contact that the base-placed check would not find.

use super::checker::Checker;
use super::early::{Tally, link_meets, shrunk_obstacles};
use super::scene::Obstacle;
use super::shape::Shape;
use crate::math::{Pose, Real};
use crate::model::{JointKind, Model};

/// Slack (m) added to the tolerances' bound: far above rounding, far below any
/// margin that matters.
const ROUNDING_SLACK: Real = 1e-9;

/// The wrist links of a checker's robot and its obstacles with shrunk margins.
#[derive(Debug, Clone)]
pub struct WristCheck {
    /// `model.tool()⁻¹`: `world_from_frame(dof) = world_from_tool · tool⁻¹`.
    tool_inv: Pose,
    /// Joints `dof - 1` and `dof` (0-based `dof - 2`, `dof - 1`) of the model.
    joints: [crate::model::Joint; 2],
    /// (link, frames back from frame `dof`: 1 or 2, obstacles checked), nearest the tool first.
    links: Vec<(usize, usize, Vec<usize>)>,
    /// The scene's obstacles, each margin less the slack.
    obstacles: Vec<Obstacle>,
}

impl WristCheck {
    /// The check for `checker` when the map's `model` is its robot unlocked with
    /// at least two revolute joints; candidates meet `position` (m) and
    /// `orientation` (rad) tolerances. `None` when no scene is checked, the scene
    /// has no half-space (a floor) or no link sits in the two frames.
    pub fn new(checker: &Checker, model: &Model, position: Real, orientation: Real) -> Option<WristCheck> {
        let g = checker.geometry();
        let dof = model.dof();
        let same = model.locks().is_empty() && g.model().dof() == dof && dof >= 2;
        // Without a half-space the wrist rarely blocks: with ur5-collision's cell
        // (two boxes) 8 % of the tests did (a floor: 91 %), and the test cost more
        // than the groups it skipped (docs/performance.md).
        let obstacles = checker.scene().obstacles();
        let floor = obstacles.iter().any(|o| matches!(o.shape, Shape::HalfSpace));
        if !same || !checker.mode().checks_scene() || !floor {
            return None;
        }
        let joints = [model.joints()[dof - 2].clone(), model.joints()[dof - 1].clone()];
        if joints.iter().any(|j| !matches!(j.kind, JointKind::Revolute)) {
            return None;
        }
        // Revolute motions do not translate: a link point is within the joints'
        // and the tool's offsets of the tool origin, plus its reach in its frame.
        let offsets: Real = joints.iter().map(|j| j.origin.translation.vector.norm()).sum::<Real>()
            + model.tool().translation.vector.norm();
        let mut lever: Real = 0.0;
        let mut links = Vec::new();
        for back in [1, 2] {
            for (li, link) in g.links().iter().enumerate() {
                let obstacles = checker.obstacles_of(li);
                if link.frame() + back == dof && !obstacles.is_empty() {
                    let (c, r) = link.bound();
                    lever = lever.max(offsets + c.norm() + r);
                    links.push((li, back, obstacles.to_vec()));
                }
            }
        }
        if links.is_empty() {
            return None;
        }
        let slack = position + orientation * lever + ROUNDING_SLACK;
        let obstacles = shrunk_obstacles(checker, slack);
        Some(WristCheck {
            tool_inv: model.tool().inverse(),
            joints,
            links,
            obstacles,
        })
    }

    /// Whether a wrist link touches an obstacle (its margin less the slack) with
    /// the tool at `world_from_tool` and the last two joints at `last` (rad): then
    /// every configuration meeting the tolerances there collides.
    pub fn blocks(&self, checker: &Checker, world_from_tool: &Pose, last: [Real; 2]) -> bool {
        let back = |frame: &Pose, joint: &crate::model::Joint, q: Real| {
            let mut step = Pose::identity();
            crate::kinematics::joint_step(&mut step, joint, q);
            frame * step.inverse()
        };
        let g = checker.geometry();
        let one = back(&(world_from_tool * self.tool_inv), &self.joints[1], last[1]);
        let mut two: Option<Pose> = None;
        for (li, steps, obstacles) in &self.links {
            let frame = if *steps == 1 {
                one
            } else {
                *two.get_or_insert_with(|| back(&one, &self.joints[0], last[0]))
            };
            if link_meets(&g.links()[*li], &frame, obstacles, &self.obstacles) {
                return true;
            }
        }
        false
    }
}

/// Wrist tests a [`WristGate`] runs before judging their yield.
const GATE_TRIAL: u32 = 8;
/// A [`WristGate`] keeps testing while at least one test in this many blocks.
const GATE_RATIO: u32 = 4;

/// [`WristCheck::blocks`] where it pays, for one run of queries (a map's cube):
/// after [`GATE_TRIAL`] tests, only while at least one in [`GATE_RATIO`] blocks
/// (a cell whose blocked branches are the upper arm's, say, skips the test). Not
/// testing only forgoes a skip, so the answers do not depend on the gate.
#[derive(Debug, Clone, Copy, Default)]
pub struct WristGate {
    tally: Tally,
}

impl WristGate {
    /// [`WristCheck::blocks`], or `false` without testing when the gate is shut.
    #[inline]
    pub fn blocks(&mut self, w: &WristCheck, checker: &Checker, world_from_tool: &Pose, last: [Real; 2]) -> bool {
        self.tally.open(GATE_TRIAL, GATE_RATIO) && self.tally.record(w.blocks(checker, world_from_tool, last))
    }
}

#[cfg(test)]
#[path = "wrist_tests.rs"]
mod tests;
