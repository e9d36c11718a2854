//! The survey's curve figure: mean D against the lock value, one line per joint,
//! the cases degenerate for the task (D = 0 by rank) singled out.

use super::{ReportError, SeriesOptions, series};
use crate::io::policy::Sink;
use crate::model::JointKind;
use crate::survey::{Survey, SurveyCase};
use std::path::Path;

/// Draws `survey`'s mean D (over each case's workspace cubes) against the lock value,
/// one line per locked joint, the degenerate cases as black diamonds. The x axis is
/// the lock angle in degrees when every locked joint is revolute; otherwise (units
/// would mix) the lock value's place in the joint's range, `(k + ½)/N` of bin `k`.
///
/// Errors: as [`series`].
pub fn survey_curve(path: impl AsRef<Path>, survey: &Survey, out: &impl Sink) -> Result<(), ReportError> {
    let all_revolute = survey
        .cases
        .iter()
        .all(|c| c.lock.as_ref().is_some_and(|l| l.kind == JointKind::Revolute));
    let x = |c: &SurveyCase| {
        let lock = c.lock.as_ref().expect("single-joint cases have a lock");
        if all_revolute {
            lock.value.to_degrees()
        } else {
            (lock.angle_index as f64 + 0.5) / survey.angles as f64
        }
    };
    let labels: Vec<String> = survey.joints.iter().map(|j| j.label()).collect();
    let points: Vec<Vec<(f64, f64)>> = (0..survey.joints.len())
        .map(|j| {
            (0..survey.angles)
                .filter_map(|a| survey.case(j, a))
                .map(|c| (x(c), c.mean_dexterity))
                .collect()
        })
        .collect();
    let lines: Vec<(&str, &[(f64, f64)])> = labels
        .iter()
        .zip(&points)
        .map(|(l, p)| (l.as_str(), p.as_slice()))
        .collect();
    let degenerate: Vec<(f64, f64)> = survey.degenerate_cases().map(|c| (x(c), c.mean_dexterity)).collect();
    let options = SeriesOptions {
        y_range: Some((0.0, 1.0)),
        highlights: (!degenerate.is_empty()).then(|| {
            (
                "degenerate lock: D = 0 by rank (collinear axes)".to_string(),
                degenerate,
            )
        }),
        ..SeriesOptions::default()
    };
    let xlabel = if all_revolute {
        "lock angle [deg]"
    } else {
        "lock value: (k + 1/2)/N of the joint's range"
    };
    series(
        path,
        &format!(
            "{}: mean dexterity against the lock value (healthy {:.3})",
            survey.robot, survey.healthy.mean_dexterity
        ),
        xlabel,
        "mean D",
        &lines,
        &options,
        out,
    )
}
