//! Local fault-tolerance measures at a configuration (docs/fault-tolerance.md):
//! Yoshikawa's manipulability, the relative manipulability of each free joint and
//! the fault-tolerance measure of Roberts & Maciejewski.
//!
//! All three are computed on the task rows `J_t` of the geometric Jacobian at the
//! tool point (linear rows first, world frame; see [`super::Jacobian`]). The rows
//! are chosen by [`TaskRows`], since the full 6×n Jacobian mixes m/rad with rad/rad.
//!
//! - manipulability `w = √det(J_t J_tᵀ)` (0 when the task has more rows than the
//!   arm has free joints, or at a singularity: a singular value below
//!   [`RANK_TOLERANCE`] of the largest);
//! - relative manipulability `ρ_i = w(J_t without column i) / w(J_t)`; for a full-rank
//!   `J_t`, `ρ_i² = [I − J_t⁺ J_t]_ii` (the share of joint i's motion the others cannot
//!   replace). Undefined (NaN) where `w = 0`;
//! - fault-tolerance measure `k = min_i σ_m(J_t without column i)`, `σ_m` the m-th
//!   singular value (m task rows): the worst post-failure distance to a singularity.

use super::{Data, forward_kinematics_with_jacobian};
use crate::math::Real;
use crate::model::Model;
use nalgebra::DMatrix;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

/// Names of the six Jacobian rows, in order: linear x, y, z, angular x, y, z.
pub const ROW_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// Which rows of the 6×n Jacobian make the task: `all`, `position` (x, y, z),
/// `orientation` (rx, ry, rz) or a list such as `x,y` for a planar arm.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskRows {
    rows: Vec<usize>,
}

impl TaskRows {
    /// All six rows.
    pub fn all() -> TaskRows {
        TaskRows { rows: (0..6).collect() }
    }

    /// The rows, as indices 0..6 into the Jacobian, increasing.
    pub fn indices(&self) -> &[usize] {
        &self.rows
    }
}

impl Default for TaskRows {
    fn default() -> Self {
        TaskRows::all()
    }
}

/// A `--rows` text that names no valid set of rows.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("rows `{text}`: {why} (write all, position, orientation, or a list of x, y, z, rx, ry, rz such as x,y)")]
pub struct TaskRowsError {
    /// The text given.
    pub text: String,
    /// What is wrong.
    pub why: String,
}

impl FromStr for TaskRows {
    type Err = TaskRowsError;

    fn from_str(text: &str) -> Result<TaskRows, TaskRowsError> {
        let err = |why: String| TaskRowsError {
            text: text.to_string(),
            why,
        };
        let rows = match text.trim() {
            "all" => (0..6).collect(),
            "position" => vec![0, 1, 2],
            "orientation" => vec![3, 4, 5],
            list => {
                let mut rows = Vec::new();
                for name in list.split(',').map(str::trim) {
                    let Some(i) = ROW_NAMES.iter().position(|n| *n == name) else {
                        return Err(err(format!("unknown row `{name}`")));
                    };
                    if rows.contains(&i) {
                        return Err(err(format!("row `{name}` given twice")));
                    }
                    rows.push(i);
                }
                rows.sort_unstable();
                rows
            }
        };
        Ok(TaskRows { rows })
    }
}

impl fmt::Display for TaskRows {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.rows.as_slice() {
            [0, 1, 2, 3, 4, 5] => f.write_str("all"),
            [0, 1, 2] => f.write_str("position"),
            [3, 4, 5] => f.write_str("orientation"),
            rows => {
                let names: Vec<&str> = rows.iter().map(|&i| ROW_NAMES[i]).collect();
                f.write_str(&names.join(","))
            }
        }
    }
}

/// The measures at one configuration (see the module docs). Keys as `fk --json` writes them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measures {
    /// The task rows they were computed on (`all`, `position`, `x,y`, …).
    pub rows: String,
    /// `w = √det(J_t J_tᵀ)` (m^k·rad^(m−k) for k linear rows: units mix with the rows).
    pub manipulability: Real,
    /// `ρ_i` of each free joint, in model order (NaN where `w = 0`).
    pub relative_manipulability: Vec<Real>,
    /// `k = min_i σ_m(J_t without column i)` (0 for an arm with no redundancy left).
    pub fault_tolerance: Real,
}

/// The task rows of the geometric Jacobian of `model` at `q` (free joints).
pub fn task_jacobian(model: &Model, q: &[Real], rows: &TaskRows) -> DMatrix<Real> {
    let mut data = Data::new(model);
    forward_kinematics_with_jacobian(model, &mut data, q);
    DMatrix::from_fn(rows.rows.len(), model.dof(), |r, c| data.jacobian[(rows.rows[r], c)])
}

/// The measures of `model` at the free configuration `q` on the task `rows`.
pub fn measures(model: &Model, q: &[Real], rows: &TaskRows) -> Measures {
    measures_of(&task_jacobian(model, q, rows), rows)
}

/// The measures of a task Jacobian `j` (m rows × n joints).
pub fn measures_of(j: &DMatrix<Real>, rows: &TaskRows) -> Measures {
    let n = j.ncols();
    let w = manipulability(j);
    let relative_manipulability = (0..n)
        .map(|i| {
            if w == 0.0 {
                Real::NAN
            } else {
                manipulability(&j.clone().remove_column(i)) / w
            }
        })
        .collect();
    Measures {
        rows: rows.to_string(),
        manipulability: w,
        relative_manipulability,
        fault_tolerance: fault_tolerance(j),
    }
}

/// The fault-tolerance measure `k = min_i σ_m(J without column i)` of a task
/// Jacobian `j` (m rows × n joints): 0 when n − 1 < m (a lock always costs a task
/// direction) or when `j` has no column.
pub fn fault_tolerance(j: &DMatrix<Real>) -> Real {
    let n = j.ncols();
    if n == 0 {
        return 0.0;
    }
    (0..n)
        .map(|i| mth_singular_value(&j.clone().remove_column(i)))
        .fold(Real::INFINITY, Real::min)
}

/// Singular values below this fraction of the largest count as zero: the rank
/// tolerance of the measures (a straight arm's w is 0, not round-off).
pub const RANK_TOLERANCE: Real = 1e-10;

/// `√det(J Jᵀ)` as the product of the m singular values (better conditioned than the
/// determinant of J Jᵀ); 0 when J has fewer columns than rows or is rank deficient
/// within [`RANK_TOLERANCE`].
pub fn manipulability(j: &DMatrix<Real>) -> Real {
    let m = j.nrows();
    if j.ncols() < m || m == 0 {
        return 0.0;
    }
    let s = j.clone().singular_values();
    let largest = s.max();
    if s.iter().any(|&v| v <= RANK_TOLERANCE * largest) {
        return 0.0;
    }
    s.iter().product()
}

/// The m-th (smallest of m) singular value of an m×c matrix: 0 when c < m.
fn mth_singular_value(j: &DMatrix<Real>) -> Real {
    let m = j.nrows();
    if j.ncols() < m || m == 0 {
        return 0.0;
    }
    let s = j.clone().singular_values();
    let smallest = s.min();
    if smallest <= RANK_TOLERANCE * s.max() {
        0.0
    } else {
        smallest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_parse_and_print_as_typed() {
        for (text, rows) in [
            ("all", vec![0, 1, 2, 3, 4, 5]),
            ("position", vec![0, 1, 2]),
            ("orientation", vec![3, 4, 5]),
            ("y,x", vec![0, 1]),
            ("x,rz", vec![0, 5]),
        ] {
            let parsed: TaskRows = text.parse().unwrap();
            assert_eq!(parsed.indices(), rows.as_slice(), "{text}");
            let again: TaskRows = parsed.to_string().parse().unwrap();
            assert_eq!(again, parsed);
        }
        assert_eq!("x,y".parse::<TaskRows>().unwrap().to_string(), "x,y");
        for bad in ["", "x,x", "q", "x,,y"] {
            let e = bad.parse::<TaskRows>().unwrap_err();
            assert!(e.to_string().contains(&format!("rows `{bad}`")), "{e}");
        }
    }

    /// The identity ρ_i² = [I − J⁺J]_ii on a random full-rank 3×5 matrix.
    #[test]
    fn relative_manipulability_is_the_null_space_projector_diagonal() {
        let j = DMatrix::from_row_slice(
            3,
            5,
            &[
                0.3, -1.2, 0.7, 2.0, 0.1, 1.1, 0.4, -0.6, 0.2, 0.9, -0.5, 0.8, 1.3, -0.7, 0.35,
            ],
        );
        let m = measures_of(&j, &"x,y,z".parse().unwrap());
        let pinv = j.clone().pseudo_inverse(1e-12).unwrap();
        let projector = DMatrix::<Real>::identity(5, 5) - &pinv * &j;
        for (i, rho) in m.relative_manipulability.iter().enumerate() {
            assert!(
                (rho * rho - projector[(i, i)]).abs() < 1e-12,
                "joint {i}: {rho}² vs {}",
                projector[(i, i)]
            );
        }
    }

    /// A square, well-conditioned task: no joint can fail without losing rank.
    #[test]
    fn a_non_redundant_arm_has_no_fault_tolerance() {
        let j = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 2.0]);
        let m = measures_of(&j, &"x,y".parse().unwrap());
        assert!((m.manipulability - 2.0).abs() < 1e-12);
        assert_eq!(m.relative_manipulability, vec![0.0, 0.0]);
        assert_eq!(m.fault_tolerance, 0.0);
    }
}
