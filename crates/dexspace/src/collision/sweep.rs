//! The motion between two configurations certified collision-free (issue 24,
//! docs/collision.md "Trajectories and the swept bound").
//!
//! **The bound.** Along the straight joint-space motion `q(t) = q_a + t (q_b − q_a)`,
//! `t ∈ [0, 1]`, a point `p` of a link moves with velocity
//! `Σ_j ω_j × (p − o_j)` (revolute `j`, `o_j` a point of its axis) plus `Σ_j v_j`
//! (prismatic), so its path is at most `Σ_j w_j |Δq_j|` long, with `w_j = r_j` (m per
//! rad) for a revolute joint, `r_j` an upper bound on the distance of any point of a
//! link moved by joint `j` from axis `j`, and `w_j = 1` for a prismatic one. The same
//! holds for the motion of one link relative to another (in the proximal link's frame
//! only the joints between them move the distal one), so every checked gap — link to
//! obstacle, link to link — changes by at most `M = Σ_j w_j |Δq_j|` over the motion.
//!
//! **`r_j`, configuration-independent.** With `O_i` the origin of frame `i` (frame
//! `i + 1` is joint `i`'s frame after its motion, its origin on axis `i`; the tool is
//! frame `dof + 1`): `O_{i+1}` is fixed in the body of frame `i` when joint `i` is
//! revolute, so `|O_i − O_{i+1}|` is a constant of the arm; a prismatic joint `i`
//! slides `O_{i+1}` along its axis, so its segment is bounded by the distance at the
//! reference configuration plus the joint's limit span. A link on frame `f` with
//! bounding sphere (centre `c`, radius `ρ`, fixed in frame `f`) then has every point
//! within `Σ_{k=j+1}^{f−1} seg_k + |O_f − c| + ρ` of `O_{j+1}`, hence of axis `j`, at
//! every configuration; `r_j` is the largest of these over the links with `f ≥ j + 1`
//! (0 when no link with geometry moves with joint `j`).
//!
//! **The check.** With the clearances `g_a`, `g_b` at the ends (the smallest gap over
//! the checked pairs), the clearance at `t` is at least `max(g_a − M t, g_b − M (1 − t))`,
//! whose minimum over `t` is `(g_a + g_b − M) / 2`. When that is positive the motion is
//! free; otherwise the interval is bisected at its joint-space midpoint (whose
//! clearance is computed: `≤ 0` is a contact), down to intervals whose largest joint
//! change is below the minimum step, where an unprovable gap is reported.

use super::checker::{Checker, Clearance, Contact};
use super::robot::{RobotGeometry, Scratch};
use crate::math::Real;
use crate::model::{JointKind, Model};

/// Default smallest interval of the bisection: its largest joint change (rad, or m for
/// prismatic joints). With `r_j ≈ 1 m` the swept bound of such an interval is about
/// 0.1 mm, so a motion it cannot certify passes within about that of a contact.
pub const MIN_SWEEP_STEP: Real = 1e-4;

/// The per-joint weights `w_j` of the swept bound (see the module docs), over the
/// joints of the robot as loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepBound {
    weights: Vec<Real>,
}

impl SweepBound {
    /// The bound of `geometry` (the robot as loaded; frames at the default
    /// configuration, every joint at 0 clamped into its limits, are the reference).
    pub fn new(geometry: &RobotGeometry) -> SweepBound {
        let model = geometry.model();
        let dof = model.dof();
        let mut scratch = Scratch::new(geometry);
        let reference: Vec<Real> = model.joints().iter().map(|j| j.limits.clamp(0.0)).collect();
        scratch.place(geometry, model, &reference);
        let origin = |i: usize| scratch.frames()[i].translation.vector;
        // seg[k] bounds |O_k − O_{k+1}| for k = 1..=dof (index 0 unused).
        let mut seg = vec![0.0; dof + 1];
        for (k, s) in seg.iter_mut().enumerate().skip(1) {
            *s = (origin(k) - origin(k + 1)).norm();
            if k < dof && model.joints()[k].kind == JointKind::Prismatic {
                *s += model.joints()[k].limits.span();
            }
        }
        let mut radius = vec![0.0; dof];
        for (li, link) in geometry.links().iter().enumerate() {
            let f = link.frame();
            if f == 0 {
                continue;
            }
            let (c, rho) = scratch.sphere(li);
            // Joint j (j + 1 ≤ f) reaches the link through seg[j+1..f].
            let mut reach = (origin(f) - c).norm() + rho;
            for j in (0..f.min(dof)).rev() {
                if j + 1 < f {
                    reach += seg[j + 1];
                }
                radius[j] = Real::max(radius[j], reach);
            }
        }
        let weights = model
            .joints()
            .iter()
            .zip(&radius)
            .map(|(joint, &r)| match joint.kind {
                JointKind::Revolute => r,
                JointKind::Prismatic if r > 0.0 => 1.0,
                JointKind::Prismatic => 0.0,
            })
            .collect();
        SweepBound { weights }
    }

    /// `w_j` per joint of the robot as loaded: m per rad (revolute), 1 (prismatic).
    pub fn weights(&self) -> &[Real] {
        &self.weights
    }

    /// `M = Σ_j w_j |Δq_j|` (m) from `a` to `b`, configurations of `model` (the robot as
    /// loaded or a locked model of it: locked joints do not move).
    pub fn displacement(&self, model: &Model, a: &[Real], b: &[Real]) -> Real {
        model
            .joints()
            .iter()
            .zip(a.iter().zip(b))
            .map(|(j, (x, y))| self.weights[j.source_index] * (x - y).abs())
            .sum()
    }
}

/// What [`certify_motion`] found about a motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Free: the clearance along the motion is at least `lower` (m, > 0).
    Free {
        /// A certified lower bound of the clearance over the motion (m).
        lower: Real,
    },
    /// A configuration of the motion is in contact.
    Contact {
        /// Where (the motion's parameter in [0, 1]).
        t: Real,
        /// Its joint vector.
        q: Vec<Real>,
        /// The pair in contact.
        contact: Contact,
    },
    /// The bound cannot prove an interval free down to the minimum step.
    Unproven {
        /// The interval's midpoint (parameter in [0, 1]).
        t: Real,
        /// Its joint vector.
        q: Vec<Real>,
        /// The smallest clearance at its ends (m) and the pair that has it.
        clearance: Clearance,
        /// The interval's swept bound `M` (m), not below the clearances' sum.
        bound: Real,
    },
}

/// A certified motion and how many clearances the bisection computed.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionCheck {
    /// Free, a contact, or unprovable.
    pub motion: Motion,
    /// Clearances computed between the ends (the bisection's midpoints).
    pub evaluations: usize,
}

/// Certifies the motion from `a` to `b` (configurations of `model`, each with its
/// clearance, both free) by the swept bound, bisecting to intervals whose largest joint
/// change is below `min_step` (rad or m; see the module docs). `scratch` is the
/// checker's; it is left at an arbitrary configuration.
pub fn certify_motion(
    checker: &Checker,
    bound: &SweepBound,
    scratch: &mut Scratch,
    model: &Model,
    a: (&[Real], Clearance),
    b: (&[Real], Clearance),
    min_step: Real,
) -> MotionCheck {
    let (qa, qb) = (a.0, b.0);
    let total = bound.displacement(model, qa, qb);
    let widest = qa.iter().zip(qb).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
    let at = |t: Real| -> Vec<Real> { qa.iter().zip(qb).map(|(x, y)| x + t * (y - x)).collect() };
    let mut evaluations = 0;
    let mut lower = Real::INFINITY;
    // Intervals (t_a, clearance, t_b, clearance), leftmost on top.
    let mut stack = vec![(0.0, a.1, 1.0, b.1)];
    while let Some((ta, ca, tb, cb)) = stack.pop() {
        let m = total * (tb - ta);
        let proven = (ca.gap + cb.gap - m) / 2.0;
        if proven > 0.0 {
            lower = lower.min(proven.min(ca.gap).min(cb.gap));
            continue;
        }
        let t = (ta + tb) / 2.0;
        if widest * (tb - ta) < min_step {
            let clearance = if ca.gap <= cb.gap { ca } else { cb };
            return MotionCheck {
                motion: Motion::Unproven {
                    t,
                    q: at(t),
                    clearance,
                    bound: m,
                },
                evaluations,
            };
        }
        let q = at(t);
        let c = checker.clearance(scratch, model, &q);
        evaluations += 1;
        if c.gap <= 0.0 {
            let contact = c.pair.expect("a gap ≤ 0 has its pair");
            return MotionCheck {
                motion: Motion::Contact { t, q, contact },
                evaluations,
            };
        }
        stack.push((t, c, tb, cb));
        stack.push((ta, ca, t, c));
    }
    MotionCheck {
        motion: Motion::Free { lower },
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{Body, CollisionMode, LinkSpec, Scene, Shape, parse_scene};
    use crate::math::{Pose, Translation3};

    /// The planar 3R arm with unit links (along x at q = 0) with a sphere of radius
    /// 0.1 on its base and one on its tool, checked against `scene`.
    fn arm(scene: &str) -> (Model, Checker) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3r-unit.toml");
        let model = Model::load(path.to_str().unwrap()).expect("the planar 3R fixture");
        let sphere = || Body {
            shape: Shape::sphere(0.1).unwrap(),
            pose: Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), Default::default()),
        };
        let link = |name: &str, frame, parent| LinkSpec {
            name: name.into(),
            frame,
            bodies: vec![sphere()],
            parent,
        };
        let links = vec![link("base", 0, None), link("tip", model.dof() + 1, Some(0))];
        let g = RobotGeometry::new(&model, links).unwrap();
        let scene: Scene = parse_scene(scene, "scene.toml", std::path::Path::new(".")).unwrap();
        let c = Checker::new(&model, Some(g), None, scene, CollisionMode::All)
            .unwrap()
            .unwrap();
        (model, c)
    }

    const BALL: &str = "[[obstacles]]\nname = \"ball\"\nkind = \"sphere\"\nradius = 0.2\nxyz = [0, 3, 0]\n";

    #[test]
    fn the_weights_are_the_reach_beyond_each_axis() {
        // The tip sphere (radius 0.1) sits 3, 2 and 1 m beyond joints 1, 2 and 3.
        let (_, c) = arm("");
        let w = SweepBound::new(c.geometry()).weights().to_vec();
        for (got, want) in w.iter().zip([3.1, 2.1, 1.1]) {
            assert!((got - want).abs() < 1e-12, "{w:?}");
        }
    }

    #[test]
    fn a_sweep_through_a_ball_between_two_free_ends_is_caught() {
        // Straight arm turning about joint 1 from 60° to 120°: the tip (3 m out) is
        // 2·3·sin 15° − 0.3 ≈ 1.25 m from the ball at (0, 3, 0) at both ends (the base
        // 2.7 m), and inside it at 90°. (At q = 0 the tip is 3√2 m away: not exempt.)
        let (model, c) = arm(BALL);
        let bound = SweepBound::new(c.geometry());
        let mut s = c.scratch();
        let (qa, qb) = ([60f64.to_radians(), 0.0, 0.0], [120f64.to_radians(), 0.0, 0.0]);
        let (ga, gb) = (c.clearance(&mut s, &model, &qa), c.clearance(&mut s, &model, &qb));
        let end_gap = 2.0 * 3.0 * 15f64.to_radians().sin() - 0.3;
        assert!((ga.gap - end_gap).abs() < 1e-9 && (gb.gap - end_gap).abs() < 1e-9);
        let check = certify_motion(&c, &bound, &mut s, &model, (&qa, ga), (&qb, gb), MIN_SWEEP_STEP);
        let Motion::Contact { t, contact, .. } = check.motion else {
            panic!("{check:?}")
        };
        assert_eq!(t, 0.5, "the first midpoint is the straight arm");
        assert_eq!(c.describe(&contact), "link `tip` and obstacle `ball`");
    }

    #[test]
    fn a_free_sweep_is_certified_with_a_lower_bound_below_the_true_clearance() {
        // The ball 1 m above the base: the base sphere stays 1 − 0.3 = 0.7 m from it and
        // the tip √10 − 0.3 m, so the clearance is 0.7 m throughout.
        let ball = "[[obstacles]]\nkind = \"sphere\"\nradius = 0.2\nxyz = [0, 0, 1]\n";
        let (model, c) = arm(ball);
        let bound = SweepBound::new(c.geometry());
        let mut s = c.scratch();
        let (qa, qb) = ([-0.1, 0.2, 0.0], [0.1, 0.0, 0.4]);
        let (ga, gb) = (c.clearance(&mut s, &model, &qa), c.clearance(&mut s, &model, &qb));
        assert!((ga.gap - 0.7).abs() < 1e-9 && (gb.gap - 0.7).abs() < 1e-9);
        // M = 3.1·0.2 + 2.1·0.2 + 1.1·0.4 = 1.48 m > 0.7 + 0.7: one bisection at least.
        assert!((bound.displacement(&model, &qa, &qb) - 1.48).abs() < 1e-12);
        let check = certify_motion(&c, &bound, &mut s, &model, (&qa, ga), (&qb, gb), MIN_SWEEP_STEP);
        let Motion::Free { lower } = check.motion else {
            panic!("{check:?}")
        };
        assert!(lower > 0.0 && lower <= 0.7 + 1e-12, "{lower}");
        assert!(check.evaluations >= 1);
    }

    #[test]
    fn a_grazing_sweep_below_the_minimum_step_is_unproven() {
        // Both ends 1e-6 m from the ball, 0.01 rad apart: the bound (0.031 m) exceeds
        // the clearances at every interval wider than the step.
        let gap = 1e-6;
        let r = 3.0 + 0.1 + 0.2 + gap;
        let ball = format!("[[obstacles]]\nkind = \"sphere\"\nradius = 0.2\nxyz = [{r}, 0, 0.0]\n");
        let (model, c) = arm(&ball);
        let bound = SweepBound::new(c.geometry());
        let mut s = c.scratch();
        let (qa, qb) = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
        let ga = c.clearance(&mut s, &model, &qa);
        assert!((ga.gap - gap).abs() < 1e-9);
        // Same configuration: nothing moves, the motion is free.
        let same = certify_motion(&c, &bound, &mut s, &model, (&qa, ga), (&qb, ga), MIN_SWEEP_STEP);
        assert!(matches!(same.motion, Motion::Free { .. }), "{same:?}");
        let qc = [0.01, 0.0, 0.0];
        let gc = c.clearance(&mut s, &model, &qc);
        let check = certify_motion(&c, &bound, &mut s, &model, (&qa, ga), (&qc, gc), MIN_SWEEP_STEP);
        assert!(
            matches!(check.motion, Motion::Unproven { .. } | Motion::Contact { .. }),
            "{check:?}"
        );
    }
}
