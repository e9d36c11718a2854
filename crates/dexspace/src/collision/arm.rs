//! A test per IK branch of the links carried by a 6R arm's first three joints
//! (frames 2 and 3: the UR5's upper arm and forearm) against the scene, from the
//! cosines and sines the IK solver holds before it forms the branch's angles.
//! In ur5-collision's cell the upper arm is what the full check finds in contact
//! on most of the branches it rejects (docs/performance.md), and no two branches
//! share its pose, so the test runs per branch, before the branch's remaining
//! angles, its limits and the full placement.
//!
//! The frames are built as [`Checker::is_free`] builds them (`base · origin ·
//! R(axis, θ)` joint by joint), but from `(cos θ, sin θ)` instead of the angle's
//! `sin_cos`, and before the joint values are wrapped and clamped into their
//! limits (by at most `angle_slack` rad). The test shrinks every margin by the
//! most the two placements can differ, so it never reports a contact that the
//! full check would not find.

use super::arm_segments::{SegmentScratch, Segments};
use super::checker::Checker;
use super::early::{Tally, link_meets, shrunk_obstacles};
use super::scene::Obstacle;
use crate::kinematics::turn_frame;
use crate::math::{Pose, Real, Vector3};
use crate::model::{JointKind, Model};

/// Slack (m) for rounding: the two placements' frames come from the same
/// angles through different but exact-to-a-few-ulp operations (≈1e-15 m at
/// robot scale), far below any margin that matters.
const ROUNDING_SLACK: Real = 1e-9;

/// The links of frames 2 and 3 of a checker's robot and its obstacles with
/// shrunk margins.
#[derive(Debug, Clone)]
pub struct ArmCheck {
    /// `world_from_base · origin₁`: frame 1 before joint 1's motion.
    first: Pose,
    /// Joints 2 and 3's `origin` (from the previous frame) and all three axes
    /// (in their joints' frames, unit).
    origins: [Pose; 2],
    axes: [Vector3<Real>; 3],
    /// (link, its frame: 2 or 3, obstacles checked), frame 2's first.
    links: Vec<(usize, usize, Vec<usize>)>,
    /// The scene's obstacles, each margin less the slack.
    obstacles: Vec<Obstacle>,
    /// The same test on the capsules' ends where the links and scene allow it.
    segments: Option<Segments>,
}

impl ArmCheck {
    /// The check for `checker` when the map's `model` is its robot unlocked with
    /// at least three joints, the first three revolute; the joint values the full
    /// check gets may differ from the IK's angles by `angle_slack` (rad) each
    /// (clamping onto the limits) besides rounding. `None` when no scene is
    /// checked or no link of frames 2 and 3 is checked against an obstacle.
    pub fn new(checker: &Checker, model: &Model, angle_slack: Real) -> Option<ArmCheck> {
        let g = checker.geometry();
        let same = model.locks().is_empty() && g.model().dof() == model.dof() && model.dof() >= 3;
        if !same || !checker.mode().checks_scene() {
            return None;
        }
        // The full check places the geometry's own model: its joints must be the
        // map's (the IK's angles are `q + offset` with the map's offsets).
        let joints = &g.model().joints()[..3];
        let matches = joints.iter().zip(model.joints()).all(|(a, b)| {
            matches!(a.kind, JointKind::Revolute) && matches!(b.kind, JointKind::Revolute) && a.offset == b.offset
        });
        if !matches {
            return None;
        }
        let mut links = Vec::new();
        let mut reach: Real = 0.0;
        for frame in [2, 3] {
            for (li, link) in g.links().iter().enumerate() {
                let obstacles = checker.obstacles_of(li);
                if link.frame() == frame && !obstacles.is_empty() {
                    let (c, r) = link.bound();
                    reach = reach.max(c.norm() + r);
                    links.push((li, frame, obstacles.to_vec()));
                }
            }
        }
        if links.is_empty() {
            return None;
        }
        // A turn by δ of joint j moves a link point by at most δ times its
        // distance from joint j's frame origin: the later origins plus the reach.
        let lever: Real = joints[1..]
            .iter()
            .map(|j| j.origin.translation.vector.norm())
            .sum::<Real>()
            + reach;
        let slack = 3.0 * angle_slack * lever + ROUNDING_SLACK;
        let obstacles = shrunk_obstacles(checker, slack);
        let first = g.model().base() * joints[0].origin;
        Some(ArmCheck {
            segments: Segments::new(checker, &links, &first, &obstacles),
            first,
            origins: [joints[1].origin, joints[2].origin],
            axes: [0, 1, 2].map(|i| joints[i].axis.into_inner()),
            links,
            obstacles,
        })
    }

    /// Whether a link of frames 2 or 3 touches an obstacle (its margin less the
    /// slack) with the first three joints' motion angles `θ_i = q_i + offset_i`
    /// given as `[cos θ_i, sin θ_i]` (unit): then every configuration with those
    /// angles collides.
    pub fn blocks(&self, checker: &Checker, cs: [[Real; 2]; 3]) -> bool {
        let turned = |mut f: Pose, i: usize| {
            let [c, s] = cs[i];
            turn_frame(&mut f, &self.axes[i], s, c);
            f
        };
        let g = checker.geometry().links();
        let two = turned(turned(self.first, 0) * self.origins[0], 1);
        let mut three: Option<Pose> = None;
        for (li, frame, obstacles) in &self.links {
            let f = if *frame == 2 {
                two
            } else {
                *three.get_or_insert_with(|| turned(two * self.origins[1], 2))
            };
            if link_meets(&g[*li], &f, obstacles, &self.obstacles) {
                return true;
            }
        }
        false
    }

    /// [`ArmCheck::blocks`], on the capsules' segment ends where the links are
    /// capsules and the scene boxes and half-spaces (`arm_segments.rs`), with the
    /// per-thread `scratch`; it may leave a contact within 1e-9 m of the shrunk
    /// margins unblocked (a forgone skip).
    #[inline]
    pub fn blocks_with(&self, checker: &Checker, scratch: &mut SegmentScratch, cs: [[Real; 2]; 3]) -> bool {
        match &self.segments {
            Some(s) => s.blocks(scratch, (&self.axes, &self.origins[0], &self.origins[1]), cs),
            None => self.blocks(checker, cs),
        }
    }

    /// Whether [`ArmCheck::blocks_with`] tests segment ends.
    pub fn on_segments(&self) -> bool {
        self.segments.is_some()
    }
}

/// Arm tests an [`ArmGate`] runs before judging their yield.
const GATE_TRIAL: u32 = 16;
/// An [`ArmGate`] keeps testing while at least one test in this many blocks.
const GATE_RATIO: u32 = 4;

/// [`ArmCheck::blocks`] where it pays, for one run of queries (a map's cube):
/// after [`GATE_TRIAL`] tests, only while at least one in [`GATE_RATIO`] blocks.
/// Not testing only forgoes a skip, so the answers do not depend on the gate.
#[derive(Debug, Clone, Copy, Default)]
pub struct ArmGate {
    tally: Tally,
    scratch: SegmentScratch,
}

impl ArmGate {
    /// [`ArmCheck::blocks`], or `false` without testing when the gate is shut.
    #[inline]
    pub fn blocks(&mut self, a: &ArmCheck, checker: &Checker, cs: [[Real; 2]; 3]) -> bool {
        self.tally.open(GATE_TRIAL, GATE_RATIO) && self.tally.record(a.blocks_with(checker, &mut self.scratch, cs))
    }
}

#[cfg(test)]
#[path = "arm_tests.rs"]
mod tests;
