//! 3D figures: point clouds (workspace, dexterity space) and paths, drawn with an
//! orthographic projection of our own so that z is up, all axes share one scale (metres)
//! and points are painted far-to-near.

mod camera;
mod figures;
mod scene;

pub use camera::View;
pub use figures::{format_point, paths3d, scatter3d};

use plotters::prelude::*;

use super::FigureOptions;

/// Options of [`scatter3d`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterOptions {
    /// Image size and font scale.
    pub figure: FigureOptions,
    /// Viewing direction.
    pub view: View,
    /// At most this many points are drawn (default 50 000); above it the points are
    /// subsampled evenly by index (deterministic) and the caption says so.
    pub max_points: usize,
    /// Point radius in px; `None` picks one from the number of points drawn
    /// (3.5 px for 1 000 points, shrinking as 1/√n to 1 px from about 12 000 points).
    pub point_radius: Option<f64>,
    /// Colour of the points when no values are given (drawn semi-transparent so that
    /// density shows).
    pub color: RGBColor,
}

impl Default for ScatterOptions {
    fn default() -> Self {
        Self {
            figure: FigureOptions::default(),
            view: View::default(),
            max_points: 50_000,
            point_radius: None,
            color: super::colormap::PALETTE[0],
        }
    }
}

/// Options of [`paths3d`].
#[derive(Clone, Debug, PartialEq)]
pub struct PathsOptions {
    /// Image size and font scale.
    pub figure: FigureOptions,
    /// Viewing direction.
    pub view: View,
    /// Colour-bar label of the background cloud (default "dexterity D").
    pub background_label: String,
    /// Colour range of the background values (default (0, 1), the range of D).
    pub background_range: (f64, f64),
    /// At most this many background points are drawn (default 20 000, evenly subsampled).
    pub max_background_points: usize,
    /// Frame the paths (default true): the box encloses the paths, start and goal with a
    /// margin of 25 % of their largest extent (at least 1 m), and only background points
    /// inside it are drawn. With false the box encloses the whole background too, which
    /// makes short paths in a large workspace hard to see.
    pub fit_to_paths: bool,
    /// Colour the paths by value (default empty: each path in its own colour): one list
    /// per path, one value per node (e.g. D), over `background_range`; each path keeps
    /// its colour as a casing and in the legend, and the colour bar is drawn even
    /// without a background.
    pub path_values: Vec<Vec<f64>>,
}

impl Default for PathsOptions {
    fn default() -> Self {
        Self {
            figure: FigureOptions::default(),
            view: View::default(),
            background_label: "dexterity D".to_string(),
            background_range: (0.0, 1.0),
            max_background_points: 20_000,
            fit_to_paths: true,
            path_values: Vec::new(),
        }
    }
}

/// Colour of the start marker of [`paths3d`].
pub const START_COLOR: RGBColor = RGBColor(0x00, 0xa0, 0x00);
/// Colour of the goal marker of [`paths3d`].
pub const GOAL_COLOR: RGBColor = RGBColor(0xe0, 0x00, 0x00);
