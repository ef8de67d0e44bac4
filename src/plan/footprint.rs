//! A robot's footprint box against the map's wall cells: the one contact test the ideal robot
//! and logged runs share, and that every run's footprint contact is measured with.

use super::{Cell, Grid, Plan};
use crate::planar::Pose2;

/// A length × width box, checked against the wall cells of a map.
#[derive(Debug, Clone)]
pub struct Footprint {
    /// Half length and half width (m).
    half_extent_m: [f64; 2],
    /// The map (clones share its cells).
    grid: Grid,
    cell_size_m: f64,
}

impl Footprint {
    /// A `footprint_m` (length, width) box on `plan`'s map.
    pub fn new(footprint_m: [f64; 2], plan: &Plan) -> Self {
        Footprint {
            half_extent_m: [footprint_m[0] / 2.0, footprint_m[1] / 2.0],
            grid: plan.grid.clone(),
            cell_size_m: plan.cell_size_m,
        }
    }

    /// True when the box at `pose` overlaps any wall cell (separating-axis test).
    pub fn touches_wall(&self, pose: Pose2) -> bool {
        let (sin, cos) = pose.yaw.sin_cos();
        let [hl, hw] = self.half_extent_m;
        // Half the footprint's projection on the world x and y axes.
        let reach_x = hl * cos.abs() + hw * sin.abs();
        let reach_y = hl * sin.abs() + hw * cos.abs();
        let cell = self.cell_size_m;
        let half = cell / 2.0;
        // Only the wall cells whose square can reach the footprint's bounding box: the cells
        // the separating-axis test below could find touching.
        let [ox, oy] = self.grid.origin_m();
        let span = |centre: f64, reach: f64, origin: f64, n: usize| {
            let low = ((centre - reach - half - origin) / cell - 0.5).floor() - 1.0;
            let high = ((centre + reach + half - origin) / cell - 0.5).ceil() + 1.0;
            let clamp = |v: f64| v.clamp(0.0, n as f64 - 1.0) as usize;
            (high >= 0.0 && low <= n as f64 - 1.0).then(|| (clamp(low), clamp(high)))
        };
        let (rows, cols) = (self.grid.rows(), self.grid.cols());
        let (Some((c0, c1)), Some((b0, b1))) = (
            span(pose.x, reach_x, ox, cols),
            span(pose.y, reach_y, oy, rows),
        ) else {
            return false;
        };
        // `b` counts rows from the bottom.
        (b0..=b1).any(|b| {
            let row = rows - 1 - b;
            (c0..=c1).any(|col| {
                if self.grid.cell((row, col)) != Cell::Wall {
                    return false;
                }
                let [wx, wy] = self.grid.cell_centre((row, col), cell);
                let (dx, dy) = (wx - pose.x, wy - pose.y);
                if dx.abs() > reach_x + half || dy.abs() > reach_y + half {
                    return false;
                }
                // The robot's own axes: the wall square projects to half·(|cos| + |sin|) on each.
                let wall_reach = half * (cos.abs() + sin.abs());
                let along = dx * cos + dy * sin;
                let across = -dx * sin + dy * cos;
                along.abs() <= hl + wall_reach && across.abs() <= hw + wall_reach
            })
        })
    }
}
