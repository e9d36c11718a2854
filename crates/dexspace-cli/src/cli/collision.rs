//! `robot --collision`: the robot's collision geometry and its allowed-collision
//! matrix, each pair with the rule that decided it; and the geometry loader the
//! commands share.

use super::args::RobotArgs;
use crate::cli::out;
use anyhow::{Context, Result, bail};
use dexspace::collision::{
    Checker, CollisionMatrix, CollisionMode, CollisionRequest, PackageResolver, PairRule, RobotGeometry, load_geometry,
    matrix, srdf,
};
use dexspace::model::Model;
use dexspace::text::terminal_safe;
use serde::Serialize;
use std::path::Path;

/// The allowed-collision matrix's options.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct MatrixArgs {
    /// An SRDF file whose `<disable_collisions>` pairs are disabled too [default: none].
    #[arg(long, id = "srdf", value_name = "FILE")]
    pub(crate) srdf: Option<String>,
    /// Random configurations the matrix samples ("always" and "never" in contact).
    #[arg(long = "acm-samples", id = "acm_samples", default_value_t = matrix::DEFAULT_SAMPLES)]
    pub(crate) samples: usize,
    /// Seed of those samples.
    #[arg(long = "acm-seed", id = "acm_seed", default_value_t = matrix::DEFAULT_SEED)]
    pub(crate) seed: u64,
}

/// What a command checks for collisions (docs/collision.md): `--collision`, the
/// scene (`--scene`, `--floor`) and the allowed-collision matrix's options.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct CollisionArgs {
    /// What is checked: none, self, scene or all [default: all when the robot file
    /// has collision geometry or a scene is given, else none].
    #[arg(long = "collision", id = "collision_mode", value_name = "MODE")]
    pub(crate) mode: Option<CollisionMode>,
    /// A TOML scene of obstacles, in the world frame (the robot's base frame after `[base]`)
    /// (default: none, no obstacles).
    #[arg(long, value_name = "FILE")]
    pub(crate) scene: Option<String>,
    /// A floor: the half-space below height Z (m, world frame); links touching it at
    /// the default configuration (the base standing on it) are exempt.
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub(crate) floor: Option<f64>,
    #[command(flatten)]
    pub(crate) matrix: MatrixArgs,
}

impl CollisionArgs {
    /// The library request these flags name.
    pub(crate) fn request(&self) -> CollisionRequest {
        CollisionRequest {
            mode: self.mode,
            scene: self.scene.as_ref().map(Into::into),
            floor: self.floor,
            srdf: self.matrix.srdf.as_ref().map(Into::into),
            acm_samples: self.matrix.samples,
            acm_seed: self.matrix.seed,
        }
    }

    /// The checker for `--robot` (`healthy`: the robot as loaded, before any lock);
    /// `None` when nothing is checked.
    pub(crate) fn checker(&self, robot: &RobotArgs, healthy: &Model) -> Result<Option<Checker>> {
        Ok(self.request().checker(&robot.robot, healthy, &resolver(robot)?)?)
    }

    /// [`CollisionArgs::checker`] for `--robot` as loaded, shared by threads
    /// (`MapSettings::collision`).
    pub(crate) fn shared_checker(&self, robot: &RobotArgs) -> Result<Option<std::sync::Arc<Checker>>> {
        Ok(self.checker(robot, &robot.load_healthy()?)?.map(std::sync::Arc::new))
    }
}

/// The packages `--package NAME=DIR` names, for mesh paths.
pub(crate) fn resolver(robot: &RobotArgs) -> Result<PackageResolver> {
    let mut r = PackageResolver::new();
    for p in &robot.chain.xacro.packages {
        r.add_spec(p).map_err(anyhow::Error::msg)?;
    }
    Ok(r)
}

/// The collision geometry of `--robot` for `healthy` (the robot as loaded), `None`
/// when its file has none.
pub(crate) fn geometry(robot: &RobotArgs, healthy: &Model) -> Result<Option<RobotGeometry>> {
    Ok(load_geometry(&robot.robot, healthy, &resolver(robot)?)?)
}

/// The matrix for `geometry` with `args`.
pub(crate) fn build_matrix(geometry: &RobotGeometry, args: &MatrixArgs) -> Result<CollisionMatrix> {
    let pairs = match &args.srdf {
        Some(f) => srdf::load_srdf(Path::new(f))?,
        None => Vec::new(),
    };
    Ok(CollisionMatrix::build(geometry, args.samples, args.seed, &pairs))
}

#[derive(Serialize)]
struct LinkJson<'a> {
    name: &'a str,
    frame: usize,
    shapes: Vec<&'static str>,
    bound_radius: f64,
}

#[derive(Serialize)]
struct PairJson<'a> {
    link1: &'a str,
    link2: &'a str,
    rule: PairRule,
    contacts: usize,
}

#[derive(Serialize)]
struct MatrixJson<'a> {
    robot: &'a str,
    links: Vec<LinkJson<'a>>,
    samples: usize,
    seed: u64,
    always_fraction: f64,
    pairs: Vec<PairJson<'a>>,
    enabled: usize,
}

fn rule_text(rule: PairRule) -> &'static str {
    match rule {
        PairRule::Adjacent => "disabled: adjacent",
        PairRule::Srdf => "disabled: SRDF",
        PairRule::Default => "disabled: in contact at the default configuration",
        PairRule::Always => "disabled: always in contact",
        PairRule::Never => "disabled: never in contact",
        PairRule::Enabled => "checked",
    }
}

/// Prints `robot --collision` (text or JSON).
pub(crate) fn print_matrix(robot: &RobotArgs, args: &MatrixArgs, json: bool) -> Result<()> {
    let healthy = robot.load_healthy()?;
    let Some(g) = geometry(robot, &healthy)? else {
        bail!(
            "{}: the robot file has no collision geometry",
            terminal_safe(&robot.robot)
        );
    };
    let m = build_matrix(&g, args).context("the allowed-collision matrix")?;
    let links = g.links();
    let report = MatrixJson {
        robot: healthy.name(),
        links: links
            .iter()
            .map(|l| LinkJson {
                name: l.name(),
                frame: l.frame(),
                shapes: l.bodies().iter().map(|b| b.shape.kind()).collect(),
                bound_radius: l.bound().1,
            })
            .collect(),
        samples: m.samples,
        seed: m.seed,
        always_fraction: matrix::ALWAYS_FRACTION,
        pairs: m
            .pairs
            .iter()
            .map(|p| PairJson {
                link1: links[p.a].name(),
                link2: links[p.b].name(),
                rule: p.rule,
                contacts: p.contacts,
            })
            .collect(),
        enabled: m.enabled().len(),
    };
    if json {
        out::json(&report, true)?;
        return Ok(());
    }
    outln!("robot      {}", terminal_safe(healthy.name()));
    outln!("links      {} with collision geometry", links.len());
    for l in &report.links {
        outln!(
            "  {:<20} frame {:>2}  {} (bound {:.3} m)",
            terminal_safe(l.name),
            l.frame,
            l.shapes.join(", "),
            l.bound_radius
        );
    }
    outln!(
        "matrix     {} pairs, {} checked; {} samples (seed {}), always = in contact in >= {:.0} %",
        report.pairs.len(),
        report.enabled,
        m.samples,
        m.seed,
        matrix::ALWAYS_FRACTION * 100.0
    );
    for p in &report.pairs {
        outln!(
            "  {:<20} {:<20} {} ({} of {} samples in contact)",
            terminal_safe(p.link1),
            terminal_safe(p.link2),
            rule_text(p.rule),
            p.contacts,
            m.samples
        );
    }
    Ok(())
}
