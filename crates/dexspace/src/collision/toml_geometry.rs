//! Collision geometry of a TOML (DH) robot file: `[[links]]` capsules over the DH
//! segments and an optional `[tool_shape]` (docs/collision.md).
//!
//! Entry `i` of `[[links]]` belongs to joint row `i`: it puts capsules of `radius`
//! over that row's `a` and `d` segments, which are fixed in one link. In modified
//! DH, row `i` (`a_{i-1}`, `alpha_{i-1}`, `d_i`) runs in frame `i - 1`, from its
//! origin along x by `a`, then along `Rx(alpha)·z` by `d`, to joint `i`; in
//! standard DH row `i` runs in frame `i` (after joint `i`'s motion) along z by `d`,
//! then along x by `a`. A segment of zero length is skipped; an entry whose two
//! segments are both empty is a sphere of `radius` at the frame origin.

use super::robot::{Body, LinkSpec, RobotGeometry};
use super::shape::Shape;
use super::{CollisionError, bad_field};
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3, rot_x, rpy};
use crate::model::{DhConvention, Model, ModelSource};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
struct GeometryFile {
    #[serde(default)]
    links: Vec<LinkEntry>,
    tool_shape: Option<ShapeEntry>,
    #[serde(default)]
    joints: Vec<RowEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkEntry {
    radius: Option<Real>,
}

#[derive(Debug, Deserialize)]
struct RowEntry {
    a: Real,
    alpha: Real,
    d: Real,
}

/// A shape written in a file: its kind, dimensions and pose (deg for angles).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ShapeEntry {
    pub(super) kind: String,
    pub(super) radius: Option<Real>,
    pub(super) length: Option<Real>,
    pub(super) size: Option<[Real; 3]>,
    #[serde(default)]
    pub(super) xyz: [Real; 3],
    #[serde(default)]
    pub(super) rpy: [Real; 3],
}

/// The capsule whose axis runs from `p` to `q` (frame coordinates), as a body.
pub fn capsule_between(p: &Vector3<Real>, q: &Vector3<Real>, radius: Real) -> Result<Body, super::ShapeError> {
    let dir = q - p;
    let length = dir.norm();
    let rotation = if length == 0.0 {
        Rotation3::identity()
    } else {
        Rotation3::rotation_between(&Vector3::z(), &dir).unwrap_or_else(|| rot_x(std::f64::consts::PI))
    };
    Ok(Body {
        shape: Shape::capsule(radius, length)?,
        pose: Pose::from_parts(Translation3::from((p + q) / 2.0), rotation),
    })
}

/// A shape entry checked into a body; `field` names it in errors.
pub(super) fn shape_body(e: &ShapeEntry, source: &str, field: &str) -> Result<Body, CollisionError> {
    let need = |v: Option<Real>, what: &str| {
        v.ok_or_else(|| {
            bad_field(
                source,
                &format!("{field}.{what}"),
                format!("a {} needs `{what}`", e.kind),
            )
        })
    };
    let shape = match e.kind.as_str() {
        "sphere" => Shape::sphere(need(e.radius, "radius")?),
        "capsule" => Shape::capsule(need(e.radius, "radius")?, need(e.length, "length")?),
        "cylinder" => Shape::cylinder(need(e.radius, "radius")?, need(e.length, "length")?),
        "box" => {
            let s = e
                .size
                .ok_or_else(|| bad_field(source, &format!("{field}.size"), "a box needs `size`".into()))?;
            Shape::cuboid(Vector3::new(s[0], s[1], s[2]))
        }
        other => {
            return Err(bad_field(
                source,
                &format!("{field}.kind"),
                format!(
                    "unknown kind `{}` (sphere, capsule, cylinder, box)",
                    crate::text::terminal_safe(other)
                ),
            ));
        }
    }
    .map_err(|err| bad_field(source, field, err.to_string()))?;
    if let Some(v) = e
        .xyz
        .iter()
        .chain(&e.rpy)
        .find(|v| !v.is_finite() || v.abs() > super::shape::MAX_SIZE)
    {
        return Err(bad_field(
            source,
            &format!("{field}.xyz/rpy"),
            format!("value {v} is not a finite pose value"),
        ));
    }
    let r = e.rpy.map(Real::to_radians);
    Ok(Body {
        shape,
        pose: Pose::from_parts(Translation3::new(e.xyz[0], e.xyz[1], e.xyz[2]), rpy(r[0], r[1], r[2])),
    })
}

/// The capsules of one `[[links]]` entry over DH row `row`, in its link's frame.
fn row_bodies(convention: DhConvention, row: &RowEntry, radius: Real) -> Result<Vec<Body>, super::ShapeError> {
    let zero = Vector3::zeros();
    let (corner, end) = match convention {
        DhConvention::Modified => {
            let corner = Vector3::new(row.a, 0.0, 0.0);
            (
                corner,
                corner + rot_x(row.alpha.to_radians()) * Vector3::new(0.0, 0.0, row.d),
            )
        }
        DhConvention::Standard => {
            let corner = Vector3::new(0.0, 0.0, row.d);
            (corner, corner + Vector3::new(row.a, 0.0, 0.0))
        }
    };
    let mut bodies = Vec::new();
    for (p, q) in [(zero, corner), (corner, end)] {
        if p != q {
            bodies.push(capsule_between(&p, &q, radius)?);
        }
    }
    if bodies.is_empty() {
        bodies.push(capsule_between(&zero, &zero, radius)?);
    }
    Ok(bodies)
}

/// The geometry of the TOML robot file `text` (already loaded as `model`, the
/// robot as loaded); `None` when it has no `[[links]]` and no `[tool_shape]`.
pub fn toml_geometry(text: &str, source: &str, model: &Model) -> Result<Option<RobotGeometry>, CollisionError> {
    let file: GeometryFile =
        toml::from_str(text).map_err(|e| bad_field(source, "links", e.message().trim().replace('\n', " ")))?;
    if file.links.is_empty() && file.tool_shape.is_none() {
        return Ok(None);
    }
    let ModelSource::Dh(convention) = *model.source() else {
        return Err(bad_field(source, "links", "[[links]] needs a DH robot file".into()));
    };
    let dof = model.dof();
    if file.links.len() > dof || file.joints.len() != dof {
        return Err(bad_field(
            source,
            "links",
            format!(
                "{} [[links]] entries for {dof} joints (at most one per joint row)",
                file.links.len()
            ),
        ));
    }
    // Frames 0..=dof and the tool (dof + 1), each a link hanging from the previous.
    let mut links: Vec<LinkSpec> = (0..=dof + 1)
        .map(|f| LinkSpec {
            name: if f == dof + 1 {
                "tool".to_string()
            } else {
                format!("link{f}")
            },
            frame: f,
            bodies: Vec::new(),
            parent: f.checked_sub(1),
        })
        .collect();
    for (i, (entry, row)) in file.links.iter().zip(&file.joints).enumerate() {
        let Some(radius) = entry.radius else { continue };
        let field = format!("links[{}].radius", i + 1);
        let bodies = row_bodies(convention, row, radius).map_err(|e| bad_field(source, &field, e.to_string()))?;
        let frame = match convention {
            DhConvention::Modified => i,
            DhConvention::Standard => i + 1,
        };
        links[frame].bodies.extend(bodies);
    }
    if let Some(t) = &file.tool_shape {
        links[dof + 1].bodies.push(shape_body(t, source, "tool_shape")?);
    }
    RobotGeometry::new(model, links)
        .map(Some)
        .map_err(|e| bad_field(source, "links", e.to_string()))
}
