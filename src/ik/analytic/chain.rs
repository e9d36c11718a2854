//! The chain in the form the decompositions solve (IK-Geo's `H`, `P`): unit axes
//! `h_i` and link vectors `p_{i-1,i}` at the zero motion (world frame), so that
//!
//! `R_0T = R1 ⋯ R6 · R_6T`, `p_0T = p01 + R1 p12 + R1R2 p23 + ⋯ + R1⋯R6 p6T`,
//! with `R_i = R(h_i, θ_i)`.

use super::classify::ChainGeometry;
use crate::math::{Matrix3, Real, Vector3};
use std::ops::ControlFlow;

/// Axes and link vectors of one (possibly reversed) 6R chain.
#[derive(Debug, Clone)]
pub(super) struct Kin {
    /// `h_1 … h_6`.
    pub h: [Vector3<Real>; 6],
    /// `p01, p12, …, p56, p6T`.
    pub p: [Vector3<Real>; 7],
    /// `R_6T`: the tool rotation at the zero motion.
    pub r6t: Matrix3<Real>,
}

impl Kin {
    /// From a geometry whose axis points were already moved to where the
    /// decomposition wants them (intersection points).
    pub fn new(g: &ChainGeometry, point: &[Vector3<Real>; 6]) -> Kin {
        let mut p = [Vector3::zeros(); 7];
        p[0] = point[0];
        for i in 1..6 {
            p[i] = point[i] - point[i - 1];
        }
        p[6] = g.tool.translation.vector - point[5];
        Kin {
            h: g.axis,
            p,
            r6t: *g.tool.rotation.matrix(),
        }
    }
}

/// Receives each candidate: the six angles θ (rad, in `(-π, π]`) along the
/// solved chain and whether every subproblem on its branch was exact.
pub(super) trait Emit {
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()>;
}

impl<F: FnMut(&[Real; 6], bool) -> ControlFlow<()>> Emit for F {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        self(theta, exact)
    }
}

/// `x` wrapped into `(-π, π]` by whole turns (cheap for `|x|` of a few turns).
#[inline]
pub(super) fn wrap_pi(x: Real) -> Real {
    use std::f64::consts::{PI, TAU};
    let mut a = x;
    while a > PI {
        a -= TAU;
    }
    while a <= -PI {
        a += TAU;
    }
    a
}
