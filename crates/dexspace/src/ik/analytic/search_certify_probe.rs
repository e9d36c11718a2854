//! The certificate's cells seen from outside, for the tests (test-only): a cell's
//! bounds ([`Probe`]) and the residual from its definition.

use super::{Cell, Certificate};
use crate::ik::analytic::chain::Pruning;
use crate::kinematics::sincos::sin_cos;
use crate::math::{Real, Vector3};

/// A cell's test seen from outside, for the tests: the branches' `F` at the
/// centre, the first- and second-order bounds of `|F - F(centre)|`, and the
/// region they cover: polar angles (rad) from `Ŵ` within `dtheta` of
/// `(cos, sin)`, `φ` in the frame `e` normal to `Ŵ`, the target within
/// `eps_w` (m) and `eps_z` (rad).
pub(in crate::ik::analytic) struct Probe {
    pub f: [Real; 4],
    pub first: [Real; 4],
    pub second: [Real; 4],
    pub axis: Vector3<Real>,
    pub e: [Vector3<Real>; 2],
    pub polar: (Real, Real),
    pub dtheta: Real,
    pub eps: (Real, Real),
}

impl Certificate {
    /// The [`Probe`] of the cell of centre `phi` and half width `half` (rad), or
    /// `None` where there is no band or the cell is split.
    pub(in crate::ik::analytic) fn probe(
        &self,
        (w, z): (&Vector3<Real>, &Vector3<Real>),
        tol: &Pruning,
        phi: Real,
        half: Real,
    ) -> Option<Probe> {
        let band = self.band(w, z, tol).ok()?;
        let c = self.centre(
            &band,
            &Cell {
                half,
                depth: 0,
                sc: sin_cos(phi),
            },
        )?;
        Some(Probe {
            f: c.f,
            first: c.first,
            second: self.second_order(&band, half, &c),
            axis: band.axis,
            e: band.e,
            polar: (band.c, band.s),
            dtheta: band.dtheta,
            eps: (band.eps_w, band.eps_z),
        })
    }

    /// Branch `(σ2, σ6)`'s `F` (m², module doc) at axis `n` for the 5–6 point `w`
    /// (relative to `p01`) and axis 6 `z`, from the definition.
    pub(in crate::ik::analytic) fn f_at(
        &self,
        w: &Vector3<Real>,
        z: &Vector3<Real>,
        n: &Vector3<Real>,
        (s2, s6): (Real, Real),
    ) -> Real {
        let m = self.h1.cross(n).normalize() * s2;
        let v = n.cross(z).normalize() * s6;
        let g = w - self.h1 * self.lambda - m * self.mu - n * self.kappa - v * self.alpha - n.cross(&v) * self.beta;
        g.norm_squared() - self.p34_sq
    }
}
