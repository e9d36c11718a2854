//! `bench sweep`: every joint locked at every `--every` degrees, one timed map per
//! lock with the map settings (by default the paper's: l = 1 m, 125 attitudes), each
//! map's time and solver, the worst and the total, and checks of every map while
//! timing: a degenerate lock (collinear axes) must give D = 0, every pair decided by
//! the rank (no IK search),
//! and with `--reference` every map must match the reference's cubes and pairs.

use super::args::{RobotArgs, estimate_line, parse_locks};
use super::map::MapArgs;
use super::progress::Bar;
use crate::cli::out;
use anyhow::{Context, Result, bail};
use dexspace::dexterity::{self, DexterityMap, MapEstimate, MapSettings};
use dexspace::fault::{self, LockedJoint};
use dexspace::ik::IkMethod;
use dexspace::ik::analytic::AnalyticIk;
use dexspace::ik::analytic::classify::Structure;
use dexspace::io::input::{self, InputKind};
use dexspace::io::policy::{OutputKind, Outputs, Sink};
use dexspace::model::Model;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Largest `|mean D|` difference from the reference that still agrees: the builds
/// are deterministic (every query's work is fixed by its seed), so only the text
/// round trip of the reference's mean D may differ.
const MEAN_D_TOLERANCE: f64 = 1e-9;

#[derive(Debug, clap::Args)]
pub(crate) struct BenchSweepCmd {
    /// The robot (default: the paper arm); `--lock` joints stay locked in every map.
    #[command(flatten)]
    robot: RobotArgs,
    /// Map settings of every map (defaults: the paper map's, l = 1 m, euler:72).
    #[command(flatten)]
    map: MapArgs,
    /// The joints to sweep: 1-based robot-file numbers, comma separated (default: every
    /// free joint).
    #[arg(long, value_delimiter = ',')]
    joints: Vec<usize>,
    /// Lock-angle step (deg): every swept joint at 0°, DEG, 2·DEG, … below 360° (an angle
    /// above 180° is locked at its equivalent in (-180°, 180°]; angles outside the
    /// joint's limits are skipped). 15 gives 24 angles.
    #[arg(long, value_name = "DEG", default_value_t = 15.0)]
    every: f64,
    /// A reference written by `bench sweep --out` with the same settings: every map's
    /// cubes, reached pairs and mean D must equal its row (default: none).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Write one CSV row per map (joint,angle_deg,seconds,cpu_seconds,solver,cubes,
    /// reached_pairs,mean_d; s), usable as a later `--reference` (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// One map of the sweep.
#[derive(Debug, Clone, Serialize)]
struct SweepMap {
    /// 1-based robot-file number of the locked joint.
    joint: usize,
    /// Lock angle (deg, 0 ≤ angle < 360 as swept).
    angle_deg: f64,
    /// Wall-clock build time (s).
    seconds: f64,
    /// CPU time of the process over the build, every thread (s; `None` where the
    /// system does not tell): on a busy machine it stays near the idle figure.
    cpu_seconds: Option<f64>,
    /// `rank` (degenerate lock), `closed form`, `1-D search` or `numeric`.
    solver: &'static str,
    cubes: usize,
    reached_pairs: u64,
    mean_d: f64,
    /// IK queries (the workspace fill's included).
    ik_queries: u64,
}

/// `bench sweep --json`.
#[derive(Debug, Serialize)]
struct SweepSummary {
    robot: String,
    settings: String,
    threads: usize,
    maps: Vec<SweepMap>,
    /// Locks skipped: outside the joint's limits.
    skipped: Vec<String>,
    worst: Option<SweepMap>,
    total_seconds: f64,
    /// CPU time of every map (s), when the system tells.
    total_cpu_seconds: Option<f64>,
    degenerate_checked: usize,
    reference_checked: usize,
    /// One line per failed check (empty: every check passed).
    failures: Vec<String>,
}

impl BenchSweepCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        if let Some(r) = &self.reference {
            outputs.protect(r);
        }
        if let Some(out) = &self.out {
            super::args::output_path(out, "--out", outputs)?;
        }
        if !(self.every.is_finite() && self.every > 0.0 && self.every <= 360.0) {
            bail!("--every {}: expected a step in degrees in (0, 360]", self.every);
        }
        let healthy = self.robot.load_healthy()?;
        let fixed = parse_locks(&healthy, &self.robot.locks)?;
        let (cases, skipped) = self.cases(&healthy, &fixed)?;
        let settings_text = self.settings_text(&healthy);
        let reference = match &self.reference {
            Some(path) => Some(Reference::read(path, &settings_text)?),
            None => None,
        };
        let bar = Bar::new(self.quiet);
        self.check_work(&cases, &bar)?;
        if !self.json {
            outln!(
                "sweep of `{}`: {} maps ({}), {settings_text}, {} threads",
                healthy.name(),
                cases.len(),
                self.joints_text(&cases),
                rayon::current_num_threads()
            );
        }
        let mut checks = Checks::default();
        let mut maps = Vec::with_capacity(cases.len());
        for case in &cases {
            let (row, map) = self.timed(case)?;
            checks.check(case, &map, &row, reference.as_ref());
            if !self.json {
                print_row(&row);
            }
            maps.push(row);
        }
        if let Some(path) = &self.out {
            outputs.write(path, OutputKind::Csv, |w| write_csv(w, &settings_text, &maps))?;
        }
        let summary = SweepSummary {
            robot: healthy.name().to_string(),
            settings: settings_text,
            threads: rayon::current_num_threads(),
            worst: maps.iter().max_by(|a, b| a.seconds.total_cmp(&b.seconds)).cloned(),
            total_seconds: maps.iter().map(|m| m.seconds).sum(),
            total_cpu_seconds: maps.iter().map(|m| m.cpu_seconds).sum(),
            maps,
            skipped,
            degenerate_checked: checks.degenerate,
            reference_checked: checks.referenced,
            failures: checks.failures,
        };
        if self.json {
            out::json(&summary, false)?;
        } else {
            print_summary(&summary, self.out.as_deref());
        }
        Ok(if summary.failures.is_empty() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }

    /// One timed map of the sweep and its row.
    fn timed(&self, case: &Case) -> Result<(SweepMap, DexterityMap)> {
        let (started, cpu_before) = (Instant::now(), process_cpu_seconds());
        let map = dexterity::build_within(&case.model, &case.settings, self.map.limit(), &Bar::new(true))?;
        let seconds = started.elapsed().as_secs_f64();
        let cpu_seconds = cpu_before.zip(process_cpu_seconds()).map(|(a, b)| b - a);
        let row = SweepMap {
            joint: case.joint,
            angle_deg: case.angle_deg,
            seconds,
            cpu_seconds,
            solver: solver_of(&case.model, &map),
            cubes: map.len(),
            reached_pairs: super::bench_map::reached_pairs(&map),
            mean_d: map.mean_dexterity(),
            ik_queries: map.stats().ik_queries,
        };
        Ok((row, map))
    }

    /// The locked models, joint by joint and angle by angle, and the locks skipped.
    fn cases(&self, healthy: &Model, fixed: &[LockedJoint]) -> Result<(Vec<Case>, Vec<String>)> {
        let free: Vec<usize> = healthy
            .joints()
            .iter()
            .map(|j| j.source_index + 1)
            .filter(|n| !fixed.iter().any(|l| l.number() == *n))
            .collect();
        let joints = if self.joints.is_empty() {
            free.clone()
        } else {
            self.joints.clone()
        };
        if let Some(j) = joints.iter().find(|j| !free.contains(j)) {
            bail!(
                "--joints {j}: not a free joint of `{}` (free joints: {})",
                healthy.name(),
                free.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")
            );
        }
        let steps = (360.0 / self.every).ceil() as usize;
        let (mut cases, mut skipped) = (Vec::new(), Vec::new());
        for &joint in &joints {
            let Some(j) = healthy.joints().iter().find(|x| x.source_index + 1 == joint) else {
                continue;
            };
            for k in 0..steps {
                let angle_deg = k as f64 * self.every;
                if angle_deg >= 360.0 {
                    break;
                }
                let value = if angle_deg > 180.0 {
                    angle_deg - 360.0
                } else {
                    angle_deg
                }
                .to_radians();
                if !j.limits.contains(value, dexspace::model::LOCK_VALUE_TOLERANCE) {
                    skipped.push(format!("joint {joint} at {angle_deg}° (outside its limits)"));
                    continue;
                }
                let mut locks = fixed.to_vec();
                locks.push(LockedJoint::new(healthy, joint - 1, value)?);
                let model = fault::lock(healthy, &locks).with_context(|| format!("joint {joint} at {angle_deg}°"))?;
                let settings = self.map.settings_for(&model)?;
                cases.push(Case {
                    joint,
                    angle_deg,
                    model,
                    settings,
                });
            }
        }
        if cases.is_empty() {
            bail!("--joints/--every: no lock of the sweep is within the joints' limits");
        }
        Ok((cases, skipped))
    }

    /// The work before it starts: the largest map's estimate, refused past the memory
    /// limit, and the pairs of the whole sweep.
    fn check_work(&self, cases: &[Case], bar: &Bar) -> Result<()> {
        let estimates: Vec<MapEstimate> = cases.iter().map(|c| MapEstimate::of(&c.model, &c.settings)).collect();
        let worst = estimates
            .iter()
            .max_by_key(|e| e.peak_bytes)
            .expect("cases() returns at least one case");
        let budget = self.map.limit().resolve();
        worst
            .check(&budget)
            .map_err(|refusal| anyhow::anyhow!(refusal.cli_line()))?;
        let pairs: u64 = estimates.iter().map(|e| e.pairs).sum();
        bar.note(&format!(
            "{} (largest map); the sweep: at most {pairs:.2e} pairs in {} maps, one at a time",
            estimate_line(worst, &budget),
            cases.len()
        ));
        Ok(())
    }

    /// The settings every map shares, as the reference's first line records them (a
    /// reference of any angles serves a sweep of some of them).
    fn settings_text(&self, healthy: &Model) -> String {
        let r = self.map.request();
        let locks = if self.robot.locks.is_empty() {
            String::new()
        } else {
            format!(", locked {}", self.robot.locks.join(" "))
        };
        format!(
            "robot {}{locks}, voxel {} m, attitudes {}, samples {}, seed {}, workspace {}, effort {:?}, ik {}",
            healthy.name(),
            r.voxel.get(),
            r.attitudes.kind(),
            r.samples,
            r.seed,
            r.workspace,
            r.effort,
            r.ik
        )
    }

    fn joints_text(&self, cases: &[Case]) -> String {
        let mut joints: Vec<usize> = cases.iter().map(|c| c.joint).collect();
        joints.dedup();
        let list: Vec<String> = joints.iter().map(|j| j.to_string()).collect();
        format!("joints {} every {}°", list.join(","), self.every)
    }
}

/// One lock of the sweep.
struct Case {
    joint: usize,
    angle_deg: f64,
    model: Model,
    settings: MapSettings,
}

/// The checks made while timing: their counts and failures.
#[derive(Default)]
struct Checks {
    degenerate: usize,
    referenced: usize,
    failures: Vec<String>,
}

impl Checks {
    /// A degenerate lock must reach nothing, every pair decided by rank; with a
    /// reference, the map must match its row.
    fn check(&mut self, case: &Case, map: &DexterityMap, row: &SweepMap, reference: Option<&Reference>) {
        if dexterity::rank_decides(&case.model, case.settings.attitudes.task()) {
            self.degenerate += 1;
            let pairs = (map.len() * map.attitude_count()) as u64;
            let by_rank = map.stats().rank_decided;
            if row.reached_pairs != 0 || by_rank != pairs {
                self.failures.push(format!(
                    "joint {} at {}°: a degenerate lock reached {} pairs and decided {by_rank} of {pairs} by rank \
                     (expected 0 and all)",
                    row.joint, row.angle_deg, row.reached_pairs
                ));
            }
        }
        if let Some(reference) = reference {
            self.referenced += 1;
            self.failures.extend(reference.check(row));
        }
    }
}

fn print_row(row: &SweepMap) {
    outln!(
        "joint {} at {:>5}°: {:>7.3} s (CPU {})  {:>5} cubes  {:>8} pairs reached  mean D {:.4}  {}",
        row.joint,
        row.angle_deg,
        row.seconds,
        cpu_text(row.cpu_seconds),
        row.cubes,
        row.reached_pairs,
        row.mean_d,
        row.solver
    );
}

/// Which solver decided the map's pairs.
fn solver_of(model: &Model, map: &DexterityMap) -> &'static str {
    let pairs = (map.len() * map.attitude_count()) as u64;
    if map.stats().rank_decided >= pairs && pairs > 0 {
        return "rank";
    }
    if map.header().ik != IkMethod::Analytic {
        return "numeric";
    }
    match AnalyticIk::new(model).map(|ik| ik.classification().structure) {
        Some(Structure::TwoIntersecting) => "1-D search",
        Some(_) => "closed form",
        None => "analytic",
    }
}

/// Clock ticks per second of `/proc/self/stat`'s times: Linux's `USER_HZ`, 100 on
/// every architecture's user ABI.
const USER_HZ: f64 = 100.0;

/// CPU seconds (user + system, every thread) the process has used so far, from
/// Linux's `/proc/self/stat` (fields 14 and 15, after the command name); `None`
/// elsewhere.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    // After the name: state is field 3, so utime (14) and stime (15) are at 11, 12.
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / USER_HZ)
}

fn cpu_text(cpu: Option<f64>) -> String {
    cpu.map_or_else(|| "unknown".to_string(), |c| format!("{c:.2} s"))
}

fn print_summary(s: &SweepSummary, out_path: Option<&Path>) {
    for k in &s.skipped {
        outln!("skipped    {k}");
    }
    if let Some(w) = &s.worst {
        outln!(
            "worst: joint {} at {}°, {:.3} s (CPU {}, {}); total {:.2} s (CPU {}) over {} maps",
            w.joint,
            w.angle_deg,
            w.seconds,
            cpu_text(w.cpu_seconds),
            w.solver,
            s.total_seconds,
            cpu_text(s.total_cpu_seconds),
            s.maps.len()
        );
    }
    let mut solvers: Vec<(&str, usize)> = Vec::new();
    for m in &s.maps {
        match solvers.iter_mut().find(|(name, _)| *name == m.solver) {
            Some((_, n)) => *n += 1,
            None => solvers.push((m.solver, 1)),
        }
    }
    let by: Vec<String> = solvers.iter().map(|(name, n)| format!("{n} {name}")).collect();
    outln!("solvers: {}", by.join(", "));
    outln!(
        "checks: {} degenerate locks at D = 0 decided by rank, {} maps against the reference; {}",
        s.degenerate_checked,
        s.reference_checked,
        if s.failures.is_empty() {
            "all passed".to_string()
        } else {
            format!("{} failed", s.failures.len())
        }
    );
    for f in &s.failures {
        outln!("failed     {f}");
    }
    if let Some(p) = out_path {
        outln!("wrote {}", dexspace::text::terminal_safe(&p.display().to_string()));
    }
}

fn write_csv(w: &mut dyn Write, settings: &str, maps: &[SweepMap]) -> std::io::Result<()> {
    writeln!(w, "# dexspace bench sweep: {settings}")?;
    writeln!(
        w,
        "joint,angle_deg,seconds,cpu_seconds,solver,cubes,reached_pairs,mean_d"
    )?;
    for m in maps {
        let cpu = m.cpu_seconds.map_or_else(String::new, |c| format!("{c:.2}"));
        writeln!(
            w,
            "{},{},{:.6},{cpu},{},{},{},{:.17e}",
            m.joint, m.angle_deg, m.seconds, m.solver, m.cubes, m.reached_pairs, m.mean_d
        )?;
    }
    Ok(())
}

/// A `bench sweep --out` CSV: per (joint, angle) the cubes, reached pairs and mean D.
struct Reference {
    shown: String,
    rows: Vec<(usize, f64, usize, u64, f64)>,
}

impl Reference {
    fn read(path: &Path, settings: &str) -> Result<Reference> {
        let shown = dexspace::text::one_line(&path.display().to_string());
        let text = input::read_to_string(path, InputKind::SweepCsv)?;
        let mut lines = text.lines();
        let first = lines.next().unwrap_or("");
        let written = first.strip_prefix("# dexspace bench sweep: ").unwrap_or("");
        if written != settings {
            bail!(
                "--reference {shown}: written for `{}`, not for this sweep's `{settings}`",
                dexspace::text::one_line(written)
            );
        }
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || anyhow::anyhow!("--reference {shown}: line {}: malformed row", i + 2);
            if f.len() != 8 {
                return Err(bad());
            }
            rows.push((
                f[0].parse().map_err(|_| bad())?,
                f[1].parse().map_err(|_| bad())?,
                f[5].parse().map_err(|_| bad())?,
                f[6].parse().map_err(|_| bad())?,
                f[7].parse().map_err(|_| bad())?,
            ));
        }
        Ok(Reference { shown, rows })
    }

    /// The failure line of `m` against its row, if it differs or has none.
    fn check(&self, m: &SweepMap) -> Option<String> {
        let Some(&(_, _, cubes, pairs, mean_d)) = self.rows.iter().find(|r| r.0 == m.joint && r.1 == m.angle_deg)
        else {
            return Some(format!(
                "joint {} at {}°: no row in the reference {}",
                m.joint, m.angle_deg, self.shown
            ));
        };
        let agrees = cubes == m.cubes && pairs == m.reached_pairs && (mean_d - m.mean_d).abs() <= MEAN_D_TOLERANCE;
        (!agrees).then(|| {
            format!(
                "joint {} at {}°: {} cubes, {} pairs, mean D {:.6}; the reference has {cubes}, {pairs}, {mean_d:.6}",
                m.joint, m.angle_deg, m.cubes, m.reached_pairs, m.mean_d
            )
        })
    }
}
