//! The `<disable_collisions link1="A" link2="B"/>` elements of an SRDF file (MoveIt's
//! semantic robot description), read through the input policy ([`InputKind::Srdf`]).

use super::CollisionError;
use crate::io::input::{self, InputKind};
use quick_xml::events::Event;
use std::path::Path;

fn srdf_error(path: &str, message: String) -> CollisionError {
    CollisionError::Urdf {
        path: path.to_string(),
        message,
    }
}

/// The link pairs an SRDF file disables, in file order.
pub fn load_srdf(path: &Path) -> Result<Vec<(String, String)>, CollisionError> {
    let text = input::read_to_string(path, InputKind::Srdf)?;
    parse_srdf(&text, &path.display().to_string())
}

/// [`load_srdf`] on text; `source` names it in errors.
pub fn parse_srdf(text: &str, source: &str) -> Result<Vec<(String, String)>, CollisionError> {
    crate::model::xml_scan::check_depth(text, crate::model::xml_scan::MAX_XML_DEPTH)
        .map_err(|m| srdf_error(source, format!("malformed SRDF: {m}")))?;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut pairs = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| {
            srdf_error(
                source,
                format!("malformed SRDF: {}", crate::text::one_line(&e.to_string())),
            )
        })?;
        match event {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"disable_collisions" => {
                let mut link1 = None;
                let mut link2 = None;
                for a in e.attributes() {
                    let a = a.map_err(|e| {
                        srdf_error(
                            source,
                            format!("malformed SRDF: {}", crate::text::one_line(&e.to_string())),
                        )
                    })?;
                    let value = a
                        .unescape_value()
                        .map_err(|e| {
                            srdf_error(
                                source,
                                format!("malformed SRDF: {}", crate::text::one_line(&e.to_string())),
                            )
                        })?
                        .into_owned();
                    match a.key.as_ref() {
                        b"link1" => link1 = Some(value),
                        b"link2" => link2 = Some(value),
                        _ => {}
                    }
                }
                match (link1, link2) {
                    (Some(a), Some(b)) => pairs.push((a, b)),
                    _ => {
                        return Err(srdf_error(source, "<disable_collisions> needs link1 and link2".into()));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(pairs)
}
