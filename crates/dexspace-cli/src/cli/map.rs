//! `workspace`, `map`, `export` and `plot`.

use super::args::task_warning;
use super::args::{RobotArgs, output_path, parse_voxel};
use super::ik::{IkMethodArg, analytic_unavailable, axis_analytic_unavailable};
use super::progress::Bar;
use crate::cli::out;
use anyhow::{Context, Result, bail};
use dexspace::attitude::{AttitudeSet, Task};
use dexspace::dexterity::mapfile;
use dexspace::dexterity::shard::MapShard;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, WorkspaceMode, checkpoint};
use dexspace::formats::export;
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::io::policy;
use dexspace::model::Model;
use dexspace::shard::Shard;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Default Monte Carlo samples: enough to hit every cube of a 1 m grid over an
/// 11 m arm many times (the paper's 1000 leaves most cubes empty).
pub(crate) const DEFAULT_SAMPLES: usize = 200_000;

/// The paper's Euler-grid step (deg), used when neither --step nor --attitudes is given.
const DEFAULT_STEP_DEG: f64 = 72.0;

/// Directions of the axis task when --directions is not given.
pub(crate) const DEFAULT_DIRECTIONS: usize = 100;

#[derive(Debug, Clone, clap::Args)]
pub(crate) struct MapArgs {
    /// Cube side l (m).
    #[arg(long, default_value = "1", value_parser = parse_voxel, allow_negative_numbers = true)]
    pub(crate) voxel: VoxelSize,
    /// Euler-grid step Δ (deg) of the pose task: attitudes (360/Δ)^3, 125 for 72 (the
    /// paper's) [default: 72 for --task pose, unless --attitudes is given].
    #[arg(long, conflicts_with = "attitudes")]
    pub(crate) step: Option<f64>,
    /// Attitude set of the pose task: `euler:DEG` or `uniform:N` (super-Fibonacci SO(3)
    /// points) [default: euler:72, i.e. --step 72].
    #[arg(long)]
    pub(crate) attitudes: Option<String>,
    /// Tool z directions of the axis task: N spherical Fibonacci directions, the
    /// roll about each free. Default: 100 (with --task axis only).
    #[arg(long, value_name = "N")]
    pub(crate) directions: Option<usize>,
    /// Monte Carlo samples of the workspace.
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    pub(crate) samples: usize,
    /// Seed of every random process.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Reference mode: a large IK restart budget (slow).
    #[arg(long)]
    pub(crate) exhaustive: bool,
    /// IK task at each cube centre: `pose` (the full tool pose at each attitude,
    /// 6 constraints), `axis` (the tool z axis along each of --directions, roll
    /// free, 5 constraints) or `position` (the tool position only, 3 constraints,
    /// D ∈ {0, 1}). Default: pose.
    #[arg(long, value_enum, default_value_t = TaskArg::Pose)]
    pub(crate) task: TaskArg,
    /// Workspace cubes: `filled` (default: the sampled cubes closed by a flood fill
    /// with position-only IK at the centres of neighbouring cubes, no holes) or
    /// `sampled` (the paper's: cubes Monte Carlo samples fell in).
    #[arg(long, value_enum, default_value_t = WorkspaceArg::Filled)]
    pub(crate) workspace: WorkspaceArg,
    /// Solver deciding each (cube, attitude) pair: `auto` (default: analytic where
    /// the chain decomposes and the task is pose, exact within the joint limits;
    /// numeric elsewhere), `analytic` (exit 2 where it cannot) or `numeric` (LM).
    #[arg(long = "ik", value_enum, default_value_t = IkMethodArg::Auto)]
    pub(crate) ik: IkMethodArg,
}

/// `--task`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum TaskArg {
    /// Full tool pose at each attitude.
    Pose,
    /// Tool z axis along each direction, roll free.
    Axis,
    /// Tool position only.
    Position,
}

/// `--workspace`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum WorkspaceArg {
    /// Sampled cubes only (the paper's definition).
    Sampled,
    /// Sampled cubes closed by the position-IK flood fill.
    Filled,
}

impl From<WorkspaceArg> for WorkspaceMode {
    fn from(w: WorkspaceArg) -> WorkspaceMode {
        match w {
            WorkspaceArg::Sampled => WorkspaceMode::Sampled,
            WorkspaceArg::Filled => WorkspaceMode::Filled,
        }
    }
}

impl MapArgs {
    pub(crate) fn settings(&self) -> Result<MapSettings> {
        if self.samples == 0 {
            bail!("--samples 0: need at least one Monte Carlo sample");
        }
        if let Some(n) = self.directions
            && self.task != TaskArg::Axis
        {
            bail!("--directions {n}: only --task axis has directions (the pose task takes --step/--attitudes)");
        }
        let attitudes = match (self.task, &self.step, &self.attitudes) {
            (TaskArg::Axis, Some(step), _) => {
                bail!("--step {step}: --task axis takes --directions N, not attitudes")
            }
            (TaskArg::Axis, None, Some(spec)) => {
                bail!("--attitudes {spec}: --task axis takes --directions N, not attitudes")
            }
            (TaskArg::Axis, None, None) => {
                let n = self.directions.unwrap_or(DEFAULT_DIRECTIONS);
                AttitudeSet::directions(n).with_context(|| format!("--directions {n}"))?
            }
            (TaskArg::Position, None, None) => AttitudeSet::position(),
            (TaskArg::Position, Some(step), _) => bail!("--step {step}: --task position tests no attitudes; drop it"),
            (TaskArg::Position, None, Some(spec)) => {
                bail!("--attitudes {spec}: --task position tests no attitudes; drop it")
            }
            (TaskArg::Pose, Some(step), _) => {
                AttitudeSet::euler_grid(*step).with_context(|| format!("--step {step}"))?
            }
            (TaskArg::Pose, None, Some(spec)) => {
                let set = AttitudeSet::parse(spec).with_context(|| format!("--attitudes {spec}"))?;
                if set.task() != Task::Pose {
                    bail!("--attitudes {spec}: not an attitude set of the pose task (use euler:DEG or uniform:N)");
                }
                set
            }
            (TaskArg::Pose, None, None) => AttitudeSet::euler_grid(DEFAULT_STEP_DEG).expect("72 divides 360"),
        };
        Ok(MapSettings {
            voxel: self.voxel,
            attitudes,
            samples: self.samples,
            workspace: self.workspace.into(),
            seed: self.seed,
            effort: if self.exhaustive {
                MapEffort::Exhaustive
            } else {
                MapEffort::Fast
            },
            ik: MapSettings::default_ik(),
            method: self.ik.into(),
        })
    }

    /// The settings for `model`: [`MapArgs::settings`], and `--ik analytic` only
    /// where the analytic solver decides the pairs (one line, exit 2, otherwise).
    pub(crate) fn settings_for(&self, model: &Model) -> Result<MapSettings> {
        let settings = self.settings()?;
        if settings.method == IkMethod::Analytic && dexterity::decided_by(model, &settings) != IkMethod::Analytic {
            if settings.attitudes.task() == Task::Axis {
                bail!("{}", axis_analytic_unavailable(model, "--task axis"));
            }
            let not_pose = (settings.attitudes.task() != Task::Pose).then_some("--task pose");
            bail!("{}", analytic_unavailable(model, not_pose));
        }
        Ok(settings)
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct WorkspaceCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Monte Carlo samples.
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    samples: usize,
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
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        if self.samples == 0 {
            bail!("--samples 0: need at least one Monte Carlo sample");
        }
        if let Some(o) = &self.out {
            output_path(o, "--out")?;
            if self.json && export::is_stdout(o) {
                bail!("--out - writes the points to stdout; it cannot be combined with --json");
            }
        }
        if let Some(p) = &self.plot {
            output_path(p, "--plot")?;
        }
        let samples = dexspace::workspace::sample(&model, self.samples, self.seed)?;
        let rows: Vec<Vec<f64>> = samples.positions.iter().map(|p| vec![p.x, p.y, p.z]).collect();
        policy::staged(|| -> Result<()> {
            if let Some(out) = &self.out {
                export::write_table(out, &["x", "y", "z"], &rows)?;
            }
            if let Some(plot) = &self.plot {
                let pts: Vec<[f64; 3]> = samples.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
                super::figures::workspace_figure(plot, &model, &pts)?;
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

/// Loads a map whose header matches `model` + `settings`, or builds and saves one.
/// Returns the map and whether it was reused.
pub(crate) fn load_or_build(
    model: &Model,
    settings: &MapSettings,
    path: &Path,
    quiet: bool,
) -> Result<(DexterityMap, bool)> {
    let expected = dexterity::MapHeader::expected(model, settings);
    if path.exists() {
        if !mapfile::looks_like_map(path) {
            bail!(
                "{}: exists and is not a dexspace map; refusing to overwrite it",
                path.display()
            );
        }
        if let Ok(map) = mapfile::load_replaceable(path)
            && map.header().same_settings(&expected)
        {
            return Ok((map, true));
        }
    }
    let map = dexterity::build(model, settings, &Bar::new(quiet))?;
    // A cache: in place at once, even inside a command's staged outputs.
    policy::unstaged(|| mapfile::save(&map, path))?;
    Ok((map, false))
}

#[derive(Debug, clap::Args)]
pub(crate) struct MapCmd {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    map: MapArgs,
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
    /// Problems found before building (e.g. too few free joints for the task).
    warnings: Vec<String>,
    /// Empty cubes enclosed by the workspace (not connected to the outside of its
    /// bounding box through empty cubes).
    interior_holes: usize,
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
            warnings: Vec::new(),
            sampled_voxels: map.workspace_counts().sampled,
            added_voxels: map.workspace_counts().added,
            interior_holes: map.interior_holes(),
        }
    }
}

/// Writes `shard`'s share of `map` (built with `map --shard`) to `out` and reports it.
fn save_map_shard(map: &DexterityMap, shard: Shard, out: &Path, seconds: f64, json: bool) -> Result<ExitCode> {
    let part = MapShard::of_map(map, shard);
    part.save(out)?;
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

/// Builds a map and measures how long it took (s).
pub(crate) fn timed_build(model: &Model, settings: &MapSettings, quiet: bool) -> Result<(DexterityMap, f64)> {
    let started = Instant::now();
    let map = dexterity::build(model, settings, &Bar::new(quiet))?;
    Ok((map, started.elapsed().as_secs_f64()))
}

impl MapCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let settings = self.map.settings_for(&model)?;
        output_path(&self.out, "--out")?;
        let warnings: Vec<String> = task_warning(&model, settings.attitudes.task()).into_iter().collect();
        for w in &warnings {
            errln!("warning: {w}");
        }
        let shard = self.shard.resolve()?;
        if shard.is_some() && self.plot.is_some() {
            bail!("--plot needs the whole map: draw it after `dexspace merge`");
        }
        let (map, seconds) = if shard.is_none() && self.checkpoint.is_none() {
            timed_build(&model, &settings, self.quiet)?
        } else {
            let started = Instant::now();
            let share = shard.unwrap_or(Shard::WHOLE);
            let bar = Bar::new(self.quiet);
            let map = checkpoint::build_share(&model, &settings, share, self.checkpoint.as_deref(), &bar)?;
            (map, started.elapsed().as_secs_f64())
        };
        if let Some(shard) = shard {
            return save_map_shard(&map, shard, &self.out, seconds, self.json);
        }
        // The map and its figures land together or not at all.
        policy::staged(|| -> Result<()> {
            mapfile::save(&map, &self.out)?;
            if let Some(dir) = &self.plot {
                super::figures::create_dir(dir, "--plot")?;
                let stem = super::figures::stem_of(&self.out);
                super::figures::map_figures(dir, &map, &self.figures.for_map(&stem))?;
            }
            Ok(())
        })?;
        if self.json {
            let summary = MapSummary {
                warnings,
                ..MapSummary::new(&map, seconds)
            };
            out::json(&summary, false)?;
        } else {
            print_map(&model, &map, seconds);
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
        match map.header().workspace {
            WorkspaceMode::Sampled => "sampled",
            WorkspaceMode::Filled => "filled",
        },
        counts.sampled,
        counts.added,
        map.interior_holes()
    );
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
    /// `-` writes the CSV to stdout.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    format: super::export_format::FormatArg,
}

impl ExportCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let map = mapfile::load(&self.map)?;
        output_path(&self.out, "--out")?;
        if self.format.write_other(&map, &self.out)? {
            return Ok(ExitCode::SUCCESS);
        }
        let rows: Vec<Vec<f64>> = map.points().map(|(p, d)| vec![p[0], p[1], p[2], d]).collect();
        export::write_table(&self.out, &["x", "y", "z", "D"], &rows)?;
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
    pub(crate) fn run(self) -> Result<ExitCode> {
        let map = mapfile::load(&self.map)?;
        super::figures::create_dir(&self.out, "--out")?;
        let stem = super::figures::stem_of(&self.map);
        let figures = self.figures.for_map(&stem);
        let (written, _) = policy::staged(|| super::figures::map_figures(&self.out, &map, &figures))?;
        let (low, high) = figures.colour.of(&map);
        outln!(
            "colour range of D: {low} to {high} ({})",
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
