//! `tolerance`: which failures (joint × instant) a planned task survives, each decided
//! as `recover` decides it, and at what extra length.

use super::args::{RobotArgs, output_path, parse_max_memory, parse_numbers, split_list};
use super::plan::PlannerArgs;
use super::progress::Bar;
use super::recover::{FollowerArgs, LazyArgs, recover_error, recover_request};
use anyhow::{Context, Result};
use dexspace::io::policy::{OutputKind, Outputs, Sink};
use dexspace::math::euler_zyx;
use dexspace::memory::MemoryLimit;
use dexspace::model::{JointKind, Model};
use dexspace::recover::{
    CELL_COLUMNS, MapCache, ScanStore, Tolerance, ToleranceCell, ToleranceRequest, ToleranceTask, TrajectoryTable,
};
use dexspace::report::{FigureOptions, tolerance_map};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The heat map's file name inside `--plot DIR`.
pub(crate) const HEAT_MAP: &str = "tolerance.png";
/// The joint-value figure with each joint's tolerant lock range shaded, inside `--plot DIR`.
pub(crate) const RANGES_FIGURE: &str = "tolerant_ranges.png";

#[derive(Debug, clap::Args)]
pub(crate) struct ToleranceCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// The healthy arm's trajectory: a table as `follow --out traj.csv` writes it, or any
    /// CSV whose joint columns are named by the joints' names (deg; m for prismatic).
    #[arg(long)]
    trajectory: PathBuf,
    /// Goal position `x,y,z` (m, world frame) [default: the tool's position at the last row].
    #[arg(long, allow_hyphen_values = true)]
    goal: Option<String>,
    /// Goal attitude `alpha,beta,gamma` (deg, Z-Y-X Euler) [default: the tool's attitude at the last row].
    #[arg(long, allow_hyphen_values = true)]
    goal_attitude: Option<String>,
    /// Take an instant every N rows (rows 0, N, 2N, … and the last) [default: at most
    /// 100 instants evenly spread, the first and the last among them].
    #[arg(long, value_name = "N")]
    every: Option<usize>,
    /// The joints that fail: a list of numbers or names, as for --lock (`1,3,j6`)
    /// [default: every free joint].
    #[arg(long, value_name = "LIST")]
    joints: Option<String>,
    #[command(flatten)]
    lazy: LazyArgs,
    /// Planner settings, as for `dexspace plan`.
    #[command(flatten)]
    planner: PlannerArgs,
    #[command(flatten)]
    follower: FollowerArgs,
    /// Memory limit of the scan: a size such as 512M or 2G [default: the machine's
    /// available memory]; a scan whose estimate exceeds it is refused before it starts.
    #[arg(long, value_name = "SIZE", value_parser = parse_max_memory)]
    max_memory: Option<MemoryLimit>,
    /// Write the cells as CSV: joint,name,sample,s,lock_value,recoverable,reason,length,extra,min_dexterity
    /// (docs/tolerance.md) (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the heat map (failing joint × path fraction, coloured by the extra length,
    /// unrecoverable failures red) into this folder as tolerance.png (default: none, not drawn).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Keep finished cells in this folder (created if missing) and, run again with the
    /// same inputs after an interrupt, resume from them: the outputs are the
    /// uninterrupted scan's, byte for byte. A folder of another scan is refused
    /// (default: none, no checkpoint).
    #[arg(long, value_name = "DIR")]
    checkpoint: Option<PathBuf>,
    /// Keep the degraded spaces' decided cubes in this folder (created if missing) and
    /// reuse them, as `recover --cache` (default: none, no cache).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl ToleranceCmd {
    fn request(&self) -> Result<ToleranceRequest> {
        let mut recover = recover_request(&self.lazy, &self.planner);
        self.follower.apply(&mut recover);
        let goal = self
            .goal
            .as_deref()
            .map(|g| parse_numbers::<3>(g, "--goal"))
            .transpose()?;
        let goal_attitude = match &self.goal_attitude {
            Some(text) => {
                let [a, b, g] = parse_numbers::<3>(text, "--goal-attitude")?;
                Some(euler_zyx(a.to_radians(), b.to_radians(), g.to_radians()))
            }
            None => None,
        };
        let joints = self
            .joints
            .as_deref()
            .map(|list| split_list(list).into_iter().map(str::to_string).collect());
        Ok(ToleranceRequest {
            recover,
            goal,
            goal_attitude,
            every: self.every,
            joints,
            max_memory: self.max_memory.unwrap_or_default(),
        })
    }

    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        outputs.protect(&self.trajectory);
        if let Some(o) = &self.out {
            output_path(o, "--out", outputs)?;
        }
        let heat_map = self.plot.as_ref().map(|dir| dir.join(HEAT_MAP));
        let model = self.robot.load()?;
        let request = self.request()?;
        let flag = || format!("--trajectory `{}`", self.trajectory.display());
        let table = TrajectoryTable::read(&self.trajectory, &model).with_context(flag)?;
        let task = request
            .task(&model, &table, &self.trajectory)
            .map_err(recover_error)
            .with_context(flag)?;
        let estimate = task.estimate();
        let budget = request.max_memory.resolve();
        estimate.check(&budget).map_err(super::args::request_error)?;
        // The folder is made once the input is known good, as `plan --plot` makes it.
        if let (Some(dir), Some(p)) = (&self.plot, &heat_map) {
            super::figures::create_dir(dir, "--plot")?;
            output_path(p, "--plot", outputs)?;
            output_path(&dir.join(RANGES_FIGURE), "--plot", outputs)?;
        }
        let bar = Bar::new(self.quiet || self.json);
        bar.note(&format!(
            "tolerance: {} joints × {} instants; estimate: {}, limit {budget}",
            task.joints.len(),
            task.instants.len(),
            estimate.summary()
        ));
        let cache = self
            .cache
            .as_deref()
            .map(|dir| MapCache::open(dir, outputs))
            .transpose()?;
        let store = ScanStore {
            checkpoint: self.checkpoint.as_deref(),
            cache: cache.as_ref(),
            outputs: Some(outputs),
        };
        let tolerance = task.run_stored(&bar, &store).map_err(recover_error)?;
        if let Some(cache) = &cache {
            super::recover::cache_note(cache);
        }
        // The table and the figure land together or not at all.
        outputs.staged(|set| -> Result<()> {
            if let Some(out) = &self.out {
                write_cells(out, &model, &tolerance.cells, set)?;
            }
            if let Some(p) = &heat_map {
                tolerance_map(p, &tolerance, &FigureOptions::default(), set)?;
                let dir = p.parent().unwrap_or(Path::new("."));
                plot_ranges(&dir.join(RANGES_FIGURE), &model, &task, &tolerance, set)?;
            }
            Ok(())
        })?;
        if self.json {
            let mut value = json!(tolerance.summary);
            value["estimate"] = json!(estimate);
            value["out"] = json!(self.out.as_ref().map(|o| o.display().to_string()));
            value["plot"] = json!(heat_map.as_ref().map(|p| p.display().to_string()));
            outln!("{value}");
        } else {
            print_summary(&tolerance);
            let ranges = heat_map.as_ref().map(|p| p.with_file_name(RANGES_FIGURE));
            for path in self.out.iter().chain(&heat_map).chain(&ranges) {
                outln!("wrote {}", path.display());
            }
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// Every joint of the file along the trajectory (deg or m against the arc length), the
/// scanned joints' tolerant lock ranges shaded (docs/tolerant-ranges.md).
fn plot_ranges(
    path: &Path,
    model: &Model,
    task: &ToleranceTask<'_>,
    tolerance: &Tolerance,
    out: &impl Sink,
) -> Result<()> {
    let shown = |kind: JointKind, v: f64| if kind == JointKind::Revolute { v.to_degrees() } else { v };
    let joints = model.source_joints();
    let labels: Vec<String> = joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let unit = if j.kind == JointKind::Revolute { "deg" } else { "m" };
            format!("{} {} [{unit}]", k + 1, j.name)
        })
        .collect();
    let points: Vec<Vec<(f64, f64)>> = (0..joints.len())
        .map(|k| {
            task.arc()
                .iter()
                .zip(task.rows())
                .map(|(s, q)| (*s, shown(joints[k].kind, q[k])))
                .collect()
        })
        .collect();
    let series: Vec<(&str, &[(f64, f64)])> = labels
        .iter()
        .map(String::as_str)
        .zip(points.iter().map(Vec::as_slice))
        .collect();
    let bands: Vec<(usize, f64, f64)> = tolerance
        .summary
        .joints
        .iter()
        .flat_map(|j| {
            let kind = joints[j.joint - 1].kind;
            j.tolerant_range
                .iter()
                .map(move |[lo, hi]| (j.joint - 1, shown(kind, *lo), shown(kind, *hi)))
        })
        .collect();
    let title = format!("Joint values along the trajectory ({})", model.name());
    super::follow_tolerant::series_with_bands(path, &title, "arc length s [m]", &series, &bands, out)
}

/// The cells as CSV ([`CELL_COLUMNS`]): the lock value in degrees (m for prismatic
/// joints), as the trajectory tables write joints; empty cells where there is no value.
pub(crate) fn write_cells(path: &Path, model: &Model, cells: &[ToleranceCell], out: &impl Sink) -> Result<()> {
    let prismatic: Vec<usize> = model
        .source_joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind == dexspace::model::JointKind::Prismatic)
        .map(|(i, _)| i + 1)
        .collect();
    let number = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    out.write(path, OutputKind::Csv, |w| {
        writeln!(w, "{}", CELL_COLUMNS.join(","))?;
        for c in cells {
            let lock = if prismatic.contains(&c.joint) {
                c.lock_value
            } else {
                c.lock_value.to_degrees()
            };
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{}",
                c.joint,
                c.name.replace([',', '"'], "_"),
                c.sample,
                c.s,
                lock,
                u8::from(c.recoverable),
                c.reason.unwrap_or(""),
                number(c.length),
                number(c.extra),
                number(c.min_dexterity)
            )?;
        }
        Ok(())
    })?;
    Ok(())
}

fn print_summary(tolerance: &Tolerance) {
    let s = &tolerance.summary;
    outln!(
        "{}: {} rows, tool path {:.3} m, goal ({:.3}, {:.3}, {:.3}) m; {} failures (joints × {} instants)",
        s.robot,
        s.rows,
        s.length,
        s.goal[0],
        s.goal[1],
        s.goal[2],
        s.cells,
        s.instants
    );
    outln!(
        "survived: {} of {} ({:.1} %)",
        s.survived,
        s.cells,
        100.0 * s.surviving_fraction
    );
    for j in &s.joints {
        outln!(
            "  joint {} ({}): {} of {} ({:.1} %); in its tolerant lock range R_J on {:.1} % of the rows",
            j.joint,
            j.name,
            j.survived,
            j.cells,
            100.0 * j.surviving_fraction,
            100.0 * j.inside_tolerant_range
        );
    }
    for c in &s.worst_unrecoverable {
        outln!(
            "not recoverable: joint {} at sample {} (s = {:.3}): {}",
            c.joint,
            c.sample,
            c.s,
            c.reason.unwrap_or("")
        );
    }
    if let Some(c) = s.largest_extra.first() {
        outln!(
            "largest extra length: {:.3} m, joint {} at sample {} (s = {:.3})",
            c.extra.unwrap_or(0.0),
            c.joint,
            c.sample,
            c.s
        );
    }
}
