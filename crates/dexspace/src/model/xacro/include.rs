//! Files and packages: `xacro:include` (relative to the including file, or
//! `$(find PKG)/…` / `package://PKG/…`), every file read through the input policy
//! (regular files only for includes), `$(find PKG)` resolved by the caller's
//! package folders or by searching the folders above the file, and the other
//! `$(…)` substitutions (`arg`, `dirname`, `env`, `optenv`, `eval`, `cwd`).

use super::error::XacroErrorKind;
use super::eval::Names;
use super::expand::{Expander, Res, SourceFile};
use super::ops::EvalError;
use super::tree::{Element, Src};
use super::value::{Value, convert_auto};
use crate::io::input::{self, InputKind};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Largest `package.xml` read while searching for a package (bytes).
const PACKAGE_XML_LIMIT: u64 = 1 << 20;

impl Expander<'_> {
    /// The file being expanded (the innermost include), for relative paths.
    fn current_path(&self) -> &Path {
        let idx = self.include_stack.last().copied().unwrap_or(0);
        &self.files[idx as usize].path
    }

    /// `<xacro:include filename= optional=>`: the included file's content goes
    /// where the include was, expanded in the current scope.
    pub fn include(&mut self, e: &Rc<Element>, out: &mut Element) -> Res<()> {
        let unsupported = |exp: &Self, what: &str| {
            exp.error(XacroErrorKind::Unsupported {
                tag: "include".into(),
                what: what.into(),
            })
        };
        let Some(raw) = e.attr("filename") else {
            return Err(self.error(XacroErrorKind::Directive {
                tag: "include".into(),
                message: "the `filename` attribute is missing".into(),
            }));
        };
        if e.attr("ns").is_some() {
            return Err(unsupported(self, "the `ns` attribute (namespaced includes)"));
        }
        let optional = match e.attr("optional") {
            Some(text) => super::value::boolean_value(&self.eval_text(text, self.top())?).unwrap_or(false),
            None => false,
        };
        let spec = self.eval_string(raw)?;
        if spec.contains(['*', '?', '[']) {
            return Err(unsupported(self, &format!("the glob pattern in `{spec}`")));
        }
        Self::drop_previous_comments(out);
        let path = self.resolve_include(&spec)?;
        if let Some((idx, root)) = self.load_include(&path, &spec, optional)? {
            self.expand_included(idx, &root, out)?;
            self.cur = e.src;
        }
        self.barrier(out);
        Ok(())
    }

    fn expand_included(&mut self, idx: u32, root: &Rc<Element>, out: &mut Element) -> Res<()> {
        let canonical = &self.files[idx as usize].canonical;
        if let Some(at) = self
            .include_stack
            .iter()
            .position(|&f| self.files[f as usize].canonical == *canonical)
        {
            let chain: Vec<&str> = self.include_stack[at..]
                .iter()
                .chain(std::iter::once(&idx))
                .map(|&f| self.files[f as usize].shown.as_str())
                .collect();
            return Err(self.error(XacroErrorKind::IncludeCycle(chain.join(" -> "))));
        }
        if self.include_stack.len() >= self.limits.include_depth {
            return Err(self.error(XacroErrorKind::limit(
                "nested includes",
                format!("{} levels", self.limits.include_depth),
                "",
            )));
        }
        self.include_stack.push(idx);
        // The included root's own attributes are evaluated (as xacro does) and dropped.
        let mut scratch = Element {
            name: root.name.clone(),
            attrs: Vec::new(),
            children: Vec::new(),
            src: root.src,
            prolog: Vec::new(),
        };
        let result = self
            .eval_attributes(root, &mut scratch)
            .and_then(|()| self.eval_children(&root.children, out));
        self.include_stack.pop();
        result?;
        self.import_namespaces(root, out);
        Ok(())
    }

    /// The path an include names: `package://PKG/…`, absolute, or relative to the
    /// including file. A path inside a package found by `$(find)` must stay inside it.
    fn resolve_include(&mut self, spec: &str) -> Res<PathBuf> {
        if let Some(rest) = spec.strip_prefix("package://") {
            let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
            let (shown, canonical) = self.find_package(pkg)?;
            let path = Path::new(&shown).join(rel);
            self.check_inside(&path, pkg, &canonical, spec)?;
            return Ok(path);
        }
        let p = Path::new(spec);
        let path = if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.current_path().parent().unwrap_or(Path::new(".")).join(p)
        };
        let inside: Vec<(String, PathBuf)> = self
            .packages
            .iter()
            .filter(|(_, (shown, _))| Path::new(spec).starts_with(shown))
            .map(|(name, (_, canonical))| (name.clone(), canonical.clone()))
            .collect();
        for (name, canonical) in inside {
            self.check_inside(&path, &name, &canonical, spec)?;
        }
        Ok(path)
    }

    fn check_inside(&self, path: &Path, pkg: &str, root: &Path, spec: &str) -> Res<()> {
        // A missing file is reported when it is opened.
        let Ok(real) = std::fs::canonicalize(path) else {
            return Ok(());
        };
        if real.starts_with(root) {
            return Ok(());
        }
        Err(self.error(XacroErrorKind::Path {
            path: spec.to_string(),
            message: format!("leaves the folder of package `{pkg}` ({})", root.display()),
        }))
    }

    /// Reads and parses an included file (regular files only); `None` for a
    /// missing optional one. A file already parsed is not read again.
    fn load_include(&mut self, path: &Path, spec: &str, optional: bool) -> Res<Option<(u32, Rc<Element>)>> {
        let meta = match std::fs::metadata(path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && optional => return Ok(None),
            Err(e) => {
                return Err(self.error(XacroErrorKind::Path {
                    path: spec.to_string(),
                    message: format!("cannot include {}: {e}", path.display()),
                }));
            }
        };
        if !meta.is_file() {
            return Err(self.error(XacroErrorKind::Path {
                path: spec.to_string(),
                message: format!(
                    "{} is not a regular file; includes read regular files only",
                    path.display()
                ),
            }));
        }
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some((idx, root)) = self.parsed.get(&canonical) {
            return Ok(Some((*idx, root.clone())));
        }
        self.work.includes += 1;
        if self.work.includes > self.limits.files {
            return Err(self.error(XacroErrorKind::limit(
                "the number of included files",
                self.limits.files,
                "",
            )));
        }
        let text = input::read_to_string(path, InputKind::Xacro)
            .map_err(|e| self.error(XacroErrorKind::Input(format!("cannot include `{spec}`: {e}"))))?;
        let (idx, root) = self.parse_file(path, path.display().to_string(), &text)?;
        Ok(Some((idx, root)))
    }

    /// Registers a file's text and parses it (nesting bounded first).
    pub fn parse_file(&mut self, path: &Path, shown: String, text: &str) -> Res<(u32, Rc<Element>)> {
        self.work.input_bytes += text.len() as u64;
        if self.work.input_bytes > self.limits.input_bytes {
            return Err(self.error(XacroErrorKind::limit(
                "the xacro files read",
                input::fmt_bytes(self.limits.input_bytes),
                "",
            )));
        }
        let idx = self.files.len() as u32;
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.files.push(SourceFile {
            shown,
            path: path.to_path_buf(),
            canonical: canonical.clone(),
        });
        let at = |line: u32| Src { file: idx, line };
        if let Err(m) = crate::model::xml_scan::check_depth(text, self.limits.xml_depth) {
            return Err(self.error_at(at(1), XacroErrorKind::Xml(m)));
        }
        let root =
            super::tree::parse(text, idx).map_err(|(line, m)| self.error_at(at(line), XacroErrorKind::Xml(m)))?;
        let root = Rc::new(root);
        self.parsed.insert(canonical, (idx, root.clone()));
        Ok((idx, root))
    }

    // ------------------------------------------------------------ packages

    /// The folder of package `name`: as the caller gave it (`--package NAME=DIR`),
    /// else searched above the current and the top file (see the module docs).
    pub fn find_package(&mut self, name: &str) -> Res<(String, PathBuf)> {
        if let Some(found) = self.packages.get(name) {
            return Ok(found.clone());
        }
        let dir = match self.opts.packages.get(name) {
            Some(d) => Some(d.clone()),
            None if self.opts.search_packages => self.search_package(name),
            None => None,
        };
        let Some(dir) = dir else {
            let searched = if self.opts.search_packages {
                format!(" (not found above {})", self.current_path().display())
            } else {
                String::new()
            };
            return Err(self.error(XacroErrorKind::MissingPackage {
                name: name.to_string(),
                searched,
            }));
        };
        let canonical = match std::fs::canonicalize(&dir) {
            Ok(c) if c.is_dir() => c,
            _ => {
                return Err(self.error(XacroErrorKind::Path {
                    path: dir.display().to_string(),
                    message: format!("the folder of package `{name}` is not a directory"),
                }));
            }
        };
        // Substituted resolved: a relative `--package` folder must not be read
        // relative to the including file later (ROS gives absolute folders too).
        let found = (canonical.display().to_string(), canonical);
        self.packages.insert(name.to_string(), found.clone());
        Ok(found)
    }

    /// For each folder above the current file, then above the top file: the folder
    /// itself if its `package.xml` names `name` or it is called `name`, else its
    /// subfolder `name`.
    fn search_package(&self, name: &str) -> Option<PathBuf> {
        let starts = [self.current_path(), &self.files[0].path];
        for start in starts {
            let Ok(file) = std::fs::canonicalize(start) else {
                continue;
            };
            for dir in file.ancestors().skip(1) {
                if package_xml_name(&dir.join("package.xml")).as_deref() == Some(name)
                    || dir.file_name().is_some_and(|n| n == name)
                {
                    return Some(dir.to_path_buf());
                }
                let sub = dir.join(name);
                if sub.is_dir() {
                    return Some(sub);
                }
            }
        }
        None
    }

    // -------------------------------------------------------- substitutions

    /// `$(…)`: the inside (itself evaluated first) as xacro's substitution args.
    pub fn substitute(&mut self, inner: &str, frame: usize) -> Res<String> {
        let inner = self.eval_text(inner, frame)?.to_text();
        let bad = |exp: &Self, message: &str| {
            exp.error(XacroErrorKind::Substitution {
                text: format!("$({inner})"),
                message: message.to_string(),
            })
        };
        if let Some(expr) = inner.strip_prefix("eval ") {
            return self.eval_substitution(expr);
        }
        let words: Vec<&str> = inner.split_whitespace().collect();
        match words.as_slice() {
            [] => Err(bad(self, "is empty")),
            ["cwd"] => Ok(std::env::current_dir()
                .map(|d| d.display().to_string())
                .unwrap_or_default()),
            ["arg", name] => self
                .args
                .get(*name)
                .cloned()
                .ok_or_else(|| self.error(XacroErrorKind::UnknownArg(name.to_string()))),
            ["find", pkg] => Ok(self.find_package(pkg)?.0),
            ["dirname"] => {
                let path = self.current_path();
                let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
                Ok(abs.parent().map(|p| p.display().to_string()).unwrap_or_default())
            }
            ["env", var] => {
                std::env::var(var).map_err(|_| bad(self, &format!("environment variable `{var}` is not set")))
            }
            ["optenv", var, default @ ..] => Ok(std::env::var(var).unwrap_or_else(|_| default.join(" "))),
            ["arg" | "find" | "env" | "optenv" | "dirname" | "cwd", ..] => {
                Err(bad(self, "has the wrong number of arguments"))
            }
            _ => Err(self.error(XacroErrorKind::UnknownSubstitution(inner.clone()))),
        }
    }

    /// `$(eval EXPR)`: names are the arguments (numbers and booleans converted).
    fn eval_substitution(&mut self, expr: &str) -> Res<String> {
        let parsed = super::expr::parse(expr).map_err(|message| {
            self.error(XacroErrorKind::Expression {
                expr: expr.trim().to_string(),
                message,
            })
        })?;
        let mut names = ArgNames { exp: self };
        let value = super::eval::eval(&parsed, &mut names);
        value.map(|v| v.to_text()).map_err(|e| self.eval_error(e, expr))
    }
}

/// The `<name>` of a `package.xml`, if it is a readable regular file.
fn package_xml_name(path: &Path) -> Option<String> {
    if !std::fs::metadata(path).ok()?.is_file() {
        return None;
    }
    let text = input::open_limited(path, InputKind::Xacro, PACKAGE_XML_LIMIT)
        .ok()?
        .read_all_text()
        .ok()?;
    let root = super::tree::parse(&text, 0).ok()?;
    if root.name != "package" {
        return None;
    }
    let name = root.child_elements().find(|e| e.name == "name")?;
    let text: String = name
        .children
        .iter()
        .filter_map(|n| match n {
            super::tree::Node::Text(t, _) => Some(&**t),
            _ => None,
        })
        .collect();
    Some(text.trim().to_string())
}

/// Names inside `$(eval …)`: the substitution arguments, `true`/`false`, `arg(NAME)`.
struct ArgNames<'a, 'o> {
    exp: &'a mut Expander<'o>,
}

impl Names for ArgNames<'_, '_> {
    fn lookup(&mut self, name: &str) -> Result<Option<Value>, EvalError> {
        Ok(match name {
            "true" | "True" => Some(Value::Bool(true)),
            "false" | "False" => Some(Value::Bool(false)),
            _ => self.exp.args.get(name).map(|v| convert_auto(v)),
        })
    }

    fn arg(&mut self, name: &str) -> Result<Value, EvalError> {
        match self.exp.args.get(name) {
            Some(v) => Ok(convert_auto(v)),
            None => Err(EvalError::Nested(Box::new(
                self.exp.error(XacroErrorKind::UnknownArg(name.to_string())),
            ))),
        }
    }

    fn direct_arg(&self) -> bool {
        true
    }
}
