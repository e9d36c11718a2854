//! What the early link tests inside the IK share (the wrist group's in `wrist.rs`,
//! the arm's in `arm.rs`): the scene with margins shrunk by the placements' bound, a
//! link's test against it, and the tally behind each test's per-cube gate.

use super::checker::{Checker, sphere_apart};
use super::distance::gap_until;
use super::robot::Link;
use super::scene::Obstacle;
use super::shortcut::obstacle_contact;
use crate::math::{Pose, Real};
use nalgebra::Point3;

/// The checker's obstacles, each margin less `slack` (m): a link placed within
/// `slack` of where the full check places it touches one of these only where the full
/// check finds a contact.
pub(crate) fn shrunk_obstacles(checker: &Checker, slack: Real) -> Vec<Obstacle> {
    checker
        .scene()
        .obstacles()
        .iter()
        .map(|o| Obstacle {
            margin: o.margin - slack,
            ..o.clone()
        })
        .collect()
}

/// Whether `link` placed at `frame` (world) touches one of `obstacles` (indices into
/// `scene`): the link's bounding sphere first, then each body's contact test.
pub(crate) fn link_meets(link: &Link, frame: &Pose, obstacles: &[usize], scene: &[Obstacle]) -> bool {
    let (c, r) = link.bound();
    let centre = (frame * Point3::from(c)).coords;
    for o in obstacles.iter().map(|&oi| &scene[oi]) {
        if sphere_apart(&centre, r, o) {
            continue;
        }
        for body in link.bodies() {
            let pose = frame * body.pose;
            let contact = obstacle_contact(&body.shape, &pose, o)
                .unwrap_or_else(|| gap_until(&body.shape, &pose, &o.shape, &o.pose, o.margin) - o.margin <= 0.0);
            if contact {
                return true;
            }
        }
    }
    false
}

/// An early test's tries and blocks over one run of queries (a map's cube).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Tally {
    tests: u32,
    blocks: u32,
}

impl Tally {
    /// Whether to test again: always for the first `trial` tests, then while at least
    /// one test in `ratio` blocked.
    #[inline]
    pub(crate) fn open(&self, trial: u32, ratio: u32) -> bool {
        self.tests < trial || self.blocks * ratio >= self.tests
    }

    /// Counts one test; returns its verdict.
    #[inline]
    pub(crate) fn record(&mut self, blocked: bool) -> bool {
        self.tests += 1;
        self.blocks += u32::from(blocked);
        blocked
    }
}
