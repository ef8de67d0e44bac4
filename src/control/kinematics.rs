//! Differential-drive kinematics under the no-side-slip assumption, shared by every robot.

use crate::planar::{Pose2, WheelSpeeds, wrap};

/// Wheel speeds for a body speed `v` (m/s) and yaw rate `omega` (rad/s).
pub fn inverse(v: f64, omega: f64, tread_m: f64) -> WheelSpeeds {
    WheelSpeeds {
        left: v - omega * tread_m / 2.0,
        right: v + omega * tread_m / 2.0,
    }
}

/// Body speed (m/s) and yaw rate (rad/s) of the given wheel speeds.
pub fn forward(wheels: WheelSpeeds, tread_m: f64) -> (f64, f64) {
    (
        (wheels.right + wheels.left) / 2.0,
        (wheels.right - wheels.left) / tread_m,
    )
}

/// Scales both wheels by the same factor so that neither exceeds `v_max`: the curvature is kept.
pub fn limit(wheels: WheelSpeeds, v_max: f64) -> WheelSpeeds {
    let largest = wheels.left.abs().max(wheels.right.abs());
    if largest > v_max {
        let scale = v_max / largest;
        WheelSpeeds {
            left: wheels.left * scale,
            right: wheels.right * scale,
        }
    } else {
        wheels
    }
}

/// Moves `pose` along the exact arc of constant (v, ω) for `dt` seconds.
pub fn arc_step(pose: Pose2, v: f64, omega: f64, dt: f64) -> Pose2 {
    if omega.abs() < 1e-12 {
        return Pose2 {
            x: pose.x + v * pose.yaw.cos() * dt,
            y: pose.y + v * pose.yaw.sin() * dt,
            yaw: pose.yaw,
        };
    }
    let turned = pose.yaw + omega * dt;
    Pose2 {
        x: pose.x + v / omega * (turned.sin() - pose.yaw.sin()),
        y: pose.y - v / omega * (turned.cos() - pose.yaw.cos()),
        yaw: wrap(turned),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.555;

    #[test]
    fn inverse_and_forward_are_inverses() {
        let w = inverse(0.8, 1.0, T);
        assert_eq!(w.left, 0.8 - 0.2775);
        assert_eq!(w.right, 0.8 + 0.2775);
        let (v, omega) = forward(w, T);
        assert!((v - 0.8).abs() < 1e-15 && (omega - 1.0).abs() < 1e-15);
        let turn = inverse(0.0, 1.0, T);
        assert_eq!((turn.left, turn.right), (-0.2775, 0.2775));
    }

    #[test]
    fn limit_keeps_curvature() {
        let w = limit(
            WheelSpeeds {
                left: 0.5,
                right: 2.0,
            },
            1.0,
        );
        assert_eq!((w.left, w.right), (0.25, 1.0));
        let w = limit(
            WheelSpeeds {
                left: -3.0,
                right: 1.5,
            },
            1.0,
        );
        assert_eq!((w.left, w.right), (-1.0, 0.5));
        let inside = WheelSpeeds {
            left: 0.9,
            right: -1.0,
        };
        assert_eq!(limit(inside, 1.0), inside);
    }

    #[test]
    fn arc_step_matches_fine_euler() {
        let start = Pose2::new(1.0, 2.0, 0.3);
        for (v, omega) in [
            (0.8, 0.0),
            (0.8, 1.0),
            (0.0, -1.0),
            (0.5, -2.0),
            (-0.3, 0.7),
        ] {
            let exact = arc_step(start, v, omega, 1.5);
            let mut euler = start;
            let n = 200_000;
            let h = 1.5 / n as f64;
            for _ in 0..n {
                euler = Pose2 {
                    x: euler.x + v * euler.yaw.cos() * h,
                    y: euler.y + v * euler.yaw.sin() * h,
                    yaw: euler.yaw + omega * h,
                };
            }
            assert!(
                (exact.x - euler.x).abs() < 1e-5 && (exact.y - euler.y).abs() < 1e-5,
                "v {v} ω {omega}: {exact:?} vs {euler:?}"
            );
            assert!(wrap(exact.yaw - euler.yaw).abs() < 1e-9);
        }
    }

    #[test]
    fn arc_steps_compose() {
        let start = Pose2::new(0.0, 0.0, 0.0);
        let once = arc_step(start, 0.8, 0.5, 2.0);
        let twice = arc_step(arc_step(start, 0.8, 0.5, 1.0), 0.8, 0.5, 1.0);
        assert!((once.x - twice.x).abs() < 1e-12 && (once.y - twice.y).abs() < 1e-12);
    }
}
