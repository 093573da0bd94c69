//! Colours: viridis for ordered series, ten distinct colours for series
//! that must be told apart, a diverging scale for ratios.

use plotters::style::RGBColor;

/// Seven steps of viridis: ordered, and ordered in lightness, so the
/// azimuths stay in order in greyscale too.
const VIRIDIS: [RGBColor; 7] = [
    RGBColor(68, 1, 84),
    RGBColor(68, 57, 131),
    RGBColor(49, 104, 142),
    RGBColor(33, 145, 140),
    RGBColor(53, 183, 121),
    RGBColor(144, 215, 67),
    RGBColor(220, 210, 30),
];

/// Colour of curve `i` of `n`.
pub(super) fn colour(i: usize, n: usize) -> RGBColor {
    if n <= 1 {
        return VIRIDIS[0];
    }
    VIRIDIS[(i * (VIRIDIS.len() - 1) + (n - 1) / 2) / (n - 1)]
}

/// Ten colours of distinct hue, each unlike its neighbours (the
/// "category10" order of d3 and matplotlib), for curves that cross or
/// crowd, where colour must tell apart what position cannot.
const DISTINCT: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// How many curves [`distinct`] tells apart.
pub(super) const MAX_DISTINCT: usize = DISTINCT.len();

/// Colour of curve `i` among curves that must be told apart (repeats
/// after [`MAX_DISTINCT`]; callers keep below it).
pub(super) fn distinct(i: usize) -> RGBColor {
    DISTINCT[i % DISTINCT.len()]
}

/// A diverging colour for `v` in [−1, 1]: blue, white, red.
pub(super) fn diverging(v: f64) -> RGBColor {
    let v = v.clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if v < 0.0 {
        let t = -v;
        RGBColor(
            mix(255.0, 33.0, t),
            mix(255.0, 102.0, t),
            mix(255.0, 172.0, t),
        )
    } else {
        RGBColor(
            mix(255.0, 178.0, v),
            mix(255.0, 24.0, v),
            mix(255.0, 43.0, v),
        )
    }
}
