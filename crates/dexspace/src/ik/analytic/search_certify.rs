//! A certificate, before the 1-D search samples anything, that no configuration
//! of the chain reaches the target within the tolerances ([`Pruning`]): the
//! search then emits nothing, which is what it would have emitted that the FK
//! check keeps.
//!
//! It applies to the search's chains whose axes 3, 4 are parallel (`k`), with
//! `h1 ⟂ h2`, `h2 ⟂ k`, `h5 ⟂ k`, `h5 ⟂ h6` and `p12` in the plane of `h1`, `h2`
//! (the paper arm with joint 3, 4 or 5 locked). Write `p12 = λh1 + μh2`,
//! `p45 = κk + αh5 + β(k × h5)`, `A = R1R2`, `S = R3R4` (a turn about `k`), and
//! in the world `n = Ak` (the common axis), `m = R1h2`, `v = ASh5` (axis 5),
//! `z = R06h6` (axis 6, fixed by the target) and `W = w - λh1`. Then for a
//! solution:
//! - `m ⟂ h1` and `m ⟂ n`, so `m = ±(h1 × n)/|h1 × n|`;
//! - `v ⟂ n` and, as `R5R6` must give `R06`, `vᵀz = h5ᵀh6 = 0`, so
//!   `v = ±(n × z)/|n × z|`;
//! - `R1y = W - μm = AR3p34 + ASp45` with `ASp45 = κn + αv + β(n × v)`, so
//!   `nᵀW = kᵀ(p34 + p45) = c0` (`n` on a circle about `W`) and
//!   `F = |W - μm - κn - αv - β(n × v)|² - |p34|² = 0`.
//!
//! So a solution is a zero of `F` over the circle's angle φ and the two signs.
//! A target within the tolerances of a reached pose moves `W` by at most
//! `ε_w = position + orientation·|p6T|` and `z` by at most `orientation`: its
//! `n` lies in the band `|nᵀW - c0| ≤ ε_w`, and within angle `ρ` of a cell's
//! centre `n_c` its `G = W - μm - …` differs from the target's at `n_c` by at
//! most `dG` (each normalised vector `u/|u|` moves by at most `|Δu| / min|u|`).
//! With `|G| ≤ G_max`, `|ΔF| ≤ 2 G_max dG`, so a cell where every branch has
//! `|F(n_c)|` above that holds no solution. Where that fails in a cell at
//! least [`SECOND_ORDER_DEPTH`] deep, a second-order bound is tried: along the
//! centre's circle `|F - F(n_c)| ≤ |F'(n_c)| h + ½ max|F''| h²` (`h` the half
//! width in φ, `F'` exact at the centre, `|F''| ≤ 2|G'|² + 2|G||G''|` bounded
//! over the cell), plus the first-order bound for the band and the tolerances
//! alone; near the minimum of `|F|` (`F' ≈ 0`) it lets cells grow as `√|F|`
//! rather than `|F|`. Cells are halved where both fail; near `n ∥ h1` or `n ∥ z` (where the branches meet) or a zero it gives
//! up, and the scan runs as before. A branch changing sign between neighbouring
//! cells of the first pass brackets a zero of `F`: [`Certificate::decide`]
//! locates it on the target's own circle and hands its θ1 to the search, which
//! finishes it and lets the receiver's FK check decide (a solution before any
//! sampling, for the receivers that need only one).

use super::chain::{Kin, PRUNE_MARGIN, Pruning};
use super::classify::perpendicular;
use super::subproblems::sp1;
use crate::kinematics::sincos::sin_cos;
use crate::math::{Real, Vector3};
use std::f64::consts::{PI, TAU};
use std::ops::ControlFlow;
use std::sync::OnceLock;

/// Largest residual (of unit vectors, and of `p12`'s normal part relative to its
/// size) for which the chain counts as having the structure (far below
/// [`PRUNE_MARGIN`], which absorbs it).
const STRUCTURE: Real = 1e-12;
/// Halvings at most of any [`Limits`] (the stack's size).
const MAX_DEPTH: u32 = 16;
/// Cells of the first pass over the circle.
const FIRST_CELLS: usize = 8;
/// Halvings of a cell at most, and cells tested at most per query (the
/// certificate is given up beyond; with the second-order bound, 10 and 200
/// counted fewer instructions per map than 8 and 120 or 12 and 300).
const LIMITS: Limits = Limits { depth: 10, cells: 200 };
/// The least depth of a cell whose test tries the second-order bound where the
/// first-order one fails: shallower cells are too wide for it to win (measured,
/// callgrind: from depth 0 it cost more than it saved).
const SECOND_ORDER_DEPTH: u32 = 2;

/// How far the certificate refines before it gives up.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    pub depth: u32,
    pub cells: usize,
}

/// The constants of the certificate for one chain.
#[derive(Debug, Clone)]
pub(super) struct Certificate {
    h1: Vector3<Real>,
    h2: Vector3<Real>,
    lambda: Real,
    mu: Real,
    kappa: Real,
    alpha: Real,
    beta: Real,
    /// `|p34|²` (m²) and `c0 = kᵀ(p34 + p45)` (m).
    p34_sq: Real,
    c0: Real,
    /// `|p6T|` (m), for [`Pruning::wrist`].
    p6t: Real,
    /// `|μ| + |κ| + √(α² + β²)`: the bound of `|G - W|`.
    lever: Real,
    /// The first pass's cells, their centres' sines and cosines computed once.
    first: [Cell; FIRST_CELLS],
}

/// One cell of the circle: half width (rad), depth and `(sin φ, cos φ)` of its
/// centre angle φ (a halved cell's from its parent's by one turn,
/// [`push_halves`]: `sin_cos` was about a sixth of a cell test's instructions).
#[derive(Debug, Clone, Copy)]
struct Cell {
    half: Real,
    depth: u32,
    sc: (Real, Real),
}

/// `(sin, cos)` of the first pass's centres and of each depth's half width.
type Turns = ([(Real, Real); FIRST_CELLS], [(Real, Real); MAX_DEPTH as usize + 1]);

/// `(sin, cos)` of the first pass's cell centres, and of the half width
/// `π / FIRST_CELLS / 2^d` of the cells `d` halvings deep (the turn from a
/// parent's centre to its halves'), by `sin_cos` (the cells' `n` then
/// differ from the nominal angle's by rounding, far inside `PRUNE_MARGIN`).
fn turns() -> &'static Turns {
    static TURNS: OnceLock<Turns> = OnceLock::new();
    TURNS.get_or_init(|| {
        let half = PI / FIRST_CELLS as Real;
        (
            std::array::from_fn(|i| sin_cos((2 * i + 1) as Real * half)),
            std::array::from_fn(|d| sin_cos(half / (1u64 << d) as Real)),
        )
    })
}

/// The query's circle and tolerances.
struct Band {
    w: Vector3<Real>,
    /// `Ŵ`.
    axis: Vector3<Real>,
    z: Vector3<Real>,
    /// `n(φ) = c Ŵ + s (cos φ e1 + sin φ e2)`.
    c: Real,
    s: Real,
    e: [Vector3<Real>; 2],
    /// Half width of the band in the polar angle (rad).
    dtheta: Real,
    eps_w: Real,
    eps_z: Real,
    g_max: Real,
    /// `(cos, sin)` of the polar angle of the target's own circle `nᵀW = c0`,
    /// where it exists (its zeros of `F` are the exact solutions).
    exact: Option<(Real, Real)>,
}

/// Illinois iterations at most on one bracket of `F`.
const MAX_ZERO_ITERATIONS: usize = 60;
/// A zero of `F` is located once the bracket in φ is this narrow (rad): θ1 is
/// then within about as much of the solution, which the Newton polish finishes.
const ZERO_TOLERANCE: Real = 1e-12;

/// What [`Certificate::decide`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Certified {
    /// No configuration meets the tolerances.
    Excluded,
    /// Undecided (after any candidates at the zeros of `F`).
    Undecided,
    /// Undecided after the first pass alone, with no sign change in it (its
    /// verdicts kept in the caller's [`FirstPass`] for the refinement).
    Unrefined,
}

/// The first pass's verdicts of one query, kept by the caller between the first
/// pass and the refinement ([`Certificate::decide`]) so that the refinement does
/// not test those cells again (the same values: the same decisions).
#[derive(Debug, Default)]
pub(super) struct FirstPass(Option<[Verdict; FIRST_CELLS]>);

/// What the cover of the circle found for one query.
enum Decision {
    /// No configuration meets the tolerances.
    Excluded,
    /// Undecided.
    Undecided,
    /// Undecided at a sign change of the first pass (its verdicts written out).
    Zeros,
}

/// What one cell's test found.
#[derive(Debug, Clone, Copy)]
enum Verdict {
    /// No solution within the tolerances in the cell; the branches' `F` at the centre.
    Empty([Real; 4]),
    /// Undecided near a point where branches meet: halve the cell.
    Split,
    /// Undecided, with the branches' `F` at the centre.
    Open([Real; 4]),
}

impl Certificate {
    /// `None` unless the chain has the structure of the module doc.
    pub(super) fn new(kin: &Kin) -> Option<Certificate> {
        let (h, p) = (&kin.h, &kin.p);
        let k = h[2];
        let small = |x: Real| x.abs() <= STRUCTURE;
        let plane = h[0].cross(&h[1]).dot(&p[1]);
        let ok = small(h[0].dot(&h[1]))
            && small(h[1].dot(&k))
            && small(k.cross(&h[3]).norm())
            && small(h[4].dot(&k))
            && small(h[4].dot(&h[5]))
            && small(plane / p[1].norm().max(1.0));
        if !ok {
            return None;
        }
        let kxh5 = k.cross(&h[4]);
        let (kappa, alpha, beta) = (k.dot(&p[4]), h[4].dot(&p[4]), kxh5.dot(&p[4]));
        let (mu, lambda) = (h[1].dot(&p[1]), h[0].dot(&p[1]));
        Some(Certificate {
            h1: h[0],
            h2: h[1],
            lambda,
            mu,
            kappa,
            alpha,
            beta,
            p34_sq: p[3].norm_squared(),
            c0: k.dot(&(p[3] + p[4])),
            p6t: p[6].norm(),
            lever: mu.abs() + kappa.abs() + alpha.hypot(beta),
            first: std::array::from_fn(|i| Cell {
                half: PI / FIRST_CELLS as Real,
                depth: 0,
                sc: turns().0[i],
            }),
        })
    }

    /// Whether no configuration reaches any pose within `tol` of the target whose
    /// 5–6 point (relative to `p01`) is `w` and whose axis 6 is `z` (world).
    /// `false` means undecided.
    #[cfg(test)]
    pub(super) fn excludes(&self, w: &Vector3<Real>, z: &Vector3<Real>, tol: &Pruning) -> bool {
        self.excludes_within(w, z, tol, LIMITS).0
    }

    /// Whether [`Certificate::excludes`] holds, or where the first pass finds a
    /// branch of `F` changing sign between neighbouring cells, the zeros located
    /// there on the target's own circle, each passed to `each` as θ1 (rad) as it
    /// is found: a candidate for the caller to finish and check by FK (then
    /// undecided). With `first`, only the first pass: undecided cells are left
    /// for a later call ([`Certified::Unrefined`]).
    pub(super) fn decide(
        &self,
        (w, z): (&Vector3<Real>, &Vector3<Real>),
        tol: &Pruning,
        (first, kept): (bool, &mut FirstPass),
        each: impl FnMut(Real) -> ControlFlow<()>,
    ) -> ControlFlow<(), Certified> {
        let band = match self.band(w, z, tol) {
            Err(true) => return ControlFlow::Continue(Certified::Excluded),
            Err(false) => return ControlFlow::Continue(Certified::Undecided),
            Ok(band) => band,
        };
        let limits = if first {
            Limits {
                depth: 0,
                cells: FIRST_CELLS,
            }
        } else {
            LIMITS
        };
        if first {
            kept.0 = None;
        }
        let verdicts = &mut kept.0;
        ControlFlow::Continue(match self.cover(&band, limits, verdicts).0 {
            Decision::Excluded => Certified::Excluded,
            Decision::Undecided if first => Certified::Unrefined,
            Decision::Undecided => Certified::Undecided,
            Decision::Zeros => {
                if let Some(verdicts) = verdicts {
                    self.zeros(&band, verdicts, each)?;
                }
                Certified::Undecided
            }
        })
    }

    /// [`Certificate::excludes`] refined within `limits`, and the cells tested.
    #[cfg(test)]
    pub(super) fn excludes_within(
        &self,
        w: &Vector3<Real>,
        z: &Vector3<Real>,
        tol: &Pruning,
        limits: Limits,
    ) -> (bool, usize) {
        match self.band(w, z, tol) {
            Err(excluded) => (excluded, 0),
            Ok(band) => {
                let (decision, tested) = self.cover(&band, limits, &mut None);
                (matches!(decision, Decision::Excluded), tested)
            }
        }
    }

    /// The query's [`Band`], or whether the pose is excluded before any cell
    /// (`false`: undecided).
    fn band(&self, w: &Vector3<Real>, z: &Vector3<Real>, tol: &Pruning) -> Result<Band, bool> {
        let w = w - self.h1 * self.lambda;
        let d = w.norm();
        let eps_w = tol.wrist(self.p6t);
        if !(d.is_finite() && z.iter().all(|v| v.is_finite())) || d <= eps_w {
            return Err(false);
        }
        // The band c0 - ε_w ≤ nᵀW ≤ c0 + ε_w, as polar angles from Ŵ.
        let (lo, hi) = ((self.c0 - eps_w) / d, (self.c0 + eps_w) / d);
        let margin = PRUNE_MARGIN;
        if lo > 1.0 + margin || hi < -1.0 - margin {
            return Err(true);
        }
        let (t_lo, t_hi) = (hi.min(1.0).acos(), lo.max(-1.0).acos());
        let theta = 0.5 * (t_lo + t_hi);
        let axis = w / d;
        let e1 = perpendicular(&axis);
        let c = self.c0 / d;
        Ok(Band {
            c: theta.cos(),
            s: theta.sin(),
            e: [e1, axis.cross(&e1)],
            // Rounding of acos and of the basis, far below the tolerances.
            dtheta: 0.5 * (t_hi - t_lo) + margin,
            eps_w,
            eps_z: tol.orientation,
            g_max: d + eps_w + self.lever,
            exact: (c.abs() <= 1.0).then(|| (c, (1.0 - c * c).sqrt())),
            w,
            axis,
            z: *z,
        })
    }

    /// Whether every cell of the circle is [`Verdict::Empty`], halving undecided
    /// cells, and the cells tested; gives up at the `limits`, or at a sign change
    /// of a branch between first-pass cells (a zero, most likely:
    /// [`Decision::Zeros`]). The first pass's verdicts are read from `out` when
    /// given (the same query's, [`FirstPass`]) and written to it otherwise.
    fn cover(&self, band: &Band, limits: Limits, out: &mut Option<[Verdict; FIRST_CELLS]>) -> (Decision, usize) {
        let first = &self.first;
        // Each branch's sign at the first cell that gave one: away from the
        // points where branches meet, a branch without a zero keeps its sign.
        let mut signs: Option<[bool; 4]> = None;
        let mut same_sign = |v: &Verdict| match v {
            Verdict::Empty(f) | Verdict::Open(f) => {
                let now = f.map(|x| x < 0.0);
                *signs.get_or_insert(now) == now
            }
            Verdict::Split => true,
        };
        // The first pass over the whole circle first: a sign change there (most
        // reached poses) gives up before any refinement.
        let verdicts = *out.get_or_insert_with(|| first.each_ref().map(|c| self.test(band, c)));
        if !verdicts.iter().all(&mut same_sign) {
            return (Decision::Zeros, FIRST_CELLS);
        }
        let mut stack = [first[0]; 2 * MAX_DEPTH as usize + 2];
        let mut tested = FIRST_CELLS;
        for (cell, verdict) in first.iter().zip(verdicts) {
            if matches!(verdict, Verdict::Empty(_)) {
                continue;
            }
            let mut top = push_halves(&mut stack, 0, cell);
            while top > 0 {
                top -= 1;
                let cell = stack[top];
                tested += 1;
                if tested > limits.cells {
                    return (Decision::Undecided, tested);
                }
                let verdict = self.test(band, &cell);
                if !same_sign(&verdict) {
                    return (Decision::Undecided, tested);
                }
                if !matches!(verdict, Verdict::Empty(_)) {
                    if cell.depth >= limits.depth.min(MAX_DEPTH) {
                        return (Decision::Undecided, tested);
                    }
                    top = push_halves(&mut stack, top, &cell);
                }
            }
        }
        (Decision::Excluded, tested)
    }

    /// The test of one cell (module doc): the first-order bound, then, in cells
    /// at least [`SECOND_ORDER_DEPTH`] deep, the second-order one.
    fn test(&self, band: &Band, cell: &Cell) -> Verdict {
        let Some(c) = self.centre(band, cell) else {
            return Verdict::Split;
        };
        let f = c.f;
        if f.iter().zip(c.first).all(|(&x, bound)| x.abs() > bound) {
            return Verdict::Empty(f);
        }
        if cell.depth < SECOND_ORDER_DEPTH {
            return Verdict::Open(f);
        }
        let second = self.second_order(band, cell.half, &c);
        if f.iter().zip(second).all(|(&x, bound)| x.abs() > bound) {
            Verdict::Empty(f)
        } else {
            Verdict::Open(f)
        }
    }

    /// The branches' `F` at a cell's centre and the first-order bounds of
    /// `|F - F(centre)|` over the cell and band; `None` near `n ∥ h1` or `n ∥ z`.
    fn centre(&self, band: &Band, cell: &Cell) -> Option<Centre> {
        let (sp, cp) = cell.sc;
        let ring = band.e[0] * cp + band.e[1] * sp;
        let n = band.axis * band.c + ring * band.s;
        // Every n of the cell and band is within angle rho of the centre.
        let rho = band.dtheta + (band.s + band.dtheta) * cell.half;
        let h1xn = self.h1.cross(&n);
        let nxz = n.cross(&band.z);
        let (l1, l6) = (h1xn.norm(), nxz.norm());
        let s1 = l1 - rho;
        let s6 = l6 - rho - band.eps_z;
        if s1 <= 0.0 || s6 <= 0.0 {
            return None;
        }
        let (m, v) = (h1xn / l1, nxz / l6);
        let nxv = n.cross(&v);
        let round = PRUNE_MARGIN * band.g_max * band.g_max;
        let a = band.w - n * self.kappa;
        let b = m * self.mu;
        let c = v * self.alpha + nxv * self.beta;
        let base = a.norm_squared() + b.norm_squared() + c.norm_squared() - self.p34_sq;
        let (ab, ac, bc) = (a.dot(&b), a.dot(&c), b.dot(&c));
        // G = a - σ2 b - σ6 c.
        let f = SIGNS.map(|(s2, s6)| base - 2.0 * s2 * ab - 2.0 * s6 * ac + 2.0 * s2 * s6 * bc);
        // |F - F'| ≤ (|G| + |G'|)|G - G'| ≤ (2|G| + dG) dG, |G|² = F + |p34|².
        let dg = self.moved(band, rho, (s1, s6));
        let first = f.map(|f| (2.0 * (f + self.p34_sq).max(0.0).sqrt() + dg) * dg + round);
        Some(Centre {
            f,
            first,
            round,
            n,
            t: (band.e[1] * cp - band.e[0] * sp) * band.s,
            m: Normalised {
                unit: m,
                norm: l1,
                least: s1,
            },
            v: Normalised {
                unit: v,
                norm: l6,
                least: s6,
            },
            g: (a, b, c),
        })
    }

    /// The most `G` moves (m) when `n` moves by at most `rho` (rad) and the target
    /// within its tolerances, with `|h1 × n| ≥ s1`, `|n × z| ≥ s6` throughout (each
    /// normalised vector `u/|u|` moves by at most `|Δu| / min|u|`).
    fn moved(&self, band: &Band, rho: Real, (s1, s6): (Real, Real)) -> Real {
        // n × z moves by at most ρ + ε_z (z moved along a chord, |z| ≤ 1).
        let dv = (rho + band.eps_z) / s6;
        band.eps_w
            + self.mu.abs() * rho / s1
            + self.kappa.abs() * rho
            + self.alpha.abs() * dv
            + self.beta.abs() * (rho + dv)
    }

    /// Per branch, a bound of `|F - F(centre)|` over the cell and band, second order in the cell's half width `h` (rad): along the
    /// centre's circle `|F'(centre)| h + ½ max|F''| h²`, then the band and the
    /// target's tolerances to first order from there ([`Certificate::moved`] with
    /// the band's half width alone), and the rounding margin.
    fn second_order(&self, band: &Band, h: Real, fr: &Centre) -> [Real; 4] {
        let (s, t, (s1, s6), f) = (band.s, fr.t, (fr.m.least, fr.v.least), &fr.f);
        // Derivatives in φ of the normalised u/|u|: P u' / |u| (P the projection
        // normal to u/|u|), with u = h1 × n and u = n × z.
        let unit_d = |u1: Vector3<Real>, e: &Vector3<Real>, l: Real| (u1 - e * e.dot(&u1)) / l;
        let dm = unit_d(self.h1.cross(&t), &fr.m.unit, fr.m.norm);
        let dv = unit_d(t.cross(&band.z), &fr.v.unit, fr.v.norm);
        let (a, b, c) = fr.g;
        let da = t * -self.kappa;
        let db = dm * self.mu;
        let dc = dv * self.alpha + (t.cross(&fr.v.unit) + fr.n.cross(&dv)) * self.beta;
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
        let d1 = k * s + mu * m1 + al * v1 + be * (s + v1);
        let d2 = k * s + mu * m2 + al * v2 + be * (s + 2.0 * s * v1 + v2);
        // The band: n within its half width of the centre's circle at every φ.
        let db_band = self.moved(band, band.dtheta, (s1, s6));
        std::array::from_fn(|i| {
            let (s2, s6) = SIGNS[i];
            let slope = 2.0 * (base - s2 * ab - s6 * ac + s2 * s6 * bc);
            let g_max = (f[i] + self.p34_sq).max(0.0).sqrt() + d1 * h;
            let curvature = 2.0 * d1 * d1 + 2.0 * g_max * d2;
            slope.abs() * h + 0.5 * curvature * h * h + (2.0 * g_max + db_band) * db_band + fr.round
        })
    }
}

/// The branches' signs `(σ2, σ6)`: `m = σ2 (h1 × n)/|h1 × n|`, `v = σ6 (n × z)/|n × z|`.
pub(super) const SIGNS: [(Real, Real); 4] = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];

/// At a cell's centre: the branches' `F`, the first-order bounds, the rounding
/// margin (m²), `n`, `dn/dφ` (`t`), `m` and `v` (both for σ = +1, normalised from
/// `h1 × n` and `n × z`), and the parts `(a, b, c)` of `G = a - σ2 b - σ6 c`.
struct Centre {
    f: [Real; 4],
    first: [Real; 4],
    round: Real,
    n: Vector3<Real>,
    t: Vector3<Real>,
    m: Normalised,
    v: Normalised,
    g: (Vector3<Real>, Vector3<Real>, Vector3<Real>),
}

/// A vector `u` normalised at a cell's centre: `u/|u|`, `|u|` there and the least
/// `|u|` over the cell and band.
struct Normalised {
    unit: Vector3<Real>,
    norm: Real,
    least: Real,
}

impl Certificate {
    /// The zeros of `F` between neighbouring first-pass cells where a branch
    /// changes sign, located on the target's own circle (none if it has no such
    /// circle or no bracket holds on it), each passed to `each` as θ1 (rad).
    /// Where branches meet between the cells the sign change may be no zero:
    /// every zero is only a candidate.
    fn zeros(
        &self,
        band: &Band,
        verdicts: &[Verdict; FIRST_CELLS],
        mut each: impl FnMut(Real) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let Some(circle) = band.exact else {
            return ControlFlow::Continue(());
        };
        let f = |v: &Verdict| match v {
            Verdict::Empty(f) | Verdict::Open(f) => Some(*f),
            Verdict::Split => None,
        };
        let width = TAU / FIRST_CELLS as Real;
        for i in 0..FIRST_CELLS {
            let (Some(left), Some(right)) = (f(&verdicts[i]), f(&verdicts[(i + 1) % FIRST_CELLS])) else {
                continue;
            };
            let a = (i as Real + 0.5) * width;
            for b in 0..4 {
                if (left[b] < 0.0) == (right[b] < 0.0) {
                    continue;
                }
                if let Some(t1) = self.zero_between(band, circle, b, (a, a + width)) {
                    each(t1)?;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// Branch `b`'s zero of `F` on the circle of polar angle `(cos, sin)` between
    /// `phi` (rad), by the Illinois method, as θ1 (rad) with `R1 h2 = m`; `None`
    /// if `F` has the same sign at both ends there.
    fn zero_between(&self, band: &Band, (c, s): (Real, Real), b: usize, phi: (Real, Real)) -> Option<Real> {
        let at = |p: Real| self.on_circle(band, (c, s), b, p);
        let (mut x0, mut x1) = phi;
        let (mut f0, mut f1) = (at(x0)?.0, at(x1)?.0);
        if (f0 < 0.0) == (f1 < 0.0) {
            return None;
        }
        let mut side = 0i8;
        for _ in 0..MAX_ZERO_ITERATIONS {
            if (x1 - x0).abs() < ZERO_TOLERANCE || f0 == 0.0 || f1 == 0.0 {
                break;
            }
            let x = (x0 * f1 - x1 * f0) / (f1 - f0);
            let x = if x > x0.min(x1) && x < x0.max(x1) {
                x
            } else {
                0.5 * (x0 + x1)
            };
            let fx = at(x)?.0;
            if (fx < 0.0) == (f1 < 0.0) {
                (x1, f1) = (x, fx);
                if side == -1 {
                    f0 *= 0.5;
                }
                side = -1;
            } else {
                (x0, f0) = (x, fx);
                if side == 1 {
                    f1 *= 0.5;
                }
                side = 1;
            }
        }
        let x = if f0.abs() <= f1.abs() { x0 } else { x1 };
        let m = at(x)?.1;
        Some(sp1(&self.h2, &m, &self.h1).angle())
    }

    /// Branch `b`'s `F` and `m = R1 h2` at angle `phi` of the circle of polar
    /// angle `(cos, sin)` about `Ŵ`; `None` where `m` or `v` is undefined.
    fn on_circle(&self, band: &Band, (c, s): (Real, Real), b: usize, phi: Real) -> Option<(Real, Vector3<Real>)> {
        let (sp, cp) = sin_cos(phi);
        let n = band.axis * c + (band.e[0] * cp + band.e[1] * sp) * s;
        let (h1xn, nxz) = (self.h1.cross(&n), n.cross(&band.z));
        let (l1, l6) = (h1xn.norm(), nxz.norm());
        if l1 == 0.0 || l6 == 0.0 {
            return None;
        }
        let (s2, s6) = ([1.0, 1.0, -1.0, -1.0][b], [1.0, -1.0, 1.0, -1.0][b]);
        let m = h1xn * (s2 / l1);
        let v = nxz * (s6 / l6);
        let g = band.w - m * self.mu - n * self.kappa - v * self.alpha - n.cross(&v) * self.beta;
        Some((g.norm_squared() - self.p34_sq, m))
    }
}

/// Pushes the two halves of `cell` onto the stack; the new top.
fn push_halves(stack: &mut [Cell], top: usize, cell: &Cell) -> usize {
    let half = 0.5 * cell.half;
    let depth = cell.depth + 1;
    let ((s, c), (sd, cd)) = (cell.sc, turns().1[depth as usize]);
    for (i, side) in [-1.0, 1.0].into_iter().enumerate() {
        // sin and cos of φ ± half.
        let sd = side * sd;
        stack[top + i] = Cell {
            half,
            depth,
            sc: (s * cd + c * sd, c * cd - s * sd),
        };
    }
    top + 2
}

#[cfg(test)]
#[path = "search_certify_turn_tests.rs"]
mod turn_tests;

#[cfg(test)]
#[path = "search_certify_probe.rs"]
mod probe;
#[cfg(test)]
pub(super) use probe::Probe;
