//! A crate's module tree from its `mod` declarations, and each file's imports
//! resolved to the file that defines the imported item, through `pub use`
//! re-exports.

use super::scan::{FileScan, ModDecl, RefKind, scan_file};
use std::collections::{BTreeMap, BTreeSet};

/// Re-exports followed before giving up on a chain (a loop of `pub use`s).
const MAX_REEXPORT_DEPTH: usize = 16;

/// A module of the crate: the file it lives in, its children, what it defines, and
/// its re-exports (name → path as written in the module) and glob re-exports.
#[derive(Debug, Default)]
struct Module {
    file: String,
    children: BTreeSet<String>,
    defs: BTreeSet<String>,
    reexports: BTreeMap<String, Vec<String>>,
    globs: Vec<Vec<String>>,
}

/// One import of one file, resolved to the file that defines what it names.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct Edge {
    /// The importing file, relative to the crate's source folder.
    pub(super) from: String,
    /// The file the import resolves to.
    pub(super) to: String,
    /// The line of the import in `from`.
    pub(super) line: usize,
    /// The path as written.
    pub(super) path: String,
    /// A `pub use` (a re-export, not a use: importers through it count against the
    /// file that defines the item).
    pub(super) reexport: bool,
}

/// A crate's module tree and its resolved imports.
#[derive(Debug, Default)]
pub(super) struct Crate {
    modules: BTreeMap<Vec<String>, Module>,
    /// Every file reached from the root, with its module path.
    pub(super) files: BTreeMap<String, Vec<String>>,
    /// Files that no `mod` declaration reaches.
    pub(super) unreached: Vec<String>,
    pub(super) edges: Vec<Edge>,
}

/// Where an item or module a path names lives.
enum Target {
    Module(Vec<String>),
    Item(Vec<String>),
}

impl Crate {
    /// Reads a crate from its sources (file path relative to the source folder → text),
    /// starting at `root` (`lib.rs` or `main.rs`).
    pub(super) fn read(sources: &BTreeMap<String, String>, root: &str) -> Crate {
        let mut krate = Crate::default();
        let mut scans: Vec<(Vec<String>, String, FileScan)> = Vec::new();
        let mut todo = vec![(Vec::new(), root.to_string())];
        while let Some((module, file)) = todo.pop() {
            let Some(text) = sources.get(&file) else { continue };
            let scan = scan_file(text);
            for decl in &scan.mods {
                let mut child = module.clone();
                child.extend(decl.inline.iter().cloned());
                child.push(decl.name.clone());
                if let Some(child_file) = child_file(sources, &file, root, decl) {
                    todo.push((child, child_file));
                }
            }
            krate.files.insert(file.clone(), module.clone());
            scans.push((module, file, scan));
        }
        krate.unreached = sources
            .keys()
            .filter(|f| !krate.files.contains_key(*f))
            .cloned()
            .collect();
        for (module, file, scan) in &scans {
            krate.add_modules(module, file, scan);
        }
        let macros = scans
            .iter()
            .flat_map(|(_, f, s)| s.macros.iter().map(move |m| (m.clone(), f.clone())))
            .collect();
        for (module, file, scan) in &scans {
            krate.add_edges(module, file, scan, &macros);
        }
        // One edge per (importer, imported, re-export or not): the first line.
        krate
            .edges
            .sort_by(|a, b| (&a.from, &a.to, a.reexport, a.line).cmp(&(&b.from, &b.to, b.reexport, b.line)));
        krate
            .edges
            .dedup_by(|a, b| a.from == b.from && a.to == b.to && a.reexport == b.reexport);
        krate
    }

    fn add_modules(&mut self, module: &[String], file: &str, scan: &FileScan) {
        let entry = |m: &mut BTreeMap<Vec<String>, Module>, path: Vec<String>| {
            m.entry(path)
                .or_insert_with(|| Module {
                    file: file.to_string(),
                    ..Module::default()
                })
                .file = file.to_string();
        };
        entry(&mut self.modules, module.to_vec());
        for inline in &scan.inline_mods {
            let path: Vec<String> = module.iter().chain(inline).cloned().collect();
            let (last, parent) = path.split_last().expect("an inline module has a name");
            self.modules
                .entry(parent.to_vec())
                .or_default()
                .children
                .insert(last.clone());
            entry(&mut self.modules, path);
        }
        for decl in &scan.mods {
            let parent: Vec<String> = module.iter().chain(&decl.inline).cloned().collect();
            self.modules
                .entry(parent)
                .or_default()
                .children
                .insert(decl.name.clone());
        }
        for (inline, name) in &scan.defs {
            let path: Vec<String> = module.iter().chain(inline).cloned().collect();
            self.modules.entry(path).or_default().defs.insert(name.clone());
        }
        for r in scan.refs.iter().filter(|r| r.kind == RefKind::Reexport) {
            let path: Vec<String> = module.iter().chain(&r.inline).cloned().collect();
            let m = self.modules.entry(path).or_default();
            match (&r.leaf.name, r.leaf.glob) {
                (_, true) => m.globs.push(r.leaf.segs.clone()),
                (Some(name), false) => {
                    m.reexports.insert(name.clone(), r.leaf.segs.clone());
                }
                (None, false) => {}
            }
        }
    }

    fn add_edges(&mut self, module: &[String], file: &str, scan: &FileScan, macros: &BTreeMap<String, String>) {
        // Names that `use` brings in as modules, per inline module: `use crate::fault;`.
        let mut aliases: BTreeMap<(Vec<String>, String), Vec<String>> = BTreeMap::new();
        let mut edges = Vec::new();
        for r in &scan.refs {
            let ctx: Vec<String> = module.iter().chain(&r.inline).cloned().collect();
            let target = match r.kind {
                RefKind::Macro => macros.get(&r.leaf.segs[0]).cloned(),
                RefKind::Use | RefKind::Reexport => match self.resolve(&ctx, &r.leaf.segs, &aliases, 0) {
                    Some(Target::Module(m)) if !r.leaf.glob => {
                        if let Some(name) = &r.leaf.name {
                            aliases.insert((r.inline.clone(), name.clone()), m.clone());
                        }
                        (r.kind == RefKind::Reexport).then(|| self.file_of(&m))
                    }
                    Some(Target::Module(m) | Target::Item(m)) => Some(self.file_of(&m)),
                    None => None,
                },
                RefKind::Path => match self.resolve(&ctx, &r.leaf.segs, &aliases, 0) {
                    Some(Target::Module(m) | Target::Item(m)) => Some(self.file_of(&m)),
                    None => None,
                },
            };
            if let Some(to) = target.filter(|to| to != file) {
                let path = r.leaf.segs.join("::");
                let reexport = r.kind == RefKind::Reexport;
                edges.push(Edge {
                    from: file.to_string(),
                    to,
                    line: r.line,
                    path,
                    reexport,
                });
            }
        }
        self.edges.extend(edges);
    }

    fn file_of(&self, module: &[String]) -> String {
        self.modules.get(module).map(|m| m.file.clone()).unwrap_or_default()
    }

    /// Resolves `segs`, written in module `ctx`, to the module or the module of the
    /// item it names; `None` for paths outside the crate (std, dependencies, locals).
    fn resolve(
        &self,
        ctx: &[String],
        segs: &[String],
        aliases: &BTreeMap<(Vec<String>, String), Vec<String>>,
        depth: usize,
    ) -> Option<Target> {
        let (first, rest) = segs.split_first()?;
        let mut start: Vec<String> = match first.as_str() {
            "crate" => Vec::new(),
            "self" => ctx.to_vec(),
            "super" => ctx.split_last()?.1.to_vec(),
            name if self.modules.get(ctx).is_some_and(|m| m.children.contains(name)) => {
                ctx.iter().chain([first]).cloned().collect()
            }
            // A name `use` brought in, or (through `use super::*` in an inline module) a
            // module of an enclosing inline module's scope.
            name => {
                let file_len = self.file_module_len(ctx);
                let inline = &ctx[file_len..];
                let alias = (0..=inline.len())
                    .rev()
                    .find_map(|k| aliases.get(&(inline[..k].to_vec(), name.to_string())));
                let outer = (file_len..ctx.len())
                    .rev()
                    .map(|k| &ctx[..k])
                    .find(|m| self.modules.get(*m).is_some_and(|m| m.children.contains(name)));
                match (alias, outer) {
                    (Some(m), _) => m.clone(),
                    (None, Some(m)) => m.iter().chain([first]).cloned().collect(),
                    (None, None) => return None,
                }
            }
        };
        let mut rest = rest;
        while rest.first().is_some_and(|s| s == "super") {
            start.pop();
            rest = &rest[1..];
        }
        self.walk(start, rest, depth)
    }

    /// How many segments of `ctx` are file modules (the rest are inline modules).
    fn file_module_len(&self, ctx: &[String]) -> usize {
        let file = self.file_of(ctx);
        (0..=ctx.len())
            .find(|&k| self.file_of(&ctx[..k]) == file)
            .unwrap_or(ctx.len())
    }

    /// Walks `rest` down from module `module`: child modules, then an item, which a
    /// re-export may lead elsewhere.
    fn walk(&self, mut module: Vec<String>, rest: &[String], depth: usize) -> Option<Target> {
        for seg in rest {
            let m = self.modules.get(&module)?;
            if m.children.contains(seg) {
                module.push(seg.clone());
                continue;
            }
            if m.defs.contains(seg) || depth > MAX_REEXPORT_DEPTH {
                return Some(Target::Item(module));
            }
            if let Some(path) = m.reexports.get(seg) {
                return self
                    .resolve(&module, path, &BTreeMap::new(), depth + 1)
                    .or(Some(Target::Item(module)));
            }
            for glob in &m.globs {
                let path: Vec<String> = glob.iter().chain([seg]).cloned().collect();
                if let Some(t @ Target::Item(_)) = self.resolve(&module, &path, &BTreeMap::new(), depth + 1) {
                    return Some(t);
                }
            }
            return Some(Target::Item(module));
        }
        Some(Target::Module(module))
    }
}

/// The file of the module `decl` declares in `file`: `#[path]` relative to the
/// declaring file's folder; else `name.rs` or `name/mod.rs` beside a `mod.rs`/root
/// file, or in the folder named after a non-mod.rs file.
fn child_file(sources: &BTreeMap<String, String>, file: &str, root: &str, decl: &ModDecl) -> Option<String> {
    let dir = file.rsplit_once('/').map_or("", |(d, _)| d);
    let join = |a: &str, b: &str| {
        if a.is_empty() {
            b.to_string()
        } else {
            format!("{a}/{b}")
        }
    };
    if let Some(path) = &decl.path {
        return Some(join(dir, path));
    }
    let stem = file.rsplit('/').next().unwrap_or(file);
    let mut base = if file == root || stem == "mod.rs" {
        dir.to_string()
    } else {
        join(dir, stem.trim_end_matches(".rs"))
    };
    for inline in &decl.inline {
        base = join(&base, inline);
    }
    let flat = join(&base, &format!("{}.rs", decl.name));
    let nested = join(&base, &format!("{}/mod.rs", decl.name));
    [flat, nested].into_iter().find(|f| sources.contains_key(f))
}
