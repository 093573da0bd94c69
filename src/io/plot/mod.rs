//! SVG figures, rendered by plotters into strings (no font files needed:
//! the SVG backend writes text as `<text>` elements), one module per
//! figure beside the shared axes and colours.

use crate::io::ExportError;

/// The legend symbol of Monte Carlo σ with its interval at `(x, y)` in
/// colour `c`: a bar with caps and an open circle that hides the bar inside
/// it (a bar through an empty circle reads as φ).
macro_rules! mc_symbol {
    ($x:expr, $y:expr, $c:expr) => {
        EmptyElement::at(($x + 10, $y))
            + PathElement::new(vec![(0, -8), (0, 8)], BLACK.stroke_width(1))
            + PathElement::new(vec![(-3, -8), (3, -8)], BLACK.stroke_width(1))
            + PathElement::new(vec![(-3, 8), (3, 8)], BLACK.stroke_width(1))
            + Circle::new((0, 0), 4, WHITE.filled())
            + Circle::new((0, 0), 4, $c.stroke_width(2))
    };
}

mod allan;
mod axis;
mod colour;
mod curves;
mod dwell;
mod fig2;
mod heatmap;
mod legend;
mod loglog;
mod schemes;
mod sweep;
mod text;
mod validity;

pub use allan::{allan, record_allan};
pub use axis::{log_labels, log_ticks, tick_label};
pub use curves::{Curve, Layout, Legend, Palette, clip_at, curves, y_max};
pub use dwell::dwell;
pub use fig2::fig2_panel;
pub use heatmap::ratio_heatmaps;
pub use loglog::{LogGuide, LogLine, LogMarkers, LogMarks, LogPlot, Shape, loglog};
pub use schemes::{budget as schemes_budget, schemes, time_to_accuracy};
pub use sweep::{MAX_SLICES, SweepPlots, sweep_plots};
pub use validity::validity_map;

/// A drawing error as an export error, for the plot `what`.
fn failed(what: &str) -> impl FnOnce(Box<dyn std::error::Error + '_>) -> ExportError + '_ {
    move |e| ExportError::Plot {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// A point of a curve.
pub type Point = (f64, f64);
