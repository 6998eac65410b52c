//! Box plots (median, quartiles, whiskers to the furthest value within 1.5 IQR) of values per
//! category and group (map size), side by side, with optional markers per category (the
//! tripod's mean speed).

use super::{drawing, padded_range, Figure, FONT, PALETTE};
use plotters::coord::Shift;
use plotters::data::Quartiles;
use plotters::prelude::*;

/// The values of one group (a map size) in every category.
pub struct BoxGroup {
    pub label: String,
    /// One list of values per category (may be empty).
    pub values: Vec<Vec<f64>>,
}

/// One chart of box plots.
pub struct BoxPanel {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<BoxGroup>,
    /// A marker per category, with its legend label.
    pub markers: Option<(String, Vec<Option<f64>>)>,
}

/// Panels side by side under one title.
pub struct BoxesFigure {
    pub title: String,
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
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

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &BoxPanel,
) -> Result<(), String> {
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
        .build_cartesian_2d((0..n).into_segmented(), (y.start as f32)..(y.end as f32))
        .map_err(drawing)?;
    let categories = panel.categories.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => categories.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc(&panel.y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(drawing)?;
    let groups = panel.groups.len().max(1) as f64;
    let width = (60.0 / groups).clamp(10.0, 40.0);
    for (g, group) in panel.groups.iter().enumerate() {
        let colour = PALETTE[g % PALETTE.len()];
        let offset = (g as f64 - (groups - 1.0) / 2.0) * (width + 6.0);
        let boxes: Vec<_> = group
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.is_empty())
            .map(|(i, v)| {
                Boxplot::new_vertical(SegmentValue::CenterOf(i), &Quartiles::new(v))
                    .width(width as u32)
                    .offset(offset)
                    .style(colour.stroke_width(2))
            })
            .collect();
        chart
            .draw_series(boxes)
            .map_err(drawing)?
            .label(&group.label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.stroke_width(2))
            });
    }
    if let Some((label, marks)) = &panel.markers {
        let points: Vec<_> = marks
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|m| (SegmentValue::CenterOf(i), m as f32)))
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
    super::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}
