//! What every figure shares: the font and palette, the [`Figure`] trait that draws onto any
//! plotters backend, the drawing error, legends and axis ranges, and saving a figure as PNG
//! and SVG.

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The family every figure's text uses.
pub const FONT: &str = "sans-serif";

/// Colours per map size (or series), in order.
pub const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// A figure drawn onto any plotters backend.
pub trait Figure {
    /// Pixels (PNG) or points (SVG).
    fn size(&self) -> (u32, u32);
    /// Draws the figure onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingError>;
}

/// A drawing that plotters could not make (its message: plotters' errors are generic over the
/// backend, so one type holds them all).
#[derive(Debug, thiserror::Error)]
#[error("drawing failed: {0}")]
pub struct DrawingError(String);

/// Turns any drawing error into a [`DrawingError`].
pub fn drawing<E: std::fmt::Display>(e: E) -> DrawingError {
    DrawingError(e.to_string())
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font always parses; a failure would leave only the SVG text readable.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Writes `stem.png` and `stem.svg` (each first under a temporary name, then renamed).
pub fn save(figure: &impl Figure, stem: &Path) -> Result<Vec<PathBuf>> {
    register_font();
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let png = stem.with_extension("png");
    let partial = stem.with_extension("partial.png");
    {
        let root = BitMapBackend::new(&partial, figure.size()).into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(drawing)?;
    }
    std::fs::rename(&partial, &png).with_context(|| format!("cannot write {}", png.display()))?;
    let svg = stem.with_extension("svg");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(drawing)?;
    }
    gaitmap_common::util::files::write_atomic(&svg, text.as_bytes())
        .with_context(|| format!("cannot write {}", svg.display()))?;
    Ok(vec![png, svg])
}

/// Draws a chart's legend (its labelled series) in the figures' common style.
pub fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingError>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .draw()
        .map_err(drawing)
}

/// The range of `values` with margins, never empty.
pub fn padded_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    // More room above, where the legends go.
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad)..(hi + 2.5 * pad)
}
