//! Figures: every picture dexspace draws, as pure functions from plain data to a PNG file;
//! and the Markdown documents ([`markdown`]) of the survey and of the demo, whose results
//! are the serialisable values of [`demo`].
//!
//! The functions take slices of numbers (positions in metres, values such as the
//! dexterity index D) and write one PNG each; they know nothing of models, maps or
//! planners. They reproduce the paper's figures (docs/conventions.md §7) and a few more:
//!
//! | function | figure |
//! |---|---|
//! | [`scatter3d`] | Fig. 5 degraded workspace (no values), Fig. 6 dexterity space (coloured by D) |
//! | [`heatmap_section`] | Figs. 7–9: sections of a voxel map (x = 0, y = 0, z = 0 or any axis plane) |
//! | [`paths3d`] | Fig. 10: plain and improved paths over a faint dexterity cloud (optionally coloured by D) |
//! | [`paths2d`] | Fig. 10 in a plane: paths coloured by D over the map's section in their plane |
//! | [`series`] | Fig. 11: dexterity along the paths; joint angles along a trajectory |
//! | [`heatmap_table`] | survey: joint × lock angle → mean dexterity |
//! | [`survey_curve`] | survey: mean dexterity against the lock value, degenerate locks marked |
//! | [`tolerance_map`] | tolerance: failing joint × path fraction → extra length, unrecoverable failures red |
//!
//! Conventions:
//! - Coordinates are in metres in the frame the caller used (the robot base frame);
//!   3D views keep equal scale on all three axes, z is drawn up.
//! - Continuous values are coloured with [`colormap::viridis`] over a caller-given
//!   range, always with a colour bar; values outside the range take the end colours;
//!   NaN means "no value" (a grey point in [`scatter3d`], a blank cell in the heat maps).
//! - Text uses the DejaVu Sans font embedded in the binary (`assets/fonts/`), so no
//!   system font is needed.
//! - Empty input is an error ([`ReportError::EmptyInput`]): a figure with nothing in it
//!   is never what the caller meant. Within a non-empty figure, an individual empty
//!   series or path still gets its legend entry.
//! - Files are written atomically through the `out` every function takes (an
//!   [`crate::io::policy::Outputs`] policy, or a set of it that commits with a
//!   command's other files): the image is rendered in memory, encoded into a
//!   temporary file in the destination directory and renamed over `path`, so a failure
//!   never leaves a partial PNG (and never touches an existing file at `path`).
//! - Nothing here panics on bad input; every problem is a [`ReportError`].

mod axes;
pub mod colormap;
pub mod demo;
mod draw;
mod joint_bands;
pub mod markdown;
mod output;
mod paths2d;
mod plot3d;
mod plots;
mod survey_curve;
mod tolerance_map;

use std::path::PathBuf;

pub use joint_bands::{JointPanel, joint_bands};
pub use paths2d::{PlaneFigure, PlanePath, SectionCell, common_plane, paths2d, plane_name};
pub use plot3d::{GOAL_COLOR, PathsOptions, START_COLOR, ScatterOptions, View, format_point, paths3d, scatter3d};
pub use plots::{SeriesOptions, TableOptions, heatmap_section, heatmap_table, series};
pub use plotters::style::RGBColor;
pub use survey_curve::survey_curve;
pub use tolerance_map::{UNRECOVERABLE_COLOR, tolerance_map};

/// Image size and text scale shared by every figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Image width in pixels (default 900).
    pub width: u32,
    /// Image height in pixels (default 700).
    pub height: u32,
    /// Multiplies every font size (default 1.0). Fonts also grow with the image:
    /// the base sizes are for a 700 px tall image.
    pub font_scale: f64,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            width: 900,
            height: 700,
            font_scale: 1.0,
        }
    }
}

/// Smallest accepted image side (px): below this no axis text fits.
pub const MIN_SIDE: u32 = 200;
/// Largest accepted image side (px): keeps the in-memory RGB buffer under ~200 MB.
pub const MAX_SIDE: u32 = 8000;

/// Everything that can go wrong while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The output path does not end in `.png`.
    #[error("figure path {path}: the file name must end in .png")]
    NotPng {
        /// The rejected path.
        path: PathBuf,
    },
    /// Width or height outside [`MIN_SIDE`]..=[`MAX_SIDE`], or a non-positive font scale.
    #[error(
        "figure {figure}: size {width}x{height} px or font scale {font_scale} is invalid (sides must be {MIN_SIDE}..={MAX_SIDE} px, the font scale finite and in (0, 10])"
    )]
    InvalidSize {
        /// Which figure function.
        figure: &'static str,
        /// Requested width (px).
        width: u32,
        /// Requested height (px).
        height: u32,
        /// Requested font scale.
        font_scale: f64,
    },
    /// The figure would contain no data.
    #[error("figure {figure}: {what} is empty, nothing to draw")]
    EmptyInput {
        /// Which figure function.
        figure: &'static str,
        /// Which argument was empty.
        what: String,
    },
    /// An argument is malformed: mismatched lengths, a non-finite coordinate, an empty range.
    #[error("figure {figure}: {message}")]
    InvalidInput {
        /// Which figure function.
        figure: &'static str,
        /// What is wrong, naming the argument and the offending value.
        message: String,
    },
    /// The embedded font could not be parsed (a corrupted build).
    #[error("the embedded font assets/fonts/DejaVuSans.ttf could not be loaded")]
    Font,
    /// The plotting library reported an error while rendering.
    #[error("figure {figure}: drawing failed: {message}")]
    Draw {
        /// Which figure function.
        figure: &'static str,
        /// The library's message.
        message: String,
    },
    /// The figure could not be written: refused by the output policy or failed
    /// by the OS (the error names the file).
    #[error(transparent)]
    Write(#[from] crate::io::IoError),
}
