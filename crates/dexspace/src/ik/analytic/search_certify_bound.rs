//! The certificate's second-order bound per cell and the halvings an open
//! cell is refined by (`search_certify`, module doc), in their own file.

use super::{Band, Cell, Centre, Certificate, JUMP_SLACK, MAX_JUMP, SIGNS};
use crate::math::{Real, Vector3};

impl Certificate {
    /// Per branch, the terms of a bound of `|F - F(centre)|` over the cell and
    /// band, second order in the cell's half width `h` (rad, [`Second::bound`]):
    /// along the centre's circle `|F'(centre)| h + ½ max|F''| h²`, then the band
    /// and the target's tolerances to first order from there
    /// ([`Certificate::moved`] with the band's half width alone), and the
    /// rounding margin.
    pub(super) fn second_terms(&self, band: &Band, fr: &Centre) -> Second {
        let (s, t, (s1, s6), f) = (band.s, fr.t, fr.s, &fr.f);
        // Derivatives in φ of the normalised u/|u|: P u' / |u| (P the projection
        // normal to u/|u|), with u = h1 × n and u = n × z.
        let unit_d = |u1: Vector3<Real>, e: &Vector3<Real>, l: Real| (u1 - e * e.dot(&u1)) / l;
        let dm = unit_d(self.h1.cross(&t), &fr.m, fr.l.0);
        let dv = unit_d(t.cross(&band.z), &fr.v, fr.l.1);
        let (a, b, c) = fr.g;
        let da = t * -self.kappa;
        let db = dm * self.mu;
        let dc = dv * self.alpha + (t.cross(&fr.v) + fr.n.cross(&dv)) * self.beta;
        let base = a.dot(&da) + b.dot(&db) + c.dot(&dc);
        let (ab, ac, bc) = (
            a.dot(&db) + b.dot(&da),
            a.dot(&dc) + c.dot(&da),
            b.dot(&dc) + c.dot(&db),
        );
        // Bounds over the cell, with |n'| = |n''| = s: |N'| ≤ |u'|/|u| and
        // |N''| ≤ 2|u''|/|u| + 5|u'|²/|u|² for N = u/|u|.
        let (m1, v1) = (s / s1, s / s6);
        let (m2, v2) = (2.0 * m1 + 5.0 * m1 * m1, 2.0 * v1 + 5.0 * v1 * v1);
        let (k, mu, al, be) = (self.kappa.abs(), self.mu.abs(), self.alpha.abs(), self.beta.abs());
        Second {
            slope: std::array::from_fn(|i| {
                let (s2, s6) = SIGNS[i];
                (2.0 * (base - s2 * ab - s6 * ac + s2 * s6 * bc)).abs()
            }),
            g0: f.map(|f| (f + self.p34_sq).max(0.0).sqrt()),
            d1: k * s + mu * m1 + al * v1 + be * (s + v1),
            d2: k * s + mu * m2 + al * v2 + be * (s + 2.0 * s * v1 + v2),
            // The band: n within its half width of the centre's circle at every φ.
            band: self.moved(band, band.dtheta, (s1, s6)),
            round: fr.round,
        }
    }

    /// The halvings at once by which an open cell is refined: the fewest after
    /// which, by its centre's bounds ([`Centre::first`], [`Second`]) and `|F|`,
    /// every branch's test would pass (at least 1, at most [`MAX_JUMP`]), so
    /// the levels between, which would stay open, are not tested.
    pub(super) fn halvings(&self, band: &Band, cell: &Cell, c: &Centre, second: &Second) -> u32 {
        let h = cell.half;
        // First order: dG = d0 + d1 h with the cell's least |h1 × n|, |n × z|.
        let d0 = self.moved(band, band.dtheta, c.s);
        let d1 = (self.moved(band, band.dtheta + (band.s + band.dtheta) * h, c.s) - d0) / h;
        let mut wide = h;
        for i in 0..4 {
            let f = c.f[i].abs();
            if f > c.first[i] && f > second.bound(i, h) {
                continue;
            }
            let g = second.g0[i];
            let first = ((g * g + f - c.round).max(0.0).sqrt() - g - d0) / d1;
            // Second order with its h² and band terms at h (larger than at less).
            let (q, fixed) = second.terms_at(i, h);
            let r = f - fixed;
            let lin = second.slope[i];
            let second = if r > 0.0 {
                2.0 * r / (lin + (lin * lin + 4.0 * q * r).sqrt())
            } else {
                0.0
            };
            wide = wide.min(first.max(second));
        }
        let goal = wide * JUMP_SLACK;
        if !(goal > 0.0) {
            return 1;
        }
        let mut jump = 1;
        while jump < MAX_JUMP && h / (1u32 << jump) as Real > goal {
            jump += 1;
        }
        jump
    }
}

/// A cell's second-order bound's terms ([`Certificate::second_terms`]): per
/// branch `|F'(centre)|` and `|G(centre)|`, the bounds of `|G'|` and `|G''|`
/// over the cell, the band's first-order `dG` and the rounding margin.
pub(super) struct Second {
    slope: [Real; 4],
    g0: [Real; 4],
    d1: Real,
    d2: Real,
    band: Real,
    round: Real,
}

impl Second {
    /// Branch `i`'s bound of `|F - F(centre)|` over a cell of half width `h`.
    pub(super) fn bound(&self, i: usize, h: Real) -> Real {
        let (q, fixed) = self.terms_at(i, h);
        self.slope[i] * h + q * h * h + fixed
    }

    /// Branch `i`'s `h²` coefficient and the part of its bound free of `h`,
    /// both with `|G|` bounded over a cell of half width `h`.
    fn terms_at(&self, i: usize, h: Real) -> (Real, Real) {
        let g_max = self.g0[i] + self.d1 * h;
        let curvature = 2.0 * self.d1 * self.d1 + 2.0 * g_max * self.d2;
        (0.5 * curvature, (2.0 * g_max + self.band) * self.band + self.round)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Cell, Run};
    use crate::math::Real;

    /// The cells of `cell` halved `times` times, by halving one level at a time
    /// (the reference: the cover's cells before runs).
    fn halved(cell: Cell, times: u32, out: &mut Vec<(Real, Real, u32)>) {
        if times == 0 {
            out.push((cell.phi, cell.half, cell.depth));
            return;
        }
        for side in [-1.0, 1.0] {
            let half = 0.5 * cell.half;
            let child = Cell {
                phi: cell.phi + side * half,
                half,
                depth: cell.depth + 1,
            };
            halved(child, times - 1, out);
        }
    }

    #[test]
    fn a_run_is_its_cell_halved_as_often_and_tiles_it() {
        for (phi, half, depth) in [(0.3, 0.39, 0), (5.9, 0.01, 3), (-1.0, 1e-4, 9)] {
            for times in 1..=4 {
                let cell = Cell { phi, half, depth };
                let mut reference = Vec::new();
                halved(cell, times, &mut reference);
                let mut run = Run::within(&cell, times);
                let mut left = phi - half;
                for &(phi_r, half_r, depth_r) in &reference {
                    let c = run.next().expect("as many cells as the halvings give");
                    assert!(
                        (c.phi - phi_r).abs() <= 1e-15 * (1.0 + phi.abs()),
                        "{} vs {phi_r}",
                        c.phi
                    );
                    assert_eq!((c.half, c.depth), (half_r, depth_r));
                    // Each cell starts where the last ended.
                    assert!((c.phi - c.half - left).abs() <= 1e-15 * (1.0 + phi.abs()));
                    left = c.phi + c.half;
                }
                assert!(run.next().is_none());
                assert!((left - (phi + half)).abs() <= 1e-15 * (1.0 + phi.abs()));
            }
        }
    }
}
