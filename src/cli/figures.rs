//! Composing the paper's figures from library results (drawing lives in `dexspace::report`).

use anyhow::Result;
use dexspace::dexterity::DexterityMap;
use dexspace::model::Model;
use dexspace::report::{self, ScatterOptions, SeriesOptions};
use std::path::{Path, PathBuf};

/// Fig. 5: the degraded workspace as a 3D scatter.
pub(crate) fn workspace_figure(path: &Path, model: &Model, points: &[[f64; 3]]) -> Result<()> {
    let title = format!(
        "Degraded workspace of {} ({})",
        model.name(),
        dexspace::fault::describe_locks(model)
    );
    report::scatter3d(path, &title, points, None, &ScatterOptions::default())?;
    Ok(())
}

/// Figs. 6–9: the dexterity space in 3D and its sections x = 0, y = 0, z = 0.
/// `prefix` is prepended to the file names. Returns the files written.
pub(crate) fn map_figures(dir: &Path, map: &DexterityMap, prefix: &str) -> Result<Vec<PathBuf>> {
    let caption = dexspace::fault::describe(&map.header().locks);
    let (points, values): (Vec<[f64; 3]>, Vec<f64>) = map.points().unzip();
    let mut written = Vec::new();
    let p = dir.join(format!("{prefix}dexterity_space.png"));
    report::scatter3d(
        &p,
        &format!(
            "Dexterity space of {} ({caption}), l = {} m, task {} ({})",
            map.robot(),
            map.voxel(),
            map.header().task.name(),
            map.header().attitudes
        ),
        &points,
        Some((&values, "dexterity D", (0.0, 1.0))),
        &ScatterOptions::default(),
    )?;
    written.push(p);
    for (axis, name, (u, v)) in [(0usize, "x", ("y", "z")), (1, "y", ("x", "z")), (2, "z", ("x", "y"))] {
        let cells: Vec<(f64, f64, f64)> = map
            .cells()
            .iter()
            .enumerate()
            .filter(|(_, c)| [c.key.i, c.key.j, c.key.k][axis] == 0)
            .map(|(n, c)| {
                let centre = map.centre(c.key);
                let others: Vec<f64> = (0..3).filter(|&a| a != axis).map(|a| centre[a]).collect();
                (others[0], others[1], map.cell_dexterity(n))
            })
            .collect();
        if cells.is_empty() {
            continue;
        }
        let p = dir.join(format!("{prefix}section_{name}0.png"));
        report::heatmap_section(
            &p,
            &format!("Section {name} = 0 of the dexterity space ({caption})"),
            [&format!("{u} [m]"), &format!("{v} [m]")],
            &cells,
            map.voxel(),
            ("dexterity D", (0.0, 1.0)),
            &Default::default(),
        )?;
        written.push(p);
    }
    Ok(written)
}

/// A line plot of several series (e.g. dexterity along paths, joint angles).
pub(crate) fn series_figure(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(&str, &[(f64, f64)])],
) -> Result<()> {
    report::series(path, title, xlabel, ylabel, series, &SeriesOptions::default())?;
    Ok(())
}
