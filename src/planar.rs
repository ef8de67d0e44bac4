//! Planar geometry shared by every stage: points, poses, wheel speeds, link poses, angles and
//! the interpolation of poses in time. A leaf: it imports nothing of the crate.

use std::f64::consts::{PI, TAU};

use serde::Serialize;

/// A point in world metres (x right, y up).
pub type Point = [f64; 2];

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pose2 {
    /// Position along x (m).
    pub x: f64,
    /// Position along y (m).
    pub y: f64,
    /// Heading, counter-clockwise from +x (rad, in (−π, π]).
    #[serde(rename = "yaw_rad")]
    pub yaw: f64,
}

impl Pose2 {
    /// A pose at (x, y) facing `yaw`.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Pose2 { x, y, yaw }
    }

    /// The position [x, y].
    pub fn position(&self) -> Point {
        [self.x, self.y]
    }

    /// Distance from this pose's position to `p`.
    pub fn distance_to(&self, p: Point) -> f64 {
        (p[0] - self.x).hypot(p[1] - self.y)
    }

    /// `local` (a pose in this pose's frame) in the frame this pose is in.
    pub fn compose(&self, local: Pose2) -> Pose2 {
        let (sin, cos) = self.yaw.sin_cos();
        Pose2::new(
            self.x + cos * local.x - sin * local.y,
            self.y + sin * local.x + cos * local.y,
            wrap(self.yaw + local.yaw),
        )
    }

    /// `p` (a point in the frame this pose is in) in this pose's frame.
    pub fn local(&self, p: Point) -> Point {
        let (sin, cos) = self.yaw.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [cos * dx + sin * dy, -sin * dx + cos * dy]
    }

    /// `other` (a pose in the frame this pose is in) in this pose's frame: the inverse of
    /// [`Pose2::compose`].
    pub fn relative(&self, other: Pose2) -> Pose2 {
        let [x, y] = self.local(other.position());
        Pose2::new(x, y, wrap(other.yaw - self.yaw))
    }

    /// The pose a fraction `f` of the way to `other`, turning the shorter way.
    pub fn lerp(&self, other: Pose2, f: f64) -> Pose2 {
        Pose2 {
            x: self.x + (other.x - self.x) * f,
            y: self.y + (other.y - self.y) * f,
            yaw: wrap(self.yaw + wrap(other.yaw - self.yaw) * f),
        }
    }
}

/// The pose at `t_s` along time-stamped poses sorted by time, interpolated between neighbours
/// and held before the first and after the last.
pub fn pose_at_time<T>(items: &[T], t_s: f64, timed: impl Fn(&T) -> (f64, Pose2)) -> Pose2 {
    let i = items.partition_point(|item| timed(item).0 <= t_s);
    let Some(before) = items.get(i.saturating_sub(1)) else {
        return Pose2::default();
    };
    let (ta, a) = timed(before);
    match items.get(i) {
        Some(after) if i > 0 => {
            let (tb, b) = timed(after);
            a.lerp(b, ((t_s - ta) / (tb - ta)).clamp(0.0, 1.0))
        }
        _ => a,
    }
}

/// Left and right wheel surface speeds (m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WheelSpeeds {
    /// Left wheels' surface speed (m/s).
    pub left: f64,
    /// Right wheels' surface speed (m/s).
    pub right: f64,
}

impl WheelSpeeds {
    /// Both sides stopped.
    pub const STOP: WheelSpeeds = WheelSpeeds {
        left: 0.0,
        right: 0.0,
    };
}

/// A rigid pose in the world: translation (m) and unit quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LinkPose {
    /// Position (m).
    pub translation: [f32; 3],
    /// Rotation as a quaternion [x, y, z, w].
    pub rotation: [f32; 4],
}

/// Wraps an angle into [-π, π) with a floor-style modulo.
pub fn wrap(angle: f64) -> f64 {
    let shifted = angle + PI;
    // Already in a turn's range, the remainder is the value itself (it is exact): skip it.
    if (0.0..TAU).contains(&shifted) {
        return shifted - PI;
    }
    shifted.rem_euclid(TAU) - PI
}

/// The heading from `a` to `b` (rad).
pub fn heading(a: Point, b: Point) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// The length of a polyline (m): the sum of its segments.
pub fn polyline_length(line: &[Point]) -> f64 {
    line.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// Shortest distance from `p` to a polyline (to the single point if it has one vertex).
pub fn distance_to_polyline(p: Point, line: &[Point]) -> f64 {
    if line.len() == 1 {
        return (p[0] - line[0][0]).hypot(p[1] - line[0][1]);
    }
    line.windows(2)
        .map(|w| distance_to_segment(p, w[0], w[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Shortest distance from `p` to the segment from `a` to `b`.
pub fn distance_to_segment(p: Point, a: Point, b: Point) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let t = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - (a[0] + t * dx)).hypot(p[1] - (a[1] + t * dy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_handles_negative_and_large_angles() {
        assert_eq!(wrap(0.0), 0.0);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((wrap(-7.0) - (-7.0 + TAU)).abs() < 1e-12);
        assert!((wrap(13.0) - (13.0 - 2.0 * TAU)).abs() < 1e-12);
        assert_eq!(wrap(PI), -PI, "π maps to -π: the range is [-π, π)");
        assert_eq!(wrap(-PI), -PI);
        assert!((wrap(-0.1) + 0.1).abs() < 1e-15);
    }

    #[test]
    fn polyline_distance() {
        let line = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(distance_to_polyline([5.0, 3.0], &line), 3.0);
        assert_eq!(distance_to_polyline([-3.0, -4.0], &line), 5.0);
        assert_eq!(distance_to_polyline([12.0, 5.0], &line), 2.0);
        assert_eq!(distance_to_polyline([1.0, 1.0], &[[1.0, 4.0]]), 3.0);
    }

    #[test]
    fn poses_interpolate_in_time_and_hold_at_the_ends() {
        let poses = [
            (0.0, Pose2::new(0.0, 0.0, 3.0)),
            (1.0, Pose2::new(2.0, 0.0, -3.0)),
        ];
        let at = |t| pose_at_time(&poses, t, |p| *p);
        assert_eq!(at(-1.0), poses[0].1);
        assert_eq!(at(5.0), poses[1].1);
        let half = at(0.5);
        assert_eq!(half.x, 1.0);
        // 3 rad to -3 rad turns the short way, through ±π.
        assert!((half.yaw.abs() - PI).abs() < 1e-9, "{}", half.yaw);
        assert_eq!(
            pose_at_time::<(f64, Pose2)>(&[], 1.0, |p| *p),
            Pose2::default()
        );
    }
}
