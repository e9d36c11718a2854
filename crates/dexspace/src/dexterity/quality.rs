//! Per-cube quality of a map (`map --quality`, docs/fault-tolerance.md): the best
//! local measure ([`crate::kinematics::measures`]) over the IK solutions at the
//! cube's reached targets.
//!
//! The pass runs after the build, on the finished map, so a map built without it is
//! byte-identical to one of a dexspace that has none. Its solutions come from the
//! solver that decided the map's pairs:
//! - analytic maps: every solution within the joint limits (what `ik --all` lists,
//!   singular wrists reduced to their representative nearest q = 0), so the value is
//!   the exact best over the IK solutions at the cube centre;
//! - numeric maps: the converged ones of [`NUMERIC_SEARCHES`] random-start LM searches
//!   per reached target, so the value is a lower bound of that best.
//!
//! A cube with no solution (D = 0, or no numeric search converged) has no value: NaN.

use super::{DexterityMap, MapError, Progress, mix};
use crate::ik::analytic::SolutionSet;
use crate::ik::{self, Chosen, IkOptions, IkSolver, SolverUse, TaskMask};
use crate::kinematics::measures::TaskRows;
use crate::kinematics::{Data, forward_kinematics_with_jacobian};
use crate::math::{Pose, Real, Translation3};
use crate::model::Model;
use nalgebra::DMatrix;
use rayon::prelude::*;

pub use super::quality_spec::{MapQuality, QualityMeasure, QualitySpec};

/// Independent random-start LM searches per reached target of a numeric map.
/// 8 finds, on a redundant arm, several distinct solutions per target at a
/// fraction of the map's own cost (a map's pairs are mostly unreachable; these are
/// all reached).
pub const NUMERIC_SEARCHES: usize = 8;
/// Salt of the numeric quality searches' random streams (apart from the build's).
const QUALITY_SALT: u64 = 0x9A11;

/// Where the solutions of one target come from.
enum Source<'m> {
    // Boxed: the solvers are large, and the source is made once per map.
    Analytic(Box<ik::analytic::AnalyticIk<'m>>),
    Axis(Box<ik::analytic::axis::AxisChain>),
    Numeric,
}

/// The IK options of `map`'s queries, as its header records them.
fn map_options(map: &DexterityMap) -> IkOptions {
    let h = map.header();
    IkOptions {
        position_tolerance: h.position_tolerance,
        orientation_tolerance: h.orientation_tolerance,
        max_iterations: h.max_iterations,
        mask: super::task_mask(h.task, TaskMask::Full),
        ..super::MapSettings::default_ik()
    }
}

/// Computes the quality of every cube of `map` (built from `model`, see
/// [`DexterityMap::model_from`]) for `measure` on `rows`.
pub fn compute(
    model: &Model,
    map: &DexterityMap,
    measure: QualityMeasure,
    rows: &TaskRows,
    progress: &dyn Progress,
) -> Result<MapQuality, MapError> {
    let options = map_options(map);
    let source = match ik::choose(model, map.header().ik, &options, SolverUse::Queries) {
        Ok(Chosen::Analytic(a)) => Source::Analytic(Box::new(a)),
        Ok(Chosen::Axis(c)) => Source::Axis(Box::new(c)),
        Ok(Chosen::Numeric) | Err(_) => Source::Numeric,
    };
    // Independent single searches: the restarts are the loop over NUMERIC_SEARCHES.
    let options = IkOptions {
        random_restarts: 0,
        ..options
    };
    options.validate()?;
    let rotations = map.attitudes().rotations();
    let seed = map.header().seed;
    progress.start("quality", map.len() as u64);
    let values = (0..map.len())
        .into_par_iter()
        .map(|n| {
            if progress.cancelled() {
                return Err(MapError::Cancelled);
            }
            let centre = map.centre(map.cells()[n].key);
            let mut data = Data::new(model);
            let picked = rows.indices();
            let mut best = Real::NAN;
            for a in map.reached_attitudes(map.cells()[n].key).unwrap_or_default() {
                let target = Pose::from_parts(Translation3::from(centre), rotations[a]);
                let stream = mix(seed ^ QUALITY_SALT, n as u64, a as u64);
                for q in solutions(model, &source, &options, &target, stream)? {
                    forward_kinematics_with_jacobian(model, &mut data, &q);
                    let j = DMatrix::from_fn(picked.len(), model.dof(), |r, c| data.jacobian[(picked[r], c)]);
                    let v = measure.of(&j);
                    // NaN never wins: `max` keeps the other operand.
                    best = best.max(v);
                }
            }
            progress.advance(1);
            Ok(best)
        })
        .collect::<Result<Vec<Real>, MapError>>()?;
    progress.finish();
    Ok(MapQuality {
        spec: QualitySpec {
            measure,
            rows: rows.to_string(),
        },
        values,
    })
}

/// The solutions (free joints) of `target` from `source`; `stream` seeds the numeric searches.
fn solutions(
    model: &Model,
    source: &Source,
    options: &IkOptions,
    target: &Pose,
    stream: u64,
) -> Result<Vec<Vec<Real>>, MapError> {
    Ok(match source {
        Source::Analytic(a) => {
            let mut set = SolutionSet::new();
            a.solve_all_near(target, None, &mut set);
            set.solutions().iter().map(|q| q.to_vec()).collect()
        }
        Source::Axis(chain) => {
            let Some(ik) = chain.solver(options.position_tolerance, options.orientation_tolerance) else {
                return Ok(Vec::new());
            };
            let (mut set, mut found) = (SolutionSet::new(), Vec::new());
            let direction = target.rotation * crate::math::Vector3::z();
            ik.solve_all(&target.translation.vector, &direction, &mut set, &mut found);
            found.iter().map(|q| q.to_vec()).collect()
        }
        Source::Numeric => {
            let mut solver = IkSolver::with_options(model, options)?;
            let mut found = Vec::new();
            for s in 0..NUMERIC_SEARCHES {
                let sol = solver.solve_configured_seeded(target, &[], stream.wrapping_add(s as u64))?;
                if sol.converged {
                    found.push(sol.q);
                }
            }
            found
        }
    })
}
