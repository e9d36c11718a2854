//! What one file declares, defines and references: `mod` declarations (with
//! `#[path]`) and inline modules, item definitions, `use` trees, written paths
//! (`a::b`) and invocations of macros.

use super::lex::{Tok, Token, ident, is, lex};

/// Keywords that start an item with a name.
const ITEM_KEYWORDS: [&str; 8] = ["fn", "struct", "enum", "trait", "type", "const", "static", "union"];

/// One `use` leaf: its path as written (`self` leaves end at their module), the name
/// it brings into scope, and whether it is a glob.
#[derive(Debug, Clone)]
pub(super) struct UseLeaf {
    pub(super) segs: Vec<String>,
    pub(super) name: Option<String>,
    pub(super) glob: bool,
}

/// Parses the use tree starting at `i` (after `use`) into `out`; returns the index
/// after the tree.
fn use_tree(t: &[Token], mut i: usize, prefix: &[String], out: &mut Vec<UseLeaf>) -> usize {
    let mut segs = prefix.to_vec();
    if t.get(i).map(|k| &k.tok) == Some(&Tok::PathSep) {
        segs.push("::".into());
        i += 1;
    }
    loop {
        match t.get(i).map(|k| &k.tok) {
            // `self` in a group names the group's module: the prefix itself.
            Some(Tok::Ident(s)) if s == "self" && !prefix.is_empty() && segs.len() == prefix.len() => i += 1,
            Some(Tok::Ident(s)) => {
                segs.push(s.clone());
                i += 1;
            }
            Some(Tok::Punct('{')) => return group(t, i + 1, &segs, out),
            Some(Tok::Punct('*')) => {
                out.push(UseLeaf {
                    segs,
                    name: None,
                    glob: true,
                });
                return i + 1;
            }
            _ => break,
        }
        if t.get(i).map(|k| &k.tok) != Some(&Tok::PathSep) {
            break;
        }
        i += 1;
    }
    let mut name = segs.last().cloned();
    if let Some(Tok::Ident(w)) = t.get(i).map(|k| &k.tok)
        && w == "as"
    {
        if let Some(Tok::Ident(alias)) = t.get(i + 1).map(|k| &k.tok) {
            name = Some(alias.clone());
        }
        i += 2;
    }
    out.push(UseLeaf {
        segs,
        name,
        glob: false,
    });
    i
}

/// The elements of a `{…}` group of a use tree, from just after `{`.
fn group(t: &[Token], mut i: usize, prefix: &[String], out: &mut Vec<UseLeaf>) -> usize {
    loop {
        match t.get(i).map(|k| &k.tok) {
            Some(Tok::Punct('}')) | None => return i + 1,
            Some(Tok::Punct(',')) => i += 1,
            _ => {
                let before = i;
                i = use_tree(t, i, prefix, out);
                if i == before {
                    i += 1;
                }
            }
        }
    }
}

/// A `mod NAME;` declaration: the inline module it is declared in, and its `#[path]`.
#[derive(Debug, Clone)]
pub(super) struct ModDecl {
    pub(super) inline: Vec<String>,
    pub(super) name: String,
    pub(super) path: Option<String>,
}

/// A `use` or a written path, in the inline module it stands in.
#[derive(Debug, Clone)]
pub(super) struct Reference {
    pub(super) inline: Vec<String>,
    pub(super) line: usize,
    pub(super) leaf: UseLeaf,
    pub(super) kind: RefKind,
}

/// How a file names another: a `use`, a `pub use`, a written path, a macro invocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RefKind {
    Use,
    Reexport,
    Path,
    Macro,
}

/// What one file declares, defines and references.
#[derive(Debug, Default)]
pub(super) struct FileScan {
    /// `mod NAME;` declarations.
    pub(super) mods: Vec<ModDecl>,
    /// Inline modules, by their path inside the file.
    pub(super) inline_mods: Vec<Vec<String>>,
    /// Items (inline module, name).
    pub(super) defs: Vec<(Vec<String>, String)>,
    /// `macro_rules!` names.
    pub(super) macros: Vec<String>,
    pub(super) refs: Vec<Reference>,
}

/// Whether the `use` at `i` is a re-export: `pub use` or `pub(…) use`.
fn is_reexport(t: &[Token], i: usize) -> bool {
    if i >= 1 && ident(t, i - 1) == Some("pub") {
        return true;
    }
    if i >= 1 && is(t, i - 1, &Tok::Punct(')')) {
        let open = t[..i - 1].iter().rposition(|k| k.tok == Tok::Punct('('));
        return open.is_some_and(|o| o >= 1 && ident(t, o - 1) == Some("pub"));
    }
    false
}

/// The `#[path = "…"]` of an attribute starting at `i` (`#`), and the index after it.
fn attribute(t: &[Token], i: usize) -> (Option<String>, usize) {
    let mut j = i + 1;
    if is(t, j, &Tok::Punct('!')) {
        j += 1;
    }
    let mut depth = 0;
    let start = j;
    while j < t.len() {
        match t[j].tok {
            Tok::Punct('[') => depth += 1,
            Tok::Punct(']') => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            _ => {}
        }
        j += 1;
    }
    let path = match (ident(t, start + 1), t.get(start + 2), t.get(start + 3)) {
        (
            Some("path"),
            Some(Token {
                tok: Tok::Punct('='), ..
            }),
            Some(Token { tok: Tok::Str(p), .. }),
        ) => Some(p.clone()),
        _ => None,
    };
    (path, j + 1)
}

/// A written path starting at `i` (not after `::`): its segments up to generic
/// arguments, and the index after it.
fn written_path(t: &[Token], mut i: usize) -> (Vec<String>, usize) {
    let mut segs = Vec::new();
    while let Some(s) = ident(t, i) {
        segs.push(s.to_string());
        if !is(t, i + 1, &Tok::PathSep) || ident(t, i + 2).is_none() {
            i += 1;
            break;
        }
        i += 2;
    }
    (segs, i)
}

/// One file's scan in progress: the braces open (each with the inline module it
/// opens, if any) and a `#[path]` waiting for its `mod`.
struct Scanner {
    scan: FileScan,
    braces: Vec<Option<String>>,
    pending_path: Option<String>,
}

/// Scans one file's text.
pub(super) fn scan_file(text: &str) -> FileScan {
    let t = lex(text);
    let mut s = Scanner {
        scan: FileScan::default(),
        braces: Vec::new(),
        pending_path: None,
    };
    let mut i = 0;
    while i < t.len() {
        i = s.step(&t, i);
    }
    s.scan
}

impl Scanner {
    /// The inline modules open, outermost first.
    fn inline(&self) -> Vec<String> {
        self.braces.iter().flatten().cloned().collect()
    }

    /// Scans what starts at token `i`; returns where the next thing starts.
    fn step(&mut self, t: &[Token], i: usize) -> usize {
        match &t[i].tok {
            Tok::Punct('#') if is(t, i + 1, &Tok::Punct('[')) || is(t, i + 1, &Tok::Punct('!')) => {
                let (path, j) = attribute(t, i);
                self.pending_path = path.or(self.pending_path.take());
                return j;
            }
            Tok::Punct('{') => self.braces.push(None),
            Tok::Punct('}') => {
                self.braces.pop();
            }
            Tok::Ident(w) if w == "mod" && ident(t, i + 1).is_some() => return self.module(t, i),
            Tok::Ident(w) if w == "use" => return self.use_item(t, i),
            Tok::Ident(w) if w == "macro_rules" && is(t, i + 1, &Tok::Punct('!')) => {
                self.scan.macros.extend(ident(t, i + 2).map(str::to_string));
            }
            // An item of a module (not a method or a local item).
            Tok::Ident(w) if self.braces.last().is_none_or(Option::is_some) && ITEM_KEYWORDS.contains(&w.as_str()) => {
                if let Some(name) = ident(t, i + 1).filter(|n| *n != "fn" && *n != "_") {
                    let inline = self.inline();
                    self.scan.defs.push((inline, name.to_string()));
                }
            }
            Tok::Ident(_) if !is(t, i.wrapping_sub(1), &Tok::PathSep) => return self.path(t, i),
            _ => {}
        }
        if matches!(t[i].tok, Tok::Punct(';' | '{' | '}')) {
            self.pending_path = None;
        }
        i + 1
    }

    /// `mod NAME;` (a child declared, its file found later) or `mod NAME {` (inline).
    fn module(&mut self, t: &[Token], i: usize) -> usize {
        let name = ident(t, i + 1).unwrap_or_default().to_string();
        let inline = self.inline();
        let path = self.pending_path.take();
        if is(t, i + 2, &Tok::Punct('{')) {
            self.scan
                .inline_mods
                .push(inline.into_iter().chain([name.clone()]).collect());
            self.braces.push(Some(name));
            return i + 3;
        }
        self.scan.mods.push(ModDecl { inline, name, path });
        i + 2
    }

    /// A `use` item: each leaf of its tree.
    fn use_item(&mut self, t: &[Token], i: usize) -> usize {
        let kind = if is_reexport(t, i) {
            RefKind::Reexport
        } else {
            RefKind::Use
        };
        let mut leaves = Vec::new();
        let end = use_tree(t, i + 1, &[], &mut leaves);
        for leaf in leaves {
            self.reference(t[i].line, leaf, kind);
        }
        end
    }

    /// A written path (two segments or more) or a macro invocation (`name!(`).
    fn path(&mut self, t: &[Token], i: usize) -> usize {
        let (segs, j) = written_path(t, i);
        let opens = [Tok::Punct('('), Tok::Punct('['), Tok::Punct('{')];
        let invoked = is(t, j, &Tok::Punct('!')) && opens.iter().any(|open| is(t, j + 1, open));
        let kind = match (segs.len(), invoked) {
            (2.., _) => Some(RefKind::Path),
            (1, true) => Some(RefKind::Macro),
            _ => None,
        };
        if let Some(kind) = kind {
            self.reference(
                t[i].line,
                UseLeaf {
                    segs,
                    name: None,
                    glob: false,
                },
                kind,
            );
        }
        j
    }

    fn reference(&mut self, line: usize, leaf: UseLeaf, kind: RefKind) {
        let inline = self.inline();
        self.scan.refs.push(Reference {
            inline,
            line,
            leaf,
            kind,
        });
    }
}
