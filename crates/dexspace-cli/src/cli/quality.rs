//! `map --quality` (the per-cube best local measure) and `--colour-by` of the figures.

use super::args::named;
use super::progress::Bar;
use anyhow::{Result, bail};
use dexspace::dexterity::quality::{self, QualityMeasure};
use dexspace::dexterity::{DexterityMap, MapQuality};
use dexspace::kinematics::measures::TaskRows;
use dexspace::model::Model;
use serde::Serialize;

/// Colour-bar label of every dexterity figure.
pub(crate) const D_LABEL: &str = "dexterity D";

/// `map --quality` and `--quality-rows`.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct QualityArgs {
    /// Also store per cube the best local measure over the IK solutions at its reached
    /// targets: `manipulability` (w = √det(J Jᵀ)) or `fault-tolerance` (k = min_i
    /// σ_m(J without column i)); docs/fault-tolerance.md (default: none, no quality).
    #[arg(long, value_parser = named::<QualityMeasure>())]
    pub(crate) quality: Option<QualityMeasure>,
    /// The Jacobian rows of `--quality`: all, position, orientation, or a list such as
    /// `x,y` (units mix with the rows: m per rad for x, y, z; rad per rad for rx, ry, rz).
    #[arg(long, value_name = "ROWS", default_value = "all", requires = "quality")]
    pub(crate) quality_rows: TaskRows,
}

impl QualityArgs {
    /// `map` with its quality attached, if `--quality` was given (`model` is the locked arm).
    pub(crate) fn apply(&self, model: &Model, map: DexterityMap, bar: &Bar) -> Result<DexterityMap> {
        let Some(measure) = self.quality else {
            return Ok(map);
        };
        let q = quality::compute(model, &map, measure, &self.quality_rows, bar)?;
        Ok(map.with_quality(q)?)
    }
}

/// `map --json`'s `quality`: the measure, its rows and its range over the cubes.
#[derive(Debug, Serialize)]
pub(crate) struct QualitySummary {
    measure: QualityMeasure,
    rows: String,
    /// Cubes with a value (at least one IK solution).
    cubes: usize,
    /// Largest and mean value over those cubes (null when there is none).
    max: Option<f64>,
    mean: Option<f64>,
    /// Wall-clock seconds of the quality pass (after the build; `map` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    seconds: Option<f64>,
}

impl QualitySummary {
    pub(crate) fn of(q: &MapQuality) -> QualitySummary {
        let values: Vec<f64> = q.values.iter().copied().filter(|v| v.is_finite()).collect();
        let n = values.len();
        QualitySummary {
            measure: q.spec.measure,
            rows: q.spec.rows.clone(),
            cubes: n,
            max: values.iter().copied().reduce(f64::max),
            mean: (n > 0).then(|| values.iter().sum::<f64>() / n as f64),
            seconds: None,
        }
    }

    /// With the pass's time (s).
    pub(crate) fn timed(self, seconds: f64) -> QualitySummary {
        QualitySummary {
            seconds: Some(seconds),
            ..self
        }
    }

    /// One line for `map`'s text summary.
    pub(crate) fn line(&self) -> String {
        let took = self.seconds.map_or(String::new(), |s| format!(", {s:.2} s"));
        match (self.max, self.mean) {
            (Some(max), Some(mean)) => format!(
                "quality {} (rows {}): {} cubes with a value, max {max:.6}, mean {mean:.6}{took}",
                self.measure, self.rows, self.cubes
            ),
            _ => format!(
                "quality {} (rows {}): no cube has a value{took}",
                self.measure, self.rows
            ),
        }
    }
}

/// What the figures colour the cubes by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ColourBy {
    /// The dexterity D.
    Dexterity,
    /// The map's quality (`map --quality`); cubes without a value are left out.
    Quality,
}

/// Per cube (cell order) the coloured value, and the colour bar's label.
pub(crate) fn colour_values(map: &DexterityMap, by: ColourBy) -> Result<(Vec<f64>, String)> {
    match by {
        ColourBy::Dexterity => Ok((map.points().map(|(_, d)| d).collect(), D_LABEL.into())),
        ColourBy::Quality => {
            let Some(q) = map.quality() else {
                bail!("--colour-by quality: the map has no quality section (build it with `map --quality`)");
            };
            Ok((q.values.clone(), format!("{} (rows {})", q.spec.measure, q.spec.rows)))
        }
    }
}
