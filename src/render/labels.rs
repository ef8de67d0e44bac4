//! The panels' labels (run, mode, time, outcome) and where they go, and the plot panels'
//! pictures at a time.

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::Vector;

use crate::planar::Point;
use crate::run::Record;
use crate::scenario::Mode;
use crate::trace::Trace;

use super::geometry::{self};
use super::scene::brighten;
use super::*;

impl ComparisonRenderer<'_> {
    /// What each panel's label says at `t_s`, and where it goes.
    pub(super) fn labels(&self, t_s: f64) -> Vec<PanelLabel> {
        let clock = format!("t = {:5.1} s", t_s.min(self.comparison.duration_s()));
        let white = [240, 240, 240];
        let font = text::font();
        let mut maps = self.maps.iter();
        let mut labels = Vec::new();
        for &(kind, [x, y, w, h]) in &self.panels {
            let size = (h.min(w) as f32 * 0.042).clamp(7.0, 28.0);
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
                    if t_s >= record.trace.duration_s() {
                        lines.push((run_outcome(record), white));
                    }
                    (lines, [x as f32 + margin, y as f32 + margin])
                }
                PanelKind::Map => {
                    let lines = vec![("map".to_string(), white), (clock.clone(), white)];
                    let (lw, lh) = text::Canvas::label_size(&font, &lines, size);
                    let corner = match maps.next() {
                        Some(map) => {
                            let avoid = [
                                self.comparison.plan.waypoints[0],
                                self.comparison.plan.goal(),
                            ];
                            label_corner(&map.view_proj, [x, y, w, h], (lw, lh), margin, &avoid)
                        }
                        None => [x as f32 + margin, y as f32 + margin],
                    };
                    (lines, corner)
                }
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

/// The top-left corner for a `size` label in the map panel `rect`: the first of the panel's
/// corners (top left, top right, bottom left, bottom right) whose label box covers none of the
/// `avoid` points (start and goal), else the top left.
pub(super) fn label_corner(
    view_proj: &Mat4,
    [x, y, w, h]: [u32; 4],
    (lw, lh): (f32, f32),
    margin: f32,
    avoid: &[Point],
) -> [f32; 2] {
    let (x, y, w, h) = (x as f32, y as f32, w as f32, h as f32);
    let corners = [
        [x + margin, y + margin],
        [x + w - margin - lw, y + margin],
        [x + margin, y + h - margin - lh],
        [x + w - margin - lw, y + h - margin - lh],
    ];
    // Each point to avoid, in pixels, with room for its marker.
    let pad = geometry::MAP_MARKER_PX;
    let points: Vec<[f32; 2]> = avoid
        .iter()
        .map(|p| {
            let clip = view_proj.project_point3(Vector::new(p[0] as f32, p[1] as f32, 0.0));
            [x + (clip.x + 1.0) / 2.0 * w, y + (1.0 - clip.y) / 2.0 * h]
        })
        .collect();
    corners
        .into_iter()
        .find(|&[cx, cy]| {
            points.iter().all(|&[px, py]| {
                px < cx - pad || px > cx + lw + pad || py < cy - pad || py > cy + lh + pad
            })
        })
        .unwrap_or(corners[0])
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
    use super::*;
    use crate::render::camera::top_down;

    #[test]
    fn the_map_label_moves_off_the_start_and_goal() {
        let view = top_down([0.0, 0.0], [30.0, 30.0], 1.0);
        // Start at the top left (near (0, 30)), goal at the bottom right: the label goes top
        // right.
        let corner = label_corner(
            &view,
            [0, 0, 300, 300],
            (60.0, 30.0),
            5.0,
            &[[1.0, 29.0], [29.0, 1.0]],
        );
        assert_eq!(corner, [235.0, 5.0]);
        // Nothing in the way: top left.
        let corner = label_corner(&view, [0, 0, 300, 300], (60.0, 30.0), 5.0, &[[15.0, 15.0]]);
        assert_eq!(corner, [5.0, 5.0]);
    }
}
