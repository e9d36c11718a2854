//! The XML tree the expander reads and writes: parsed with `quick-xml` (already
//! the URDF parser's XML reader), each element and text with its file and line,
//! and written back as indented XML the way xacro prints it.
//!
//! Names in the xacro namespace are normalised while parsing: whatever prefix a
//! file binds to the xacro namespace (`xmlns:x="http://www.ros.org/wiki/xacro"`),
//! its elements and attributes come out as `xacro:NAME`, and the binding itself
//! is dropped, so the expander matches the literal `xacro:` prefix as xacro does
//! and the output carries no xacro declaration.

use quick_xml::events::Event;
use std::rc::Rc;

/// Where a node came from: an index into the expander's file table and a 1-based line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Src {
    pub file: u32,
    pub line: u32,
}

/// A node of the tree.
#[derive(Debug, Clone)]
pub(crate) enum Node {
    Element(Rc<Element>),
    Text(Rc<str>, Src),
    Comment(Rc<str>),
    CData(Rc<str>),
    Pi(Rc<str>),
}

/// An element: its qualified name as written (xacro ones as `xacro:NAME`), its
/// attributes in order, its children.
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Node>,
    pub src: Src,
    /// Comments outside the root element (a parsed root only).
    pub prolog: Vec<Node>,
}

impl Element {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    /// The directive's name for a `xacro:NAME` element.
    pub fn xacro_name(&self) -> Option<&str> {
        self.name.strip_prefix("xacro:")
    }

    /// The element children, in order.
    pub fn child_elements(&self) -> impl Iterator<Item = &Rc<Element>> {
        self.children.iter().filter_map(|n| match n {
            Node::Element(e) => Some(e),
            _ => None,
        })
    }
}

/// Whether a namespace URI is one xacro files use for xacro (with or without
/// `www.`, `https`, a trailing slash).
pub(crate) fn is_xacro_uri(uri: &str) -> bool {
    let u = uri.trim().trim_end_matches('/');
    let u = u
        .strip_prefix("http://")
        .or_else(|| u.strip_prefix("https://"))
        .unwrap_or(u);
    let u = u.strip_prefix("www.").unwrap_or(u);
    u == "ros.org/wiki/xacro" || u == "wiki.ros.org/xacro"
}

/// A parse error: the 1-based line and what the parser said.
pub(crate) type ParseError = (u32, String);

/// Line counting over the text as the reader moves forward.
struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: u32,
}

impl Lines<'_> {
    fn at(&mut self, pos: u64) -> u32 {
        let pos = (pos as usize).min(self.text.len());
        if pos > self.pos {
            self.line += self.text[self.pos..pos].iter().filter(|&&c| c == b'\n').count() as u32;
            self.pos = pos;
        }
        self.line
    }
}

/// Parses a whole document into its root element; `file` is the file's index for
/// [`Src`]. Nesting must have been bounded before (see `xml_scan`).
pub(crate) fn parse(text: &str, file: u32) -> Result<Element, ParseError> {
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().trim_text(false);
    let mut lines = Lines {
        text: text.as_bytes(),
        pos: 0,
        line: 1,
    };
    let mut b = Builder::default();
    loop {
        let line = lines.at(reader.buffer_position());
        let event = reader.read_event().map_err(|e| {
            let at = lines.at(reader.error_position());
            (at, one_line(&e.to_string()))
        })?;
        if !b.event(event, Src { file, line }, reader.decoder())? {
            break;
        }
    }
    if let Some((open, _)) = b.stack.last() {
        return Err((open.src.line, format!("element <{}> is not closed", open.name)));
    }
    let mut root = b.root.ok_or((1, "no root element".to_string()))?;
    root.prolog = b.outside;
    Ok(root)
}

/// The tree being built from the reader's events.
#[derive(Default)]
struct Builder {
    /// Open elements, each with the prefixes it binds to xacro.
    stack: Vec<(Element, Vec<String>)>,
    root: Option<Element>,
    /// Text and entity references run together into one text node.
    pending_text: Option<(String, Src)>,
    /// Comments before the root element (kept in the output, as xacro does).
    outside: Vec<Node>,
}

impl Builder {
    /// Takes one event; `false` at the end of the document.
    fn event(&mut self, event: Event<'_>, src: Src, decoder: quick_xml::encoding::Decoder) -> Result<bool, ParseError> {
        let line = src.line;
        if !matches!(event, Event::Text(_) | Event::GeneralRef(_))
            && let Some((t, tsrc)) = self.pending_text.take()
        {
            self.push(Node::Text(t.into(), tsrc));
        }
        match event {
            Event::Start(_) | Event::Empty(_) if self.root.is_some() => {
                return Err((line, "content after the root element".into()));
            }
            Event::Start(e) => {
                let opened = start_element(&e, &self.stack, src, decoder)?;
                self.stack.push(opened);
            }
            Event::Empty(e) => {
                let (element, _) = start_element(&e, &self.stack, src, decoder)?;
                self.finish(element);
            }
            Event::End(_) => {
                let (element, _) = self
                    .stack
                    .pop()
                    .ok_or((line, "end tag without a start tag".to_string()))?;
                self.finish(element);
            }
            Event::Text(t) => {
                let s = t.xml10_content().map_err(|e| (line, e.to_string()))?;
                self.append_text(&s, src);
            }
            Event::GeneralRef(r) => {
                let c = resolve_reference(&r).map_err(|m| (line, m))?;
                self.append_text(c.encode_utf8(&mut [0; 4]), src);
            }
            Event::CData(c) => {
                let s = c.xml10_content().map_err(|e| (line, e.to_string()))?;
                self.push(Node::CData(s.as_ref().into()));
            }
            Event::Comment(c) => {
                let s = c.xml10_content().map_err(|e| (line, e.to_string()))?;
                self.push(Node::Comment(s.as_ref().into()));
            }
            Event::PI(p) => self.push(Node::Pi(String::from_utf8_lossy(&p).as_ref().into())),
            Event::Decl(_) | Event::DocType(_) => {}
            Event::Eof => return Ok(false),
        }
        Ok(true)
    }

    fn append_text(&mut self, s: &str, src: Src) {
        match &mut self.pending_text {
            Some((t, _)) => t.push_str(s),
            None => self.pending_text = Some((s.to_string(), src)),
        }
    }

    /// A child of the open element; outside the root only comments before it are
    /// kept (text there is whitespace, as XML allows).
    fn push(&mut self, node: Node) {
        match self.stack.last_mut() {
            Some((parent, _)) => parent.children.push(node),
            None if self.root.is_none() && matches!(node, Node::Comment(_)) => self.outside.push(node),
            None => {}
        }
    }

    fn finish(&mut self, element: Element) {
        if self.stack.is_empty() {
            self.root = Some(element);
        } else {
            self.push(Node::Element(Rc::new(element)));
        }
    }
}

fn resolve_reference(r: &quick_xml::events::BytesRef<'_>) -> Result<char, String> {
    if let Some(c) = r.resolve_char_ref().map_err(|e| e.to_string())? {
        return Ok(c);
    }
    let name = r.decode().map_err(|e| e.to_string())?;
    match name.as_ref() {
        "amp" => Ok('&'),
        "lt" => Ok('<'),
        "gt" => Ok('>'),
        "quot" => Ok('"'),
        "apos" => Ok('\''),
        other => Err(format!(
            "unknown entity `&{other};` (only XML's predefined entities are read)"
        )),
    }
}

/// An element from a start tag: attributes unescaped, xacro prefixes normalised,
/// xacro namespace declarations dropped. Also returns the prefixes it binds to xacro.
fn start_element(
    e: &quick_xml::events::BytesStart<'_>,
    stack: &[(Element, Vec<String>)],
    src: Src,
    decoder: quick_xml::encoding::Decoder,
) -> Result<(Element, Vec<String>), ParseError> {
    let bad = |m: String| (src.line, m);
    let mut attrs = Vec::new();
    let mut prefixes = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|e| bad(one_line(&e.to_string())))?;
        let key = std::str::from_utf8(a.key.as_ref())
            .map_err(|e| bad(e.to_string()))?
            .to_string();
        let value = a
            .decode_and_unescape_value(decoder)
            .map_err(|e| bad(one_line(&e.to_string())))?;
        // XML attribute-value normalisation: tabs and newlines read as spaces.
        let value = value.replace("\r\n", "\n").replace(['\n', '\t', '\r'], " ");
        if let Some(p) = key.strip_prefix("xmlns:")
            && is_xacro_uri(&value)
        {
            prefixes.push(p.to_string());
            continue;
        }
        attrs.push((key, value));
    }
    let is_xacro = |prefix: &str| {
        prefix == "xacro"
            || prefixes.iter().any(|p| p == prefix)
            || stack.iter().any(|(_, ps)| ps.iter().any(|p| p == prefix))
    };
    let normalise = |name: &str| match name.split_once(':') {
        Some((p, local)) if is_xacro(p) => format!("xacro:{local}"),
        _ => name.to_string(),
    };
    for (k, _) in &mut attrs {
        *k = normalise(k);
    }
    let name = std::str::from_utf8(e.name().as_ref())
        .map_err(|e| bad(e.to_string()))?
        .to_string();
    let element = Element {
        name: normalise(&name),
        attrs,
        children: Vec::new(),
        src,
        prolog: Vec::new(),
    };
    Ok((element, prefixes))
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Writes a document: an XML declaration, a comment saying where it came from,
/// the comments before the root, and the root element indented by two spaces,
/// attributes sorted by name. Blank text is left out, except as an element's only
/// child, which stays on the element's line (as xacro prints).
pub(crate) fn write_document(root: &Element, banner: &str) -> String {
    let mut out = String::from("<?xml version=\"1.0\" ?>\n");
    // `--` may not appear inside a comment.
    out.push_str(&format!("<!-- {} -->\n", banner.replace("--", "- -")));
    for node in &root.prolog {
        write_node(&mut out, node, 0);
    }
    write_element(&mut out, root, 0);
    out
}

fn write_element(out: &mut String, e: &Element, depth: usize) {
    let indent = "  ".repeat(depth);
    out.push_str(&indent);
    out.push('<');
    out.push_str(&e.name);
    // Sorted by name, as xacro writes them.
    let mut attrs: Vec<&(String, String)> = e.attrs.iter().collect();
    attrs.sort_by(|a, b| a.0.cmp(&b.0));
    for (k, v) in attrs {
        out.push(' ');
        out.push_str(k);
        out.push_str("=\"");
        escape_into(out, v, true);
        out.push('"');
    }
    match e.children.as_slice() {
        [] => out.push_str("/>\n"),
        // A single text child stays on the line, even blank (as xacro prints it).
        [Node::Text(t, _)] => {
            out.push('>');
            escape_into(out, t, false);
            out.push_str(&format!("</{}>\n", e.name));
        }
        children => {
            out.push_str(">\n");
            for n in children {
                write_node(out, n, depth + 1);
            }
            out.push_str(&format!("{indent}</{}>\n", e.name));
        }
    }
}

/// One child on its own line; blank text is left out.
fn write_node(out: &mut String, n: &Node, depth: usize) {
    let inner = "  ".repeat(depth);
    match n {
        Node::Element(c) => write_element(out, c, depth),
        Node::Text(t, _) if t.trim().is_empty() => {}
        Node::Text(t, _) => {
            out.push_str(&inner);
            escape_into(out, t, false);
            out.push('\n');
        }
        Node::Comment(c) => out.push_str(&format!("{inner}<!--{c}-->\n")),
        Node::CData(c) => out.push_str(&format!("{inner}<![CDATA[{}]]>\n", c.replace("]]>", "]]]]><![CDATA[>"))),
        Node::Pi(p) => out.push_str(&format!("{inner}<?{p}?>\n")),
    }
}

fn escape_into(out: &mut String, s: &str, attr: bool) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' if attr => out.push_str("&quot;"),
            '\n' if attr => out.push_str("&#10;"),
            '\r' if attr => out.push_str("&#13;"),
            '\t' if attr => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_prefixes_and_entities() {
        let text = "<?xml version=\"1.0\"?>\n<robot xmlns:x=\"http://www.ros.org/wiki/xacro\" name=\"r\">\n  <x:property name=\"a\" value=\"1\"/>\n  <link name=\"a&amp;b\">t&lt;&#65;</link>\n</robot>\n";
        let root = parse(text, 0).unwrap();
        assert_eq!(root.name, "robot");
        assert_eq!(root.attrs, vec![("name".to_string(), "r".to_string())]);
        let elems: Vec<_> = root.child_elements().collect();
        assert_eq!(elems[0].name, "xacro:property");
        assert_eq!(elems[0].src.line, 3);
        assert_eq!(elems[1].attr("name"), Some("a&b"));
        assert_eq!(elems[1].src.line, 4);
        match elems[1].children.as_slice() {
            [Node::Text(t, _)] => assert_eq!(&**t, "t<A"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn malformed_xml_names_the_line() {
        let (line, msg) = parse("<robot>\n<link>\n</robot>", 0).unwrap_err();
        assert!(line >= 2 && !msg.is_empty(), "{line}: {msg}");
        assert_eq!(parse("<a>\n<b/>", 0).unwrap_err().0, 1);
    }

    #[test]
    fn writes_indented_xml() {
        let root = parse(
            "<robot name=\"r\">\n <link name=\"a\"/>\n <t>x &amp; y</t>\n</robot>",
            0,
        )
        .unwrap();
        let text = write_document(&root, "test");
        assert_eq!(
            text,
            "<?xml version=\"1.0\" ?>\n<!-- test -->\n<robot name=\"r\">\n  <link name=\"a\"/>\n  <t>x &amp; y</t>\n</robot>\n"
        );
    }
}
