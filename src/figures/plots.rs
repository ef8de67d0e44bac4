//! The run figures: the trajectories on the map, the heading at the first corner, the deviation
//! from the plan and the error of the pose a follower was given.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::FigureRun;
use super::{
    FONT, FigureRuns, GOAL_COLOUR, MUD_COLOUR, PATH_COLOUR, WALL_COLOUR, broken_line, draw_png,
    legend, line, plot_error, reference_line, time_chart,
};
use crate::control::SegmentKind;
use crate::error::{Error, Result};
use crate::plan::{Cell, Plan};
use crate::planar::{heading, wrap};
use crate::scenario::Mode;
use crate::trace::Trace;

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
pub(super) fn has_corner(plan: &Plan) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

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
