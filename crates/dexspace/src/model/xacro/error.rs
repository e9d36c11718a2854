//! The expander's errors: one line each, `FILE:LINE: what`, naming the construct.

use std::fmt;

/// An error of the xacro expander: where it happened and what it is. Displays as
/// one line, `arm.urdf.xacro:12: unknown macro `xacro:wheel``, followed by the
/// macro call it happened in, if any (line breaks of quoted input become spaces).
#[derive(Debug)]
pub struct XacroError {
    /// The file, as given or as resolved from the including file.
    pub file: String,
    /// The 1-based line of the element or text being expanded.
    pub line: u32,
    /// What went wrong (boxed: errors travel through every `Result` of the expander).
    pub kind: Box<XacroErrorKind>,
    /// `` (in `xacro:NAME` called at FILE:LINE)`` when inside a macro, else empty.
    pub context: Context,
}

impl fmt::Display for XacroError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = format!("{}:{}: {}{}", self.file, self.line, self.kind, self.context);
        f.write_str(&text.replace(['\n', '\r', '\t'], " "))
    }
}

// The message already holds the kind's text: no source, so no line repeats it.
impl std::error::Error for XacroError {}

/// The innermost macro call an error happened in (empty outside macros).
#[derive(Debug, Default, Clone)]
pub struct Context(pub Option<Box<(String, String, u32)>>);

impl fmt::Display for Context {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0.as_deref() {
            Some((name, file, line)) => write!(f, " (in macro `xacro:{name}` called at {file}:{line})"),
            None => Ok(()),
        }
    }
}

/// What went wrong, with the construct it concerns.
#[derive(Debug, thiserror::Error)]
pub enum XacroErrorKind {
    /// The XML itself is malformed.
    #[error("malformed XML: {0}")]
    Xml(String),
    /// A file could not be read (missing, too large, not UTF-8, …).
    #[error("{0}")]
    Input(String),
    /// `xacro:NAME` is neither a xacro directive nor a macro defined so far.
    #[error("unknown macro `xacro:{0}` (no xacro directive or macro of that name is defined at this point)")]
    UnknownMacro(String),
    /// A directive this expander does not implement.
    #[error("`xacro:{tag}`: {what} is not supported")]
    Unsupported {
        /// The directive.
        tag: String,
        /// The unsupported part.
        what: String,
    },
    /// A directive lacks a required attribute or has a bad one.
    #[error("`xacro:{tag}`: {message}")]
    Directive {
        /// The directive.
        tag: String,
        /// What is wrong.
        message: String,
    },
    /// A macro call does not fit the macro's parameters.
    #[error("macro call `xacro:{name}`: {message}")]
    MacroCall {
        /// The macro.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// `${name}` names no property.
    #[error("unknown property `{name}` in `{expr}`")]
    UnknownProperty {
        /// The name.
        name: String,
        /// The expression it appears in.
        expr: String,
    },
    /// Properties that refer to each other in a circle.
    #[error("circular property definition: {0}")]
    CircularProperty(String),
    /// An expression that cannot be parsed or evaluated.
    #[error("expression `{expr}`: {message}")]
    Expression {
        /// The expression (without `${}`).
        expr: String,
        /// What is wrong.
        message: String,
    },
    /// `$(foo …)` with an unknown command.
    #[error("unknown substitution `$({0})` (known: arg, find, dirname, env, optenv, eval, cwd)")]
    UnknownSubstitution(String),
    /// A substitution with bad arguments, or a `$(…)` / `${…}` that does not close.
    #[error("substitution `{text}`: {message}")]
    Substitution {
        /// The substitution text.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// `$(arg NAME)` of an argument nobody declared or gave.
    #[error(
        "unknown argument `$(arg {0})`: declare it with <xacro:arg name=\"{0}\" default=\"…\"/> or pass it (--xacro-arg {0}=VALUE)"
    )]
    UnknownArg(String),
    /// `$(find NAME)` of a package that cannot be found.
    #[error("package `{name}` not found for `$(find {name})`: pass --package {name}=DIR{searched}")]
    MissingPackage {
        /// The package.
        name: String,
        /// `` (searched the folders above FILE)`` or empty.
        searched: String,
    },
    /// An include that leaves its package folder, or names a non-regular file.
    #[error("`{path}`: {message}")]
    Path {
        /// The path as written (after substitution).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A file that includes itself, directly or through others.
    #[error("include cycle: {0}")]
    IncludeCycle(String),
    /// A bound of the input policy for xacro (depth, size, work) was reached.
    #[error("{what} exceeds the limit of {limit}{why}")]
    Limit {
        /// What grew too large.
        what: String,
        /// The limit, with its unit.
        limit: String,
        /// Why the limit is there (e.g. `: a macro that calls itself forever?`), or empty.
        why: String,
    },
}

impl XacroErrorKind {
    /// A [`XacroErrorKind::Limit`].
    pub(crate) fn limit(what: impl Into<String>, limit: impl fmt::Display, why: &str) -> XacroErrorKind {
        XacroErrorKind::Limit {
            what: what.into(),
            limit: limit.to_string(),
            why: why.to_string(),
        }
    }
}
