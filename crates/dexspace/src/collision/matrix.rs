//! The allowed-collision matrix, built as MoveIt's setup assistant builds one, and
//! the self-collision checks over the pairs it leaves enabled.
//!
//! Pairs are disabled in this order, each pair by the first rule that applies:
//! 1. adjacent links (joined by a joint, or through links without geometry);
//! 2. pairs an SRDF's `<disable_collisions>` names, when one is given;
//! 3. pairs in contact at the default configuration (every joint at 0, clamped
//!    into its limits);
//! 4. pairs in contact in at least [`ALWAYS_FRACTION`] of the samples ("always");
//! 5. pairs never in contact over the samples ("never").
//!
//! Samples are uniform within the joint limits from a seeded generator
//! (xoshiro256++), so a matrix is a function of the geometry, the sample count and
//! the seed.

use super::robot::{RobotGeometry, Scratch};
use crate::math::Real;
use rand::{Rng, SeedableRng};

/// Fraction of samples in contact from which a pair is "always" in contact.
pub const ALWAYS_FRACTION: Real = 0.95;
/// Default number of random samples (MoveIt's setup assistant default).
pub const DEFAULT_SAMPLES: usize = 10_000;
/// Default seed of the samples.
pub const DEFAULT_SEED: u64 = 24;

/// How a pair of links was decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PairRule {
    /// Joined by a joint (or through geometry-less links): disabled.
    Adjacent,
    /// Named by the SRDF: disabled.
    Srdf,
    /// In contact at the default configuration: disabled.
    Default,
    /// In contact in ≥ 95 % of the samples: disabled.
    Always,
    /// Never in contact over the samples: disabled.
    Never,
    /// Checked.
    Enabled,
}

/// One pair of links and its rule.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairEntry {
    /// Index of the first link (into [`RobotGeometry::links`]).
    pub a: usize,
    /// Index of the second link (`a < b`).
    pub b: usize,
    /// How it was decided.
    pub rule: PairRule,
    /// Samples in which the pair was in contact (0 for pairs decided before sampling).
    pub contacts: usize,
}

/// Every pair of links with its rule, and the enabled ones.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CollisionMatrix {
    /// Every pair (a < b), in order.
    pub pairs: Vec<PairEntry>,
    /// Number of random samples.
    pub samples: usize,
    /// Their seed.
    pub seed: u64,
    #[serde(skip)]
    enabled: Vec<(usize, usize)>,
}

impl CollisionMatrix {
    /// Builds the matrix (see the module docs); `srdf` lists link-name pairs to
    /// disable (either order; names that are no link with geometry are ignored).
    pub fn build(geometry: &RobotGeometry, samples: usize, seed: u64, srdf: &[(String, String)]) -> CollisionMatrix {
        let links = geometry.links();
        let n = links.len();
        let mut pairs: Vec<PairEntry> = (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .map(|(a, b)| PairEntry {
                a,
                b,
                rule: PairRule::Enabled,
                contacts: 0,
            })
            .collect();
        let index = |name: &str| links.iter().position(|l| l.name() == name);
        let named: Vec<(usize, usize)> = srdf
            .iter()
            .filter_map(|(x, y)| Some((index(x)?, index(y)?)))
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        let model = geometry.model();
        let mut scratch = Scratch::new(geometry);
        let default: Vec<Real> = model.joints().iter().map(|j| j.limits.clamp(0.0)).collect();
        scratch.place(geometry, model, &default);
        for p in &mut pairs {
            if geometry.adjacent().contains(&(p.a, p.b)) {
                p.rule = PairRule::Adjacent;
            } else if named.contains(&(p.a, p.b)) {
                p.rule = PairRule::Srdf;
            } else if scratch.link_gap_until(geometry, p.a, p.b, 0.0) <= 0.0 {
                p.rule = PairRule::Default;
            }
        }
        count_contacts(geometry, &mut scratch, &mut pairs, samples, seed);
        for p in pairs.iter_mut().filter(|p| p.rule == PairRule::Enabled && samples > 0) {
            if p.contacts as Real >= ALWAYS_FRACTION * samples as Real {
                p.rule = PairRule::Always;
            } else if p.contacts == 0 {
                p.rule = PairRule::Never;
            }
        }
        let enabled = pairs
            .iter()
            .filter(|p| p.rule == PairRule::Enabled)
            .map(|p| (p.a, p.b))
            .collect();
        CollisionMatrix {
            pairs,
            samples,
            seed,
            enabled,
        }
    }

    /// A matrix that disables only adjacent pairs (no samples): every other pair is checked.
    pub fn adjacent_only(geometry: &RobotGeometry) -> CollisionMatrix {
        let n = geometry.links().len();
        let mut pairs = Vec::new();
        let mut enabled = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                let adjacent = geometry.adjacent().contains(&(a, b));
                let rule = if adjacent {
                    PairRule::Adjacent
                } else {
                    PairRule::Enabled
                };
                if !adjacent {
                    enabled.push((a, b));
                }
                pairs.push(PairEntry {
                    a,
                    b,
                    rule,
                    contacts: 0,
                });
            }
        }
        CollisionMatrix {
            pairs,
            samples: 0,
            seed: 0,
            enabled,
        }
    }

    /// The pairs checked, `(a, b)` with `a < b`.
    pub fn enabled(&self) -> &[(usize, usize)] {
        &self.enabled
    }
}

/// Counts, for each still-enabled pair, the seeded random samples in contact.
fn count_contacts(geometry: &RobotGeometry, scratch: &mut Scratch, pairs: &mut [PairEntry], samples: usize, seed: u64) {
    let model = geometry.model();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut q = vec![0.0; model.dof()];
    for _ in 0..samples {
        for (v, j) in q.iter_mut().zip(model.joints()) {
            *v = rng.random_range(j.limits.lower..=j.limits.upper);
        }
        scratch.place(geometry, model, &q);
        for p in pairs.iter_mut().filter(|p| p.rule == PairRule::Enabled) {
            if scratch.sphere_gap(p.a, p.b) <= 0.0 && scratch.link_gap_until(geometry, p.a, p.b, 0.0) <= 0.0 {
                p.contacts += 1;
            }
        }
    }
}

/// The first enabled pair in contact at the configuration last placed in
/// `scratch`, or `None` when the robot is free of self-collision. Pairs whose
/// bounding spheres are apart are skipped (broad phase).
pub fn self_collision(geometry: &RobotGeometry, matrix: &CollisionMatrix, scratch: &Scratch) -> Option<(usize, usize)> {
    matrix
        .enabled
        .iter()
        .copied()
        .find(|&(a, b)| scratch.sphere_gap(a, b) <= 0.0 && scratch.link_gap_until(geometry, a, b, 0.0) <= 0.0)
}

/// The self-clearance at the configuration last placed in `scratch`: the smallest
/// gap (m) over the enabled pairs (≤ 0 in contact) and that pair; `(∞, None)`
/// with no enabled pair. A pair whose bounding-sphere gap is no smaller than the
/// best so far is skipped (the sphere gap bounds the true gap from below).
pub fn self_clearance(
    geometry: &RobotGeometry,
    matrix: &CollisionMatrix,
    scratch: &Scratch,
) -> (Real, Option<(usize, usize)>) {
    let mut best = (Real::INFINITY, None);
    for &(a, b) in &matrix.enabled {
        if scratch.sphere_gap(a, b) >= best.0 {
            continue;
        }
        let gap = scratch.link_gap_until(geometry, a, b, best.0);
        if gap < best.0 {
            best = (gap, Some((a, b)));
        }
    }
    best
}
