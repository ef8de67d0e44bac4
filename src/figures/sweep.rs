//! The sweep's figure, drawn from its rows in two passes (their ranges, then the drawing), so a
//! sweep of any size is drawn without holding its rows: a line keeps at most
//! [`LINE_POINTS_MAX`] points, a heat map draws its cells as the rows stream by.

use std::collections::HashMap;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, draw_png, legend, line, plot_error};
use crate::error::Result;
use crate::scenario::RUN_PALETTE;
use crate::sweep::{RowResult, SweepRows, SweepSpec, Values};

/// The metrics a sweep's figure shows: (field, axis title).
const SWEEP_METRICS: [(&str, &str); 4] = [
    ("time_s", "time (s)"),
    ("goal_error_m", "goal error (m)"),
    ("max_deviation_m", "max deviation (m)"),
    ("wall_contact_s", "wall contact (s)"),
];

/// The most values along either axis of a heat map that still labels its cells.
const HEAT_MAP_LABELLED: usize = 12;

/// The most points a line keeps as they are. A longer one keeps, of each of [`LINE_BINS`]
/// equal stretches of x, its first, lowest, highest and last point: the shape a plot 600
/// pixels wide can show.
pub const LINE_POINTS_MAX: usize = 4096;

/// The stretches of x a line longer than [`LINE_POINTS_MAX`] is reduced to.
const LINE_BINS: usize = 1024;

/// Each value's place among `values`, to look a row's value up by (a repeated value at its
/// first place).
fn places_of(values: &Values) -> HashMap<String, usize> {
    let mut places = HashMap::with_capacity(values.len());
    for (i, v) in values.iter().enumerate() {
        places.entry(v.into_owned()).or_insert(i);
    }
    places
}

/// For a list that repeats a value, each value's first place; `None` when none repeats (a
/// range, whose values climb, never does: nothing is held for it).
fn first_places(values: &Values) -> Option<Vec<usize>> {
    let Values::List(values) = values else {
        return None;
    };
    let mut sorted: Vec<usize> = (0..values.len()).collect();
    sorted.sort_by(|&a, &b| values[a].cmp(&values[b]).then(a.cmp(&b)));
    if sorted.windows(2).all(|w| values[w[0]] != values[w[1]]) {
        return None;
    }
    let mut first: Vec<usize> = (0..values.len()).collect();
    for run in sorted.chunk_by(|&a, &b| values[a] == values[b]) {
        for &i in run {
            first[i] = run[0];
        }
    }
    Some(first)
}

fn sweep_metric(row: &RowResult, field: &str) -> f64 {
    let m = &row.metrics;
    match field {
        "time_s" => m.time_s,
        "goal_error_m" => m.goal_error_m,
        "max_deviation_m" => m.max_deviation_m,
        _ => m.wall_contact_s,
    }
}

/// Where a row stands along the x axis of the line figures: with one varied key, its value
/// when every value is a number, else the value's place; with more keys (or none), its index.
/// A row's value is found from its index, as [`SweepSpec::row`] lays the rows out, so the axis
/// holds nothing per value but where a repeated value first stands.
struct XAxis<'a> {
    /// The one varied key's values (empty with more keys or none).
    values: &'a Values,
    /// Rows per value: one for each robot and mode.
    rows_per_value: usize,
    /// Whether every value is a number.
    numeric: bool,
    /// For a list that repeats a value: each value's first place (else each is its own).
    first_places: Option<Vec<usize>>,
}

impl<'a> XAxis<'a> {
    fn new(spec: &'a SweepSpec) -> Self {
        const NONE: &Values = &Values::List(Vec::new());
        let values: &Values = match spec.varied.as_slice() {
            [one] => &one.values,
            _ => NONE,
        };
        XAxis {
            values,
            rows_per_value: (spec.robots.len() * spec.modes.len()).max(1),
            numeric: matches!(values, Values::Range { .. })
                || values.iter().all(|v| v.parse::<f64>().is_ok()),
            first_places: first_places(values),
        }
    }

    fn by_value(&self) -> bool {
        !self.values.is_empty()
    }

    /// The first place of the row's value among the values.
    fn place(&self, row: &RowResult) -> Option<usize> {
        let value = &row.row.values[0];
        let place = (row.row.index / self.rows_per_value) % self.values.len();
        let place = if self.values.get(place).is_some_and(|v| v == value.as_str()) {
            place
        } else {
            // A row laid out otherwise: look its value up.
            self.values.iter().position(|v| v == value.as_str())?
        };
        Some(
            self.first_places
                .as_ref()
                .map_or(place, |first| first[place]),
        )
    }

    fn x_of(&self, row: &RowResult) -> f64 {
        if !self.by_value() {
            return row.row.index as f64;
        }
        let place = self.place(row);
        if self.numeric {
            place.map_or(0.0, |i| {
                self.values
                    .get(i)
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(0.0)
            })
        } else {
            place.map_or(0.0, |i| i as f64)
        }
    }

    fn label(&self, x: f64) -> String {
        match (self.numeric, self.by_value()) {
            (false, true) => self
                .values
                .get(x.round().max(0.0) as usize)
                .unwrap_or_default()
                .into_owned(),
            _ => format!("{x:.2}"),
        }
    }
}

/// What the first pass over the rows finds: the x range, each metric's highest value (over
/// every row, and over the heat map's robot and mode), and each line's length.
struct Ranges {
    x: (f64, f64),
    y_max: [f64; 4],
    heat_max: [f64; 4],
    /// Rows per (robot, mode) line, in the lines' order.
    line_rows: Vec<usize>,
}

/// The lines a row is on: those of its robot and mode, counted robot-major as the legend is.
fn lines_of(spec: &SweepSpec, row: &RowResult) -> impl Iterator<Item = usize> {
    let modes = spec.modes.len();
    (0..spec.robots.len() * modes).filter(move |&series| {
        spec.robots[series / modes] == row.row.robot && spec.modes[series % modes] == row.row.mode
    })
}

fn ranges(rows: &dyn SweepRows, axis: &XAxis<'_>) -> Result<Ranges> {
    let spec = &rows.info().spec;
    let mut ranges = Ranges {
        x: (f64::INFINITY, f64::NEG_INFINITY),
        y_max: [0.0; 4],
        heat_max: [1e-9; 4],
        line_rows: vec![0; spec.robots.len() * spec.modes.len()],
    };
    rows.for_each_row(&mut |row| {
        let x = axis.x_of(row);
        ranges.x = (ranges.x.0.min(x), ranges.x.1.max(x));
        let in_heat_map = row.row.robot == spec.robots[0] && row.row.mode == spec.modes[0];
        for (m, (field, _)) in SWEEP_METRICS.iter().enumerate() {
            let v = sweep_metric(row, field);
            ranges.y_max[m] = ranges.y_max[m].max(v);
            if in_heat_map {
                ranges.heat_max[m] = ranges.heat_max[m].max(v);
            }
        }
        for series in lines_of(spec, row) {
            ranges.line_rows[series] += 1;
        }
        Ok(())
    })?;
    Ok(ranges)
}

/// The sweep's figure: with one varied key, each metric against the value, a line per robot
/// and mode; with two, a heat map per metric (of the first robot and mode); otherwise each
/// metric by row.
pub fn sweep_plot(rows: &dyn SweepRows) -> Result<Vec<u8>> {
    let spec = &rows.info().spec;
    let axis = XAxis::new(spec);
    let ranges = ranges(rows, &axis)?;
    draw_png((1200, 900), |root| {
        let areas = root.split_evenly((2, 2));
        for (m, (area, (field, title))) in areas.iter().zip(SWEEP_METRICS).enumerate() {
            if spec.varied.len() == 2 {
                sweep_heat_map(area, rows, field, title, ranges.heat_max[m])?;
            } else {
                sweep_lines(area, rows, &axis, &ranges, m)?;
            }
        }
        Ok(())
    })
}

/// One metric's lines, a line (with a dot per point) for each robot and mode.
fn sweep_lines(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    rows: &dyn SweepRows,
    axis: &XAxis<'_>,
    ranges: &Ranges,
    metric: usize,
) -> Result<()> {
    let spec = &rows.info().spec;
    let (field, title) = SWEEP_METRICS[metric];
    let (x0, x1) = if ranges.x.1 > ranges.x.0 {
        ranges.x
    } else {
        (ranges.x.0 - 1.0, ranges.x.0 + 1.0)
    };
    let y1 = ranges.y_max[metric] * 1.1 + 1e-6;
    let x_title = match spec.varied.as_slice() {
        [one] => one.key.as_str(),
        _ => "row",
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
        .x_label_formatter(&|x| axis.label(*x))
        .draw()
        .map_err(plot_error)?;
    let mut lines: Vec<LinePoints> = ranges
        .line_rows
        .iter()
        .map(|&n| LinePoints::new(n, (x0, x1)))
        .collect();
    rows.for_each_row(&mut |row| {
        for series in lines_of(spec, row) {
            lines[series].push((axis.x_of(row), sweep_metric(row, field)));
        }
        Ok(())
    })?;
    for (series, points) in lines.into_iter().enumerate() {
        let (robot, mode) = (
            spec.robots[series / spec.modes.len()],
            spec.modes[series % spec.modes.len()],
        );
        let points = points.into_points();
        let [r, g, b] = RUN_PALETTE[series % RUN_PALETTE.len()];
        let colour = RGBColor(r, g, b);
        line(
            &mut chart,
            points.clone(),
            colour,
            &format!("{} {}", robot.as_str(), mode.as_str()),
        )?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(plot_error)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, 12)
}

/// A point as it came: (its place in the order they came, the point).
type Seen = (usize, (f64, f64));

/// A line's points as they stream by: all of them while it has at most [`LINE_POINTS_MAX`],
/// else, per stretch of x, the first, lowest, highest and last (in the order they came).
enum LinePoints {
    All(Vec<(f64, f64)>),
    Reduced {
        x_range: (f64, f64),
        /// Per stretch: (arrival, point) of its first, lowest, highest and last point.
        bins: Vec<Option<[Seen; 4]>>,
        arrived: usize,
    },
}

impl LinePoints {
    fn new(rows: usize, x_range: (f64, f64)) -> Self {
        if rows <= LINE_POINTS_MAX {
            LinePoints::All(Vec::with_capacity(rows))
        } else {
            LinePoints::Reduced {
                x_range,
                bins: vec![None; LINE_BINS],
                arrived: 0,
            }
        }
    }

    fn push(&mut self, p: (f64, f64)) {
        match self {
            LinePoints::All(points) => points.push(p),
            LinePoints::Reduced {
                x_range: (x0, x1),
                bins,
                arrived,
            } => {
                let t = (p.0 - *x0) / (*x1 - *x0);
                let bin = ((t * LINE_BINS as f64).floor().max(0.0) as usize).min(LINE_BINS - 1);
                let seen = (*arrived, p);
                *arrived += 1;
                match &mut bins[bin] {
                    None => bins[bin] = Some([seen; 4]),
                    Some([_, low, high, last]) => {
                        if p.1 < low.1.1 {
                            *low = seen;
                        }
                        if p.1 > high.1.1 {
                            *high = seen;
                        }
                        *last = seen;
                    }
                }
            }
        }
    }

    fn into_points(self) -> Vec<(f64, f64)> {
        match self {
            LinePoints::All(points) => points,
            LinePoints::Reduced { bins, .. } => {
                let mut kept: Vec<Seen> = bins.into_iter().flatten().flatten().collect();
                kept.sort_by_key(|&(arrival, _)| arrival);
                kept.dedup_by_key(|&mut (arrival, _)| arrival);
                kept.into_iter().map(|(_, p)| p).collect()
            }
        }
    }
}

/// One metric as a heat map over the two varied keys, of the first robot and mode, its cells
/// drawn as the rows stream by; `high` is the metric's highest value there.
fn sweep_heat_map(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    rows: &dyn SweepRows,
    field: &str,
    title: &str,
    high: f64,
) -> Result<()> {
    let spec = &rows.info().spec;
    let (a, b) = (&spec.varied[0], &spec.varied[1]);
    let (robot, mode) = (spec.robots[0], spec.modes[0]);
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
                .unwrap_or_default()
                .into_owned()
        })
        .y_label_formatter(&|y| {
            b.values
                .get(y.floor() as usize)
                .unwrap_or_default()
                .into_owned()
        })
        .label_style((FONT, 13))
        .draw()
        .map_err(plot_error)?;
    // Values on the cells while they are wide enough to read (not on a 100 × 100 grid).
    let labelled = a.values.len() <= HEAT_MAP_LABELLED && b.values.len() <= HEAT_MAP_LABELLED;
    let (a_places, b_places) = (places_of(&a.values), places_of(&b.values));
    let mut labels = Vec::new();
    rows.for_each_row(&mut |r| {
        if r.row.robot != robot || r.row.mode != mode {
            return Ok(());
        }
        let (Some(&i), Some(&j)) = (
            a_places.get(r.row.values[0].as_str()),
            b_places.get(r.row.values[1].as_str()),
        ) else {
            return Ok(());
        };
        let v = sweep_metric(r, field);
        let t = v / high;
        let colour = RGBColor(
            (30.0 + 225.0 * t) as u8,
            (60.0 + 120.0 * (1.0 - t)) as u8,
            (200.0 * (1.0 - t) + 30.0) as u8,
        );
        let (x, y) = (i as f64, j as f64);
        chart
            .plotting_area()
            .draw(&Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                colour.filled(),
            ))
            .map_err(plot_error)?;
        if labelled {
            labels.push((x, y, v));
        }
        Ok(())
    })?;
    chart
        .draw_series(labels.iter().map(|&(x, y, v)| {
            Text::new(
                format!("{v:.3}"),
                (x + 0.35, y + 0.55),
                (FONT, 13).into_font().color(&WHITE),
            )
        }))
        .map_err(plot_error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_line_keeps_every_point_and_a_long_one_its_shape() {
        let mut short = LinePoints::new(3, (0.0, 2.0));
        for p in [(0.0, 1.0), (1.0, 5.0), (2.0, 2.0)] {
            short.push(p);
        }
        assert_eq!(short.into_points(), [(0.0, 1.0), (1.0, 5.0), (2.0, 2.0)]);
        let n = LINE_POINTS_MAX * 10;
        let x_max = (n - 1) as f64;
        let mut long = LinePoints::new(n, (0.0, x_max));
        let y = |i: usize| ((i * 7919) % 1000) as f64 + if i == 12_345 { 5000.0 } else { 0.0 };
        for i in 0..n {
            long.push((i as f64, y(i)));
        }
        let kept = long.into_points();
        assert!(
            kept.len() <= 4 * LINE_BINS && kept.len() < n,
            "{}",
            kept.len()
        );
        assert_eq!(kept.first(), Some(&(0.0, y(0))));
        assert_eq!(kept.last(), Some(&(x_max, y(n - 1))));
        assert!(kept.contains(&(12_345.0, y(12_345))), "the peak is kept");
        assert!(
            kept.windows(2).all(|w| w[0].0 < w[1].0),
            "in the order they came"
        );
    }

    #[test]
    fn a_repeated_value_stands_at_its_first_place() {
        let values = Values::List(["b", "a", "b", "c", "a"].map(String::from).into());
        assert_eq!(first_places(&values), Some(vec![0, 1, 0, 3, 1]));
        let distinct = Values::List(["1", "2", "3"].map(String::from).into());
        assert_eq!(first_places(&distinct), None);
        // A range holds nothing: its values climb.
        let range = crate::sweep::Varied::parse("k=1:50000:1").unwrap().values;
        assert_eq!(first_places(&range), None);
        assert_eq!(range.len(), 50_000);
        assert_eq!(range.get(49_999).as_deref(), Some("50000"));
        assert_eq!(
            range,
            Values::List(range.to_vec()),
            "a range equals its list"
        );
    }
}
