//! Times for the samples of a joint path under per-joint speed and acceleration limits.
//!
//! The joint path is the polyline through the samples' joint vectors `q_0 … q_n`;
//! segment `k` moves `d_k = q_{k+1} − q_k` at a constant rate `r_k` (segments per
//! second), so its duration is `Δt_k = 1/r_k` and its joint velocity `v_k = d_k r_k`.
//! The limits hold for these finite differences:
//!
//! - speed: `|v_kj| ≤ vmax_j`;
//! - acceleration at an inner sample `k`: `|v_kj − v_(k−1)j| / ((Δt_(k−1) + Δt_k)/2) ≤ amax_j`;
//! - at rest at both ends: `|v_0j| / Δt_0 ≤ amax_j` and the same for the last segment.
//!
//! Method (conservative, one forward and one backward pass, O(n · joints)): write the
//! velocity change as `(d_k − d_(k−1)) r̄ + d̄ (r_k − r_(k−1))` with the mean rate `r̄`
//! and mean step `d̄`. The first part (the path's corner) takes half the acceleration
//! budget through a rate cap on both segments; the second (speeding up or slowing down)
//! the other half through `|r_k − r_(k−1)| · max(r_k, r_(k−1)) ≤ 1/κ_k`, which is
//! `r ≤ g(r_other) = (r_other + √(r_other² + 4/κ_k))/2` for either rate. Each segment
//! starts at its speed cap; the forward pass applies `r_k ≤ g(r_(k−1))`, the backward
//! pass `r_(k−1) ≤ g(r_k)`; as `g(x) ≥ x` the backward pass keeps what the forward
//! pass established, so every limit holds (the profile may be slower than optimal).
//!
//! Velocities reported per sample: zero at both ends, the mean of the two adjacent
//! segment velocities in between (so within the speed limits too).

use super::{TrajectoryError, TrajectorySample};
use crate::math::Real;
use crate::model::Model;
use std::f64::consts::PI;

/// Default joint speed limit where the robot file gives none (rad/s, or m/s for a
/// prismatic joint): 60°/s, a cautious speed for industrial arms near people.
pub const DEFAULT_MAX_JOINT_SPEED: Real = PI / 3.0;
/// Default joint acceleration limit where the robot file gives none (rad/s², or m/s²):
/// 180°/s², reaching the default speed in a third of a second.
pub const DEFAULT_MAX_JOINT_ACCELERATION: Real = PI;
/// Shortest segment duration (s) even where no joint moves: keeps times strictly increasing.
const MIN_SEGMENT_DURATION: Real = 1e-6;

/// Per free joint of a model, the speed (rad/s or m/s) and acceleration (rad/s² or m/s²) limits.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointRateLimits {
    /// Speed limit of each free joint.
    pub velocity: Vec<Real>,
    /// Acceleration limit of each free joint.
    pub acceleration: Vec<Real>,
}

impl JointRateLimits {
    /// The limits of `model`'s free joints: `velocity` for every joint when given, else
    /// each joint's [`crate::model::Joint::max_velocity`], else [`DEFAULT_MAX_JOINT_SPEED`];
    /// the same for `acceleration` with [`DEFAULT_MAX_JOINT_ACCELERATION`].
    pub fn of_model(model: &Model, velocity: Option<Real>, acceleration: Option<Real>) -> JointRateLimits {
        let joints = model.joints();
        JointRateLimits {
            velocity: joints
                .iter()
                .map(|j| velocity.or(j.max_velocity).unwrap_or(DEFAULT_MAX_JOINT_SPEED))
                .collect(),
            acceleration: joints
                .iter()
                .map(|j| {
                    acceleration
                        .or(j.max_acceleration)
                        .unwrap_or(DEFAULT_MAX_JOINT_ACCELERATION)
                })
                .collect(),
        }
    }

    fn validate(&self, dof: usize) -> Result<(), TrajectoryError> {
        for (field, values) in [
            ("velocity limits", &self.velocity),
            ("acceleration limits", &self.acceleration),
        ] {
            if values.len() != dof {
                return Err(TrajectoryError::Option {
                    field,
                    value: format!("{} values for {dof} free joints", values.len()),
                });
            }
            if let Some(v) = values.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
                return Err(TrajectoryError::Option {
                    field,
                    value: format!("{v} (each must be finite and > 0)"),
                });
            }
        }
        Ok(())
    }
}

/// Times and velocities of a trajectory's samples (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Timing {
    /// Time of each sample from the first (s), strictly increasing from 0.
    pub times: Vec<Real>,
    /// Joint velocity of each sample, one value per free joint (rad/s or m/s).
    pub velocities: Vec<Vec<Real>>,
}

impl Timing {
    /// Time of the last sample (s); 0 without samples.
    pub fn duration(&self) -> Real {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// Times the samples of a [`super::follow`] result of `model` under `limits`.
pub fn time_samples(
    model: &Model,
    samples: &[TrajectorySample],
    limits: &JointRateLimits,
) -> Result<Timing, TrajectoryError> {
    limits.validate(model.dof())?;
    if let Some(s) = samples.iter().find(|s| s.q.len() != model.dof()) {
        return Err(TrajectoryError::Option {
            field: "samples",
            value: format!(
                "a sample with {} joint values for {} free joints",
                s.q.len(),
                model.dof()
            ),
        });
    }
    let path: Vec<&[Real]> = samples.iter().map(|s| s.q.as_slice()).collect();
    Ok(time_path(&path, limits))
}

/// Times a joint path (one vector per sample, limits already checked).
fn time_path(path: &[&[Real]], limits: &JointRateLimits) -> Timing {
    let dof = limits.velocity.len();
    let steps: Vec<Vec<Real>> = path
        .windows(2)
        .map(|w| w[1].iter().zip(w[0]).map(|(b, a)| b - a).collect())
        .collect();
    let rates = segment_rates(&steps, limits);
    let mut times = Vec::with_capacity(path.len());
    let mut t = 0.0;
    times.push(t);
    for r in &rates {
        t += 1.0 / r;
        times.push(t);
    }
    let velocity = |k: usize| -> Vec<Real> { steps[k].iter().map(|d| d * rates[k]).collect() };
    let velocities = (0..path.len())
        .map(|k| {
            if k == 0 || k + 1 == path.len() {
                vec![0.0; dof]
            } else {
                velocity(k - 1)
                    .iter()
                    .zip(velocity(k))
                    .map(|(a, b)| (a + b) / 2.0)
                    .collect()
            }
        })
        .collect();
    Timing { times, velocities }
}

/// `g(x) = (x + √(x² + 4/κ))/2`: the largest rate next to a segment of rate `x`.
fn neighbour_rate(kappa: Real, x: Real) -> Real {
    if kappa > 0.0 {
        (x + (x * x + 4.0 / kappa).sqrt()) / 2.0
    } else {
        Real::INFINITY
    }
}

/// The rate of each segment (segments per second), see the module docs.
fn segment_rates(steps: &[Vec<Real>], limits: &JointRateLimits) -> Vec<Real> {
    let (vmax, amax) = (&limits.velocity, &limits.acceleration);
    let n = steps.len();
    // Speed caps.
    let mut rates: Vec<Real> = steps
        .iter()
        .map(|d| {
            d.iter()
                .zip(vmax)
                .filter(|(d, _)| **d != 0.0)
                .fold(1.0 / MIN_SEGMENT_DURATION, |r, (d, v)| r.min(v / d.abs()))
        })
        .collect();
    // From rest and to rest: |d_j| r² ≤ amax_j on the first and the last segment.
    let rest_cap = |d: &[Real]| {
        d.iter()
            .zip(amax)
            .filter(|(d, _)| **d != 0.0)
            .fold(Real::INFINITY, |r, (d, a)| r.min((a / d.abs()).sqrt()))
    };
    if n > 0 {
        rates[0] = rates[0].min(rest_cap(&steps[0]));
        rates[n - 1] = rates[n - 1].min(rest_cap(&steps[n - 1]));
    }
    // Corners take half the budget: |Δd_j| r² ≤ amax_j / 2 on both segments.
    let mut kappa = vec![0.0; n];
    for k in 1..n {
        let (a, b) = (&steps[k - 1], &steps[k]);
        let mut corner = Real::INFINITY;
        for j in 0..a.len() {
            let turn = (b[j] - a[j]).abs();
            if turn > 0.0 {
                corner = corner.min((amax[j] / (2.0 * turn)).sqrt());
            }
            kappa[k] = Real::max(kappa[k], (a[j] + b[j]).abs() / amax[j]);
        }
        rates[k - 1] = rates[k - 1].min(corner);
        rates[k] = rates[k].min(corner);
    }
    for k in 1..n {
        rates[k] = rates[k].min(neighbour_rate(kappa[k], rates[k - 1]));
    }
    for k in (1..n).rev() {
        rates[k - 1] = rates[k - 1].min(neighbour_rate(kappa[k], rates[k]));
    }
    rates
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One joint moving `length` rad in `n` equal steps.
    fn straight(length: Real, n: usize) -> Vec<Vec<Real>> {
        (0..=n).map(|i| vec![length * i as Real / n as Real]).collect()
    }

    fn limits(v: Real, a: Real) -> JointRateLimits {
        JointRateLimits {
            velocity: vec![v],
            acceleration: vec![a],
        }
    }

    #[test]
    fn a_long_straight_move_cruises_at_the_speed_limit() {
        // 2 rad at ≤ 1 rad/s, ≤ 2 rad/s²: a bang-coast-bang profile takes 2 + 1/2 = 2.5 s,
        // never less (time at top speed L/v plus v/a for speeding up and slowing down).
        let path = straight(2.0, 2000);
        let refs: Vec<&[Real]> = path.iter().map(Vec::as_slice).collect();
        let timing = time_path(&refs, &limits(1.0, 2.0));
        let t = timing.duration();
        assert!(t >= 2.5 - 0.01, "{t} s beats the bang-coast-bang optimum");
        // Conservative by at most a factor 4 on the ramps (half budget, max-rate bound).
        assert!(t <= 2.0 + 4.0 * 0.5, "{t} s");
        // The middle sample moves at the limit.
        let mid = timing.velocities[1000][0];
        assert!((mid - 1.0).abs() < 1e-9, "{mid}");
    }

    #[test]
    fn a_reversal_stops_the_joint() {
        // Out 0.1 rad and back: the velocity must change sign, through a stop.
        let mut path = straight(0.1, 10);
        path.extend(straight(0.1, 10).into_iter().rev().skip(1));
        let refs: Vec<&[Real]> = path.iter().map(Vec::as_slice).collect();
        let timing = time_path(&refs, &limits(1.0, 1.0));
        let t = &timing.times;
        for k in 1..path.len() - 1 {
            let v0 = (path[k][0] - path[k - 1][0]) / (t[k] - t[k - 1]);
            let v1 = (path[k + 1][0] - path[k][0]) / (t[k + 1] - t[k]);
            let a = (v1 - v0) / ((t[k + 1] - t[k - 1]) / 2.0);
            assert!(a.abs() <= 1.0 + 1e-9, "sample {k}: {a} rad/s²");
        }
    }
}
