//! The plan CSV: a path as one cube centre per row (m, the map's frame).
//!
//! Written with the header `x,y,z,D` (centre and the cube's dexterity). Read back with
//! the header `x,y,z,D` or `x,y,z`, or without a header (3 or 4 values per row, the
//! same count on every row); blank lines are skipped and surrounding spaces ignored.
//! Lines are counted from 1, the header included. [`check_against_map`] then checks
//! every row names a workspace cube of a map.

use super::export;
use crate::dexterity::DexterityMap;
use crate::io::input::{self, InputKind};
use crate::io::{IoError, policy};
use crate::math::Vector3;
use crate::planner::Plan;
use std::path::{Path, PathBuf};

/// The columns written, in order.
pub const COLUMNS: [&str; 4] = ["x", "y", "z", "D"];

/// Plan files larger than this (bytes) are refused: a path of a million cubes is
/// about 40 MB. The input policy's limit for [`InputKind::PlanCsv`].
pub const MAX_PLAN_CSV_BYTES: u64 = InputKind::PlanCsv.limit();

/// A row's point must lie this close to a cube centre (voxel lengths).
pub const CENTRE_TOLERANCE_VOXELS: f64 = 1e-3;

/// Slack added to the dexterity tolerance for the rounding of a printed `D`.
const DEXTERITY_SLACK: f64 = 1e-9;

/// One row of a plan CSV.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PlanRow {
    /// Line number (from 1, the header included).
    pub line: usize,
    /// The point (m).
    pub point: [f64; 3],
    /// The dexterity column, if the file has one.
    pub dexterity: Option<f64>,
}

/// Why a plan CSV cannot be used. Each message names the file and, for a row, the line,
/// the field and the value.
#[derive(Debug, thiserror::Error)]
pub enum PlanCsvError {
    /// The file cannot be read by the input policy: missing, too large (over
    /// [`MAX_PLAN_CSV_BYTES`]), a directory, not UTF-8, or a FIFO gone idle.
    #[error(transparent)]
    Read(#[from] IoError),
    /// The first line is neither numbers nor a known header.
    #[error("plan `{}` line {line}: header `{text}` is not `x,y,z,D` or `x,y,z`", .path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The line.
        text: String,
    },
    /// A row has the wrong number of values.
    #[error(
        "plan `{}` line {line}: `{text}` has {found} values, expected {expected} (x,y,z[,D])",
        .path.display()
    )]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The line.
        text: String,
        /// Values found.
        found: usize,
        /// Values expected.
        expected: usize,
    },
    /// A value is not a finite number.
    #[error("plan `{}` line {line}: {field} value `{value}` is not a finite number", .path.display())]
    Number {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The column (`x`, `y`, `z` or `D`).
        field: &'static str,
        /// The text found.
        value: String,
    },
    /// The file holds no rows.
    #[error("plan `{}`: no points", .path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A point is not a cube centre of the map.
    #[error(
        "plan `{}` line {line}: point ({}, {}, {}) m is not a cube centre of the map \
         (nearest centre ({}, {}, {}) m, voxel {voxel} m)",
        .path.display(), .point[0], .point[1], .point[2], .centre[0], .centre[1], .centre[2]
    )]
    NotACentre {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The point given (m).
        point: [f64; 3],
        /// The nearest cube centre (m).
        centre: [f64; 3],
        /// The map's voxel side (m).
        voxel: f64,
    },
    /// A point's cube is not a workspace cube of the map.
    #[error(
        "plan `{}` line {line}: point ({}, {}, {}) m is in cube {key}, which is not a workspace cube of the map",
        .path.display(), .point[0], .point[1], .point[2]
    )]
    NotInWorkspace {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The point given (m).
        point: [f64; 3],
        /// Its cube.
        key: crate::grid::GridKey,
    },
    /// The `D` column disagrees with the map.
    #[error(
        "plan `{}` line {line}: D = {given} but the map has D = {map:.4} at cube {key} (was the plan made on another map?)",
        .path.display()
    )]
    Dexterity {
        /// The file.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The `D` given.
        given: f64,
        /// The map's `D`.
        map: f64,
        /// The cube.
        key: crate::grid::GridKey,
    },
}

/// Writes `plan` to `path`: CSV with [`COLUMNS`], or `.npy` (`n × 4` float64) by the
/// extension; atomically.
pub fn write(path: &Path, plan: &Plan) -> Result<(), IoError> {
    let rows: Vec<Vec<f64>> = plan
        .points
        .iter()
        .zip(&plan.dexterity)
        .map(|(p, d)| vec![p[0], p[1], p[2], *d])
        .collect();
    export::write_table(path, &COLUMNS, &rows)
}

/// Reads the rows of the plan CSV at `path` by the input policy (at most
/// [`MAX_PLAN_CSV_BYTES`]; a FIFO is never waited on forever) and notes it as an
/// input of this run, so no output of the same command replaces it.
pub fn read(path: &Path) -> Result<Vec<PlanRow>, PlanCsvError> {
    let text = input::read_to_string(path, InputKind::PlanCsv)?;
    policy::note_input(path);
    parse(&text, path)
}

/// Parses plan CSV `text`; `path` names the file in errors. At least one row.
pub fn parse(text: &str, path: &Path) -> Result<Vec<PlanRow>, PlanCsvError> {
    let mut columns: Option<usize> = None;
    let mut rows = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
        if columns.is_none() && fields.iter().any(|f| f.parse::<f64>().is_err()) {
            let header: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
            columns = Some(match header.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
                ["x", "y", "z"] => 3,
                ["x", "y", "z", "d"] => 4,
                _ => {
                    return Err(PlanCsvError::Header {
                        path: path.to_path_buf(),
                        line,
                        text: trimmed.to_string(),
                    });
                }
            });
            continue;
        }
        let expected = *columns.get_or_insert(fields.len());
        if fields.len() != expected || !(3..=4).contains(&fields.len()) {
            return Err(PlanCsvError::FieldCount {
                path: path.to_path_buf(),
                line,
                text: trimmed.to_string(),
                found: fields.len(),
                expected: expected.clamp(3, 4),
            });
        }
        let mut values = [0.0; 4];
        for ((v, f), name) in values.iter_mut().zip(&fields).zip(COLUMNS) {
            *v = f
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| PlanCsvError::Number {
                    path: path.to_path_buf(),
                    line,
                    field: name,
                    value: f.to_string(),
                })?;
        }
        rows.push(PlanRow {
            line,
            point: [values[0], values[1], values[2]],
            dexterity: (fields.len() == 4).then_some(values[3]),
        });
    }
    if rows.is_empty() {
        return Err(PlanCsvError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

/// Checks every row against `map`: the point is a cube centre (within
/// [`CENTRE_TOLERANCE_VOXELS`]) of a workspace cube, and a `D` column names the map's
/// dexterity to within half an attitude count. Returns the centres (m) in order.
pub fn check_against_map(path: &Path, rows: &[PlanRow], map: &DexterityMap) -> Result<Vec<[f64; 3]>, PlanCsvError> {
    let voxel = map.voxel();
    // Half an attitude count: a D printed with a few decimals still names one count.
    let tolerance = 0.5 / map.attitude_count() as f64 + DEXTERITY_SLACK;
    let mut centres = Vec::with_capacity(rows.len());
    for row in rows {
        let (line, point) = (row.line, row.point);
        let key = map.key_at_point(&Vector3::from(point));
        let c = map.centre(key);
        let centre = [c.x, c.y, c.z];
        if (Vector3::from(point) - c).norm() > CENTRE_TOLERANCE_VOXELS * voxel {
            return Err(PlanCsvError::NotACentre {
                path: path.to_path_buf(),
                line,
                point,
                centre,
                voxel,
            });
        }
        let Some(d) = map.dexterity(key) else {
            return Err(PlanCsvError::NotInWorkspace {
                path: path.to_path_buf(),
                line,
                point,
                key,
            });
        };
        if let Some(given) = row.dexterity.filter(|given| (given - d).abs() > tolerance) {
            return Err(PlanCsvError::Dexterity {
                path: path.to_path_buf(),
                line,
                given,
                map: d,
                key,
            });
        }
        centres.push(centre);
    }
    Ok(centres)
}

/// [`read`] then [`check_against_map`].
pub fn read_for_map(path: &Path, map: &DexterityMap) -> Result<Vec<[f64; 3]>, PlanCsvError> {
    let rows = read(path)?;
    check_against_map(path, &rows, map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_ok(text: &str) -> Vec<PlanRow> {
        parse(text, Path::new("p.csv")).unwrap()
    }

    #[test]
    fn headers_and_bare_rows() {
        let rows = parse_ok("x,y,z,D\n0,6,-3,0.48\n\n 1 , 2 , 3 , 0.5 \n");
        assert_eq!(
            rows,
            vec![
                PlanRow {
                    line: 2,
                    point: [0.0, 6.0, -3.0],
                    dexterity: Some(0.48)
                },
                PlanRow {
                    line: 4,
                    point: [1.0, 2.0, 3.0],
                    dexterity: Some(0.5)
                },
            ]
        );
        let rows = parse_ok("X,Y,Z\n1,2,3\n");
        assert_eq!(rows[0].dexterity, None);
        let rows = parse_ok("1,2,3\n4,5,6\n");
        assert_eq!((rows.len(), rows[1].line, rows[1].point), (2, 2, [4.0, 5.0, 6.0]));
    }

    #[test]
    fn errors_name_file_line_field_and_value() {
        let message = |text: &str| parse(text, Path::new("dir/p.csv")).unwrap_err().to_string();
        let m = message("a,b,c\n1,2,3\n");
        assert!(
            m.contains("dir/p.csv") && m.contains("line 1") && m.contains("a,b,c"),
            "{m}"
        );
        let m = message("x,y,z\n1,2,3\n1,two,3\n");
        assert!(m.contains("line 3") && m.contains("y value `two`"), "{m}");
        let m = message("x,y,z,D\n1,2,3,inf\n");
        assert!(m.contains("line 2") && m.contains("D value `inf`"), "{m}");
        let m = message("x,y,z\n1,2,3,4\n");
        assert!(m.contains("line 2") && m.contains("has 4 values, expected 3"), "{m}");
        let m = message("1,2,3\n1,2\n");
        assert!(m.contains("line 2") && m.contains("has 2 values, expected 3"), "{m}");
        let m = message("x,y,z\n\n");
        assert!(m.contains("no points"), "{m}");
        // A header after the first row is a bad row, not a second header.
        let m = message("1,2,3\nx,y,z\n");
        assert!(m.contains("line 2") && m.contains("x value `x`"), "{m}");
    }

    #[test]
    fn write_then_read_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plan.csv");
        // Values chosen to need the shortest round-trip formatting (0.1 + 0.2, 1/3).
        let plan = Plan {
            keys: vec![],
            points: vec![[0.0, 6.0, -3.0], [0.1 + 0.2, -1e-7, 12.5]],
            dexterity: vec![0.48, 1.0 / 3.0],
            length: 0.0,
            cost: 0.0,
            expanded: 0,
        };
        write(&path, &plan).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("x,y,z,D\n0,6,-3,0.48\n"), "{text}");
        let rows = read(&path).unwrap();
        let points: Vec<[f64; 3]> = rows.iter().map(|r| r.point).collect();
        let dexterity: Vec<f64> = rows.iter().map(|r| r.dexterity.unwrap()).collect();
        assert_eq!((points, dexterity), (plan.points, plan.dexterity));
        assert_eq!(rows[1].line, 3);
    }

    #[test]
    fn unreadable_and_oversized_files_are_named() {
        let m = read(Path::new("/nonexistent/plan.csv")).unwrap_err();
        assert!(matches!(m, PlanCsvError::Read { .. }), "{m}");
        assert!(m.to_string().contains("/nonexistent/plan.csv"), "{m}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.csv");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len(MAX_PLAN_CSV_BYTES + 1).unwrap();
        let m = read(&path).unwrap_err();
        assert!(matches!(m, PlanCsvError::Read(_)), "{m}");
        assert!(m.to_string().contains("too large for a plan CSV"), "{m}");
    }
}
