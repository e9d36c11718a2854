//! Many positions under one set of target rotations (a map's cubes under its
//! attitudes): [`AnalyticIk::reachable_each`] decides every attitude at one
//! position with the work that depends on a rotation alone (its matrix in the
//! solved chain's frame, the three-parallel closed form's wrist terms) done once
//! per attitude ([`AnalyticIk::prepare_attitudes`]) and the work that depends on
//! the position alone (the pruning bounds) once per position. The operations are
//! those of [`AnalyticIk::reachable`], so every answer is the same.

use super::first::{Any, FirstSolution};
use super::parallel::RotationTerms;
use super::{AnalyticIk, Solver};
use crate::math::{Matrix3, Pose, Real, Rotation3, Translation3, Vector3};
use std::ops::ControlFlow;

/// Target rotations prepared for [`AnalyticIk::reachable_each`] by the solver
/// that prepared them ([`AnalyticIk::prepare_attitudes`]).
#[derive(Debug, Clone)]
pub struct PreparedAttitudes {
    rotations: Vec<Rotation3<Real>>,
    /// Each rotation in the solved chain's frame (its transpose when the chain
    /// is read from the tool).
    solved: Vec<Matrix3<Real>>,
    /// The three-parallel closed form's terms of each rotation (empty for the
    /// other solvers).
    parallel: Vec<RotationTerms>,
}

impl PreparedAttitudes {
    /// Number of rotations.
    pub fn len(&self) -> usize {
        self.rotations.len()
    }

    /// No rotation.
    pub fn is_empty(&self) -> bool {
        self.rotations.is_empty()
    }
}

impl AnalyticIk<'_> {
    /// `rotations` (world from tool) prepared for [`AnalyticIk::reachable_each`].
    pub fn prepare_attitudes(&self, rotations: &[Rotation3<Real>]) -> PreparedAttitudes {
        let reversed = self.classification.reversed;
        // As `Pose::inverse` turns the rotation: its matrix transposed.
        let solved: Vec<Matrix3<Real>> = rotations
            .iter()
            .map(|r| if reversed { r.matrix().transpose() } else { *r.matrix() })
            .collect();
        let parallel = match &self.solver {
            Solver::ThreeParallel(s) => solved.iter().map(|r| s.rotation_terms(r)).collect(),
            _ => Vec::new(),
        };
        PreparedAttitudes {
            rotations: rotations.to_vec(),
            solved,
            parallel,
        }
    }

    /// Calls `reached(a)` for every attitude `a` of `attitudes` (prepared by this
    /// solver) for which the pose `(attitudes[a], position)` (world from tool,
    /// position in m) has a solution within the limits, in attitude order: the
    /// answers of [`AnalyticIk::reachable`].
    pub fn reachable_each(
        &self,
        attitudes: &PreparedAttitudes,
        position: &Vector3<Real>,
        mut reached: impl FnMut(usize),
    ) {
        let reversed = self.classification.reversed;
        // The bounds depend on the target's position alone.
        let pruning = self.pruning(
            &Pose::from_parts(Translation3::from(*position), Rotation3::identity()),
            true,
        );
        let all_full_turn = self.full_turn.iter().all(|&f| f);
        // As `Pose::inverse` moves the position: negated, then turned.
        let negated = -position;
        for (a, rotation) in attitudes.rotations.iter().enumerate() {
            let target = Pose::from_parts(Translation3::from(*position), *rotation);
            let mut reach = FirstSolution::with_pruning(self, &target, (pruning, all_full_turn), Any);
            let r = &attitudes.solved[a];
            let p = if reversed { r * negated } else { *position };
            let flow = match &self.solver {
                Solver::ThreeParallel(s) if all_full_turn => {
                    match s.reaches_exactly(&attitudes.parallel[a], &p, pruning) {
                        Some(true) => ControlFlow::Break(()),
                        Some(false) => ControlFlow::Continue(()),
                        None => s.solve_with(&attitudes.parallel[a], &p, &mut reach),
                    }
                }
                Solver::ThreeParallel(s) => s.solve_with(&attitudes.parallel[a], &p, &mut reach),
                Solver::Spherical(s) => s.solve(r, &p, &mut reach),
                Solver::Search(s) => s.solve(r, &p, &mut reach),
            };
            if flow.is_break() {
                reached(a);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::AttitudeSet;
    use crate::fault::lock_one;
    use crate::model::Model;

    /// Every answer of `reachable_each` is `reachable`'s, on each of the three
    /// solvers (the paper arm with joint 6 locked: three parallel, read from the
    /// tool; with joint 4 locked: the 1-D search; the UR5; the Panda with joint 7
    /// locked: a spherical wrist), at positions from inside the reach to beyond it.
    #[test]
    fn reachable_each_answers_as_reachable() {
        let arm = Model::load("paper-7r").unwrap();
        let panda = Model::load("panda").unwrap();
        // With their reach (m): the paper arm's links sum to about 12 m, the
        // UR5's and the Panda's to about 1.
        let models = [
            (lock_one(&arm, 5, 149f64.to_radians()).unwrap(), 12.0),
            (lock_one(&arm, 3, 40f64.to_radians()).unwrap(), 12.0),
            (Model::load("ur5").unwrap(), 1.0),
            (lock_one(&panda, 6, 0.3).unwrap(), 1.0),
        ];
        let mut structures = Vec::new();
        let rotations = AttitudeSet::euler_grid(90.0).unwrap().rotations().to_vec();
        for (model, scale) in &models {
            let ik = AnalyticIk::new(model).unwrap();
            structures.push(std::mem::discriminant(&ik.classification().structure));
            let prepared = ik.prepare_attitudes(&rotations);
            assert_eq!(prepared.len(), rotations.len());
            let (mut hits, mut total) = (0, 0);
            for step in 0..40 {
                let s = step as Real / 40.0;
                let position = Vector3::new(1.1 * scale * s, 0.3 * scale * (1.0 - s), 0.2 * scale * s - 0.1);
                let mut each = vec![false; rotations.len()];
                ik.reachable_each(&prepared, &position, |a| each[a] = true);
                for (a, r) in rotations.iter().enumerate() {
                    let one = ik.reachable(&Pose::from_parts(Translation3::from(position), *r));
                    assert_eq!(each[a], one, "{} at {position:?}, attitude {a}", ik.describe());
                    hits += usize::from(one);
                    total += 1;
                }
            }
            assert!(hits > 0 && hits < total, "{}: {hits} of {total} reached", ik.describe());
        }
        structures.sort_by_key(|d| format!("{d:?}"));
        structures.dedup();
        assert_eq!(structures.len(), 3, "every solver once at least");
    }

    /// The three-parallel reach test (the paper arm with joint 6 locked, every
    /// limit a full turn: [`super::super::parallel::ThreeParallel::reaches_exactly`]
    /// and its fallback) against FK and the triangle inequality: the FK pose of a
    /// random configuration is reached, also with the elbow (joint 4, between the
    /// two 5 m booms) straight, where the elbow's subproblem is at its boundary
    /// and rounding may leave it inexact; a position beyond the summed lengths of
    /// the joint offsets and the tool from the base is reached under no attitude.
    #[test]
    fn reachable_each_reaches_fk_poses_and_nothing_beyond_the_links() {
        use crate::ik::test_poses::random_q;
        use rand::SeedableRng;
        let arm = Model::load("paper-7r").unwrap();
        let locked = lock_one(&arm, 5, 149f64.to_radians()).unwrap();
        let ik = AnalyticIk::new(&locked).unwrap();
        let Solver::ThreeParallel(solver) = &ik.solver else {
            panic!("{}: not the three-parallel closed form", ik.describe());
        };
        let links: Real = locked
            .joints()
            .iter()
            .map(|j| j.origin.translation.vector.norm())
            .sum::<Real>()
            + locked.tool().translation.vector.norm();
        let base = locked.base().translation.vector;
        let all = AttitudeSet::euler_grid(90.0).unwrap().rotations().to_vec();
        let every = ik.prepare_attitudes(&all);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(25);
        let mut fallbacks = 0;
        for n in 0..400 {
            let mut q = random_q(&locked, &mut rng);
            if n % 2 == 0 {
                q[3] = 0.0;
            }
            let pose = crate::kinematics::tool_pose(&locked, &q);
            let position = pose.translation.vector;
            let prepared = ik.prepare_attitudes(&[pose.rotation]);
            let mut hit = false;
            ik.reachable_each(&prepared, &position, |_| hit = true);
            assert!(hit, "the FK pose of {q:?} is not reached");
            // The position in the solved chain's frame, as `reachable_each` turns it.
            let p = prepared.solved[0] * -position;
            fallbacks += usize::from(
                solver
                    .reaches_exactly(&prepared.parallel[0], &p, ik.pruning(&pose, true))
                    .is_none(),
            );
            let far = base + (position - base).normalize() * (links + 0.5);
            ik.reachable_each(&every, &far, |a| {
                panic!("{far:?} beyond {links} m reached at attitude {a}")
            });
        }
        assert!(fallbacks > 0, "no straight elbow left to the FK check");
    }
}
