//! The sweep's figure, drawn from its rows.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, draw_png, legend, line, plot_error};
use crate::error::Result;

/// The metrics a sweep's figure shows: (field, axis title).
const SWEEP_METRICS: [(&str, &str); 4] = [
    ("time_s", "time (s)"),
    ("goal_error_m", "goal error (m)"),
    ("max_deviation_m", "max deviation (m)"),
    ("wall_contact_s", "wall contact (s)"),
];

/// The most values along either axis of a heat map that still labels its cells.
const HEAT_MAP_LABELLED: usize = 12;

fn sweep_metric(row: &crate::sweep::RowResult, field: &str) -> f64 {
    let m = &row.metrics;
    match field {
        "time_s" => m.time_s,
        "goal_error_m" => m.goal_error_m,
        "max_deviation_m" => m.max_deviation_m,
        _ => m.wall_contact_s,
    }
}

/// The sweep's figure: with one varied key, each metric against the value, a line per robot
/// and mode; with two, a heat map per metric (of the first robot and mode); otherwise each
/// metric by row.
pub fn sweep_plot(doc: &crate::sweep::SweepDoc) -> Result<Vec<u8>> {
    let varied = &doc.sweep.spec.varied;
    let palette = crate::scenario::RUN_PALETTE;
    draw_png((1200, 900), |root| {
        let areas = root.split_evenly((2, 2));
        for (area, (field, title)) in areas.iter().zip(SWEEP_METRICS) {
            match varied.len() {
                2 => sweep_heat_map(area, doc, field, title)?,
                n => {
                    // The x of a row: the value when every value is a number, else its place.
                    let values: &[String] = if n == 1 { &varied[0].values } else { &[] };
                    let numeric: Option<Vec<f64>> =
                        values.iter().map(|v| v.parse::<f64>().ok()).collect();
                    let x_of = |row: &crate::sweep::RowResult| -> f64 {
                        match (&numeric, n) {
                            (Some(xs), 1) => values
                                .iter()
                                .position(|v| *v == row.row.values[0])
                                .map_or(0.0, |i| xs[i]),
                            (None, 1) => values
                                .iter()
                                .position(|v| *v == row.row.values[0])
                                .map_or(0.0, |i| i as f64),
                            _ => row.row.index as f64,
                        }
                    };
                    let xs: Vec<f64> = doc.rows.iter().map(&x_of).collect();
                    let (x0, x1) = xs
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                            (a.min(x), b.max(x))
                        });
                    let (x0, x1) = if x1 > x0 {
                        (x0, x1)
                    } else {
                        (x0 - 1.0, x0 + 1.0)
                    };
                    let y1 = doc
                        .rows
                        .iter()
                        .map(|r| sweep_metric(r, field))
                        .fold(0.0, f64::max)
                        * 1.1
                        + 1e-6;
                    let x_title = if n == 1 {
                        varied[0].key.as_str()
                    } else {
                        "row"
                    };
                    let mut chart = ChartBuilder::on(area)
                        .caption(title, (FONT, 18))
                        .margin(12)
                        .x_label_area_size(40)
                        .y_label_area_size(56)
                        .build_cartesian_2d(x0..x1, 0.0..y1)
                        .map_err(plot_error)?;
                    chart
                        .configure_mesh()
                        .x_desc(x_title)
                        .y_desc(title)
                        .label_style((FONT, 13))
                        .x_label_formatter(&|x| match (&numeric, n) {
                            (None, 1) => values
                                .get(x.round().max(0.0) as usize)
                                .cloned()
                                .unwrap_or_default(),
                            _ => format!("{x:.2}"),
                        })
                        .draw()
                        .map_err(plot_error)?;
                    let mut series_index = 0;
                    for &robot in &doc.sweep.spec.robots {
                        for &mode in &doc.sweep.spec.modes {
                            let points: Vec<(f64, f64)> = doc
                                .rows
                                .iter()
                                .filter(|r| r.row.robot == robot && r.row.mode == mode)
                                .map(|r| (x_of(r), sweep_metric(r, field)))
                                .collect();
                            let [r, g, b] = palette[series_index % palette.len()];
                            series_index += 1;
                            let colour = RGBColor(r, g, b);
                            line(
                                &mut chart,
                                points.clone(),
                                colour,
                                &format!("{} {}", robot.as_str(), mode.as_str()),
                            )?;
                            chart
                                .draw_series(
                                    points.iter().map(|&p| Circle::new(p, 3, colour.filled())),
                                )
                                .map_err(plot_error)?;
                        }
                    }
                    legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
                }
            }
        }
        Ok(())
    })
}

fn sweep_heat_map(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    doc: &crate::sweep::SweepDoc,
    field: &str,
    title: &str,
) -> Result<()> {
    let spec = &doc.sweep.spec;
    let (a, b) = (&spec.varied[0], &spec.varied[1]);
    let (robot, mode) = (spec.robots[0], spec.modes[0]);
    let cells: Vec<(usize, usize, f64)> = doc
        .rows
        .iter()
        .filter(|r| r.row.robot == robot && r.row.mode == mode)
        .filter_map(|r| {
            let i = a.values.iter().position(|v| *v == r.row.values[0])?;
            let j = b.values.iter().position(|v| *v == r.row.values[1])?;
            Some((i, j, sweep_metric(r, field)))
        })
        .collect();
    let high = cells.iter().map(|c| c.2).fold(1e-9, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{title}, {} {}", robot.as_str(), mode.as_str()),
            (FONT, 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..a.values.len() as f64, 0.0..b.values.len() as f64)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(a.key.as_str())
        .y_desc(b.key.as_str())
        .x_labels(a.values.len() + 1)
        .y_labels(b.values.len() + 1)
        .x_label_formatter(&|x| {
            a.values
                .get(x.floor() as usize)
                .cloned()
                .unwrap_or_default()
        })
        .y_label_formatter(&|y| {
            b.values
                .get(y.floor() as usize)
                .cloned()
                .unwrap_or_default()
        })
        .label_style((FONT, 13))
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(cells.iter().map(|&(i, j, v)| {
            let t = v / high;
            let colour = RGBColor(
                (30.0 + 225.0 * t) as u8,
                (60.0 + 120.0 * (1.0 - t)) as u8,
                (200.0 * (1.0 - t) + 30.0) as u8,
            );
            Rectangle::new(
                [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)],
                colour.filled(),
            )
        }))
        .map_err(plot_error)?;
    // Values on the cells while they are wide enough to read (not on a 100 × 100 grid).
    if a.values.len() > HEAT_MAP_LABELLED || b.values.len() > HEAT_MAP_LABELLED {
        return Ok(());
    }
    chart
        .draw_series(cells.iter().map(|&(i, j, v)| {
            Text::new(
                format!("{v:.3}"),
                (i as f64 + 0.35, j as f64 + 0.55),
                (FONT, 13).into_font().color(&WHITE),
            )
        }))
        .map_err(plot_error)?;
    Ok(())
}
