//! `bench map`: a timed build, which solver decided how many pairs, and the
//! false-negative audits of the map (and, for an analytic map, of the numerical
//! map of the same settings).

use super::args::RobotArgs;
use super::map::{MapArgs, MapSummary};
use super::progress::Bar;
use crate::cli::out;
use anyhow::Result;
use dexspace::dexterity::{self, Audit, BuildProfile, DexterityMap, MapSettings, StageFigures};
use dexspace::ik::IkMethod;
use dexspace::memory::MemoryLimit;
use dexspace::model::Model;
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub(crate) struct BenchMapCmd {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    map: MapArgs,
    /// With collision checks, the kinematic map (`--collision none`) is built too in
    /// the same run, for the time ratio and the pairs the checks removed.
    #[command(flatten)]
    collision: super::collision::CollisionArgs,
    /// Skip the numerical map of the same settings an analytic map is compared with.
    #[arg(long)]
    no_numeric: bool,
    /// Cubes re-checked with the reference budget to measure false negatives.
    #[arg(long, default_value_t = 100)]
    audit_cubes: usize,
    /// Random restarts of the reference check.
    #[arg(long, default_value_t = 200)]
    audit_restarts: usize,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl BenchMapCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let mut settings = self.map.settings_for(&model)?;
        settings.collision = self.collision.shared_checker(&self.robot)?;
        let bar = Bar::new(self.quiet);
        let all = settings.attitudes.len();
        self.map.check_memory(&model, &settings, all, &bar)?;
        let cpu_before = process_cpu_seconds();
        let (map, profile, seconds) = profiled_build(&model, &settings, self.map.limit(), &bar)?;
        let cpu = cpu_since(cpu_before);
        let audit = dexterity::audit(&model, &map, &settings, self.audit_cubes, self.audit_restarts)?;
        let decided = Decisions::of(&map);
        let kinematic = self.collision_comparison(&model, &settings, (&map, seconds, cpu), &bar)?;
        let numeric = self.numeric_comparison(&model, &settings, &map, &bar)?;
        let s = map.stats();
        let summary = BenchMapSummary {
            map: MapSummary::new(&map, seconds),
            cubes_per_second: map.len() as f64 / seconds,
            ik_queries_per_second: s.ik_queries as f64 / seconds,
            decided,
            audit,
            stages: profile.stages,
            numeric,
            collision_comparison: kinematic,
        };
        if self.json {
            out::json(&summary, false)?;
        } else {
            self.print(&map, seconds, &summary);
        }
        Ok(ExitCode::SUCCESS)
    }

    /// With collision checks: the kinematic map of the same settings, built now and
    /// compared with `built` (the map with the checks, its wall and CPU seconds).
    fn collision_comparison(
        &self,
        model: &Model,
        settings: &MapSettings,
        built: (&DexterityMap, f64, Option<f64>),
        bar: &Bar,
    ) -> Result<Option<CollisionComparison>> {
        let (map, seconds, cpu) = built;
        if settings.collision.is_none() {
            return Ok(None);
        }
        let none = MapSettings {
            collision: None,
            ..settings.clone()
        };
        let cpu_free_before = process_cpu_seconds();
        let (free, _, free_seconds) = profiled_build(model, &none, self.map.limit(), bar)?;
        let mut k = CollisionComparison::of(map, seconds, &free, free_seconds);
        if let (Some(with), Some(without)) = (cpu, cpu_since(cpu_free_before)) {
            k.cpu = Some(CpuComparison {
                seconds_with: with,
                seconds_without: without,
                ratio: with / without,
            });
        }
        Ok(Some(k))
    }

    /// An analytic map is compared with the numerical map of the same settings:
    /// every numeric solution is FK-verified, so a pair only it reaches is an
    /// analytic false negative, and a pair only the analytic map reaches is a
    /// numeric one. `None` for a numerical map or with `--no-numeric`.
    fn numeric_comparison(
        &self,
        model: &Model,
        settings: &MapSettings,
        map: &DexterityMap,
        bar: &Bar,
    ) -> Result<Option<NumericComparison>> {
        if map.header().ik != IkMethod::Analytic || self.no_numeric {
            return Ok(None);
        }
        let numeric_settings = MapSettings {
            method: IkMethod::Numeric,
            ..settings.clone()
        };
        self.map
            .check_memory(model, &numeric_settings, settings.attitudes.len(), bar)?;
        let (numeric, profile, seconds) = profiled_build(model, &numeric_settings, self.map.limit(), bar)?;
        let audit = dexterity::audit(model, &numeric, settings, self.audit_cubes, self.audit_restarts)?;
        Ok(Some(NumericComparison::of(map, &numeric, seconds, audit, profile)))
    }

    /// The text report of `summary` (the JSON's figures, as lines).
    fn print(&self, map: &DexterityMap, seconds: f64, summary: &BenchMapSummary) {
        let decided = &summary.decided;
        outln!(
            "map ({} IK): {} cubes, mean D {:.4}, {seconds:.2} s, {:.0} cubes/s, {:.0} IK queries/s",
            map.header().ik,
            map.len(),
            map.mean_dexterity(),
            summary.cubes_per_second,
            summary.ik_queries_per_second
        );
        outln!(
            "pairs: {} decided analytically, {} rejected by the certificates, {} reached and {} unreached by numeric IK",
            decided.analytic,
            decided.certificate_rejected,
            decided.numeric_reached,
            decided.numeric_unreached
        );
        print_stages("stages", &summary.stages);
        if let Some(k) = &summary.collision_comparison {
            print_collision(seconds, k);
        }
        self.print_audit("audit", &summary.audit);
        if let Some(n) = &summary.numeric {
            print_stages("numeric stages", &n.stages);
            outln!(
                "numeric map of the same settings: {:.2} s, {} pairs reached; {} reached only by the analytic map \
                 (numeric false-negative rate {:.3} %), {} only by the numeric map (analytic false negatives)",
                n.seconds,
                n.reached,
                n.analytic_only,
                100.0 * n.false_negative_rate,
                n.numeric_only
            );
            self.print_audit("numeric audit", &n.audit);
        }
    }

    fn print_audit(&self, what: &str, audit: &Audit) {
        outln!(
            "{what}: {} cubes, {} queries; {} reached by the map, {} more found by the reference ({} restarts): false-negative rate {:.3} %",
            audit.cubes,
            audit.queries,
            audit.map_reached,
            audit.missed,
            self.audit_restarts,
            100.0 * audit.false_negative_rate
        );
    }
}

/// A timed build under `limit` with its per-stage figures.
fn profiled_build(
    model: &Model,
    settings: &MapSettings,
    limit: MemoryLimit,
    bar: &Bar,
) -> Result<(DexterityMap, BuildProfile, f64)> {
    let started = Instant::now();
    let (map, profile) = dexterity::build_profiled_within(model, settings, limit, bar)?;
    Ok((map, profile, started.elapsed().as_secs_f64()))
}

/// One line per stage: time, IK effort, pairs reached, iterations per converged query.
fn print_stages(what: &str, stages: &[StageFigures]) {
    for s in stages {
        outln!(
            "{what}: {:<26} {:>3} rounds {:>7.2} s  {:>8} queries {:>9} searches {:>10} iterations {:>8} rejected \
             {:>8} analytic  {:>7} reached; iterations per converged query p50 {} p99 {} max {}",
            s.stage,
            s.rounds,
            s.seconds,
            s.ik_queries,
            s.ik_searches,
            s.ik_iterations,
            s.certificate_rejected,
            s.analytic_pairs,
            s.reached,
            s.converged_iterations_p50,
            s.converged_iterations_p99,
            s.converged_iterations_max
        );
    }
}

/// The collision comparison's lines: wall time (`seconds`: with the checks), then CPU time.
fn print_collision(seconds: f64, k: &CollisionComparison) {
    outln!(
        "collision: {:.2} s with the checks, {:.2} s without ({:.2}x); {} of {} kinematically reached \
         pairs blocked by collision ({:.2} %)",
        seconds,
        k.seconds_without,
        k.time_ratio,
        k.kinematic_reached.saturating_sub(k.reached),
        k.kinematic_reached,
        100.0 * k.removed_fraction
    );
    if let Some(c) = &k.cpu {
        outln!(
            "collision CPU: {:.2} s with the checks, {:.2} s without ({:.2}x), all threads",
            c.seconds_with,
            c.seconds_without,
            c.ratio
        );
    }
}

/// Which solver decided how many (cube, attitude) pairs of a map.
#[derive(Debug, Clone, Copy, Serialize)]
struct Decisions {
    /// Decided by the analytic solver (reached or not).
    analytic: u64,
    /// Rejected by the certificates before any numeric search.
    certificate_rejected: u64,
    /// Reached by numeric IK.
    numeric_reached: u64,
    /// Searched by numeric IK and left unreached.
    numeric_unreached: u64,
}

/// Reached (cube, attitude) pairs of `map`.
pub(crate) fn reached_pairs(map: &DexterityMap) -> u64 {
    (0..map.len())
        .map(|n| map.cell_bits(n).iter().map(|w| u64::from(w.count_ones())).sum::<u64>())
        .sum()
}

impl Decisions {
    fn of(map: &DexterityMap) -> Decisions {
        let s = map.stats();
        let pairs = (map.len() * map.attitude_count()) as u64;
        let reached = reached_pairs(map);
        let numeric = pairs.saturating_sub(s.analytic_pairs + s.certificate_rejected);
        let numeric_reached = if s.analytic_pairs > 0 { 0 } else { reached };
        Decisions {
            analytic: s.analytic_pairs,
            certificate_rejected: s.certificate_rejected,
            numeric_reached,
            numeric_unreached: numeric.saturating_sub(numeric_reached),
        }
    }
}

/// `bench map` of an analytic map: the numerical map of the same settings.
#[derive(Debug, Serialize)]
struct NumericComparison {
    /// Wall-clock seconds of the numerical build.
    seconds: f64,
    /// Pairs the numerical map reaches.
    reached: u64,
    /// Pairs only the analytic map reaches (numeric false negatives).
    analytic_only: u64,
    /// Pairs only the numerical map reaches (analytic false negatives; 0 expected).
    numeric_only: u64,
    /// `analytic_only` / pairs the analytic map reaches.
    false_negative_rate: f64,
    /// Pairs by solver in the numerical map.
    decided: Decisions,
    /// The numerical map's audit against the numeric reference.
    audit: Audit,
    /// Per-stage figures of the numerical build.
    stages: Vec<StageFigures>,
}

impl NumericComparison {
    fn of(
        analytic: &DexterityMap,
        numeric: &DexterityMap,
        seconds: f64,
        audit: Audit,
        profile: BuildProfile,
    ) -> NumericComparison {
        let (mut analytic_only, mut numeric_only) = (0u64, 0u64);
        for n in 0..analytic.len() {
            for (a, b) in analytic.cell_bits(n).iter().zip(numeric.cell_bits(n)) {
                analytic_only += u64::from((a & !b).count_ones());
                numeric_only += u64::from((b & !a).count_ones());
            }
        }
        let truly = reached_pairs(analytic);
        NumericComparison {
            seconds,
            reached: reached_pairs(numeric),
            analytic_only,
            numeric_only,
            false_negative_rate: if truly == 0 {
                0.0
            } else {
                analytic_only as f64 / truly as f64
            },
            decided: Decisions::of(numeric),
            audit,
            stages: profile.stages,
        }
    }
}

/// `bench map` with collision checks: the same map without them, built in the same run.
#[derive(Debug, Serialize)]
struct CollisionComparison {
    /// Wall-clock seconds of the kinematic build.
    seconds_without: f64,
    /// Seconds with the checks / seconds without.
    time_ratio: f64,
    /// Pairs the map with the checks reaches.
    reached: u64,
    /// Pairs the kinematic map reaches.
    kinematic_reached: u64,
    /// Of the kinematic map's reached pairs, the fraction the checks removed.
    removed_fraction: f64,
    /// Mean D without the checks.
    kinematic_mean_dexterity: f64,
    /// The same comparison in CPU time (Linux), which a loaded machine disturbs less.
    cpu: Option<CpuComparison>,
}

/// CPU seconds of the two builds, summed over the process's threads.
#[derive(Debug, Serialize)]
struct CpuComparison {
    seconds_with: f64,
    seconds_without: f64,
    /// `seconds_with / seconds_without`.
    ratio: f64,
}

/// The CPU time (s) the process's live threads have used: the sum of
/// `/proc/self/task/*/schedstat`'s first field (ns); `None` off Linux. The map's
/// worker threads live as long as the process, so differences time one build.
fn process_cpu_seconds() -> Option<f64> {
    let mut ns: u64 = 0;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let text = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        ns += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// CPU seconds since `before` ([`process_cpu_seconds`]).
fn cpu_since(before: Option<f64>) -> Option<f64> {
    Some(process_cpu_seconds()? - before?)
}

impl CollisionComparison {
    fn of(map: &DexterityMap, seconds: f64, kinematic: &DexterityMap, seconds_without: f64) -> CollisionComparison {
        let (reached, kinematic_reached) = (reached_pairs(map), reached_pairs(kinematic));
        CollisionComparison {
            seconds_without,
            time_ratio: seconds / seconds_without,
            reached,
            kinematic_reached,
            removed_fraction: if kinematic_reached == 0 {
                0.0
            } else {
                kinematic_reached.saturating_sub(reached) as f64 / kinematic_reached as f64
            },
            kinematic_mean_dexterity: kinematic.mean_dexterity(),
            cpu: None,
        }
    }
}

/// `bench map --json`: the map summary, rates, the decisions and the audits.
#[derive(Serialize)]
struct BenchMapSummary {
    #[serde(flatten)]
    map: MapSummary,
    cubes_per_second: f64,
    ik_queries_per_second: f64,
    decided: Decisions,
    audit: Audit,
    /// Per-stage figures of the build (time, IK effort, pairs reached).
    stages: Vec<StageFigures>,
    /// For an analytic map: the numerical map of the same settings, compared pair by pair.
    numeric: Option<NumericComparison>,
    /// With collision checks: the kinematic map of the same settings.
    #[serde(skip_serializing_if = "Option::is_none")]
    collision_comparison: Option<CollisionComparison>,
}
