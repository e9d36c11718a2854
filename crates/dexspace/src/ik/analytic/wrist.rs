//! [`AnalyticIk::reachable_where_wrist`]: [`AnalyticIk::reachable_where`] for a
//! map with collision checks that skips whole wrist groups of candidates (those
//! sharing the last two joints, [`crate::collision::WristCheck`]) once they cannot
//! change the answer: a candidate has already been offered to the check and the
//! group is known blocked or outside the limits.

use super::AnalyticIk;
use super::chain::{self, Emit};
use crate::collision::{ArmCheck, Checker, WristCheck};
use crate::math::{Pose, Real};
use std::ops::ControlFlow;

/// What [`AnalyticIk::reachable_where_wrist`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WristReach {
    /// A candidate within the limits that the predicate accepts.
    pub hit: bool,
    /// Some candidate met the tolerances within the limits (was offered to the predicate).
    pub offered: bool,
}

impl AnalyticIk<'_> {
    /// The wrist check for `checker` with this solver's tolerances, when its
    /// candidates carry the model's last two joints in order (not a chain read
    /// from the tool, not the axis task's virtual roll).
    pub fn wrist_check(&self, checker: &Checker) -> Option<WristCheck> {
        if self.classification.reversed || self.axis_task {
            return None;
        }
        WristCheck::new(checker, self.model, self.position_tolerance, self.orientation_tolerance)
    }

    /// The per-branch arm check for `checker` ([`AnalyticIk::reachable_where_checked`]):
    /// for the three-parallel solver (the only one that asks) when its angles are
    /// the model's joints in order. The full check gets joint values clamped by up
    /// to [`super::LIMIT_SLACK`] onto the limits.
    pub fn arm_check(&self, checker: &Checker) -> Option<ArmCheck> {
        let parallel = matches!(self.solver, super::Solver::ThreeParallel(_));
        if !parallel || self.classification.reversed || self.axis_task {
            return None;
        }
        ArmCheck::new(checker, self.model, super::LIMIT_SLACK)
    }

    /// [`AnalyticIk::reachable_where`], also telling whether any candidate was
    /// offered to `accept`. `wrist_blocked(last)` promises that `accept` rejects
    /// every candidate meeting the tolerances whose last two joint values are
    /// `last` (in the limits, as `accept` gets them); once a candidate has been
    /// offered, such groups are skipped, as are groups outside the limits. Both
    /// answers are those of [`AnalyticIk::reachable_where`] and its offers.
    pub fn reachable_where_wrist(
        &self,
        target: &Pose,
        wrist_blocked: impl FnMut([Real; 2]) -> bool,
        accept: impl FnMut(&[Real; 6]) -> bool,
    ) -> WristReach {
        self.reachable_where_checked(target, Some(wrist_blocked), |_| false, accept)
    }

    /// [`AnalyticIk::reachable_where_wrist`] that also skips single candidates:
    /// `arm_blocked(cs)` promises that `accept` rejects every configuration whose
    /// first three joints' motion angles `θ_i = q_i + offset_i` have
    /// `[cos θ_i, sin θ_i] = cs[i]` ([`crate::collision::ArmCheck::blocks`]). A
    /// candidate it blocks is skipped once one has been offered, or when it would
    /// be offered itself (exact, every joint's limits spanning a turn), which then
    /// counts as its offer; without `wrist_blocked` no wrist group is skipped (nor
    /// its angles formed early). Both answers are those of [`AnalyticIk::reachable_where`].
    pub fn reachable_where_checked(
        &self,
        target: &Pose,
        wrist_blocked: Option<impl FnMut([Real; 2]) -> bool>,
        arm_blocked: impl FnMut([[Real; 2]; 3]) -> bool,
        accept: impl FnMut(&[Real; 6]) -> bool,
    ) -> WristReach {
        let mut reach = ReachWrist {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            wrist_blocked,
            arm_blocked,
            accept,
            offered: false,
            in_order: !self.classification.reversed && !self.axis_task,
            every_turn: self.full_turn.iter().all(|&f| f),
        };
        let hit = self.enumerate(target, &mut reach).is_break();
        WristReach {
            hit,
            offered: reach.offered,
        }
    }

    /// The value `within_limits` gives joint `i` for `v` (`None`: no copy within).
    #[inline]
    fn joint_within(&self, i: usize, v: Real) -> Option<Real> {
        let first = self.first_in_turn(i, v);
        (first <= self.upper_slack[i]).then(|| self.clamp(i, first))
    }
}

/// The receiver of [`AnalyticIk::reachable_where_wrist`].
struct ReachWrist<'a, 'm, W, A, F> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    wrist_blocked: Option<W>,
    arm_blocked: A,
    accept: F,
    offered: bool,
    /// The solver's angles are the model's joints in order.
    in_order: bool,
    /// Every joint's limits span a turn: every exact candidate is within them.
    every_turn: bool,
}

impl<W, A, F> Emit for ReachWrist<'_, '_, W, A, F>
where
    W: FnMut([Real; 2]) -> bool,
    A: FnMut([[Real; 2]; 3]) -> bool,
    F: FnMut(&[Real; 6]) -> bool,
{
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = self.ik.joint_values(theta);
        if !exact && !self.ik.meets(&self.ik.error(self.target, &q)) {
            return ControlFlow::Continue(());
        }
        let Some(q) = self.ik.within_limits(&q) else {
            return ControlFlow::Continue(());
        };
        self.offered = true;
        if (self.accept)(&q) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        chain::emit_unless_hopeless(self, theta, exact, hopeless)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }

    #[inline]
    fn skip_arm(&mut self, arm: impl FnOnce() -> [[Real; 2]; 3], exact: bool) -> bool {
        // Unless one was offered, only a candidate that `emit` would offer (exact,
        // so no FK check; within the limits whatever its values) may be skipped.
        if !self.in_order || !(self.offered || (exact && self.every_turn)) {
            return false;
        }
        if (self.arm_blocked)(arm()) {
            self.offered = true;
            return true;
        }
        false
    }

    #[inline]
    fn skip_wrist(&mut self, wrist: impl FnOnce() -> [Real; 3]) -> bool {
        if !self.offered || !self.in_order {
            return false;
        }
        let Some(wrist_blocked) = self.wrist_blocked.as_mut() else {
            return false;
        };
        // `joint_values` and `within_limits` of the group's candidates, joints 5, 6.
        let [a5, a6, _] = wrist();
        let ik = self.ik;
        match (
            ik.joint_within(4, a5 - ik.offset[4]),
            ik.joint_within(5, a6 - ik.offset[5]),
        ) {
            (Some(q5), Some(q6)) => wrist_blocked([q5, q6]),
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::test_fixtures::{scene as fixture_scene, ur5};
    use crate::collision::{CollisionMode, Scratch};
    use crate::ik::test_poses::{random_q, shifted_pose};
    use crate::kinematics::tool_pose;
    use crate::math::Vector3;
    use crate::model::Model;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn checker(scene: &str) -> (Model, Checker) {
        let (model, g) = ur5();
        let c = Checker::new(&model, Some(g), None, fixture_scene(scene), CollisionMode::All)
            .unwrap()
            .unwrap();
        (model, c)
    }

    /// The plain search's answer at `target`, and whether it offered a candidate.
    fn plain(ik: &AnalyticIk, c: &Checker, model: &Model, s: &mut Scratch, target: &Pose) -> WristReach {
        let mut offered = false;
        let hit = ik.reachable_where(target, |q| {
            offered = true;
            c.is_free(s, model, q)
        });
        WristReach { hit, offered }
    }

    /// What an agreement run counted: candidates skipped, targets reached and
    /// targets where every candidate offered was blocked.
    #[derive(Debug, Default)]
    struct Tally {
        skipped: usize,
        hits: usize,
        blocked: usize,
    }

    /// On `count` targets (`target_of` the query number, the FK pose of a random
    /// configuration and the generator, seeded `seed`), the skipping search
    /// (`skipping` of the target, its scratch and the skip counter) finds what the
    /// plain one finds and offers a candidate exactly when it does.
    fn agreement(
        (model, c, ik): (&Model, &Checker, &AnalyticIk),
        (seed, count): (u64, usize),
        mut target_of: impl FnMut(usize, Pose, &mut Xoshiro256PlusPlus) -> Pose,
        mut skipping: impl FnMut(&Pose, &mut Scratch, &mut usize) -> WristReach,
    ) -> Tally {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut s_old, mut s_new) = (c.scratch(), c.scratch());
        let mut tally = Tally::default();
        for k in 0..count {
            let q = random_q(model, &mut rng);
            let target = target_of(k, tool_pose(model, &q), &mut rng);
            let want = plain(ik, c, model, &mut s_old, &target);
            let r = skipping(&target, &mut s_new, &mut tally.skipped);
            assert_eq!(r, want, "target {target:?}");
            tally.hits += usize::from(want.hit);
            tally.blocked += usize::from(want.offered && !want.hit);
        }
        tally
    }

    /// On FK poses and shifted poses, the skipping search finds what the plain
    /// one finds and offers a candidate exactly when it does; groups are skipped.
    fn agrees_with_reachable_where(scene: &str) {
        let (model, c) = checker(scene);
        let ik = AnalyticIk::new(&model).unwrap();
        let w = ik.wrist_check(&c).expect("a wrist check");
        let t = agreement(
            (&model, &c, &ik),
            (2424, 3000),
            |k, fk, rng| if k % 2 == 0 { fk } else { shifted_pose(&fk, 0.2, rng) },
            |target, s, skipped| {
                ik.reachable_where_wrist(
                    target,
                    |last| {
                        let b = w.blocks(&c, target, last);
                        *skipped += usize::from(b);
                        b
                    },
                    |q| c.is_free(s, &model, q),
                )
            },
        );
        assert!(t.skipped >= 50 && t.hits >= 300 && t.blocked >= 100, "{t:?}");
    }

    /// With the arm test (and the wrist test where the scene has a floor), the
    /// skipping search finds what the plain one finds and offers a candidate
    /// exactly when it does, on FK poses, shifted poses and poses of the cell's
    /// workspace; many candidates are skipped.
    fn arm_agrees_with_reachable_where(scene: &str, segments: bool) {
        let (model, c) = checker(scene);
        let ik = AnalyticIk::new(&model).unwrap();
        let arm = ik.arm_check(&c).expect("an arm check");
        let mut arm_scratch = crate::collision::SegmentScratch::default();
        let wrist = ik.wrist_check(&c);
        let target_of = |k: usize, fk: Pose, rng: &mut Xoshiro256PlusPlus| match k % 3 {
            0 => fk,
            1 => shifted_pose(&fk, 0.2, rng),
            _ => {
                // A tool over the table, near the box, at the pose's attitude.
                let mut t = fk;
                t.translation.vector = Vector3::new(
                    rng.random_range(-0.2..0.8),
                    rng.random_range(-0.5..0.6),
                    rng.random_range(0.0..0.6),
                );
                t
            }
        };
        let t = agreement((&model, &c, &ik), (2426, 4000), target_of, |target, s, skipped| {
            ik.reachable_where_checked(
                target,
                wrist.as_ref().map(|w| |last| w.blocks(&c, target, last)),
                |cs| {
                    let b = if segments {
                        arm.blocks_with(&c, &mut arm_scratch, cs)
                    } else {
                        arm.blocks(&c, cs)
                    };
                    *skipped += usize::from(b);
                    b
                },
                |q| c.is_free(s, &model, q),
            )
        });
        assert!(t.skipped >= 1000 && t.hits >= 300 && t.blocked >= 300, "{t:?}");
    }

    #[test]
    fn skipping_blocked_arm_candidates_keeps_every_answer_and_offer() {
        let cell = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/cell-scene.toml");
        let cell = std::fs::read_to_string(cell).unwrap();
        let floor = "[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n";
        for segments in [false, true] {
            arm_agrees_with_reachable_where(&cell, segments);
            arm_agrees_with_reachable_where(floor, segments);
        }
    }

    #[test]
    fn skipping_blocked_wrist_groups_keeps_every_answer_and_offer() {
        agrees_with_reachable_where("[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n");
        // The cell with a floor under its table.
        let cell = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/cell-scene.toml");
        let cell = std::fs::read_to_string(cell).unwrap();
        agrees_with_reachable_where(&format!(
            "{cell}\n[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.05]\n"
        ));
    }
}
