//! Box plots (median, quartiles, whiskers to the furthest value within 1.5 IQR, the values
//! beyond as circles) of values per category and group (map size), side by side, with optional
//! markers per category (the tripod's mean speed).

use super::canvas::{drawing, padded_range, DrawingError, Figure, FONT, PALETTE};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The values of one group (a map size) in every category.
pub struct BoxGroup {
    /// The legend label.
    pub label: String,
    /// One list of values per category (may be empty).
    pub values: Vec<Vec<f64>>,
}

/// One chart of box plots.
pub struct BoxPanel {
    /// The chart's title.
    pub title: String,
    /// The value axis' label.
    pub y_label: String,
    /// The categories along the x axis.
    pub categories: Vec<String>,
    /// The groups, side by side in each category.
    pub groups: Vec<BoxGroup>,
    /// A marker per category, with its legend label.
    pub markers: Option<(String, Vec<Option<f64>>)>,
}

/// Panels side by side under one title.
pub struct BoxesFigure {
    /// The figure's title.
    pub title: String,
    /// The charts, left to right.
    pub panels: Vec<BoxPanel>,
}

impl Figure for BoxesFigure {
    fn size(&self) -> (u32, u32) {
        let per = if self.panels.iter().all(|p| p.categories.len() <= 1) {
            380
        } else {
            900
        };
        (per * self.panels.len() as u32, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawingError> {
        root.fill(&WHITE).map_err(drawing)?;
        let (title, body) = root.split_vertically(40);
        title.titled(&self.title, (FONT, 22)).map_err(drawing)?;
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, panel)?;
        }
        Ok(())
    }
}

/// Tukey's box: quartiles (linear interpolation, as numpy), whiskers at the furthest values
/// within 1.5 IQR of the box, and the values beyond them.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxStats {
    pub low_whisker: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub high_whisker: f64,
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// The box of `values` (None when empty).
    pub fn of(values: &[f64]) -> Option<BoxStats> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let quantile = |q: f64| {
            let at = q * (v.len() - 1) as f64;
            let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (at - lo as f64)
        };
        let (q1, median, q3) = (quantile(0.25), quantile(0.5), quantile(0.75));
        let (lo_fence, hi_fence) = (q1 - 1.5 * (q3 - q1), q3 + 1.5 * (q3 - q1));
        let inside: Vec<f64> = v
            .iter()
            .copied()
            .filter(|x| (lo_fence..=hi_fence).contains(x))
            .collect();
        Some(BoxStats {
            low_whisker: inside.first().copied().unwrap_or(q1),
            q1,
            median,
            q3,
            high_whisker: inside.last().copied().unwrap_or(q3),
            outliers: v
                .into_iter()
                .filter(|x| !(lo_fence..=hi_fence).contains(x))
                .collect(),
        })
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &BoxPanel,
) -> Result<(), DrawingError> {
    let n = panel.categories.len().max(1);
    let all = panel
        .groups
        .iter()
        .flat_map(|g| g.values.iter().flatten().copied())
        .chain(
            panel
                .markers
                .iter()
                .flat_map(|m| m.1.iter().flatten().copied()),
        );
    let y = padded_range(all);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, y)
        .map_err(drawing)?;
    let categories = panel.categories.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                categories.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc(&panel.y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(drawing)?;
    let groups = panel.groups.len().max(1) as f64;
    let slot = 0.8 / groups;
    let half = slot * 0.35;
    for (g, group) in panel.groups.iter().enumerate() {
        let colour = PALETTE[g % PALETTE.len()];
        let style = colour.stroke_width(2);
        let mut shapes: Vec<DynElement<'static, DB, (f64, f64)>> = Vec::new();
        for (i, values) in group.values.iter().enumerate() {
            let Some(b) = BoxStats::of(values) else {
                continue;
            };
            let x = i as f64 + (g as f64 - (groups - 1.0) / 2.0) * slot;
            let line =
                |a: (f64, f64), c: (f64, f64)| PathElement::new(vec![a, c], style).into_dyn();
            shapes.push(Rectangle::new([(x - half, b.q1), (x + half, b.q3)], style).into_dyn());
            shapes.push(line((x - half, b.median), (x + half, b.median)));
            shapes.push(line((x, b.q3), (x, b.high_whisker)));
            shapes.push(line((x, b.q1), (x, b.low_whisker)));
            shapes.push(line(
                (x - half / 2.0, b.high_whisker),
                (x + half / 2.0, b.high_whisker),
            ));
            shapes.push(line(
                (x - half / 2.0, b.low_whisker),
                (x + half / 2.0, b.low_whisker),
            ));
            for o in b.outliers {
                shapes.push(Circle::new((x, o), 3, colour.stroke_width(1)).into_dyn());
            }
        }
        chart
            .draw_series(shapes)
            .map_err(drawing)?
            .label(&group.label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.stroke_width(2))
            });
    }
    if let Some((label, marks)) = &panel.markers {
        let points: Vec<(f64, f64)> = marks
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|m| (i as f64, m)))
            .collect();
        chart
            .draw_series(
                points
                    .into_iter()
                    .map(|p| Cross::new(p, 8, RED.stroke_width(3))),
            )
            .map_err(drawing)?
            .label(label)
            .legend(|(x, y)| Cross::new((x + 7, y), 6, RED.stroke_width(3)));
    }
    super::canvas::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::BoxStats;

    #[test]
    fn tukey_boxes_as_numpy_computes_quartiles() {
        let b = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 100.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (3.0, 5.0, 7.0));
        assert_eq!((b.low_whisker, b.high_whisker), (1.0, 8.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert!(BoxStats::of(&[]).is_none());
        let one = BoxStats::of(&[0.5]).unwrap();
        assert_eq!(
            (one.low_whisker, one.median, one.high_whisker),
            (0.5, 0.5, 0.5)
        );
    }
}
