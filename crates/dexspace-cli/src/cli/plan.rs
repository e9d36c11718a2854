//! `plan` and `compare`.

use super::args::{named, output_path, parse_numbers};
use super::collision::CollisionArgs;
use super::follow_collision::guarded_view;
use crate::cli::out;
use anyhow::{Result, anyhow, bail};
use dexspace::attitude::Task;
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::formats::plan_csv;
use dexspace::io::policy::{Outputs, Sink};
use dexspace::math::{Vector3, euler_zyx};
use dexspace::planner::{
    self, AttitudeConstrained, CostKind, CostModel, DEFAULT_LAMBDA, DexteritySpace, NoPlan, Plan, PlanError,
    PlanRequest, PlanRequestError, Planned, QIn, SearchKind, SearchOptions, SearchResult, Snapped, Snapping, Threshold,
    point_text,
};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// clap's value parser for `--k`: a number or `auto`.
fn parse_k(text: &str) -> std::result::Result<Threshold, String> {
    text.parse::<Threshold>().map_err(|e| e.cli_line())
}

/// Planner settings on the command line.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct PlannerArgs {
    /// Cost model: `plain` (plain A*: shortest path, dexterity ignored), `paper-a`
    /// (reading A of Eq. 7: cubes with D < k forbidden, λ/D otherwise) or `paper-b`
    /// (reading B: λ if D ≥ k, λ/D otherwise).
    #[arg(long, value_parser = named::<CostKind>(), default_value_t = CostKind::PaperA)]
    pub(crate) cost: CostKind,
    /// Search coefficient λ of the dexterity (voxel lengths).
    #[arg(long, default_value_t = DEFAULT_LAMBDA)]
    pub(crate) lambda: f64,
    /// Dexterity threshold k in (0, 1), or `auto` (the default; `demo`: 0.25, the paper's).
    /// It forbids only the cubes between start and goal, which are exempt. `auto` is the
    /// paper's k = 0.25 when that connects start and goal, otherwise the largest k that
    /// does (the widest path's bottleneck), so a path is found whenever one exists
    /// through cubes with D > 0.
    #[arg(long, value_parser = parse_k, value_name = "K|auto")]
    pub(crate) k: Option<Threshold>,
    /// Where Q enters the search: `cost` (accumulated in the path cost, optimal A*)
    /// or `priority` (only in the priority, the paper's literal Eq. 6).
    #[arg(long, value_parser = named::<QIn>(), default_value_t = QIn::Cost)]
    pub(crate) q_in: QIn,
    /// Search algorithm: `astar` (A*) or `greedy` (the paper's STEP 1–3 walk).
    #[arg(long, value_parser = named::<SearchKind>(), default_value_t = SearchKind::AStar)]
    pub(crate) search: SearchKind,
}

impl PlannerArgs {
    /// The library request of these arguments.
    pub(crate) fn request(&self) -> PlanRequest {
        PlanRequest {
            cost: self.cost,
            lambda: self.lambda,
            k: self.k,
            q_in: self.q_in,
            search: self.search,
        }
    }

    /// The options with a fixed k: `--k` or `default_k` when not given; `--k auto` is
    /// refused (for commands without a start and goal to derive it from).
    pub(crate) fn fixed_options(&self, default_k: f64) -> Result<SearchOptions> {
        self.request().fixed_options(default_k).map_err(|e| match e {
            PlanRequestError::Cost(e) => anyhow!("--lambda/--k: {e}"),
            PlanRequestError::AutoNotAllowed => anyhow!("--{e}"),
        })
    }
}

/// Plans between `start` and `goal` ([`planner::plan_between`], k `auto` unless
/// `--k` fixes it); a "no" result that a smaller `--k` would fix suggests this
/// command line with it.
pub(crate) fn plan_between(
    space: &dyn DexteritySpace,
    start: [f64; 3],
    goal: [f64; 3],
    request: &PlanRequest,
    snapping: Snapping,
) -> Result<std::result::Result<Planned, NoPlan>> {
    let outcome = planner::plan_between(space, start, goal, request, snapping).map_err(|e| match e {
        PlanError::Cost(e) => anyhow::Error::new(e).context("--lambda/--k"),
        e => anyhow::Error::new(e),
    })?;
    Ok(outcome.map_err(|no| no.suggest(command_with_k)))
}

/// The command line of this run with `--k` set to `k` (other arguments kept, shell-quoted).
pub(crate) fn command_with_k(k: &str) -> String {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut out = vec!["dexspace".to_string()];
    let mut i = 0;
    while i < args.len() {
        if args[i] == "--k" {
            i += 2;
            continue;
        }
        if args[i].starts_with("--k=") {
            i += 1;
            continue;
        }
        out.push(std::mem::take(&mut args[i]));
        i += 1;
    }
    out.push("--k".to_string());
    out.push(k.to_string());
    out.iter()
        .map(|a| {
            if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_.,/=:+@".contains(c)) {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Finds `alpha,beta,gamma` (deg) in the map's attitude set (within 1e-6 rad); on an
/// axis-task map only its tool z axis counts (the roll is free there).
pub(crate) fn attitude_index(map: &DexterityMap, text: &str) -> Result<usize> {
    let [a, b, g] = parse_numbers::<3>(text, "--attitude")?;
    let set = map.attitudes();
    let r = euler_zyx(a.to_radians(), b.to_radians(), g.to_radians());
    if set.task() == Task::Axis {
        let z = r * Vector3::z();
        let (i, angle) = set.nearest_direction(&z);
        if angle > ATTITUDE_MATCH {
            bail!(
                "--attitude `{text}` points the tool z axis along ({:.4}, {:.4}, {:.4}), not a direction of the map's set `{}` (axis task: only the z axis counts): the nearest is {:.2}° away",
                z.x,
                z.y,
                z.z,
                map.header().attitudes,
                angle.to_degrees()
            );
        }
        return Ok(i);
    }
    let (i, angle) = set.nearest(&r);
    if angle > ATTITUDE_MATCH {
        let near = set
            .euler(i)
            .map(|(x, y, z)| format!(" ({:.1}, {:.1}, {:.1})", x.to_degrees(), y.to_degrees(), z.to_degrees()));
        bail!(
            "--attitude `{text}` is not in the map's attitude set `{}`: the nearest attitude{} is {:.2}° away",
            map.header().attitudes,
            near.unwrap_or_default(),
            angle.to_degrees()
        );
    }
    Ok(i)
}

/// Largest angle (rad) between `--attitude` and the member of the map's set it names.
const ATTITUDE_MATCH: f64 = 1e-6;

pub(crate) fn plan_json(plan: &Plan) -> serde_json::Value {
    let m = plan.metrics();
    json!({
        "length": m.length,
        "nodes": m.nodes,
        "mean_dexterity": m.mean_dexterity,
        "min_dexterity": m.min_dexterity,
        "cost": m.cost,
        "expanded": m.expanded,
        "path": plan.points.iter().zip(&plan.dexterity).map(|(p, d)| [p[0], p[1], p[2], *d]).collect::<Vec<_>>(),
    })
}

pub(crate) fn write_plan_csv(path: &std::path::Path, plan: &Plan, out: &impl Sink) -> Result<()> {
    Ok(plan_csv::write(path, plan, out)?)
}

/// Runs one search over the map (optionally attitude-constrained), options fixed.
pub(crate) fn run_search(
    map: &DexterityMap,
    attitude: Option<usize>,
    start: [f64; 3],
    goal: [f64; 3],
    options: &SearchOptions,
) -> Result<SearchResult> {
    let space = space_of(map, attitude)?;
    Ok(planner::plan_points(space.as_dyn(), start, goal, options)?)
}

/// The space a plan runs over: the map, or the map holding one attitude.
pub(crate) enum Space<'a> {
    Map(&'a DexterityMap),
    Held(AttitudeConstrained<'a>),
}

impl Space<'_> {
    pub(crate) fn as_dyn(&self) -> &dyn DexteritySpace {
        match self {
            Space::Map(m) => *m,
            Space::Held(h) => h,
        }
    }
}

pub(crate) fn space_of(map: &DexterityMap, attitude: Option<usize>) -> Result<Space<'_>> {
    Ok(match attitude {
        Some(a) => Space::Held(
            AttitudeConstrained::new(map, a).ok_or_else(|| anyhow!("attitude index {a} is not in the map"))?,
        ),
        None => Space::Map(map),
    })
}

fn snap_lines(snapped: &[Snapped]) {
    for s in snapped {
        outln!(
            "{} {} moved to cube {} centred at {} ({:.3} m away) by --snap",
            s.role,
            point_text(s.requested),
            s.key,
            point_text(s.centre),
            s.moved.unwrap_or(0.0)
        );
    }
}

/// Reports a "no" result (stdout JSON or stderr line) and gives exit code 1.
fn report_no(no: &NoPlan, json: bool, constraint: &str) -> Result<ExitCode> {
    if json {
        out::json(no, false)?;
    } else {
        snap_lines(&no.snapped);
    }
    errln!("dexspace: {}{constraint}", no.message);
    Ok(ExitCode::from(1))
}

/// A map and the start and goal points planned between.
#[derive(Debug, clap::Args)]
pub(crate) struct EndpointArgs {
    /// Map file (.dexmap).
    #[arg(long)]
    map: PathBuf,
    /// Start point `x,y,z` (m).
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// Goal point `x,y,z` (m).
    #[arg(long, allow_hyphen_values = true)]
    goal: String,
    /// Move a start or goal outside the workspace (or in a cube that cannot be used) to
    /// the nearest usable cube, and report the move. Without it that is a "no" result.
    #[arg(long)]
    snap: bool,
}

impl EndpointArgs {
    /// How `--snap` treats an unusable endpoint.
    pub(crate) fn snapping(&self) -> Snapping {
        if self.snap {
            Snapping::Snap
        } else {
            Snapping::Refuse {
                hint: "; rerun with --snap to move it there",
            }
        }
    }

    /// Loads the map (protected from `outputs`) and parses the two points.
    pub(crate) fn load(&self, outputs: &Outputs) -> Result<(DexterityMap, [f64; 3], [f64; 3])> {
        outputs.protect(&self.map);
        let map = mapfile::load(&self.map)?;
        let start = parse_numbers::<3>(&self.start, "--start")?;
        let goal = parse_numbers::<3>(&self.goal, "--goal")?;
        Ok((map, start, goal))
    }
}

/// `--plot DIR` of `plan` and `compare`.
#[derive(Debug, clap::Args)]
pub(crate) struct PlotArgs {
    /// Draw Figs. 10–11 into this directory (created if missing): the paths coloured by D
    /// (in their plane when they lie in one, else in 3D) and D along them, named
    /// `<map stem>_plan_fig10_paths.png` (`_compare_` for compare) and
    /// `…_fig11_dexterity_along_paths.png` (default: none, no figures).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    colour: super::figures::ColourArg,
}

impl PlotArgs {
    /// Creates the folder before any work, as `demo` does.
    fn prepare(&self) -> Result<()> {
        match &self.plot {
            Some(dir) => super::figures::create_dir(dir, "--plot"),
            None => Ok(()),
        }
    }

    /// Draws `plans` when --plot is given; the files written.
    fn draw(
        &self,
        map: &DexterityMap,
        endpoints: &EndpointArgs,
        command: &str,
        plans: &[super::figures::LabelledPlan],
        ends: ([f64; 3], [f64; 3]),
        out: &impl Sink,
    ) -> Result<Vec<PathBuf>> {
        let Some(dir) = &self.plot else {
            return Ok(Vec::new());
        };
        let stem = super::figures::stem_of(&endpoints.map);
        super::figures::plan_figures(dir, map, &stem, command, plans, ends, self.colour.range, out)
    }
}

/// Label and colour of a plan in the figures: plain A* as in the demo's Fig. 10, the
/// improved planner in the second palette colour.
fn labelled<'a>(planned: &'a Planned, label: &'a str) -> super::figures::LabelledPlan<'a> {
    let index = usize::from(planned.options.cost != CostModel::Plain);
    super::figures::LabelledPlan {
        label,
        plan: &planned.plan,
        color: dexspace::report::colormap::palette(index),
    }
}

fn figure_lines(figures: &[PathBuf]) {
    for f in figures {
        outln!("wrote {}", f.display());
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct PlanCmd {
    #[command(flatten)]
    endpoints: EndpointArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    /// Plan only through cubes where this attitude `alpha,beta,gamma` (deg, Z-Y-X; on an
    /// axis-task map its tool z axis, the roll free) was
    /// reached (start and goal included) (default: none, any attitude).
    #[arg(long, allow_hyphen_values = true)]
    attitude: Option<String>,
    /// Write the path as CSV (x,y,z,D) or .npy (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    plot: PlotArgs,
    /// Print JSON: {"length","nodes","mean_dexterity","min_dexterity","k","snapped","figures","path":[[x,y,z,D],…]};
    /// a "no" result prints {"outcome","message","widest_k","suggestion",…}.
    #[arg(long)]
    json: bool,
    /// Obstacles the path avoids (`--scene`, `--floor`): a cube whose centre lies inside
    /// an obstacle grown by its margin is blocked; the robot's geometry is not needed
    /// (docs/collision.md "Plans").
    #[command(flatten)]
    collision: CollisionArgs,
}

fn planned_json(p: &Planned) -> Result<serde_json::Value> {
    let mut v = plan_json(&p.plan);
    v["cost_model"] = json!(p.options.cost.to_string());
    v["k"] = json!(p.options.cost.k());
    v["k_auto"] = json!(p.auto_k);
    v["snapped"] = serde_json::to_value(&p.snapped)?;
    Ok(v)
}

impl PlanCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let (map, start, goal) = self.endpoints.load(outputs)?;
        let attitude = self.attitude.as_deref().map(|a| attitude_index(&map, a)).transpose()?;
        if let Some(o) = &self.out {
            output_path(o, "--out", outputs)?;
        }
        self.plot.prepare()?;
        let constraint = self
            .attitude
            .as_ref()
            .map(|a| format!(" (holding attitude {a})"))
            .unwrap_or_default();
        let space = space_of(&map, attitude)?;
        let guarded = guarded_view(space.as_dyn(), &self.collision, !self.json)?;
        let view: &dyn DexteritySpace = match &guarded {
            Some(g) => g,
            None => space.as_dyn(),
        };
        let planned = match plan_between(view, start, goal, &self.planner.request(), self.endpoints.snapping())? {
            Ok(p) => p,
            Err(no) => return report_no(&no, self.json, &constraint),
        };
        let plan = &planned.plan;
        if let Some(o) = &self.out {
            write_plan_csv(o, plan, outputs)?;
        }
        let label = if planned.options.cost == CostModel::Plain {
            "plain A*"
        } else {
            "improved A*"
        };
        let figures = self.plot.draw(
            &map,
            &self.endpoints,
            "plan",
            &[labelled(&planned, label)],
            (start, goal),
            outputs,
        )?;
        let task = map.header().task;
        if self.json {
            let mut v = planned_json(&planned)?;
            v["figures"] = json!(figures);
            v["task"] = json!(task);
            if let Some(g) = &guarded {
                v["blocked_by_obstacles"] = json!(g.blocked());
            }
            outln!("{v}");
        } else {
            snap_lines(&planned.snapped);
            let m = plan.metrics();
            let auto = if planned.auto_k { " (k auto)" } else { "" };
            outln!(
                "{} plan{auto}{constraint}, map task {}:",
                planned.options.cost,
                task.name()
            );
            outln!(
                "length {:.3} m, {} cubes, mean D {:.4}, min D {:.4}, cost {:.3}, {} cubes expanded",
                m.length,
                m.nodes,
                m.mean_dexterity,
                m.min_dexterity,
                m.cost,
                m.expanded
            );
            for (p, d) in plan.points.iter().zip(&plan.dexterity) {
                outln!("  ({:>6.2}, {:>6.2}, {:>6.2})  D = {:.3}", p[0], p[1], p[2], d);
            }
            if let Some(o) = &self.out {
                outln!("wrote {}", o.display());
            }
            figure_lines(&figures);
        }
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct CompareCmd {
    #[command(flatten)]
    endpoints: EndpointArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    #[command(flatten)]
    plot: PlotArgs,
    /// Print JSON: {"plain","improved","cost_model","figures",…}; "improved" is a "no" result
    /// ({"outcome","message","widest_k",…}) when the improved planner finds no path.
    #[arg(long)]
    json: bool,
}

impl CompareCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let (map, start, goal) = self.endpoints.load(outputs)?;
        if self.planner.cost == CostKind::Plain {
            bail!("--cost plain: compare runs plain A* against an improved cost model; choose paper-a or paper-b");
        }
        self.plot.prepare()?;
        let snap = self.endpoints.snapping();
        let request = self.planner.request();
        let plain = match plan_between(&map, start, goal, &request.plain(), snap)? {
            Ok(p) => p,
            Err(no) => return report_no(&no, self.json, " (plain A*)"),
        };
        let improved = plan_between(&map, start, goal, &request, snap)?;
        let mut plans = vec![labelled(&plain, "plain A*")];
        if let Ok(i) = &improved {
            plans.insert(0, labelled(i, "improved A*"));
        }
        let figures = self
            .plot
            .draw(&map, &self.endpoints, "compare", &plans, (start, goal), outputs)?;
        if self.json {
            outln!("{}", compare_json(&plain, &improved, &figures)?);
        } else {
            snap_lines(&plain.snapped);
            print_comparison(&plain, &improved);
            figure_lines(&figures);
        }
        match improved {
            Ok(_) => Ok(ExitCode::SUCCESS),
            Err(no) => {
                errln!("dexspace: improved: {}", no.message);
                Ok(ExitCode::from(1))
            }
        }
    }
}

/// `compare --json`: both plans, the cost model and the changes in percent (the
/// improved plan is a "no" result when there is none).
fn compare_json(
    plain: &Planned,
    improved: &std::result::Result<Planned, NoPlan>,
    figures: &[PathBuf],
) -> Result<serde_json::Value> {
    let p = &plain.plan;
    let mut v = json!({"plain": planned_json(plain)?, "figures": figures});
    match improved {
        Ok(i) => {
            let c = planner::compare(p, &i.plan);
            v["improved"] = planned_json(i)?;
            v["cost_model"] = json!(i.options.cost.to_string());
            v["length_change_pct"] = json!(c.length_change_pct);
            v["mean_dexterity_change_pct"] = json!(c.mean_dexterity_change_pct);
            v["min_dexterity_change_pct"] = json!(c.min_dexterity_change_pct);
        }
        Err(no) => v["improved"] = serde_json::to_value(no)?,
    }
    Ok(v)
}

/// `compare`'s table: length, cubes, mean and min D of both plans, then the changes.
fn print_comparison(plain: &Planned, improved: &std::result::Result<Planned, NoPlan>) {
    let p = &plain.plan;
    outln!(
        "{:<10} {:>10} {:>6} {:>8} {:>8}",
        "",
        "length m",
        "cubes",
        "mean D",
        "min D"
    );
    let row = |name: &str, m: planner::PlanMetrics| {
        outln!(
            "{name:<10} {:>10.3} {:>6} {:>8.4} {:>8.4}",
            m.length,
            m.nodes,
            m.mean_dexterity,
            m.min_dexterity
        );
    };
    row("plain", p.metrics());
    match improved {
        Ok(i) => {
            row("improved", i.plan.metrics());
            let c = planner::compare(p, &i.plan);
            let pct = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:+.1} %"));
            let auto = if i.auto_k { ", k auto" } else { "" };
            outln!(
                "improved ({}{auto}): length {}, mean D {}, min D {}",
                i.options.cost,
                pct(c.length_change_pct),
                pct(c.mean_dexterity_change_pct),
                pct(c.min_dexterity_change_pct)
            );
        }
        Err(_) => outln!("{:<10} no path", "improved"),
    }
}
