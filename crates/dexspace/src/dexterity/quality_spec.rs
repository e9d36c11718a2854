//! What a map's quality section holds ([`super::quality`] computes it): the measure,
//! the Jacobian rows and one value per cube.

use crate::kinematics::measures;
use crate::math::Real;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Which measure a map's quality holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QualityMeasure {
    /// Yoshikawa's manipulability w = √det(J Jᵀ).
    Manipulability,
    /// The fault-tolerance measure k = min_i σ_m(J without column i).
    FaultTolerance,
}

crate::names::named_enum!(QualityMeasure, "quality measure", {
    QualityMeasure::Manipulability => "manipulability",
    QualityMeasure::FaultTolerance => "fault-tolerance",
});

impl QualityMeasure {
    /// This measure of the task Jacobian `j` (the same value as
    /// [`crate::kinematics::measures::measures_of`] gives, without the other measures).
    pub fn of(self, j: &DMatrix<Real>) -> Real {
        match self {
            QualityMeasure::Manipulability => measures::manipulability(j),
            QualityMeasure::FaultTolerance => measures::fault_tolerance(j),
        }
    }
}

/// What a map's quality section holds: the measure and the Jacobian rows.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QualitySpec {
    /// The measure.
    pub measure: QualityMeasure,
    /// The task rows it was computed on, as [`TaskRows`] prints them (`all`, `x,y`, …).
    pub rows: String,
}

/// The quality of every cube of a map, in cell order.
#[derive(Debug, Clone, PartialEq)]
pub struct MapQuality {
    /// The measure and rows.
    pub spec: QualitySpec,
    /// Per cube (cell order): the best value over its solutions, NaN where there is none.
    pub values: Vec<Real>,
}
