//! The expander's core: the scope stack (properties and macros), the evaluation
//! of texts (`${…}`, `$(…)`), the walk over elements in document order, and the
//! work bounds. The directives are in `directives.rs`, includes and
//! substitutions in `include.rs`.

use super::error::{Context, XacroError, XacroErrorKind};
use super::eval::Names;
use super::ops::EvalError;
use super::text::{Param, Segment, segments};
use super::tree::{Element, Node, Src};
use super::value::{Value, eval_literal};
use super::{Limits, XacroOptions};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::rc::Rc;

pub(crate) type Res<T> = Result<T, XacroError>;

/// A property: text still to evaluate (lazy, as xacro), a value, or a block.
#[derive(Debug, Clone)]
pub(crate) enum Prop {
    Lazy(String),
    Value(Value),
    Block(Rc<Element>),
}

/// A macro: its parameters and the `xacro:macro` element whose children are the body.
#[derive(Debug)]
pub(crate) struct Macro {
    pub params: Vec<Param>,
    pub body: Rc<Element>,
}

/// One scope: the document's (frame 0) or a macro call's. Names resolve from
/// the innermost frame outwards, so a macro sees its caller's properties (xacro's
/// dynamic scoping).
#[derive(Debug, Default)]
pub(crate) struct Frame {
    pub props: HashMap<String, Prop>,
    pub macros: HashMap<String, Rc<Macro>>,
}

/// A file read for the expansion.
#[derive(Debug)]
pub(crate) struct SourceFile {
    /// As shown in messages.
    pub shown: String,
    /// As opened.
    pub path: PathBuf,
    /// Resolved (include cycles compare these).
    pub canonical: PathBuf,
}

/// Work done so far, against [`Limits`].
#[derive(Debug, Default)]
pub(crate) struct Work {
    pub steps: u64,
    pub elements: u64,
    pub bytes: u64,
    pub input_bytes: u64,
    pub includes: u64,
}

pub(crate) struct Expander<'o> {
    pub opts: &'o XacroOptions,
    pub limits: Limits,
    pub files: Vec<SourceFile>,
    /// Files being expanded, outermost first (indices into `files`).
    pub include_stack: Vec<u32>,
    pub frames: Vec<Frame>,
    /// Substitution arguments: the caller's, then `xacro:arg` defaults.
    pub args: BTreeMap<String, String>,
    /// Package folders found by `$(find)`: name → (folder as substituted, canonical folder).
    pub packages: BTreeMap<String, (String, PathBuf)>,
    /// Macro calls being expanded: the macro's name and the call's place.
    pub macro_stack: Vec<(String, Src)>,
    /// Properties being evaluated (cycle detection): frame and name.
    pub resolving: Vec<(usize, String)>,
    /// The node being expanded, for error locations.
    pub cur: Src,
    /// Nesting of the output tree.
    pub depth: usize,
    pub work: Work,
    /// Parsed files by canonical path (a file included again is not re-read).
    pub parsed: HashMap<PathBuf, (u32, Rc<Element>)>,
}

impl<'o> Expander<'o> {
    pub fn new(opts: &'o XacroOptions, limits: Limits) -> Expander<'o> {
        Expander {
            opts,
            limits,
            files: Vec::new(),
            include_stack: Vec::new(),
            frames: vec![Frame::default()],
            args: opts.args.clone(),
            packages: BTreeMap::new(),
            macro_stack: Vec::new(),
            resolving: Vec::new(),
            cur: Src { file: 0, line: 0 },
            depth: 0,
            work: Work::default(),
            parsed: HashMap::new(),
        }
    }

    /// An error at the current node.
    pub fn error(&self, kind: XacroErrorKind) -> XacroError {
        self.error_at(self.cur, kind)
    }

    pub fn error_at(&self, at: Src, kind: XacroErrorKind) -> XacroError {
        let context = self.macro_stack.last().map(|(name, call)| {
            let file = self.files.get(call.file as usize).map_or("?", |f| f.shown.as_str());
            (name.clone(), file.to_string(), call.line)
        });
        XacroError {
            file: self
                .files
                .get(at.file as usize)
                .map_or_else(|| "?".into(), |f| f.shown.clone()),
            line: at.line,
            kind: Box::new(kind),
            context: Context(context.map(Box::new)),
        }
    }

    /// The innermost frame.
    pub fn top(&self) -> usize {
        self.frames.len() - 1
    }

    /// One unit of work (a node visited, a macro expanded).
    pub fn step(&mut self) -> Res<()> {
        self.work.steps += 1;
        if self.work.steps > self.limits.steps {
            return Err(self.error(XacroErrorKind::limit(
                "the expansion's work",
                format!("{} steps", self.limits.steps),
                ": macros that expand without end?",
            )));
        }
        Ok(())
    }

    /// Counts `n` bytes of produced text against the size bound.
    pub fn spend_bytes(&mut self, n: usize) -> Res<()> {
        self.work.bytes += n as u64;
        if self.work.bytes > self.limits.bytes {
            return Err(self.error(XacroErrorKind::limit(
                "the expanded text",
                crate::io::input::fmt_bytes(self.limits.bytes),
                "",
            )));
        }
        Ok(())
    }

    // ------------------------------------------------------------------ text

    /// xacro's `eval_text`: a text with one `${…}` or `$(…)` and nothing else
    /// gives that value (typed); otherwise the pieces joined as text.
    pub fn eval_text(&mut self, text: &str, frame: usize) -> Res<Value> {
        if !text.contains('$') {
            return Ok(Value::Str(text.to_string()));
        }
        let segs = segments(text).map_err(|rest| {
            self.error(XacroErrorKind::Substitution {
                text: rest.to_string(),
                message: "is not closed (write `$${` or `$$(` for a literal)".into(),
            })
        })?;
        let mut values = Vec::with_capacity(segs.len());
        for seg in &segs {
            values.push(match seg {
                Segment::Text(t) => Value::Str(t.to_string()),
                Segment::Expr(e) => self.eval_expr(e, frame)?,
                Segment::Ext(x) => Value::Str(self.substitute(x, frame)?),
            });
        }
        if values.len() == 1 {
            return Ok(values.pop().unwrap_or(Value::None));
        }
        let joined: String = values.iter().map(Value::to_text).collect();
        self.spend_bytes(joined.len())?;
        Ok(Value::Str(joined))
    }

    /// `eval_text` as text (`str()` of the value).
    pub fn eval_string(&mut self, text: &str) -> Res<String> {
        let top = self.top();
        Ok(self.eval_text(text, top)?.to_text())
    }

    /// Evaluates the inside of `${…}` in `frame`'s scope.
    fn eval_expr(&mut self, src: &str, frame: usize) -> Res<Value> {
        // `$(…)` inside `${…}` is substituted first, as in xacro.
        let text = self.eval_text(src, frame)?.to_text();
        let expr = super::expr::parse(&text).map_err(|message| {
            self.error(XacroErrorKind::Expression {
                expr: src.trim().to_string(),
                message,
            })
        })?;
        let mut names = ScopeNames { exp: self, frame };
        let result = super::eval::eval(&expr, &mut names);
        result.map_err(|e| self.eval_error(e, src))
    }

    pub fn eval_error(&self, e: EvalError, src: &str) -> XacroError {
        let expr = src.trim().to_string();
        match e {
            EvalError::Unknown(name) => self.error(XacroErrorKind::UnknownProperty { name, expr }),
            EvalError::Message(message) => self.error(XacroErrorKind::Expression { expr, message }),
            EvalError::Nested(inner) => *inner,
        }
    }

    /// The value of property `name` seen from `frame`, evaluating a lazy one (and
    /// keeping the result, as xacro does). `None` if no frame has it.
    pub fn lookup(&mut self, name: &str, frame: usize) -> Res<Option<Value>> {
        let Some(at) = (0..=frame).rev().find(|&f| self.frames[f].props.contains_key(name)) else {
            return Ok(None);
        };
        match self.frames[at].props.get(name).cloned() {
            Some(Prop::Value(v)) => Ok(Some(v)),
            Some(Prop::Block(_)) => Err(self.error(XacroErrorKind::Expression {
                expr: name.to_string(),
                message: "is a block property; insert it with <xacro:insert_block>".into(),
            })),
            Some(Prop::Lazy(text)) => self.resolve_lazy(at, name, &text).map(Some),
            None => Ok(None),
        }
    }

    fn resolve_lazy(&mut self, at: usize, name: &str, text: &str) -> Res<Value> {
        if self.resolving.iter().any(|(f, n)| *f == at && n == name) {
            let chain: Vec<&str> = self
                .resolving
                .iter()
                .map(|(_, n)| n.as_str())
                .chain(std::iter::once(name))
                .collect();
            return Err(self.error(XacroErrorKind::CircularProperty(chain.join(" -> "))));
        }
        if self.resolving.len() >= self.limits.property_depth {
            return Err(self.error(XacroErrorKind::limit(
                format!("evaluating property `{name}` (properties that use properties)"),
                format!("{} levels", self.limits.property_depth),
                "",
            )));
        }
        self.resolving.push((at, name.to_string()));
        let result = self.eval_text(text, at);
        self.resolving.pop();
        let value = eval_literal(result?);
        self.frames[at]
            .props
            .insert(name.to_string(), Prop::Value(value.clone()));
        Ok(value)
    }

    /// The block stored as `key` (`*name` or `**name`), innermost first.
    pub fn block(&self, key: &str) -> Option<Rc<Element>> {
        self.frames.iter().rev().find_map(|f| match f.props.get(key) {
            Some(Prop::Block(b)) => Some(b.clone()),
            _ => None,
        })
    }

    pub fn find_macro(&self, name: &str) -> Option<Rc<Macro>> {
        self.frames.iter().rev().find_map(|f| f.macros.get(name).cloned())
    }

    // ------------------------------------------------------------------ walk

    /// Expands `children` into `out`, in document order.
    pub fn eval_children(&mut self, children: &[Node], out: &mut Element) -> Res<()> {
        let mut eval_comments = false;
        for node in children {
            self.step()?;
            match node {
                Node::Element(e) => {
                    eval_comments = false;
                    self.cur = e.src;
                    self.eval_node(e, out)?;
                }
                Node::Text(t, src) => {
                    self.cur = *src;
                    let text = self.eval_string(t)?;
                    if !text.trim().is_empty() {
                        eval_comments = false;
                    }
                    self.spend_bytes(text.len())?;
                    out.children.push(Node::Text(text.into(), *src));
                }
                Node::Comment(c) if c.contains("xacro:eval-comments") => {
                    eval_comments = !c.contains("xacro:eval-comments:off");
                }
                Node::Comment(c) if eval_comments => {
                    let text = self.eval_string(c)?;
                    out.children.push(Node::Comment(text.into()));
                }
                other => out.children.push(other.clone()),
            }
        }
        Ok(())
    }

    fn eval_node(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let Some(directive) = e.xacro_name() else {
            let el = self.expand_element(e)?;
            out.children.push(Node::Element(Rc::new(el)));
            return Ok(());
        };
        match directive {
            "insert_block" => self.insert_block(e, out),
            "include" => self.include(e, out),
            "property" => self.property(e, out),
            "macro" => self.define_macro(e, out),
            "arg" => self.declare_arg(e, out),
            "element" => self.dynamic_element(e, out),
            "attribute" => self.dynamic_attribute(e, out),
            "if" | "unless" => self.conditional(e, out),
            "call" => self.dynamic_call(e, out),
            name => self.macro_call(name, e, out),
        }
    }

    /// A plain element: its attributes evaluated (xacro ones dropped), then its children.
    pub fn expand_element(&mut self, e: &Element) -> Res<Element> {
        let mut el = Element {
            name: e.name.clone(),
            attrs: Vec::with_capacity(e.attrs.len()),
            children: Vec::new(),
            src: e.src,
            prolog: Vec::new(),
        };
        self.eval_attributes(e, &mut el)?;
        self.depth += 1;
        self.work.elements += 1;
        if self.depth > self.limits.xml_depth || self.work.elements > self.limits.elements {
            let (what, limit) = if self.depth > self.limits.xml_depth {
                (
                    "the expanded elements' nesting",
                    format!("{} levels", self.limits.xml_depth),
                )
            } else {
                ("the number of expanded elements", self.limits.elements.to_string())
            };
            return Err(self.error(XacroErrorKind::limit(what, limit, "")));
        }
        let result = self.eval_children(&e.children, &mut el);
        self.depth -= 1;
        result?;
        Ok(el)
    }

    pub fn eval_attributes(&mut self, from: &Element, into: &mut Element) -> Res<()> {
        self.cur = from.src;
        for (k, v) in &from.attrs {
            if k.starts_with("xacro:") || k == "xmlns:xacro" {
                continue;
            }
            let value = self.eval_string(v)?;
            self.spend_bytes(k.len() + value.len())?;
            into.attrs.push((k.clone(), value));
        }
        Ok(())
    }

    /// xacro drops the comments right before a directive (its documentation);
    /// a blank line keeps them.
    pub fn drop_previous_comments(out: &mut Element) {
        let mut i = out.children.len();
        loop {
            if i > 0
                && matches!(&out.children[i - 1], Node::Text(t, _) if t.trim().is_empty() && t.matches('\n').count() <= 1)
            {
                i -= 1;
            }
            if i > 0 && matches!(out.children[i - 1], Node::Comment(_)) {
                out.children.remove(i - 1);
                i -= 1;
            } else {
                return;
            }
        }
    }

    /// After a directive: a blank text that stops a later directive from
    /// dropping comments before this one (xacro does the same).
    pub fn barrier(&self, out: &mut Element) {
        out.children.push(Node::Text("\n\n".into(), self.cur));
    }
}

/// Names as a `${…}` expression sees them: properties from `frame` outwards.
struct ScopeNames<'a, 'o> {
    exp: &'a mut Expander<'o>,
    frame: usize,
}

impl Names for ScopeNames<'_, '_> {
    fn lookup(&mut self, name: &str) -> Result<Option<Value>, EvalError> {
        self.exp
            .lookup(name, self.frame)
            .map_err(|e| EvalError::Nested(Box::new(e)))
    }

    fn arg(&mut self, name: &str) -> Result<Value, EvalError> {
        match self.exp.args.get(name) {
            Some(v) => Ok(Value::Str(v.clone())),
            None => Err(EvalError::Nested(Box::new(
                self.exp.error(XacroErrorKind::UnknownArg(name.to_string())),
            ))),
        }
    }
}
