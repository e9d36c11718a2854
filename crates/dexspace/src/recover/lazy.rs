//! [`LazySpace`]: a dexterity space whose cubes are decided on first use and cached,
//! behind the planner's [`DexteritySpace`] trait, so a search pays only for the cubes
//! it looks at.

use crate::attitude::AttitudeSet;
use crate::dexterity::{MapSettings, mix};
use crate::grid::{GridKey, VoxelGrid, VoxelSize};
use crate::ik::analytic::AnalyticIk;
use crate::ik::{self, Chosen, IkMethod, IkOptions, IkSolver, SolverUse, TaskMask};
use crate::math::{Real, Rotation3, Vector3, pose};
use crate::model::Model;
use crate::planner::DexteritySpace;
use crate::workspace::max_reach;
use rayon::prelude::*;
use std::cell::{Cell, RefCell};
use std::collections::HashMap;

/// Most cubes a lazy space may index: the planner allocates about 21 bytes per indexed
/// cube per search, so 8 M cubes stay under 200 MB (a 0.1 m voxel over a 10 m arm).
pub const MAX_LAZY_CUBES: usize = 8_000_000;
/// Random LM restarts per (cube, attitude) pair where no analytic solver decides it,
/// after the seed configuration: a reachable pair near the arm converges within a few.
pub const NUMERIC_RESTARTS: usize = 8;
/// Salt of the numeric pairs' random streams (distinct from the map builder's).
const LAZY_SALT: u64 = 0x6c61_7a79_5f64_6578;

/// Why a lazy space cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LazyError {
    /// The reach box holds more cubes than [`MAX_LAZY_CUBES`].
    #[error(
        "voxel {voxel} m: the arm's reach box ({reach:.3} m around the base) holds {cubes} cubes, more than the \
         limit of {limit}; use a larger voxel"
    )]
    TooManyCubes {
        /// The cube side (m).
        voxel: Real,
        /// The reach bound (m).
        reach: Real,
        /// Cubes the box would hold.
        cubes: u128,
        /// [`MAX_LAZY_CUBES`].
        limit: usize,
    },
    /// The solver cannot decide the pairs (`ik analytic` on a chain without a decomposition).
    #[error("ik analytic: {0}")]
    Solver(#[from] ik::SolverUnavailable),
}

/// How a pair (cube centre, attitude) is decided.
// Made once per recovery: boxing the analytic solver would buy nothing.
#[allow(clippy::large_enum_variant)]
enum Decider<'m> {
    /// Exactly, within the joint limits.
    Analytic(AnalyticIk<'m>),
    /// LM from the seed configuration, then [`NUMERIC_RESTARTS`] seeded restarts.
    Numeric { options: IkOptions, seed_q: Vec<Real> },
}

/// One decided cube: which attitudes of the set its centre reaches.
struct Cube {
    reached: Vec<bool>,
    count: usize,
}

/// A dexterity space over a dense box of cubes around the base of `model` (the locked
/// arm), big enough for its reach ([`max_reach`]). A cube's dexterity is the fraction
/// of the attitude set IK reaches at its centre (as in a map, docs/conventions.md §4),
/// decided the first time the planner asks and then cached. A cube is in the workspace
/// when its centre reaches at least one attitude of the set, or when it is one of the
/// cubes [`LazySpace::keep`] names (the start and goal, which hold the arm's real poses).
///
/// Deterministic: each pair is decided independently (analytically, or by LM seeded from
/// the cube's key and the attitude's index), so the answer depends neither on the order
/// in which cubes are asked for nor on the number of threads deciding a cube's attitudes.
pub struct LazySpace<'m> {
    model: &'m Model,
    grid: VoxelGrid,
    rotations: Vec<Rotation3<Real>>,
    decider: Decider<'m>,
    /// The sphere (centre, radius in m) outside which no cube centre can be reached.
    reach: (Vector3<Real>, Real),
    seed: u64,
    kept: Vec<usize>,
    /// The cubes the planner has used (decided here or taken from `known`).
    cubes: RefCell<HashMap<usize, Cube>>,
    /// Cubes decided by an earlier run ([`LazySpace::preload`], recover's cache), not
    /// used yet: kept apart so that the search sees the same undecided cubes.
    known: RefCell<HashMap<usize, Cube>>,
    pairs: Cell<usize>,
    computed: Cell<usize>,
}

impl<'m> LazySpace<'m> {
    /// A lazy space of `model` with cubes of side `voxel` and the pose task's
    /// `attitudes`; `method` picks the deciding solver as a map would ([`ik::choose`]),
    /// `seed_q` is the first LM seed of every numeric pair, `seed` their random streams.
    pub fn new(
        model: &'m Model,
        voxel: VoxelSize,
        attitudes: &AttitudeSet,
        method: IkMethod,
        seed_q: &[Real],
        seed: u64,
    ) -> Result<LazySpace<'m>, LazyError> {
        let base = model.base().translation.vector;
        let (reach, span, cubes) = reach_box(model, voxel);
        let l = voxel.get();
        if cubes > MAX_LAZY_CUBES as u128 {
            return Err(LazyError::TooManyCubes {
                voxel: l,
                reach,
                cubes,
                limit: MAX_LAZY_CUBES,
            });
        }
        let centre = voxel.key_at_point(&base);
        let span = span as i32;
        let min = GridKey::new(centre.i - span, centre.j - span, centre.k - span);
        let max = GridKey::new(centre.i + span, centre.j + span, centre.k + span);
        let grid = VoxelGrid::from_size_keys(voxel, min, max).expect("a box of a few million cubes");
        let options = IkOptions {
            random_restarts: NUMERIC_RESTARTS,
            mask: TaskMask::Full,
            ..MapSettings::default_ik()
        };
        let decider = match ik::choose(model, method, &options, SolverUse::Queries)? {
            Chosen::Analytic(a) => Decider::Analytic(a),
            _ => Decider::Numeric {
                options,
                seed_q: seed_q.to_vec(),
            },
        };
        Ok(LazySpace {
            model,
            grid,
            rotations: attitudes.rotations().to_vec(),
            decider,
            reach: (base, reach),
            seed,
            kept: Vec::new(),
            cubes: RefCell::new(HashMap::new()),
            known: RefCell::new(HashMap::new()),
            pairs: Cell::new(0),
            computed: Cell::new(0),
        })
    }

    /// Keeps cube `key` in the workspace whatever its dexterity (the start and goal of
    /// a recovery: the arm stands there, or will, in a pose of its own).
    pub fn keep(&mut self, key: GridKey) {
        if let Some(n) = self.grid.index_of(key) {
            self.kept.push(n);
        }
    }

    /// Cubes decided so far.
    pub fn decided(&self) -> usize {
        self.cubes.borrow().len()
    }

    /// Cubes decided by this space itself so far (not taken from [`LazySpace::preload`]).
    pub fn computed(&self) -> usize {
        self.computed.get()
    }

    /// The locked arm.
    pub fn model(&self) -> &Model {
        self.model
    }

    /// Attitudes per cube.
    pub fn attitude_count(&self) -> usize {
        self.rotations.len()
    }

    /// A stable 64-bit fingerprint of everything that decides a cube: the locked
    /// arm ([`Model::fingerprint`]), the box, the attitudes (their matrices), the
    /// decider and, for LM, its options, seed configuration and seed. Spaces with the
    /// same fingerprint decide every cube alike (recover's cache keys its entries by it),
    /// so whatever else comes to decide a cube (a collision checker) must join it.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::math::Fnv1a::new();
        h.bytes(b"dexspace-lazy-space-v1:");
        h.bytes(&self.model.fingerprint().to_le_bytes());
        h.f64(self.grid.voxel_size().get());
        for k in [self.grid.min_key(), self.grid.max_key()] {
            for v in [k.i, k.j, k.k] {
                h.bytes(&v.to_le_bytes());
            }
        }
        for r in &self.rotations {
            r.matrix().iter().for_each(|v| h.f64(*v));
        }
        let (base, reach) = self.reach;
        base.iter().chain([reach].iter()).for_each(|v| h.f64(*v));
        match &self.decider {
            Decider::Analytic(_) => h.bytes(b"analytic"),
            Decider::Numeric { options, seed_q } => {
                h.bytes(format!("numeric {options:?}").as_bytes());
                seed_q.iter().for_each(|v| h.f64(*v));
                h.bytes(&self.seed.to_le_bytes());
            }
        }
        h.finish()
    }

    /// Offers cubes decided before by a space of the same [`LazySpace::fingerprint`]:
    /// `(cube index, reached per attitude)`. They are used instead of deciding the
    /// cube again; entries of the wrong size or outside the box are ignored.
    pub fn preload(&mut self, cubes: impl IntoIterator<Item = (usize, Vec<bool>)>) {
        let known = self.known.get_mut();
        for (n, reached) in cubes {
            if n < self.grid.len() && reached.len() == self.rotations.len() {
                let count = reached.iter().filter(|r| **r).count();
                known.insert(n, Cube { reached, count });
            }
        }
    }

    /// Every cube known: decided here or preloaded, `(index, reached)` by index.
    pub fn known_cubes(&self) -> Vec<(usize, Vec<bool>)> {
        let (cubes, known) = (self.cubes.borrow(), self.known.borrow());
        let mut out: Vec<(usize, Vec<bool>)> = cubes
            .iter()
            .chain(known.iter())
            .map(|(n, c)| (*n, c.reached.clone()))
            .collect();
        out.sort_by_key(|(n, _)| *n);
        out
    }

    /// (cube, attitude) pairs decided so far.
    pub fn pairs(&self) -> usize {
        self.pairs.get()
    }

    /// Whether the space decides its pairs analytically.
    pub fn analytic(&self) -> bool {
        matches!(self.decider, Decider::Analytic(_))
    }

    /// The attitudes (`world_from_tool`) the centre of cube `key` reaches, `None` when
    /// the cube is not in the box (decides the cube if it is not decided yet).
    pub fn reached_rotations(&self, key: GridKey) -> Option<Vec<Rotation3<Real>>> {
        let n = self.grid.index_of(key)?;
        Some(self.with_cube(n, |cube| {
            cube.reached
                .iter()
                .zip(&self.rotations)
                .filter(|(r, _)| **r)
                .map(|(_, rotation)| *rotation)
                .collect()
        }))
    }

    fn with_cube<T>(&self, n: usize, read: impl FnOnce(&Cube) -> T) -> T {
        if let Some(cube) = self.cubes.borrow().get(&n) {
            return read(cube);
        }
        let known = self.known.borrow_mut().remove(&n);
        let cube = known.unwrap_or_else(|| {
            self.computed.set(self.computed.get() + 1);
            self.decide(n)
        });
        let out = read(&cube);
        self.cubes.borrow_mut().insert(n, cube);
        out
    }

    /// Decides every attitude at the centre of cube `n`, in parallel over attitudes.
    fn decide(&self, n: usize) -> Cube {
        let key = self.cube_key(n);
        let centre = self.grid.centre(key);
        let (base, reach) = self.reach;
        let reached: Vec<bool> = if (centre - base).norm() > reach {
            vec![false; self.rotations.len()]
        } else {
            self.pairs.set(self.pairs.get() + self.rotations.len());
            let stream = key_stream(self.seed, key);
            match &self.decider {
                Decider::Analytic(a) => self
                    .rotations
                    .par_iter()
                    .map(|r| a.reachable(&pose(centre, *r)))
                    .collect(),
                Decider::Numeric { options, seed_q } => self
                    .rotations
                    .par_iter()
                    .enumerate()
                    .map_init(
                        || IkSolver::new(self.model),
                        |solver, (a, r)| {
                            solver
                                .solve_seeded(
                                    &pose(centre, *r),
                                    &[seed_q.as_slice()],
                                    options,
                                    mix(stream, a as u64, 0),
                                )
                                .is_ok_and(|s| s.converged)
                        },
                    )
                    .collect(),
            }
        };
        let count = reached.iter().filter(|r| **r).count();
        Cube { reached, count }
    }
}

/// The reach bound (m, grown by half a cube's diagonal), the box's half-span in cubes
/// and the cubes the box of a lazy space of `model` with cubes of `voxel` holds.
pub fn reach_box(model: &Model, voxel: VoxelSize) -> (Real, i64, u128) {
    let reach = max_reach(model) + voxel.get() * 3f64.sqrt() / 2.0;
    let span = (reach / voxel.get()).ceil() as i64 + 1;
    (reach, span, (2 * span as u128 + 1).pow(3))
}

/// The random stream of cube `key`'s numeric pairs.
fn key_stream(seed: u64, key: GridKey) -> u64 {
    let pack = |v: i32| v as i64 as u64;
    mix(seed ^ LAZY_SALT, pack(key.i) ^ (pack(key.j) << 21), pack(key.k))
}

impl DexteritySpace for LazySpace<'_> {
    crate::planner::every_cube_of_grid!();

    /// 1 (nothing known yet) for an undecided cube whose centre is within reach.
    fn dexterity_bound(&self, n: usize) -> Option<f64> {
        let (base, reach) = self.reach;
        let centre = self.grid.centre(self.cube_key(n));
        ((centre - base).norm() <= reach && !self.cubes.borrow().contains_key(&n)).then_some(1.0)
    }

    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        let total = self.rotations.len();
        let count = self.with_cube(n, |cube| cube.count);
        (count > 0 || self.kept.contains(&n)).then(|| count as f64 / total as f64)
    }
}
