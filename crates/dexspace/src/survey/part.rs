//! Sharded surveys: a shard computes its share of the survey's cases (task 0 the
//! healthy arm, task `n + 1` case `n` of [`super::plan`]) into a part file; a merge
//! of all parts gives the [`Survey`] an unsharded run gives, because every case is
//! an ordinary map build whose result depends only on the model, the lock and the
//! settings, and [`super::assemble`] measures and summarises the same cells in the
//! same order either way.
//!
//! The part file, `survey-part.json`, is JSON: `{"content_hash", "part"}` where the
//! hash is the FNV-1a of the serialised `part`.

use super::{CaseCells, Survey, SurveyError, SurveyLock, SurveyProgress, SurveySettings};
use crate::attitude::AttitudeSet;
use crate::io::policy::Sink;
use crate::model::Model;
use crate::shard::{MergeError, Shard, check_complete, content_hash};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the part file inside a shard's output folder.
pub const PART_FILE: &str = "survey-part.json";
/// Version of the part format.
pub const PART_FORMAT_VERSION: u32 = 1;

/// Everything that determines a survey, as recorded in each part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartSettings {
    /// dexspace version.
    pub tool_version: String,
    /// Robot name.
    pub robot: String,
    /// [`Model::fingerprint`] of the surveyed model, hex.
    pub model_fingerprint: String,
    /// Lock values per joint.
    pub angles: usize,
    /// Cube side (m).
    pub voxel: f64,
    /// Attitude set specification.
    pub attitudes: String,
    /// [`AttitudeSet::fingerprint`], hex.
    pub attitude_fingerprint: String,
    /// Monte Carlo samples per case.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
}

impl PartSettings {
    fn of(model: &Model, settings: &SurveySettings) -> PartSettings {
        PartSettings {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: model.name().to_string(),
            model_fingerprint: format!("{:016x}", model.fingerprint()),
            angles: settings.angles,
            voxel: settings.voxel,
            attitudes: settings.attitudes.spec_string(),
            attitude_fingerprint: format!("{:016x}", settings.attitudes.fingerprint()),
            samples: settings.samples,
            seed: settings.seed,
        }
    }
}

/// One computed case of a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartCase {
    /// Task number: 0 for the healthy arm, `n + 1` for case `n`.
    pub task: usize,
    /// The lock (`None` for the healthy arm).
    pub lock: Option<SurveyLock>,
    /// The case's measured cells.
    pub cells: CaseCells,
}

/// A shard's share of a survey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurveyPart {
    /// [`PART_FORMAT_VERSION`].
    pub format_version: u32,
    /// The survey's settings.
    pub settings: PartSettings,
    /// Which shard this is.
    pub shard: Shard,
    /// Tasks of the whole survey (cases + 1).
    pub tasks: usize,
    /// This shard's tasks, in increasing order.
    pub cases: Vec<PartCase>,
}

#[derive(Serialize, Deserialize)]
struct PartFile {
    content_hash: String,
    part: SurveyPart,
}

/// Computes `shard`'s share of the survey of `model` (refused as the whole survey
/// would be when its estimate exceeds the memory limit).
pub fn compute(
    model: &Model,
    settings: &SurveySettings,
    shard: Shard,
    progress: &dyn SurveyProgress,
) -> Result<SurveyPart, SurveyError> {
    super::check_memory(model, settings)?;
    let locks = super::plan(model, settings)?;
    let tasks = locks.len() + 1;
    let mut cases = Vec::new();
    for task in shard.tasks(tasks) {
        let lock = task.checked_sub(1).map(|n| &locks[n]);
        progress.case_started(task, tasks, lock);
        let cells = super::run_case(model, settings, lock, progress.map_progress())?;
        cases.push(PartCase {
            task,
            lock: lock.cloned(),
            cells,
        });
    }
    Ok(SurveyPart {
        format_version: PART_FORMAT_VERSION,
        settings: PartSettings::of(model, settings),
        shard,
        tasks,
        cases,
    })
}

/// The part file in the shard folder `dir`: what [`save`] writes and [`load`] reads.
pub fn part_path(dir: &Path) -> PathBuf {
    dir.join(PART_FILE)
}

/// Writes `part` to `dir/survey-part.json`, atomically, to `out`.
pub fn save(part: &SurveyPart, dir: &Path, out: &impl Sink) -> Result<PathBuf, crate::io::IoError> {
    let body = serde_json::to_vec(part).expect("parts serialise");
    let file = PartFile {
        content_hash: content_hash(&body),
        part: part.clone(),
    };
    let bytes = serde_json::to_vec(&file).expect("parts serialise");
    let path = part_path(dir);
    out.write_atomic(&path, |w| w.write_all(&bytes))?;
    Ok(path)
}

/// Reads the part in folder `dir` ([`part_path`]), checking its content hash and
/// format. A caller that writes outputs too protects that file.
pub fn load(dir: &Path) -> Result<SurveyPart, MergeError> {
    let path = part_path(dir);
    // A part is a small JSON table; bounded like a plan CSV.
    let bytes = crate::io::input::read(&path, crate::io::input::InputKind::PlanCsv)?;
    let file: PartFile = serde_json::from_slice(&bytes)
        .map_err(|e| MergeError::part(&path, format!("not a dexspace survey part: {e}")))?;
    if file.part.format_version != PART_FORMAT_VERSION {
        return Err(MergeError::part(
            &path,
            format!(
                "survey part format {} is not supported (this dexspace reads {PART_FORMAT_VERSION})",
                file.part.format_version
            ),
        ));
    }
    let body = serde_json::to_vec(&file.part).expect("parts serialise");
    if content_hash(&body) != file.content_hash {
        return Err(MergeError::part(
            &path,
            "content hash mismatch: the part is corrupt or was edited",
        ));
    }
    Ok(file.part)
}

/// Merges the parts in `dirs` into the survey an unsharded run gives, after checking
/// that they are all shards of one survey, each once.
pub fn merge(dirs: &[PathBuf]) -> Result<Survey, MergeError> {
    let mut parts = Vec::with_capacity(dirs.len());
    for dir in dirs {
        parts.push((part_path(dir), load(dir)?));
    }
    let checks: Vec<(&Path, Shard, &PartSettings)> = parts
        .iter()
        .map(|(path, p)| (path.as_path(), p.shard, &p.settings))
        .collect();
    check_complete(&checks)?;
    let (first_path, first) = &parts[0];
    let tasks = first.tasks;
    let mut slots: Vec<Option<PartCase>> = vec![None; tasks];
    for (path, part) in &parts {
        if part.tasks != tasks {
            return Err(MergeError::part(
                path,
                format!("has {} survey tasks, {} has {tasks}", part.tasks, first_path.display()),
            ));
        }
        let expected: Vec<usize> = part.shard.tasks(tasks).collect();
        let got: Vec<usize> = part.cases.iter().map(|c| c.task).collect();
        if got != expected {
            return Err(MergeError::part(
                path,
                format!("holds tasks {got:?}, but shard {} owns {expected:?}", part.shard),
            ));
        }
        for case in &part.cases {
            slots[case.task] = Some(case.clone());
        }
    }
    let settings = &first.settings;
    let attitudes = AttitudeSet::parse(&settings.attitudes)
        .ok()
        .filter(|a| format!("{:016x}", a.fingerprint()) == settings.attitude_fingerprint)
        .ok_or_else(|| {
            MergeError::part(
                first_path,
                format!("attitude set `{}` cannot be rebuilt", settings.attitudes),
            )
        })?;
    let survey_settings = SurveySettings {
        angles: settings.angles,
        voxel: settings.voxel,
        attitudes,
        samples: settings.samples,
        seed: settings.seed,
        max_memory: crate::memory::MemoryLimit::Available,
    };
    let mut slots = slots.into_iter().map(|s| s.expect("every task checked present"));
    let healthy = slots.next().expect("task 0 exists");
    let malformed = |m: &str| MergeError::Set(format!("the parts do not form a survey: {m}"));
    if healthy.lock.is_some() {
        return Err(malformed("task 0 is not the healthy arm"));
    }
    let mut cases = Vec::with_capacity(tasks - 1);
    for case in slots {
        let lock = case.lock.ok_or_else(|| malformed("a lock case has no lock"))?;
        cases.push((lock, case.cells));
    }
    if settings.angles == 0 || cases.len() % settings.angles != 0 {
        return Err(malformed("the cases are not whole joints"));
    }
    Ok(super::assemble(
        &settings.robot,
        &survey_settings,
        &healthy.cells,
        cases,
    ))
}
