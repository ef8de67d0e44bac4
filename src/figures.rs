//! The figures that explain the clip (PNG, for docs and CI), drawn with plotters.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::control::SegmentKind;
use crate::error::{Error, Result};
use crate::output::{ensure_writable_dir, write_atomic};
use crate::plan::{Cell, Plan};
use crate::planar::{heading, wrap};
use crate::render::text::{PLOT_FONT, register_plot_font};
use crate::run::run_all;
use crate::scenario::{Mode, RobotKind, RunSpec, Scenario};
use crate::trace::Trace;

const PATH_COLOUR: RGBColor = RGBColor(255, 140, 0);
const OPEN_COLOUR: RGBColor = RGBColor(230, 25, 75);
const CLOSED_COLOUR: RGBColor = RGBColor(31, 95, 214);
const IDEAL_COLOUR: RGBColor = RGBColor(44, 160, 44);
const WALL_COLOUR: RGBColor = RGBColor(150, 150, 155);
const MUD_COLOUR: RGBColor = RGBColor(222, 196, 160);
const GOAL_COLOUR: RGBColor = RGBColor(220, 30, 30);
const FONT: &str = PLOT_FONT;

/// One run as the figures draw it: its trace, colour, and its legend entry in each figure.
pub struct FigureRun {
    /// The run's label, in the legend.
    pub label: String,
    /// Its colour.
    pub colour: RGBColor,
    /// What it did.
    pub trace: Trace,
    /// Legend entries: on the map, in the heading figure, in the deviation figure.
    pub legend: [String; 3],
}

/// The runs the figures need, from one scenario, and which figure shows which.
pub struct FigureRuns {
    /// The plan every run followed.
    pub plan: Plan,
    /// The runs drawn.
    pub runs: Vec<FigureRun>,
    /// Width of the ideal robot's footprint (m), for the gap's clearance.
    pub robot_width_m: f64,
    /// The trajectory maps, each with the runs it shows (by index) and its title.
    pub maps: Vec<(Vec<usize>, String)>,
    /// The runs in the heading figure and in the deviation figure.
    pub heading: Vec<usize>,
    /// Indices into `runs` of the runs drawn in the deviation figure.
    pub deviation: Vec<usize>,
}

impl FigureRuns {
    /// The scenario's own `[[runs]]` when it has them (see
    /// [`crate::experiments::has_own_runs`]), else the article's figures: the Husky open and
    /// closed loop and the ideal robot closed loop.
    pub fn simulate(scenario: &Scenario) -> Result<Self> {
        if crate::experiments::has_own_runs(scenario) {
            Self::of_scenario_runs(scenario)
        } else {
            Self::article(scenario)
        }
    }

    /// The article's three runs, each figure as the article draws it.
    pub fn article(scenario: &Scenario) -> Result<Self> {
        let specs = [
            RunSpec::new("husky open", RobotKind::Husky, Mode::Open, &[]),
            RunSpec::new("husky closed", RobotKind::Husky, Mode::Closed, &[]),
            RunSpec::new("ideal closed", RobotKind::Ideal, Mode::Closed, &[]),
        ];
        let legends = [
            ["open-loop Husky", "open loop (Husky)", "open loop (Husky)"],
            ["closed-loop Husky", "closed loop (Husky)", "Husky (rapier)"],
            ["ideal robot", "ideal robot", "ideal differential drive"],
        ];
        let colours = [OPEN_COLOUR, CLOSED_COLOUR, IDEAL_COLOUR];
        let records = run_all(scenario, &specs)?;
        let runs = records
            .into_iter()
            .zip(legends.iter().zip(colours))
            .map(|(record, (legend, colour))| FigureRun {
                label: record.spec.label,
                colour,
                trace: record.trace,
                legend: legend.map(String::from),
            })
            .collect();
        Ok(FigureRuns {
            plan: Plan::from_scenario(scenario)?,
            runs,
            robot_width_m: scenario.robot.footprint_m[1],
            maps: vec![
                (vec![0], "Open loop: replayed commands".into()),
                (vec![1], "Closed loop: pose fed back at 20 Hz".into()),
            ],
            heading: vec![0, 1],
            deviation: vec![1, 2],
        })
    }

    /// The scenario's `[[runs]]`, every run in every figure in its own colour.
    pub fn of_scenario_runs(scenario: &Scenario) -> Result<Self> {
        let records = run_all(scenario, &scenario.runs)?;
        let all: Vec<usize> = (0..records.len()).collect();
        let runs = records
            .into_iter()
            .map(|record| {
                let [r, g, b] = record.colour;
                FigureRun {
                    legend: [0; 3].map(|_| record.spec.label.clone()),
                    label: record.spec.label,
                    colour: RGBColor(r, g, b),
                    trace: record.trace,
                }
            })
            .collect();
        Ok(FigureRuns {
            plan: Plan::from_scenario(scenario)?,
            runs,
            robot_width_m: scenario.robot.footprint_m[1],
            maps: vec![(all.clone(), "Trajectories of the scenario's runs".into())],
            heading: all.clone(),
            deviation: all,
        })
    }
}

/// A chart on a bitmap with metric axes.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A solid line with its legend entry.
fn line(
    chart: &mut Chart<'_, '_>,
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    label: &str,
) -> Result<()> {
    chart
        .draw_series(LineSeries::new(points, colour.stroke_width(2)))
        .map_err(plot_error)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
    Ok(())
}

/// [`line`] broken at a logged run's gaps: `breaks` are the indices into `points` that start a
/// stretch after a gap (one legend entry for all of it).
fn broken_line(
    chart: &mut Chart<'_, '_>,
    mut points: Vec<(f64, f64)>,
    breaks: &[usize],
    colour: RGBColor,
    label: &str,
) -> Result<()> {
    for &start in breaks.iter().rev() {
        let rest = points.split_off(start.min(points.len()));
        chart
            .draw_series(LineSeries::new(rest, colour.stroke_width(2)))
            .map_err(plot_error)?;
    }
    line(chart, points, colour, label)
}

/// A chart of something over time on the whole of `root`: its title, axis ranges and axis
/// titles, in the figures' common style.
fn time_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    title: &str,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(x, y)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// A dashed grey reference line with its legend entry.
fn reference_line(chart: &mut Chart<'_, '_>, points: Vec<(f64, f64)>, label: &str) -> Result<()> {
    chart
        .draw_series(DashedLineSeries::new(
            points,
            8,
            5,
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(plot_error)?
        .label(label)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.6)));
    Ok(())
}

/// The legend box.
fn legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
    font_px: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(plot_error)
}

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Image(format!("drawing a figure: {e}"))
}

/// Draws into an RGB buffer of `size` and returns it as PNG bytes.
fn draw_png(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    register_plot_font();
    let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    crate::output::encode_png(size.0, size.1, &rgb, image::ExtendedColorType::Rgb8)
}

/// The planned path (orange) on the map with the runs' traces: for the article, the open loop
/// (red) on the left map and the closed loop (blue) on the right; walls grey, mud light brown,
/// goal a star.
pub fn trajectories(runs: &FigureRuns) -> Result<Vec<u8>> {
    let panels = runs.maps.len().max(1) as u32;
    draw_png((600 * panels, 620), |root| {
        for (area, (shown, title)) in root
            .split_evenly((1, panels as usize))
            .iter()
            .zip(&runs.maps)
        {
            let traces: Vec<(&Trace, RGBColor, &str)> = shown
                .iter()
                .map(|&i| {
                    let run = &runs.runs[i];
                    (&run.trace, run.colour, run.legend[0].as_str())
                })
                .collect();
            map_chart(area, &runs.plan, &traces, title)?;
        }
        Ok(())
    })
}

fn map_chart(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    plan: &Plan,
    traces: &[(&Trace, RGBColor, &str)],
    title: &str,
) -> Result<()> {
    let [x0, y0, x1, y1] = plan.bounds_m();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FONT, 14))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_error)?;
    for (kind, colour, label) in [
        (Cell::Mud, MUD_COLOUR, "mud"),
        (Cell::Wall, WALL_COLOUR, "wall"),
    ] {
        let squares = plan.grid.rects_of(kind).into_iter().map(|rect| {
            let [x0, y0, x1, y1] = plan.grid.rect_extent(rect, plan.cell_size_m);
            Rectangle::new([(x0, y0), (x1, y1)], colour.filled())
        });
        chart
            .draw_series(squares)
            .map_err(plot_error)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
    }
    line(
        &mut chart,
        plan.waypoints.iter().map(|p| (p[0], p[1])).collect(),
        PATH_COLOUR,
        "planned path (A*)",
    )?;
    chart
        .draw_series(
            plan.waypoints
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 3, PATH_COLOUR.filled())),
        )
        .map_err(plot_error)?;
    for &(trace, colour, label) in traces {
        broken_line(
            &mut chart,
            trace.samples.iter().map(|s| (s.pose.x, s.pose.y)).collect(),
            &trace.breaks,
            colour,
            label,
        )?;
    }
    let [gx, gy] = plan.goal();
    chart
        .draw_series(std::iter::once(Polygon::new(
            star(gx, gy, 0.9),
            GOAL_COLOUR.filled(),
        )))
        .map_err(plot_error)?
        .label("goal")
        .legend(|(x, y)| {
            // Pixel rows grow downwards: mirror the star so it stands upright.
            let points = star(f64::from(x + 8), -f64::from(y), 7.0);
            Polygon::new(
                points
                    .into_iter()
                    .map(|(px, py)| (px.round() as i32, (-py).round() as i32))
                    .collect::<Vec<_>>(),
                GOAL_COLOUR.filled(),
            )
        });
    legend(&mut chart, SeriesLabelPosition::LowerRight, 13)
}

/// A five-pointed star of outer radius `r` around (x, y).
fn star(x: f64, y: f64, r: f64) -> Vec<(f64, f64)> {
    (0..10)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::PI / 5.0;
            let radius = if i % 2 == 0 { r } else { r * 0.42 };
            (x + radius * a.cos(), y + radius * a.sin())
        })
        .collect()
}

/// When a trace first comes within `distance_m` of `point` (s).
fn first_within(trace: &Trace, point: [f64; 2], distance_m: f64) -> Option<f64> {
    trace
        .samples
        .iter()
        .find(|s| s.pose.distance_to(point) <= distance_m)
        .map(|s| s.t_s)
}

/// Whether the plan turns at all: a first corner needs three waypoints.
fn has_corner(plan: &Plan) -> bool {
    plan.waypoints.len() >= 3
}

/// Yaw through the first corner, from 1 m before it, for each run of the heading figure, the
/// first open-loop run's commanded turn shaded, the target heading dashed.
pub fn heading_first_corner(runs: &FigureRuns) -> Result<Vec<u8>> {
    if !has_corner(&runs.plan) {
        return Err(Error::Image(
            "the plan has no corner: the heading figure needs at least three waypoints".into(),
        ));
    }
    let corner = runs.plan.waypoints[1];
    let headings: Vec<f64> = runs
        .plan
        .waypoints
        .windows(2)
        .map(|w| heading(w[0], w[1]).to_degrees())
        .collect();
    let (before, after) = (headings[0], headings.get(1).copied().unwrap_or(headings[0]));
    let window_s = 8.0;
    let start_of = |trace: &Trace| first_within(trace, corner, 1.0).unwrap_or(0.0);
    let series = |trace: &Trace| -> Vec<(f64, f64)> {
        let t0 = start_of(trace);
        let mut unwrapped = Vec::new();
        let mut previous: Option<f64> = None;
        for s in trace
            .samples
            .iter()
            .filter(|s| s.t_s >= t0 && s.t_s <= t0 + window_s)
        {
            let yaw = s.pose.yaw.to_degrees();
            // Keep the curve continuous across ±180°.
            let yaw = match previous {
                Some(p) => p + wrap((yaw - p).to_radians()).to_degrees(),
                None => before + wrap((yaw - before).to_radians()).to_degrees(),
            };
            previous = Some(yaw);
            unwrapped.push((s.t_s - t0, yaw));
        }
        unwrapped
    };
    let shown: Vec<&FigureRun> = runs.heading.iter().map(|&i| &runs.runs[i]).collect();
    let curves: Vec<Vec<(f64, f64)>> = shown.iter().map(|run| series(&run.trace)).collect();
    // The commanded turn: the first turn segment of the first open-loop run, on its clock.
    let turn = shown
        .iter()
        .find(|run| !run.trace.segment_ends.is_empty())
        .and_then(|run| {
            let open = &run.trace;
            let t0 = start_of(open);
            let i = open
                .segment_ends
                .iter()
                .position(|e| e.kind == SegmentKind::Turn)?;
            let end = open.segment_ends[i].t_s - t0;
            Some((end - open.segment_ends[i].commanded_s, end, run.colour))
        });
    let all = curves.iter().flatten().map(|p| p.1);
    let (low, high) = all.fold((before.min(after), before.max(after)), |(l, h), y| {
        (l.min(y), h.max(y))
    });
    let pad = (high - low).max(10.0) * 0.12;
    draw_png((900, 520), |root| {
        let mut chart = time_chart(
            root,
            &format!("Heading through the first corner ({before:.0}° → {after:.0}°)"),
            (0.0..window_s, (low - pad)..(high + pad)),
            ("time since 1 m before the corner (s)", "yaw (degrees)"),
        )?;
        if let Some((from, to, colour)) = turn {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(from, low - pad), (to, high + pad)],
                    colour.mix(0.15).filled(),
                )))
                .map_err(plot_error)?
                .label(format!("commanded turn ({:.3} s)", to - from))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 18, y + 5)], colour.mix(0.15).filled())
                });
        }
        reference_line(
            &mut chart,
            vec![(0.0, after), (window_s, after)],
            &format!("target heading {after:.0}°"),
        )?;
        for (run, curve) in shown.iter().zip(curves) {
            line(&mut chart, curve, run.colour, &run.legend[1])?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 14)
    })
}

/// Distance to the planned polyline over time for each run of the deviation figure (for the
/// article: the Husky blue and the ideal robot green, both closed loop), with the gap's
/// clearance dashed.
pub fn deviation(runs: &FigureRuns) -> Result<Vec<u8>> {
    let series = |trace: &Trace| -> Vec<(f64, f64)> {
        trace
            .samples
            .iter()
            .map(|s| (s.t_s, runs.plan.deviation(s.pose.position())))
            .collect()
    };
    let shown: Vec<&FigureRun> = runs.deviation.iter().map(|&i| &runs.runs[i]).collect();
    let curves: Vec<Vec<(f64, f64)>> = shown.iter().map(|run| series(&run.trace)).collect();
    let clearance = (runs.plan.cell_size_m - runs.robot_width_m) / 2.0;
    let t_max = shown
        .iter()
        .map(|run| run.trace.duration_s())
        .fold(1.0, f64::max);
    let y_max = curves
        .iter()
        .flatten()
        .map(|p| p.1)
        .fold(clearance, f64::max)
        * 1.15;
    let title = if shown.iter().all(|run| run.trace.mode != Mode::Open) {
        "Deviation from the planned path, closed loop"
    } else {
        "Deviation from the planned path"
    };
    draw_png((900, 480), |root| {
        let mut chart = time_chart(
            root,
            title,
            (0.0..t_max, 0.0..y_max),
            ("time (s)", "distance to the planned polyline (m)"),
        )?;
        reference_line(
            &mut chart,
            vec![(0.0, clearance), (t_max, clearance)],
            &format!("clearance in the gap ({clearance:.3} m each side)"),
        )?;
        for (run, curve) in shown.iter().zip(curves) {
            broken_line(
                &mut chart,
                curve,
                &run.trace.breaks,
                run.colour,
                &run.legend[2],
            )?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)
    })
}

/// The distance from where each run's follower believed the robot was to where it was, over
/// time, for the runs fed an estimate (dead reckoning, fixes, a filter); None when none was.
pub fn estimate_error(runs: &FigureRuns) -> Result<Option<Vec<u8>>> {
    let shown: Vec<&FigureRun> = runs
        .runs
        .iter()
        .filter(|run| run.trace.samples.iter().any(|s| s.estimate.is_some()))
        .collect();
    if shown.is_empty() {
        return Ok(None);
    }
    let curves: Vec<Vec<(f64, f64)>> = shown
        .iter()
        .map(|run| {
            run.trace
                .samples
                .iter()
                .map(|s| {
                    let estimate = s.estimate.unwrap_or(s.pose);
                    (s.t_s, estimate.distance_to(s.pose.position()))
                })
                .collect()
        })
        .collect();
    let t_max = shown
        .iter()
        .map(|r| r.trace.duration_s())
        .fold(1.0, f64::max);
    let y_max = curves.iter().flatten().map(|p| p.1).fold(0.05, f64::max) * 1.1;
    draw_png((900, 480), |root| {
        let mut chart = time_chart(
            root,
            "Estimate error: believed against true position",
            (0.0..t_max, 0.0..y_max),
            ("time (s)", "estimate error (m)"),
        )?;
        for (run, curve) in shown.iter().zip(curves) {
            line(&mut chart, curve, run.colour, &run.label)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)
    })
    .map(Some)
}

/// Writes the three figures, `metrics.json` and a CSV per trace into `dir`; returns the paths.
pub fn write_all(scenario: &Scenario, dir: &Path) -> Result<Vec<PathBuf>> {
    ensure_writable_dir(dir)?;
    let runs = FigureRuns::simulate(scenario)?;
    let mut written = Vec::new();
    let mut write = |name: &str, bytes: Vec<u8>| -> Result<()> {
        let path = dir.join(name);
        write_atomic(&path, &bytes)?;
        written.push(path);
        Ok(())
    };
    write("trajectories.png", trajectories(&runs)?)?;
    if has_corner(&runs.plan) {
        write("heading_first_corner.png", heading_first_corner(&runs)?)?;
    } else {
        eprintln!("note: the plan is one straight line: no heading_first_corner.png");
    }
    write("deviation.png", deviation(&runs)?)?;
    if let Some(png) = estimate_error(&runs)? {
        write("estimate_error.png", png)?;
    }
    // metrics.json: every run's report by label, in order; a CSV per run.
    let reports: Vec<serde_json::Value> = runs
        .runs
        .iter()
        .map(|run| {
            let mut value = serde_json::to_value(run.trace.report())
                .map_err(|e| Error::Image(e.to_string()))?;
            if let Some(object) = value.as_object_mut() {
                object.insert("label".into(), run.label.clone().into());
            }
            Ok(value)
        })
        .collect::<Result<_>>()?;
    let metrics = serde_json::json!({ "runs": reports });
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Image(e.to_string()))?;
    write("metrics.json", format!("{json}\n").into_bytes())?;
    for run in &runs.runs {
        write(
            &format!("{}.csv", file_stem(&run.label)),
            run.trace.to_csv().into_bytes(),
        )?;
    }
    Ok(written)
}

/// A run label as a file name: letters and digits kept, anything else an underscore.
pub fn file_stem(label: &str) -> String {
    let stem: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() { "run".into() } else { stem }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_labels_become_file_names() {
        assert_eq!(file_stem("husky open"), "husky_open");
        assert_eq!(file_stem("Pure Pursuit/2"), "pure_pursuit_2");
        assert_eq!(file_stem(""), "run");
    }

    #[test]
    fn the_heading_figure_needs_a_corner() {
        let scenario = Scenario::load(
            None,
            &[
                r#"map.rows=["S...G"]"#.into(),
                "robot.urdf=builtin:husky".into(),
            ],
        )
        .unwrap();
        let plan = Plan::from_scenario(&scenario).unwrap();
        assert_eq!(plan.waypoints.len(), 2);
        assert!(!has_corner(&plan));
        let article = Plan::from_scenario(&Scenario::article().unwrap()).unwrap();
        assert!(has_corner(&article));
    }

    #[test]
    fn star_has_ten_corners_within_its_radius() {
        let s = star(1.0, 2.0, 0.5);
        assert_eq!(s.len(), 10);
        assert!(
            s.iter()
                .all(|&(x, y)| ((x - 1.0).hypot(y - 2.0) - 0.5).abs() < 1e-9
                    || ((x - 1.0).hypot(y - 2.0) - 0.21).abs() < 1e-9)
        );
    }
}
