//! [`AnalyticIk::reachable_where_wrist`]: [`AnalyticIk::reachable_where`] for a
//! map with collision checks that skips whole wrist groups of candidates (those
//! sharing the last two joints, [`crate::collision::WristCheck`]) once they cannot
//! change the answer: a candidate has already been offered to the check and the
//! group is known blocked or outside the limits.

use super::AnalyticIk;
use super::chain::{self, Emit};
use crate::collision::{Checker, WristCheck};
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
        let mut reach = ReachWrist {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            wrist_blocked,
            accept,
            offered: false,
            in_order: !self.classification.reversed && !self.axis_task,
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
struct ReachWrist<'a, 'm, W, F> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    wrist_blocked: W,
    accept: F,
    offered: bool,
    /// The solver's θ5 and θ6 are the model's last two joints.
    in_order: bool,
}

impl<W: FnMut([Real; 2]) -> bool, F: FnMut(&[Real; 6]) -> bool> Emit for ReachWrist<'_, '_, W, F> {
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
    fn skip_wrist(&mut self, wrist: impl FnOnce() -> [Real; 3]) -> bool {
        if !self.offered || !self.in_order {
            return false;
        }
        // `joint_values` and `within_limits` of the group's candidates, joints 5, 6.
        let [a5, a6, _] = wrist();
        let ik = self.ik;
        match (
            ik.joint_within(4, a5 - ik.offset[4]),
            ik.joint_within(5, a6 - ik.offset[5]),
        ) {
            (Some(q5), Some(q6)) => (self.wrist_blocked)([q5, q6]),
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{CollisionMode, parse_scene, toml_geometry};
    use crate::ik::test_poses::{random_q, shifted_pose};
    use crate::kinematics::tool_pose;
    use crate::model::Model;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn checker(scene: &str) -> (Model, Checker) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5-collision.toml");
        let model = Model::load(path.to_str().unwrap()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let g = toml_geometry(&text, "ur5-collision.toml", &model).unwrap().unwrap();
        let scene = parse_scene(scene, "scene.toml", std::path::Path::new(".")).unwrap();
        let c = Checker::new(&model, Some(g), None, scene, CollisionMode::All)
            .unwrap()
            .unwrap();
        (model, c)
    }

    /// On FK poses and shifted poses, the skipping search finds what the plain
    /// one finds and offers a candidate exactly when it does; groups are skipped.
    fn agrees_with_reachable_where(scene: &str) {
        let (model, c) = checker(scene);
        let ik = AnalyticIk::new(&model).unwrap();
        let w = ik.wrist_check(&c).expect("a wrist check");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2424);
        let (mut s_old, mut s_new) = (c.scratch(), c.scratch());
        let (mut skipped, mut hits, mut blocked) = (0, 0, 0);
        for k in 0..3000 {
            let q = random_q(&model, &mut rng);
            let fk = tool_pose(&model, &q);
            let target = if k % 2 == 0 {
                fk
            } else {
                shifted_pose(&fk, 0.2, &mut rng)
            };
            let mut offered = false;
            let hit = ik.reachable_where(&target, |q| {
                offered = true;
                c.is_free(&mut s_old, &model, q)
            });
            let r = ik.reachable_where_wrist(
                &target,
                |last| {
                    let b = w.blocks(&c, &target, last);
                    skipped += usize::from(b);
                    b
                },
                |q| c.is_free(&mut s_new, &model, q),
            );
            assert_eq!(r, WristReach { hit, offered }, "target {target:?}");
            hits += usize::from(hit);
            blocked += usize::from(offered && !hit);
        }
        assert!(
            skipped >= 50 && hits >= 300 && blocked >= 100,
            "{skipped} skipped, {hits} hits, {blocked} blocked"
        );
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
