//! How many of a chain's free joints really count: a lock can make two remaining
//! axes collinear (the paper arm's joints 5 and 7 when joint 6 locks at 0°), and the
//! two then move the tool as one joint.
//!
//! Two checks, one structural and one general:
//! - **parallel groups**: runs of consecutive free joints of one kind whose axes are
//!   parallel. Joint i's motion turns about its own axis, which carries a parallel
//!   next axis onto a parallel one, so the run stays parallel in every
//!   configuration, and its joints move the tool in at most 3 independent ways
//!   (revolute: a turn about the common direction and two translations across it;
//!   axes on one line: the turn alone) or 1 (prismatic). A group whose joints
//!   outnumber its span (the Jacobian rank of its columns, generic over the sampled
//!   configurations) loses joints: the paper arm with joint 6 locked at 0° has
//!   joints 3, 4, 5 and 7 parallel, four joints with a span of 3;
//! - **generic rank** of the task Jacobian: the largest rank over a few seeded random
//!   configurations within the limits (singular values at or below
//!   [`RANK_TOLERANCE`] of the largest count as zero). A task needs its full number of
//!   constraints; with a smaller generic rank the reached set has measure zero.

use super::measures::RANK_TOLERANCE;
use super::{Data, forward_kinematics_with_jacobian};
use crate::math::{Real, Vector3};
use crate::model::Model;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Misalignment (rad) below which two axes count as parallel.
pub const PARALLEL_TOLERANCE: Real = 1e-9;
/// Random configurations the generic rank is taken over.
const RANK_SAMPLES: usize = 8;
/// Seed of those configurations (the answer must not change between runs).
const RANK_SEED: u64 = 0x5eed_0f7a;

/// The effective joints of a chain (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EffectiveJoints {
    /// The parallel groups whose joints outnumber their span (model order, 0-based).
    pub degenerate_groups: Vec<ParallelGroup>,
    /// Generic rank of the 6 pose rows (tool position and attitude).
    pub pose_rank: usize,
    /// Generic rank of the axis task's rows: position, and the tool z axis' motion.
    pub axis_rank: usize,
    /// Generic rank of the 3 position rows.
    pub position_rank: usize,
}

/// A run of consecutive free joints with parallel axes (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParallelGroup {
    /// The joints, in model order (0-based).
    pub joints: Vec<usize>,
    /// How many independent tool motions they give (generic rank of their columns).
    pub span: usize,
}

/// The degenerate parallel groups and generic ranks of `model`'s free chain.
pub fn effective_joints(model: &Model) -> EffectiveJoints {
    let mut ranks = [0usize; 3];
    let mut groups: Vec<ParallelGroup> = parallel_runs(model)
        .into_iter()
        .map(|joints| ParallelGroup { joints, span: 0 })
        .collect();
    if model.dof() > 0 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(RANK_SEED);
        let mut data = Data::new(model);
        for _ in 0..RANK_SAMPLES {
            let q: Vec<Real> = model
                .joints()
                .iter()
                .map(|j| rng.random_range(j.limits.lower..=j.limits.upper))
                .collect();
            let tool = forward_kinematics_with_jacobian(model, &mut data, &q);
            let z = tool.rotation * Vector3::z();
            let j = &data.jacobian;
            let n = model.dof();
            let pose = DMatrix::from_fn(6, n, |r, c| j[(r, c)]);
            // The tool z axis moves as ω × z: rank 2 at most, roll about z is free.
            let axis = DMatrix::from_fn(6, n, |r, c| {
                if r < 3 {
                    j[(r, c)]
                } else {
                    let w = Vector3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
                    w.cross(&z)[r - 3]
                }
            });
            let position = DMatrix::from_fn(3, n, |r, c| j[(r, c)]);
            for g in &mut groups {
                g.span = g.span.max(rank(pose.select_columns(&g.joints)));
            }
            for (k, m) in [pose, axis, position].into_iter().enumerate() {
                ranks[k] = ranks[k].max(rank(m));
            }
        }
    }
    EffectiveJoints {
        degenerate_groups: groups.into_iter().filter(|g| g.span < g.joints.len()).collect(),
        pose_rank: ranks[0],
        axis_rank: ranks[1],
        position_rank: ranks[2],
    }
}

fn rank(m: DMatrix<Real>) -> usize {
    let s = m.singular_values();
    let largest = s.max();
    s.iter().filter(|&&v| v > RANK_TOLERANCE * largest).count()
}

/// Maximal runs (two joints or more) of consecutive free joints of one kind whose
/// axes are parallel, in model order.
fn parallel_runs(model: &Model) -> Vec<Vec<usize>> {
    let joints = model.joints();
    let mut runs: Vec<Vec<usize>> = Vec::new();
    let mut run = vec![0];
    for i in 1..joints.len() {
        let (a, b) = (&joints[i - 1], &joints[i]);
        // Joint b's axis direction in joint a's frame (after a's motion).
        let direction = b.origin.rotation * b.axis.into_inner();
        if a.kind == b.kind && a.axis.into_inner().cross(&direction).norm() <= PARALLEL_TOLERANCE {
            run.push(i);
        } else {
            run = vec![i];
        }
        if run.len() == 2 {
            runs.push(run.clone());
        } else if run.len() > 2 {
            *runs.last_mut().expect("the run was pushed at two") = run.clone();
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::file::parse_toml;

    /// A planar arm in modified DH: joints about z, links `a` (m) along x.
    fn planar(a: &[f64]) -> Model {
        let joints: String = a
            .iter()
            .map(|a| format!("[[joints]]\na = {a}\nalpha = 0.0\nd = 0.0\ntheta = 0.0\n"))
            .collect();
        parse_toml(
            &format!("name = \"p\"\nconvention = \"modified-dh\"\n{joints}[tool]\nxyz = [1, 0, 0]\n"),
            "planar",
        )
        .unwrap()
    }

    #[test]
    fn four_parallel_joints_span_three_motions() {
        let e = effective_joints(&planar(&[0.0, 1.0, 1.0, 1.0]));
        assert_eq!(
            e.degenerate_groups,
            vec![ParallelGroup {
                joints: vec![0, 1, 2, 3],
                span: 3
            }]
        );
        assert_eq!((e.pose_rank, e.position_rank), (3, 2));
    }

    #[test]
    fn three_parallel_joints_are_not_degenerate_but_two_on_one_line_are() {
        assert!(effective_joints(&planar(&[0.0, 1.0, 1.0])).degenerate_groups.is_empty());
        // a = 0: joint 2's axis is joint 1's line.
        let e = effective_joints(&planar(&[0.0, 0.0, 1.0]));
        assert_eq!(
            e.degenerate_groups,
            vec![ParallelGroup {
                joints: vec![0, 1, 2],
                span: 2
            }]
        );
    }
}
