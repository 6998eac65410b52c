//! One gait's behaviour in the simulator: the gait diagram (when each foot touches the ground)
//! and the path of the body seen from above.

use super::canvas::{drawing, padded_range, DrawingError, Figure, FONT, PALETTE};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Each foot's ground contact per physics step.
pub struct GaitDiagram {
    /// The figure's title.
    pub title: String,
    /// Seconds per step.
    pub dt: f64,
    /// Which feet touch the ground, per step.
    pub contacts: Vec<[bool; LEG_COUNT]>,
    /// Legs (index 0 = leg 1) that are failed, labelled as such.
    pub failed: [bool; LEG_COUNT],
}

/// The base's (x, y) per step.
pub struct PathFigure {
    /// The figure's title.
    pub title: String,
    /// World (x, y) per step, m.
    pub path: Vec<(f64, f64)>,
}

impl Figure for GaitDiagram {
    fn size(&self) -> (u32, u32) {
        (1100, 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingError> {
        root.fill(&WHITE).map_err(drawing)?;
        let t_end = self.contacts.len() as f64 * self.dt;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(110)
            .build_cartesian_2d(0.0..t_end.max(self.dt), 0.0..LEG_COUNT as f64)
            .map_err(drawing)?;
        let failed = self.failed;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(LEG_COUNT * 2 + 1)
            .y_label_formatter(&|y| {
                let leg = (LEG_COUNT as f64 - y + 0.5).floor() as usize;
                if (y.fract() - 0.5).abs() < 1e-6 && (1..=LEG_COUNT).contains(&leg) {
                    if failed[leg - 1] {
                        format!("leg {leg} (failed)")
                    } else {
                        format!("leg {leg}")
                    }
                } else {
                    String::new()
                }
            })
            .x_desc("time (s)")
            .y_desc("foot in contact with the ground (filled)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(drawing)?;
        for leg in 0..LEG_COUNT {
            let row = (LEG_COUNT - 1 - leg) as f64;
            let colour = PALETTE[leg % 2];
            let mut start = None;
            let mut bars = Vec::new();
            for (i, c) in self
                .contacts
                .iter()
                .map(|c| c[leg])
                .chain([false])
                .enumerate()
            {
                match (c, start) {
                    (true, None) => start = Some(i),
                    (false, Some(s)) => {
                        bars.push(Rectangle::new(
                            [
                                (s as f64 * self.dt, row + 0.15),
                                (i as f64 * self.dt, row + 0.85),
                            ],
                            colour.filled(),
                        ));
                        start = None;
                    }
                    _ => {}
                }
            }
            chart.draw_series(bars).map_err(drawing)?;
        }
        Ok(())
    }
}

impl Figure for PathFigure {
    fn size(&self) -> (u32, u32) {
        (800, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingError> {
        root.fill(&WHITE).map_err(drawing)?;
        let x = padded_range(self.path.iter().map(|p| p.0));
        let y = padded_range(self.path.iter().map(|p| p.1));
        // The same scale on both axes, so turns look like turns.
        let span = (x.end - x.start).max(y.end - y.start).max(0.1);
        let (cx, cy) = ((x.start + x.end) / 2.0, (y.start + y.end) / 2.0);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(
                cx - span / 2.0..cx + span / 2.0,
                cy - span / 2.0..cy + span / 2.0,
            )
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_desc("x (m, the walking direction)")
            .y_desc("y (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(drawing)?;
        chart
            .draw_series(LineSeries::new(
                self.path.iter().copied(),
                PALETTE[0].stroke_width(2),
            ))
            .map_err(drawing)?
            .label("body path")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], PALETTE[0].stroke_width(2))
            });
        if let (Some(&first), Some(&last)) = (self.path.first(), self.path.last()) {
            chart
                .draw_series([Circle::new(first, 6, GREEN.filled())])
                .map_err(drawing)?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 8, y), 5, GREEN.filled()));
            chart
                .draw_series([Circle::new(last, 6, RED.filled())])
                .map_err(drawing)?
                .label("end")
                .legend(|(x, y)| Circle::new((x + 8, y), 5, RED.filled()));
        }
        super::canvas::legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    }
}
