//! `survey --pairs`: double failures, every pair of joints locked together at N
//! values each (`dexspace::survey::pairs`), to CSV, JSON and one heat map per joint pair.

use anyhow::{Result, bail};
use dexspace::formats::export;
use dexspace::io::policy::{OutputSet, Outputs, Sink};
use dexspace::model::Model;
use dexspace::report::{self, TableOptions};
use dexspace::survey::pairs::{self, PairCase, PairSurvey};
use dexspace::survey::{SurveyLock, SurveySettings};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Columns of survey_pairs.csv: 1-based joint numbers, lock angles (deg; NaN for a
/// prismatic joint), the case's metrics, and the lock values in rad or m.
const CSV_COLUMNS: [&str; 9] = [
    "joint_a",
    "lock_a_deg",
    "joint_b",
    "lock_b_deg",
    "mean_dexterity",
    "volume_m3",
    "cubes",
    "lock_a_value",
    "lock_b_value",
];

/// Runs the pair survey of `model` into `out` (a directory, created by the caller).
pub(crate) fn run(
    model: &Model,
    settings: &SurveySettings,
    out: &Path,
    json: bool,
    quiet: bool,
    outputs: &Outputs,
) -> Result<ExitCode> {
    check_and_announce(model, settings, quiet)?;
    let bar = super::progress::Bar::new(quiet);
    let started = Instant::now();
    let on_case = |n: usize, total: usize, c: &PairCase| {
        if !quiet {
            let width = total.to_string().len();
            errln!(
                "[{:>width$}/{total}] {} at {} and {} at {}: {} cubes, mean D {:.4} ({:.1} s)",
                n + 1,
                c.a.label(),
                c.a.value_text(),
                c.b.label(),
                c.b.value_text(),
                c.cubes,
                c.mean_dexterity,
                started.elapsed().as_secs_f64()
            );
        }
    };
    let result = pairs::survey_pairs(model, settings, &bar, &on_case)?;
    let (files, _) = outputs.staged(|set| write_staged(out, &result, set))?;
    let warned = result.cases.iter().filter(|c| c.warning.is_some()).count();
    if !quiet && warned > 0 {
        let first = result
            .cases
            .iter()
            .find_map(|c| c.warning.as_deref())
            .unwrap_or_default();
        errln!(
            "warning: {warned} of {} cases cannot meet the task: {first}",
            result.cases.len()
        );
    }
    if json {
        let mut value = pairs_json(&result);
        value["files"] = json!(files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>());
        outln!("{value}");
    } else {
        print_summary(&result, &files);
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuses a survey that would leave no joint free or whose largest case exceeds the
/// memory budget, before any map is built; unless `quiet`, says how many maps it builds.
fn check_and_announce(model: &Model, settings: &SurveySettings, quiet: bool) -> Result<()> {
    if model.dof() < 3 {
        bail!(
            "--pairs: `{}` has {} free joint(s); locking two joints must leave one free (3 or more needed)",
            model.name(),
            model.dof()
        );
    }
    let (maps, estimate) = pairs::estimate_pairs(model, settings)?;
    let budget = settings.max_memory.resolve();
    estimate
        .check(&budget)
        .map_err(|refusal| anyhow::anyhow!(refusal.cli_line()))?;
    if !quiet {
        let pairs = model.dof() * (model.dof() - 1) / 2;
        errln!(
            "pair survey: {pairs} joint pairs × {}² lock values = {} maps (and the arm as given)",
            settings.angles,
            maps - 1
        );
        let line = super::args::estimate_line(&estimate, &budget);
        errln!("{}", line.replacen("estimate:", "estimate (the largest case):", 1));
    }
    Ok(())
}

/// The text summary: the survey's settings, the worst double failure, the files written.
fn print_summary(result: &PairSurvey, files: &[PathBuf]) {
    let w = result.worst();
    outln!(
        "pair survey of `{}`: {} joint pairs × {}² lock values, voxel {} m, {} ({} samples, seed {})",
        result.robot,
        result.pairs().len(),
        result.angles,
        result.voxel,
        result.attitudes,
        result.samples,
        result.seed
    );
    outln!(
        "as given: mean D {:.4}; worst double failure: {} at {} and {} at {}: mean D {:.4}",
        result.healthy_mean_dexterity,
        w.a.label(),
        w.a.value_text(),
        w.b.label(),
        w.b.value_text(),
        w.mean_dexterity
    );
    for f in files {
        outln!("wrote {}", f.display());
    }
}

fn degrees(l: &SurveyLock) -> f64 {
    l.degrees().unwrap_or(f64::NAN)
}

/// survey_pairs.csv and survey_pairs_j<a>_j<b>.png (mean D, rows a's lock values,
/// columns b's) for every joint pair.
fn write_staged(dir: &Path, s: &PairSurvey, out: &OutputSet) -> Result<Vec<PathBuf>> {
    let csv = dir.join("survey_pairs.csv");
    let rows: Vec<Vec<f64>> = s
        .cases
        .iter()
        .map(|c| {
            vec![
                c.a.number as f64,
                degrees(&c.a),
                c.b.number as f64,
                degrees(&c.b),
                c.mean_dexterity,
                c.volume,
                c.cubes as f64,
                c.a.value,
                c.b.value,
            ]
        })
        .collect();
    export::write_csv(&csv, &CSV_COLUMNS, &rows, out)?;
    let mut files = vec![csv];
    for p in 0..s.pairs().len() {
        let grid = s.grid(p);
        let (a, b) = (&grid[0][0].a, &grid[0][0].b);
        let row_labels: Vec<String> = grid.iter().map(|r| r[0].a.value_text()).collect();
        let col_labels: Vec<String> = grid[0].iter().map(|c| c.b.value_text()).collect();
        let values: Vec<Vec<f64>> = grid
            .iter()
            .map(|r| r.iter().map(|c| c.mean_dexterity).collect())
            .collect();
        let png = dir.join(format!("survey_pairs_j{}_j{}.png", a.number, b.number));
        report::heatmap_table(
            &png,
            &format!(
                "{}: mean D with {} and {} locked (as given {:.3})",
                s.robot,
                a.label(),
                b.label(),
                s.healthy_mean_dexterity
            ),
            &row_labels,
            &col_labels,
            &values,
            "mean D",
            &TableOptions {
                decimals: 3,
                value_range: Some((0.0, 1.0)),
                row_title: format!("{} lock value", a.label()),
                col_title: format!("{} lock value", b.label()),
                ..TableOptions::default()
            },
            out,
        )?;
        files.push(png);
    }
    Ok(files)
}

fn lock_json(l: &SurveyLock) -> Value {
    json!({"joint": l.number, "name": l.name, "angle_index": l.angle_index, "value": l.value, "degrees": l.degrees()})
}

/// `survey --pairs --json`.
fn pairs_json(s: &PairSurvey) -> Value {
    let pairs: Vec<Value> = (0..s.pairs().len())
        .map(|p| {
            let grid = s.grid(p);
            let mean: Vec<Vec<f64>> = grid
                .iter()
                .map(|r| r.iter().map(|c| c.mean_dexterity).collect())
                .collect();
            let flat = mean.iter().flatten().copied();
            json!({
                "joints": [grid[0][0].a.number, grid[0][0].b.number],
                "values_a": grid.iter().map(|r| r[0].a.value).collect::<Vec<_>>(),
                "values_b": grid[0].iter().map(|c| c.b.value).collect::<Vec<_>>(),
                "mean_dexterity": mean,
                "worst_mean_dexterity": flat.clone().fold(f64::INFINITY, f64::min),
                "mean_of_mean_dexterity": flat.sum::<f64>() / (s.angles * s.angles) as f64,
            })
        })
        .collect();
    let w = s.worst();
    json!({
        "robot": s.robot,
        "angles": s.angles,
        "voxel": s.voxel,
        "attitudes": s.attitudes,
        "samples": s.samples,
        "seed": s.seed,
        "healthy_mean_dexterity": s.healthy_mean_dexterity,
        "pairs": pairs,
        "worst": {"a": lock_json(&w.a), "b": lock_json(&w.b), "mean_dexterity": w.mean_dexterity, "cubes": w.cubes},
        "cases": s.cases.iter().map(|c| json!({
            "a": lock_json(&c.a),
            "b": lock_json(&c.b),
            "cubes": c.cubes,
            "volume_m3": c.volume,
            "mean_dexterity": c.mean_dexterity,
            "warning": c.warning,
        })).collect::<Vec<_>>(),
    })
}
