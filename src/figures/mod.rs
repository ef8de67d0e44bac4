//! The figures that explain the clip (PNG, for docs and CI), drawn with plotters.
//!
//! This file holds the runs the figures draw ([`FigureRuns`]), the charts' common pieces and
//! [`write_all`]; `plots` draws the run figures (trajectories on the map, heading at the first
//! corner, deviation, estimate error), `sweep` the sweep's figure from its rows.

mod plots;
mod sweep;

use plots::has_corner;
pub use plots::{deviation, estimate_error, heading_first_corner, trajectories};
pub use sweep::sweep_plot;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::output::{ensure_writable_dir, write_atomic};
use crate::plan::Plan;
use crate::render::text::{PLOT_FONT, register_plot_font};
use crate::run::{Record, run_all};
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

/// The width of the first run's robot (its own where the scenario leaves `robot.footprint_m`
/// out), else the scenario's.
fn robot_width_m(scenario: &Scenario, records: &[Record]) -> f64 {
    records
        .first()
        .map_or(scenario.robot.footprint(), |r| r.scenario.robot.footprint())[1]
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
        let robot_width_m = robot_width_m(scenario, &records);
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
            robot_width_m,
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
        let robot_width_m = robot_width_m(scenario, &records);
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
            robot_width_m,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_labels_become_file_names() {
        assert_eq!(file_stem("husky open"), "husky_open");
        assert_eq!(file_stem("Pure Pursuit/2"), "pure_pursuit_2");
        assert_eq!(file_stem(""), "run");
    }
}
