//! The panels' labels (run, mode, time, outcome) and where they go, and the plot panels'
//! pictures at a time.

use crate::run::Record;
use crate::scenario::Mode;
use crate::trace::Trace;

use super::scene::brighten;
use super::*;

impl ComparisonRenderer<'_> {
    /// What each panel's label says at `t_s`, and where it goes.
    pub(super) fn labels(&self, t_s: f64) -> Vec<PanelLabel> {
        let clock = format!("t = {:5.1} s", t_s.min(self.comparison.duration_s()));
        let white = [240, 240, 240];
        let mut labels = Vec::new();
        for &(kind, [x, y, w, h]) in &self.panels {
            let size = label_px(w, h);
            let margin = (size * 0.5).round();
            let (lines, corner) = match kind {
                PanelKind::Chase(run) => {
                    let record = &self.comparison.runs[run].record;
                    let sample = record.trace.sample_at(t_s);
                    let mut lines = vec![
                        (run_title(record), brighten(record.colour)),
                        (clock.clone(), white),
                        (
                            format!(
                                "wall contact: {:.1} s ({} steps)",
                                sample.contact_s, sample.contact_steps
                            ),
                            white,
                        ),
                    ];
                    if let Some(recovery) = record.trace.navigation.recovery_at(t_s) {
                        let what = recovery.kind.replace('_', " ");
                        lines.push((format!("recovery: {what}"), [255, 200, 90]));
                    }
                    if t_s >= record.trace.duration_s() {
                        lines.push((run_outcome(record), white));
                    }
                    (lines, [x as f32 + margin, y as f32 + margin])
                }
                // In the title strip above the map, clear of its drawing.
                PanelKind::Map => (
                    vec![(format!("map   {clock}"), white)],
                    [x as f32 + margin, y as f32 + (margin / 2.0).round()],
                ),
                PanelKind::Plot(_) => continue,
            };
            labels.push(PanelLabel {
                lines,
                x: corner[0],
                y: corner[1],
                size_px: size,
            });
        }
        labels
    }

    /// The plot panels' pictures at `t_s`: (x, y, w, h) and RGB pixels.
    pub(super) fn plots(&self, t_s: f64) -> Vec<([u32; 4], Vec<u8>)> {
        let Some(data) = &self.plot else {
            return Vec::new();
        };
        self.panels
            .iter()
            .filter_map(|&(kind, rect)| match kind {
                PanelKind::Plot(plot) => Some((rect, data.draw(rect[2], rect[3], t_s, plot))),
                _ => None,
            })
            .collect()
    }
}

/// A panel's label text height (pixels) for a panel of `w` × `h`.
fn label_px(w: u32, h: u32) -> f32 {
    (h.min(w) as f32 * 0.042).clamp(7.0, 28.0)
}

/// The height (pixels) of a map panel's title strip, where its one-line label goes: the label
/// and half a margin above and below it.
pub(super) fn map_title_strip_px(w: u32, h: u32) -> f32 {
    let size = label_px(w, h);
    let margin = (size * 0.5).round();
    let one_line = [("map".to_string(), [0, 0, 0])];
    let (_, label_h) = text::Canvas::label_size(&text::font(), &one_line, size);
    label_h + 2.0 * (margin / 2.0).round()
}

/// Where a run's controller believed the robot was at `t_s` (x, y, yaw), where it was given an
/// estimate rather than the truth.
pub(super) fn believed_pose(trace: &Trace, t_s: f64) -> Option<[f32; 3]> {
    let estimate = trace.sample_at(t_s).estimate?;
    Some([estimate.x as f32, estimate.y as f32, estimate.yaw as f32])
}

/// How a finished run ended, for its panel.
pub(super) fn run_outcome(record: &Record) -> String {
    let m = &record.trace.metrics;
    if m.reached {
        format!("reached in {:.1} s", m.time_s)
    } else {
        format!("stopped {:.1} m from the goal", m.goal_error_m)
    }
}

/// A chase panel's title: the run's label, and the follower that drove it unless the label
/// already says so (open-loop runs have none).
pub(super) fn run_title(record: &Record) -> String {
    let label = &record.spec.label;
    let follower = record.trace.controller.replace('_', " ");
    if record.spec.mode == Mode::Open || label.replace('_', " ").contains(&follower) {
        label.clone()
    } else {
        format!("{label} · {follower}")
    }
}

/// One panel's label: lines of coloured text at a place and size.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLabel {
    /// The lines, each with its colour.
    pub lines: Vec<(String, [u8; 3])>,
    /// Left edge (pixels).
    pub x: f32,
    /// Top edge (pixels).
    pub y: f32,
    /// Text height (pixels).
    pub size_px: f32,
}

#[cfg(test)]
mod tests {
    use rapier3d::math::Vector;

    use super::*;
    use crate::render::camera;

    #[test]
    fn the_map_label_sits_in_its_strip_above_the_map() {
        for (w, h) in [(480, 480), (960, 480), (200, 120), (1920, 960)] {
            let strip = map_title_strip_px(w, h);
            let size = label_px(w, h);
            let line = [("map   t =  25.0 s".to_string(), [0, 0, 0])];
            let (_, label_h) = text::Canvas::label_size(&text::font(), &line, size);
            let top = ((size * 0.5).round() / 2.0).round();
            assert!(
                top + label_h <= strip,
                "{w}×{h}: the label overhangs its strip"
            );
            // The map's rectangle starts below the strip.
            let (view, _) = camera::top_down_below_strip(
                [0.0, 0.0],
                [30.0, 30.0],
                w as f32 / h as f32,
                strip / h as f32,
            );
            let corner = view.project_point3(Vector::new(0.0, 30.0, 0.0));
            let top_px = (1.0 - corner.y) / 2.0 * h as f32;
            assert!(
                top_px >= strip - 0.01,
                "{w}×{h}: the map reaches {top_px} px into {strip}"
            );
            let bottom = view.project_point3(Vector::new(0.0, 0.0, 0.0));
            assert!(bottom.y >= -1.0 - 1e-6, "{w}×{h}: the map is whole");
        }
    }
}
