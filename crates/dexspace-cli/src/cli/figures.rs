//! Composing the paper's figures from library results (drawing lives in `dexspace::report`).
//!
//! File names start with a stem (the map file's stem for `map`, `plot`, `plan` and
//! `compare`; the demo's own names), so figures of different maps in one folder never
//! collide: `<stem>_dexterity_space.png`, `<stem>_section_x0.png`,
//! `<stem>_section_x1.5.png`, `<stem>_plan_fig10_paths.png`, …

use super::quality::{ColourBy, D_LABEL, colour_values};
use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use dexspace::dexterity::DexterityMap;
use dexspace::io::policy::Sink;
use dexspace::model::Model;
use dexspace::planner::Plan;
use dexspace::report::{self, PathsOptions, PlaneFigure, PlanePath, RGBColor, ScatterOptions, SeriesOptions};
use std::path::{Path, PathBuf};

/// Paths whose nodes all share one coordinate within this fraction of the cube side are
/// drawn in that plane (2D); cube centres are exact multiples of the side, so any
/// rounding noise is far below it.
const PLANE_TOLERANCE_VOXELS: f64 = 1e-6;

/// How the dexterity colour range is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ColourRange {
    /// From the map's smallest to its largest D (0–1 when all cubes share one D).
    Fit,
    /// Always 0–1, the whole range of D (comparable across maps).
    Fixed,
}

impl ColourRange {
    /// The range for `map`.
    pub(crate) fn of(self, map: &DexterityMap) -> (f64, f64) {
        match self {
            ColourRange::Fixed => (0.0, 1.0),
            ColourRange::Fit => report::colormap::fit_range(map.points().map(|(_, d)| d), (0.0, 1.0)),
        }
    }
}

/// A section plane `x=V`, `y=V` or `z=V` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Section {
    /// 0 = x, 1 = y, 2 = z.
    pub(crate) axis: usize,
    /// The plane's coordinate (m).
    pub(crate) value: f64,
}

/// The sections drawn when none is asked for: x = 0, y = 0, z = 0 (the paper's Figs. 7–9).
pub(crate) const DEFAULT_SECTIONS: [Section; 3] = [
    Section { axis: 0, value: 0.0 },
    Section { axis: 1, value: 0.0 },
    Section { axis: 2, value: 0.0 },
];

/// clap value parser of `--section`.
pub(crate) fn parse_section(text: &str) -> std::result::Result<Section, String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not AXIS=VALUE (e.g. x=1.5)"))?;
    let axis = match name.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        other => return Err(format!("`{other}` in `{text}` is not an axis: use x, y or z")),
    };
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{value}` in `{text}` is not a number (m)"))?;
    if !value.is_finite() {
        return Err(format!("`{value}` in `{text}` is not finite"));
    }
    Ok(Section { axis, value })
}

/// Figure options of `map --plot` and `plot`.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct FigureArgs {
    /// A section to draw, `x=V`, `y=V` or `z=V` (m): the layer of cubes holding that
    /// plane. Repeatable; without it the sections x=0, y=0 and z=0 are drawn.
    #[arg(long = "section", value_name = "AXIS=V", value_parser = parse_section, allow_hyphen_values = true)]
    pub(crate) sections: Vec<Section>,
    #[command(flatten)]
    pub(crate) colour: ColourArg,
    /// What colours the cubes: `dexterity` (D) or `quality` (the map's `map --quality`
    /// measure; cubes without a value are left out, files `<stem>_quality_*.png`).
    #[arg(long = "colour-by", value_enum, default_value = "dexterity")]
    pub(crate) colour_by: ColourBy,
}

/// `--colour-range`, shared by every command that draws dexterity.
#[derive(Debug, Clone, Copy, clap::Args)]
pub(crate) struct ColourArg {
    /// Colour range of D: `fit` spans the map's smallest to largest D, `fixed` is 0–1.
    #[arg(long = "colour-range", value_enum, default_value = "fit")]
    pub(crate) range: ColourRange,
}

impl FigureArgs {
    /// The figures of the map at `map_path`.
    pub(crate) fn for_map<'a>(&'a self, stem: &'a str) -> MapFigures<'a> {
        MapFigures {
            stem,
            sections: &self.sections,
            colour: self.colour.range,
            colour_by: self.colour_by,
        }
    }
}

/// How `map`, `plot` and the demo draw a map.
#[derive(Debug, Clone)]
pub(crate) struct MapFigures<'a> {
    /// File-name stem (see the module documentation).
    pub(crate) stem: &'a str,
    /// Sections to draw; empty means [`DEFAULT_SECTIONS`] (skipping empty ones).
    pub(crate) sections: &'a [Section],
    pub(crate) colour: ColourRange,
    /// D or the map's quality.
    pub(crate) colour_by: ColourBy,
}

impl MapFigures<'_> {
    /// The colour range of `values` (the cubes' coloured values): for D as
    /// [`ColourRange::of`]; for a quality fitted to its values, or `fixed` from 0 to its largest.
    pub(crate) fn range(&self, map: &DexterityMap, values: &[f64]) -> (f64, f64) {
        match (self.colour_by, self.colour) {
            (ColourBy::Dexterity, c) => c.of(map),
            (ColourBy::Quality, ColourRange::Fit) => report::colormap::fit_range(values.iter().copied(), (0.0, 1.0)),
            (ColourBy::Quality, ColourRange::Fixed) => {
                let max = values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
                (0.0, if max > 0.0 { max } else { 1.0 })
            }
        }
    }
}

/// The stem figures of `map_path` are named with: its file stem, "map" if it has none.
pub(crate) fn stem_of(map_path: &Path) -> String {
    map_path
        .file_stem()
        .map_or_else(|| "map".to_string(), |s| s.to_string_lossy().into_owned())
}

/// Creates `dir` (and its parents) if missing, as `demo` does with its folder.
pub(crate) fn create_dir(dir: &Path, flag: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{flag} `{}`: cannot create directory", dir.display()))
}

/// Fig. 5: the degraded workspace as a 3D scatter.
pub(crate) fn workspace_figure(path: &Path, model: &Model, points: &[[f64; 3]], out: &impl Sink) -> Result<()> {
    let title = format!(
        "Degraded workspace of {} ({})",
        model.name(),
        dexspace::fault::describe_locks(model)
    );
    report::scatter3d(path, &title, points, None, &ScatterOptions::default(), out)?;
    Ok(())
}

/// The cells `(u, v, D)` of the cube layer holding the plane `section`, and the centre
/// coordinate of that layer (m).
fn section_cells(map: &DexterityMap, section: Section) -> (Vec<(f64, f64, f64)>, f64) {
    let values: Vec<f64> = (0..map.len()).map(|n| map.cell_dexterity(n)).collect();
    section_cells_of(map, section, &values)
}

/// [`section_cells`] coloured by `values` (per cube, cell order); NaN cubes are left out.
fn section_cells_of(map: &DexterityMap, section: Section, values: &[f64]) -> (Vec<(f64, f64, f64)>, f64) {
    let mut point = nalgebra::Vector3::zeros();
    point[section.axis] = section.value;
    let key = map.key_at_point(&point);
    let layer = [key.i, key.j, key.k][section.axis];
    let centre = map.centre(key)[section.axis];
    let cells = map
        .cells()
        .iter()
        .enumerate()
        .filter(|(n, c)| [c.key.i, c.key.j, c.key.k][section.axis] == layer && !values[*n].is_nan())
        .map(|(n, c)| {
            let centre = map.centre(c.key);
            let others: Vec<f64> = (0..3).filter(|&a| a != section.axis).map(|a| centre[a]).collect();
            (others[0], others[1], values[n])
        })
        .collect();
    (cells, centre)
}

/// The two in-plane axis names of a plane normal to `axis`.
fn plane_axes(axis: usize) -> [&'static str; 2] {
    [["y", "z"], ["x", "z"], ["x", "y"]][axis]
}

/// Figs. 6–9: the dexterity space in 3D and its sections. Returns the files written.
/// An explicitly asked-for section that holds no cube is an error naming the map's extent.
pub(crate) fn map_figures(
    dir: &Path,
    map: &DexterityMap,
    figures: &MapFigures,
    out: &impl Sink,
) -> Result<Vec<PathBuf>> {
    let caption = dexspace::fault::describe(&map.header().locks);
    let (coloured, label) = colour_values(map, figures.colour_by)?;
    let range = figures.range(map, &coloured);
    let (points, values): (Vec<[f64; 3]>, Vec<f64>) = map
        .points()
        .zip(&coloured)
        .filter(|(_, v)| !v.is_nan())
        .map(|((p, _), v)| (p, *v))
        .unzip();
    // Quality figures get their own names: they sit beside the D figures of the map.
    let (kind, what) = match figures.colour_by {
        ColourBy::Dexterity => ("dexterity", "Dexterity space".to_string()),
        ColourBy::Quality => ("quality", format!("Best {label} over the dexterity space")),
    };
    let mut written = Vec::new();
    let p = dir.join(format!("{}_{kind}_space.png", figures.stem));
    report::scatter3d(
        &p,
        &format!(
            "{what} of {} ({caption}), l = {} m, task {} ({})",
            map.robot(),
            map.voxel(),
            map.header().task.name(),
            map.header().attitudes
        ),
        &points,
        Some((&values, &label, range)),
        &ScatterOptions::default(),
        out,
    )?;
    written.push(p);
    let asked = !figures.sections.is_empty();
    let sections = if asked { figures.sections } else { &DEFAULT_SECTIONS[..] };
    let colouring = Colouring {
        values: &coloured,
        label: &label,
        range,
    };
    for &section in sections {
        if let Some(p) = section_figure(dir, map, figures, &colouring, section, &points, out)? {
            written.push(p);
        }
    }
    Ok(written)
}

/// The values a figure colours its cubes by (per cube, cell order), their colour-bar
/// label and range.
struct Colouring<'a> {
    values: &'a [f64],
    label: &'a str,
    range: (f64, f64),
}

/// One section of [`map_figures`]: `None` for a default section with no cube; an
/// asked-for one without cubes is an error naming the extent of `points`.
fn section_figure(
    dir: &Path,
    map: &DexterityMap,
    figures: &MapFigures,
    colouring: &Colouring,
    section: Section,
    points: &[[f64; 3]],
    out: &impl Sink,
) -> Result<Option<PathBuf>> {
    let caption = dexspace::fault::describe(&map.header().locks);
    let label = colouring.label;
    let (cells, centre) = section_cells_of(map, section, colouring.values);
    let name = ["x", "y", "z"][section.axis];
    let value = report::plane_name(section.axis, section.value);
    if cells.is_empty() {
        if !figures.sections.is_empty() {
            let (low, high) = extent(points, section.axis);
            bail!(
                "--section {name}={}: no cube of the map lies in that plane (its cubes span {name} = {low}..{high} m)",
                section.value
            );
        }
        return Ok(None);
    }
    let [u, v] = plane_axes(section.axis);
    let (of, prefix) = match figures.colour_by {
        ColourBy::Dexterity => ("the dexterity space".to_string(), ""),
        ColourBy::Quality => (format!("the best {label}"), "quality_"),
    };
    let title = if (centre - section.value).abs() <= PLANE_TOLERANCE_VOXELS * map.voxel() {
        format!("Section {value} of {of} ({caption})")
    } else {
        format!("Section {value} (cubes centred at {name} = {centre}) of {of} ({caption})")
    };
    let p = dir.join(format!(
        "{}_{prefix}section_{}.png",
        figures.stem,
        value.replace(" = ", "")
    ));
    report::heatmap_section(
        &p,
        &title,
        [&format!("{u} [m]"), &format!("{v} [m]")],
        &cells,
        map.voxel(),
        (label, colouring.range),
        &Default::default(),
        out,
    )?;
    Ok(Some(p))
}

/// The smallest and largest cube centre along `axis` (m).
fn extent(points: &[[f64; 3]], axis: usize) -> (f64, f64) {
    points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p[axis]), hi.max(p[axis]))
    })
}

/// One planned path of [`plan_figures`]: its label and colour.
pub(crate) struct LabelledPlan<'a> {
    pub(crate) label: &'a str,
    pub(crate) plan: &'a Plan,
    pub(crate) color: RGBColor,
}

/// Figs. 10–11 of `plans` on `map` for `plan` / `compare` (`command` goes into the file
/// names): the paths coloured by D — in their plane when every node lies in one
/// axis-aligned plane, else in 3D over the map's dexterity cloud — and D along them.
#[expect(
    clippy::too_many_arguments,
    reason = "the figure's data and options, then where it is written"
)]
pub(crate) fn plan_figures(
    dir: &Path,
    map: &DexterityMap,
    stem: &str,
    command: &str,
    plans: &[LabelledPlan],
    ends: ([f64; 3], [f64; 3]),
    colour: ColourRange,
    out: &impl Sink,
) -> Result<Vec<PathBuf>> {
    let range = colour.of(map);
    let (start, goal) = ends;
    let nodes: Vec<[f64; 3]> = plans.iter().flat_map(|p| p.plan.points.iter().copied()).collect();
    let fig10 = dir.join(format!("{stem}_{command}_fig10_paths.png"));
    let title = format!(
        "Fig. 10: {} on {} ({})",
        plans.iter().map(|p| p.label).collect::<Vec<_>>().join(" vs "),
        map.robot(),
        dexspace::fault::describe(&map.header().locks)
    );
    match report::common_plane(&nodes, PLANE_TOLERANCE_VOXELS * map.voxel()) {
        Some((axis, value)) => plane_paths(&fig10, map, &title, plans, ends, (axis, value), range, out)?,
        None => {
            let (bg_points, bg_values): (Vec<[f64; 3]>, Vec<f64>) = map.points().unzip();
            let paths: Vec<(&str, &[[f64; 3]], RGBColor)> =
                plans.iter().map(|p| (p.label, &p.plan.points[..], p.color)).collect();
            report::paths3d(
                &fig10,
                &title,
                Some((&bg_points, &bg_values)),
                &paths,
                start,
                goal,
                &PathsOptions {
                    background_range: range,
                    path_values: plans.iter().map(|p| p.plan.dexterity.clone()).collect(),
                    ..PathsOptions::default()
                },
                out,
            )?;
        }
    }
    let fig11 = dir.join(format!("{stem}_{command}_fig11_dexterity_along_paths.png"));
    let along: Vec<Vec<(f64, f64)>> = plans
        .iter()
        .map(|p| {
            p.plan
                .dexterity_along()
                .iter()
                .map(|s| (s.arc_length, s.dexterity))
                .collect()
        })
        .collect();
    let series: Vec<(&str, &[(f64, f64)])> = plans.iter().zip(&along).map(|(p, a)| (p.label, &a[..])).collect();
    report::series(
        &fig11,
        &format!("Fig. 11: dexterity along the paths on {}", map.robot()),
        "distance along the path [m]",
        D_LABEL,
        &series,
        &SeriesOptions {
            y_range: Some((0.0, 1.0)),
            colors: plans.iter().map(|p| p.color).collect(),
            ..SeriesOptions::default()
        },
        out,
    )?;
    Ok(vec![fig10, fig11])
}

/// Fig. 10 in the plane `(axis, value)` every node lies in, over the map's section there.
#[expect(
    clippy::too_many_arguments,
    reason = "the figure's data and options, then where it is written"
)]
fn plane_paths(
    path: &Path,
    map: &DexterityMap,
    title: &str,
    plans: &[LabelledPlan],
    (start, goal): ([f64; 3], [f64; 3]),
    (axis, value): (usize, f64),
    range: (f64, f64),
    out: &impl Sink,
) -> Result<()> {
    let project = |p: &[f64; 3]| {
        let others: Vec<f64> = (0..3).filter(|&a| a != axis).map(|a| p[a]).collect();
        [others[0], others[1]]
    };
    let (cells, _) = section_cells(map, Section { axis, value });
    let projected: Vec<Vec<[f64; 2]>> = plans
        .iter()
        .map(|p| p.plan.points.iter().map(project).collect())
        .collect();
    let paths: Vec<PlanePath> = plans
        .iter()
        .zip(&projected)
        .map(|(p, nodes)| PlanePath {
            label: p.label,
            nodes,
            values: &p.plan.dexterity,
            color: p.color,
        })
        .collect();
    let [u, v] = plane_axes(axis);
    let (u_label, v_label) = (format!("{u} [m]"), format!("{v} [m]"));
    let start_label = format!("start {}", report::format_point(start));
    let goal_label = format!("goal {}", report::format_point(goal));
    let caption = format!(
        "in the plane {} (every node lies in it), over the map's section there",
        report::plane_name(axis, value)
    );
    report::paths2d(
        path,
        &PlaneFigure {
            title,
            caption: &caption,
            axis_labels: [&u_label, &v_label],
            background: Some((&cells, map.voxel())),
            paths: &paths,
            start: (project(&start), &start_label),
            goal: (project(&goal), &goal_label),
            colorbar: (D_LABEL, range),
        },
        &Default::default(),
        out,
    )?;
    Ok(())
}

/// A line plot of several series (e.g. dexterity along paths, joint angles).
pub(crate) fn series_figure(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(&str, &[(f64, f64)])],
    out: &impl Sink,
) -> Result<()> {
    report::series(path, title, xlabel, ylabel, series, &SeriesOptions::default(), out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_parse_axis_and_value() {
        assert_eq!(parse_section("x=1.5"), Ok(Section { axis: 0, value: 1.5 }));
        assert_eq!(parse_section("z=-3"), Ok(Section { axis: 2, value: -3.0 }));
        assert!(parse_section("w=1").unwrap_err().contains("not an axis"));
        assert!(parse_section("x=abc").unwrap_err().contains("not a number"));
        assert!(parse_section("x").unwrap_err().contains("AXIS=VALUE"));
        assert!(parse_section("x=inf").is_err());
    }
}
