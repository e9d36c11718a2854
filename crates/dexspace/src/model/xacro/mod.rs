//! A xacro expander without ROS: `.urdf.xacro` robot descriptions as vendors ship
//! them (KUKA, ABB, Franka, Trossen, …) turned into plain URDF text.
//!
//! It follows ROS 2 xacro's in-order processing:
//!
//! - **Properties**: `<xacro:property name value|default|remove scope lazy_eval>`,
//!   block properties (no `value`: the children), lazy evaluation with cycle
//!   detection, `${name}` anywhere in attributes and text, `$${` and `$$(` for a
//!   literal `${` / `$(`.
//! - **Expressions** in `${…}`: Python's syntax and semantics for numbers, strings,
//!   lists, comparisons, `and`/`or`/`not`, `a if c else b`; `pi`, the `math`
//!   functions (`radians`, `sin`, `atan2`, …, also as `math.NAME`), and the builtins
//!   xacro exposes (`float`, `int`, `str`, `min`, `max`, `round`, `len`, `abs`, …).
//! - **Macros**: `<xacro:macro name params="a b:=1 c:=^|2 *block **blocks">`,
//!   called as `<xacro:NAME …>` or `<xacro:call macro=…>`, with xacro's dynamic
//!   scoping, defaults, `^` forwarding and `<xacro:insert_block>`.
//! - **Files**: `<xacro:include filename>` relative to the including file, with
//!   `$(find PKG)` or `package://PKG/`; `<xacro:if|unless value>`;
//!   `<xacro:arg name default>` with `$(arg NAME)` overridden by the caller's
//!   arguments; `$(dirname)`, `$(env)`, `$(optenv)`, `$(eval)`, `$(cwd)`;
//!   `<xacro:element>` and `<xacro:attribute>`; any prefix bound to the xacro
//!   namespace.
//!
//! Not supported (each an error naming it): `xacro.load_yaml`, namespaced
//! includes (`ns=`), glob includes, string `%`-formatting.
//!
//! **Bounded input.** Every file is read through the input policy
//! ([`crate::io::input`], [`InputKind::Xacro`]: 8 MiB each; an include must be a
//! regular file, never a FIFO or device); a path inside a package found by
//! `$(find)` or named by `package://` must stay inside that package's folder.
//! [`Limits`] bounds include and macro nesting, property evaluation, the
//! expanded size and the total work, so no input loops or explodes.
//!
//! **Errors** are one line, `FILE:LINE: what`, naming the construct ([`XacroError`]).

mod builtins;
mod directives;
mod error;
mod eval;
mod expand;
mod expr;
mod include;
mod ops;
mod text;
mod tree;
mod value;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_errors;

pub use error::{Context, XacroError, XacroErrorKind};

use crate::io::input::{self, InputKind};
use crate::model::{Model, ModelError};
use expand::{Expander, Res};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tree::Src;

/// Deepest include nesting.
pub const MAX_INCLUDE_DEPTH: usize = 32;
/// Deepest macro-call nesting (recursive macros that build chains go a few levels).
pub const MAX_MACRO_DEPTH: usize = 100;
/// Deepest chain of lazily evaluated properties that use each other.
pub const MAX_PROPERTY_DEPTH: usize = 100;
/// Most elements the expansion may create (real descriptions: a few thousand).
pub const MAX_ELEMENTS: u64 = 500_000;
/// Most bytes of text the expansion may produce (attributes, text, joined values):
/// the URDF input limit, which the result must fit anyway.
pub const MAX_BYTES: u64 = InputKind::Urdf.limit();
/// Most units of work (nodes visited, macros expanded): a bound on time for
/// inputs that expand without producing output.
pub const MAX_STEPS: u64 = 5_000_000;
/// Most distinct files one expansion reads.
pub const MAX_FILES: u64 = 1024;
/// Most bytes of xacro files one expansion reads, all files together.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// The bounds of one expansion ([`Limits::default`]: the `MAX_*` constants).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Include nesting.
    pub include_depth: usize,
    /// Macro-call nesting.
    pub macro_depth: usize,
    /// Lazily evaluated properties nested in each other.
    pub property_depth: usize,
    /// Element nesting of every file and of the output.
    pub xml_depth: usize,
    /// Elements created.
    pub elements: u64,
    /// Bytes of text produced.
    pub bytes: u64,
    /// Nodes visited and macros expanded.
    pub steps: u64,
    /// Distinct files read.
    pub files: u64,
    /// Bytes of files read.
    pub input_bytes: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            include_depth: MAX_INCLUDE_DEPTH,
            macro_depth: MAX_MACRO_DEPTH,
            property_depth: MAX_PROPERTY_DEPTH,
            xml_depth: crate::model::xml_scan::MAX_XML_DEPTH,
            elements: MAX_ELEMENTS,
            bytes: MAX_BYTES,
            steps: MAX_STEPS,
            files: MAX_FILES,
            input_bytes: MAX_INPUT_BYTES,
        }
    }
}

/// What the caller gives an expansion.
#[derive(Debug, Clone)]
pub struct XacroOptions {
    /// Substitution arguments (`$(arg NAME)`), overriding `<xacro:arg default>`.
    pub args: BTreeMap<String, String>,
    /// Package folders for `$(find NAME)` and `package://NAME/`.
    pub packages: BTreeMap<String, PathBuf>,
    /// Whether a package not in `packages` is searched in the folders above the
    /// file: a folder whose `package.xml` names it or that is named after it, or a
    /// subfolder named after it.
    pub search_packages: bool,
    /// The bounds.
    pub limits: Limits,
}

impl Default for XacroOptions {
    fn default() -> XacroOptions {
        XacroOptions {
            args: BTreeMap::new(),
            packages: BTreeMap::new(),
            search_packages: true,
            limits: Limits::default(),
        }
    }
}

/// The result of an expansion.
#[derive(Debug, Clone)]
pub struct Expansion {
    /// The URDF document.
    pub urdf: String,
    /// Every file read (the top file first).
    pub inputs: Vec<PathBuf>,
}

/// `true` for a path xacro expands: it ends in `.xacro` (any case).
pub fn is_xacro(path: &str) -> bool {
    path.to_ascii_lowercase().ends_with(".xacro")
}

/// Expands a xacro file into URDF text. The file is read by the input policy
/// (it may be a FIFO, bounded as any input); the files it includes must be regular files.
pub fn expand_file(path: &Path, opts: &XacroOptions) -> Result<Expansion, XacroError> {
    let shown = path.display().to_string();
    let text = input::read_to_string(path, InputKind::Xacro).map_err(|e| XacroError {
        file: shown.clone(),
        line: 0,
        kind: Box::new(XacroErrorKind::Input(e.to_string())),
        context: Context::default(),
    })?;
    expand_text(&text, path, opts)
}

/// Expands xacro `text` as if read from `path` (includes and `$(find)` resolve
/// from its folder; nothing is read at `path` itself).
pub fn expand_text(text: &str, path: &Path, opts: &XacroOptions) -> Result<Expansion, XacroError> {
    let mut exp = Expander::new(opts, opts.limits);
    let urdf = run(&mut exp, text, path)?;
    Ok(Expansion {
        urdf,
        inputs: exp.files.iter().map(|f| f.path.clone()).collect(),
    })
}

fn run(exp: &mut Expander<'_>, text: &str, path: &Path) -> Res<String> {
    let shown = path.display().to_string();
    let (idx, root) = exp.parse_file(path, shown, text)?;
    exp.include_stack.push(idx);
    exp.cur = root.src;
    let mut doc = tree::Element {
        name: root.name.clone(),
        attrs: Vec::new(),
        children: Vec::new(),
        src: root.src,
        prolog: root.prolog.clone(),
    };
    exp.eval_attributes(&root, &mut doc)?;
    exp.eval_children(&root.children, &mut doc)?;
    let name = path
        .file_name()
        .map_or_else(|| "-".into(), |n| n.to_string_lossy().into_owned());
    let urdf = tree::write_document(&doc, &format!("expanded by dexspace from xacro file {name}"));
    if urdf.len() as u64 > InputKind::Urdf.limit() {
        return Err(exp.error_at(
            Src { file: idx, line: 1 },
            XacroErrorKind::limit("the expanded URDF", input::fmt_bytes(InputKind::Urdf.limit()), ""),
        ));
    }
    Ok(urdf)
}

/// Loads the serial chain of a xacro robot description: expanded by
/// [`expand_file`], then read as URDF ([`crate::model::urdf::parse_urdf`], the
/// same chain rules). The caller protects the files read from its outputs
/// ([`crate::io::policy::Outputs::protect`]; [`expand_file`] lists them).
pub fn load_xacro(
    path: &Path,
    opts: &XacroOptions,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Model, ModelError> {
    let expansion = expand_file(path, opts)?;
    crate::model::urdf::parse_urdf(&expansion.urdf, &path.display().to_string(), base_link, tip_link)
}

/// Parses `NAME=VALUE` (an argument or a package folder), for command lines and bindings.
pub fn parse_assignment(text: &str) -> Option<(String, String)> {
    let (name, value) = text.split_once('=')?;
    let name = name.trim();
    (!name.is_empty()).then(|| (name.to_string(), value.to_string()))
}
