//! [`SurveyRequest`]: a survey as a user asks for it (`dexspace survey`), every field
//! already of its checked type.
//!
//! Defaults (`angles 4`, `voxel 1.5`, `uniform:64`, 200 000 samples) make the
//! paper-7r survey (29 dexterity maps) finish in about a minute on two cores: one
//! such map takes ~2 s, against ~5 s at the paper's 1 m cube, which would make the
//! whole survey take 2–3 minutes. 64 uniform attitudes give each cube's D a standard
//! error ≤ 0.0625; the mean over the ~1000–2000 cubes of a case is far more precise
//! than that. 200 000 samples fill the 1.5 m grid: doubling them adds about 2 % of
//! (nearly unreachable) boundary cubes.

use super::SurveySettings;
use crate::attitude::AttitudeSet;
use crate::dexterity::MapEstimate;
use crate::grid::VoxelSize;
use crate::memory::MemoryLimit;
use crate::model::Model;
use crate::request::{self, RequestError};
use std::num::NonZeroUsize;

/// Default lock angles per joint.
pub const DEFAULT_ANGLES: usize = 4;
/// Most lock values per joint: one per degree of a full-turn joint. Each value is a
/// map build (about 2 s at the defaults), so a 7-joint arm at this bound is already
/// 2 521 maps; a finer scan of one joint is `recover`'s exact lock-range scan.
pub const MAX_ANGLES: usize = 360;
/// Default cube side (m).
pub const DEFAULT_VOXEL: f64 = 1.5;
/// Default attitude set.
pub const DEFAULT_ATTITUDES: &str = "uniform:64";
/// Default Monte Carlo samples per case.
pub const DEFAULT_SAMPLES: usize = 200_000;

/// A survey request; [`SurveyRequest::settings`] is what the survey runs with.
#[derive(Debug, Clone)]
pub struct SurveyRequest {
    /// Lock angles per joint (midpoints of `N` equal bins of the joint's limits),
    /// at most [`MAX_ANGLES`]; checked by [`angles`].
    pub angles: NonZeroUsize,
    /// Cube side `l`.
    pub voxel: VoxelSize,
    /// The attitudes tested at each cube centre.
    pub attitudes: AttitudeSet,
    /// Monte Carlo samples of each case's workspace.
    pub samples: NonZeroUsize,
    /// Seed of every random process (the same for every case).
    pub seed: u64,
    /// How much memory each case's build may use: the available memory by default.
    pub max_memory: MemoryLimit,
}

impl Default for SurveyRequest {
    /// The defaults above, seed 1.
    fn default() -> SurveyRequest {
        SurveyRequest {
            angles: NonZeroUsize::new(DEFAULT_ANGLES).expect("non-zero"),
            voxel: VoxelSize::new(DEFAULT_VOXEL).expect("1.5 m is a valid cube side"),
            attitudes: AttitudeSet::uniform(64).expect("64 rotations"),
            samples: NonZeroUsize::new(DEFAULT_SAMPLES).expect("non-zero"),
            seed: 1,
            max_memory: MemoryLimit::Available,
        }
    }
}

/// `--angles N` checked: `1 ≤ N ≤` [`MAX_ANGLES`].
pub fn angles(n: usize) -> Result<NonZeroUsize, RequestError> {
    let n = request::at_least_one("angles", n, "lock angle per joint")?;
    if n.get() > MAX_ANGLES {
        return Err(RequestError::new(
            "angles",
            n,
            format!("at most {MAX_ANGLES} lock values per joint (one per degree of a full turn)"),
        ));
    }
    Ok(n)
}

impl SurveyRequest {
    /// The lock values of every free joint of `model`, in joint order: `angles`
    /// midpoints of equal bins of its limits ([`super::lock_values`]; rad or m).
    pub fn lock_values(&self, model: &Model) -> Vec<Vec<f64>> {
        model
            .joints()
            .iter()
            .map(|j| super::lock_values(&j.limits, self.angles.get()))
            .collect()
    }

    /// The survey's settings.
    pub fn settings(&self) -> SurveySettings {
        SurveySettings {
            angles: self.angles.get(),
            voxel: self.voxel.get(),
            attitudes: self.attitudes.clone(),
            samples: self.samples.get(),
            seed: self.seed,
            max_memory: self.max_memory,
        }
    }

    /// What the survey of `model` will take ([`super::estimate`]).
    pub fn estimate(&self, model: &Model) -> Result<MapEstimate, super::SurveyError> {
        super::estimate(model, &self.settings())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_documented_ones() {
        let s = SurveyRequest::default().settings();
        assert_eq!((s.angles, s.voxel, s.samples, s.seed), (4, 1.5, 200_000, 1));
        assert_eq!(s.attitudes.spec_string(), "uniform:64");
        assert_eq!(AttitudeSet::parse(DEFAULT_ATTITUDES).unwrap().len(), 64);
    }

    #[test]
    fn angles_are_bounded() {
        assert_eq!(angles(1).unwrap().get(), 1);
        assert_eq!(angles(360).unwrap().get(), 360);
        assert_eq!(
            angles(0).unwrap_err().cli_line(),
            "--angles 0: need at least one lock angle per joint"
        );
        assert!(
            angles(361)
                .unwrap_err()
                .cli_line()
                .starts_with("--angles 361: at most 360")
        );
    }
}
