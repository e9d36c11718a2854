//! The local fault-tolerance measures (issue #23 item 2, docs/fault-tolerance.md)
//! against independent sources: the optimally fault-tolerant planar 3R worked by
//! hand, a finite-difference Jacobian, and the identity ρ_i² = [I − J⁺J]_ii with
//! J⁺ from nalgebra's pseudo-inverse of that finite-difference Jacobian, with
//! Σρ_i² = n − m.

use crate::common;

use super::kinematics::finite_difference_jacobian;
use common::random_q;
use dexspace::kinematics::measures::{TaskRows, measures};
use dexspace::math::Real;
use dexspace::model::Model;
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A planar 3R arm in the x-y plane with links `l` (m), joints about z within ±180°.
fn planar_3r(l: [Real; 3]) -> Model {
    let joint = |a: Real| format!("[[joints]]\na = {a}\nalpha = 0.0\nd = 0.0\ntheta = 0.0\nlimits = [-180, 180]\n");
    let text = format!(
        "name = \"planar-3r\"\nconvention = \"modified-dh\"\n{}{}{}[tool]\nxyz = [{}, 0, 0]\n",
        joint(0.0),
        joint(l[0]),
        joint(l[1]),
        l[2]
    );
    dexspace::model::file::parse_toml(&text, "planar 3R").expect("a valid planar 3R arm")
}

/// Roberts & Maciejewski's optimally fault-tolerant planar 3R: links (√3, √3, 1) at
/// (0°, −120°, −150°), position rows x, y. By hand: the joints stand at (0, 0),
/// (√3, 0), (√3/2, −3/2) and the tool at (√3/2, −1/2), so the Jacobian columns
/// z × (tool − joint) are the unit vectors at 60°, −60° and 180°, 120° apart. Then
/// J Jᵀ = (3/2) I and w = 3/2; two columns 120° apart span √3/2, so ρ_i = 1/√3; their
/// Gram matrix [[1, −½], [−½, 1]] has eigenvalues 3/2 and 1/2, so k = 1/√2.
#[test]
fn the_optimally_fault_tolerant_planar_3r_has_equal_relative_manipulability() {
    let s3 = 3f64.sqrt();
    let arm = planar_3r([s3, s3, 1.0]);
    let q: Vec<Real> = [0.0, -120.0, -150.0].iter().map(|d: &Real| d.to_radians()).collect();
    let rows: TaskRows = "x,y".parse().unwrap();
    let m = measures(&arm, &q, &rows);
    for (i, rho) in m.relative_manipulability.iter().enumerate() {
        assert!((rho - 1.0 / s3).abs() < 1e-12, "joint {}: ρ = {rho}", i + 1);
    }
    assert!(
        (m.fault_tolerance - 1.0 / 2f64.sqrt()).abs() < 1e-12,
        "k = {}",
        m.fault_tolerance
    );
    assert!((m.manipulability - 1.5).abs() < 1e-12, "w = {}", m.manipulability);
}

/// w = √det(J Jᵀ) against the Jacobian of central finite differences of the
/// reference FK ([`finite_difference_jacobian`]), on the healthy paper arm, with all
/// six rows and with the position rows.
#[test]
fn manipulability_matches_a_finite_difference_jacobian() {
    use dexspace::kinematics::measures::manipulability;
    let arm = Model::load("paper-7r").unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    for _ in 0..20 {
        let q = random_q(&arm, &mut rng);
        let columns = finite_difference_jacobian(&arm, &q, 1e-6);
        let fd = DMatrix::from_fn(6, q.len(), |r, c| columns[c][r]);
        for (rows, picked) in [("all", vec![0, 1, 2, 3, 4, 5]), ("position", vec![0, 1, 2])] {
            let want = manipulability(&fd.select_rows(&picked));
            let got = measures(&arm, &q, &rows.parse::<TaskRows>().unwrap()).manipulability;
            assert!(
                (got - want).abs() <= 1e-6 * want.max(1.0),
                "{rows}: {got} vs finite differences {want}"
            );
        }
    }
}

/// The rows `picked` of the finite-difference Jacobian of `model` at `q`.
fn fd_rows(model: &Model, q: &[Real], picked: &[usize]) -> DMatrix<Real> {
    let columns = finite_difference_jacobian(model, q, 1e-6);
    DMatrix::from_fn(picked.len(), q.len(), |r, c| columns[c][picked[r]])
}

/// ρ_i² = [I − J⁺J]_ii on random configurations, J⁺ the pseudo-inverse of the
/// finite-difference Jacobian (nalgebra's SVD), and Σ_i ρ_i² = n − m: the paper arm
/// on the position rows (3 × 7, n − m = 4) and the Panda, a 7R, on all six rows
/// (6 × 7, n − m = 1). Tolerances: finite differences carry ~1e-8 relative error.
#[test]
fn relative_manipulability_squared_is_the_null_space_projector_diagonal() {
    let cases = [
        (Model::load("paper-7r").unwrap(), "position", vec![0, 1, 2]),
        (Model::load("panda").unwrap(), "all", vec![0, 1, 2, 3, 4, 5]),
    ];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2023);
    for (arm, rows, picked) in &cases {
        let task: TaskRows = rows.parse().unwrap();
        let n = arm.dof();
        for _ in 0..25 {
            let q = random_q(arm, &mut rng);
            let j = fd_rows(arm, &q, picked);
            let projector = DMatrix::<Real>::identity(n, n) - j.clone().pseudo_inverse(1e-9).unwrap() * &j;
            let m = measures(arm, &q, &task);
            assert!(
                m.manipulability > 1e-3,
                "{}: a random configuration is regular",
                arm.name()
            );
            for (i, rho) in m.relative_manipulability.iter().enumerate() {
                assert!(
                    (rho * rho - projector[(i, i)]).abs() < 1e-6,
                    "{} {rows} joint {}: ρ² = {} vs [I − J⁺J]_ii = {}",
                    arm.name(),
                    i + 1,
                    rho * rho,
                    projector[(i, i)]
                );
            }
            let sum: Real = m.relative_manipulability.iter().map(|r| r * r).sum();
            let want = (n - picked.len()) as Real;
            assert!(
                (sum - want).abs() < 1e-9,
                "{} {rows}: Σρ² = {sum}, n − m = {want}",
                arm.name()
            );
        }
    }
}

/// The shipped robots/planar3r-ft.toml (the fixture of the worked example, with its
/// `optimal` configuration) gives the hand-derived values through `fk --json`.
#[test]
fn the_shipped_planar_3r_file_gives_the_worked_example() {
    let json = common::json_of(&[
        "fk",
        "--robot",
        "robots/planar3r-ft.toml",
        "--q",
        "optimal",
        "--rows",
        "x,y",
        "--json",
    ]);
    let rho: Vec<Real> = json["relative_manipulability"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(rho.len(), 3);
    for r in &rho {
        assert!((r - 1.0 / 3f64.sqrt()).abs() < 1e-12, "ρ = {r}");
    }
    let squares: Real = rho.iter().map(|r| r * r).sum();
    assert!((squares - 1.0).abs() < 1e-12, "Σρ² = n − m = 1");
    assert!((json["fault_tolerance"].as_f64().unwrap() - 0.5f64.sqrt()).abs() < 1e-12);
}
