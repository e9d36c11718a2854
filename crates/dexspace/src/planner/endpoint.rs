//! Start and goal: snapping world points to cubes and explaining why a cube cannot be used.

use super::PlanError;
use super::cost::{Blocked, CostModel};
use super::lattice::{check_space, cube_status, endpoint_status, key_bounds};
use super::space::DexteritySpace;
use crate::grid::{GridKey, VoxelSize};
use crate::math::Vector3;
use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// Which end of a plan an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Endpoint {
    /// The start.
    Start,
    /// The goal.
    Goal,
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// How an endpoint was given: a world point (m) or a cube key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Location {
    /// A point (m) in the map's frame.
    Point([f64; 3]),
    /// A cube key.
    Key(GridKey),
}

impl Location {
    /// The point (m) distances are measured from: the point itself or the cube's centre.
    pub fn position(&self, voxel: VoxelSize) -> [f64; 3] {
        match *self {
            Location::Point(p) => p,
            Location::Key(key) => {
                let c = voxel.centre(key);
                [c.x, c.y, c.z]
            }
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Point(p) => write!(f, "point ({:.3}, {:.3}, {:.3}) m", p[0], p[1], p[2]),
            Location::Key(k) => write!(f, "cube {k}"),
        }
    }
}

/// The traversable cube nearest to a location.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Nearest {
    /// Its key.
    pub key: GridKey,
    /// Its centre (m).
    pub centre: [f64; 3],
    /// Distance (m) from the location to the centre.
    pub distance: f64,
}

impl fmt::Display for Nearest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.centre;
        write!(
            f,
            "nearest usable cube is {} centred at ({:.3}, {:.3}, {:.3}) m, {:.3} m away",
            self.key, c[0], c[1], c[2], self.distance
        )
    }
}

fn nearest_text(nearest: &Option<Nearest>) -> String {
    match nearest {
        Some(n) => n.to_string(),
        None => "no cube of the space can be a start or a goal".to_string(),
    }
}

fn blocked_text(location: &Location, key: &GridKey, blocked: &Blocked, model: &CostModel) -> String {
    let what = match location {
        Location::Point(_) => format!("{location} falls in cube {key}, which {blocked}"),
        Location::Key(_) => format!("{location} {blocked}"),
    };
    match blocked {
        Blocked::BelowThreshold { .. } | Blocked::ZeroDexterity | Blocked::PenaltyOverflow { .. } => {
            format!("{what} (cost model {model})")
        }
        Blocked::NotInWorkspace | Blocked::NotAllowed => what,
    }
}

/// Why a start or goal cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EndpointError {
    /// A coordinate is NaN or infinite.
    #[error("{location} is not finite")]
    NonFinite {
        /// The location given.
        location: Location,
    },
    /// The space has no cubes at all.
    #[error("{location} cannot be used: the dexterity space has no cubes")]
    EmptySpace {
        /// The location given.
        location: Location,
    },
    /// The location is outside the box of the space's cubes.
    #[error(
        "{location} lies outside the dexterity space (cubes {min} to {max}); {}",
        nearest_text(.nearest)
    )]
    OutsideBounds {
        /// The location given.
        location: Location,
        /// Smallest key of the space's cubes (component-wise).
        min: GridKey,
        /// Largest key of the space's cubes (component-wise).
        max: GridKey,
        /// The nearest usable cube, if any.
        nearest: Option<Nearest>,
    },
    /// The location's cube is inside the box but cannot be entered.
    #[error("{}; {}", blocked_text(.location, .key, .blocked, .model), nearest_text(.nearest))]
    NotTraversable {
        /// The location given.
        location: Location,
        /// The cube it falls in.
        key: GridKey,
        /// Why the cube cannot be entered.
        blocked: Blocked,
        /// The cost model in force.
        model: CostModel,
        /// The nearest usable cube, if any.
        nearest: Option<Nearest>,
    },
}

impl EndpointError {
    /// The nearest usable cube the error suggests, if any.
    pub fn nearest(&self) -> Option<&Nearest> {
        match self {
            EndpointError::NonFinite { .. } | EndpointError::EmptySpace { .. } => None,
            EndpointError::OutsideBounds { nearest, .. } | EndpointError::NotTraversable { nearest, .. } => {
                nearest.as_ref()
            }
        }
    }
}

/// The cube usable as a start or a goal (under `cost`: a workspace cube the space allows;
/// endpoints are exempt from the dexterity rule) whose centre is nearest to `point` (m);
/// ties go to the smaller key in lexicographic order. `Ok(None)` when there is none.
///
/// Scans every indexed cube: meant for error reports and snapping, not inner loops.
pub fn nearest_usable<S: DexteritySpace + ?Sized>(
    space: &S,
    point: [f64; 3],
    cost: &CostModel,
) -> Result<Option<Nearest>, PlanError> {
    nearest_by(space, point, cost, true)
}

/// An endpoint moved to a usable cube by [`snap_endpoint`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Snapped {
    /// Start or goal.
    pub role: Endpoint,
    /// The point given (m).
    pub requested: [f64; 3],
    /// The cube the plan uses.
    pub key: GridKey,
    /// Its centre (m).
    pub centre: [f64; 3],
    /// `Some(distance (m) from the point to the centre)` when the point's own cube could
    /// not be used and the endpoint moved to the nearest usable cube; `None` otherwise.
    pub moved: Option<f64>,
}

/// The cube of `point` (m) as [`snap_point`] finds it; when that cube cannot be used
/// (outside the space, not in the workspace, not allowed) the nearest usable cube
/// ([`nearest_usable`]) instead, with the move reported. Still fails on a non-finite
/// point, an empty space, or a space without any usable cube.
pub fn snap_endpoint<S: DexteritySpace + ?Sized>(
    space: &S,
    role: Endpoint,
    point: [f64; 3],
    cost: &CostModel,
) -> Result<Snapped, PlanError> {
    let voxel = space.voxel();
    let centre_of = |key: GridKey| {
        let c = voxel.centre(key);
        [c.x, c.y, c.z]
    };
    match snap_point(space, role, point, cost) {
        Ok(key) => Ok(Snapped {
            role,
            requested: point,
            key,
            centre: centre_of(key),
            moved: None,
        }),
        Err(err) => match err.endpoint().and_then(|(_, e)| e.nearest()) {
            Some(n) => Ok(Snapped {
                role,
                requested: point,
                key: n.key,
                centre: n.centre,
                moved: Some(n.distance),
            }),
            None => Err(err),
        },
    }
}

/// The traversable cube (under `cost`) whose centre is nearest to `point` (m); ties go to
/// the smaller key in lexicographic order. `Ok(None)` when no cube is traversable.
///
/// Scans every indexed cube: meant for error reports, not inner loops.
pub fn nearest_traversable<S: DexteritySpace + ?Sized>(
    space: &S,
    point: [f64; 3],
    cost: &CostModel,
) -> Result<Option<Nearest>, PlanError> {
    nearest_by(space, point, cost, false)
}

fn nearest_by<S: DexteritySpace + ?Sized>(
    space: &S,
    point: [f64; 3],
    cost: &CostModel,
    endpoint: bool,
) -> Result<Option<Nearest>, PlanError> {
    check_space(space, cost)?;
    let voxel = space.voxel();
    let mut best: Option<Nearest> = None;
    for n in 0..space.cube_count() {
        let status = if endpoint {
            endpoint_status(space, cost, n)?
        } else {
            cube_status(space, cost, n)?
        };
        if status.is_err() {
            continue;
        }
        let key = space.cube_key(n);
        let c = voxel.centre(key);
        let centre = [c.x, c.y, c.z];
        let distance =
            ((centre[0] - point[0]).powi(2) + (centre[1] - point[1]).powi(2) + (centre[2] - point[2]).powi(2)).sqrt();
        if best.is_none_or(|b| distance < b.distance || (distance == b.distance && key < b.key)) {
            best = Some(Nearest { key, centre, distance });
        }
    }
    Ok(best)
}

/// The cube containing `point` (m), by the lattice's one rule
/// ([`crate::grid::VoxelSize::key_at_point`]: a point on a face between two cubes goes to
/// the cube on the + side). Fails, naming the point and the nearest usable cube with its
/// distance ([`nearest_usable`]), when the point is not finite, lies outside the space's
/// cubes, or falls in a cube that cannot be an endpoint (not in the workspace, not
/// allowed; endpoints are exempt from the dexterity rule).
pub fn snap_point<S: DexteritySpace + ?Sized>(
    space: &S,
    role: Endpoint,
    point: [f64; 3],
    cost: &CostModel,
) -> Result<GridKey, PlanError> {
    check_space(space, cost)?;
    let location = Location::Point(point);
    if point.iter().any(|v| !v.is_finite()) {
        return Err(PlanError::Endpoint {
            role,
            error: Box::new(EndpointError::NonFinite { location }),
        });
    }
    let key = space.voxel().key_at_point(&Vector3::from(point));
    check_key(space, role, key, location, cost)
}

/// Checks that cube `key` is a cube of the space usable as an endpoint under `cost`.
pub(crate) fn check_endpoint_key<S: DexteritySpace + ?Sized>(
    space: &S,
    role: Endpoint,
    key: GridKey,
    cost: &CostModel,
) -> Result<GridKey, PlanError> {
    check_space(space, cost)?;
    check_key(space, role, key, Location::Key(key), cost)
}

fn endpoint_error(role: Endpoint, error: EndpointError) -> PlanError {
    PlanError::Endpoint {
        role,
        error: Box::new(error),
    }
}

fn check_key<S: DexteritySpace + ?Sized>(
    space: &S,
    role: Endpoint,
    key: GridKey,
    location: Location,
    cost: &CostModel,
) -> Result<GridKey, PlanError> {
    let position = location.position(space.voxel());
    // A point beyond the i32 range of keys saturates onto the range's edge: it is outside.
    let in_range = match location {
        Location::Point(p) => p.iter().all(|x| (x / space.voxel().get()).abs() < f64::from(i32::MAX)),
        Location::Key(_) => true,
    };
    let index = space.cube_index(key).filter(|_| in_range);
    let blocked = match index {
        Some(n) => match endpoint_status(space, cost, n)? {
            Ok(_) => return Ok(key),
            Err(blocked) => blocked,
        },
        None => {
            let Some((min, max)) = key_bounds(space) else {
                return Err(endpoint_error(role, EndpointError::EmptySpace { location }));
            };
            let inside = (min.i..=max.i).contains(&key.i)
                && (min.j..=max.j).contains(&key.j)
                && (min.k..=max.k).contains(&key.k);
            if !inside || !in_range {
                let nearest = nearest_usable(space, position, cost)?;
                return Err(endpoint_error(
                    role,
                    EndpointError::OutsideBounds {
                        location,
                        min,
                        max,
                        nearest,
                    },
                ));
            }
            Blocked::NotInWorkspace
        }
    };
    let nearest = nearest_usable(space, position, cost)?;
    Err(endpoint_error(
        role,
        EndpointError::NotTraversable {
            location,
            key,
            blocked,
            model: *cost,
            nearest,
        },
    ))
}
