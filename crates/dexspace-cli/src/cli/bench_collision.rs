//! `bench collision`: self-collision checks timed at seeded random configurations
//! (ns per configuration and per link pair), and the shape-pair distances (ns per
//! call). Results are checked while timing: the broad phase must give the answer
//! of the plain all-pairs check at every configuration, and each distance must be
//! symmetric.

use super::args::RobotArgs;
use super::collision::{MatrixArgs, build_matrix, geometry};
use crate::cli::out;
use anyhow::{Result, bail};
use dexspace::collision::{
    Checker, CollisionMatrix, CollisionMode, RobotGeometry, Scene, Scratch, Shape, distance, self_clearance,
    self_collision,
};
use dexspace::math::{Pose, Real, Translation3, UnitQuaternion, Vector3};
use dexspace::model::Model;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

/// Two clearances agree within this (m): the broad phase skips only pairs whose
/// bound is no nearer, up to rounding.
const CLEARANCE_AGREEMENT: Real = 1e-12;
/// Placed shape pairs per kind in the distance table.
const SHAPE_CASES: usize = 2000;
/// Vertices of the large hull in the distance table.
const BALL_POINTS: usize = 500;
/// Spread of the shape-pair positions (m).
const SHAPE_SPREAD: Real = 1.0;

#[derive(Debug, clap::Args)]
pub(crate) struct BenchCollisionCmd {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    matrix: MatrixArgs,
    /// Random configurations timed.
    #[arg(long, default_value_t = 20_000)]
    configs: usize,
    /// Seed of the random configurations.
    #[arg(long = "q-seed", default_value_t = 1)]
    q_seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Figures {
    robot: String,
    links: usize,
    pairs_checked: usize,
    configs: usize,
    in_collision: usize,
    /// FK and world poses of every body.
    place_ns_per_config: f64,
    /// Place, then the first colliding pair (broad phase).
    collision_ns_per_config: f64,
    /// Place, then the clearance over the checked pairs (broad phase).
    clearance_ns_per_config: f64,
    /// The narrow phase alone over every checked pair.
    narrow_ns_per_pair: f64,
    /// The maps' lazy test (`Checker::is_free`: links placed from the base,
    /// body poses only where a bounding sphere does not decide).
    free_ns_per_config: f64,
    /// Configurations where the broad phase changed an answer (must be 0).
    mismatches: usize,
    /// Configurations where the lazy test disagrees with place + first colliding
    /// pair (must be 0).
    free_mismatches: usize,
    shape_pairs: Vec<ShapeFigure>,
}

#[derive(Debug, Serialize)]
struct ShapeFigure {
    pair: &'static str,
    ns_per_call: f64,
    asymmetric: usize,
}

fn per(elapsed: std::time::Duration, n: usize) -> f64 {
    elapsed.as_secs_f64() * 1e9 / n.max(1) as f64
}

impl BenchCollisionCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load_healthy()?;
        let Some(g) = geometry(&self.robot, &model)? else {
            bail!(
                "{}: the robot file has no collision geometry",
                dexspace::text::terminal_safe(&self.robot.robot)
            );
        };
        if self.configs == 0 {
            bail!("--configs 0: give at least one configuration");
        }
        let matrix = build_matrix(&g, &self.matrix)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.q_seed);
        let qs: Vec<Vec<Real>> = (0..self.configs)
            .map(|_| {
                model
                    .joints()
                    .iter()
                    .map(|j| rng.random_range(j.limits.lower..=j.limits.upper))
                    .collect()
            })
            .collect();
        let mut f = time_robot(&g, &model, &matrix, &qs);
        f.shape_pairs = time_shapes(&mut rng);
        let bad = f.mismatches > 0 || f.free_mismatches > 0 || f.shape_pairs.iter().any(|s| s.asymmetric > 0);
        if self.json {
            out::json(&f, false)?;
        } else {
            print_figures(&f);
        }
        Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
    }
}

fn time_robot(g: &RobotGeometry, model: &Model, matrix: &CollisionMatrix, qs: &[Vec<Real>]) -> Figures {
    let mut sc = Scratch::new(g);
    let clock = Instant::now();
    for q in qs {
        sc.place(g, model, q);
        black_box(sc.frames());
    }
    let place = clock.elapsed();
    let clock = Instant::now();
    let mut in_collision = 0;
    for q in qs {
        sc.place(g, model, q);
        in_collision += usize::from(self_collision(g, matrix, &sc).is_some());
    }
    let collision = clock.elapsed();
    let clock = Instant::now();
    let mut clearances = Vec::with_capacity(qs.len());
    for q in qs {
        sc.place(g, model, q);
        clearances.push(self_clearance(g, matrix, &sc).0);
    }
    let clearance = clock.elapsed();
    // The narrow phase over every pair, timed after placing; and the check.
    let (mut narrow, mut mismatches) = (std::time::Duration::ZERO, 0);
    for (q, broad) in qs.iter().zip(&clearances) {
        sc.place(g, model, q);
        let clock = Instant::now();
        let all = matrix
            .enabled()
            .iter()
            .map(|&(a, b)| sc.link_gap(g, a, b))
            .fold(Real::INFINITY, Real::min);
        narrow += clock.elapsed();
        let collides = self_collision(g, matrix, &sc).is_some();
        if (all - broad).abs() > CLEARANCE_AGREEMENT && all.is_finite() || collides != (all <= 0.0) {
            mismatches += 1;
        }
    }
    let (free, free_mismatches) = time_free(g, model, matrix, qs);
    Figures {
        robot: model.name().to_string(),
        links: g.links().len(),
        pairs_checked: matrix.enabled().len(),
        configs: qs.len(),
        in_collision,
        place_ns_per_config: per(place, qs.len()),
        collision_ns_per_config: per(collision, qs.len()),
        clearance_ns_per_config: per(clearance, qs.len()),
        narrow_ns_per_pair: per(narrow, qs.len() * matrix.enabled().len()),
        free_ns_per_config: per(free, qs.len()),
        mismatches,
        free_mismatches,
        shape_pairs: Vec::new(),
    }
}

/// Times `Checker::is_free` (self pairs only, as here) over `qs`, and counts the
/// configurations where it disagrees with `self_collision` after a full place.
fn time_free(
    g: &RobotGeometry,
    model: &Model,
    matrix: &CollisionMatrix,
    qs: &[Vec<Real>],
) -> (std::time::Duration, usize) {
    let checker = Checker::new(
        model,
        Some(g.clone()),
        Some(matrix.clone()),
        Scene::default(),
        CollisionMode::SelfOnly,
    );
    let Ok(Some(checker)) = checker else {
        return (std::time::Duration::ZERO, 0);
    };
    let mut sc = checker.scratch();
    let clock = Instant::now();
    for q in qs {
        black_box(checker.is_free(&mut sc, model, q));
    }
    let elapsed = clock.elapsed();
    let mut exact = Scratch::new(g);
    let mismatches = qs
        .iter()
        .filter(|q| {
            exact.place(g, model, q);
            checker.is_free(&mut sc, model, q) != self_collision(g, matrix, &exact).is_none()
        })
        .count();
    (elapsed, mismatches)
}

fn random_pose(rng: &mut Xoshiro256PlusPlus) -> Pose {
    let mut c = || rng.random_range(-1.0..1.0);
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(c(), c(), c(), c()));
    let t = Vector3::new(c(), c(), c()) * SHAPE_SPREAD;
    Pose::from_parts(Translation3::from(t), q.to_rotation_matrix())
}

fn time_shapes(rng: &mut Xoshiro256PlusPlus) -> Vec<ShapeFigure> {
    let hull: Vec<Vector3<Real>> = (0..12)
        .map(|_| {
            Vector3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            )
        })
        .collect();
    // 500 points on a sphere: every one a hull vertex (a mesh-sized hull).
    let ball: Vec<Vector3<Real>> = (0..BALL_POINTS)
        .map(|_| {
            let v = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            v.normalize() * 0.2
        })
        .collect();
    let shapes = |kind: &str| -> Shape {
        match kind {
            "capsule" => Shape::capsule(0.05, 0.4),
            "sphere" => Shape::sphere(0.1),
            "box" => Shape::cuboid(Vector3::new(0.2, 0.3, 0.1)),
            "cylinder" => Shape::cylinder(0.1, 0.3),
            "ball" => Shape::convex(&ball),
            _ => Shape::convex(&hull),
        }
        .expect("fixed, valid dimensions")
    };
    let pairs: [(&'static str, &str, &str); 7] = [
        ("capsule-capsule", "capsule", "capsule"),
        ("sphere-box", "sphere", "box"),
        ("capsule-box (GJK)", "capsule", "box"),
        ("box-box (GJK)", "box", "box"),
        ("cylinder-cylinder (GJK)", "cylinder", "cylinder"),
        ("hull12-capsule (GJK)", "hull", "capsule"),
        ("hull500-capsule (GJK)", "ball", "capsule"),
    ];
    let mut out = Vec::new();
    for (name, ka, kb) in pairs {
        let (a, b) = (shapes(ka), shapes(kb));
        let poses: Vec<(Pose, Pose)> = (0..SHAPE_CASES).map(|_| (random_pose(rng), random_pose(rng))).collect();
        let clock = Instant::now();
        let mut sum = 0.0;
        for (pa, pb) in &poses {
            sum += distance(&a, pa, &b, pb);
        }
        let elapsed = clock.elapsed();
        black_box(sum);
        let asymmetric = poses
            .iter()
            .filter(|(pa, pb)| (distance(&a, pa, &b, pb) - distance(&b, pb, &a, pa)).abs() > 1e-9)
            .count();
        out.push(ShapeFigure {
            pair: name,
            ns_per_call: per(elapsed, poses.len()),
            asymmetric,
        });
    }
    out
}

fn print_figures(f: &Figures) {
    outln!(
        "robot            {} ({} links with geometry, {} pairs checked)",
        dexspace::text::terminal_safe(&f.robot),
        f.links,
        f.pairs_checked
    );
    outln!("configurations   {} ({} in self-collision)", f.configs, f.in_collision);
    outln!(
        "place            {:>9.0} ns per configuration (FK and body poses)",
        f.place_ns_per_config
    );
    outln!(
        "collision        {:>9.0} ns per configuration (place + first colliding pair)",
        f.collision_ns_per_config
    );
    outln!(
        "clearance        {:>9.0} ns per configuration (place + minimum distance)",
        f.clearance_ns_per_config
    );
    outln!(
        "narrow phase     {:>9.1} ns per link pair (no broad phase)",
        f.narrow_ns_per_pair
    );
    outln!(
        "free test        {:>9.0} ns per configuration (the maps' lazy test, Checker::is_free)",
        f.free_ns_per_config
    );
    outln!(
        "checks           {} broad-phase mismatches, {} lazy-test mismatches",
        f.mismatches,
        f.free_mismatches
    );
    outln!();
    outln!("{:<26} {:>12} {:>11}", "shape pair", "ns per call", "asymmetric");
    for s in &f.shape_pairs {
        outln!("{:<26} {:>12.1} {:>11}", s.pair, s.ns_per_call, s.asymmetric);
    }
}
