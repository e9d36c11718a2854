//! `tolerant`: the failure-tolerant dexterity space (docs/fault-tolerance.md), a
//! `.dexmap` whose dexterity is D_FT, read by `query`, `plot`, `view`, `export`
//! and `plan`. The definitions and defaults: [`dexspace::tolerant`].

use super::args::{RobotArgs, estimate_line, output_path, parse_joint_value, task_warning};
use super::map::MapArgs;
use super::progress::Bar;
use crate::cli::out;
use anyhow::{Result, anyhow, bail};
use dexspace::dexterity::{ArtificialRange, mapfile};
use dexspace::io::policy::{Outputs, Sink};
use dexspace::model::{JointKind, Model};
use dexspace::tolerant::{
    self, JointRange, OptimiseOptions, OptimiseStep, Tolerant, TolerantError, TolerantRequest, TolerantSummary,
};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub(crate) struct TolerantCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// An artificial range `J=LO..HI` (J as `--lock` reads it; degrees by default,
    /// suffix `rad`; metres for prismatic joints), within the joint's limits, LO < HI.
    /// Repeatable; a joint without one keeps its limits.
    #[arg(long = "range", value_name = "J=LO..HI")]
    ranges: Vec<String>,
    #[command(flatten)]
    map: MapArgs,
    /// The lock-range scans' coarse step (degrees; rad or m with a suffix as for
    /// `--range`): 128 a turn by default.
    #[arg(long, value_name = "STEP")]
    scan_step: Option<String>,
    /// Search the ranges maximising the tolerant volume (area for a planar arm) by
    /// coordinate ascent from the middle quarter of the given ranges.
    #[arg(long)]
    optimise_ranges: bool,
    /// With `--optimise-ranges`: rank range sets by the tolerant volume, then by the
    /// soft tolerant volume (per cube reached before a failure, its best attitude's
    /// product over joints of the share of the joint's lock samples that keep it), so
    /// the ascent climbs where the volume is flat at 0. Slower: every lock sample is
    /// evaluated (default: off, the volume alone).
    #[arg(long, requires = "optimise_ranges")]
    soft: bool,
    /// With `--optimise-ranges`: start at the given ranges themselves (steps: an
    /// eighth of each span) and search within the joints' limits, e.g. to refine an
    /// earlier ascent on a finer grid (default: off, the middle quarter of the given
    /// ranges, searched within them).
    #[arg(long, requires = "optimise_ranges")]
    from_given: bool,
    /// Keep finished work (the pre-failure map's blocks, then the tolerant stage's cube
    /// blocks) in this folder (created if missing) and, run again with the same inputs
    /// after an interrupt, resume from it: the same map, byte for byte. A folder of
    /// another build is refused (default: none, no checkpoint).
    #[arg(long, value_name = "DIR", conflicts_with = "optimise_ranges")]
    checkpoint: Option<PathBuf>,
    /// Rounds of `--optimise-ranges`.
    #[arg(long, default_value_t = tolerant::DEFAULT_MAX_ITERATIONS)]
    iterations: usize,
    /// Output map file (.dexmap): D_FT per cube, the ranges in its header.
    #[arg(long)]
    out: PathBuf,
    /// Also write the map's figures into this directory (created if missing)
    /// (default: none, no figures).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    figures: super::figures::FigureArgs,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// `tolerant --json`.
#[derive(Debug, Serialize)]
struct TolerantJson<'a> {
    #[serde(flatten)]
    summary: &'a TolerantSummary,
    /// Wall-clock time of the build (s; with `--optimise-ranges`, of the whole ascent).
    build_seconds: f64,
    /// The task warnings of the healthy arm.
    warnings: Vec<String>,
    /// `--optimise-ranges`: the best ranges, their objective and every round.
    #[serde(skip_serializing_if = "Option::is_none")]
    optimise: Option<OptimiseJson<'a>>,
}

#[derive(Debug, Serialize)]
struct OptimiseJson<'a> {
    ranges: &'a [ArtificialRange],
    /// m³, or m² when `planar`.
    objective: f64,
    planar: bool,
    history: &'a [OptimiseStep],
}

/// Parses `J=LO..HI` against `model`.
fn parse_range(model: &Model, text: &str) -> Result<JointRange> {
    let bad = |why: &str| anyhow!("--range `{text}`: {why}");
    let (j, span) = text
        .split_once('=')
        .ok_or_else(|| bad("expected J=LO..HI, e.g. --range 2=-90..90"))?;
    let (lo, hi) = span.split_once("..").ok_or_else(|| bad("expected LO..HI"))?;
    if lo.trim().is_empty() || hi.trim().is_empty() {
        return Err(bad("empty range: give both LO and HI"));
    }
    let p = model.resolve_joint(j).map_err(|e| bad(&e.to_string()))?;
    let joint = &model.joints()[p];
    let value = |v: &str| parse_joint_value(v, joint.kind).map_err(|e| bad(&e.to_string()));
    let range = JointRange {
        joint: joint.source_index,
        lower: value(lo)?,
        upper: value(hi)?,
    };
    let one = TolerantRequest {
        ranges: vec![range],
        ..TolerantRequest::default()
    };
    one.limits(model).map_err(|e| bad(&e.message))?;
    Ok(range)
}

impl TolerantCmd {
    fn request(&self, model: &Model) -> Result<TolerantRequest> {
        let ranges = self
            .ranges
            .iter()
            .map(|r| parse_range(model, r))
            .collect::<Result<Vec<_>>>()?;
        let scan_step = match &self.scan_step {
            None => tolerant::DEFAULT_SCAN_STEP,
            Some(s) => parse_joint_value(s, JointKind::Revolute).map_err(|e| anyhow!("--scan-step `{s}`: {e}"))?,
        };
        let request = TolerantRequest {
            map: self.map.request(),
            ranges,
            scan_step,
        };
        request.limits(model).map_err(|e| anyhow!(e.cli_line()))?;
        Ok(request)
    }

    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        let model = self.robot.load()?;
        let request = self.request(&model)?;
        self.map.settings_for(&model)?;
        output_path(&self.out, "--out", outputs)?;
        if self.optimise_ranges && self.iterations == 0 {
            bail!("--iterations 0: the ascent needs at least one round");
        }
        let warnings: Vec<String> = task_warning(&model, request.map.task()).into_iter().collect();
        for w in &warnings {
            errln!("warning: {w}");
        }
        let bar = Bar::new(self.quiet);
        let estimate = tolerant::estimate(&model, &request).map_err(cli_error)?;
        let budget = request.map.max_memory.resolve();
        estimate
            .total()
            .check(&budget)
            .map_err(|refusal| anyhow!(refusal.cli_line()))?;
        bar.note(&format!(
            "{}; lock scans at most {:.2e} coarse evaluations",
            estimate_line(&estimate.total(), &budget),
            estimate.scan_evaluations as f64
        ));
        let started = Instant::now();
        let (result, optimised) = if self.optimise_ranges {
            let options = OptimiseOptions {
                max_iterations: self.iterations,
                soft: self.soft,
                from_given: self.from_given,
                ..OptimiseOptions::default()
            };
            let json = self.json;
            let mut line = |s: &OptimiseStep| {
                let text = step_line(s);
                if json { errln!("{text}") } else { outln!("{text}") }
            };
            let o = tolerant::optimise(&model, &request, &options, &mut line).map_err(cli_error)?;
            (o.best.clone(), Some(o))
        } else {
            let checkpoint = self.checkpoint.as_deref();
            let built = tolerant::build_checkpointed(&model, &request, &bar, checkpoint, outputs).map_err(cli_error)?;
            (built, None)
        };
        let seconds = started.elapsed().as_secs_f64();
        self.save(&result, outputs)?;
        let s = &result.summary;
        for d in &s.degenerate {
            errln!("warning: {}", dexspace::text::one_line(d));
        }
        if self.json {
            let optimise = optimised.as_ref().map(|o| OptimiseJson {
                ranges: &o.ranges,
                objective: o.objective,
                planar: o.planar,
                history: &o.history,
            });
            out::json(
                &TolerantJson {
                    summary: s,
                    build_seconds: seconds,
                    warnings,
                    optimise,
                },
                false,
            )?;
        } else {
            print_summary(s, seconds);
            outln!("wrote {}", self.out.display());
        }
        Ok(ExitCode::SUCCESS)
    }

    fn save(&self, result: &Tolerant, outputs: &Outputs) -> Result<()> {
        outputs.staged(|set| -> Result<()> {
            mapfile::save(&result.map, &self.out, set)?;
            if let Some(dir) = &self.plot {
                super::figures::create_dir(dir, "--plot")?;
                let stem = super::figures::stem_of(&self.out);
                super::figures::map_figures(dir, &result.map, &self.figures.for_map(&stem), set)?;
            }
            Ok(())
        })?;
        Ok(())
    }
}

/// One line of a library error (a memory refusal as `map` words it).
fn cli_error(e: TolerantError) -> anyhow::Error {
    match e {
        TolerantError::Memory(refusal) => anyhow!(refusal.cli_line()),
        TolerantError::Request(r) => anyhow!(r.cli_line()),
        other => anyhow!(other),
    }
}

fn ranges_text(ranges: &[[f64; 2]]) -> String {
    ranges
        .iter()
        .map(|r| format!("[{:.2}°, {:.2}°]", r[0].to_degrees(), r[1].to_degrees()))
        .collect::<Vec<_>>()
        .join(" × ")
}

fn step_line(s: &OptimiseStep) -> String {
    let soft = s.soft_objective.map_or(String::new(), |v| format!(", soft {v:.4}"));
    format!(
        "round {}: {} → objective {:.4}{soft} ({} range sets evaluated): A = {}",
        s.iteration,
        s.action,
        s.objective,
        s.evaluations,
        ranges_text(&s.ranges)
    )
}

fn print_summary(s: &TolerantSummary, seconds: f64) {
    let ranges: Vec<[f64; 2]> = s.ranges.iter().map(|r| [r.lower, r.upper]).collect();
    outln!(
        "failure-tolerant space of `{}`, task {}, voxel {} m, {} attitudes, A = {}",
        dexspace::text::one_line(&s.robot),
        s.task.name(),
        s.voxel,
        s.attitudes,
        ranges_text(&ranges)
    );
    let area = s.tolerant_area.map_or(String::new(), |a| format!(", area {a:.4} m²"));
    outln!(
        "{} workspace cubes, {} with D > 0 before a failure, {} tolerant (volume {:.4} m³{area}); mean D {:.4} → D_FT {:.4}",
        s.workspace_cubes,
        s.cubes_before,
        s.tolerant_cubes,
        s.tolerant_volume,
        s.mean_dexterity_before,
        s.mean_dexterity
    );
    let worst: Vec<String> = s
        .worst_failures
        .iter()
        .map(|w| format!("joint {}: {}", w.joint, w.cubes))
        .collect();
    outln!(
        "worst failure by joint (cubes): {}",
        if worst.is_empty() {
            "none".into()
        } else {
            worst.join(", ")
        }
    );
    outln!("{seconds:.2} s");
}
