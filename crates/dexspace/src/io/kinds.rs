//! What a file holds: the kinds dexspace writes ([`OutputKind`]) and the judging
//! of an existing file's content ([`sniff`]) that decides whether the output
//! policy ([`super::policy`]) may replace it.

use std::path::Path;

/// The kind of a file dexspace writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// A `.dexmap` dexterity map.
    Map,
    /// A PNG image.
    Png,
    /// A numpy `.npy` array.
    Npy,
    /// An HDF5 file.
    Hdf5,
    /// A CSV table with a header line.
    Csv,
    /// A JSON document.
    Json,
    /// A Markdown report.
    Markdown,
    /// An HTML page.
    Html,
    /// Plain text.
    Text,
    /// A URDF robot description (XML), e.g. a xacro file's expansion.
    Urdf,
    /// An MCAP file (ROS 2 bag, Foxglove).
    Mcap,
}

impl OutputKind {
    /// The kind a file name's extension stands for, if dexspace writes that kind.
    pub fn from_path(path: &Path) -> Option<OutputKind> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "dexmap" => OutputKind::Map,
            "png" => OutputKind::Png,
            "npy" => OutputKind::Npy,
            "h5" | "hdf5" => OutputKind::Hdf5,
            "csv" => OutputKind::Csv,
            "json" => OutputKind::Json,
            "md" | "markdown" => OutputKind::Markdown,
            "html" | "htm" => OutputKind::Html,
            "txt" => OutputKind::Text,
            "urdf" => OutputKind::Urdf,
            "mcap" => OutputKind::Mcap,
            _ => return None,
        })
    }

    /// Human name, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            OutputKind::Map => "a dexspace map",
            OutputKind::Png => "a PNG image",
            OutputKind::Npy => "a .npy array",
            OutputKind::Hdf5 => "an HDF5 file",
            OutputKind::Csv => "a CSV table",
            OutputKind::Json => "a JSON document",
            OutputKind::Markdown => "a Markdown document",
            OutputKind::Html => "an HTML page",
            OutputKind::Text => "a text file",
            OutputKind::Urdf => "a URDF file",
            OutputKind::Mcap => "an MCAP file",
        }
    }

    fn is_binary(self) -> bool {
        matches!(
            self,
            OutputKind::Map | OutputKind::Png | OutputKind::Npy | OutputKind::Hdf5 | OutputKind::Mcap
        )
    }
}

/// What an existing file's content looks like (see [`sniff`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Content {
    /// Zero bytes.
    Empty,
    /// One of the kinds dexspace writes.
    Kind(OutputKind),
    /// A TOML document (e.g. a robot file).
    Toml,
    /// XML other than HTML (e.g. a URDF).
    Xml,
    /// Text of no recognised format.
    OtherText,
    /// Binary of no recognised format.
    OtherBinary,
}

impl Content {
    /// Human name, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Content::Empty => "empty",
            Content::Kind(k) => k.describe(),
            Content::Toml => "a TOML file",
            Content::Xml => "an XML file",
            Content::OtherText => "a text file of another kind",
            Content::OtherBinary => "a binary file of another kind",
        }
    }
}

/// Judges a file's content from its first bytes `head` (up to 64 KiB) and, for
/// text up to 1 MiB, the whole text (`complete` says `head` is the whole file).
///
/// Binary kinds by magic bytes; JSON and TOML by parsing (large files: by their
/// first byte); HTML by `<!doctype html` or `<html`; other XML by `<?xml` or a
/// leading `<`; Markdown by a first line that is a `#` heading; CSV by a first
/// line with a comma and a second line (if any) with as many commas.
pub fn sniff(head: &[u8], complete: bool) -> Content {
    const MAGICS: [(&[u8], OutputKind); 6] = [
        (b"DEXMAP\r\n", OutputKind::Map),
        // A shard of a map (`map --shard`) is the same kind of output.
        (b"DEXSHRD\n", OutputKind::Map),
        (b"\x89PNG\r\n\x1a\n", OutputKind::Png),
        (b"\x93NUMPY", OutputKind::Npy),
        (b"\x89HDF\r\n\x1a\n", OutputKind::Hdf5),
        // The MCAP magic (major version 0).
        (b"\x89MCAP0\r\n", OutputKind::Mcap),
    ];
    if head.is_empty() {
        return Content::Empty;
    }
    if let Some((_, k)) = MAGICS.iter().find(|(m, _)| head.starts_with(m)) {
        return Content::Kind(*k);
    }
    let text = match std::str::from_utf8(head) {
        Ok(t) => t,
        // A multi-byte character cut by the end of the head is still text.
        Err(e) if !complete && e.error_len().is_none() => {
            std::str::from_utf8(&head[..e.valid_up_to()]).unwrap_or_default()
        }
        Err(_) => return Content::OtherBinary,
    };
    if text.contains('\0') {
        return Content::OtherBinary;
    }
    let trimmed = text.trim_start_matches('\u{feff}').trim_start();
    if trimmed.is_empty() {
        return Content::OtherText;
    }
    if complete {
        if serde_json::from_str::<serde::de::IgnoredAny>(trimmed).is_ok() {
            return Content::Kind(OutputKind::Json);
        }
        if toml::from_str::<toml::Table>(text).is_ok_and(|t| !t.is_empty()) {
            return Content::Toml;
        }
    } else if trimmed.starts_with('{') {
        return Content::Kind(OutputKind::Json);
    }
    let lower: String = trimmed.chars().take(16).collect::<String>().to_ascii_lowercase();
    if lower.starts_with("<!doctype html") || lower.starts_with("<html") {
        return Content::Kind(OutputKind::Html);
    }
    if trimmed.starts_with('<') {
        return Content::Xml;
    }
    let mut lines = trimmed.lines();
    let first = lines.next().unwrap_or_default();
    if first.starts_with('#') && first.trim_start_matches('#').starts_with(' ') {
        return Content::Kind(OutputKind::Markdown);
    }
    let commas = first.matches(',').count();
    if commas > 0 && lines.next().is_none_or(|second| second.matches(',').count() == commas) {
        return Content::Kind(OutputKind::Csv);
    }
    Content::OtherText
}

/// `true` if a file whose content is `existing` may be replaced by one of `kind`.
pub fn may_replace(kind: OutputKind, existing: Content) -> bool {
    match existing {
        Content::Empty => true,
        Content::Kind(k) => k == kind || (kind == OutputKind::Text && !k.is_binary()),
        Content::OtherText => kind == OutputKind::Text,
        // A URDF replaces XML (an older URDF); nothing else replaces XML.
        Content::Xml => kind == OutputKind::Urdf,
        Content::Toml | Content::OtherBinary => false,
    }
}
