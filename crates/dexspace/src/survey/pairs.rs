//! Double failures (`survey --pairs`, docs/survey.md): every pair of free joints
//! locked together, each at the survey's `N` lock values ([`super::lock_values`]), so
//! `N²` cases per joint pair and `C(n, 2)·N²` in all; the mean dexterity of each.
//!
//! A case is the dexterity map of the model with both joints locked, built with the
//! survey's map settings ([`SurveySettings::map_settings`]: sampled workspace, fast
//! effort, the same seed for every case), so a case's mean D is the `mean_dexterity`
//! of `map --lock a=x --lock b=y --workspace sampled` with the same voxel, attitudes,
//! samples and seed. Cases run one after another, each build parallel inside.
//!
//! Two locks on a 6- or 7-joint arm leave 4 or 5 free joints, too few for the pose
//! task: such a survey wants `--attitudes directions:N` or `position`, and every case
//! whose locked chain cannot meet the task carries the warning
//! ([`crate::dexterity::task_warning`]).

use super::{SurveyError, SurveyLock, SurveySettings, plan};
use crate::dexterity::{self, MapError, MapEstimate, Progress};
use crate::fault;
use crate::math::Real;
use crate::model::{LockedJoint, Model};

/// One double-failure case: joints `a` and `b` (a before b in joint order) locked.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCase {
    /// The first locked joint and its value.
    pub a: SurveyLock,
    /// The second locked joint and its value.
    pub b: SurveyLock,
    /// Workspace cubes of the case's map.
    pub cubes: usize,
    /// `cubes · l³` (m³).
    pub volume: Real,
    /// Mean dexterity over the case's workspace cubes.
    pub mean_dexterity: Real,
    /// Why the locked chain cannot meet the task, if it cannot (too few free joints,
    /// collinear axes); `None` otherwise.
    pub warning: Option<String>,
}

/// The result of [`survey_pairs`].
#[derive(Debug, Clone, PartialEq)]
pub struct PairSurvey {
    /// Robot name.
    pub robot: String,
    /// Lock values per joint.
    pub angles: usize,
    /// Cube side (m).
    pub voxel: Real,
    /// Attitude set, e.g. `directions:50`.
    pub attitudes: String,
    /// Monte Carlo samples per case.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Mean dexterity of the model as given (no further lock).
    pub healthy_mean_dexterity: Real,
    /// Every case: joint pairs (a, b) with a < b in joint order, then a's lock values,
    /// then b's, increasing: case `(p, ka, kb)` is `cases[p·N² + ka·N + kb]`.
    pub cases: Vec<PairCase>,
}

impl PairSurvey {
    /// The joint pairs (0-based indices into the surveyed model's joints), in case order.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        let per = self.angles * self.angles;
        self.cases.chunks(per).map(|c| (c[0].a.joint, c[0].b.joint)).collect()
    }

    /// The `N × N` cases of pair number `p` (in [`PairSurvey::pairs`] order), row `ka`
    /// the first joint's lock value, column `kb` the second's.
    pub fn grid(&self, p: usize) -> Vec<&[PairCase]> {
        let per = self.angles * self.angles;
        self.cases[p * per..(p + 1) * per].chunks(self.angles).collect()
    }

    /// The case that costs the most mean dexterity (the first on ties).
    pub fn worst(&self) -> &PairCase {
        self.cases
            .iter()
            .reduce(|w, c| if c.mean_dexterity < w.mean_dexterity { c } else { w })
            .expect("a pair survey has at least one case")
    }
}

/// The double-failure cases of `model` after validating `settings` (as [`plan`]),
/// in [`PairSurvey::cases`] order. Refused on a model with fewer than 3 free joints:
/// two locks must leave one free.
pub fn plan_pairs(model: &Model, settings: &SurveySettings) -> Result<Vec<(SurveyLock, SurveyLock)>, SurveyError> {
    if model.dof() < 3 {
        return Err(SurveyError::Settings {
            field: "pairs",
            message: format!(
                "`{}` has {} free joint(s): locking two must leave at least one free (need 3 or more)",
                model.name(),
                model.dof()
            ),
        });
    }
    let singles = plan(model, settings)?;
    let n = settings.angles;
    let mut out = Vec::new();
    for a in 0..model.dof() {
        for b in a + 1..model.dof() {
            for ka in 0..n {
                for kb in 0..n {
                    out.push((singles[a * n + ka].clone(), singles[b * n + kb].clone()));
                }
            }
        }
    }
    Ok(out)
}

/// `model` with both locks of a case applied.
fn locked_pair(model: &Model, a: &SurveyLock, b: &SurveyLock) -> Result<Model, SurveyError> {
    let locks = [
        LockedJoint::new(model, a.source_index(), a.value)?,
        LockedJoint::new(model, b.source_index(), b.value)?,
    ];
    Ok(fault::lock(model, &locks)?)
}

/// What the pair survey will take: the number of maps it builds (cases, plus the
/// model as given) and the estimate of its largest map ([`MapEstimate`]; cases run
/// one after another and keep a few numbers each).
pub fn estimate_pairs(model: &Model, settings: &SurveySettings) -> Result<(usize, MapEstimate), SurveyError> {
    let cases = plan_pairs(model, settings)?;
    let map_settings = settings.map_settings();
    let mut worst = MapEstimate::of(model, &map_settings);
    // Lock values do not change the reach bound much; every case is checked anyway.
    for (a, b) in &cases {
        let e = MapEstimate::of(&locked_pair(model, a, b)?, &map_settings);
        if e.peak_bytes > worst.peak_bytes {
            worst = e;
        }
    }
    Ok((cases.len() + 1, worst))
}

/// Runs the pair survey of `model` (see the module docs): refused before the first
/// map when the largest map's estimate exceeds the settings' memory limit.
/// `on_case(index, total, case)` follows every case.
pub fn survey_pairs(
    model: &Model,
    settings: &SurveySettings,
    progress: &dyn Progress,
    on_case: &dyn Fn(usize, usize, &PairCase),
) -> Result<PairSurvey, SurveyError> {
    let (_, estimate) = estimate_pairs(model, settings)?;
    estimate.check(&settings.max_memory.resolve()).map_err(MapError::from)?;
    let map_settings = settings.map_settings();
    let task = settings.attitudes.task();
    let healthy = dexterity::build_within(model, &map_settings, settings.max_memory, progress)?;
    let plan = plan_pairs(model, settings)?;
    let total = plan.len();
    let mut cases = Vec::with_capacity(total);
    for (n, (a, b)) in plan.into_iter().enumerate() {
        let locked = locked_pair(model, &a, &b)?;
        let map = dexterity::build_within(&locked, &map_settings, settings.max_memory, progress)?;
        let warning = dexterity::task_warning(&locked, task, |t| format!("the attitude set `{}`", t.attitudes_hint()));
        let case = PairCase {
            a,
            b,
            cubes: map.len(),
            volume: map.len() as Real * map.voxel().powi(3),
            mean_dexterity: map.mean_dexterity(),
            warning,
        };
        on_case(n, total, &case);
        cases.push(case);
    }
    Ok(PairSurvey {
        robot: model.name().to_string(),
        angles: settings.angles,
        voxel: settings.voxel,
        attitudes: settings.attitudes.spec_string(),
        samples: settings.samples,
        seed: settings.seed,
        healthy_mean_dexterity: healthy.mean_dexterity(),
        cases,
    })
}
