//! `workspace`, `map`, `export` and `plot`.

use super::args::{
    RobotArgs, estimate_line, named, output_path, parse_attitudes, parse_max_memory, parse_samples, parse_step,
    parse_voxel, request_error, task_warning,
};
use super::progress::Bar;
use crate::cli::out;
use anyhow::{Result, bail};
use dexspace::attitude::{AttitudeSet, Task};
use dexspace::dexterity::mapfile;
use dexspace::dexterity::shard::MapShard;
use dexspace::dexterity::{
    self, DexterityMap, MapEffort, MapEstimate, MapRequest, MapSettings, WorkspaceMode, checkpoint,
};
use dexspace::formats::export;
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::io::policy::{Outputs, Sink};
use dexspace::memory::{Budget, MemoryLimit};
use dexspace::model::Model;
use dexspace::shard::Shard;
use serde::Serialize;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `--samples` when not given ([`dexterity::DEFAULT_SAMPLES`]).
pub(crate) const DEFAULT_SAMPLES: NonZeroUsize = NonZeroUsize::new(dexterity::DEFAULT_SAMPLES).expect("non-zero");

#[derive(Debug, Clone, clap::Args)]
pub(crate) struct MapArgs {
    /// Cube side l (m).
    #[arg(long, default_value = "1", value_parser = parse_voxel, allow_negative_numbers = true)]
    pub(crate) voxel: VoxelSize,
    /// The targets at each cube centre, and with them the IK task: `euler:DEG` (the
    /// paper's Z-Y-X Euler grid of step DEG: (360/DEG)^3 attitudes, 125 for 72) or
    /// `uniform:N` (N super-Fibonacci SO(3) points) for the pose task (6 constraints);
    /// `directions:N` (N spherical Fibonacci tool z directions, the roll about each
    /// free) for the axis task (5 constraints); `position` for the position task (the
    /// tool position only, 3 constraints, D ∈ {0, 1}).
    #[arg(long, value_name = "SET", default_value = dexterity::DEFAULT_ATTITUDES, value_parser = parse_attitudes)]
    pub(crate) attitudes: AttitudeSet,
    /// `--step DEG` is `--attitudes euler:DEG` (the former spelling).
    #[arg(long, hide = true, conflicts_with = "attitudes", value_parser = parse_step, allow_negative_numbers = true)]
    pub(crate) step: Option<AttitudeSet>,
    /// Monte Carlo samples of the workspace.
    #[arg(long, default_value_t = DEFAULT_SAMPLES, value_parser = parse_samples)]
    pub(crate) samples: NonZeroUsize,
    /// Seed of every random process.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Reference mode: a large IK restart budget (slow).
    #[arg(long)]
    pub(crate) exhaustive: bool,
    /// Workspace cubes: `filled` (default: the sampled cubes closed by a flood fill
    /// with position-only IK at the centres of neighbouring cubes, no holes) or
    /// `sampled` (the paper's: cubes Monte Carlo samples fell in).
    #[arg(long, value_parser = named::<WorkspaceMode>(), default_value_t = WorkspaceMode::Filled)]
    pub(crate) workspace: WorkspaceMode,
    /// Solver deciding each (cube, attitude) pair: `auto` (default: analytic where
    /// the chain decomposes, exact within the joint limits: the pose task on a 6R
    /// chain, the axis task on a 5R chain that decomposes with a virtual tool roll,
    /// and on a healthy 7R chain without collision checks the pose task by a 1-D
    /// search over an end joint whose lock leaves a closed form, lock values 0.70°
    /// apart, `robot` names the joint: it finds pairs LM misses and is faster than LM
    /// on the paper arm, the Panda and the iiwa, docs/performance.md; numeric
    /// elsewhere), `analytic` (exit 2 where it cannot) or `numeric` (LM).
    #[arg(long = "ik", value_parser = named::<IkMethod>(), default_value_t = IkMethod::Auto)]
    pub(crate) ik: IkMethod,
    /// Most memory the build may use, e.g. `512M`, `2G` (K, M, G, T: powers of 1024;
    /// no unit: bytes). A build whose estimate exceeds it is refused before it starts
    /// (default: the machine's available memory; docs/files-and-safety.md).
    #[arg(long, value_name = "SIZE", value_parser = parse_max_memory)]
    pub(crate) max_memory: Option<MemoryLimit>,
}

impl MapArgs {
    /// The library request of these arguments.
    pub(crate) fn request(&self) -> MapRequest {
        MapRequest {
            voxel: self.voxel,
            attitudes: self.step.clone().unwrap_or_else(|| self.attitudes.clone()),
            samples: self.samples,
            seed: self.seed,
            workspace: self.workspace,
            effort: if self.exhaustive {
                MapEffort::Exhaustive
            } else {
                MapEffort::Fast
            },
            ik: self.ik,
            max_memory: self.limit(),
            collision: None,
        }
    }

    /// `--max-memory`, or the available memory.
    pub(crate) fn limit(&self) -> MemoryLimit {
        self.max_memory.unwrap_or_default()
    }

    /// The estimate of building `settings` for `model`, `block` attitudes at a time,
    /// refused (one line naming it and `--max-memory`) past the limit; else printed
    /// before the progress bars.
    pub(crate) fn check_memory(
        &self,
        model: &Model,
        settings: &MapSettings,
        block: usize,
        bar: &Bar,
    ) -> Result<(MapEstimate, Budget)> {
        let estimate = MapEstimate::of_block(model, settings, block);
        let budget = self.limit().resolve();
        estimate
            .check(&budget)
            .map_err(|refusal| anyhow::anyhow!(refusal.cli_line()))?;
        bar.note(&estimate_line(&estimate, &budget));
        Ok((estimate, budget))
    }

    /// The settings for `model` ([`MapRequest::settings_for`]): `--ik analytic` only
    /// where the analytic solver decides the pairs (one line, exit 2, otherwise).
    pub(crate) fn settings_for(&self, model: &Model) -> Result<MapSettings> {
        self.request().settings_for(model).map_err(request_error)
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct WorkspaceCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Monte Carlo samples.
    #[arg(long, default_value_t = DEFAULT_SAMPLES, value_parser = parse_samples)]
    samples: NonZeroUsize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output points: `.csv` (header x,y,z) or `.npy` (N×3 float64), metres; `-` writes
    /// the CSV to stdout (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also draw the paper's Fig. 5 (3D scatter) to this PNG (default: none, not drawn).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl WorkspaceCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        let model = self.robot.load()?;
        if let Some(o) = &self.out {
            output_path(o, "--out", outputs)?;
            if self.json && export::is_stdout(o) {
                bail!("--out - writes the points to stdout; it cannot be combined with --json");
            }
        }
        if let Some(p) = &self.plot {
            output_path(p, "--plot", outputs)?;
        }
        let samples = dexspace::workspace::sample(&model, self.samples.get(), self.seed)?;
        let rows: Vec<Vec<f64>> = samples.positions.iter().map(|p| vec![p.x, p.y, p.z]).collect();
        outputs.staged(|set| -> Result<()> {
            if let Some(out) = &self.out {
                export::write_table(out, &["x", "y", "z"], &rows, set)?;
            }
            if let Some(plot) = &self.plot {
                let pts: Vec<[f64; 3]> = samples.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
                super::figures::workspace_figure(plot, &model, &pts, set)?;
            }
            Ok(())
        })?;
        let b = &samples.bounds;
        if self.out.as_deref().is_some_and(export::is_stdout) {
            // The CSV is on stdout; the summary would corrupt it.
            return Ok(ExitCode::SUCCESS);
        }
        if self.json {
            let summary = WorkspaceSummary {
                samples: samples.len(),
                bounds_min: [b.min.x, b.min.y, b.min.z],
                bounds_max: [b.max.x, b.max.y, b.max.z],
            };
            out::json(&summary, false)?;
        } else {
            outln!(
                "{} Monte Carlo samples of `{}` ({} free joints), seed {}",
                samples.len(),
                model.name(),
                model.dof(),
                self.seed
            );
            outln!(
                "bounds  x [{:.3}, {:.3}]  y [{:.3}, {:.3}]  z [{:.3}, {:.3}] m",
                b.min.x,
                b.max.x,
                b.min.y,
                b.max.y,
                b.min.z,
                b.max.z
            );
            if let Some(o) = &self.out {
                outln!("wrote {}", o.display());
            }
            if let Some(p) = &self.plot {
                outln!("wrote {}", p.display());
            }
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// `workspace --json`.
#[derive(Serialize)]
struct WorkspaceSummary {
    samples: usize,
    bounds_min: [f64; 3],
    bounds_max: [f64; 3],
}

/// Loads a map whose header matches `model` + `settings`, or builds and saves one
/// at once by `outputs` (a cache: not staged with a command's other outputs, and
/// not protected, so a rebuild replaces it). Returns the map and whether it was reused.
pub(crate) fn load_or_build(
    model: &Model,
    settings: &MapSettings,
    path: &Path,
    quiet: bool,
    outputs: &Outputs,
) -> Result<(DexterityMap, bool)> {
    let expected = dexterity::MapHeader::expected(model, settings);
    if path.exists() {
        if !mapfile::looks_like_map(path) {
            bail!(
                "{}: exists and is not a dexspace map; refusing to overwrite it",
                path.display()
            );
        }
        if let Ok(map) = mapfile::load(path)
            && map.header().same_settings(&expected)
        {
            return Ok((map, true));
        }
    }
    let map = dexterity::build(model, settings, &Bar::new(quiet))?;
    mapfile::save(&map, path, outputs)?;
    Ok((map, false))
}

#[derive(Debug, clap::Args)]
pub(crate) struct MapCmd {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    map: MapArgs,
    #[command(flatten)]
    collision: super::collision::CollisionArgs,
    /// Output map file (.dexmap).
    #[arg(long)]
    out: PathBuf,
    /// Also write the paper's Figs. 6–9 into this directory (created if missing), named
    /// after the --out stem (`<stem>_dexterity_space.png`, `<stem>_section_x0.png`, …)
    /// (default: none, no figures).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    figures: super::figures::FigureArgs,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Print JSON: {"voxels","reachable_voxels","mean_dexterity","seconds","ik_queries"}.
    #[arg(long)]
    json: bool,
    /// Build one shard of the attitudes into a shard file for `dexspace merge`.
    #[command(flatten)]
    shard: super::shard::ShardArgs,
    /// Save finished attitude blocks here; the same command run again resumes from them
    /// (default: none, no checkpoints).
    #[arg(long, value_name = "DIR")]
    checkpoint: Option<PathBuf>,
    #[command(flatten)]
    quality: super::quality::QualityArgs,
}

/// `map --json` (and the start of `bench map --json`): what the map holds and
/// what building it cost.
#[derive(Debug, Serialize)]
pub(crate) struct MapSummary {
    voxels: usize,
    reachable_voxels: usize,
    mean_dexterity: f64,
    /// Wall-clock seconds of the build (measured here; never stored in the map).
    seconds: f64,
    ik_queries: u64,
    ik_searches: u64,
    ik_iterations: u64,
    attitudes: usize,
    voxel: f64,
    /// `sampled` or `filled`.
    workspace: WorkspaceMode,
    /// Workspace cubes Monte Carlo samples fell in.
    sampled_voxels: usize,
    /// Workspace cubes the fill added.
    added_voxels: usize,
    /// `pose`, `axis` or `position`.
    task: Task,
    /// The solver that decided the pairs: `analytic` or `numeric`.
    ik: IkMethod,
    /// (cube, attitude) pairs the analytic solver decided (no IK query counted).
    analytic_pairs: u64,
    /// Pairs rejected by the unreachability certificates before any numeric search.
    certificate_rejected: u64,
    /// Pairs decided unreachable by the chain's generic rank (a degenerate lock), none searched.
    rank_decided: u64,
    /// Problems found before building (e.g. too few free joints for the task).
    warnings: Vec<String>,
    /// Empty cubes enclosed by the workspace (not connected to the outside of its
    /// bounding box through empty cubes).
    interior_holes: usize,
    /// What the build was estimated to take before it started (`map --json` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    estimate: Option<EstimateSummary>,
    /// The per-cube quality's measure, rows and range (`map --quality` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    quality: Option<super::quality::QualitySummary>,
    /// The collision checks the pairs passed (maps built with them only).
    #[serde(skip_serializing_if = "Option::is_none")]
    collision: Option<dexspace::dexterity::CollisionSpec>,
    /// (cube, attitude) pairs reached kinematically but only in collision, apart
    /// from the kinematically unreachable ones (maps built with collision checks only).
    #[serde(skip_serializing_if = "Option::is_none")]
    blocked_by_collision: Option<u64>,
}

/// `map --json`'s `estimate`: the bounds the build was checked against.
#[derive(Debug, Serialize)]
pub(crate) struct EstimateSummary {
    /// At most this many workspace cubes.
    cubes: u64,
    /// At most this many (cube, attitude) pairs.
    pairs: u64,
    /// Estimated peak memory (bytes).
    peak_bytes: u64,
    /// The limit it was checked against (bytes).
    limit_bytes: u64,
    /// The reach bound the cube count comes from (m).
    reach: f64,
}

impl EstimateSummary {
    pub(crate) fn of(e: &MapEstimate, budget: &Budget) -> EstimateSummary {
        EstimateSummary {
            cubes: e.cubes,
            pairs: e.pairs,
            peak_bytes: e.peak_bytes,
            limit_bytes: budget.bytes,
            reach: e.reach,
        }
    }
}

impl MapSummary {
    pub(crate) fn new(map: &DexterityMap, seconds: f64) -> MapSummary {
        let s = map.stats();
        MapSummary {
            voxels: map.len(),
            reachable_voxels: map.reachable_cells(),
            mean_dexterity: map.mean_dexterity(),
            seconds,
            ik_queries: s.ik_queries,
            ik_searches: s.ik_searches,
            ik_iterations: s.ik_iterations,
            attitudes: map.attitude_count(),
            voxel: map.voxel(),
            workspace: map.header().workspace,
            task: map.header().task,
            ik: map.header().ik,
            analytic_pairs: s.analytic_pairs,
            certificate_rejected: s.certificate_rejected,
            rank_decided: s.rank_decided,
            warnings: Vec::new(),
            sampled_voxels: map.workspace_counts().sampled,
            added_voxels: map.workspace_counts().added,
            interior_holes: map.interior_holes(),
            estimate: None,
            quality: map.quality().map(super::quality::QualitySummary::of),
            collision: map.header().collision,
            blocked_by_collision: map.header().collision.map(|_| s.collision_blocked),
        }
    }
}

/// Writes `shard`'s share of `map` (built with `map --shard`) to `out` and reports it.
fn save_map_shard(
    map: &DexterityMap,
    shard: Shard,
    out: &Path,
    seconds: f64,
    json: bool,
    outputs: &Outputs,
) -> Result<ExitCode> {
    let part = MapShard::of_map(map, shard);
    part.save(out, outputs)?;
    if json {
        let mut value = serde_json::to_value(MapSummary::new(map, seconds))?;
        value["shard"] = serde_json::json!(shard.to_string());
        value["shard_attitudes"] = serde_json::json!(part.owned());
        outln!("{value}");
    } else {
        outln!(
            "shard {shard} of the dexterity map of `{}`: {} of {} attitudes in {} workspace cubes, {seconds:.2} s",
            map.robot(),
            part.owned(),
            map.attitude_count(),
            map.len()
        );
        outln!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Builds a map under `limit` and measures how long it took (s).
pub(crate) fn timed_build(
    model: &Model,
    settings: &MapSettings,
    limit: MemoryLimit,
    bar: &Bar,
) -> Result<(DexterityMap, f64)> {
    let started = Instant::now();
    let map = dexterity::build_within(model, settings, limit, bar)?;
    Ok((map, started.elapsed().as_secs_f64()))
}

impl MapCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        let model = self.robot.load()?;
        let mut settings = self.map.settings_for(&model)?;
        settings.collision = self.collision.shared_checker(&self.robot)?;
        output_path(&self.out, "--out", outputs)?;
        let warnings: Vec<String> = task_warning(&model, settings.attitudes.task()).into_iter().collect();
        for w in &warnings {
            errln!("warning: {w}");
        }
        let shard = self.shard.resolve()?;
        if shard.is_some() && self.plot.is_some() {
            bail!("--plot needs the whole map: draw it after `dexspace merge`");
        }
        if shard.is_some() && self.quality.quality.is_some() {
            bail!("--quality needs the whole map: build it without --shard");
        }
        let bar = Bar::new(self.quiet);
        let share = shard.unwrap_or(Shard::WHOLE);
        let mut block = share.tasks(settings.attitudes.len()).count();
        if self.checkpoint.is_some() {
            block = block.min(checkpoint::BLOCK_ATTITUDES);
        }
        let (estimate, budget) = self.map.check_memory(&model, &settings, block, &bar)?;
        let limit = self.map.limit();
        let (map, seconds) = if shard.is_none() && self.checkpoint.is_none() {
            timed_build(&model, &settings, limit, &bar)?
        } else {
            let started = Instant::now();
            let dir = self.checkpoint.as_deref();
            let map = checkpoint::build_share(&model, &settings, share, dir, limit, &bar, outputs)?;
            (map, started.elapsed().as_secs_f64())
        };
        if let Some(shard) = shard {
            return save_map_shard(&map, shard, &self.out, seconds, self.json, outputs);
        }
        let started = Instant::now();
        let map = self.quality.apply(&model, map, &bar)?;
        let quality_seconds = started.elapsed().as_secs_f64();
        // The map and its figures land together or not at all.
        outputs.staged(|set| -> Result<()> {
            mapfile::save(&map, &self.out, set)?;
            if let Some(dir) = &self.plot {
                super::figures::create_dir(dir, "--plot")?;
                let stem = super::figures::stem_of(&self.out);
                super::figures::map_figures(dir, &map, &self.figures.for_map(&stem), set)?;
            }
            Ok(())
        })?;
        if self.json {
            let summary = MapSummary {
                warnings,
                estimate: Some(EstimateSummary::of(&estimate, &budget)),
                quality: map
                    .quality()
                    .map(|q| super::quality::QualitySummary::of(q).timed(quality_seconds)),
                ..MapSummary::new(&map, seconds)
            };
            out::json(&summary, false)?;
        } else {
            print_map(&model, &map, seconds);
            if let Some(q) = map.quality() {
                let summary = super::quality::QualitySummary::of(q).timed(quality_seconds);
                outln!("{}", summary.line());
            }
            outln!("wrote {}", self.out.display());
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// `map`'s text summary: the arm and settings, the cubes and their dexterity, the
/// workspace, the build's speed.
fn print_map(model: &Model, map: &DexterityMap, seconds: f64) {
    let s = map.stats();
    outln!(
        "dexterity map of `{}` ({} free joints{}), task {}, {} IK, voxel {} m, {} targets ({})",
        model.name(),
        model.dof(),
        locks_text(model),
        map.header().task.name(),
        map.header().ik,
        map.voxel(),
        map.attitude_count(),
        map.attitudes().spec_string()
    );
    outln!(
        "{} workspace cubes, {} with D > 0, mean D {:.4} (± {:.4} per cube at D = 0.5)",
        map.len(),
        map.reachable_cells(),
        map.mean_dexterity(),
        dexspace::attitude::dexterity_standard_error(0.5, map.attitude_count())
    );
    let counts = map.workspace_counts();
    outln!(
        "workspace {}: {} sampled cubes + {} added by the fill, {} interior holes",
        map.header().workspace,
        counts.sampled,
        counts.added,
        map.interior_holes()
    );
    if let Some(c) = map.header().collision {
        let pairs = (map.len() * map.attitude_count()) as f64;
        let reached: u64 = map.cells().iter().map(|c| u64::from(c.reached)).sum();
        outln!(
            "collision {} (fingerprint {}): {} pairs reached, {} blocked by collision ({:.2} % of all pairs), {} \
             kinematically unreachable",
            c.mode,
            c.fingerprint,
            reached,
            s.collision_blocked,
            100.0 * s.collision_blocked as f64 / pairs.max(1.0),
            (pairs as u64).saturating_sub(reached + s.collision_blocked)
        );
    }
    outln!(
        "{seconds:.2} s, {:.0} cubes/s, {} IK queries ({:.0}/s)",
        map.len() as f64 / seconds,
        s.ik_queries,
        s.ik_queries as f64 / seconds
    );
}

/// `, joint 6 locked at 149°` (empty for a healthy arm), to follow a robot name.
pub(crate) fn locks_text(model: &Model) -> String {
    if model.locks().is_empty() {
        String::new()
    } else {
        format!(", {}", dexspace::fault::describe_locks(model))
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct ExportCmd {
    /// Map file.
    #[arg(long)]
    map: PathBuf,
    /// Output: `.csv` (header x,y,z,D) or `.npy` (N×4 float64); `.h5` with `--format reuleaux`;
    /// `.mcap` with `--format mcap`; `-` writes the CSV to stdout.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    format: super::export_format::FormatArg,
}

impl ExportCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        outputs.protect(&self.map);
        self.format.protect_inputs(outputs)?;
        let map = mapfile::load(&self.map)?;
        output_path(&self.out, "--out", outputs)?;
        if self.format.write_other(&map, &self.map, &self.out, outputs)? {
            return Ok(ExitCode::SUCCESS);
        }
        let rows: Vec<Vec<f64>> = map.points().map(|(p, d)| vec![p[0], p[1], p[2], d]).collect();
        export::write_table(&self.out, &["x", "y", "z", "D"], &rows, outputs)?;
        // `--out -`: the table is the output; a note on stdout would corrupt it.
        if !export::is_stdout(&self.out) {
            outln!("wrote {} rows to {}", rows.len(), self.out.display());
        }
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct PlotCmd {
    /// Map file.
    #[arg(long)]
    map: PathBuf,
    /// Output directory for the figures (created if missing); files are named after the
    /// map's stem (`<stem>_dexterity_space.png`, `<stem>_section_x0.png`, …).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    figures: super::figures::FigureArgs,
}

impl PlotCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        outputs.protect(&self.map);
        let map = mapfile::load(&self.map)?;
        super::figures::create_dir(&self.out, "--out")?;
        let stem = super::figures::stem_of(&self.map);
        let figures = self.figures.for_map(&stem);
        let (written, _) = outputs.staged(|set| super::figures::map_figures(&self.out, &map, &figures, set))?;
        let (values, label) = super::quality::colour_values(&map, figures.colour_by)?;
        let (low, high) = figures.range(&map, &values);
        let label = if figures.colour_by == super::quality::ColourBy::Dexterity {
            "D".to_string()
        } else {
            label
        };
        outln!(
            "colour range of {label}: {low} to {high} ({})",
            match figures.colour {
                super::figures::ColourRange::Fit => "fitted to the map",
                super::figures::ColourRange::Fixed => "fixed",
            }
        );
        for w in written {
            outln!("wrote {}", w.display());
        }
        Ok(ExitCode::SUCCESS)
    }
}
