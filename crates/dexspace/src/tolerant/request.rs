//! [`TolerantRequest`]: a failure-tolerant map as a user asks for it, every field
//! of its checked type; the ranges are checked against the model by
//! [`TolerantRequest::limits`].

use crate::dexterity::MapRequest;
use crate::ik::lock_range;
use crate::math::Real;
use crate::model::{JointLimits, Model};
use crate::request::RequestError;

/// Default coarse step of the lock-range scans (rad): the library's, 128 a turn.
pub const DEFAULT_SCAN_STEP: Real = lock_range::DEFAULT_SCAN_STEP;

/// LM random restarts per lock value (100 iterations each, LM's defaults, not the
/// map's fast budget) where the locked chain has no analytic
/// solver (position task, non-decomposing chains): a few, since the scan asks many
/// neighbouring values and a miss at one shows as a gap of one sample.
pub const SCAN_RESTARTS: usize = 8;

/// One artificial range: joint `joint` (0-based, the robot as first loaded) kept
/// within `[lower, upper]` (rad or m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRange {
    /// The joint, 0-based in the robot as first loaded.
    pub joint: usize,
    /// Lower end (rad or m).
    pub lower: Real,
    /// Upper end (rad or m).
    pub upper: Real,
}

/// A tolerant map request: the map's settings (grid, attitude set or task,
/// samples, seed, solver, memory) and the artificial ranges.
#[derive(Debug, Clone)]
pub struct TolerantRequest {
    /// The map settings of the pre-failure map (and the grid of the result).
    pub map: MapRequest,
    /// Artificial ranges; a joint without one keeps its limits.
    pub ranges: Vec<JointRange>,
    /// The lock-range scans' coarse step (rad or m).
    pub scan_step: Real,
}

impl Default for TolerantRequest {
    /// The map's defaults, every joint's range its limits, the default scan step.
    fn default() -> TolerantRequest {
        TolerantRequest {
            map: MapRequest::default(),
            ranges: Vec::new(),
            scan_step: DEFAULT_SCAN_STEP,
        }
    }
}

impl TolerantRequest {
    /// The ranges A of every free joint of `model` (model order): the given ones,
    /// the limits elsewhere. Errors (field `range`): a joint that is not free, a
    /// joint given twice, an empty (LO = HI) or reversed range, a range outside the limits,
    /// a bad scan step.
    pub fn limits(&self, model: &Model) -> Result<Vec<JointLimits>, RequestError> {
        if !(self.scan_step > 0.0 && self.scan_step.is_finite()) {
            return Err(RequestError::new(
                "scan_step",
                self.scan_step,
                "must be a positive step (rad or m)",
            ));
        }
        let mut limits: Vec<JointLimits> = model.joints().iter().map(|j| j.limits).collect();
        let mut given = vec![false; limits.len()];
        for r in &self.ranges {
            let value = format!("{}={}..{}", r.joint + 1, r.lower, r.upper);
            let bad = |message: String| RequestError::new("range", &value, message);
            let Some(p) = model.joints().iter().position(|j| j.source_index == r.joint) else {
                return Err(bad(format!(
                    "joint {} is not a free joint of `{}`",
                    r.joint + 1,
                    model.name()
                )));
            };
            let j = &model.joints()[p];
            if given[p] {
                return Err(bad(format!("joint {} has two ranges", r.joint + 1)));
            }
            given[p] = true;
            if !(r.lower.is_finite() && r.upper.is_finite()) {
                return Err(bad("the ends must be finite".into()));
            }
            if r.lower > r.upper {
                return Err(bad("LO > HI: not a range".into()));
            }
            if r.lower == r.upper {
                return Err(bad("empty range (LO = HI): the joint could not move".into()));
            }
            if r.lower < j.limits.lower || r.upper > j.limits.upper {
                return Err(bad(format!(
                    "leaves joint {}'s limits [{}, {}] ({})",
                    r.joint + 1,
                    j.limits.lower,
                    j.limits.upper,
                    if j.kind == crate::model::JointKind::Revolute {
                        "rad"
                    } else {
                        "m"
                    }
                )));
            }
            limits[p] = JointLimits {
                lower: r.lower,
                upper: r.upper,
            };
        }
        Ok(limits)
    }
}
