//! The architecture check (tests only; ARCHITECTURE.md, "Layers"): every module of the
//! library sits in a layer, no file imports a file of a higher layer, and no files
//! import each other in a cycle, within a layer too; the CLI's files have no cycles
//! either, and no source file of the workspace is longer than 700 lines. Imports are read from the sources: every `use`, every written path
//! (`crate::…`, `super::…`, a child module's or a `use`d module's name) and every
//! invocation of the crate's own macros, resolved to the file that defines the item,
//! through `pub use` re-exports. A re-export is a name, not a use: it must not point
//! up, but importers through it count against the defining file, so a facade
//! (`mod.rs` re-exporting its children) closes no cycle. A module's root file and
//! its own submodules form the module's hub: the root declares them and holds what
//! they share, they may import each other; every other group of files must not.
//!
//! `cargo test -p dexspace --lib layers -- --nocapture` prints the layer table.

mod graph;
mod lex;
mod scan;

use graph::{Crate, Edge};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The library's top-level modules by layer, low to high. A module may import its
/// own layer and those below; the CLI crate stands above them all.
const LAYERS: &[(&str, &[&str])] = &[
    // `layers`: this check, std only; `text`: printable text and `names`: the
    // spellings of user-typed enums, std only.
    ("math", &["math", "text", "names", "layers"]),
    ("geometry", &["grid", "attitude"]),
    // `request`: the checked parsers every interface shares (voxel, attitudes, ...);
    // `memory`: memory limits, sizes and the available memory.
    ("io", &["io", "shard", "request", "memory"]),
    ("model", &["model", "fault"]),
    ("kinematics", &["kinematics"]),
    // `collision`: shapes, distances and link geometry (reads `model`, places with FK).
    ("collision", &["collision"]),
    ("ik", &["ik"]),
    ("dexterity", &["dexterity", "workspace"]),
    ("planning", &["planner", "trajectory", "survey", "recover", "tolerant"]),
    ("output", &["formats", "report", "view"]),
];

/// The layer of a module path (by its top-level module); the crate root stands above all.
fn layer_of(module: &[String]) -> Option<usize> {
    let Some(top) = module.first() else {
        return Some(LAYERS.len());
    };
    LAYERS.iter().position(|(_, mods)| mods.contains(&top.as_str()))
}

fn layer_name(layer: usize) -> &'static str {
    LAYERS.get(layer).map_or("crate root", |(name, _)| name)
}

/// Every `.rs` file below `dir`, by its path relative to `dir` (`/`-separated).
fn read_sources(dir: &Path) -> BTreeMap<String, String> {
    fn walk(dir: &Path, rel: &str, out: &mut BTreeMap<String, String>) {
        let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries.map(|e| e.expect("a folder entry")) {
            let name = entry.file_name().to_string_lossy().into_owned();
            let rel = if rel.is_empty() {
                name.clone()
            } else {
                format!("{rel}/{name}")
            };
            let path = entry.path();
            if path.is_dir() {
                walk(&path, &rel, out);
            } else if name.ends_with(".rs") {
                out.insert(rel, std::fs::read_to_string(&path).expect("a readable source file"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, "", &mut out);
    out
}

fn edge_text(e: &Edge) -> String {
    format!("{}:{} imports {} ({})", e.from, e.line, e.to, e.path)
}

/// Files not reached from the root, modules without a layer, and upward imports.
fn layer_violations(krate: &Crate) -> Vec<String> {
    let mut out: Vec<String> = krate
        .unreached
        .iter()
        .map(|f| format!("{f}: no `mod` declaration reaches it"))
        .collect();
    let mut unlayered = BTreeSet::new();
    for module in krate.files.values() {
        if layer_of(module).is_none() {
            unlayered.insert(module[0].clone());
        }
    }
    out.extend(unlayered.iter().map(|m| format!("module `{m}` has no layer in LAYERS")));
    for e in &krate.edges {
        let (Some(from), Some(to)) = (layer_of(&krate.files[&e.from]), layer_of(&krate.files[&e.to])) else {
            continue;
        };
        if from < to {
            out.push(format!(
                "{}: layer {} imports layer {}",
                edge_text(e),
                layer_name(from),
                layer_name(to)
            ));
        }
    }
    out
}

/// Whether one of two module paths is the other's direct parent.
fn parent_and_child(a: &[String], b: &[String]) -> bool {
    let (short, long) = if a.len() < b.len() { (a, b) } else { (b, a) };
    long.len() == short.len() + 1 && long.starts_with(short)
}

/// The groups of files that import each other in a cycle (Tarjan's strongly
/// connected components of more than one file), each with the imports inside it;
/// `hubs`: whether imports between a module's root file and its own submodules count.
fn cycles(krate: &Crate, hubs: bool) -> Vec<String> {
    let counts = |e: &&Edge| !e.reexport && (hubs || !parent_and_child(&krate.files[&e.from], &krate.files[&e.to]));
    let uses: Vec<&Edge> = krate.edges.iter().filter(counts).collect();
    let files: Vec<&String> = krate.files.keys().collect();
    let index: BTreeMap<&String, usize> = files.iter().enumerate().map(|(i, f)| (*f, i)).collect();
    let mut next = vec![Vec::new(); files.len()];
    for e in &uses {
        next[index[&e.from]].push(index[&e.to]);
    }
    let mut out = Vec::new();
    for component in strongly_connected(&next).into_iter().filter(|c| c.len() > 1) {
        let members: BTreeSet<&String> = component.iter().map(|&i| files[i]).collect();
        let inside: Vec<String> = uses
            .iter()
            .filter(|e| members.contains(&e.from) && members.contains(&e.to))
            .map(|e| format!("\n    {}", edge_text(e)))
            .collect();
        let names: Vec<&str> = members.iter().map(|s| s.as_str()).collect();
        out.push(format!("cycle among {}:{}", names.join(", "), inside.concat()));
    }
    out
}

/// Tarjan's algorithm: the strongly connected components of the graph `next`.
fn strongly_connected(next: &[Vec<usize>]) -> Vec<Vec<usize>> {
    struct State<'a> {
        next: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        stack: Vec<usize>,
        on_stack: Vec<bool>,
        count: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(s: &mut State, v: usize) {
        s.index[v] = Some(s.count);
        s.low[v] = s.count;
        s.count += 1;
        s.stack.push(v);
        s.on_stack[v] = true;
        for &w in &s.next[v] {
            match s.index[w] {
                None => {
                    visit(s, w);
                    s.low[v] = s.low[v].min(s.low[w]);
                }
                Some(iw) if s.on_stack[w] => s.low[v] = s.low[v].min(iw),
                Some(_) => {}
            }
        }
        if Some(s.low[v]) == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            s.out.push(component);
        }
    }
    let n = next.len();
    let mut s = State {
        next,
        index: vec![None; n],
        low: vec![0; n],
        stack: Vec::new(),
        on_stack: vec![false; n],
        count: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if s.index[v].is_none() {
            visit(&mut s, v);
        }
    }
    s.out
}

/// The layer table: each layer, its modules, and the modules each imports.
fn layer_table(krate: &Crate) -> String {
    let mut imports: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for e in &krate.edges {
        let (from, to) = (&krate.files[&e.from], &krate.files[&e.to]);
        if let (Some(a), Some(b)) = (from.first(), to.first())
            && a != b
        {
            imports.entry(a).or_default().insert(b);
        }
    }
    let mut out = String::from("| layer | module | imports |\n|---|---|---|\n");
    for (layer, (name, modules)) in LAYERS.iter().enumerate().rev() {
        for module in modules.iter().filter(|m| **m != "layers") {
            let used: Vec<&str> = imports
                .get(module)
                .map(|s| s.iter().copied().collect())
                .unwrap_or_default();
            out.push_str(&format!("| {layer} {name} | `{module}` | {} |\n", used.join(", ")));
        }
    }
    out
}

fn crate_dir(relative: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

#[test]
fn the_library_keeps_its_layers() {
    let krate = Crate::read(&read_sources(&crate_dir("src")), "lib.rs");
    println!("{}", layer_table(&krate));
    // Not violations: the groups that would be cycles if a module's root file and its
    // own submodules could not import each other.
    let hub_cycles: Vec<String> = cycles(&krate, true)
        .iter()
        .map(|c| c.lines().next().unwrap_or("").to_string())
        .collect();
    println!("cycles through module hubs (allowed):\n{}\n", hub_cycles.join("\n"));
    assert!(krate.files.len() > 50, "the scan reached {} files", krate.files.len());
    let mut bad = layer_violations(&krate);
    bad.extend(cycles(&krate, false));
    assert!(
        bad.is_empty(),
        "{} violations of the layers:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

/// CLI cycles another change removes (`cli/plan_between.rs` goes into `cli/plan.rs`).
/// The check fails once one is gone, so its entry goes with it.
const CLI_CYCLES_BEING_REMOVED: &[&str] = &[];

#[test]
fn the_cli_files_import_each_other_without_cycles() {
    let krate = Crate::read(&read_sources(&crate_dir("../dexspace-cli/src")), "main.rs");
    assert!(krate.files.len() > 10, "the scan reached {} files", krate.files.len());
    let mut bad: Vec<String> = krate.unreached.iter().map(|f| format!("{f}: not reached")).collect();
    let found = cycles(&krate, false);
    let being_removed = |c: &String| {
        CLI_CYCLES_BEING_REMOVED
            .iter()
            .any(|r| c.starts_with(&format!("cycle among {r}:")))
    };
    bad.extend(found.iter().filter(|c| !being_removed(c)).cloned());
    for gone in CLI_CYCLES_BEING_REMOVED
        .iter()
        .filter(|r| !found.iter().any(|c| c.starts_with(&format!("cycle among {r}:"))))
    {
        bad.push(format!(
            "cycle among {gone} is gone: remove it from CLI_CYCLES_BEING_REMOVED"
        ));
    }
    assert!(bad.is_empty(), "{} cycles in the CLI:\n{}", bad.len(), bad.join("\n"));
}

/// The standard's longest source file, in lines.
const MAX_FILE_LINES: usize = 700;

/// Every Rust file of the workspace (the library, the CLI and its tests, the Python
/// binding) has at most [`MAX_FILE_LINES`] lines. (The 80-line function limit is
/// clippy's `too_many_lines`, set in `clippy.toml`.)
#[test]
fn no_source_file_is_longer_than_the_limit() {
    let dirs = [
        "src",
        "benches",
        "../dexspace-cli/src",
        "../dexspace-cli/tests",
        "../../python/src",
    ];
    let mut scanned = 0;
    let mut long = Vec::new();
    for dir in dirs {
        for (file, text) in read_sources(&crate_dir(dir)) {
            scanned += 1;
            let lines = text.lines().count();
            if lines > MAX_FILE_LINES {
                long.push(format!("{dir}/{file}: {lines} lines"));
            }
        }
    }
    assert!(scanned > 200, "the scan reached {scanned} files");
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

mod tests {
    use super::*;

    fn sources(files: &[(&str, &str)]) -> Crate {
        let map = files.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect();
        Crate::read(&map, "lib.rs")
    }

    fn pairs(krate: &Crate) -> Vec<(String, String, bool)> {
        krate
            .edges
            .iter()
            .map(|e| (e.from.clone(), e.to.clone(), e.reexport))
            .collect()
    }

    #[test]
    fn an_upward_import_fails_the_check() {
        let krate = sources(&[
            ("lib.rs", "pub mod math; pub mod model;"),
            ("math.rs", "use crate::model::Model;\npub fn f() {}"),
            ("model/mod.rs", "use crate::math::f;\npub struct Model;"),
        ]);
        let bad = layer_violations(&krate);
        assert_eq!(bad.len(), 1, "{bad:?}");
        assert!(
            bad[0].starts_with("math.rs:1 imports model/mod.rs (crate::model::Model): layer math imports layer model")
        );
        let unlayered = sources(&[("lib.rs", "mod elsewhere;"), ("elsewhere.rs", ""), ("stray.rs", "")]);
        assert_eq!(
            layer_violations(&unlayered),
            [
                "stray.rs: no `mod` declaration reaches it",
                "module `elsewhere` has no layer in LAYERS"
            ]
        );
    }

    #[test]
    fn a_cycle_fails_the_check_and_a_facade_closes_none() {
        // mod.rs re-exports `A`; b reaches a through it; a uses b: a cycle of a and b.
        let krate = sources(&[
            ("lib.rs", "pub mod dexterity;"),
            (
                "dexterity/mod.rs",
                "mod a;\nmod b;\npub use a::A;\npub use b::B;\npub struct Shared;",
            ),
            (
                "dexterity/a.rs",
                "use super::{Shared, b};\npub struct A;\nfn f() -> b::B { b::B }",
            ),
            ("dexterity/b.rs", "pub struct B;\nfn g() { let _ = super::A; }"),
        ]);
        let found = cycles(&krate, false);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].starts_with("cycle among dexterity/a.rs, dexterity/b.rs:"),
            "{}",
            found[0]
        );
        assert!(
            found[0].contains("dexterity/b.rs:2 imports dexterity/a.rs (super::A)"),
            "{}",
            found[0]
        );
        // Without b's use of A: mod.rs's re-exports, its call of b and a's use of
        // `Shared` are the module's hub, no cycle (unless hubs count).
        let acyclic = sources(&[
            ("lib.rs", "pub mod dexterity;"),
            (
                "dexterity/mod.rs",
                "mod a;\nmod b;\npub use a::A;\npub struct Shared;\nfn f() -> b::B { b::B }",
            ),
            ("dexterity/a.rs", "use super::{Shared, b};\npub struct A;"),
            (
                "dexterity/b.rs",
                "pub struct B;\nfn g() -> super::Shared { super::Shared }",
            ),
        ]);
        assert!(cycles(&acyclic, false).is_empty(), "{:?}", cycles(&acyclic, false));
        let hub = cycles(&acyclic, true);
        assert_eq!(hub.len(), 1, "{hub:?}");
        assert!(
            hub[0].starts_with("cycle among dexterity/b.rs, dexterity/mod.rs:"),
            "{}",
            hub[0]
        );
    }

    #[test]
    fn imports_resolve_through_reexports_path_attributes_and_aliases() {
        let krate = sources(&[
            ("lib.rs", "pub mod ik;\npub mod io;\npub mod math;"),
            (
                "math.rs",
                "pub fn axis_angle() {}\n#[macro_export]\nmacro_rules! square { () => {} }",
            ),
            ("io/mod.rs", "pub mod input;"),
            ("io/input.rs", "pub fn read() {}"),
            (
                "ik/mod.rs",
                "pub mod numeric;\npub use crate::math::axis_angle;\n\
                 // crate::io::input::read() in a comment\nconst S: &str = r#\"crate::io::input::read\"#;",
            ),
            (
                "ik/numeric.rs",
                "#[path = \"numeric_step.rs\"]\nmod step;\nuse crate::io::input;\nfn f() { input::read(); square!(); }\n\
                 const C: char = '\"'; const D: char = '\\''; fn g<'a>(x: &'a str) {}",
            ),
            ("ik/numeric_step.rs", "fn h() { super::super::axis_angle(); }"),
        ]);
        let got = pairs(&krate);
        let want = [
            ("ik/mod.rs", "math.rs", true),
            ("ik/numeric.rs", "io/input.rs", false),
            ("ik/numeric.rs", "math.rs", false),
            ("ik/numeric_step.rs", "math.rs", false),
        ];
        let want: Vec<(String, String, bool)> = want
            .iter()
            .map(|(a, b, r)| (a.to_string(), b.to_string(), *r))
            .collect();
        assert_eq!(got, want);
        assert!(krate.unreached.is_empty(), "{:?}", krate.unreached);
    }
}
