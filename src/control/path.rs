//! Progress along the planned polyline, for the followers that track the line: where the robot
//! is along it, never going back.

use crate::planar::{Point, heading};

/// The waypoint polyline with the robot's progress along it.
#[derive(Debug, Clone)]
pub struct PathProgress {
    waypoints: Vec<Point>,
    /// Arc length at each waypoint (m).
    cumulative: Vec<f64>,
    /// The segment the progress is on (from waypoint `segment` to `segment + 1`).
    segment: usize,
    /// Arc length of the progress (m).
    s: f64,
}

/// Where a point stands against one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The index of the segment the point lies on.
    pub segment: usize,
    /// Position along the segment: 0 at its start, 1 at its end, beyond either outside it.
    pub t: f64,
    /// Signed distance from the segment's line: positive to its left (m).
    pub offset_m: f64,
    /// Distance to the segment itself (the nearest end beyond it) (m).
    pub distance_m: f64,
}

impl PathProgress {
    /// Progress at the start of the polyline (at least two waypoints).
    pub fn new(waypoints: &[Point]) -> Self {
        let mut cumulative = vec![0.0];
        for w in waypoints.windows(2) {
            let last = cumulative[cumulative.len() - 1];
            cumulative.push(last + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        PathProgress {
            waypoints: waypoints.to_vec(),
            cumulative,
            segment: 0,
            s: 0.0,
        }
    }

    /// How many segments the path has.
    pub fn segments(&self) -> usize {
        self.waypoints.len().saturating_sub(1)
    }

    /// The segment the robot's progress is on.
    pub fn segment(&self) -> usize {
        self.segment
    }

    /// Whether that segment is the last.
    pub fn is_last_segment(&self) -> bool {
        self.segment + 1 >= self.segments()
    }

    /// The path's waypoints.
    pub fn waypoints(&self) -> &[Point] {
        &self.waypoints
    }

    /// Arc length of the progress (m).
    pub fn s(&self) -> f64 {
        self.s
    }

    /// The path's length (m).
    pub fn length(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }

    /// The direction of segment `i` (rad).
    pub fn segment_heading(&self, i: usize) -> f64 {
        heading(self.waypoints[i], self.waypoints[i + 1])
    }

    /// How far from the progress to the end of its segment (m).
    pub fn remaining_in_segment(&self) -> f64 {
        self.cumulative[self.segment + 1] - self.s
    }

    /// `p` against segment `i`.
    pub fn project(&self, p: Point, i: usize) -> Projection {
        let (a, b) = (self.waypoints[i], self.waypoints[i + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        let (rx, ry) = (p[0] - a[0], p[1] - a[1]);
        if length == 0.0 {
            return Projection {
                segment: i,
                t: 1.0,
                offset_m: 0.0,
                distance_m: rx.hypot(ry),
            };
        }
        let t = (rx * dx + ry * dy) / (length * length);
        let offset_m = (dx * ry - dy * rx) / length;
        let nearest = t.clamp(0.0, 1.0);
        let distance_m = (p[0] - (a[0] + nearest * dx)).hypot(p[1] - (a[1] + nearest * dy));
        Projection {
            segment: i,
            t,
            offset_m,
            distance_m,
        }
    }

    /// Moves the progress to the nearest point of the polyline to `p` among the segments from the
    /// current one on whose start lies within `window_m` of the progress; it never moves back
    /// (a later segment wins a tie, so a corner passed is left behind).
    pub fn update(&mut self, p: Point, window_m: f64) -> Projection {
        let mut best = self.project(p, self.segment);
        self.s = self.s.max(self.along(best));
        for i in self.segment + 1..self.segments() {
            if self.cumulative[i] > self.s + window_m {
                break;
            }
            let candidate = self.project(p, i);
            if candidate.distance_m <= best.distance_m {
                best = candidate;
            }
        }
        if best.segment > self.segment {
            self.segment = best.segment;
            self.s = self.s.max(self.along(best));
        }
        best
    }

    /// The arc length of a projection's nearest point on its segment.
    fn along(&self, projection: Projection) -> f64 {
        let i = projection.segment;
        self.cumulative[i]
            + projection.t.clamp(0.0, 1.0) * (self.cumulative[i + 1] - self.cumulative[i])
    }

    /// Moves the progress to the start of the next segment, if there is one.
    pub fn advance_segment(&mut self) {
        if !self.is_last_segment() {
            self.segment += 1;
            self.s = self.s.max(self.cumulative[self.segment]);
        }
    }

    /// The point at arc length `s` (clamped to the polyline).
    pub fn point_at(&self, s: f64) -> Point {
        let s = s.clamp(0.0, self.length());
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .clamp(1, self.segments())
            - 1;
        let span = self.cumulative[i + 1] - self.cumulative[i];
        let f = if span > 0.0 {
            (s - self.cumulative[i]) / span
        } else {
            0.0
        };
        let (a, b) = (self.waypoints[i], self.waypoints[i + 1]);
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner() -> PathProgress {
        PathProgress::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    }

    #[test]
    fn projection_signs_and_distances() {
        let path = corner();
        let p = path.project([4.0, 0.5], 0);
        assert_eq!((p.t, p.offset_m, p.distance_m), (0.4, 0.5, 0.5));
        let p = path.project([12.0, -1.0], 0);
        assert!(p.t > 1.0 && p.offset_m == -1.0);
        assert!((p.distance_m - 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn progress_is_monotonic_and_leaves_a_passed_corner_behind() {
        let mut path = corner();
        path.update([5.0, 0.2], 2.0);
        assert_eq!((path.segment(), path.s()), (0, 5.0));
        // Backing up does not move the progress back.
        path.update([3.0, 0.2], 2.0);
        assert_eq!(path.s(), 5.0);
        // Past the corner along the first segment's line: the tie goes to the next segment.
        path.update([10.1, 0.0], 2.0);
        assert_eq!(path.segment(), 1);
        // Far-ahead segments beyond the window are not considered.
        let mut path = corner();
        // (2, 9) is nearer the second segment (8 m) than the first (9 m), but the second starts
        // 8 m beyond the progress.
        path.update([2.0, 9.0], 2.0);
        assert_eq!(path.segment(), 0);
    }

    #[test]
    fn points_along_the_polyline() {
        let path = corner();
        assert_eq!(path.length(), 20.0);
        assert_eq!(path.point_at(4.0), [4.0, 0.0]);
        assert_eq!(path.point_at(15.0), [10.0, 5.0]);
        assert_eq!(path.point_at(99.0), [10.0, 10.0]);
        assert_eq!(path.point_at(-1.0), [0.0, 0.0]);
    }
}
