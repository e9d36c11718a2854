//! The xacro directives other than includes: `property`, `macro` and macro
//! calls (`xacro:NAME`, `xacro:call`), `insert_block`, `if`/`unless`, `arg`,
//! `element` and `attribute`, each as xacro (ROS 2, in-order) processes them.

use super::error::XacroErrorKind;
use super::expand::{Expander, Frame, Macro, Prop, Res};
use super::text::parse_params;
use super::tree::{Element, Node};
use super::value::{Value, boolean_value, eval_literal};
use std::collections::HashMap;
use std::rc::Rc;

/// Python keywords: not usable as property names.
const KEYWORDS: [&str; 35] = [
    "False", "None", "True", "and", "as", "assert", "async", "await", "break", "class", "continue", "def", "del",
    "elif", "else", "except", "finally", "for", "from", "global", "if", "import", "in", "is", "lambda", "nonlocal",
    "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
];

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && chars.all(|c| c.is_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&name)
}

/// An XML name as xacro checks it for `xacro:element` / `xacro:attribute`.
fn is_xml_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_alphabetic() || c == '_' || c == ':')
        && chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | '.' | ':' | '-'))
}

impl Expander<'_> {
    fn directive_error(&self, tag: &str, message: impl Into<String>) -> super::XacroError {
        self.error(XacroErrorKind::Directive {
            tag: tag.to_string(),
            message: message.into(),
        })
    }

    fn required<'e>(&self, e: &'e Element, tag: &str, attr: &str) -> Res<&'e str> {
        e.attr(attr)
            .ok_or_else(|| self.directive_error(tag, format!("the `{attr}` attribute is missing")))
    }

    fn boolean(&mut self, tag: &str, attr: &str, text: &str) -> Res<bool> {
        let v = self.eval_text(text, self.top())?;
        boolean_value(&v).ok_or_else(|| {
            self.directive_error(
                tag,
                format!("{attr}=\"{text}\" evaluated to {}, which is not a boolean", v.repr()),
            )
        })
    }

    /// `<xacro:property name= value=|default=|remove= scope= lazy_eval=>`, or a
    /// block property (no value: its children).
    pub fn property(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        Self::drop_previous_comments(out);
        let raw_name = self.required(e, "property", "name")?;
        let name = self.eval_string(raw_name)?;
        if !is_identifier(&name) || name.starts_with("__") {
            return Err(self.directive_error(
                "property",
                format!("name `{name}` is not a valid Python identifier (or starts with `__`)"),
            ));
        }
        let (value, default) = (e.attr("value"), e.attr("default"));
        let remove = self.boolean("property", "remove", e.attr("remove").unwrap_or("false"))?;
        if usize::from(value.is_some()) + usize::from(default.is_some()) + usize::from(remove) > 1 {
            return Err(self.directive_error(
                "property",
                format!("`{name}`: value, default and remove exclude each other"),
            ));
        }
        let top = self.top();
        let defined = (0..=top).any(|f| self.frames[f].props.contains_key(&name));
        if remove {
            for f in &mut self.frames {
                f.props.remove(&name);
            }
            self.barrier(out);
            return Ok(());
        }
        let value = match (value, default) {
            (_, Some(_)) if defined => {
                self.barrier(out);
                return Ok(());
            }
            (v, d) => v.or(d),
        };
        let mut lazy = self.boolean("property", "lazy_eval", e.attr("lazy_eval").unwrap_or("true"))?;
        let target = match e.attr("scope") {
            Some("global") => {
                lazy = false;
                0
            }
            Some("parent") if top > 0 => {
                lazy = false;
                top - 1
            }
            // xacro warns and stores nothing at the document scope.
            Some("parent") => {
                self.barrier(out);
                return Ok(());
            }
            _ => top,
        };
        let prop = match value {
            None => {
                self.frames[target]
                    .props
                    .insert(format!("**{name}"), Prop::Block(e.clone()));
                self.barrier(out);
                return Ok(());
            }
            Some(text) if !lazy => Prop::Value(eval_literal(self.eval_text(text, top)?)),
            Some(text) => match eval_literal(Value::Str(text.to_string())) {
                Value::Str(s) => Prop::Lazy(s),
                other => Prop::Value(other),
            },
        };
        self.frames[target].props.insert(name, prop);
        self.barrier(out);
        Ok(())
    }

    /// `<xacro:macro name= params=>`: stored in the current scope.
    pub fn define_macro(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        Self::drop_previous_comments(out);
        let name = self.required(e, "macro", "name")?;
        let name = name.strip_prefix("xacro:").unwrap_or(name);
        if name == "call" || name.contains('.') || name.is_empty() {
            return Err(self.directive_error("macro", format!("`{name}` cannot be a macro name")));
        }
        let params = parse_params(e.attr("params").unwrap_or(""));
        let top = self.top();
        self.frames[top].macros.insert(
            name.to_string(),
            Rc::new(Macro {
                params,
                body: e.clone(),
            }),
        );
        self.barrier(out);
        Ok(())
    }

    /// `<xacro:call macro="NAME" …>`: a macro call whose name is evaluated.
    pub fn dynamic_call(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let raw = self.required(e, "call", "macro")?;
        let name = self.eval_string(raw)?;
        let mut call = (**e).clone();
        call.attrs.retain(|(k, _)| k != "macro");
        call.name = format!("xacro:{name}");
        self.macro_call(&name, &Rc::new(call), out)
    }

    /// `<xacro:NAME a="…">blocks</xacro:NAME>`: binds the parameters in the
    /// caller's scope (attributes, then block elements, then defaults) and expands
    /// the body in a new scope.
    pub fn macro_call(&mut self, name: &str, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let m = self
            .find_macro(name)
            .ok_or_else(|| self.error(XacroErrorKind::UnknownMacro(name.to_string())))?;
        if self.macro_stack.len() >= self.limits.macro_depth {
            return Err(self.error(XacroErrorKind::limit(
                format!("macro calls nested in `xacro:{name}`"),
                format!("{} levels", self.limits.macro_depth),
                ": a macro that calls itself without end?",
            )));
        }
        let props = self.bind_params(name, &m, e)?;
        self.step()?;
        Self::drop_previous_comments(out);
        self.macro_stack.push((name.to_string(), e.src));
        self.frames.push(Frame {
            props,
            macros: HashMap::new(),
        });
        let result = self.eval_children(&m.body.children, out);
        self.frames.pop();
        self.macro_stack.pop();
        result?;
        self.cur = e.src;
        self.import_namespaces(&m.body, out);
        self.barrier(out);
        Ok(())
    }

    /// The parameters of a call of `m`, evaluated in the caller's scope: the
    /// attributes, the block elements in order, then defaults and `^` forwards.
    fn bind_params(&mut self, name: &str, m: &Macro, e: &Rc<Element>) -> Res<HashMap<String, Prop>> {
        let bad = |exp: &Self, message: String| {
            exp.error(XacroErrorKind::MacroCall {
                name: name.to_string(),
                message,
            })
        };
        let caller = self.top();
        let mut props = HashMap::new();
        let mut remaining: Vec<&super::text::Param> = m.params.iter().collect();
        for (k, v) in &e.attrs {
            let Some(pos) = remaining.iter().position(|p| p.name == *k) else {
                let names: Vec<&str> = m.params.iter().map(|p| p.name.as_str()).collect();
                return Err(bad(
                    self,
                    format!("unknown parameter `{k}` (parameters: {})", names.join(" ")),
                ));
            };
            remaining.remove(pos);
            let value = eval_literal(self.eval_text(v, caller)?);
            props.insert(k.clone(), Prop::Value(value));
        }
        // Block arguments: the call's child elements, expanded in the caller's scope.
        let mut holder = Element {
            name: e.name.clone(),
            attrs: Vec::new(),
            children: Vec::new(),
            src: e.src,
            prolog: Vec::new(),
        };
        self.eval_children(&e.children, &mut holder)?;
        self.cur = e.src;
        let mut blocks = holder.child_elements().cloned().collect::<Vec<_>>().into_iter();
        for p in remaining.iter().filter(|p| p.name.starts_with('*')) {
            let block = blocks
                .next()
                .ok_or_else(|| bad(self, format!("no element left for block parameter `{}`", p.name)))?;
            props.insert(p.name.clone(), Prop::Block(block));
        }
        if let Some(extra) = blocks.next() {
            return Err(bad(self, format!("unused block <{}>", extra.name)));
        }
        let mut missing = Vec::new();
        for p in remaining.iter().filter(|p| !p.name.starts_with('*')) {
            let forwarded = if p.forward { self.lookup(&p.name, caller)? } else { None };
            let value = match (forwarded, &p.default) {
                (Some(v), _) => v,
                (None, Some(d)) => eval_literal(self.eval_text(d, caller)?),
                (None, None) if p.forward => {
                    return Err(bad(
                        self,
                        format!("no property `{}` to forward (`^`) and no default", p.name),
                    ));
                }
                (None, None) => {
                    missing.push(p.name.as_str());
                    continue;
                }
            };
            props.insert(p.name.clone(), Prop::Value(value));
        }
        if !missing.is_empty() {
            return Err(bad(self, format!("missing parameter(s): {}", missing.join(", "))));
        }
        Ok(props)
    }

    /// Copies `xmlns:*` declarations of `from` onto `out` (as xacro lifts them).
    pub fn import_namespaces(&self, from: &Element, out: &mut Element) {
        for (k, v) in &from.attrs {
            if k.starts_with("xmlns:") && k != "xmlns:xacro" && out.attr(k).is_none() {
                out.attrs.push((k.clone(), v.clone()));
            }
        }
    }

    /// `<xacro:insert_block name=>`: a `**name` block's children or a `*name` block.
    pub fn insert_block(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let name = self.required(e, "insert_block", "name")?.to_string();
        if let Some(block) = self.block(&format!("**{name}")) {
            return self.eval_children(&block.children, out);
        }
        if let Some(block) = self.block(&format!("*{name}")) {
            return self.expand_single(&block, out);
        }
        Err(self.directive_error(
            "insert_block",
            format!("no block `{name}` (a block property or a `*{name}` parameter)"),
        ))
    }

    /// Expands one element (directive or not) into `out`.
    fn expand_single(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let children = [Node::Element(e.clone())];
        self.eval_children(&children, out)
    }

    /// `<xacro:if value=>` / `<xacro:unless value=>`.
    pub fn conditional(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        Self::drop_previous_comments(out);
        let tag = if e.name == "xacro:if" { "if" } else { "unless" };
        let cond = self.required(e, tag, "value")?;
        let keep = self.boolean(tag, "value", cond)? == (tag == "if");
        if keep {
            self.eval_children(&e.children, out)?;
        }
        self.barrier(out);
        Ok(())
    }

    /// `<xacro:arg name= default=>`: the default unless the caller gave the argument.
    pub fn declare_arg(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let name = self.required(e, "arg", "name")?;
        let default = self.required(e, "arg", "default")?;
        let name = self.eval_string(name)?;
        if !self.args.contains_key(&name) {
            let value = self.eval_string(default)?;
            self.args.insert(name, value);
        }
        Self::drop_previous_comments(out);
        self.barrier(out);
        Ok(())
    }

    /// `<xacro:element xacro:name= …>`: an element whose name is evaluated.
    pub fn dynamic_element(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let raw = self.required(e, "element", "xacro:name")?;
        let name = self.eval_string(raw)?;
        if !is_xml_name(&name) {
            return Err(self.directive_error("element", format!("`{name}` is not a valid element name")));
        }
        let mut el = (**e).clone();
        el.attrs.retain(|(k, _)| k != "xacro:name");
        el.name = name;
        self.expand_single(&Rc::new(el), out)
    }

    /// `<xacro:attribute name= value=>`: sets an attribute of the enclosing element.
    pub fn dynamic_attribute(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let name = self.required(e, "attribute", "name")?;
        let value = self.required(e, "attribute", "value")?;
        let (name, value) = (self.eval_string(name)?, self.eval_string(value)?);
        if !is_xml_name(&name) {
            return Err(self.directive_error("attribute", format!("`{name}` is not a valid attribute name")));
        }
        match out.attrs.iter_mut().find(|(k, _)| *k == name) {
            Some((_, v)) => *v = value,
            None => out.attrs.push((name, value)),
        }
        Ok(())
    }
}
