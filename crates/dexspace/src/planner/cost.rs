//! Dexterity penalty `Q(D)` of the improved A* (docs/conventions.md §6, paper Eq. 7).

use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// Default search coefficient `λ` of the paper's cost models, in voxel lengths.
///
/// The paper gives no value. Q is added once per step and competes with step lengths of
/// 1–1.73 voxels, so `λ` of a fraction of a voxel buys detours of a cube or two, not
/// long excursions. Chosen on the paper's scenario (joint 6 locked at 149°, Δ = 72°,
/// 1 m cubes, start (0, 6, −3), goal (0, −3, 1); map from
/// `dexspace map --lock 6=149 --step 72 --voxel 1`): plain A* gives 10.657 m, mean
/// dexterity 0.278, minimum 0; reading A with `λ = 0.25`, `k = 0.25` gives 11.243 m
/// (+5.5 %), mean 0.422 (+52 %), minimum 0.304 — the relation the paper reports
/// (+6.2 % length, +56 % mean). Any `λ` in 0.1–0.25 gives that same path; 0.3–0.5 buys
/// 13 % more length for 3 points more mean dexterity. 0.25 is the largest value of the
/// plateau, so the penalty still counts where the threshold alone does not decide.
pub const DEFAULT_LAMBDA: f64 = 0.25;
/// Largest accepted search coefficient λ (voxel lengths): 4·10⁶ times the paper's
/// 0.25, far past where the path length stops mattering, and far below where the
/// penalty λ/D of the smallest nonzero D (one attitude of a few thousand) overflows.
pub const MAX_LAMBDA: f64 = 1e6;

/// Default dexterity threshold `k` of the paper's cost models.
///
/// The paper gives no value. Reading A forbids cubes with `D < k`: 0.25 excludes clearly
/// poor cubes (the paper's plain path averages 0.40, the map above has mean 0.41) while
/// keeping the space connected; on the paper's scenario any `k` in 0.1–0.3 gives the
/// same plan with `λ = 0.25`. At the paper's 125 attitudes the standard error of D near
/// 0.25 is about 0.04, so the threshold is resolved by the map.
pub const DEFAULT_K: f64 = 0.25;

/// How a cube's dexterity `D` turns into the penalty `Q(D)` (m) of entering it.
///
/// `λ` (`lambda`) is in **voxel lengths**: the penalty in metres is `λ · voxel / D`, so a
/// map rebuilt with another cube size keeps the same balance between length and
/// dexterity. On the paper's 1 m grid, `λ` in voxel lengths equals `λ` in metres.
///
/// Every model also refuses cubes that are not part of the workspace and cubes the
/// space reports as not [`allowed`](super::DexteritySpace::allowed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum CostModel {
    /// Plain A* (paper Eq. 5): `Q = 0`, every workspace cube is traversable, whatever its
    /// dexterity (including 0).
    Plain,
    /// Reading A of Eq. 7: `Q = ∞` (cube not traversable) if `D < k`, `Q = λ · voxel / D`
    /// if `D ≥ k`.
    PaperA {
        /// Search coefficient (voxel lengths), finite and ≥ 0.
        lambda: f64,
        /// Dexterity threshold, in `(0, 1)`.
        k: f64,
    },
    /// Reading B of Eq. 7: `Q = λ · voxel` if `D ≥ k`, `Q = λ · voxel / D` if `D < k`.
    /// A cube with `D = 0` is not traversable (`λ / 0` is infinite), nor (in any model)
    /// is one whose penalty overflows `f64`.
    PaperB {
        /// Search coefficient (voxel lengths), finite and ≥ 0.
        lambda: f64,
        /// Dexterity threshold, in `(0, 1)`.
        k: f64,
    },
}

impl Default for CostModel {
    /// The improved planner's default: reading A with [`DEFAULT_LAMBDA`] and
    /// [`DEFAULT_K`].
    fn default() -> Self {
        CostModel::improved()
    }
}

/// A [`CostModel`] without its parameters: what a user names (`--cost`, `cost=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CostKind {
    /// [`CostModel::Plain`].
    Plain,
    /// [`CostModel::PaperA`] (the default).
    #[default]
    PaperA,
    /// [`CostModel::PaperB`].
    PaperB,
}

crate::names::named_enum!(CostKind, "cost model", {
    CostKind::Plain => "plain",
    CostKind::PaperA => "paper-a",
    CostKind::PaperB => "paper-b",
});

impl CostKind {
    /// The model of this kind with search coefficient `lambda` (voxel lengths) and
    /// threshold `k` (both ignored by [`CostKind::Plain`]); not validated.
    pub fn with(self, lambda: f64, k: f64) -> CostModel {
        match self {
            CostKind::Plain => CostModel::Plain,
            CostKind::PaperA => CostModel::PaperA { lambda, k },
            CostKind::PaperB => CostModel::PaperB { lambda, k },
        }
    }
}

/// A cost model's parameters are out of range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CostError {
    /// `λ` is negative, above [`MAX_LAMBDA`], infinite or NaN.
    #[error(
        "search coefficient lambda = {lambda} of cost model {model} must lie in [0, {MAX_LAMBDA:e}] (voxel lengths)"
    )]
    Lambda {
        /// The model's name.
        model: &'static str,
        /// The rejected value.
        lambda: f64,
    },
    /// `k` is not strictly between 0 and 1.
    #[error("dexterity threshold k = {k} of cost model {model} must lie strictly between 0 and 1")]
    Threshold {
        /// The model's name.
        model: &'static str,
        /// The rejected value.
        k: f64,
    },
}

/// Why a workspace cube cannot be entered.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum Blocked {
    /// The cube is not part of the workspace.
    NotInWorkspace,
    /// The space forbids the cube for reasons other than dexterity.
    NotAllowed,
    /// Reading A: the cube's dexterity is below the threshold `k`.
    BelowThreshold {
        /// The cube's dexterity.
        dexterity: f64,
        /// The threshold `k`.
        threshold: f64,
    },
    /// Reading B: `D = 0` makes `λ / D` infinite.
    ZeroDexterity,
    /// The penalty `λ · voxel / D` overflows `f64` (a tiny `D` in reading B).
    PenaltyOverflow {
        /// The cube's dexterity.
        dexterity: f64,
    },
}

impl Blocked {
    /// Whether the cube is blocked for its dexterity alone (threshold, `D = 0`, overflow):
    /// the start and the goal are exempt from these ([`CostModel::endpoint_penalty`]).
    pub fn by_dexterity(&self) -> bool {
        matches!(
            self,
            Blocked::BelowThreshold { .. } | Blocked::ZeroDexterity | Blocked::PenaltyOverflow { .. }
        )
    }
}

impl fmt::Display for Blocked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Blocked::NotInWorkspace => write!(f, "is not part of the workspace"),
            Blocked::NotAllowed => write!(f, "is not allowed by the dexterity space"),
            Blocked::BelowThreshold { dexterity, threshold } => {
                write!(f, "has dexterity {dexterity:.4}, below the threshold k = {threshold}")
            }
            Blocked::ZeroDexterity => write!(f, "has dexterity 0, whose penalty lambda / D is infinite"),
            Blocked::PenaltyOverflow { dexterity } => {
                write!(f, "has dexterity {dexterity:e}, whose penalty lambda / D overflows")
            }
        }
    }
}

impl fmt::Display for CostModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CostModel::Plain => write!(f, "plain"),
            CostModel::PaperA { lambda, k } => write!(f, "paper-a (lambda = {lambda} voxel, k = {k})"),
            CostModel::PaperB { lambda, k } => write!(f, "paper-b (lambda = {lambda} voxel, k = {k})"),
        }
    }
}

impl CostModel {
    /// The default improved model: reading A with [`DEFAULT_LAMBDA`] and [`DEFAULT_K`].
    ///
    /// Reading A is the default because it is the one that prefers higher dexterity
    /// everywhere (`λ / D` for every admitted cube); reading B treats all cubes with
    /// `D ≥ k` alike and only steers away from the ones below `k`.
    pub fn improved() -> Self {
        CostModel::PaperA {
            lambda: DEFAULT_LAMBDA,
            k: DEFAULT_K,
        }
    }

    /// The model's short name: `plain`, `paper-a` or `paper-b`.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Which model this is, without its parameters.
    pub fn kind(&self) -> CostKind {
        match self {
            CostModel::Plain => CostKind::Plain,
            CostModel::PaperA { .. } => CostKind::PaperA,
            CostModel::PaperB { .. } => CostKind::PaperB,
        }
    }

    /// Checks `λ` finite and ≥ 0 and `k` in `(0, 1)`.
    pub fn validate(&self) -> Result<(), CostError> {
        match *self {
            CostModel::Plain => Ok(()),
            CostModel::PaperA { lambda, k } | CostModel::PaperB { lambda, k } => {
                let model = self.name();
                if !(0.0..=MAX_LAMBDA).contains(&lambda) {
                    return Err(CostError::Lambda { model, lambda });
                }
                if !(k > 0.0 && k < 1.0) {
                    return Err(CostError::Threshold { model, k });
                }
                Ok(())
            }
        }
    }

    /// The dexterity threshold `k`, `None` for [`CostModel::Plain`].
    pub fn k(&self) -> Option<f64> {
        match *self {
            CostModel::Plain => None,
            CostModel::PaperA { k, .. } | CostModel::PaperB { k, .. } => Some(k),
        }
    }

    /// The same model with threshold `k` (unchanged for [`CostModel::Plain`]).
    pub fn with_k(&self, k: f64) -> Self {
        match *self {
            CostModel::Plain => CostModel::Plain,
            CostModel::PaperA { lambda, .. } => CostModel::PaperA { lambda, k },
            CostModel::PaperB { lambda, .. } => CostModel::PaperB { lambda, k },
        }
    }

    /// Penalty `Q` (m) of entering the goal cube. The start and the goal are exempt from
    /// the dexterity rule (the threshold forbids only the cubes in between): a goal the
    /// model would block for its dexterity ([`Blocked::by_dexterity`]) costs the penalty
    /// of a cube at the threshold, `λ · voxel / k` (reading A) or `λ · voxel` (reading B),
    /// the same for every path. Other goals cost [`penalty`](Self::penalty).
    pub fn endpoint_penalty(&self, dexterity: f64, voxel: f64) -> Result<f64, Blocked> {
        match self.penalty(dexterity, voxel) {
            Err(blocked) if blocked.by_dexterity() => match *self {
                CostModel::Plain => Err(blocked),
                CostModel::PaperA { lambda, k } => Ok(lambda * voxel / k),
                CostModel::PaperB { lambda, .. } => Ok(lambda * voxel),
            }
            .and_then(|q: f64| if q.is_finite() { Ok(q) } else { Err(blocked) }),
            other => other,
        }
    }

    /// Penalty `Q` (m) of entering a workspace cube of dexterity `dexterity ∈ [0, 1]` on a
    /// lattice of side `voxel` (m), or why it cannot be entered. Assumes a validated model.
    pub fn penalty(&self, dexterity: f64, voxel: f64) -> Result<f64, Blocked> {
        let q = match *self {
            CostModel::Plain => 0.0,
            CostModel::PaperA { lambda, k } => {
                if dexterity < k {
                    return Err(Blocked::BelowThreshold {
                        dexterity,
                        threshold: k,
                    });
                }
                lambda * voxel / dexterity
            }
            CostModel::PaperB { lambda, k } => {
                if dexterity >= k {
                    lambda * voxel
                } else if dexterity <= 0.0 {
                    return Err(Blocked::ZeroDexterity);
                } else {
                    lambda * voxel / dexterity
                }
            }
        };
        // Only a tiny D or an absurd voxel can overflow; such a cube is treated as a wall
        // so no infinity ever reaches the search's costs.
        if q.is_finite() {
            Ok(q)
        } else {
            Err(Blocked::PenaltyOverflow { dexterity })
        }
    }
}
