//! The chain as a product of exponentials at the zero configuration (`q = 0`, joint
//! offsets applied), the form solvers built on Paden–Kahan subproblems take (EAIK's
//! `H`, `P`; IK-Geo): for revolute joints
//! `R(q) = exp(ĥ₁q₁)⋯exp(ĥₙqₙ) R₀` and
//! `p(q) = P₀ + exp(ĥ₁q₁)(P₁ + exp(ĥ₂q₂)(P₂ + ⋯ + exp(ĥₙqₙ)Pₙ))`,
//! every vector in the world frame (the robot's base frame after `[base]`), lengths in m.

use super::{Data, forward_kinematics};
use crate::math::{Real, Rotation3, Vector3};
use crate::model::{JointKind, Model};

/// A chain's product-of-exponentials form (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProductOfExponentials {
    /// Unit joint axes `hᵢ` at the zero configuration, one per free joint.
    pub h: Vec<[Real; 3]>,
    /// `P₀` (world origin to joint 1's axis point), `Pᵢ` (joint i's point to joint
    /// i+1's) and `Pₙ` (the last joint's point to the tool point): n + 1 vectors (m).
    pub p: Vec<[Real; 3]>,
    /// The tool's rotation at the zero configuration, `R₀` (rows).
    pub tool_rotation: [[Real; 3]; 3],
    /// Each joint's kind (a prismatic joint translates along `hᵢ`).
    pub kinds: Vec<JointKind>,
}

/// The product-of-exponentials form of `model`'s free joints.
pub fn product_of_exponentials(model: &Model) -> ProductOfExponentials {
    let mut data = Data::new(model);
    let zero = vec![0.0; model.dof()];
    let tool = forward_kinematics(model, &mut data, &zero);
    let points: Vec<Vector3<Real>> = data.joint_frames.iter().map(|f| f.translation.vector).collect();
    let h = model
        .joints()
        .iter()
        .zip(&data.joint_frames)
        .map(|(j, f)| (f.rotation * j.axis.into_inner()).into())
        .collect();
    let mut p = Vec::with_capacity(points.len() + 1);
    let mut last = Vector3::zeros();
    for point in points.iter().chain(std::iter::once(&tool.translation.vector)) {
        p.push((point - last).into());
        last = *point;
    }
    let r: &Rotation3<Real> = &tool.rotation;
    let m = r.matrix();
    ProductOfExponentials {
        h,
        p,
        tool_rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
        kinds: model.joints().iter().map(|j| j.kind).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tool_pose_reference;
    use crate::math::{Matrix3, rodrigues};
    use crate::model::builtin::{panda, paper_7r, ur5};
    use rand::{Rng, SeedableRng};

    /// The pose by the product of exponentials, written out from the module's formula.
    fn poe_pose(e: &ProductOfExponentials, q: &[Real]) -> (Matrix3<Real>, Vector3<Real>) {
        let mut r = Matrix3::identity();
        let mut p = Vector3::from(e.p[0]);
        for (i, qi) in q.iter().enumerate() {
            let h = Vector3::from(e.h[i]);
            match e.kinds[i] {
                JointKind::Revolute => r *= rodrigues(&h, qi.sin(), qi.cos()),
                JointKind::Prismatic => p += r * h * *qi,
            }
            p += r * Vector3::from(e.p[i + 1]);
        }
        (r * Matrix3::from_fn(|i, j| e.tool_rotation[i][j]), p)
    }

    #[test]
    fn the_product_of_exponentials_is_the_chain_s_forward_kinematics() {
        // DH (modified), DH (standard) and a URDF-style chain.
        for model in [paper_7r(), ur5(), panda()] {
            let e = product_of_exponentials(&model);
            let n = model.dof();
            assert_eq!((e.h.len(), e.p.len()), (n, n + 1));
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
            for _ in 0..50 {
                let q: Vec<Real> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
                let (r, p) = poe_pose(&e, &q);
                let want = tool_pose_reference(&model, &q);
                let dp = (p - want.translation.vector).norm();
                assert!(dp < 1e-12, "{}: {p} vs {}", model.name(), want.translation.vector);
                assert!((r - want.rotation.matrix()).norm() < 1e-12, "{}", model.name());
            }
        }
    }
}
