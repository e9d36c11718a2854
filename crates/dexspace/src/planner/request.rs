//! [`PlanRequest`]: the planner's settings as a user gives them (`dexspace plan`,
//! `compare`, `follow --start/--goal`, `demo`, Python's `plan`), and [`Threshold`],
//! the `k` they name.

use super::{CostError, CostKind, CostModel, DEFAULT_K, DEFAULT_LAMBDA, QIn, SearchKind, SearchOptions};
use crate::request::RequestError;

/// The dexterity threshold `k` as a user names it: a number in `(0, 1)` or `auto`
/// (the paper's k = 0.25 when that connects start and goal, otherwise the largest k
/// that does: [`super::auto_k`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// Derived from the space between start and goal.
    Auto,
    /// A fixed threshold (checked with the cost model).
    Fixed(f64),
}

impl std::str::FromStr for Threshold {
    type Err = RequestError;
    fn from_str(text: &str) -> Result<Threshold, RequestError> {
        if text.trim() == "auto" {
            return Ok(Threshold::Auto);
        }
        text.trim()
            .parse::<f64>()
            .map(Threshold::Fixed)
            .map_err(|_| RequestError::new("k", text.trim(), "neither `auto` nor a number"))
    }
}

impl std::fmt::Display for Threshold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Threshold::Auto => f.write_str("auto"),
            Threshold::Fixed(k) => write!(f, "{k}"),
        }
    }
}

/// Why a request's options cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanRequestError {
    /// `lambda` or `k` out of range.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// `k auto` where the caller has no start and goal to derive it from.
    #[error("k auto: this command needs a fixed threshold; give a number in (0, 1)")]
    AutoNotAllowed,
}

/// The planner's settings as a user gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRequest {
    /// The cost model (default `paper-a`).
    pub cost: CostKind,
    /// Search coefficient λ (voxel lengths), [`DEFAULT_LAMBDA`] by default.
    pub lambda: f64,
    /// The threshold; `None`: the caller's default (`auto` where it plans between
    /// two points).
    pub k: Option<Threshold>,
    /// Where Q enters the search (default `cost`).
    pub q_in: QIn,
    /// A* (default) or the greedy walk.
    pub search: SearchKind,
}

impl Default for PlanRequest {
    fn default() -> PlanRequest {
        PlanRequest {
            cost: CostKind::PaperA,
            lambda: DEFAULT_LAMBDA,
            k: None,
            q_in: QIn::Cost,
            search: SearchKind::AStar,
        }
    }
}

impl PlanRequest {
    /// The cost model of kind `kind` with this request's λ and fixed k (or
    /// [`DEFAULT_K`] when k is not fixed).
    pub fn cost_model(&self, kind: CostKind) -> CostModel {
        let k = match self.k {
            Some(Threshold::Fixed(k)) => k,
            None | Some(Threshold::Auto) => DEFAULT_K,
        };
        kind.with(self.lambda, k)
    }

    /// The search options with threshold `k`, the cost model checked.
    pub fn options_with_k(&self, k: f64) -> Result<SearchOptions, CostError> {
        let cost = self.cost_model(self.cost).with_k(k);
        cost.validate()?;
        Ok(SearchOptions {
            cost,
            q_in: self.q_in,
            search: self.search,
            greedy_step_limit: None,
        })
    }

    /// The options with a fixed k: the request's, or `default_k` when it names none;
    /// `auto` is refused (for callers with no start and goal to derive it from).
    pub fn fixed_options(&self, default_k: f64) -> Result<SearchOptions, PlanRequestError> {
        match self.k {
            None => Ok(self.options_with_k(default_k)?),
            Some(Threshold::Fixed(k)) => Ok(self.options_with_k(k)?),
            Some(Threshold::Auto) => Err(PlanRequestError::AutoNotAllowed),
        }
    }

    /// Whether every setting is at its default (`k` unset or `auto`).
    pub fn is_default(&self) -> bool {
        self.cost == CostKind::PaperA
            && self.lambda == DEFAULT_LAMBDA
            && matches!(self.k, None | Some(Threshold::Auto))
            && self.q_in == QIn::Cost
            && self.search == SearchKind::AStar
    }

    /// The plain A* counterpart of this request (`compare`'s baseline): cost `plain`,
    /// Q in the cost, A*.
    pub fn plain(&self) -> PlanRequest {
        PlanRequest {
            cost: CostKind::Plain,
            q_in: QIn::Cost,
            search: SearchKind::AStar,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_parse_and_the_defaults_are_the_improved_planner() {
        assert_eq!("auto".parse::<Threshold>(), Ok(Threshold::Auto));
        assert_eq!(" 0.3".parse::<Threshold>(), Ok(Threshold::Fixed(0.3)));
        assert_eq!(Threshold::Fixed(0.3).to_string(), "0.3");
        let e = "high".parse::<Threshold>().unwrap_err();
        assert_eq!(e.cli_line(), "--k high: neither `auto` nor a number");
        let request = PlanRequest::default();
        assert!(request.is_default());
        assert_eq!(request.fixed_options(DEFAULT_K).unwrap(), SearchOptions::default());
        let auto = PlanRequest {
            k: Some(Threshold::Auto),
            ..request
        };
        assert_eq!(auto.fixed_options(0.25), Err(PlanRequestError::AutoNotAllowed));
        let bad = PlanRequest {
            k: Some(Threshold::Fixed(1.5)),
            ..request
        };
        assert!(matches!(
            bad.fixed_options(0.25),
            Err(PlanRequestError::Cost(CostError::Threshold { .. }))
        ));
        assert_eq!(request.plain().fixed_options(0.25).unwrap(), SearchOptions::plain());
    }
}
