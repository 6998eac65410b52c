//! Progress over evaluations: max speed, mean speed and coverage, with the mean over a size's
//! maps as a line and their min-max as a band, one colour per size.

use super::canvas::{drawing, padded_range, DrawingError, Figure, FONT, PALETTE};
use gaitmap_common::qd::quality::LogEntry;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The logs of the maps of one size.
pub struct SizeSeries {
    /// The maps' niches.
    pub niches: usize,
    /// Seconds per evaluation (performances are metres per this long).
    pub duration: f64,
    /// One log per map.
    pub logs: Vec<Vec<LogEntry>>,
}

/// Max and mean speed and coverage over evaluations, one colour per map size.
pub struct ProgressFigure {
    /// The sizes, smallest first.
    pub sizes: Vec<SizeSeries>,
}

/// An evaluation count on an axis that runs to `x_max`, short enough that a dozen fit under a
/// panel: "1.5M" past a million, "120k" past ten thousand, digits below.
fn evaluations_label(x: f64, x_max: f64) -> String {
    if x_max >= 1e6 {
        format!("{:.1}M", x / 1e6)
    } else if x_max >= 1e4 {
        format!("{:.0}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

/// One log line's (evaluations, mean, min, max) of a value over the maps of a size.
type BandPoint = (f64, f64, f64, f64);

/// Per log line: the band of `value` over the maps.
fn band(series: &SizeSeries, value: &dyn Fn(&LogEntry) -> f64) -> Vec<BandPoint> {
    let lines = series.logs.iter().map(Vec::len).min().unwrap_or(0);
    let step = (lines / 400).max(1);
    (0..lines)
        .step_by(step)
        .chain((lines > 0).then(|| lines - 1))
        .map(|i| {
            let vals: Vec<f64> = series.logs.iter().map(|l| value(&l[i])).collect();
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let min = vals.iter().cloned().fold(f64::INFINITY, f64::min);
            let max = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            (series.logs[0][i].evaluations as f64, mean, min, max)
        })
        .collect()
}

impl Figure for ProgressFigure {
    fn size(&self) -> (u32, u32) {
        (1500, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingError> {
        root.fill(&WHITE).map_err(drawing)?;
        let (title, body) = root.split_vertically(40);
        title
            .titled(
                "Map building progress: mean over maps (line), min-max (band)",
                (FONT, 22),
            )
            .map_err(drawing)?;
        let panels = body.split_evenly((1, 3));
        type Value = Box<dyn Fn(&LogEntry, &SizeSeries) -> f64>;
        let metrics: [(&str, &str, Value); 3] = [
            (
                "Best speed",
                "max speed (m/s)",
                Box::new(|e, s| e.max / s.duration),
            ),
            (
                "Mean speed of the elites",
                "mean speed (m/s)",
                Box::new(|e, s| e.mean / s.duration),
            ),
            (
                "Coverage",
                "niches filled (share)",
                Box::new(|e, s| e.archive_size as f64 / s.niches as f64),
            ),
        ];
        for (panel, (name, y_label, value)) in panels.iter().zip(metrics.iter()) {
            let bands: Vec<(usize, Vec<BandPoint>)> = self
                .sizes
                .iter()
                .map(|s| (s.niches, band(s, &|e| value(e, s))))
                .collect();
            let x_max = bands
                .iter()
                .flat_map(|(_, b)| b.iter().map(|p| p.0))
                .fold(1.0, f64::max);
            let y = padded_range(
                bands
                    .iter()
                    .flat_map(|(_, b)| b.iter().flat_map(|p| [p.2, p.3])),
            );
            let mut chart = ChartBuilder::on(panel)
                .caption(*name, (FONT, 18))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(65)
                .build_cartesian_2d(0.0..x_max, y)
                .map_err(drawing)?;
            chart
                .configure_mesh()
                .x_desc("evaluations")
                .y_desc(*y_label)
                .x_label_formatter(&|x| evaluations_label(*x, x_max))
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()
                .map_err(drawing)?;
            for (i, (niches, points)) in bands.iter().enumerate() {
                let colour = PALETTE[i % PALETTE.len()];
                let outline: Vec<(f64, f64)> = points
                    .iter()
                    .map(|p| (p.0, p.3))
                    .chain(points.iter().rev().map(|p| (p.0, p.2)))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        outline,
                        colour.mix(0.2).filled(),
                    )))
                    .map_err(drawing)?;
                chart
                    .draw_series(LineSeries::new(
                        points.iter().map(|p| (p.0, p.1)),
                        colour.stroke_width(2),
                    ))
                    .map_err(drawing)?
                    .label(format!("{niches} niches"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
            }
            super::canvas::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::evaluations_label;

    #[test]
    fn axis_labels_stay_short_at_every_budget() {
        assert_eq!(evaluations_label(120_000.0, 200_000.0), "120k");
        assert_eq!(evaluations_label(10_000.0, 60_000.0), "10k");
        assert_eq!(evaluations_label(1_500_000.0, 40_000_000.0), "1.5M");
        assert_eq!(evaluations_label(500.0, 4_980.0), "500");
    }
}
