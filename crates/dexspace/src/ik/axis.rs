//! The axis task's error and Jacobian rows (see [`super::TaskMask::Axis`]): the
//! tool z axis `z` must point along a direction `d`, the roll about it is free.
//! Both live in the plane orthogonal to `z`, spanned by the basis `(u, v)` of
//! [`orthogonal_basis`], so rotation about `z` changes neither.

use crate::kinematics::Jacobian;
use crate::math::{Pose, Real, Vector3};

/// An orthonormal basis `(u, v)` of the plane orthogonal to the unit vector `z`:
/// `u` from the world axis least aligned with `z`, `v = z × u`.
#[inline]
pub(crate) fn orthogonal_basis(z: &Vector3<Real>) -> (Vector3<Real>, Vector3<Real>) {
    let helper = if z.x.abs() <= z.y.abs() && z.x.abs() <= z.z.abs() {
        Vector3::x()
    } else if z.y.abs() <= z.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let u = (helper - z * helper.dot(z)).normalize();
    (u, z.cross(&u))
}

/// Fills `out` with `j` whose orientation rows are replaced by `uᵀ J_ω` and
/// `vᵀ J_ω` (rows 3 and 4; row 5 zero), `(u, v)` the basis of [`orthogonal_basis`]
/// at the tool z axis of `tool`, as the solver's residual uses for [`super::TaskMask::Axis`].
#[inline]
pub(crate) fn project_axis_rows(j: &Jacobian, tool: &Pose, out: &mut Jacobian) {
    let z = tool.rotation.matrix().column(2).into_owned();
    let (u, v) = orthogonal_basis(&z);
    for k in 0..j.ncols() {
        let col = j.column(k);
        let w = Vector3::new(col[3], col[4], col[5]);
        let mut dst = out.column_mut(k);
        dst[0] = col[0];
        dst[1] = col[1];
        dst[2] = col[2];
        dst[3] = u.dot(&w);
        dst[4] = v.dot(&w);
        dst[5] = 0.0;
    }
}

/// The axis task's orientation error: the rotation vector `θ·(z × d)/|z × d|`
/// that turns the tool z axis `z` onto `d`, in the basis `(u, v)` of
/// [`orthogonal_basis`] at `z`, and its angle θ. At θ = π (no unique axis) it
/// takes `u`.
#[inline]
pub(crate) fn axis_error(d: &Vector3<Real>, z: &Vector3<Real>) -> (Real, Real, Real) {
    let c = z.cross(d);
    let s = c.norm();
    let theta = s.atan2(z.dot(d));
    let (u, v) = orthogonal_basis(z);
    if s == 0.0 {
        return if theta > 0.0 {
            (theta, 0.0, theta)
        } else {
            (0.0, 0.0, 0.0)
        };
    }
    let k = theta / s;
    (k * c.dot(&u), k * c.dot(&v), theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Data, forward_kinematics_with_jacobian, tool_pose};
    use crate::math::{Rotation3, axis_angle};
    use crate::model::builtin;

    fn unit(x: Real, y: Real, z: Real) -> Vector3<Real> {
        Vector3::new(x, y, z).normalize()
    }

    #[test]
    fn the_error_vector_rotates_the_tool_axis_onto_the_direction() {
        let pairs = [
            (unit(0.0, 0.0, 1.0), unit(1.0, 0.0, 0.0)),
            (unit(0.3, -0.2, 0.9), unit(-0.5, 0.7, 0.1)),
            (unit(1.0, 2.0, 3.0), unit(-1.0, -2.0, -2.9)),
            (unit(0.1, 0.9, -0.4), unit(0.1, 0.9, -0.4 + 1e-9)),
        ];
        for (z, d) in pairs {
            let (eu, ev, theta) = axis_error(&d, &z);
            let (u, v) = orthogonal_basis(&z);
            // The basis: orthonormal and orthogonal to z.
            assert!(u.dot(&z).abs() < 1e-15 && v.dot(&z).abs() < 1e-15 && u.dot(&v).abs() < 1e-15);
            assert!((u.norm() - 1.0).abs() < 1e-15 && (v.norm() - 1.0).abs() < 1e-15);
            // Independent: the angle from the dot product, the turn by Rodrigues' formula.
            assert!((theta - z.dot(&d).clamp(-1.0, 1.0).acos()).abs() < 1e-7);
            let w = eu * u + ev * v;
            assert!((w.norm() - theta).abs() < 1e-12);
            let turned = Rotation3::new(w) * z;
            assert!((turned - d).norm() < 1e-12, "{z} -> {d}: {turned}");
        }
        // Antipodal: the angle is π, the error picks a rotation axis orthogonal to z.
        let z = unit(0.2, 0.3, 0.9);
        let (eu, ev, theta) = axis_error(&(-z), &z);
        assert!((theta - std::f64::consts::PI).abs() < 1e-15 && (eu - theta).abs() < 1e-15 && ev == 0.0);
        assert!((axis_angle(&z, &(-z)) - std::f64::consts::PI).abs() < 1e-15);
    }

    /// The projected rows against finite differences of the FK: joint velocity
    /// `e_k` moves the tool z axis by `ż = ω × z`, and `ω⊥ = z × ż`.
    #[test]
    fn projected_rows_match_finite_differences_of_the_tool_axis() {
        let model = builtin::ur5();
        let q = [0.3, -1.1, 1.4, -0.7, 0.9, 0.2];
        let mut data = Data::new(&model);
        let tool = forward_kinematics_with_jacobian(&model, &mut data, &q);
        let mut out = Jacobian::zeros(6);
        project_axis_rows(&data.jacobian, &tool, &mut out);
        let z = tool.rotation.matrix().column(2).into_owned();
        let (u, v) = orthogonal_basis(&z);
        let h = 1e-6;
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (tool_pose(&model, &qp), tool_pose(&model, &qm));
            let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let dz = (tp.rotation.matrix().column(2) - tm.rotation.matrix().column(2)) / (2.0 * h);
            let w = z.cross(&dz);
            let col = out.column(k);
            assert!(
                (Vector3::new(col[0], col[1], col[2]) - dp).norm() < 1e-7,
                "joint {k} position rows"
            );
            assert!(
                (col[3] - u.dot(&w)).abs() < 1e-7 && (col[4] - v.dot(&w)).abs() < 1e-7,
                "joint {k}"
            );
            assert_eq!(col[5], 0.0);
        }
    }
}
