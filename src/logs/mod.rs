//! Logged runs: a real robot's poses from a CSV or a ROS 2 bag, replayed as a trace that draws,
//! tabulates and exports like a simulated one.
//!
//! [`read`] turns a `mode = "log"` run's keys into poses in the map's frame, time 0 at the
//! window's first pose; [`replay`] turns them into a [`Trace`]: the wheels turned by the distance
//! each side drove, wall contact from the footprint as for every run, gaps counted and marked.
//! [`bag`] reads bag folders, MCAP and SQLite storage; [`msgs`] decodes and encodes the messages.

pub mod bag;
pub(crate) mod cdr;
mod csv;
pub mod msgs;
mod tf;

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::model::RobotModel;
use crate::plan::{Footprint, Plan};
use crate::planar::{LinkPose, Pose2, WheelSpeeds, wrap};
use crate::scenario::{Mode, RunSpec, Scenario};
use crate::trace::{Metrics, Sample, Trace, footprint_contact};

use bag::log_error;
pub use bag::{Bag, Topic};

/// A log's poses in time order, in the map's frame, times (s) from the window's first pose.
#[derive(Debug, Clone, PartialEq)]
pub struct LogPoses {
    /// Each pose's time from the log's first (s).
    pub t_s: Vec<f64>,
    /// The poses, in the map frame.
    pub poses: Vec<Pose2>,
    /// What was done to the log on the way (sorted, duplicates dropped), for the user.
    pub notes: Vec<String>,
}

/// The file a run's `log` names, relative to the scenario's folder.
pub fn log_path(spec: &RunSpec, base_dir: &Path) -> PathBuf {
    base_dir.join(spec.log.as_deref().unwrap_or(""))
}

/// Reads the poses of a `mode = "log"` run: the file, the topic, the window and the offset.
pub fn read(spec: &RunSpec, base_dir: &Path) -> Result<LogPoses> {
    let path = log_path(spec, base_dir);
    let is_csv = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut notes = Vec::new();
    // Times relative to the log's first pose, in seconds.
    let relative: Vec<(f64, Pose2)> = if is_csv {
        let bytes = bag::read_input(&path)?;
        let text = String::from_utf8(bytes).map_err(|_| log_error(&path, "not UTF-8 text"))?;
        let poses = csv::parse(&text).map_err(|e| log_error(&path, e))?;
        let t0 = poses[0].0;
        poses.into_iter().map(|(t, p)| (t - t0, p)).collect()
    } else {
        let stamped = read_bag(spec, &path, &mut notes)?;
        let t0 = stamped[0].0;
        stamped
            .into_iter()
            .map(|(t, p)| ((t - t0) as f64 * 1e-9, p))
            .collect()
    };
    let (start, end) = spec
        .log_time
        .map_or((0.0, f64::INFINITY), |[start, end]| (start, end));
    let kept: Vec<(f64, Pose2)> = relative
        .into_iter()
        .filter(|(t, _)| *t >= start - 1e-9 && *t <= end + 1e-9)
        .collect();
    let Some(&(t0, _)) = kept.first() else {
        return Err(log_error(
            &path,
            format!(
                "no pose in the window log_time = [{start}, {end}] (seconds from the log's first \
                 pose)"
            ),
        ));
    };
    let offset = spec.log_offset.map_or(Pose2::default(), |[x, y, yaw_deg]| {
        Pose2::new(x, y, yaw_deg.to_radians())
    });
    let place = |p: Pose2| {
        if spec.log_offset.is_some() {
            offset.compose(p)
        } else {
            p
        }
    };
    Ok(LogPoses {
        t_s: kept.iter().map(|(t, _)| t - t0).collect(),
        poses: kept.iter().map(|&(_, p)| place(p)).collect(),
        notes,
    })
}

/// The bag's topics as a list for messages: `name (type, N messages)`.
fn topic_list(topics: &[Topic]) -> String {
    if topics.is_empty() {
        return "it has no topics".into();
    }
    let listed: Vec<String> = topics
        .iter()
        .map(|t| format!("{} ({}, {} messages)", t.name, t.type_name, t.count))
        .collect();
    format!("its topics: {}", listed.join("; "))
}

/// Poses from a bag, by stamp (ns): header stamps, or the receive time where a message has
/// none; messages out of stamp order are sorted (said in `notes`), repeated stamps dropped.
fn read_bag(spec: &RunSpec, path: &Path, notes: &mut Vec<String>) -> Result<Vec<(i64, Pose2)>> {
    let bag = Bag::open(path)?;
    let topics = bag.topics()?;
    let pose_topics: Vec<&Topic> = topics
        .iter()
        .filter(|t| msgs::POSE_TYPES.contains(&t.type_name.as_str()))
        .collect();
    let topic = match spec.topic.as_deref() {
        Some(name) => topics.iter().find(|t| t.name == name).ok_or_else(|| {
            log_error(
                path,
                format!(
                    "no topic {name} (the run's `topic`); {}",
                    topic_list(&topics)
                ),
            )
        })?,
        None => match pose_topics.as_slice() {
            [one] => *one,
            _ => {
                return Err(log_error(
                    path,
                    format!(
                        "{} topics of a pose type ({}): name one with `topic`; {}",
                        pose_topics.len(),
                        msgs::POSE_TYPES.join(", "),
                        topic_list(&topics)
                    ),
                ));
            }
        },
    };
    if !msgs::POSE_TYPES.contains(&topic.type_name.as_str()) {
        return Err(log_error(
            path,
            format!(
                "topic {} is {}: a logged run reads {}; {}",
                topic.name,
                topic.type_name,
                msgs::POSE_TYPES.join(", "),
                topic_list(&topics)
            ),
        ));
    }
    let check = |t: &Topic| match &t.schema {
        Some(text) => msgs::check_schema(&t.type_name, text)
            .map_err(|e| log_error(path, format!("topic {}: {e}", t.name))),
        None => Ok(()),
    };
    check(topic)?;
    let mut poses: Vec<(i64, Pose2)> = Vec::new();
    if topic.type_name == msgs::TF_MESSAGE {
        let mut transforms = Vec::new();
        let mut read_tf = |t: &Topic, is_static: bool| {
            check(t)?;
            bag.messages(&t.name, |time, data| {
                for tf in msgs::decode_tf(data)? {
                    transforms.push((tf.stamp_ns.unwrap_or(time), tf, is_static));
                }
                Ok(())
            })
        };
        read_tf(topic, false)?;
        if let Some(statics) = topics
            .iter()
            .find(|t| t.name == "/tf_static" && t.type_name == msgs::TF_MESSAGE)
            && statics.name != topic.name
        {
            read_tf(statics, true)?;
        }
        let frame = spec.log_frame.as_deref().unwrap_or("map");
        let child = spec.log_child_frame.as_deref().unwrap_or("base_link");
        poses = tf::poses(transforms, frame, child)
            .map_err(|e| log_error(path, format!("topic {}: {e}", topic.name)))?;
    } else {
        bag.messages(&topic.name, |time, data| {
            let message = msgs::decode_pose(&topic.type_name, data)?;
            poses.push((message.stamp_ns.unwrap_or(time), message.pose));
            Ok(())
        })?;
    }
    if poses.is_empty() {
        return Err(log_error(
            path,
            format!("topic {} has no messages", topic.name),
        ));
    }
    if let Some(i) = poses.windows(2).position(|w| w[1].0 < w[0].0) {
        notes.push(format!(
            "{}: message {} on {} is stamped {:.3} s before the one received before it: the \
             poses are sorted by their stamps",
            path.display(),
            i + 2,
            topic.name,
            (poses[i].0 - poses[i + 1].0) as f64 * 1e-9
        ));
        poses.sort_by_key(|p| p.0);
    }
    let before = poses.len();
    poses.dedup_by_key(|p| p.0);
    if poses.len() < before {
        notes.push(format!(
            "{}: {} poses on {} repeat an earlier stamp: the first of each is kept",
            path.display(),
            before - poses.len(),
            topic.name
        ));
    }
    Ok(poses)
}

/// A logged run as a trace on `plan`: the poses read by [`read`], the wheels turned by the
/// distance each side drove (on the scenario's robot), wall contact from its footprint, and a
/// break after every gap longer than the run's `log_gap_s`.
pub fn replay(spec: &RunSpec, scenario: &Scenario, plan: &Plan) -> Result<Trace> {
    let log = read(spec, &scenario.base_dir)?;
    for note in &log.notes {
        eprintln!("note: run `{}`: {note}", spec.label);
    }
    let model = RobotModel::for_scenario(scenario)?;
    let wheels = model.drive_wheels_of(&scenario.robot)?;
    let tread = scenario.control.tread();
    let rest = model.rest_poses();
    // A wheel turns forward about its axis when that axis, in the robot's frame, points left.
    let turn_sign = |j: usize| {
        let joint = &model.joints[j];
        let axis = rest[joint.child].rotation * joint.axis;
        if axis.y < 0.0 { -1.0 } else { 1.0 }
    };
    let n = log.t_s.len();
    // Each step between two poses, once: what each side rolled, and whether it was sideways.
    let steps: Vec<([f64; 2], bool)> = log
        .poses
        .windows(2)
        .map(|w| side_distances(w[0], w[1], tread))
        .collect();
    let gap = |i: usize| log.t_s[i + 1] - log.t_s[i] > spec.gap_s();
    let mut breaks = Vec::new();
    let mut travelled = [0.0f64; 2];
    let mut samples = Vec::with_capacity(n);
    for i in 0..n {
        let (t, pose) = (log.t_s[i], log.poses[i]);
        if i > 0 {
            let (side, sideways) = steps[i - 1];
            if gap(i - 1) {
                breaks.push(i);
            } else if !sideways {
                travelled[0] += side[0];
                travelled[1] += side[1];
            }
        }
        // The wheel speeds held from this pose to the next (the last pose, or one before a
        // gap: stopped).
        let wheels_now = match steps.get(i) {
            Some(&(side, _)) if !gap(i) => {
                let dt = log.t_s[i + 1] - t;
                WheelSpeeds {
                    left: side[0] / dt,
                    right: side[1] / dt,
                }
            }
            _ => WheelSpeeds::STOP,
        };
        let angles: Vec<(usize, f32)> = wheels
            .left
            .iter()
            .map(|&j| (j, travelled[0]))
            .chain(wheels.right.iter().map(|&j| (j, travelled[1])))
            .map(|(j, d)| (j, (turn_sign(j) * d / f64::from(wheels.radius_m)) as f32))
            .collect();
        let base = rapier3d::math::Pose::from_parts(
            rapier3d::math::Vector::new(pose.x as f32, pose.y as f32, 0.0),
            rapier3d::math::Rotation::from_rotation_z(pose.yaw as f32),
        );
        let links = model
            .poses_with(&angles)
            .into_iter()
            .map(|p| {
                let world = base * p;
                LinkPose {
                    translation: world.translation.to_array(),
                    rotation: world.rotation.to_array(),
                }
            })
            .collect();
        samples.push(Sample {
            t_s: t,
            pose,
            wheels: wheels_now,
            contact_steps: 0,
            contact_s: 0.0,
            estimate: None,
            fix: None,
            links,
        });
    }
    let footprint = Footprint::new(scenario.robot.footprint(), plan);
    let contact = footprint_contact(
        &samples,
        &breaks,
        &footprint,
        1.0 / scenario.physics.rate_hz,
    );
    for (sample, (steps, seconds)) in samples.iter_mut().zip(contact) {
        sample.contact_steps = steps;
        sample.contact_s = seconds;
    }
    let mut trace = Trace {
        robot: spec.robot.as_str().to_string(),
        mode: Mode::Log,
        controller: "log".into(),
        sensing: "log".into(),
        finished: true,
        link_names: model.links.iter().map(|l| l.name.clone()).collect(),
        samples,
        segment_ends: Vec::new(),
        breaks,
        predictions: Vec::new(),
        filter: None,
        metrics: Metrics::default(),
        planner: "log".into(),
        navigation: Default::default(),
    };
    trace.metrics = Metrics::from_trace(&trace, plan, &scenario.control);
    trace.metrics.footprint_contact_s = trace.metrics.wall_contact_s;
    Ok(trace)
}

/// The distance each side (left, right) rolled from `a` to `b` for a robot of `tread`: the
/// signed distance along the heading, less and plus the turn times half the tread. The flag is
/// true when the step is sideways (more across the heading than along it): not a drive.
fn side_distances(a: Pose2, b: Pose2, tread: f64) -> ([f64; 2], bool) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let mid = a.yaw + wrap(b.yaw - a.yaw) / 2.0;
    let (sin, cos) = mid.sin_cos();
    let along = dx * cos + dy * sin;
    let across = -dx * sin + dy * cos;
    let turn = wrap(b.yaw - a.yaw);
    (
        [along - turn * tread / 2.0, along + turn * tread / 2.0],
        across.abs() > along.abs().max(0.05),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_distances_of_a_straight_and_a_turn() {
        let ([l, r], sideways) =
            side_distances(Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0), 0.5);
        assert_eq!((l, r, sideways), (1.0, 1.0, false));
        let ([l, r], _) = side_distances(Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 0.0, 1.0), 0.5);
        assert!((l + 0.25).abs() < 1e-12 && (r - 0.25).abs() < 1e-12);
        let (_, sideways) =
            side_distances(Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 3.0, 0.0), 0.5);
        assert!(sideways);
    }
}
