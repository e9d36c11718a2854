//! Colour maps: viridis for continuous values, a categorical palette for series.
//!
//! Viridis (van der Walt, Smith & Firing, 2015; the matplotlib default) is perceptually
//! uniform and readable in greyscale and by colour-blind readers. The published map is a
//! 256-entry table (matplotlib `lib/matplotlib/_cm_listed.py`, `_viridis_data`, released
//! under CC0 by its authors); [`VIRIDIS_SAMPLES`] keeps every 8th entry plus the last one,
//! and [`viridis`] interpolates linearly between them. The interpolation differs from the
//! full table by at most 1.7/255 per channel, and both endpoints are exact:
//! `#440154` at 0 and `#fde725` at 1.

use plotters::style::RGBColor;

/// Samples of the published viridis table: `(index into the 256-entry table, [r, g, b])`
/// with channels in `[0, 1]`.
pub const VIRIDIS_SAMPLES: [(u8, [f64; 3]); 33] = [
    (0, [0.267004, 0.004874, 0.329415]),
    (8, [0.277018, 0.050344, 0.375715]),
    (16, [0.282327, 0.094955, 0.417331]),
    (24, [0.282884, 0.135920, 0.453427]),
    (32, [0.278826, 0.175490, 0.483397]),
    (40, [0.270595, 0.214069, 0.507052]),
    (48, [0.258965, 0.251537, 0.524736]),
    (56, [0.244972, 0.287675, 0.537260]),
    (64, [0.229739, 0.322361, 0.545706]),
    (72, [0.214298, 0.355619, 0.551184]),
    (80, [0.199430, 0.387607, 0.554642]),
    (88, [0.185556, 0.418570, 0.556753]),
    (96, [0.172719, 0.448791, 0.557885]),
    (104, [0.160665, 0.478540, 0.558115]),
    (112, [0.149039, 0.508051, 0.557250]),
    (120, [0.137770, 0.537492, 0.554906]),
    (128, [0.127568, 0.566949, 0.550556]),
    (136, [0.120565, 0.596422, 0.543611]),
    (144, [0.120638, 0.625828, 0.533488]),
    (152, [0.132268, 0.655014, 0.519661]),
    (160, [0.157851, 0.683765, 0.501686]),
    (168, [0.196571, 0.711827, 0.479221]),
    (176, [0.246070, 0.738910, 0.452024]),
    (184, [0.304148, 0.764704, 0.419943]),
    (192, [0.369214, 0.788888, 0.382914]),
    (200, [0.440137, 0.811138, 0.340967]),
    (208, [0.515992, 0.831158, 0.294279]),
    (216, [0.595839, 0.848717, 0.243329]),
    (224, [0.678489, 0.863742, 0.189503]),
    (232, [0.762373, 0.876424, 0.137064]),
    (240, [0.845561, 0.887322, 0.099702]),
    (248, [0.926106, 0.897330, 0.104071]),
    (255, [0.993248, 0.906157, 0.143936]),
];

/// The colour range fitted to `values`: the smallest and largest non-NaN value, or
/// `fallback` when there is none or all are equal (a range must have `low < high`).
/// E.g. a map's dexterity values give its `(min D, max D)`.
pub fn fit_range(values: impl IntoIterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let (low, high) = values
        .into_iter()
        .filter(|v| !v.is_nan())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if low.is_finite() && high.is_finite() && low < high {
        (low, high)
    } else {
        fallback
    }
}

/// Viridis colour at `t ∈ [0, 1]` (0 = dark purple, 1 = yellow). Values outside `[0, 1]`
/// are clamped; NaN maps to the low end.
pub fn viridis(t: f64) -> RGBColor {
    let position = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) * 255.0 };
    // The last sample whose table index is <= position (never the final one, so `upper` exists).
    let lower = VIRIDIS_SAMPLES[..VIRIDIS_SAMPLES.len() - 1]
        .iter()
        .rposition(|&(index, _)| f64::from(index) <= position)
        .unwrap_or(0);
    let (index_a, a) = VIRIDIS_SAMPLES[lower];
    let (index_b, b) = VIRIDIS_SAMPLES[lower + 1];
    let fraction = (position - f64::from(index_a)) / (f64::from(index_b) - f64::from(index_a));
    let channel = |k: usize| to_u8(a[k] + (b[k] - a[k]) * fraction);
    RGBColor(channel(0), channel(1), channel(2))
}

/// Viridis colour of `value` on the scale `range = (low, high)`: `low` maps to 0, `high`
/// to 1, values outside are clamped to the ends. `range` must satisfy `low < high`.
pub fn viridis_scaled(value: f64, range: (f64, f64)) -> RGBColor {
    viridis((value - range.0) / (range.1 - range.0))
}

/// Categorical palette for lines and paths ("tab10", matplotlib's default cycle, from
/// Tableau 10): ten colours distinguishable from each other and on white.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// The palette colour for series number `index` (cycles after ten).
pub fn palette(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Relative luminance (sRGB, ITU-R BT.709 weights on linearised channels), in `[0, 1]`;
/// used to choose black or white text on a coloured cell.
pub fn luminance(color: RGBColor) -> f64 {
    let linear = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * linear(color.0) + 0.7152 * linear(color.1) + 0.0722 * linear(color.2)
}

fn to_u8(channel: f64) -> u8 {
    (channel * 255.0).round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_increasing_and_span_the_table() {
        assert_eq!(VIRIDIS_SAMPLES[0].0, 0);
        assert_eq!(VIRIDIS_SAMPLES[VIRIDIS_SAMPLES.len() - 1].0, 255);
        assert!(VIRIDIS_SAMPLES.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn sample_points_are_reproduced_exactly() {
        // Entry 128 of the published table is (0.127568, 0.566949, 0.550556) = (33, 145, 140).
        assert_eq!(viridis(128.0 / 255.0), RGBColor(33, 145, 140));
    }

    #[test]
    fn out_of_range_and_nan_are_clamped() {
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(viridis_scaled(2.0, (0.0, 4.0)), viridis(0.5));
    }

    #[test]
    fn luminance_of_black_and_white() {
        assert_eq!(luminance(RGBColor(0, 0, 0)), 0.0);
        assert!((luminance(RGBColor(255, 255, 255)) - 1.0).abs() < 1e-12);
    }
}
