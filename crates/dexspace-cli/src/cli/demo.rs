//! `demo`: the paper's §4 experiment end to end, with figures and a report.

use super::figures;
use super::map::{load_or_build, locks_text};
use super::plan::{PlannerArgs, run_search, write_plan_csv};
use anyhow::{Context, Result, bail};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{DexterityMap, MapEffort, MapSettings};
use dexspace::fault;
use dexspace::io::policy::{OutputSet, Outputs, Sink};
use dexspace::model::Model;
use dexspace::planner::{self, CostModel, Plan, SearchOptions};
use dexspace::report::demo::{
    DemoSummary, FixedAttitudeTry, MapSummary, PaperNumbers, PlanSummary, StopPoint, SurveySummary, SweepRow,
    TrajectorySummary,
};
use dexspace::report::{self, PathsOptions, SeriesOptions, markdown};
use dexspace::survey::SurveySettings;
use dexspace::trajectory::{self, AttitudePolicy, FollowOptions};
use dexspace::view::{self, ArmTrajectory, PlanPath, ViewerInput};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Start and goal of the paper's planning scenario (m), the sign reading of §4.3.
const START: [f64; 3] = [0.0, 6.0, -3.0];
const GOAL: [f64; 3] = [0.0, -3.0, 1.0];
/// Monte Carlo samples of the workspace cloud of Fig. 5.
const WORKSPACE_SAMPLES: usize = 20_000;
/// The maps' Euler attitude grid step (deg): 125 attitudes.
const ATTITUDE_STEP_DEG: f64 = 72.0;
/// The survey's settings: lock angles per joint, cube side (m), uniform attitudes, samples.
const SURVEY_ANGLES: usize = 4;
const SURVEY_VOXEL: f64 = 2.0;
const SURVEY_ATTITUDES: usize = 64;
const SURVEY_SAMPLES: usize = 100_000;
/// Lock values per joint of the demo's survey over the continuum (`survey --angles`):
/// at least 36, and odd so that 0° is among them (joints 2 and 6 of paper-7r are
/// degenerate there: their curve marks it). The other settings are the survey's above.
const CONTINUUM_ANGLES: usize = 37;
/// The folder (in the output folder) of the survey over the continuum, apart from the
/// 4-angle survey's files so those stay as they were.
const CONTINUUM_DIR: &str = "survey_continuum";
/// The interactive viewer page in the output folder.
const VIEWER_FILE: &str = "viewer.html";
/// The search coefficients λ (voxel lengths) of the sweep.
const SWEEP_LAMBDAS: [f64; 5] = [0.1, 0.25, 0.5, 1.0, 2.0];

#[derive(Debug, clap::Args)]
pub(crate) struct DemoCmd {
    /// Output directory (created if missing).
    #[arg(long, default_value = "dexspace-demo")]
    out: PathBuf,
    /// Monte Carlo samples per map.
    #[arg(long, default_value_t = super::map::DEFAULT_SAMPLES, value_parser = super::args::parse_samples)]
    samples: std::num::NonZeroUsize,
    /// Seed of every random process.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    planner: PlannerArgs,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

fn stage(quiet: bool, text: &str) {
    if !quiet {
        errln!("[demo] {text}");
    }
}

fn locked(model: &Model, joint_1based: usize, deg: f64) -> Result<Model> {
    Ok(fault::lock_one(model, joint_1based - 1, deg.to_radians())?)
}

fn paper_settings(samples: usize, seed: u64) -> MapSettings {
    MapSettings {
        voxel: dexspace::grid::VoxelSize::new(1.0).expect("1 m is a valid voxel"),
        attitudes: AttitudeSet::euler_grid(ATTITUDE_STEP_DEG).expect("72 divides 360"),
        samples,
        workspace: dexspace::dexterity::WorkspaceMode::Sampled,
        seed,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Auto,
        collision: None,
    }
}

/// Loads or builds the map of `model` at `path` (a cache, written at once by
/// `outputs`), with its summary.
fn get_map(
    model: &Model,
    settings: &MapSettings,
    path: &Path,
    quiet: bool,
    name: &str,
    outputs: &Outputs,
) -> Result<(DexterityMap, MapSummary)> {
    let t = Instant::now();
    let (map, reused) = load_or_build(model, settings, path, quiet, outputs)?;
    let secs = t.elapsed().as_secs_f64();
    stage(
        quiet,
        &format!(
            "{name}: {} cubes, mean D {:.4}, {} in {secs:.1} s",
            map.len(),
            map.mean_dexterity(),
            if reused { "reused saved map" } else { "built" }
        ),
    );
    let summary = MapSummary {
        robot: model.name().to_string(),
        locks: locks_text(model),
        cubes: map.len(),
        reachable_cubes: map.reachable_cells(),
        mean_dexterity: map.mean_dexterity(),
        build_seconds: secs,
        reused,
        ik_queries: map.stats().ik_queries,
    };
    Ok((map, summary))
}

/// The demo draws the paper's sections x = 0, y = 0, z = 0 over the whole range of D, 0–1.
fn demo_figures(stem: &str) -> figures::MapFigures<'_> {
    figures::MapFigures {
        stem,
        sections: &[],
        colour: figures::ColourRange::Fixed,
        colour_by: super::quality::ColourBy::Dexterity,
    }
}

fn dexterity_series(plan: &Plan) -> Vec<(f64, f64)> {
    plan.dexterity_along()
        .iter()
        .map(|s| (s.arc_length, s.dexterity))
        .collect()
}

impl DemoCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let started = Instant::now();
        // The paper's k = 0.25 unless --k says otherwise: the demo reproduces the paper.
        let improved_options = self.planner.fixed_options(planner::DEFAULT_K)?;
        if improved_options.cost == CostModel::Plain {
            bail!("--cost plain: the demo compares plain A* with an improved cost model; choose paper-a or paper-b");
        }
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("--out `{}`: cannot create directory", self.out.display()))?;
        let dir = &self.out;
        // Every file of the demo is staged and put in place together at the end: a
        // demo that fails part way leaves the old outputs (the maps, caches, excepted).
        let ((summary, c), _) = outputs.staged(|set| self.build_outputs(dir, started, &improved_options, set))?;
        outln!(
            "plain    A*: {:.3} m, {} cubes, mean D {:.4}, min D {:.4}",
            c.plain.length,
            c.plain.nodes,
            c.plain.mean_dexterity,
            c.plain.min_dexterity
        );
        outln!(
            "improved A*: {:.3} m, {} cubes, mean D {:.4}, min D {:.4}  ({})",
            c.improved.length,
            c.improved.nodes,
            c.improved.mean_dexterity,
            c.improved.min_dexterity,
            improved_options.cost
        );
        outln!(
            "wrote {}/report.md, summary.json and figures in {:.1} s",
            dir.display(),
            summary.seconds
        );
        Ok(ExitCode::SUCCESS)
    }

    /// Computes every part of the demo and stages its files in `dir` into `set`.
    fn build_outputs(
        &self,
        dir: &Path,
        started: Instant,
        improved_options: &SearchOptions,
        set: &OutputSet,
    ) -> Result<(DemoSummary, planner::Comparison)> {
        let arm = Model::load("paper-7r")?;
        let settings = paper_settings(self.samples.get(), self.seed);

        let joint4_map = self.joint4_part(&arm, &settings, set)?;
        // Part 2: joint 6 locked at 149° — path planning, Figs. 10–11.
        stage(self.quiet, "joint 6 locked at 149°: dexterity space, l = 1 m, Δ = 72°");
        let arm_j6 = locked(&arm, 6, 149.0)?;
        let map_path = dir.join("paper_j6_149.dexmap");
        let (map_j6, joint6_map) = get_map(&arm_j6, &settings, &map_path, self.quiet, "joint 6 map", set.policy())?;
        figures::map_figures(dir, &map_j6, &demo_figures("j6_149"), set)?;
        stage(
            self.quiet,
            "planning plain and improved A* from (0, 6, -3) to (0, -3, 1) (Figs. 10–11)",
        );
        let (p, i) = self.plan_figures(&map_j6, improved_options, set)?;
        let c = planner::compare(&p, &i);
        let (trajectory, viewer) = self.follow_part(&arm, &arm_j6, &map_j6, &map_path, (&p, &i), set)?;
        let survey = self.survey_part(&arm, set)?;
        self.continuum_part(&arm, set)?;
        let lambda_sweep = lambda_sweep(&map_j6, improved_options)?;
        // Issue 22: a failure mid-task and the path's tolerance, in files of their own.
        stage(
            self.quiet,
            "healthy arm: dexterity space, l = 1 m, Δ = 72° (the failure section)",
        );
        let healthy_path = dir.join("paper_healthy.dexmap");
        let (healthy, _) = get_map(&arm, &settings, &healthy_path, self.quiet, "healthy map", set.policy())?;
        let maps = (&healthy, healthy_path.as_path());
        super::demo_failure::failure_part(&arm, maps, (START, GOAL), (dir, self.quiet, self.seed), set)?;

        let summary = DemoSummary {
            seconds: started.elapsed().as_secs_f64(),
            samples: self.samples.get(),
            seed: self.seed,
            joint4_map,
            joint6_map,
            cost_model: improved_options.cost.to_string(),
            k: k_of(&improved_options.cost),
            plain: PlanSummary::of(&p),
            improved: PlanSummary::of(&i),
            length_change_pct: c.length_change_pct,
            mean_dexterity_change_pct: c.mean_dexterity_change_pct,
            min_dexterity_change_pct: c.min_dexterity_change_pct,
            node_count_change: c.node_count_change,
            paper: PaperNumbers::PUBLISHED,
            trajectory,
            viewer,
            survey,
            lambda_sweep,
        };
        // Through a `Value` so the keys come out sorted, as they always have.
        let json = serde_json::to_value(&summary).context("summary.json")?;
        let json = serde_json::to_string_pretty(&json).context("summary.json")?;
        set.write_atomic(&dir.join("summary.json"), |w| w.write_all(json.as_bytes()))?;
        let report_text = markdown::demo(&summary);
        set.write_atomic(&dir.join("report.md"), |w| w.write_all(report_text.as_bytes()))?;
        Ok((summary, c))
    }

    /// Part 1: joint 4 locked at 75° — the degraded workspace and its dexterity space (Figs. 5–9).
    fn joint4_part(&self, arm: &Model, settings: &MapSettings, set: &OutputSet) -> Result<MapSummary> {
        let dir = &self.out;
        stage(self.quiet, "joint 4 locked at 75°: degraded workspace (Fig. 5)");
        let arm_j4 = locked(arm, 4, 75.0)?;
        let cloud = dexspace::workspace::sample(&arm_j4, WORKSPACE_SAMPLES, self.seed)?;
        let cloud_points: Vec<[f64; 3]> = cloud.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
        figures::workspace_figure(&dir.join("fig5_workspace_j4_75.png"), &arm_j4, &cloud_points, set)?;
        stage(
            self.quiet,
            "joint 4 locked at 75°: dexterity space, l = 1 m, Δ = 72° (Figs. 6–9)",
        );
        let path = dir.join("paper_j4_75.dexmap");
        let (map_j4, summary) = get_map(&arm_j4, settings, &path, self.quiet, "joint 4 map", set.policy())?;
        figures::map_figures(dir, &map_j4, &demo_figures("j4_75"), set)?;
        Ok(summary)
    }

    /// Plain and improved A* on the joint-6 map, their CSVs and Figs. 10–11.
    fn plan_figures(
        &self,
        map_j6: &DexterityMap,
        improved_options: &SearchOptions,
        set: &OutputSet,
    ) -> Result<(Plan, Plan)> {
        let dir = &self.out;
        let plain = run_search(map_j6, None, START, GOAL, &SearchOptions::plain())?;
        let improved = run_search(map_j6, None, START, GOAL, improved_options)?;
        let (Some(p), Some(i)) = (plain.plan(), improved.plan()) else {
            bail!(
                "the demo found no path on the paper scenario (plain: {}, improved: {})",
                plain.plan().is_some(),
                improved.plan().is_some()
            );
        };
        write_plan_csv(&dir.join("plan_plain.csv"), p, set)?;
        write_plan_csv(&dir.join("plan_improved.csv"), i, set)?;
        let (bg_points, bg_values): (Vec<[f64; 3]>, Vec<f64>) = map_j6.points().unzip();
        report::paths3d(
            dir.join("fig10_paths.png"),
            "Fig. 10: plain vs improved A*, joint 6 locked at 149°",
            Some((&bg_points, &bg_values)),
            &[
                ("improved A*", &i.points, report::colormap::palette(1)),
                ("plain A*", &p.points, report::colormap::palette(0)),
            ],
            START,
            GOAL,
            &PathsOptions::default(),
            set,
        )?;
        let (sp, si) = (dexterity_series(p), dexterity_series(i));
        report::series(
            dir.join("fig11_dexterity_along_paths.png"),
            "Fig. 11: dexterity along the paths (joint 6 locked at 149°)",
            "distance along the path [m]",
            "dexterity D",
            &[("plain A*", &sp), ("improved A*", &si)],
            &SeriesOptions {
                y_range: Some((0.0, 1.0)),
                ..SeriesOptions::default()
            },
            set,
        )?;
        Ok((p.clone(), i.clone()))
    }

    /// Beyond the paper: can the locked arm follow the improved path in joint space, with
    /// the attitude chosen per cube and with each attitude reached at every cube held fixed?
    fn follow_part(
        &self,
        arm: &Model,
        arm_j6: &Model,
        map_j6: &DexterityMap,
        map_path: &Path,
        (p, i): (&Plan, &Plan),
        set: &OutputSet,
    ) -> Result<(TrajectorySummary, String)> {
        let dir = &self.out;
        stage(
            self.quiet,
            "following the improved path in joint space (attitude chosen per cube from the map)",
        );
        let follow_options = FollowOptions {
            seed: self.seed,
            ..FollowOptions::default()
        };
        let best = trajectory::follow(
            arm_j6,
            &i.points,
            AttitudePolicy::best_on_map(map_j6, &i.points).with_context(|| format!("map `{}`", map_path.display()))?,
            &follow_options,
        )?;
        if !best.samples.is_empty() {
            super::follow::write_trajectory(&dir.join("trajectory_improved.csv"), arm_j6, &best, set)?;
            super::follow::plot_joints(&dir.join("fig12_joint_angles.png"), arm_j6, &best, set)?;
        }
        // The interactive 3D view of the map, both plans and the arm along the trajectory.
        let drawn = (!best.samples.is_empty())
            .then(|| ArmTrajectory::from_follow(arm, arm_j6, "improved", &best))
            .transpose()?;
        let input = ViewerInput {
            map: map_j6,
            title: format!("{}, {}", arm.name(), fault::describe_locks(arm_j6)),
            plans: [("plain", p), ("improved", i)]
                .map(|(name, plan)| PlanPath {
                    name: name.to_string(),
                    points: plan.points.clone(),
                })
                .to_vec(),
            trajectory: drawn,
            colour_by_quality: false,
            collision: None,
        };
        view::write_html(&dir.join(VIEWER_FILE), &input, set)?;
        let attitudes = map_j6.attitudes();
        let everywhere =
            (0..map_j6.attitude_count()).filter(|&a| i.keys.iter().all(|k| map_j6.reached(*k, a) == Some(true)));
        let mut fixed = Vec::new();
        for a in everywhere {
            let r = *attitudes.rotation(a).expect("index from the map");
            let result = trajectory::follow(arm_j6, &i.points, AttitudePolicy::Fixed(r), &follow_options)?;
            fixed.push(FixedAttitudeTry {
                euler: attitudes.euler(a),
                stop: StopPoint::of(&result.outcome),
            });
        }
        Ok((TrajectorySummary::new(&best, fixed), VIEWER_FILE.to_string()))
    }

    /// Beyond the paper: what every single-joint failure costs paper-7r.
    fn survey_part(&self, arm: &Model, set: &OutputSet) -> Result<SurveySummary> {
        stage(
            self.quiet,
            "fault-tolerance survey of paper-7r (7 joints × 4 lock angles, l = 2 m, 64 attitudes)",
        );
        let survey_settings = SurveySettings {
            angles: SURVEY_ANGLES,
            voxel: SURVEY_VOXEL,
            attitudes: AttitudeSet::uniform(SURVEY_ATTITUDES)?,
            samples: SURVEY_SAMPLES,
            seed: self.seed,
            max_memory: dexspace::memory::MemoryLimit::Available,
        };
        let t = Instant::now();
        let survey = dexspace::survey::survey(arm, &survey_settings, &super::survey::CaseLines::new(self.quiet))?;
        let seconds = t.elapsed().as_secs_f64();
        super::survey::write_outputs(&self.out, &survey, set)?;
        Ok(SurveySummary::new(survey, seconds))
    }

    /// Every joint over [`CONTINUUM_ANGLES`] lock values, into [`CONTINUUM_DIR`]: the
    /// survey's files and survey_curve.png, mean D against the lock value per joint.
    fn continuum_part(&self, arm: &Model, set: &OutputSet) -> Result<()> {
        stage(
            self.quiet,
            &format!("survey over the continuum: 7 joints × {CONTINUUM_ANGLES} lock values (survey_continuum/)"),
        );
        let settings = SurveySettings {
            angles: CONTINUUM_ANGLES,
            voxel: SURVEY_VOXEL,
            attitudes: AttitudeSet::uniform(SURVEY_ATTITUDES)?,
            samples: SURVEY_SAMPLES,
            seed: self.seed,
            max_memory: dexspace::memory::MemoryLimit::Available,
        };
        let t = Instant::now();
        let survey = dexspace::survey::survey(arm, &settings, &super::survey::CaseLines::new(self.quiet))?;
        let dir = self.out.join(CONTINUUM_DIR);
        super::figures::create_dir(&dir, "--out")?;
        super::survey::write_outputs_with_curve(&dir, &survey, set)?;
        if !self.quiet {
            errln!(
                "  {} cases in {:.1} s; {} degenerate",
                survey.cases.len() + 1,
                t.elapsed().as_secs_f64(),
                survey.degenerate_cases().count()
            );
        }
        Ok(())
    }
}

/// The improved planner at each λ of [`SWEEP_LAMBDAS`], its k and cost family kept.
fn lambda_sweep(map_j6: &DexterityMap, improved_options: &SearchOptions) -> Result<Vec<SweepRow>> {
    let k = k_of(&improved_options.cost);
    SWEEP_LAMBDAS
        .iter()
        .map(|&lambda| {
            let cost = match improved_options.cost {
                CostModel::PaperB { .. } => CostModel::PaperB { lambda, k },
                CostModel::PaperA { .. } | CostModel::Plain => CostModel::PaperA { lambda, k },
            };
            let options = SearchOptions {
                cost,
                ..*improved_options
            };
            let r = run_search(map_j6, None, START, GOAL, &options)?;
            Ok(SweepRow {
                lambda,
                metrics: r.plan().map(Plan::metrics),
            })
        })
        .collect()
}

fn k_of(cost: &CostModel) -> f64 {
    match cost {
        CostModel::PaperA { k, .. } | CostModel::PaperB { k, .. } => *k,
        CostModel::Plain => planner::DEFAULT_K,
    }
}
