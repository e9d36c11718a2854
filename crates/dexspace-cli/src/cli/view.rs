//! `view`: one self-contained HTML page with the map, plans and a trajectory.

use super::follow::{map_model, read_plan};
use anyhow::Result;
use dexspace::collision::{CollisionRequest, PackageResolver, load_geometry};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::io::policy::Outputs;
use dexspace::view::{self, ArmTrajectory, CollisionView, PlanPath, ViewerInput};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct ViewCmd {
    /// Dexterity map (.dexmap).
    #[arg(long)]
    map: PathBuf,
    /// A planned path (CSV from `plan --out`, header `x,y,z,D` or `x,y,z`). Repeatable.
    #[arg(long)]
    plan: Vec<PathBuf>,
    /// A trajectory (CSV from `follow --out`: s,t,x,y,z,alpha,beta,gamma, every joint) to draw the arm
    /// along (default: none, no arm).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// The robot file, if the map's robot is not built in (default: the map's built-in robot).
    #[arg(long)]
    robot: Option<String>,
    #[command(flatten)]
    chain: super::args::ChainArgs,
    /// Output page (.html).
    #[arg(long)]
    out: PathBuf,
    /// What colours the cubes: `dexterity` (D) or `quality` (the map's `map --quality`
    /// measure, fitted to its range; D still filters the cubes).
    #[arg(long = "colour-by", value_enum, default_value = "dexterity")]
    colour_by: super::quality::ColourBy,
    /// A TOML scene of obstacles to draw, in the world frame (the robot's base frame
    /// after `[base]`; docs/collision.md) [default: none]. The robot's link shapes are
    /// drawn whenever its file has collision geometry.
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// A floor to draw: the half-space below height Z (m, world frame) [default: none].
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    floor: Option<f64>,
}

impl ViewCmd {
    pub fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let inputs = std::iter::once(&self.map)
            .chain(&self.plan)
            .chain(&self.trajectory)
            .chain(&self.scene);
        inputs.for_each(|p| outputs.protect(p));
        super::args::output_path(&self.out, "--out", outputs)?;
        let map = mapfile::load(&self.map)?;
        let colour_by_quality = self.colour_by == super::quality::ColourBy::Quality;
        if colour_by_quality {
            // The one error line of a map without a quality section.
            super::quality::colour_values(&map, self.colour_by)?;
        }
        let plans = self
            .plan
            .iter()
            .map(|p| {
                Ok(PlanPath {
                    name: file_label(p),
                    points: read_plan(p, &map)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let trajectory = match &self.trajectory {
            Some(path) => Some(read_trajectory(
                path,
                &map,
                &self.map,
                self.robot.as_deref(),
                outputs,
                &self.chain,
            )?),
            None => None,
        };
        let title = map_title(&map, &self.map, self.robot.as_deref(), outputs, &self.chain);
        let collision = self.collision_view(&map, outputs)?;
        let input = ViewerInput {
            map: &map,
            title,
            plans,
            trajectory,
            colour_by_quality,
            collision,
        };
        view::write_html(&self.out, &input, outputs)?;
        let bytes = std::fs::metadata(&self.out).map(|m| m.len()).unwrap_or(0);
        outln!(
            "wrote {} ({:.2} MB: {} cubes, {} plans{}{})",
            self.out.display(),
            bytes as f64 / 1e6,
            map.len(),
            input.plans.len(),
            if input.trajectory.is_some() {
                ", 1 trajectory"
            } else {
                ""
            },
            collision_note(input.collision.as_ref())
        );
        Ok(ExitCode::SUCCESS)
    }

    /// The scene (`--scene`, `--floor`) and the map's robot's link shapes, `None` when
    /// there is neither (the page is then the one without collision data).
    fn collision_view(&self, map: &DexterityMap, outputs: &Outputs) -> Result<Option<CollisionView>> {
        let request = CollisionRequest {
            scene: self.scene.clone(),
            floor: self.floor,
            ..CollisionRequest::default()
        };
        let scene = request.load_scene()?;
        let robot = self.robot.as_deref().unwrap_or(map.robot());
        // A map whose robot does not load has no shapes to draw (its title says so).
        let Ok(arm) = map_model(map, &self.map, self.robot.as_deref(), outputs, &self.chain) else {
            return Ok((!scene.obstacles().is_empty()).then_some(CollisionView {
                geometry: None,
                arm: None,
                scene,
            }));
        };
        let healthy = self.chain.load(robot)?;
        let mut resolver = PackageResolver::new();
        for p in &self.chain.xacro.packages {
            resolver.add_spec(p).map_err(anyhow::Error::msg)?;
        }
        let geometry = load_geometry(robot, &healthy, &resolver)?;
        if geometry.is_none() && scene.obstacles().is_empty() {
            return Ok(None);
        }
        Ok(Some(CollisionView {
            geometry,
            arm: Some(arm),
            scene,
        }))
    }
}

/// `, 2 obstacles, 7 link shapes` for the summary line.
fn collision_note(view: Option<&CollisionView>) -> String {
    let Some(v) = view else {
        return String::new();
    };
    let links = v.geometry.as_ref().map_or(0, |g| g.links().len());
    format!(", {} obstacles, {links} links with shapes", v.scene.obstacles().len())
}

/// `paper-7r, joint 6 locked at 149°` (the failure from the robot when it loads, else
/// from the header).
fn map_title(
    map: &DexterityMap,
    map_path: &Path,
    robot: Option<&str>,
    outputs: &Outputs,
    chain: &super::args::ChainArgs,
) -> String {
    match map_model(map, map_path, robot, outputs, chain) {
        Ok(model) => format!("{}, {}", model.name(), dexspace::fault::describe_locks(&model)),
        Err(_) => map.header().robot.clone(),
    }
}

pub(crate) fn file_label(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads a `follow --out` CSV and computes the arm's frames at each sample on the
/// map's robot; every row's tool position is checked against FK of its joint values.
fn read_trajectory(
    path: &Path,
    map: &DexterityMap,
    map_path: &Path,
    robot: Option<&str>,
    outputs: &Outputs,
    chain: &super::args::ChainArgs,
) -> Result<ArmTrajectory> {
    let arm = map_model(map, map_path, robot, outputs, chain)?;
    let healthy = chain.load(robot.unwrap_or(&map.header().robot))?;
    let samples: Vec<(f64, Vec<f64>)> = super::trajectory_csv::read_rows(path, &arm)?
        .into_iter()
        .map(|row| (row.s, row.q))
        .collect();
    Ok(ArmTrajectory::new(&healthy, &arm, &file_label(path), samples)?)
}
