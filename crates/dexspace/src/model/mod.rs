//! Robot models: an immutable description of a serial chain.
//!
//! A [`Model`] is built once (from a DH table, a TOML robot file or a URDF
//! chain), validated at construction, and then only read: it is `Sync`, so a
//! parallel sweep shares one model, and every evaluation writes into a
//! per-thread [`crate::kinematics::Data`].
//!
//! Frames: joint `i` sits at `parent_from_joint_i = origin_i · motion_i(q_i)`,
//! where `origin_i` is constant and `motion_i` rotates about (revolute) or
//! translates along (prismatic) the unit `axis_i` of joint `i`'s own frame by
//! `q_i + offset_i`. The world pose of the tool is
//! `world_from_tool = base · Π_i (origin_i · motion_i(q_i)) · tool`.

pub mod builtin;
mod configuration;
pub mod dh;
pub mod file;
pub mod joint_ref;
mod lock;
pub mod urdf;
mod urdf_tree;
pub mod xacro;
pub mod xml_scan;

use crate::math::{Fnv1a, Pose, Real, Rotation3, Translation3, Unit, Vector3};
use std::fmt;
use std::path::Path;

pub use configuration::{ConfigurationError, LOCK_VALUE_TOLERANCE, SourceJoint};
pub use dh::{DhConvention, DhRow};
pub use joint_ref::{JointRef, JointRefError};
pub use lock::{LockError, LockedJoint};

/// Largest length accepted anywhere in a model (m): link lengths and offsets,
/// origins, base and tool translations, prismatic limits. Beyond it a value is a
/// typo or a forged file, and FK would lose all precision.
pub const MAX_LENGTH: Real = 1e6;
/// Largest angle accepted in a model (rad): revolute limits and offsets.
pub const MAX_ANGLE: Real = 1e6;

/// A value for an error message: plain for everyday magnitudes, in exponent
/// form for huge or tiny ones (1e308 would otherwise print 309 digits).
pub fn fmt_value(v: Real) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn fmt_values(v: &[Real]) -> String {
    let parts: Vec<String> = v.iter().map(|x| fmt_value(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// Errors raised while building or loading a model. Messages name the file (or
/// robot), the field and the offending value.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A robot file could not be read (missing, too large, a directory, …).
    #[error(transparent)]
    Input(#[from] crate::io::IoError),
    /// A TOML robot file is not valid TOML or does not match the format.
    #[error("{path}: malformed robot file: {message}")]
    Toml {
        /// The file.
        path: String,
        /// What the parser said (one line).
        message: String,
    },
    /// A URDF file is malformed or its chain is not usable.
    #[error("{path}: {message}")]
    Urdf {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A field has an invalid value.
    #[error("{source_name}: field `{field}`: {message}")]
    Invalid {
        /// The file or robot the field belongs to.
        source_name: String,
        /// The field, e.g. `joint[3].limits`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A xacro file could not be expanded (one line naming its file and line).
    #[error(transparent)]
    Xacro(#[from] xacro::XacroError),
    /// The robot name is neither built in nor a path to a robot file.
    #[error("unknown robot `{0}`: built-in robots are {builtins}; otherwise give a path to a .toml, .urdf or .urdf.xacro file", builtins = builtin::NAMES.join(", "))]
    UnknownRobot(String),
}

/// The kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about the joint axis; the joint value is in radians.
    Revolute,
    /// Translation along the joint axis; the joint value is in metres.
    Prismatic,
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        })
    }
}

/// Joint limits `[lower, upper]` (rad for revolute, m for prismatic joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower bound.
    pub lower: Real,
    /// Upper bound.
    pub upper: Real,
}

impl JointLimits {
    /// `true` if `value` lies within the limits, with an absolute slack `tolerance`.
    pub fn contains(&self, value: Real, tolerance: Real) -> bool {
        value >= self.lower - tolerance && value <= self.upper + tolerance
    }

    /// Clamps `value` into the limits.
    pub fn clamp(&self, value: Real) -> Real {
        value.clamp(self.lower, self.upper)
    }

    /// `upper - lower`.
    pub fn span(&self) -> Real {
        self.upper - self.lower
    }
}

/// One joint of a serial chain.
#[derive(Debug, Clone)]
pub struct Joint {
    /// Joint name (unique within the model).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// `parent_from_joint` at zero motion: the constant transform from the previous
    /// joint's frame (or the base) to this joint's frame.
    pub origin: Pose,
    /// The joint axis in this joint's frame (unit).
    pub axis: Unit<Vector3<Real>>,
    /// Constant added to the joint value before the motion (rad or m).
    pub offset: Real,
    /// Joint limits (rad or m).
    pub limits: JointLimits,
    /// 0-based index of this joint in the robot as first loaded (kept through
    /// locking, so results can be reported in the robot's own numbering).
    pub source_index: usize,
    /// Largest speed the robot file allows (rad/s or m/s; URDF `<limit velocity>`),
    /// `None` when the file gives none. Kinematics never reads it; timing does.
    pub max_velocity: Option<Real>,
    /// Largest acceleration the robot file allows (rad/s² or m/s²; URDF 1.2
    /// `<limit acceleration>`), `None` when the file gives none.
    pub max_acceleration: Option<Real>,
}

impl Joint {
    /// `joint_before_motion_from_joint_after_motion` for joint value `q`.
    #[inline]
    pub fn motion(&self, q: Real) -> Pose {
        let v = q + self.offset;
        match self.kind {
            JointKind::Revolute => {
                Pose::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&self.axis, v))
            }
            JointKind::Prismatic => {
                Pose::from_parts(Translation3::from(self.axis.into_inner() * v), Rotation3::identity())
            }
        }
    }
}

/// Decimals shown by [`JointValue`] (trailing zeros dropped): 1e-4° or 0.1 mm.
const JOINT_VALUE_DECIMALS: usize = 4;
/// Decimals of a revolute value in [`JointValue::table_text`]: 0.01°.
pub const TABLE_DECIMALS_DEGREES: usize = 2;
/// Decimals of a prismatic value in [`JointValue::table_text`]: 1 mm.
pub const TABLE_DECIMALS_METRES: usize = 3;

/// A joint value with its unit, the one way values are shown to people: degrees
/// for revolute joints (`149°`, `-12.5°`), metres for prismatic joints (`0.3 m`).
///
/// `{}` shows at most [`JOINT_VALUE_DECIMALS`] decimals with trailing zeros dropped.
/// A precision (`{:.2}`) shows exactly that many decimals of the number in its unit
/// (`-135.00°`); a width (`{:>12.6}`) right-aligns the number in that many
/// characters before the unit, so a column of values lines up whatever its units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointValue {
    /// The joint kind, which picks the unit.
    pub kind: JointKind,
    /// The value (rad for revolute, m for prismatic joints).
    pub value: Real,
}

impl JointValue {
    /// `value` (rad or m) of a joint of kind `kind`.
    pub fn new(kind: JointKind, value: Real) -> JointValue {
        JointValue { kind, value }
    }

    /// The fixed-decimals form of tables and reports: [`TABLE_DECIMALS_DEGREES`]
    /// decimals in degrees, [`TABLE_DECIMALS_METRES`] in metres (`-135.00°`, `0.250 m`).
    pub fn table_text(&self) -> String {
        match self.kind {
            JointKind::Revolute => format!("{self:.TABLE_DECIMALS_DEGREES$}"),
            JointKind::Prismatic => format!("{self:.TABLE_DECIMALS_METRES$}"),
        }
    }
}

impl fmt::Display for JointValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (number, unit) = match self.kind {
            JointKind::Revolute => (self.value.to_degrees(), "°"),
            JointKind::Prismatic => (self.value, " m"),
        };
        let text = match f.precision() {
            Some(decimals) => format!("{number:.decimals$}"),
            None => {
                let text = format!("{number:.JOINT_VALUE_DECIMALS$}");
                let text = if text.contains('.') {
                    text.trim_end_matches('0').trim_end_matches('.')
                } else {
                    &text
                };
                // `-0` after rounding is shown as `0`.
                if text == "-0" {
                    "0".to_string()
                } else {
                    text.to_string()
                }
            }
        };
        let width = f.width().unwrap_or(0);
        write!(f, "{text:>width$}{unit}")
    }
}

/// How a model was described (for display and provenance only; the solvers
/// never look at it).
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSource {
    /// A DH table in the given convention.
    Dh(DhConvention),
    /// A URDF chain between two links.
    Urdf {
        /// Base link name.
        base_link: String,
        /// Tip link name.
        tip_link: String,
    },
    /// Built in code from explicit joint frames.
    Explicit,
}

impl fmt::Display for ModelSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelSource::Dh(c) => write!(f, "{c} DH"),
            ModelSource::Urdf { base_link, tip_link } => write!(f, "URDF chain {base_link} -> {tip_link}"),
            ModelSource::Explicit => f.write_str("explicit joint frames"),
        }
    }
}

/// A named joint configuration (rad / m), e.g. `initial`.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedConfiguration {
    /// Name, e.g. `initial`.
    pub name: String,
    /// One value per joint of the model (rad or m).
    pub q: Vec<Real>,
}

/// An immutable serial-chain robot model. See the module docs for the frame
/// conventions.
#[derive(Debug, Clone)]
pub struct Model {
    name: String,
    source: ModelSource,
    base: Pose,
    joints: Vec<Joint>,
    tool: Pose,
    configurations: Vec<NamedConfiguration>,
    locks: Vec<LockedJoint>,
    source_dof: usize,
    /// Why a URDF chain ends where it does, when a hand rule chose its tip.
    chain_note: Option<String>,
}

/// Everything needed to build a [`Model`]; validated by [`Model::new`].
#[derive(Debug, Clone)]
pub struct ModelSpec {
    /// Robot name.
    pub name: String,
    /// How it was described.
    pub source: ModelSource,
    /// `world_from_base`.
    pub base: Pose,
    /// The joints, base to tip.
    pub joints: Vec<Joint>,
    /// `last_joint_from_tool`.
    pub tool: Pose,
    /// Named configurations.
    pub configurations: Vec<NamedConfiguration>,
}

fn invalid(source_name: &str, field: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        source_name: source_name.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// "not finite" or "beyond the physical bound …", for a value that failed a check.
fn absurd(v: Real, bound: Real, unit: &str) -> String {
    if v.is_finite() {
        format!("beyond the {} {unit} bound", fmt_value(bound))
    } else {
        "not finite".to_string()
    }
}

/// A constant frame: finite, and its translation within [`MAX_LENGTH`].
fn check_frame(p: &Pose, source_name: &str, field: &str, what: &str) -> Result<(), ModelError> {
    let xyz = p.translation.vector;
    if !p.rotation.matrix().iter().all(|v| v.is_finite()) {
        return Err(invalid(
            source_name,
            field,
            format!("{what}: the rotation is not finite"),
        ));
    }
    if let Some(v) = xyz.iter().find(|v| !v.is_finite() || v.abs() > MAX_LENGTH) {
        return Err(invalid(
            source_name,
            field,
            format!(
                "{what}: translation {} m: {} is {}",
                fmt_values(xyz.as_slice()),
                fmt_value(*v),
                absurd(*v, MAX_LENGTH, "m")
            ),
        ));
    }
    Ok(())
}

/// One joint of a specification, the `index`-th (0-based): a name, a finite frame, a
/// unit axis, an offset and limits within the physical bounds of its kind, positive
/// speed and acceleration limits.
fn check_joint(j: &Joint, index: usize, source_name: &str) -> Result<(), ModelError> {
    let field = |f: &str| format!("joint[{}].{f}", index + 1);
    if j.name.is_empty() {
        return Err(invalid(source_name, field("name"), "empty name"));
    }
    check_frame(&j.origin, source_name, &field("origin"), &format!("joint `{}`", j.name))?;
    if !j.axis.iter().all(|v| v.is_finite()) || (j.axis.norm() - 1.0).abs() > 1e-9 {
        return Err(invalid(
            source_name,
            field("axis"),
            format!(
                "joint `{}` axis {} is not a finite unit vector",
                j.name,
                fmt_values(j.axis.as_slice())
            ),
        ));
    }
    let (bound, unit) = match j.kind {
        JointKind::Revolute => (MAX_ANGLE, "rad"),
        JointKind::Prismatic => (MAX_LENGTH, "m"),
    };
    if !j.offset.is_finite() || j.offset.abs() > bound {
        return Err(invalid(
            source_name,
            field("offset"),
            format!(
                "joint `{}`: offset {} {unit} is {}",
                j.name,
                fmt_value(j.offset),
                absurd(j.offset, bound, unit)
            ),
        ));
    }
    let JointLimits { lower, upper } = j.limits;
    if let Some(v) = [lower, upper].into_iter().find(|v| !v.is_finite() || v.abs() > bound) {
        return Err(invalid(
            source_name,
            field("limits"),
            format!(
                "limits {} {unit} of joint `{}`: {} is {}",
                fmt_values(&[lower, upper]),
                j.name,
                fmt_value(v),
                absurd(v, bound, unit)
            ),
        ));
    }
    for (what, v) in [
        ("max_velocity", j.max_velocity),
        ("max_acceleration", j.max_acceleration),
    ] {
        if let Some(v) = v
            && !(v > 0.0 && v.is_finite())
        {
            return Err(invalid(
                source_name,
                field(what),
                format!("joint `{}`: {what} {} must be finite and > 0", j.name, fmt_value(v)),
            ));
        }
    }
    if lower > upper {
        return Err(invalid(
            source_name,
            field("limits"),
            format!(
                "min {} > max {} for joint `{}`",
                fmt_value(lower),
                fmt_value(upper),
                j.name
            ),
        ));
    }
    Ok(())
}

/// The named configurations: `n` finite values each.
fn check_configurations(configurations: &[NamedConfiguration], n: usize, source_name: &str) -> Result<(), ModelError> {
    for c in configurations {
        if c.q.len() != n {
            return Err(invalid(
                source_name,
                format!("configurations.{}", c.name),
                format!("has {} values, the robot has {n} joints", c.q.len()),
            ));
        }
        if let Some(v) = c.q.iter().find(|v| !v.is_finite()) {
            return Err(invalid(
                source_name,
                format!("configurations.{}", c.name),
                format!("value {} is not finite", fmt_value(*v)),
            ));
        }
    }
    Ok(())
}

impl Model {
    /// Validates a specification and builds the model. `source_name` names the file
    /// or robot in error messages.
    pub fn new(spec: ModelSpec, source_name: &str) -> Result<Model, ModelError> {
        if spec.joints.is_empty() {
            return Err(invalid(source_name, "joint", "the robot has no joints"));
        }
        check_frame(&spec.base, source_name, "base", "the base frame")?;
        check_frame(&spec.tool, source_name, "tool", "the tool frame")?;
        for (i, j) in spec.joints.iter().enumerate() {
            if spec.joints[..i].iter().any(|k| k.name == j.name) {
                return Err(invalid(
                    source_name,
                    format!("joint[{}].name", i + 1),
                    format!("duplicate joint name `{}`", j.name),
                ));
            }
            check_joint(j, i, source_name)?;
        }
        let n = spec.joints.len();
        check_configurations(&spec.configurations, n, source_name)?;
        Ok(Model {
            name: spec.name,
            source: spec.source,
            base: spec.base,
            source_dof: n,
            joints: spec.joints,
            tool: spec.tool,
            configurations: spec.configurations,
            locks: Vec::new(),
            chain_note: None,
        })
    }

    /// The same arm with other joint limits (one per free joint, model order), each
    /// within the joint's own limits: the artificial ranges of the failure-tolerant
    /// space (`tolerant`). The fingerprint changes with the limits.
    pub fn with_limits(&self, limits: &[JointLimits]) -> Result<Model, ModelError> {
        if limits.len() != self.dof() {
            return Err(invalid(
                &self.name,
                "limits",
                format!("{} ranges for {} free joints", limits.len(), self.dof()),
            ));
        }
        let mut joints = self.joints.clone();
        for (j, l) in joints.iter_mut().zip(limits) {
            let inside = l.lower.is_finite() && l.upper.is_finite() && l.lower <= l.upper;
            if !inside || l.lower < j.limits.lower || l.upper > j.limits.upper {
                return Err(invalid(
                    &self.name,
                    format!("joint `{}`.limits", j.name),
                    format!(
                        "[{}, {}] is not a range within [{}, {}]",
                        fmt_value(l.lower),
                        fmt_value(l.upper),
                        fmt_value(j.limits.lower),
                        fmt_value(j.limits.upper)
                    ),
                ));
            }
            j.limits = *l;
        }
        Ok(self.derived(joints, self.tool, self.configurations.clone(), self.locks.clone()))
    }

    /// Used by [`crate::fault::lock`]: a model derived from `self` with new joints.
    pub(crate) fn derived(
        &self,
        joints: Vec<Joint>,
        tool: Pose,
        configurations: Vec<NamedConfiguration>,
        locks: Vec<LockedJoint>,
    ) -> Model {
        Model {
            name: self.name.clone(),
            source: self.source.clone(),
            base: self.base,
            joints,
            tool,
            configurations,
            locks,
            source_dof: self.source_dof,
            chain_note: self.chain_note.clone(),
        }
    }

    /// The model with the note of how its URDF chain's tip was chosen.
    pub(crate) fn with_chain_note(mut self, note: Option<String>) -> Model {
        self.chain_note = note;
        self
    }

    /// Loads a robot: a built-in name (see [`builtin::NAMES`]) or a path to a
    /// `.toml` robot file, a `.urdf` file or a `.xacro` file (expanded with its
    /// default arguments, packages searched above it; default base and tip links).
    pub fn load(robot: &str) -> Result<Model, ModelError> {
        if let Some(m) = builtin::get(robot) {
            return m;
        }
        let path = Path::new(robot);
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
        {
            Some(ext) if ext == "toml" => file::load_toml(path),
            // A URDF is XML; `.xml` is read the same way.
            Some(ext) if ext == "urdf" || ext == "xml" => urdf::load_urdf(path, None, None),
            Some(ext) if ext == "xacro" => xacro::load_xacro(path, &xacro::XacroOptions::default(), None, None),
            _ if path.exists() => Err(ModelError::Urdf {
                path: robot.to_string(),
                message: "unknown robot file type: expected a .toml, .urdf or .xacro extension".into(),
            }),
            _ => Err(ModelError::UnknownRobot(robot.to_string())),
        }
    }

    /// The file [`Model::load`] reads for `robot`: `None` for a built-in name. A
    /// caller that writes outputs protects it ([`crate::io::policy::Outputs::protect`]).
    pub fn file_of(robot: &str) -> Option<&Path> {
        (!builtin::NAMES.contains(&robot)).then(|| Path::new(robot))
    }

    /// Why a URDF chain ends where it does when a hand rule of [`urdf`] chose its tip
    /// (e.g. `chain ends at panda_hand: 2 finger branches (panda_finger_joint2 mimics
    /// panda_finger_joint1)`); `None` otherwise. Display only: not in the fingerprint.
    pub fn chain_note(&self) -> Option<&str> {
        self.chain_note.as_deref()
    }

    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// How the robot was described.
    pub fn source(&self) -> &ModelSource {
        &self.source
    }
    /// Number of (free) joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Number of joints of the robot as first loaded, before any lock.
    pub fn source_dof(&self) -> usize {
        self.source_dof
    }
    /// The free joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// `world_from_base`.
    pub fn base(&self) -> &Pose {
        &self.base
    }
    /// `last_joint_from_tool`.
    pub fn tool(&self) -> &Pose {
        &self.tool
    }
    /// Named configurations (rad / m).
    pub fn configurations(&self) -> &[NamedConfiguration] {
        &self.configurations
    }
    /// The named configuration `name`, if any.
    pub fn configuration(&self, name: &str) -> Option<&[Real]> {
        self.configurations
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.q.as_slice())
    }
    /// The locks that produced this model (empty for a healthy robot).
    pub fn locks(&self) -> &[LockedJoint] {
        &self.locks
    }

    /// Checks a joint vector: right length, finite, within limits (slack `tolerance`,
    /// rad or m).
    pub fn check_configuration(&self, q: &[Real], tolerance: Real) -> Result<(), ConfigurationError> {
        if q.len() != self.dof() {
            return Err(ConfigurationError::Length {
                expected: self.dof(),
                got: q.len(),
            });
        }
        for (j, v) in self.joints.iter().zip(q) {
            if !v.is_finite() {
                return Err(ConfigurationError::NotFinite {
                    joint: j.name.clone(),
                    value: *v,
                });
            }
            if !j.limits.contains(*v, tolerance) {
                return Err(ConfigurationError::OutsideLimits {
                    joint: j.name.clone(),
                    value: JointValue::new(j.kind, *v),
                    lower: JointValue::new(j.kind, j.limits.lower),
                    upper: JointValue::new(j.kind, j.limits.upper),
                });
            }
        }
        Ok(())
    }

    /// A stable 64-bit fingerprint of the kinematics (joint frames, axes, offsets,
    /// limits, base, tool, names). Two models with the same fingerprint compute
    /// the same FK. Used by map headers.
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv1a::new();
        let pose = |h: &mut Fnv1a, p: &Pose| {
            for v in p.rotation.matrix().iter().chain(p.translation.vector.iter()) {
                h.f64(*v);
            }
        };
        pose(&mut h, &self.base);
        for j in &self.joints {
            h.bytes(j.name.as_bytes());
            h.bytes(&[matches!(j.kind, JointKind::Prismatic) as u8]);
            pose(&mut h, &j.origin);
            for v in j.axis.iter() {
                h.f64(*v);
            }
            h.f64(j.offset);
            h.f64(j.limits.lower);
            h.f64(j.limits.upper);
        }
        pose(&mut h, &self.tool);
        h.finish()
    }
}

/// Formats a joint value for people: [`JointValue`]'s display.
pub fn fmt_joint_value(kind: JointKind, v: Real) -> String {
    JointValue::new(kind, v).to_string()
}
