//! The dexterity map (issue "Dexterity space", docs/conventions.md §4–§5) against arms whose
//! dexterity is known exactly: a Cartesian gantry (three prismatic joints along the
//! world axes) carrying a spherical wrist of three, two or one revolute joints.
//!
//! The gantry's tool position is `(q3, -q2, q1)` and the wrist only turns the tool,
//! so a cube centre is reachable exactly when it lies inside the prismatic box, and
//! there the reachable attitudes are those the wrist can produce:
//! - 3-DOF wrist (Z-Y-Z, ±180°): every rotation, so `D = 1`;
//! - 2-DOF wrist: `R = Rx(θ)·Ry(φ)` (world axes), i.e. exactly the rotations with
//!   `R[0][1] = 0` (row 0 of `R` is `(cos φ, 0, sin φ)`);
//! - 1-DOF wrist: `R = Rx(θ)`, i.e. exactly the rotations with `R·e_x = e_x`.
//!
//! The expected bitsets are counted by a loop over the Euler grid written here from
//! the documented convention (`Rz(α)·Ry(β)·Rx(γ)`, α outermost), not by the map code.
use crate::common;

use common::in_pool;
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::mapfile;
use dexspace::dexterity::{self, DexterityMap, MAP_FORMAT_VERSION, MapEffort, MapHeader, MapSettings, NoProgress};
use dexspace::fault::{expand_configuration, lock_one};
use dexspace::grid::{GridKey, VoxelSize};
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Translation3};
use dexspace::model::builtin::paper_7r;
use dexspace::model::{JointKind, Model, file::parse_toml};
use nalgebra::{Matrix3, Vector3};

/// Half-range of each gantry axis (m). With a 1 m voxel the workspace cubes have
/// keys -2..=2 on each axis: centres with every |coordinate| ≤ 1 m are inside the
/// box, centres with a coordinate at ±2 m are outside it (D = 0 exactly).
const GANTRY_HALF_RANGE: f64 = 1.6;

/// The gantry (z, then -y, then x in modified DH) followed by `wrist` revolute joints
/// whose axes meet at the tool point. At q = 0 frame 3 is `R3 = Rz(180°)·Ry(-90°)`
/// (columns (0,0,1), (0,-1,0), (1,0,0)); the first wrist axis is frame 3's z, the
/// world x axis. The tool frame is rotated so that the 1- and 2-DOF wrists give the
/// world-axis rotations named in the module docs (derivation beside each case).
fn gantry(wrist: usize) -> Model {
    let r = GANTRY_HALF_RANGE;
    let mut text = common::gantry_text(&format!("gantry-wrist{wrist}"), r);
    // Z-Y-Z wrist in modified DH: alpha 0, -90, +90 between consecutive axes.
    for (n, alpha) in [0.0, -90.0, 90.0].iter().take(wrist).enumerate() {
        text += &format!(
            "[[joints]]\nname = \"w{}\"\na = 0.0\nalpha = {alpha}\nd = 0.0\ntheta = 0.0\n",
            n + 1
        );
    }
    match wrist {
        // R = R3·Rz(q4)·Rt with Rt = R3ᵀ = R3 = rpy(0, -90, 180): R = Rx_world(q4).
        1 => text += "[tool]\nrpy = [0, -90, 180]\n",
        // R = R3·Rz(q4)·Rx(-90°)·Rz(q5)·Rt = R3·Rz(q4)·Ry(q5)·Rx(-90°)·Rt; with
        // Rt = Rx(90°)·R3ᵀ = rpy(-90, 0, -90): R = Rx_world(q4)·Ry_world(-q5).
        2 => text += "[tool]\nrpy = [-90, 0, -90]\n",
        _ => {}
    }
    parse_toml(&text, "gantry test robot").unwrap()
}

fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The Euler grid of step `step_deg`, rebuilt here from the documented convention.
fn euler_grid_reference(step_deg: f64) -> Vec<Matrix3<f64>> {
    let n = (360.0 / step_deg).round() as usize;
    let angle = |k: usize| (k as f64 * step_deg).to_radians();
    let mut out = Vec::with_capacity(n * n * n);
    for ia in 0..n {
        for ib in 0..n {
            for ig in 0..n {
                out.push(rz(angle(ia)) * ry(angle(ib)) * rx(angle(ig)));
            }
        }
    }
    out
}

/// Numerical IK.
fn settings(voxel: f64, attitudes: &str, samples: usize, seed: u64, effort: MapEffort) -> MapSettings {
    common::sampled_settings(voxel, attitudes, samples, seed, effort, dexspace::ik::IkMethod::Numeric)
}

fn build(model: &Model, s: &MapSettings) -> DexterityMap {
    dexterity::build(model, s, &NoProgress).unwrap()
}

fn bit(map: &DexterityMap, n: usize, a: usize) -> bool {
    map.cell_bits(n)[a / 64] >> (a % 64) & 1 == 1
}

fn inside_gantry(key: GridKey, voxel: f64) -> bool {
    [key.i, key.j, key.k]
        .iter()
        .all(|&c| (c as f64 * voxel).abs() <= GANTRY_HALF_RANGE)
}

/// Checks every cube of a gantry map against `reachable(attitude)`: cubes inside the
/// prismatic box reach exactly those attitudes, cubes outside reach none.
fn check_gantry_map(map: &DexterityMap, reachable: &[bool]) {
    assert_eq!(map.attitude_count(), reachable.len());
    let expected_inside = reachable.iter().filter(|&&r| r).count();
    // Keys -2..=2 on each axis (a corner cube holds only 1/32³ of the box, so it
    // may get no Monte Carlo sample; the 27 interior cubes always do).
    let mut inside = 0;
    for (n, cell) in map.cells().iter().enumerate() {
        let key = cell.key;
        assert!(
            [key.i, key.j, key.k].iter().all(|c| c.abs() <= 2),
            "cube {key} outside the sampled box"
        );
        if inside_gantry(key, map.voxel()) {
            inside += 1;
            let wrong: Vec<usize> = (0..reachable.len())
                .filter(|&a| bit(map, n, a) != reachable[a])
                .collect();
            assert!(
                wrong.is_empty(),
                "cube {key}: attitudes {wrong:?} disagree with the wrist's reachable set"
            );
            assert_eq!(cell.reached as usize, expected_inside);
            let d = map.dexterity(key).unwrap();
            assert!(
                (d - expected_inside as f64 / reachable.len() as f64).abs() < 1e-15,
                "cube {key}: D = {d}"
            );
        } else {
            assert_eq!(
                cell.reached, 0,
                "cube {key} lies outside the prismatic range but reaches attitudes"
            );
        }
    }
    assert_eq!(inside, 27);
}

#[test]
fn gantry_geometry_matches_the_hand_derivation() {
    // Tool position (q3, -q2, q1) and the wrists' world-axis rotations, by FK.
    let q_lin = [0.3, -0.7, 1.1];
    for wrist in 0..=3 {
        let arm = gantry(wrist);
        assert_eq!(arm.dof(), 3 + wrist);
        let mut q = q_lin.to_vec();
        q.resize(3 + wrist, 0.0);
        let p = tool_pose(&arm, &q).translation.vector;
        assert!((p - Vector3::new(1.1, 0.7, 0.3)).norm() < 1e-12, "wrist {wrist}: {p}");
    }
    let (t, f) = (0.4, -1.2);
    let r1 = *tool_pose(&gantry(1), &[0.0, 0.0, 0.0, t]).rotation.matrix();
    assert!((r1 - rx(t)).norm() < 1e-12, "1-DOF wrist: {r1}");
    let r2 = *tool_pose(&gantry(2), &[0.0, 0.0, 0.0, t, f]).rotation.matrix();
    assert!((r2 - rx(t) * ry(-f)).norm() < 1e-12, "2-DOF wrist: {r2}");
}

#[test]
fn euler_grid_order_is_the_documented_one() {
    for step in [72.0, 90.0, 120.0] {
        let set = AttitudeSet::euler_grid(step).unwrap();
        let reference = euler_grid_reference(step);
        assert_eq!(set.len(), reference.len());
        for (a, r) in set.rotations().iter().zip(&reference) {
            assert!((a.matrix() - r).norm() < 1e-12);
        }
    }
}

#[test]
fn full_spherical_wrist_reaches_every_attitude_inside_the_gantry() {
    let arm = gantry(3);
    let s = settings(1.0, "euler:72", 20_000, 7, MapEffort::Fast);
    let map = build(&arm, &s);
    check_gantry_map(&map, &[true; 125]);
    assert_eq!(map.reachable_cells(), 27);
    assert!((map.mean_dexterity() - 27.0 / map.len() as f64).abs() < 1e-12);
}

#[test]
fn two_axis_wrist_reaches_exactly_the_rotations_rx_ry() {
    let arm = gantry(2);
    for step in [72.0, 90.0] {
        // R = Rx(θ)·Ry(φ)  ⟺  R[0][1] = 0.
        let reachable: Vec<bool> = euler_grid_reference(step)
            .iter()
            .map(|r| r[(0, 1)].abs() < 1e-9)
            .collect();
        let count = reachable.iter().filter(|&&r| r).count();
        // α = 0 with β = 0 or γ = 0 always qualifies: 2n - 1 triples at least.
        let n = (360.0 / step).round() as usize;
        assert!(count >= 2 * n - 1 && count < n * n * n, "step {step}: {count}");
        let map = build(
            &arm,
            &settings(1.0, &format!("euler:{step}"), 20_000, 3, MapEffort::Fast),
        );
        check_gantry_map(&map, &reachable);
    }
}

#[test]
fn one_axis_wrist_reaches_exactly_the_rotations_about_x() {
    let arm = gantry(1);
    for (step, by_hand) in [(72.0, 5), (90.0, 8), (120.0, 3)] {
        // R·e_x = (cos α cos β, sin α cos β, -sin β) = e_x  ⟺  (α, β) = (0, 0) or (180°, 180°):
        // n attitudes (any γ), doubled when 180° is on the grid.
        let reachable: Vec<bool> = euler_grid_reference(step)
            .iter()
            .map(|r| (r.column(0) - Vector3::x()).norm() < 1e-9)
            .collect();
        assert_eq!(reachable.iter().filter(|&&r| r).count(), by_hand, "step {step}");
        let map = build(
            &arm,
            &settings(1.0, &format!("euler:{step}"), 20_000, 5, MapEffort::Fast),
        );
        check_gantry_map(&map, &reachable);
        let interior = map.dexterity(GridKey::new(0, 0, 0)).unwrap();
        assert!((interior - by_hand as f64 / reachable.len() as f64).abs() < 1e-15);
    }
}

#[test]
fn exhaustive_mode_agrees_on_the_gantry_and_audit_finds_nothing() {
    let arm = gantry(2);
    let reachable: Vec<bool> = euler_grid_reference(120.0)
        .iter()
        .map(|r| r[(0, 1)].abs() < 1e-9)
        .collect();
    let s = settings(1.0, "euler:120", 20_000, 11, MapEffort::Exhaustive);
    let map = build(&arm, &s);
    check_gantry_map(&map, &reachable);
    assert_eq!(map.header().effort, MapEffort::Exhaustive);

    let full = gantry(3);
    let s = settings(1.0, "euler:120", 20_000, 11, MapEffort::Fast);
    let map = build(&full, &s);
    let audit = dexterity::audit(&full, &map, &s, 125, 50).unwrap();
    assert_eq!(audit.cubes, map.len());
    assert_eq!(audit.queries, map.len() * 27);
    assert_eq!(audit.map_reached, 27 * 27);
    assert_eq!(audit.missed, 0);
    assert_eq!(audit.false_negative_rate, 0.0);
}

fn paper_locked_6() -> Model {
    lock_one(&paper_7r(), 5, 149f64.to_radians()).unwrap()
}

#[test]
fn healthy_paper_arm_reaches_every_attitude_the_locked_arm_reaches() {
    // Locking a joint only removes configurations: at the same cube centre, every
    // attitude the locked arm reaches the healthy arm reaches too, so D(healthy) ≥
    // D(locked) without exception.
    let s = settings(2.0, "euler:120", 20_000, 1, MapEffort::Fast);
    let arm = paper_7r();
    let locked_arm = paper_locked_6();
    let healthy = build(&arm, &s);
    let locked = build(&locked_arm, &s);
    let (mut common, mut locked_pairs, mut lost, mut lower_d) = (0, 0, Vec::new(), Vec::new());
    for (n, cell) in locked.cells().iter().enumerate() {
        let Some(h) = healthy.cell_index(cell.key) else {
            continue;
        };
        common += 1;
        locked_pairs += cell.reached as usize;
        for a in 0..locked.attitude_count() {
            if bit(&locked, n, a) && !bit(&healthy, h, a) {
                lost.push((cell.key, a));
            }
        }
        if healthy.cell_dexterity(h) + 1e-12 < locked.cell_dexterity(n) {
            lower_d.push(cell.key);
        }
    }
    assert!(
        common > 500 && locked_pairs > 5_000,
        "{common} common cubes, {locked_pairs} locked pairs"
    );
    assert!(lower_d.is_empty(), "healthy D below locked D at {lower_d:?}");
    // Attitude by attitude the fast healthy map has a few false negatives at the
    // workspace border (10 of 8979 pairs for this seed): each is a real miss, since
    // the locked arm's solution with joint 6 at 149° is a healthy solution.
    assert!(
        lost.len() * 200 <= locked_pairs,
        "{} of {locked_pairs} pairs lost: {lost:?}",
        lost.len()
    );
    let attitudes = AttitudeSet::parse("euler:120").unwrap();
    let mut solver = IkSolver::new(&locked_arm);
    let options = IkOptions {
        random_restarts: 300,
        ..IkOptions::default()
    };
    for &(key, a) in &lost {
        let target = Pose::from_parts(Translation3::from(locked.centre(key)), attitudes.rotations()[a]);
        let sol = solver.solve_seeded(&target, &[], &options, 5).unwrap();
        assert!(
            sol.converged,
            "cube {key} attitude {a}: the locked map's bit is not reproduced"
        );
        let healthy_q = expand_configuration(&locked_arm, &sol.q);
        assert_eq!(healthy_q.len(), 7);
        assert!((healthy_q[5] - 149f64.to_radians()).abs() < 1e-12);
        let reached = tool_pose(&arm, &healthy_q);
        assert!((reached.translation.vector - target.translation.vector).norm() < 1e-5);
        assert!((reached.rotation.matrix() - target.rotation.matrix()).norm() < 1e-5);
    }
    // The locked workspace lies inside the healthy one (up to Monte Carlo misses).
    let outside = locked
        .cells()
        .iter()
        .filter(|c| healthy.cell_index(c.key).is_none())
        .count();
    assert!(
        outside * 20 < locked.len(),
        "{outside} locked cubes missing from the healthy map"
    );
}

#[test]
fn same_settings_same_map_whatever_the_thread_count() {
    let arm = paper_locked_6();
    let s = settings(2.0, "uniform:27", 20_000, 9, MapEffort::Fast);
    let one = in_pool(1, || build(&arm, &s));
    let two = in_pool(2, || build(&arm, &s));
    assert_eq!(one.header(), two.header());
    assert_eq!(one.cells(), two.cells());
    for n in 0..one.len() {
        assert_eq!(one.cell_bits(n), two.cell_bits(n));
    }
    // The query count is a deterministic part of the statistics; only time differs.
    assert_eq!(one.stats().ik_queries, two.stats().ik_queries);
    assert_eq!(one.stats().ik_iterations, two.stats().ik_iterations);
    // The serialised maps are byte-identical: nothing run-dependent is stored.
    assert_eq!(mapfile::to_bytes(&one), mapfile::to_bytes(&two));
    let strip = |m: &DexterityMap| {
        let mut b = mapfile::to_bytes(m);
        b.truncate(b.len() - 8);
        let json_len = u64::from_le_bytes(b[12..20].try_into().unwrap()) as usize;
        let header: serde_json::Value = serde_json::from_slice(&b[20..20 + json_len]).unwrap();
        (header["header"].clone(), b[20 + json_len..].to_vec())
    };
    assert_eq!(strip(&one), strip(&two));
    let other = build(&arm, &settings(2.0, "uniform:27", 20_000, 10, MapEffort::Fast));
    assert_ne!(one.header(), other.header());
    // A changed seed changes the result, not just the recorded seed: other samples
    // land in the cubes, so the per-cube counts differ.
    let counts = |m: &DexterityMap| m.cells().iter().map(|c| (c.key, c.samples)).collect::<Vec<_>>();
    assert_ne!(counts(&one), counts(&other));
}

#[test]
fn exhaustive_reaches_at_least_what_fast_reaches() {
    let arm = paper_locked_6();
    let fast = build(&arm, &settings(3.0, "uniform:8", 20_000, 4, MapEffort::Fast));
    let exhaustive = build(&arm, &settings(3.0, "uniform:8", 20_000, 4, MapEffort::Exhaustive));
    assert_eq!(
        fast.cells().iter().map(|c| c.key).collect::<Vec<_>>(),
        exhaustive.cells().iter().map(|c| c.key).collect::<Vec<_>>()
    );
    let mut only_fast = Vec::new();
    let (mut fast_total, mut exh_total) = (0, 0);
    for n in 0..fast.len() {
        for a in 0..fast.attitude_count() {
            fast_total += bit(&fast, n, a) as usize;
            exh_total += bit(&exhaustive, n, a) as usize;
            if bit(&fast, n, a) && !bit(&exhaustive, n, a) {
                only_fast.push((fast.cells()[n].key, a));
            }
        }
    }
    assert!(only_fast.is_empty(), "reached by the fast map only: {only_fast:?}");
    assert!(exh_total >= fast_total && fast_total > 0);
    eprintln!("fast {fast_total}, exhaustive {exh_total} (cube, attitude) pairs");
}

#[test]
fn audit_rate_is_a_fraction_and_counts_add_up() {
    let arm = paper_locked_6();
    let s = settings(2.0, "euler:120", 20_000, 2, MapEffort::Fast);
    let map = build(&arm, &s);
    let audit = dexterity::audit(&arm, &map, &s, 20, 30).unwrap();
    assert_eq!(audit.cubes, 20);
    assert_eq!(audit.queries, 20 * 27);
    assert!(audit.map_reached + audit.missed <= audit.queries);
    assert!((0.0..=1.0).contains(&audit.false_negative_rate));
    let expected = if audit.map_reached + audit.missed == 0 {
        0.0
    } else {
        audit.missed as f64 / (audit.map_reached + audit.missed) as f64
    };
    assert_eq!(audit.false_negative_rate, expected);
    // The audit refuses a map of another model.
    assert!(dexterity::audit(&paper_7r(), &map, &s, 5, 5).is_err());
}

#[test]
fn header_records_the_settings_and_the_locks() {
    let arm = paper_locked_6();
    let s = settings(2.0, "euler:120", 5_000, 21, MapEffort::Fast);
    let map = build(&arm, &s);
    let h = map.header();
    assert!(h.same_settings(&MapHeader::expected(&arm, &s)));
    // A sampled workspace: every cube has samples, none was added.
    assert_eq!((h.cubes.sampled, h.cubes.added), (map.len(), 0));
    assert_eq!(h.format_version, MAP_FORMAT_VERSION);
    assert_eq!(h.robot, "paper-7r");
    assert_eq!(h.dof, 6);
    assert_eq!(h.locks.len(), 1);
    assert_eq!(h.locks[0].number(), 6);
    assert_eq!(h.locks[0].kind(), JointKind::Revolute);
    assert!((h.locks[0].value() - 149f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        (h.voxel.get(), h.attitude_count, h.samples, h.seed),
        (2.0, 27, 5_000, 21)
    );
    assert_eq!(h.attitudes.to_string(), "euler:120");
    // Cube samples add up to the Monte Carlo count; D = reached / attitudes.
    assert_eq!(map.cells().iter().map(|c| c.samples as usize).sum::<usize>(), 5_000);
    for (n, c) in map.cells().iter().enumerate() {
        let count = (0..27).filter(|&a| bit(&map, n, a)).count();
        assert_eq!(count, c.reached as usize);
        assert_eq!(map.reached(c.key, 26), Some(bit(&map, n, 26)));
        assert_eq!(map.reached(c.key, 27), None);
        let by_hand: Vec<usize> = (0..27).filter(|&a| bit(&map, n, a)).collect();
        assert_eq!(map.reached_attitudes(c.key).unwrap(), by_hand);
        let rotations = map.reached_rotations(c.key).unwrap();
        let expected: Vec<_> = by_hand.iter().map(|&a| s.attitudes.rotations()[a]).collect();
        assert_eq!(rotations, expected);
    }
    let outside = GridKey::new(1000, 0, 0);
    assert_eq!(map.reached_attitudes(outside), None);
    assert_eq!(map.reached_rotations(outside), None);
}

#[test]
fn the_model_a_map_was_built_from_is_rebuilt_from_the_healthy_robot() {
    let arm = paper_locked_6();
    let map = build(&arm, &settings(2.0, "euler:120", 2_000, 4, MapEffort::Fast));
    let rebuilt = map.model_from(&paper_7r()).unwrap();
    assert_eq!(rebuilt.fingerprint(), arm.fingerprint());
    assert_eq!(rebuilt.locks(), arm.locks());
    assert!(map.built_from(&arm) && !map.built_from(&paper_7r()));
    // Another robot: the lock does not fit it or the fingerprint differs.
    let e = map.model_from(&gantry(1)).unwrap_err().to_string();
    assert!(e.contains("joint 6") || e.contains("different robot model"), "{e}");
}

#[test]
fn bad_settings_are_errors() {
    let arm = gantry(1);
    let mut s = settings(1.0, "euler:120", 1_000, 1, MapEffort::Fast);
    // A bad cube side cannot reach the builder: it is refused when parsed.
    for voxel in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = VoxelSize::new(voxel).unwrap_err().to_string();
        assert!(e.contains("voxel"), "{e}");
    }
    s.samples = 0;
    assert!(
        dexterity::build(&arm, &s, &NoProgress)
            .unwrap_err()
            .to_string()
            .contains("samples")
    );
    s.samples = 1_000;
    s.voxel = VoxelSize::new(1e-4).unwrap();
    let e = dexterity::build(&paper_7r(), &s, &NoProgress).unwrap_err().to_string();
    assert!(e.contains("memory"), "{e}");
}

/// With a 0.5 m voxel the gantry box |x|, |y|, |z| ≤ 1.6 m holds exactly the centres
/// with keys -3..=3 on each axis (|±3·0.5| = 1.5 ≤ 1.6 < 2.0), and every sample
/// falls in one of those cubes (1.6 < 3.5·0.5), so the filled workspace is exactly
/// those 7³ cubes and the sampled one a subset of them.
#[test]
fn filled_gantry_workspace_is_exactly_the_cubes_whose_centres_lie_in_the_box() {
    use dexspace::dexterity::WorkspaceMode;
    let arm = gantry(2);
    let base = settings(0.5, "uniform:1", 150, 3, MapEffort::Fast);
    let sampled = build(&arm, &base);
    let filled = build(
        &arm,
        &MapSettings {
            workspace: WorkspaceMode::Filled,
            ..base
        },
    );
    let mut expected = std::collections::BTreeSet::new();
    for i in -3..=3 {
        for j in -3..=3 {
            for k in -3..=3 {
                expected.insert(GridKey::new(i, j, k));
            }
        }
    }
    let got: std::collections::BTreeSet<GridKey> = filled.cells().iter().map(|c| c.key).collect();
    let sampled_keys: std::collections::BTreeSet<GridKey> = sampled.cells().iter().map(|c| c.key).collect();
    assert!(sampled_keys.is_subset(&got));
    assert!(sampled_keys.len() < expected.len(), "150 samples cannot hit 343 cubes");
    assert_eq!(got, expected);
    assert_eq!(filled.header().workspace, WorkspaceMode::Filled);
    assert_eq!(filled.header().cubes.sampled, sampled_keys.len());
    assert_eq!(filled.header().cubes.added, 343 - sampled_keys.len());
    assert_eq!(filled.interior_holes(), 0);
}
