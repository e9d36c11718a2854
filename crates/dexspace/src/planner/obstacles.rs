//! A space with the cubes inside a scene's obstacles blocked (issue 24, "Plan";
//! docs/collision.md "Plans").
//!
//! The planner moves the tool through cube centres (the waypoints `follow` tracks), so
//! a cube is blocked when its **centre** lies inside an obstacle grown by the
//! obstacle's margin: the signed gap from the centre point to the obstacle is at most
//! the margin. A cube only partly overlapped stays open (blocking it would close every
//! cube that a wall or the floor touches at 1 m cubes); the trajectory's own checks
//! (`follow --collision`) then keep the links, the tool included, clear of it.

use super::space::DexteritySpace;
use crate::collision::{Scene, Shape, signed_gap};
use crate::grid::{GridKey, VoxelSize};
use crate::math::{Pose, Translation3};

/// `space` with the cubes whose centre lies inside an obstacle of a scene (its margin
/// included) not allowed ([`crate::planner::Blocked::NotAllowed`]).
pub struct ObstacleBlocked<'a, S: DexteritySpace + ?Sized> {
    space: &'a S,
    decided: Decided<'a>,
}

/// When the cubes are decided.
enum Decided<'a> {
    /// Every workspace cube, at construction: the count is known.
    Ahead { blocked: Vec<bool>, count: usize },
    /// Each cube when the planner asks, so a lazy space (recover's) is not made to
    /// decide its every cube's dexterity first.
    OnDemand(&'a Scene),
}

/// Whether the centre of cube `key` lies inside an obstacle of `scene` grown by its margin.
fn centre_blocked(scene: &Scene, voxel: VoxelSize, key: GridKey) -> bool {
    let point = Shape::Sphere { radius: 0.0 };
    let centre = Pose::from_parts(Translation3::from(voxel.centre(key)), Default::default());
    scene
        .obstacles()
        .iter()
        .any(|o| signed_gap(&point, &centre, &o.shape, &o.pose) <= o.margin)
}

impl<'a, S: DexteritySpace + ?Sized> ObstacleBlocked<'a, S> {
    /// The view of `space` with `scene`'s obstacles (world frame = the map's frame).
    /// Every workspace cube is decided here, once.
    pub fn new(space: &'a S, scene: &Scene) -> ObstacleBlocked<'a, S> {
        let voxel = space.voxel();
        let blocked: Vec<bool> = (0..space.cube_count())
            .map(|n| space.cube_dexterity(n).is_some() && centre_blocked(scene, voxel, space.cube_key(n)))
            .collect();
        let count = blocked.iter().filter(|b| **b).count();
        ObstacleBlocked {
            space,
            decided: Decided::Ahead { blocked, count },
        }
    }

    /// The same view deciding each cube only when the planner asks whether it may be
    /// entered (for a space whose cubes are decided lazily); it counts nothing ahead.
    pub fn on_demand(space: &'a S, scene: &'a Scene) -> ObstacleBlocked<'a, S> {
        ObstacleBlocked {
            space,
            decided: Decided::OnDemand(scene),
        }
    }

    /// Workspace cubes blocked by an obstacle; `None` for an [`on_demand`](Self::on_demand) view.
    pub fn blocked(&self) -> Option<usize> {
        match &self.decided {
            Decided::Ahead { count, .. } => Some(*count),
            Decided::OnDemand(_) => None,
        }
    }
}

impl<S: DexteritySpace + ?Sized> DexteritySpace for ObstacleBlocked<'_, S> {
    fn voxel(&self) -> VoxelSize {
        self.space.voxel()
    }
    fn cube_count(&self) -> usize {
        self.space.cube_count()
    }
    fn cube_key(&self, n: usize) -> GridKey {
        self.space.cube_key(n)
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        self.space.cube_index(key)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        self.space.cube_dexterity(n)
    }
    fn dexterity_bound(&self, n: usize) -> Option<f64> {
        self.space.dexterity_bound(n)
    }
    fn cube_allowed(&self, n: usize) -> bool {
        let blocked = match &self.decided {
            Decided::Ahead { blocked, .. } => blocked[n],
            Decided::OnDemand(scene) => centre_blocked(scene, self.space.voxel(), self.space.cube_key(n)),
        };
        !blocked && self.space.cube_allowed(n)
    }
}
