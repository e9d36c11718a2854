//! Turning raw command-line text into validated library values, in one place.

use anyhow::{Context, Result, anyhow, bail};
use dexspace::attitude::AttitudeSet;
use dexspace::fault::{self, LockedJoint};
use dexspace::grid::VoxelSize;
use dexspace::io::policy::Outputs;
use dexspace::model::{JointKind, Model, xacro};
use dexspace::request;
use std::num::NonZeroUsize;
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
    #[command(flatten)]
    pub(crate) chain: ChainArgs,
}

/// How a robot file's chain is read: its links (URDF, xacro) and the xacro expansion.
/// Every command that takes `--robot` flattens this, so none misses `--tip-link`.
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct ChainArgs {
    /// URDF and xacro only: the chain's base link (default: the root link).
    #[arg(long)]
    pub(crate) base_link: Option<String>,
    /// URDF and xacro only: the chain's tip link (default: the leaf with the most free
    /// joints, its `tool0` frame, or the hand where fingers branch; `robot` says which).
    #[arg(long)]
    pub(crate) tip_link: Option<String>,
    #[command(flatten)]
    pub(crate) xacro: XacroArgs,
}

impl ChainArgs {
    /// Whether any option was given.
    pub(crate) fn given(&self) -> bool {
        self.base_link.is_some() || self.tip_link.is_some() || self.xacro.given()
    }

    /// Loads `robot` (a built-in name or a file) as [`Model::load`] does, with these
    /// links and xacro options; refuses options that do not apply to its kind.
    pub(crate) fn load(&self, robot: &str) -> Result<Model> {
        let is_urdf = robot.to_ascii_lowercase().ends_with(".urdf");
        let is_xacro = xacro::is_xacro(robot);
        if (self.base_link.is_some() || self.tip_link.is_some()) && !is_urdf && !is_xacro {
            bail!("--base-link/--tip-link apply only to .urdf and .xacro robots, not `{robot}`");
        }
        if !is_urdf {
            return self
                .xacro
                .load(robot, self.base_link.as_deref(), self.tip_link.as_deref());
        }
        // --package names mesh folders of a URDF too (its collision geometry).
        if !self.xacro.args.is_empty() {
            bail!("--xacro-arg applies only to .xacro robots, not `{robot}`");
        }
        Ok(dexspace::model::urdf::load_urdf(
            std::path::Path::new(robot),
            self.base_link.as_deref(),
            self.tip_link.as_deref(),
        )?)
    }
}

/// What a `.xacro` robot file is expanded with (every command that loads a robot).
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct XacroArgs {
    /// .xacro robots only: a substitution argument `NAME=VALUE` for `$(arg NAME)`,
    /// overriding the file's `<xacro:arg default=…>`. Repeatable.
    #[arg(long = "xacro-arg", value_name = "NAME=VALUE")]
    pub(crate) args: Vec<String>,
    /// .xacro and .urdf robots: the folder of ROS package NAME for `$(find NAME)` and
    /// `package://NAME/` (collision meshes too) [default: searched in the folders above
    /// the file: one whose package.xml names NAME or named NAME, or a subfolder NAME].
    /// Repeatable.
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

    /// Loads `robot` as [`Model::load`] does; a `.xacro` file with these options and links.
    fn load(&self, robot: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<Model> {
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
        self.chain.load(&self.robot)
    }

    /// Protects the robot file `--robot` names (none for a built-in robot) from
    /// this command's outputs.
    pub(crate) fn protect(&self, outputs: &Outputs) {
        if let Some(file) = Model::file_of(&self.robot) {
            outputs.protect(file);
        }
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
            let joint = model.resolve_joint(j).with_context(|| format!("--lock `{s}`"))?;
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
    request::voxel_text(text).map_err(|e| e.cli_line())
}

/// clap's value parser for `--max-memory`: a size such as `512M` or `2G`.
pub(crate) fn parse_max_memory(text: &str) -> std::result::Result<dexspace::memory::MemoryLimit, String> {
    request::max_memory(text).map_err(|e| e.cli_line())
}

/// The estimate line a map build prints before its progress bars.
pub(crate) fn estimate_line(estimate: &dexspace::dexterity::MapEstimate, budget: &dexspace::memory::Budget) -> String {
    format!("estimate: {}, limit {budget}", estimate.summary())
}

/// clap's value parser for `--samples`: at least one Monte Carlo sample.
pub(crate) fn parse_samples(text: &str) -> std::result::Result<NonZeroUsize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("--samples {text}: not a whole number"))?;
    request::samples(n).map_err(|e| e.cli_line())
}

/// clap's value parser for `--attitudes`: the set built and checked once.
pub(crate) fn parse_attitudes(text: &str) -> std::result::Result<AttitudeSet, String> {
    request::attitudes(text).map_err(|e| e.cli_line())
}

/// clap's value parser for the hidden `--step DEG` (`--attitudes euler:DEG`).
pub(crate) fn parse_step(text: &str) -> std::result::Result<AttitudeSet, String> {
    let step: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("--step {text}: not a number of degrees"))?;
    request::euler_step(step).map_err(|e| e.cli_line())
}

/// A library request error as the CLI's one line (`--samples 0: …`).
pub(crate) fn request_error(e: request::RequestError) -> anyhow::Error {
    anyhow!(e.cli_line())
}

/// Splits a list given as `a,b,c` (commas and/or spaces).
pub(crate) fn split_list(text: &str) -> Vec<&str> {
    request::split_list(text)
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
            .with_context(|| format!("--q `{text}`"))?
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
    model.check_configuration(&q, 1e-9).context("--q")?;
    Ok(q)
}

/// Parses `N` finite numbers separated by commas/spaces; `what` names the option.
pub(crate) fn parse_numbers<const N: usize>(text: &str, what: &str) -> Result<[f64; N]> {
    request::numbers::<N>(text).map_err(|why| anyhow!("{what} `{text}`: {why}"))
}

/// clap's value parser of a finite value `> 0` of the flag `field` (its library
/// name, e.g. `max_joint_speed`), in `unit`.
pub(crate) fn positive(
    field: &'static str,
    unit: &'static str,
) -> impl Fn(&str) -> std::result::Result<f64, String> + Clone {
    move |text| {
        let value: f64 = text
            .trim()
            .parse()
            .map_err(|_| request::RequestError::new(field, text.trim(), format!("not a number ({unit})")).cli_line())?;
        request::positive(field, value, unit).map_err(|e| e.cli_line())
    }
}

/// An output path checked by the output policy before any expensive work: its
/// folder exists and takes files, and it is not a directory, an input of this
/// command or a file of another kind (see `dexspace::io::policy::Outputs::check_path`).
pub(crate) fn output_path(path: &std::path::Path, what: &str, outputs: &Outputs) -> Result<PathBuf> {
    outputs.check_path(path).with_context(|| what.to_string())?;
    Ok(path.to_path_buf())
}

/// The warning for a task that does not fit `model`'s free joints
/// ([`dexspace::dexterity::task_warning`], tasks spelled as `--attitudes SET`).
pub(crate) fn task_warning(model: &dexspace::model::Model, task: dexspace::attitude::Task) -> Option<String> {
    dexspace::dexterity::task_warning(model, task, |t| format!("--attitudes {}", t.attitudes_hint()))
}

/// clap's parser of an enum a user types by name ([`dexspace::request::Named`]): the
/// library's `FromStr`, its spellings listed in `--help` and in clap's error.
pub(crate) fn named<T: dexspace::request::Named + Send + Sync>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(T::NAMES).map(|text| {
        text.parse::<T>()
            .unwrap_or_else(|e| unreachable!("a listed spelling: {e}"))
    })
}
