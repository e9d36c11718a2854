//! `survey`: the fault-tolerance survey (every joint locked at N angles) to CSV,
//! Markdown and two heat maps.
//!
//! The defaults and why: [`dexspace::survey::SurveyRequest`].

use super::args::{RobotArgs, parse_attitudes, parse_max_memory, parse_samples, parse_step, parse_voxel};
use super::progress::Bar;
use anyhow::{Context, Result, bail};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::Progress;
use dexspace::formats::export;
use dexspace::grid::VoxelSize;
use dexspace::io::policy::{OutputSet, Outputs, Sink};
use dexspace::report::{self, TableOptions};
use dexspace::survey::{self, Survey, SurveyCase, SurveyLock, SurveyProgress, SurveyRequest};
use serde_json::{Value, json};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub(crate) struct SurveyCmd {
    /// The robot (with `--lock`, the survey asks what a further failure costs).
    #[command(flatten)]
    robot: RobotArgs,
    /// Lock angles per joint, 1 to 360: the midpoints of N equal bins of the joint's
    /// limits, endpoints excluded (N = 4 and ±180° give -135°, -45°, 45°, 135°; an odd
    /// N on a symmetric range includes 0°).
    #[arg(long, default_value_t = NonZeroUsize::new(survey::DEFAULT_ANGLES).expect("non-zero"), value_parser = parse_angles)]
    angles: NonZeroUsize,
    /// Cube side l (m).
    #[arg(long, default_value = "1.5", value_parser = parse_voxel, allow_negative_numbers = true)]
    voxel: VoxelSize,
    /// Attitude set: `euler:DEG` (the Z-Y-X Euler grid of step DEG, (360/DEG)^3
    /// attitudes) or `uniform:N` (N super-Fibonacci SO(3) points).
    #[arg(long, value_name = "SET", default_value = survey::DEFAULT_ATTITUDES, value_parser = parse_attitudes)]
    attitudes: AttitudeSet,
    /// `--step DEG` is `--attitudes euler:DEG` (the former spelling).
    #[arg(long, hide = true, conflicts_with = "attitudes", value_parser = parse_step, allow_negative_numbers = true)]
    step: Option<AttitudeSet>,
    /// Monte Carlo samples per case.
    #[arg(long, default_value_t = NonZeroUsize::new(survey::DEFAULT_SAMPLES).expect("non-zero"), value_parser = parse_samples)]
    samples: NonZeroUsize,
    /// Seed of every random process (the same for every case).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (created if missing) for survey.csv, survey.md,
    /// survey_dexterity.png and survey_volume.png.
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// Print the survey as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
    /// Most memory a case's map build may use, e.g. `512M`, `2G` (default: the
    /// machine's available memory); a survey whose estimate exceeds it is refused.
    #[arg(long, value_name = "SIZE", value_parser = parse_max_memory)]
    max_memory: Option<dexspace::memory::MemoryLimit>,
    /// Compute one shard of the cases into OUT/survey-part.json (see docs/cluster.md).
    #[command(flatten)]
    shard: super::shard::ShardArgs,
    /// Double failures: lock every pair of joints together, each at the N values of
    /// --angles (N² cases per pair), and write survey_pairs.csv and one heat map per
    /// pair, survey_pairs_j<a>_j<b>.png (default: off, one joint at a time).
    #[arg(long)]
    pairs: bool,
}

/// One line per case on stderr (and the map-build bars when stderr is a terminal).
pub(crate) struct CaseLines {
    quiet: bool,
    bar: Bar,
    started: Mutex<Option<Instant>>,
}

impl CaseLines {
    /// One line per case on stderr (and map bars on a terminal) unless `quiet`.
    pub(crate) fn new(quiet: bool) -> CaseLines {
        CaseLines {
            quiet,
            bar: Bar::new(quiet),
            started: Mutex::new(None),
        }
    }
}

impl SurveyProgress for CaseLines {
    fn map_progress(&self) -> &dyn Progress {
        &self.bar
    }
    fn case_started(&self, _: usize, _: usize, _: Option<&SurveyLock>) {
        *self.started.lock().expect("timer lock") = Some(Instant::now());
    }
    fn case_finished(&self, index: usize, total: usize, case: &SurveyCase) {
        if self.quiet {
            return;
        }
        let seconds = self
            .started
            .lock()
            .expect("timer lock")
            .map_or(0.0, |t| t.elapsed().as_secs_f64());
        let what = match &case.lock {
            None => "healthy arm".to_string(),
            Some(l) => format!("{} locked at {}", l.label(), l.value_text()),
        };
        let width = total.to_string().len();
        errln!(
            "[{:>width$}/{total}] {what}: {} cubes ({:.1} m³), mean D {:.4}, kept {:.1} % ({seconds:.1} s)",
            index + 1,
            case.cubes,
            case.volume,
            case.mean_dexterity,
            100.0 * case.workspace_kept
        );
    }
}

/// clap's value parser for `--angles`: 1 to [`survey::MAX_ANGLES`] lock angles per joint.
fn parse_angles(text: &str) -> std::result::Result<NonZeroUsize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("--angles {text}: not a whole number"))?;
    survey::angles(n).map_err(|e| e.cli_line())
}

impl SurveyCmd {
    /// The library request of these arguments (each value checked by its parser).
    fn request(&self) -> SurveyRequest {
        SurveyRequest {
            angles: self.angles,
            voxel: self.voxel,
            attitudes: self.step.clone().unwrap_or_else(|| self.attitudes.clone()),
            samples: self.samples,
            seed: self.seed,
            max_memory: self.max_memory.unwrap_or_default(),
        }
    }

    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let settings = self.request().settings();
        self.robot.protect(outputs);
        let model = self.robot.load()?;
        if self.pairs {
            if self.shard.resolve()?.is_some() {
                bail!("--pairs cannot be sharded: run the pair survey whole");
            }
            self.create_out()?;
            return super::survey_pairs::run(&model, &settings, &self.out, self.json, self.quiet, outputs);
        }
        if model.dof() < 2 {
            bail!(
                "--robot {}: {} free joint(s); the survey locks one joint at a time and needs at least 2",
                self.robot.robot,
                model.dof()
            );
        }
        self.check_memory(&model, &settings)?;
        self.create_out()?;

        let progress = CaseLines {
            quiet: self.quiet,
            bar: Bar::new(self.quiet),
            started: Mutex::new(None),
        };
        if let Some(shard) = self.shard.resolve()? {
            let part = survey::part::compute(&model, &settings, shard, &progress)?;
            let path = survey::part::save(&part, &self.out, outputs)?;
            if self.json {
                outln!(
                    "{}",
                    json!({"shard": shard.to_string(), "cases": part.cases.len(), "tasks": part.tasks, "file": path.display().to_string()})
                );
            } else {
                outln!(
                    "survey shard {shard} of `{}`: {} of {} cases (healthy arm = case 0)",
                    model.name(),
                    part.cases.len(),
                    part.tasks
                );
                outln!("wrote {}", path.display());
            }
            return Ok(ExitCode::SUCCESS);
        }
        let result = survey::survey(&model, &settings, &progress)?;
        let files = write_outputs_with_curve(&self.out, &result, outputs)?;
        if !self.quiet {
            warn_degenerate(&result);
        }

        if self.json {
            let mut value = survey_json(&result);
            value["files"] = json!(files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>());
            outln!("{value}");
        } else {
            print_summary(&result, &files);
        }
        Ok(ExitCode::SUCCESS)
    }
}

impl SurveyCmd {
    /// Creates `--out` if missing; one line if it is not a directory.
    fn create_out(&self) -> Result<()> {
        if self.out.exists() && !self.out.is_dir() {
            bail!("--out `{}`: not a directory", self.out.display());
        }
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("--out `{}`: cannot create the directory", self.out.display()))
    }

    /// The survey's estimate (its largest case's map), refused in one line naming it
    /// and `--max-memory` past the limit; else one line on stderr unless `--quiet`.
    fn check_memory(&self, model: &dexspace::model::Model, settings: &survey::SurveySettings) -> Result<()> {
        let estimate = survey::estimate(model, settings)?;
        let budget = settings.max_memory.resolve();
        estimate
            .check(&budget)
            .map_err(|refusal| anyhow::anyhow!(refusal.cli_line()))?;
        if !self.quiet {
            let line = super::args::estimate_line(&estimate, &budget);
            errln!("{}", line.replacen("estimate:", "estimate (the largest case):", 1));
        }
        Ok(())
    }
}

/// The survey's summary lines (also printed by `dexspace merge` of survey parts).
pub fn print_summary(s: &Survey, files: &[PathBuf]) {
    let h = &s.healthy;
    outln!(
        "survey of `{}`: {} joints × {} lock angles, voxel {} m, {} attitudes ({}), {} samples, seed {}",
        s.robot,
        s.joints.len(),
        s.angles,
        s.voxel,
        s.attitude_count,
        s.attitudes,
        s.samples,
        s.seed
    );
    outln!(
        "healthy: {} cubes ({:.1} m³), mean D {:.4}",
        h.cubes,
        h.volume,
        h.mean_dexterity
    );
    let c = s.costliest_case();
    let l = c.lock.as_ref().expect("single-joint cases have a lock");
    outln!(
        "costliest failure: {} locked at {}: mean D {:.4} ({:+.4}), {:.1} % of the workspace kept",
        l.label(),
        l.value_text(),
        c.mean_dexterity,
        c.mean_dexterity - h.mean_dexterity,
        100.0 * c.workspace_kept
    );
    let j = s.costliest_joint();
    outln!(
        "costliest joint on average: {} (mean of mean D {:.4})",
        j.label(),
        j.mean_mean_dexterity
    );
    for f in files {
        outln!("wrote {}", f.display());
    }
}

/// Writes survey.csv, survey.md and the two heat maps into `dir`, staged and put
/// in place together (when `out` is a set, e.g. the demo's, with its files).
pub(crate) fn write_outputs(dir: &Path, s: &Survey, out: &impl Sink) -> Result<Vec<PathBuf>> {
    Ok(out.staged(|set| write_staged(dir, s, set))?.0)
}

/// [`write_outputs`] and survey_curve.png, mean D against the lock value per joint
/// (`survey` and `merge`; the demo keeps its own figure set).
pub(crate) fn write_outputs_with_curve(dir: &Path, s: &Survey, out: &impl Sink) -> Result<Vec<PathBuf>> {
    let files = out.staged(|set| {
        let mut files = write_staged(dir, s, set)?;
        let curve = dir.join("survey_curve.png");
        report::survey_curve(&curve, s, set)?;
        files.push(curve);
        Ok::<_, anyhow::Error>(files)
    })?;
    Ok(files.0)
}

/// One `warning:` line on stderr per case degenerate for the task.
pub(crate) fn warn_degenerate(s: &Survey) {
    for c in s.degenerate_cases() {
        let l = c.lock.as_ref().expect("single-joint cases have a lock");
        let why = c.degenerate.as_deref().unwrap_or_default();
        errln!(
            "warning: {} locked at {}: D = 0 by rank: {why}",
            l.label(),
            l.value_text()
        );
    }
}

fn write_staged(dir: &Path, s: &Survey, out: &OutputSet) -> Result<Vec<PathBuf>> {
    let csv = dir.join("survey.csv");
    export::write_csv(&csv, &Survey::CSV_COLUMNS, &s.csv_rows(), out)?;
    let md = dir.join("survey.md");
    let text = dexspace::report::markdown::survey(s);
    out.write_atomic(&md, |w| w.write_all(text.as_bytes()))?;

    let rows: Vec<String> = s.joints.iter().map(|j| j.label()).collect();
    let cols = column_labels(s);
    let table = |f: fn(&SurveyCase) -> f64| -> Vec<Vec<f64>> {
        (0..s.joints.len())
            .map(|j| (0..s.angles).map(|a| s.case(j, a).map_or(f64::NAN, f)).collect())
            .collect()
    };
    let same_values = cols.1;
    let col_title = if same_values {
        "lock angle".to_string()
    } else {
        format!(
            "lock value: midpoint of bin k of {} across the joint's limits",
            s.angles
        )
    };
    let options = |decimals| TableOptions {
        decimals,
        row_title: "locked joint".into(),
        col_title: col_title.clone(),
        ..TableOptions::default()
    };
    let dexterity_png = dir.join("survey_dexterity.png");
    report::heatmap_table(
        &dexterity_png,
        &format!(
            "{}: mean dexterity with one joint locked (healthy {:.3})",
            s.robot, s.healthy.mean_dexterity
        ),
        &rows,
        &cols.0,
        &table(|c| c.mean_dexterity),
        "mean D",
        &options(3),
        out,
    )?;
    let volume_png = dir.join("survey_volume.png");
    report::heatmap_table(
        &volume_png,
        &format!(
            "{}: workspace volume with one joint locked (healthy {:.0} m³)",
            s.robot, s.healthy.volume
        ),
        &rows,
        &cols.0,
        &table(|c| c.volume),
        "volume [m³]",
        &options(0),
        out,
    )?;
    Ok(vec![csv, md, dexterity_png, volume_png])
}

/// Column labels of the heat maps and whether every joint has the same lock values
/// (then the labels are those values; otherwise bin numbers).
fn column_labels(s: &Survey) -> (Vec<String>, bool) {
    let value = |j: usize, a: usize| s.case(j, a).and_then(|c| c.lock.as_ref());
    let same = (0..s.angles).all(|a| {
        let first = value(0, a);
        (0..s.joints.len()).all(|j| {
            let v = value(j, a);
            matches!((first, v), (Some(x), Some(y)) if x.kind == y.kind && (x.value - y.value).abs() < 1e-9)
        })
    });
    let labels = (0..s.angles)
        .map(|a| match value(0, a) {
            Some(l) if same => l.value_text(),
            _ => format!("bin {}", a + 1),
        })
        .collect();
    (labels, same)
}

fn case_json(c: &SurveyCase) -> Value {
    let lock = c.lock.as_ref().map(|l| {
        json!({
            "joint": l.number,
            "name": l.name,
            "angle_index": l.angle_index,
            "value": l.value,
            "degrees": l.degrees(),
        })
    });
    json!({
        "lock": lock,
        "cubes": c.cubes,
        "volume_m3": c.volume,
        "reachable_cubes": c.reachable_cubes,
        "mean_dexterity": c.mean_dexterity,
        "shared_cubes": c.shared_cubes,
        "workspace_kept": c.workspace_kept,
        "shared_mean_dexterity": c.shared_mean_dexterity,
        "healthy_shared_mean_dexterity": c.healthy_shared_mean_dexterity,
        "degenerate": c.degenerate,
    })
}

pub fn survey_json(s: &Survey) -> Value {
    let joints: Vec<Value> = s
        .joints
        .iter()
        .map(|j| {
            json!({
                "joint": j.number,
                "name": j.name,
                "worst_volume_m3": j.worst_volume,
                "mean_volume_m3": j.mean_volume,
                "worst_mean_dexterity": j.worst_mean_dexterity,
                "mean_mean_dexterity": j.mean_mean_dexterity,
                "worst_workspace_kept": j.worst_workspace_kept,
                "mean_workspace_kept": j.mean_workspace_kept,
                "worst_case": case_json(&s.cases[j.worst_case]),
            })
        })
        .collect();
    json!({
        "robot": s.robot,
        "angles": s.angles,
        "voxel": s.voxel,
        "attitudes": s.attitudes,
        "attitude_count": s.attitude_count,
        "samples": s.samples,
        "seed": s.seed,
        "healthy": case_json(&s.healthy),
        "cases": s.cases.iter().map(case_json).collect::<Vec<_>>(),
        "joints": joints,
        "costliest": case_json(s.costliest_case()),
        "costliest_joint": s.costliest_joint().number,
        "degenerate": s.degenerate_cases().map(case_json).collect::<Vec<_>>(),
    })
}
