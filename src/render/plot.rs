//! The plot panel: each run's distance to the planned path over time, in the run's colour,
//! growing with the clip. Drawn on the CPU with plotters, like the figures.

use plotters::prelude::*;

use super::Comparison;
use super::text::{PLOT_FONT, register_plot_font};

/// One run's curve: its colour and (time s, distance to its plan's path m) at every sample.
type Series = ([u8; 3], Vec<(f64, f64)>);

/// What the plot panel draws, computed once per comparison.
pub struct PlotData {
    series: Vec<Series>,
    t_max_s: f64,
    y_max_m: f64,
}

impl PlotData {
    pub fn new(comparison: &Comparison) -> Self {
        let series: Vec<Series> = comparison
            .runs
            .iter()
            .map(|run| {
                let record = &run.record;
                let points = record
                    .trace
                    .samples
                    .iter()
                    .map(|s| (s.t_s, record.plan.deviation(s.pose.position())))
                    .collect();
                (record.colour, points)
            })
            .collect();
        let y_max_m = series
            .iter()
            .flat_map(|(_, points)| points.iter().map(|p| p.1))
            .fold(0.0, f64::max);
        PlotData {
            series,
            t_max_s: comparison.duration_s().max(1e-3),
            y_max_m: (y_max_m * 1.1).max(0.05),
        }
    }

    /// The panel at `t_s`, `width` × `height` RGB pixels. A panel too small for a chart, or a
    /// chart that cannot be drawn, is left plain white: the plot is never worth a failed clip.
    pub fn draw(&self, width: u32, height: u32, t_s: f64) -> Vec<u8> {
        let mut rgb = vec![255u8; (width * height * 3) as usize];
        if width >= 80 && height >= 60 {
            let _ = self.chart(&mut rgb, width, height, t_s);
        }
        rgb
    }

    fn chart(&self, rgb: &mut [u8], width: u32, height: u32, t_s: f64) -> Option<()> {
        register_plot_font();
        let root = BitMapBackend::with_buffer(rgb, (width, height)).into_drawing_area();
        let font = (height as f64 * 0.04).clamp(8.0, 18.0) as u32;
        let mut chart = ChartBuilder::on(&root)
            .caption("distance to the planned path", (PLOT_FONT, font + 2))
            .margin(font)
            .x_label_area_size(font * 3)
            .y_label_area_size(font * 4)
            .build_cartesian_2d(0.0..self.t_max_s, 0.0..self.y_max_m)
            .ok()?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("m")
            .label_style((PLOT_FONT, font))
            .max_light_lines(1)
            .light_line_style(BLACK.mix(0.04))
            .draw()
            .ok()?;
        let stroke = (height / 240).max(2);
        for (colour, points) in &self.series {
            let shown = points.iter().take_while(|p| p.0 <= t_s).copied();
            let colour = RGBColor(colour[0], colour[1], colour[2]);
            chart
                .draw_series(LineSeries::new(shown, colour.stroke_width(stroke)))
                .ok()?;
        }
        root.present().ok()
    }
}
