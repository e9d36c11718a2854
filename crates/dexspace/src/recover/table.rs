//! The one reader of trajectory tables (`recover --from`, `tolerance --trajectory`):
//! the CSV `follow --out traj.csv` writes, or any CSV whose joint columns are named by
//! the joints' names. Read through the input policy ([`InputKind::TrajectoryCsv`]: a
//! size limit) and bounded in rows and columns before anything per row is kept.

use super::RecoverError;
use crate::io::input::{self, InputKind};
use crate::math::Real;
use crate::model::{JointKind, Model};
use crate::trajectory::export;
use std::path::Path;

/// Most data rows of a trajectory table: a row per centimetre is 10 km of path, and
/// the table's 64 MiB input limit holds fewer rows of a real arm anyway.
pub const MAX_TABLE_ROWS: usize = 1_000_000;
/// Most columns of a trajectory table: the 8 leading ones of `follow` and a few
/// hundred joints.
pub const MAX_TABLE_COLUMNS: usize = 1024;

/// The configurations of a trajectory table, one per data row, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryTable {
    /// Every joint of the robot file per row (rad / m, file order), as the table holds
    /// them (not yet checked against the joint limits).
    pub rows: Vec<Vec<Real>>,
}

impl TrajectoryTable {
    /// Reads the table at `path` for `model` (see [`TrajectoryTable::parse`]).
    pub fn read(path: &Path, model: &Model) -> Result<TrajectoryTable, RecoverError> {
        let text = input::read_to_string(path, InputKind::TrajectoryCsv)?;
        TrajectoryTable::parse(&text, path, model)
    }

    /// The table in `text`; `path` names it in messages. The columns are found by the
    /// joints' names (a locked one also as `NAME (locked)`, as `follow` writes it),
    /// degrees for revolute and metres for prismatic joints; other columns are ignored.
    /// Blank lines are skipped. A table with no data rows is not an error here.
    pub fn parse(text: &str, path: &Path, model: &Model) -> Result<TrajectoryTable, RecoverError> {
        let bad = |message: String| RecoverError::Table {
            path: path.display().to_string(),
            message,
        };
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let Some(first) = lines.next() else {
            return Err(bad("empty file: no header".to_string()));
        };
        let header: Vec<&str> = first.split(',').map(str::trim).collect();
        if header.len() > MAX_TABLE_COLUMNS {
            return Err(bad(format!(
                "{} columns, more than the limit of {MAX_TABLE_COLUMNS}",
                header.len()
            )));
        }
        let joints = model.source_joints();
        let mut columns = Vec::with_capacity(joints.len());
        let mut missing = Vec::new();
        for j in &joints {
            let plain = j.name.replace([',', '"'], "_");
            let locked = format!("{plain}{}", export::LOCKED_COLUMN_SUFFIX);
            match header.iter().position(|h| *h == plain || *h == locked) {
                Some(c) => columns.push(c),
                None => missing.push(plain),
            }
        }
        if !missing.is_empty() {
            return Err(bad(format!(
                "no column for joint(s) {} of robot `{}` in the header `{}`",
                missing.join(", "),
                model.name(),
                header.join(",")
            )));
        }
        let mut rows = Vec::new();
        for (row, line) in lines.enumerate() {
            if row >= MAX_TABLE_ROWS {
                return Err(bad(format!("more than the limit of {MAX_TABLE_ROWS} data rows")));
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let values = columns
                .iter()
                .zip(&joints)
                .map(|(&c, j)| {
                    let cell = cells.get(c).copied().unwrap_or("");
                    let v: Real = cell.parse().ok().filter(|v: &Real| v.is_finite()).ok_or_else(|| {
                        bad(format!(
                            "row {row}, column `{}`: `{}` is not a finite number",
                            header[c], cell
                        ))
                    })?;
                    Ok(match j.kind {
                        JointKind::Revolute => v.to_radians(),
                        JointKind::Prismatic => v,
                    })
                })
                .collect::<Result<Vec<Real>, RecoverError>>()?;
            rows.push(values);
        }
        Ok(TrajectoryTable { rows })
    }

    /// Row `row` (from 0), or the error naming the rows there are.
    pub fn row(&self, row: usize, path: &Path) -> Result<&[Real], RecoverError> {
        self.rows.get(row).map(Vec::as_slice).ok_or_else(|| RecoverError::Row {
            row,
            rows: self.rows.len(),
            path: path.display().to_string(),
        })
    }
}

/// The configuration (rad / m, every joint of `model`'s robot file, file order) in row
/// `row` (counted from 0 after the header) of a trajectory table ([`TrajectoryTable`]).
pub fn table_row(path: &Path, model: &Model, row: usize) -> Result<Vec<Real>, RecoverError> {
    TrajectoryTable::read(path, model)?.row(row, path).map(<[Real]>::to_vec)
}

/// [`table_row`] of a table's text; `path` names it in messages.
pub fn parse_table_row(text: &str, path: &Path, model: &Model, row: usize) -> Result<Vec<Real>, RecoverError> {
    TrajectoryTable::parse(text, path, model)?
        .row(row, path)
        .map(<[Real]>::to_vec)
}
