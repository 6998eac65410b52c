//! Figures drawn in Rust with plotters, each written as PNG and SVG from the same drawing code.
//! Text uses the DejaVu Sans font embedded in the binary, so PNGs render the same on a machine
//! without fonts.

mod boxes;
mod canvas;
mod gait;
mod progress;

pub use boxes::{BoxGroup, BoxPanel, BoxesFigure};
pub use canvas::{drawing, legend, padded_range, save, DrawingError, Figure, FONT, PALETTE};
pub use gait::{GaitDiagram, PathFigure};
pub use progress::{ProgressFigure, SizeSeries};
