//! Rendering into memory and writing the PNG atomically; the embedded font.

use std::error::Error;
use std::path::Path;
use std::sync::OnceLock;

use crate::io::policy::{OutputKind, Sink};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::register_font;

use super::{FigureOptions, MAX_SIDE, MIN_SIDE, ReportError};

/// DejaVu Sans (licence in `assets/fonts/DejaVu-LICENSE.txt`), compiled into the binary.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A drawing area over the in-memory RGB buffer, in pixel coordinates.
pub(crate) type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What a drawing closure returns: plotters' errors, boxed.
pub(crate) type DrawResult = Result<(), Box<dyn Error>>;

/// Registers the embedded font as plotters' "sans-serif" once per process.
fn ensure_font() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered = *REGISTERED.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_ok());
    if registered { Ok(()) } else { Err(ReportError::Font) }
}

/// Checks the size options of `figure`.
pub(crate) fn check_options(figure: &'static str, options: &FigureOptions) -> Result<(), ReportError> {
    let side_ok = |side: u32| (MIN_SIDE..=MAX_SIDE).contains(&side);
    let scale_ok = options.font_scale.is_finite() && options.font_scale > 0.0 && options.font_scale <= 10.0;
    if side_ok(options.width) && side_ok(options.height) && scale_ok {
        Ok(())
    } else {
        Err(ReportError::InvalidSize {
            figure,
            width: options.width,
            height: options.height,
            font_scale: options.font_scale,
        })
    }
}

/// Checks that `path` names a `.png` file (case-insensitive).
pub(crate) fn check_path(path: &Path) -> Result<(), ReportError> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png && path.file_name().is_some() {
        Ok(())
    } else {
        Err(ReportError::NotPng {
            path: path.to_path_buf(),
        })
    }
}

/// Renders with `draw` onto a white canvas of the requested size, then writes the PNG to
/// `path` through `out`.
///
/// Callers validate their data before calling, so `draw` only fails on plotting errors.
pub(crate) fn render_png(
    out: &impl Sink,
    figure: &'static str,
    path: &Path,
    options: &FigureOptions,
    draw: impl FnOnce(&Canvas) -> DrawResult,
) -> Result<(), ReportError> {
    check_path(path)?;
    check_options(figure, options)?;
    ensure_font()?;
    let size = (options.width, options.height);
    let mut pixels = vec![255u8; 3 * options.width as usize * options.height as usize];
    {
        let canvas = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        let drawn = draw(&canvas).and_then(|()| canvas.present().map_err(Into::into));
        drawn.map_err(|e| ReportError::Draw {
            figure,
            message: e.to_string(),
        })?;
    }
    write_png(out, path, size, &pixels)
}

/// Encodes the RGB `pixels` as a PNG and writes it to `out` by the output policy
/// ([`crate::io::policy`]): the same refusals, modes, fsync and messages as every
/// other output, and staged with the others when `out` is a set.
fn write_png(out: &impl Sink, path: &Path, size: (u32, u32), pixels: &[u8]) -> Result<(), ReportError> {
    out.write(path, OutputKind::Png, |w| {
        let mut encoder = png::Encoder::new(w, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(png_error)?;
        writer.write_image_data(pixels).map_err(png_error)?;
        writer.finish().map_err(png_error)
    })?;
    Ok(())
}

/// The encoder's error as an I/O error, its own message kept (no Debug text).
fn png_error(e: png::EncodingError) -> std::io::Error {
    match e {
        png::EncodingError::IoError(io) => io,
        other => std::io::Error::other(other.to_string()),
    }
}
