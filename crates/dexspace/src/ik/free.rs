//! IK answers an arm can run (issue 24): solutions checked by a collision
//! [`Checker`], the colliding ones dropped ([`filter_free`]), and an LM search that
//! keeps looking when its solution collides ([`solve_free`]).

use super::{IkError, IkSolution, IkSolver};
use crate::collision::{Checker, Contact, Scratch};
use crate::math::{Pose, Real};
use crate::model::Model;

/// Further LM queries (each with the solver's own random restarts, from its own
/// seed) after a converged solution collides: the budget before "no
/// collision-free solution". Each query costs as much as the first; a target
/// whose solutions all collide pays the budget in full.
pub const COLLISION_RETRIES: usize = 8;

/// Seed step between the retries of [`solve_free`] (an odd constant: the retries'
/// streams stay apart from the first query's and from `seed + 1`, a caller's next
/// target).
const RETRY_SEED_STEP: u64 = 0x9E37_79B9_7F4A_7C15;

/// Solutions split by a collision check.
#[derive(Debug, Clone, PartialEq)]
pub struct Filtered {
    /// The collision-free solutions, in their order.
    pub free: Vec<Vec<Real>>,
    /// Their indices in the input.
    pub kept: Vec<usize>,
    /// Solutions dropped because they collide.
    pub dropped: usize,
    /// The contact of the first dropped solution.
    pub first_contact: Option<Contact>,
}

/// Splits `solutions` (configurations of `model`, the robot as loaded or a locked
/// model of it) into the collision-free ones and a count of the others.
pub fn filter_free(
    checker: &Checker,
    scratch: &mut Scratch,
    model: &Model,
    solutions: impl IntoIterator<Item = Vec<Real>>,
) -> Filtered {
    let mut out = Filtered {
        free: Vec::new(),
        kept: Vec::new(),
        dropped: 0,
        first_contact: None,
    };
    for (i, q) in solutions.into_iter().enumerate() {
        match checker.collides(scratch, model, &q) {
            None => {
                out.free.push(q);
                out.kept.push(i);
            }
            Some(c) => {
                out.dropped += 1;
                out.first_contact.get_or_insert(c);
            }
        }
    }
    out
}

/// What [`solve_free`] found.
#[derive(Debug, Clone)]
pub struct FreeSolution {
    /// The solution: collision-free when [`FreeSolution::free`]; when every
    /// converged solution collided, the first of them (`contact` says why).
    pub solution: IkSolution,
    /// Whether `solution` converged and is collision-free.
    pub free: bool,
    /// The contact of the first converged solution that collided, if any did.
    pub contact: Option<Contact>,
    /// Converged solutions dropped because they collide.
    pub collided: usize,
    /// LM queries made (1 + the retries used).
    pub queries: usize,
}

/// LM from `seed` ([`IkSolver::solve_configured_seeded`]); while its converged
/// solution collides, up to [`COLLISION_RETRIES`] further queries from other
/// seeds. Searches and iterations add up over the queries.
pub fn solve_free<'m>(
    solver: &mut IkSolver<'m>,
    checker: &Checker,
    scratch: &mut Scratch,
    target: &Pose,
    seed: u64,
) -> Result<FreeSolution, IkError> {
    let model: &'m Model = solver.model();
    let first = solver.solve_configured_seeded(target, &[], seed)?;
    let mut out = FreeSolution {
        free: false,
        contact: None,
        collided: 0,
        queries: 1,
        solution: first,
    };
    if !out.solution.converged {
        return Ok(out);
    }
    let Some(contact) = checker.collides(scratch, model, &out.solution.q) else {
        out.free = true;
        return Ok(out);
    };
    out.contact = Some(contact);
    out.collided = 1;
    for k in 1..=COLLISION_RETRIES as u64 {
        let sol = solver.solve_configured_seeded(target, &[], seed.wrapping_add(k.wrapping_mul(RETRY_SEED_STEP)))?;
        out.queries += 1;
        out.solution.searches += sol.searches;
        out.solution.iterations += sol.iterations;
        if !sol.converged {
            continue;
        }
        if checker.collides(scratch, model, &sol.q).is_none() {
            let (searches, iterations) = (out.solution.searches, out.solution.iterations);
            out.solution = IkSolution {
                searches,
                iterations,
                ..sol
            };
            out.free = true;
            return Ok(out);
        }
        out.collided += 1;
    }
    Ok(out)
}
