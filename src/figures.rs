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
const FONT: &str = "sans-serif";

/// The runs the figures need, from one scenario.
pub struct FigureRuns {
    pub plan: Plan,
    pub open: Trace,
    pub closed: Trace,
    pub ideal_closed: Trace,
    /// Width of the ideal robot's footprint (m), for the gap's clearance.
    pub robot_width_m: f64,
}

impl FigureRuns {
    /// Runs the Husky open and closed loop and the ideal robot closed loop on `scenario`.
    pub fn simulate(scenario: &Scenario) -> Result<Self> {
        let specs = [
            RunSpec::new("husky open", RobotKind::Husky, Mode::Open, &[]),
            RunSpec::new("husky closed", RobotKind::Husky, Mode::Closed, &[]),
            RunSpec::new("ideal closed", RobotKind::Ideal, Mode::Closed, &[]),
        ];
        let mut traces = run_all(scenario, &specs)?.into_iter().map(|r| r.trace);
        let mut next = || {
            traces
                .next()
                .ok_or_else(|| Error::Simulation("a run is missing".into()))
        };
        Ok(FigureRuns {
            plan: Plan::from_scenario(scenario)?,
            open: next()?,
            closed: next()?,
            ideal_closed: next()?,
            robot_width_m: scenario.robot.footprint_m[1],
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

/// Registers the embedded font with plotters (once).
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ =
            plotters::style::register_font(FONT, FontStyle::Normal, crate::render::text::FONT_TTF);
    });
}

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Image(format!("drawing a figure: {e}"))
}

/// Draws into an RGB buffer of `size` and returns it as PNG bytes.
fn draw_png(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    register_font();
    let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    crate::output::encode_png(size.0, size.1, &rgb, image::ExtendedColorType::Rgb8)
}

/// Planned path (orange) with the open-loop trace on the left map and the closed-loop trace on
/// the right; walls grey, mud light brown, goal a star.
pub fn trajectories(runs: &FigureRuns) -> Result<Vec<u8>> {
    draw_png((1200, 620), |root| {
        let (left, right) = root.split_horizontally(600);
        map_chart(
            &left,
            &runs.plan,
            &runs.open,
            "Open loop: replayed commands",
            OPEN_COLOUR,
            "open-loop Husky",
        )?;
        map_chart(
            &right,
            &runs.plan,
            &runs.closed,
            "Closed loop: pose fed back at 20 Hz",
            CLOSED_COLOUR,
            "closed-loop Husky",
        )
    })
}

fn map_chart(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    plan: &Plan,
    trace: &Trace,
    title: &str,
    colour: RGBColor,
    label: &str,
) -> Result<()> {
    let [w, h] = plan.extent_m();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..w, 0.0..h)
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
        let cell = plan.cell_size_m;
        let squares = plan.grid.cells_of(kind).map(|c| {
            let [x, y] = plan.grid.cell_centre(c, cell);
            let corners = [
                (x - cell / 2.0, y - cell / 2.0),
                (x + cell / 2.0, y + cell / 2.0),
            ];
            Rectangle::new(corners, colour.filled())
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
    line(
        &mut chart,
        trace.samples.iter().map(|s| (s.pose.x, s.pose.y)).collect(),
        colour,
        label,
    )?;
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

/// Yaw through the first corner, from 1 m before it: open loop red with the commanded turn
/// shaded, closed loop blue, the target heading dashed.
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
    let open = series(&runs.open);
    let closed = series(&runs.closed);
    // The commanded turn: the first turn segment, on the open loop's clock.
    let open_t0 = start_of(&runs.open);
    let turn = runs
        .open
        .segment_ends
        .iter()
        .position(|e| e.kind == SegmentKind::Turn)
        .map(|i| {
            let end = runs.open.segment_ends[i].t_s - open_t0;
            (end - runs.open.segment_ends[i].commanded_s, end)
        });
    let all = open.iter().chain(&closed).map(|p| p.1);
    let (low, high) = all.fold((before.min(after), before.max(after)), |(l, h), y| {
        (l.min(y), h.max(y))
    });
    let pad = (high - low).max(10.0) * 0.12;
    draw_png((900, 520), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Heading through the first corner ({before:.0}° → {after:.0}°)"),
                (FONT, 20),
            )
            .margin(14)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..window_s, (low - pad)..(high + pad))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time since 1 m before the corner (s)")
            .y_desc("yaw (degrees)")
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_error)?;
        if let Some((from, to)) = turn {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(from, low - pad), (to, high + pad)],
                    OPEN_COLOUR.mix(0.15).filled(),
                )))
                .map_err(plot_error)?
                .label(format!("commanded turn ({:.3} s)", to - from))
                .legend(|(x, y)| {
                    Rectangle::new(
                        [(x, y - 5), (x + 18, y + 5)],
                        OPEN_COLOUR.mix(0.15).filled(),
                    )
                });
        }
        reference_line(
            &mut chart,
            vec![(0.0, after), (window_s, after)],
            &format!("target heading {after:.0}°"),
        )?;
        line(&mut chart, open, OPEN_COLOUR, "open loop (Husky)")?;
        line(&mut chart, closed, CLOSED_COLOUR, "closed loop (Husky)")?;
        legend(&mut chart, SeriesLabelPosition::LowerRight, 14)
    })
}

/// Distance to the planned polyline over time: Husky (blue) and ideal robot (green), both closed
/// loop, with the gap's clearance dashed.
pub fn deviation(runs: &FigureRuns) -> Result<Vec<u8>> {
    let series = |trace: &Trace| -> Vec<(f64, f64)> {
        trace
            .samples
            .iter()
            .map(|s| (s.t_s, runs.plan.deviation(s.pose.position())))
            .collect()
    };
    let husky = series(&runs.closed);
    let ideal = series(&runs.ideal_closed);
    let clearance = (runs.plan.cell_size_m - runs.robot_width_m) / 2.0;
    let t_max = runs
        .closed
        .duration_s()
        .max(runs.ideal_closed.duration_s())
        .max(1.0);
    let y_max = husky
        .iter()
        .chain(&ideal)
        .map(|p| p.1)
        .fold(clearance, f64::max)
        * 1.15;
    draw_png((900, 480), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Deviation from the planned path, closed loop", (FONT, 20))
            .margin(14)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_max, 0.0..y_max)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("distance to the planned polyline (m)")
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_error)?;
        reference_line(
            &mut chart,
            vec![(0.0, clearance), (t_max, clearance)],
            &format!("clearance in the gap ({clearance:.3} m each side)"),
        )?;
        line(&mut chart, husky, CLOSED_COLOUR, "Husky (rapier)")?;
        line(&mut chart, ideal, IDEAL_COLOUR, "ideal differential drive")?;
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)
    })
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
    let metrics = serde_json::json!({
        "husky_open": runs.open.report(),
        "husky_closed": runs.closed.report(),
        "ideal_closed": runs.ideal_closed.report(),
    });
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Image(e.to_string()))?;
    write("metrics.json", format!("{json}\n").into_bytes())?;
    write("husky_open.csv", runs.open.to_csv().into_bytes())?;
    write("husky_closed.csv", runs.closed.to_csv().into_bytes())?;
    write("ideal_closed.csv", runs.ideal_closed.to_csv().into_bytes())?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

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
