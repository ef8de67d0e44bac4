//! Cameras: a smoothed chase camera per run and the top-down map camera.

use rapier3d::glamx::glam::camera::rh::{proj::directx, view::look_at_mat4};
use rapier3d::glamx::glam::{Mat4, Vec3};

use crate::planar::{Pose2, pose_at_time};
use crate::trace::Trace;

/// Where a chase camera sits relative to the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChaseSettings {
    /// Distance behind the robot (m). Default 3.5, as the reference camera.
    pub behind_m: f32,
    /// Height above the ground (m). Default 2.0.
    pub above_m: f32,
    /// How far ahead of the robot it looks (m). Default 1.0.
    pub look_ahead_m: f32,
    /// Smoothing time constant (s): larger follows turns more lazily. Default 0.6.
    pub smoothing_s: f64,
    /// Vertical field of view (degrees). Default 60.
    pub fov_deg: f32,
}

impl ChaseSettings {
    /// These settings with the camera's distances times `scale`, for a robot `scale` times the
    /// Husky's size.
    pub fn scaled(self, scale: f32) -> Self {
        ChaseSettings {
            behind_m: self.behind_m * scale,
            above_m: self.above_m * scale,
            look_ahead_m: self.look_ahead_m * scale,
            ..self
        }
    }
}

impl Default for ChaseSettings {
    fn default() -> Self {
        ChaseSettings {
            behind_m: 3.5,
            above_m: 2.0,
            look_ahead_m: 1.0,
            smoothing_s: 0.6,
            fov_deg: 60.0,
        }
    }
}

/// A chase camera's smoothed position and heading at every trace sample. Smoothing runs over
/// sim time, not frames, so a frame's camera depends only on its time: frames can be rendered
/// in any order, at any rate, and come out the same.
#[derive(Debug, Clone)]
pub struct ChaseTrack {
    /// The smoothed camera pose at each trace sample's time.
    states: Vec<(f64, Pose2)>,
    settings: ChaseSettings,
}

impl ChaseTrack {
    pub fn new(trace: &Trace, settings: ChaseSettings) -> Self {
        let mut states: Vec<(f64, Pose2)> = Vec::with_capacity(trace.samples.len());
        for sample in &trace.samples {
            let state = match states.last() {
                Some(&(t0, previous)) => {
                    let a = 1.0 - (-(sample.t_s - t0) / settings.smoothing_s).exp();
                    previous.lerp(sample.pose, a)
                }
                None => sample.pose,
            };
            states.push((sample.t_s, state));
        }
        ChaseTrack { states, settings }
    }

    /// The smoothed pose at time `t_s`, interpolated between samples.
    pub fn state_at(&self, t_s: f64) -> Pose2 {
        pose_at_time(&self.states, t_s, |&state| state)
    }

    /// View-projection matrix at `t_s` for a viewport of `aspect` (width / height).
    pub fn view_proj(&self, t_s: f64, aspect: f32) -> Mat4 {
        let (eye, target) = self.eye_and_target(t_s);
        let view = look_at_mat4(eye, target, Vec3::Z);
        let s = &self.settings;
        let proj = directx::perspective(s.fov_deg.to_radians(), aspect, 0.1, 200.0);
        proj * view
    }

    /// Where the camera is at `t_s` (m).
    pub fn eye(&self, t_s: f64) -> Vec3 {
        self.eye_and_target(t_s).0
    }

    fn eye_and_target(&self, t_s: f64) -> (Vec3, Vec3) {
        let Pose2 { x, y, yaw } = self.state_at(t_s);
        let s = &self.settings;
        let forward = Vec3::new(yaw.cos() as f32, yaw.sin() as f32, 0.0);
        let robot = Vec3::new(x as f32, y as f32, 0.0);
        let eye = robot - forward * s.behind_m + Vec3::Z * s.above_m;
        let target = robot + forward * s.look_ahead_m + Vec3::Z * 0.2;
        (eye, target)
    }
}

/// Looks straight down on the rectangle `min`..`max` (m), keeping it whole in a viewport of
/// `aspect`, with +y up on screen.
#[cfg(test)]
pub fn top_down(min: [f32; 2], max: [f32; 2], aspect: f32) -> Mat4 {
    top_down_below_strip(min, max, aspect, 0.0).0
}

/// Looks straight down on the rectangle `min`..`max` (m) with +y up on screen, keeping the top
/// `strip_share` of a viewport of `aspect` free (for a title) and the rectangle whole and centred
/// in the rest; and half the height the viewport shows (m): its height in pixels turns that into
/// metres per pixel.
pub fn top_down_below_strip(
    min: [f32; 2],
    max: [f32; 2],
    aspect: f32,
    strip_share: f32,
) -> (Mat4, f32) {
    let below = 1.0 - strip_share.clamp(0.0, 0.9);
    let (mut half_w, mut half_h) = ((max[0] - min[0]) / 2.0, (max[1] - min[1]) / 2.0);
    // Fit the rectangle in the part below the strip, of aspect `aspect / below`.
    if half_w / half_h < aspect / below {
        half_w = half_h * aspect / below;
    } else {
        half_h = half_w * below / aspect;
    }
    let whole_half_h = half_h / below;
    // The view's centre sits higher than the rectangle's by what the strip adds on top.
    let centre = Vec3::new(
        (min[0] + max[0]) / 2.0,
        (min[1] + max[1]) / 2.0 + whole_half_h - half_h,
        0.0,
    );
    let eye = centre + Vec3::Z * 50.0;
    let view = look_at_mat4(eye, centre, Vec3::Y);
    let proj = directx::orthographic(-half_w, half_w, -whole_half_h, whole_half_h, 1.0, 100.0);
    (proj * view, whole_half_h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::WheelSpeeds;
    use crate::trace::{Metrics, Mode, Sample};

    fn trace(poses: &[(f64, f64, f64, f64)]) -> Trace {
        Trace {
            robot: "ideal".into(),
            mode: Mode::Closed,
            controller: "heading".into(),
            sensing: "truth".into(),
            finished: false,
            link_names: Vec::new(),
            samples: poses
                .iter()
                .map(|&(t, x, y, yaw)| Sample {
                    t_s: t,
                    pose: Pose2::new(x, y, yaw),
                    wheels: WheelSpeeds::STOP,
                    contact_steps: 0,
                    contact_s: 0.0,
                    estimate: None,
                    fix: None,
                    links: Vec::new(),
                })
                .collect(),
            segment_ends: Vec::new(),
            breaks: Vec::new(),
            predictions: Vec::new(),
            filter: None,
            metrics: Metrics::default(),
            planner: "astar".into(),
            navigation: Default::default(),
        }
    }

    #[test]
    fn chase_camera_lags_a_turn_then_catches_up() {
        let samples: Vec<_> = (0..=100)
            .map(|i| (i as f64 * 0.05, 0.0, 0.0, if i >= 10 { 1.5 } else { 0.0 }))
            .collect();
        let track = ChaseTrack::new(&trace(&samples), ChaseSettings::default());
        let just_after = track.state_at(0.55).yaw;
        assert!(just_after > 0.0 && just_after < 0.5, "{just_after}");
        assert!((track.state_at(5.0).yaw - 1.5).abs() < 0.01);
        // Between samples the state interpolates.
        let mid = track.state_at(0.525).yaw;
        assert!(mid > track.state_at(0.5).yaw && mid < just_after);
    }

    #[test]
    fn top_down_keeps_the_map_in_view() {
        let m = top_down([0.0, 0.0], [30.0, 30.0], 1.0);
        let corner = m.project_point3(Vec3::new(30.0, 30.0, 0.0));
        assert!((corner.x - 1.0).abs() < 1e-5 && (corner.y - 1.0).abs() < 1e-5);
        let wide = top_down([0.0, 0.0], [30.0, 30.0], 2.0);
        let corner = wide.project_point3(Vec3::new(30.0, 30.0, 0.0));
        assert!((corner.x - 0.5).abs() < 1e-5 && (corner.y - 1.0).abs() < 1e-5);
    }
}
