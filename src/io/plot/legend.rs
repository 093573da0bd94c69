//! A legend drawn beside a plot rather than over it, where it can cover no
//! data whatever the data do.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The symbol of a legend entry.
#[derive(Debug, Clone, Copy)]
pub(super) enum Mark {
    /// A filled swatch: a curve's colour.
    Swatch(RGBColor),
    /// A line, solid or dashed.
    Line(RGBColor, bool),
    /// A dotted line (a reference level).
    Dotted(RGBColor),
    /// Monte Carlo σ with its interval: an open circle on a capped bar.
    Mc,
    /// A filled triangle (a curve leaving the plot).
    Triangle(RGBColor),
    /// A filled diamond with an outline (an optimum).
    Diamond(RGBColor),
    /// A filled square with an outline.
    Square(RGBColor),
    /// A filled downward triangle with an outline.
    Down(RGBColor),
}

/// Height of one entry, px.
pub(super) const LINE_PX: i32 = 22;

/// Draws `entries` in a framed box whose upper left corner is `at` on
/// `area`, `width` px wide; labels in `font_px` sans-serif. Returns the
/// box's height.
pub(super) fn draw<'a>(
    area: &DrawingArea<SVGBackend<'a>, Shift>,
    at: (i32, i32),
    width: i32,
    entries: &[(Mark, String)],
    font_px: u32,
) -> Result<i32, Box<dyn std::error::Error + 'a>> {
    if entries.is_empty() {
        return Ok(0);
    }
    let height = LINE_PX * entries.len() as i32 + 12;
    let (x0, y0) = at;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + width, y0 + height)],
        WHITE.filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + width, y0 + height)],
        BLACK.stroke_width(1),
    ))?;
    let font = ("sans-serif", font_px).into_font();
    for (k, (mark, label)) in entries.iter().enumerate() {
        let y = y0 + 6 + LINE_PX * k as i32 + LINE_PX / 2;
        let x = x0 + 10;
        symbol(area, *mark, (x, y))?;
        area.draw(&Text::new(
            label.clone(),
            (x + 32, y),
            TextStyle::from(font.clone()).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(height)
}

/// Draws one legend symbol, 22 px wide, its left end at `(x, y)`.
pub(super) fn symbol<'a>(
    area: &DrawingArea<SVGBackend<'a>, Shift>,
    mark: Mark,
    (x, y): (i32, i32),
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    match mark {
        Mark::Swatch(c) => area.draw(&Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.filled()))?,
        Mark::Line(c, false) => area.draw(&PathElement::new(
            vec![(x, y), (x + 22, y)],
            c.stroke_width(2),
        ))?,
        Mark::Line(c, true) => {
            for (a, b) in [(0, 8), (13, 21)] {
                area.draw(&PathElement::new(
                    vec![(x + a, y), (x + b, y)],
                    c.stroke_width(2),
                ))?;
            }
        }
        Mark::Dotted(c) => {
            for a in [0, 6, 12, 18] {
                area.draw(&PathElement::new(
                    vec![(x + a, y), (x + a + 2, y)],
                    c.stroke_width(2),
                ))?;
            }
        }
        Mark::Mc => {
            let c = x + 11;
            for path in [
                vec![(c, y - 8), (c, y + 8)],
                vec![(c - 3, y - 8), (c + 3, y - 8)],
                vec![(c - 3, y + 8), (c + 3, y + 8)],
            ] {
                area.draw(&PathElement::new(path, BLACK.stroke_width(1)))?;
            }
            area.draw(&Circle::new((c, y), 4, WHITE.filled()))?;
            area.draw(&Circle::new((c, y), 4, BLACK.stroke_width(2)))?;
        }
        Mark::Triangle(c) => area.draw(&TriangleMarker::new((x + 11, y), 6, c.filled()))?,
        Mark::Diamond(c) => {
            let p = diamond((x + 11, y), 7);
            area.draw(&Polygon::new(p.clone(), c.filled()))?;
            area.draw(&PathElement::new(closed(p), BLACK.stroke_width(1)))?;
        }
        Mark::Square(c) => {
            area.draw(&Rectangle::new(
                [(x + 6, y - 5), (x + 16, y + 5)],
                c.filled(),
            ))?;
            area.draw(&Rectangle::new(
                [(x + 6, y - 5), (x + 16, y + 5)],
                BLACK.stroke_width(1),
            ))?;
        }
        Mark::Down(c) => {
            let p = down((x + 11, y), 7);
            area.draw(&Polygon::new(p.clone(), c.filled()))?;
            area.draw(&PathElement::new(closed(p), BLACK.stroke_width(1)))?;
        }
    }
    Ok(())
}

/// The corners of a diamond of half-height `r` centred at `c`.
pub(super) fn diamond((x, y): (i32, i32), r: i32) -> Vec<(i32, i32)> {
    vec![
        (x, y - r),
        (x + r * 7 / 8, y),
        (x, y + r),
        (x - r * 7 / 8, y),
    ]
}

/// The corners of a downward triangle of half-height `r` centred at `c`.
pub(super) fn down((x, y): (i32, i32), r: i32) -> Vec<(i32, i32)> {
    vec![(x - r, y - r * 3 / 4), (x + r, y - r * 3 / 4), (x, y + r)]
}

/// A polygon's corners as a closed path (its outline).
pub(super) fn closed(mut p: Vec<(i32, i32)>) -> Vec<(i32, i32)> {
    if let Some(&first) = p.first() {
        p.push(first);
    }
    p
}
