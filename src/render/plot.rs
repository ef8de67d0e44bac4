//! The plot panel: each run's distance to the planned path (or its heading error against the
//! path) over time, in the run's colour, growing with the clip. Drawn on the CPU with
//! plotters, like the figures.

use plotters::prelude::*;

use super::text::{PLOT_FONT, register_plot_font};
use super::{Comparison, PlotKind};
use crate::plan::Plan;
use crate::planar::{Point, Pose2, distance_to_segment, heading, wrap};

/// One run's curve: its colour and (time s, distance to its plan's path m) at every sample.
type Series = ([u8; 3], Vec<(f64, f64)>);

/// What the plot panel draws, computed once per comparison.
pub struct PlotData {
    series: Vec<Series>,
    headings: Vec<Series>,
    t_max_s: f64,
    y_max_m: f64,
    y_max_deg: f64,
}

/// Every run's curve of `value` (of its plan and the pose) at each of its samples: one line
/// per stretch between gaps of a logged run.
fn curves(comparison: &Comparison, value: impl Fn(&Plan, &Pose2) -> f64) -> Vec<Series> {
    comparison
        .runs
        .iter()
        .flat_map(|run| {
            let record = &run.record;
            let trace = &record.trace;
            trace.stretches().into_iter().map(|stretch| {
                let points = trace.samples[stretch]
                    .iter()
                    .map(|s| (s.t_s, value(&record.plan, &s.pose)))
                    .collect();
                (record.colour, points)
            })
        })
        .collect()
}

/// The heading error at `p` facing `yaw`: against the direction of the polyline's segment
/// nearest to `p` (degrees, 0 to 180).
pub(crate) fn heading_error_deg(line: &[Point], p: Point, yaw: f64) -> f64 {
    let nearest = line.windows(2).min_by(|a, b| {
        distance_to_segment(p, a[0], a[1]).total_cmp(&distance_to_segment(p, b[0], b[1]))
    });
    nearest.map_or(0.0, |w| wrap(heading(w[0], w[1]) - yaw).abs().to_degrees())
}

impl PlotData {
    pub fn new(comparison: &Comparison) -> Self {
        let series = curves(comparison, |plan, pose| plan.deviation(pose.position()));
        let headings = curves(comparison, |plan, pose| {
            heading_error_deg(&plan.waypoints, pose.position(), pose.yaw)
        });
        let highest = |all: &[Series]| {
            all.iter()
                .flat_map(|(_, points)| points.iter().map(|p| p.1))
                .fold(0.0, f64::max)
        };
        PlotData {
            t_max_s: comparison.duration_s().max(1e-3),
            y_max_m: (highest(&series) * 1.1).max(0.05),
            y_max_deg: (highest(&headings) * 1.1).clamp(5.0, 190.0),
            series,
            headings,
        }
    }

    /// The panel at `t_s`, `width` × `height` RGB pixels. A panel too small for a chart, or a
    /// chart that cannot be drawn, is left plain white: the plot is never worth a failed clip.
    pub fn draw(&self, width: u32, height: u32, t_s: f64, kind: PlotKind) -> Vec<u8> {
        let mut rgb = vec![255u8; (width * height * 3) as usize];
        if width >= 80 && height >= 60 {
            let _ = self.chart(&mut rgb, width, height, t_s, kind);
        }
        rgb
    }

    fn chart(
        &self,
        rgb: &mut [u8],
        width: u32,
        height: u32,
        t_s: f64,
        kind: PlotKind,
    ) -> Option<()> {
        let (caption, unit, y_max, series) = match kind {
            PlotKind::Distance => (
                "distance to the planned path",
                "m",
                self.y_max_m,
                &self.series,
            ),
            PlotKind::Heading => (
                "heading error against the path",
                "degrees",
                self.y_max_deg,
                &self.headings,
            ),
        };
        register_plot_font();
        let root = BitMapBackend::with_buffer(rgb, (width, height)).into_drawing_area();
        let font = (height as f64 * 0.04).clamp(8.0, 18.0) as u32;
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, (PLOT_FONT, font + 2))
            .margin(font)
            .x_label_area_size(font * 3)
            .y_label_area_size(font * 4)
            .build_cartesian_2d(0.0..self.t_max_s, 0.0..y_max)
            .ok()?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(unit)
            .label_style((PLOT_FONT, font))
            .max_light_lines(1)
            .light_line_style(BLACK.mix(0.04))
            .draw()
            .ok()?;
        let stroke = (height / 240).max(2);
        for (colour, points) in series {
            let shown = points.iter().take_while(|p| p.0 <= t_s).copied();
            let colour = RGBColor(colour[0], colour[1], colour[2]);
            chart
                .draw_series(LineSeries::new(shown, colour.stroke_width(stroke)))
                .ok()?;
        }
        root.present().ok()
    }
}
