//! Turning raw command-line text into validated library values, in one place.

use anyhow::{Context, Result, anyhow, bail};
use dexspace::fault::{self, LockedJoint};
use dexspace::grid::VoxelSize;
use dexspace::model::{JointKind, Model, xacro};
use std::path::PathBuf;

/// Robot selection shared by every command that loads a robot.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct RobotArgs {
    /// A built-in robot (paper-7r, ur5, panda) or a path to a .toml, .urdf or .xacro file.
    #[arg(long, short = 'r', default_value = "paper-7r")]
    pub(crate) robot: String,
    /// Lock a joint: `J=VALUE`, J a 1-based joint index (`6` or `#6`) or a joint name
    /// (`j6` or `name:j6`; a number that is also another joint's name must be written
    /// `#K` or `name:K`), VALUE in degrees (suffix `rad` for radians; metres for
    /// prismatic joints). Repeatable.
    #[arg(long = "lock", value_name = "J=ANGLE")]
    pub(crate) locks: Vec<String>,
    /// URDF and xacro only: the chain's base link (default: the root link).
    #[arg(long)]
    pub(crate) base_link: Option<String>,
    /// URDF and xacro only: the chain's tip link (default: the unique leaf link).
    #[arg(long)]
    pub(crate) tip_link: Option<String>,
    #[command(flatten)]
    pub(crate) xacro: XacroArgs,
}

/// What a `.xacro` robot file is expanded with (every command that loads a robot).
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct XacroArgs {
    /// .xacro robots only: a substitution argument `NAME=VALUE` for `$(arg NAME)`,
    /// overriding the file's `<xacro:arg default=…>`. Repeatable.
    #[arg(long = "xacro-arg", value_name = "NAME=VALUE")]
    pub(crate) args: Vec<String>,
    /// .xacro robots only: the folder of ROS package NAME for `$(find NAME)` and
    /// `package://NAME/` [default: searched in the folders above the file: one whose
    /// package.xml names NAME or named NAME, or a subfolder NAME]. Repeatable.
    #[arg(long = "package", value_name = "NAME=DIR")]
    pub(crate) packages: Vec<String>,
}

impl XacroArgs {
    /// Whether any option was given.
    pub(crate) fn given(&self) -> bool {
        !self.args.is_empty() || !self.packages.is_empty()
    }

    /// The expander's options.
    pub(crate) fn options(&self) -> Result<xacro::XacroOptions> {
        let mut opts = xacro::XacroOptions::default();
        for a in &self.args {
            let (name, value) =
                xacro::parse_assignment(a).ok_or_else(|| anyhow!("--xacro-arg `{a}`: expected NAME=VALUE"))?;
            opts.args.insert(name, value);
        }
        for p in &self.packages {
            let (name, dir) =
                xacro::parse_assignment(p).ok_or_else(|| anyhow!("--package `{p}`: expected NAME=DIR"))?;
            opts.packages.insert(name, PathBuf::from(dir));
        }
        Ok(opts)
    }

    /// Loads `robot` as [`Model::load`] does; a `.xacro` file with these options.
    pub(crate) fn load(&self, robot: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<Model> {
        if !xacro::is_xacro(robot) {
            if self.given() {
                bail!("--xacro-arg/--package apply only to .xacro robots, not `{robot}`");
            }
            return Ok(Model::load(robot)?);
        }
        Ok(xacro::load_xacro(
            std::path::Path::new(robot),
            &self.options()?,
            base_link,
            tip_link,
        )?)
    }
}

impl RobotArgs {
    /// The robot as loaded, before locks.
    pub(crate) fn load_healthy(&self) -> Result<Model> {
        let is_urdf = self.robot.to_ascii_lowercase().ends_with(".urdf");
        let is_xacro = xacro::is_xacro(&self.robot);
        if (self.base_link.is_some() || self.tip_link.is_some()) && !is_urdf && !is_xacro {
            bail!(
                "--base-link/--tip-link apply only to .urdf and .xacro robots, not `{}`",
                self.robot
            );
        }
        let model = if is_urdf {
            if self.xacro.given() {
                bail!(
                    "--xacro-arg/--package apply only to .xacro robots, not `{}`",
                    self.robot
                );
            }
            dexspace::model::urdf::load_urdf(
                std::path::Path::new(&self.robot),
                self.base_link.as_deref(),
                self.tip_link.as_deref(),
            )?
        } else {
            self.xacro
                .load(&self.robot, self.base_link.as_deref(), self.tip_link.as_deref())?
        };
        Ok(model)
    }

    /// The robot with its `--lock`s applied.
    pub(crate) fn load(&self) -> Result<Model> {
        let model = self.load_healthy()?;
        let locks = parse_locks(&model, &self.locks)?;
        if locks.is_empty() {
            return Ok(model);
        }
        fault::lock(&model, &locks).with_context(|| format!("--lock {}", self.locks.join(" --lock ")))
    }
}

/// Parses `J=VALUE` lock specifications against `model`.
pub(crate) fn parse_locks(model: &Model, specs: &[String]) -> Result<Vec<LockedJoint>> {
    specs
        .iter()
        .map(|s| {
            let (j, v) = s
                .split_once('=')
                .ok_or_else(|| anyhow!("--lock `{s}`: expected J=ANGLE, e.g. --lock 6=149"))?;
            let joint = model.resolve_joint(j).map_err(|e| anyhow!("--lock `{s}`: {e}"))?;
            let joint = &model.joints()[joint];
            let value = parse_joint_value(v, joint.kind).with_context(|| format!("--lock `{s}`"))?;
            LockedJoint::new(model, joint.source_index, value).with_context(|| format!("--lock `{s}`"))
        })
        .collect()
}

/// Parses one joint value: degrees by default for revolute joints (`rad` or `deg`
/// suffix allowed), metres for prismatic joints (`m` suffix allowed).
pub(crate) fn parse_joint_value(text: &str, kind: JointKind) -> Result<f64> {
    let t = text.trim();
    let (number, scale) = match kind {
        JointKind::Revolute => {
            if let Some(n) = t.strip_suffix("rad") {
                (n, 1.0)
            } else if let Some(n) = t.strip_suffix("deg").or_else(|| t.strip_suffix('°')) {
                (n, std::f64::consts::PI / 180.0)
            } else {
                (t, std::f64::consts::PI / 180.0)
            }
        }
        JointKind::Prismatic => (t.strip_suffix('m').unwrap_or(t), 1.0),
    };
    let v: f64 = number
        .trim()
        .parse()
        .map_err(|_| anyhow!("value `{t}` is not a number"))?;
    if !v.is_finite() {
        bail!("value `{t}` is not finite");
    }
    Ok(v * scale)
}

/// clap's value parser for `--voxel`: a [`VoxelSize`], checked here once.
pub(crate) fn parse_voxel(text: &str) -> std::result::Result<VoxelSize, String> {
    text.parse::<VoxelSize>()
        .map_err(|_| format!("--voxel {}: must be a finite length > 0 (m)", text.trim()))
}

/// Splits a list given as `a,b,c` (commas and/or spaces).
pub(crate) fn split_list(text: &str) -> Vec<&str> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Parses a joint vector for `model`: one value per free joint, one per joint of the
/// robot file (a locked model: each locked entry must be its lock value), or a named
/// configuration such as `initial`.
pub(crate) fn parse_configuration(model: &Model, text: &str) -> Result<Vec<f64>> {
    if let Some(q) = model.configuration(text.trim()) {
        return Ok(q.to_vec());
    }
    let items = split_list(text);
    let locked = !model.locks().is_empty();
    let q = if items.len() == model.dof() {
        items
            .iter()
            .zip(model.joints())
            .map(|(s, j)| parse_joint_value(s, j.kind).with_context(|| format!("--q joint `{}`", j.name)))
            .collect::<Result<Vec<f64>>>()?
    } else if locked && items.len() == model.source_dof() {
        let full = items
            .iter()
            .zip(model.source_joints())
            .map(|(s, j)| parse_joint_value(s, j.kind).with_context(|| format!("--q joint `{}`", j.name)))
            .collect::<Result<Vec<f64>>>()?;
        model
            .free_configuration(&full, dexspace::model::LOCK_VALUE_TOLERANCE)
            .map_err(|e| anyhow!("--q `{text}`: {e}"))?
    } else {
        let names: Vec<&str> = model.configurations().iter().map(|c| c.name.as_str()).collect();
        bail!(
            "--q `{text}`: expected {} joint values for `{}`{}, got {}{}",
            model.dof(),
            model.name(),
            if locked {
                format!(
                    " (its free joints) or {} (every joint, locked ones at their lock values)",
                    model.source_dof()
                )
            } else {
                String::new()
            },
            items.len(),
            if names.is_empty() {
                String::new()
            } else {
                format!(" (or a configuration name: {})", names.join(", "))
            }
        );
    };
    model.check_configuration(&q, 1e-9).map_err(|e| anyhow!("--q: {e}"))?;
    Ok(q)
}

/// Parses `N` finite numbers separated by commas/spaces; `what` names the option.
pub(crate) fn parse_numbers<const N: usize>(text: &str, what: &str) -> Result<[f64; N]> {
    let items = split_list(text);
    if items.len() != N {
        bail!("{what} `{text}`: expected {N} numbers, got {}", items.len());
    }
    let mut out = [0.0; N];
    for (o, s) in out.iter_mut().zip(&items) {
        let v: f64 = s
            .parse()
            .map_err(|_| anyhow!("{what} `{text}`: `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("{what} `{text}`: `{s}` is not finite");
        }
        *o = v;
    }
    Ok(out)
}

/// An output path checked by the output policy before any expensive work: its
/// folder exists and takes files, and it is not a directory, an input of this
/// command or a file of another kind (see `dexspace::io::policy::check_path`).
pub(crate) fn output_path(path: &std::path::Path, what: &str) -> Result<PathBuf> {
    dexspace::io::policy::check_path(path).with_context(|| what.to_string())?;
    Ok(path.to_path_buf())
}

/// The warning for a task that does not fit `model`'s free joints
/// ([`dexspace::dexterity::task_warning`], tasks spelled as `--task NAME`).
pub(crate) fn task_warning(model: &dexspace::model::Model, task: dexspace::attitude::Task) -> Option<String> {
    dexspace::dexterity::task_warning(model, task, |t| format!("--task {}", t.name()))
}
