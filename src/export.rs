//! Runs out as one MCAP file for Foxglove and `ros2 bag play`: `ros2msg` schemas, CDR messages.
//!
//! Topics: `/map` (nav_msgs/msg/OccupancyGrid, once, latched), `/plan` (nav_msgs/msg/Path, once),
//! and for each run `/runs/<label>/odom` (nav_msgs/msg/Odometry at every sample) and
//! `/runs/<label>/path` (its whole trace as a nav_msgs/msg/Path, once), with
//! tf2_msgs/msg/TFMessage on `/tf` (map → `<label>/base_link` at every sample). A run localised
//! by AMCL adds `/runs/<label>/scan` (sensor_msgs/msg/LaserScan, each scan its scanner took, in
//! `<label>/base_link`) and `/runs/<label>/amcl_pose` (geometry_msgs/msg/PoseWithCovarianceStamped
//! at each filter update, as Nav2 publishes it). Stamps are the runs' own times from 0; a logged
//! run read back from the file gives its trace again.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use crate::error::{Error, Result};
use crate::logs::msgs;
use crate::plan::{Cell, Plan};
use crate::planar::{Pose2, heading};
use crate::run::Record;
use crate::sensing::lidar::Scanner;

/// The frame every pose is in.
const MAP_FRAME: &str = "map";

/// rosbag2's QoS profile (bag metadata version 8) for a latched topic: reliable, transient local,
/// so a player hands `/map` to late subscribers. Other topics use rosbag2's empty profile.
const LATCHED_QOS: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  \
deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    \
nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    \
nsec: 4294967295\n  avoid_ros_namespace_conventions: false\n";

/// How many messages went out on each topic.
pub type Counts = BTreeMap<String, u64>;

/// A label as a ROS name segment: letters, digits and `_`, not starting with a digit; labels
/// that would collide get `_2`, `_3`, … in run order.
pub fn topic_names(labels: &[&str]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for label in labels {
        let mut name: String = label
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        if name.is_empty() || name.starts_with(|c: char| c.is_ascii_digit()) {
            name.insert_str(0, "run_");
        }
        let mut unique = name.clone();
        let mut n = 2;
        while names.contains(&unique) {
            unique = format!("{name}_{n}");
            n += 1;
        }
        names.push(unique);
    }
    names
}

fn nanoseconds(t_s: f64) -> i64 {
    (t_s * 1e9).round() as i64
}

/// The poses of a polyline, each facing along its segment (the last facing as the one before).
fn path_poses(points: &[[f64; 2]]) -> Vec<Pose2> {
    (0..points.len())
        .map(|i| {
            let (a, b) = match (points.get(i), points.get(i + 1)) {
                (Some(&a), Some(&b)) => (a, b),
                _ if i > 0 => (points[i - 1], points[i]),
                _ => (points[i], points[i]),
            };
            Pose2::new(points[i][0], points[i][1], heading(a, b))
        })
        .collect()
}

/// The map as ROS stores it: rows from the bottom, 100 for a wall, 50 for mud, 0 for free.
fn occupancy(plan: &Plan) -> Vec<u8> {
    let grid = &plan.grid;
    let (rows, cols) = (grid.rows(), grid.cols());
    let mut cells = Vec::with_capacity(rows * cols);
    for from_bottom in 0..rows {
        let row = rows - 1 - from_bottom;
        for col in 0..cols {
            cells.push(match grid.cell((row, col)) {
                Cell::Wall => 100,
                Cell::Mud => 50,
                Cell::Free => 0,
            });
        }
    }
    cells
}

/// One message to write: its time and which run, sample and topic it is.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Event {
    time_ns: i64,
    run: usize,
    kind: u8,
    sample: usize,
}

const ODOM: u8 = 0;
const TF: u8 = 1;
const PATH: u8 = 2;
const RECOVERY: u8 = 3;
const SCAN: u8 = 4;
const AMCL_POSE: u8 = 5;

/// The frame a run's scans are in: its base where the scanner sits there, else `<name>/laser`
/// (placed on /tf_static).
fn scanner_frame(name: &str, scanner: &Scanner) -> String {
    if scanner.at_robot_frame() {
        format!("{name}/base_link")
    } else {
        format!("{name}/laser")
    }
}

/// Scan `number`, with the robot at `pose`, as a LaserScan in `frame`.
fn scan_message(scanner: &Scanner, ns: i64, frame: &str, pose: Pose2, number: u64) -> Vec<u8> {
    let spec = &scanner.spec;
    let geometry = msgs::ScanGeometry {
        angle_min: spec.angle_min,
        angle_max: spec.angle_max,
        angle_increment: spec.angle_increment(),
        scan_time_s: 1.0 / spec.rate_hz,
        range_min: spec.range_min,
        range_max: spec.range_max,
    };
    msgs::encode_laser_scan(ns, frame, geometry, &scanner.scan(pose, number))
}

/// Writes every record to `path` as one MCAP file with zstd chunks (replacing it whole, never
/// half-written) and returns the message count of each topic.
pub fn mcap(records: &[Record], path: &Path) -> Result<Counts> {
    if records.is_empty() {
        return Err(Error::Usage(
            "nothing to export: the scenario has no runs".into(),
        ));
    }
    let (bytes, counts) = mcap_bytes(records, true)
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    crate::output::write_atomic(path, &bytes)?;
    Ok(counts)
}

/// The MCAP file of [`mcap()`] in memory, its chunks zstd-compressed or not (no records: an
/// error).
pub fn mcap_bytes(
    records: &[Record],
    compressed: bool,
) -> std::result::Result<(Vec<u8>, Counts), mcap::McapError> {
    let Some(first) = records.first() else {
        return Err(mcap::McapError::Io(std::io::Error::other("no runs")));
    };
    let options = mcap::WriteOptions::new()
        .profile("ros2")
        .library(format!("pathreel {}", env!("CARGO_PKG_VERSION")))
        // zstd chunks compressed on this thread: the same bytes on every machine.
        .compression_threads(0)
        .compression(compressed.then_some(mcap::Compression::Zstd));
    let mut writer = options.create(Cursor::new(Vec::new()))?;
    let schema = |writer: &mut mcap::Writer<Cursor<Vec<u8>>>, ty: &str| {
        writer.add_schema(ty, "ros2msg", msgs::schema(ty).as_bytes())
    };
    let odom_schema = schema(&mut writer, msgs::ODOMETRY)?;
    let path_schema = schema(&mut writer, msgs::PATH)?;
    let grid_schema = schema(&mut writer, msgs::OCCUPANCY_GRID)?;
    let tf_schema = schema(&mut writer, msgs::TF_MESSAGE)?;
    let qos = |profile: &str| BTreeMap::from([("offered_qos_profiles".into(), profile.into())]);
    let mut counts = Counts::new();
    let mut channel =
        |writer: &mut mcap::Writer<Cursor<Vec<u8>>>, schema: u16, topic: &str, profile: &str| {
            counts.entry(topic.to_string()).or_insert(0);
            writer.add_channel(schema, topic, "cdr", &qos(profile))
        };
    let map_channel = channel(&mut writer, grid_schema, "/map", LATCHED_QOS)?;
    let plan_channel = channel(&mut writer, path_schema, "/plan", "")?;
    let tf_channel = channel(&mut writer, tf_schema, "/tf", "")?;
    let labels: Vec<&str> = records.iter().map(Record::label).collect();
    let names = topic_names(&labels);
    let mut run_channels = Vec::new();
    for name in &names {
        let odom = channel(&mut writer, odom_schema, &format!("/runs/{name}/odom"), "")?;
        let trail = channel(&mut writer, path_schema, &format!("/runs/{name}/path"), "")?;
        run_channels.push((odom, trail));
    }
    // A run whose navigator recovered has its recoveries as text, one message as each starts.
    let recovered = |r: &Record| !r.trace.navigation.recoveries.is_empty();
    let mut recovery_channels = vec![None; records.len()];
    if records.iter().any(recovered) {
        let string_schema = schema(&mut writer, msgs::STRING)?;
        for (run, _) in records.iter().enumerate().filter(|(_, r)| recovered(r)) {
            let topic = format!("/runs/{}/recovery", names[run]);
            recovery_channels[run] = Some(channel(&mut writer, string_schema, &topic, "")?);
        }
    }
    // A run localised by AMCL has its scans and its estimates.
    let scanners: Vec<Option<Scanner>> = records.iter().map(Record::scanner).collect();
    let mut sensing_channels = vec![None; records.len()];
    if scanners.iter().any(Option::is_some) {
        let scan_schema = schema(&mut writer, msgs::LASER_SCAN)?;
        let pose_schema = schema(&mut writer, msgs::POSE_COVARIANCE_STAMPED)?;
        for (run, _) in scanners.iter().enumerate().filter(|(_, s)| s.is_some()) {
            let scan = channel(
                &mut writer,
                scan_schema,
                &format!("/runs/{}/scan", names[run]),
                "",
            )?;
            let topic = format!("/runs/{}/amcl_pose", names[run]);
            let estimate = channel(&mut writer, pose_schema, &topic, "")?;
            sensing_channels[run] = Some((scan, estimate));
        }
    }
    // A scanner away from the robot's frame: its frame on /tf_static (latched), once a run.
    let mounted = |scanner: &Option<Scanner>| scanner.as_ref().is_some_and(|s| !s.at_robot_frame());
    let static_channel = if scanners.iter().any(mounted) {
        Some(channel(&mut writer, tf_schema, "/tf_static", LATCHED_QOS)?)
    } else {
        None
    };
    let mut sequence = 0u32;
    let mut write =
        |writer: &mut mcap::Writer<Cursor<Vec<u8>>>, channel_id: u16, time_ns: i64, data: &[u8]| {
            sequence = sequence.wrapping_add(1);
            let time = time_ns.max(0) as u64;
            writer.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence,
                    log_time: time,
                    publish_time: time,
                },
                data,
            )
        };

    let plan = &first.plan;
    let [ox, oy] = plan.grid.origin_m();
    let grid = msgs::encode_occupancy_grid(
        MAP_FRAME,
        plan.cell_size_m as f32,
        [plan.grid.cols() as u32, plan.grid.rows() as u32],
        Pose2::new(ox, oy, 0.0),
        &occupancy(plan),
    );
    write(&mut writer, map_channel, 0, &grid)?;
    let planned: Vec<(i64, Pose2)> = path_poses(&plan.waypoints)
        .into_iter()
        .map(|p| (0, p))
        .collect();
    write(
        &mut writer,
        plan_channel,
        0,
        &msgs::encode_path(0, MAP_FRAME, &planned),
    )?;

    if let Some(channel) = static_channel {
        for (run, scanner) in scanners.iter().enumerate() {
            let Some(scanner) = scanner.as_ref().filter(|s| !s.at_robot_frame()) else {
                continue;
            };
            let (base, frame) = (
                format!("{}/base_link", names[run]),
                scanner_frame(&names[run], scanner),
            );
            let data = msgs::encode_tf(0, &base, &frame, scanner.mount);
            write(&mut writer, channel, 0, &data)?;
            *counts.entry("/tf_static".into()).or_insert(0) += 1;
        }
    }
    // Every run's messages merged in time order (run order, then odometry before /tf, at ties).
    let mut events: Vec<Event> = Vec::new();
    for (run, record) in records.iter().enumerate() {
        events.push(Event {
            time_ns: 0,
            run,
            kind: PATH,
            sample: 0,
        });
        for (sample, s) in record.trace.samples.iter().enumerate() {
            for kind in [ODOM, TF] {
                events.push(Event {
                    time_ns: nanoseconds(s.t_s),
                    run,
                    kind,
                    sample,
                });
            }
        }
        if let (Some(filter), Some(_)) = (&record.trace.filter, &scanners[run]) {
            let event = |kind, sample, t| Event {
                time_ns: nanoseconds(t),
                run,
                kind,
                sample,
            };
            let scans = filter.scans.iter().enumerate();
            events.extend(scans.map(|(i, &(t, _))| event(SCAN, i, t)));
            let updates = filter.updates.iter().enumerate();
            events.extend(updates.map(|(i, &(t, _, _))| event(AMCL_POSE, i, t)));
        }
        for (sample, r) in record.trace.navigation.recoveries.iter().enumerate() {
            events.push(Event {
                time_ns: nanoseconds(r.t_s),
                run,
                kind: RECOVERY,
                sample,
            });
        }
    }
    events.sort_unstable();
    for event in events {
        let record = &records[event.run];
        let name = &names[event.run];
        let base = format!("{name}/base_link");
        let (odom_channel, trail_channel) = run_channels[event.run];
        let (channel, data) = match event.kind {
            SCAN | AMCL_POSE => {
                let (Some((scan_channel, pose_channel)), Some(filter), Some(scanner)) = (
                    sensing_channels[event.run],
                    &record.trace.filter,
                    &scanners[event.run],
                ) else {
                    continue;
                };
                if event.kind == SCAN {
                    let (t, number) = filter.scans[event.sample];
                    let truth = record.trace.sample_at(t).pose;
                    let frame = scanner_frame(name, scanner);
                    let message = scan_message(scanner, event.time_ns, &frame, truth, number);
                    (scan_channel, message)
                } else {
                    let (_, pose, covariance) = filter.updates[event.sample];
                    let message = msgs::encode_pose_with_covariance(
                        event.time_ns,
                        MAP_FRAME,
                        pose,
                        covariance,
                    );
                    (pose_channel, message)
                }
            }
            RECOVERY => {
                let Some(channel) = recovery_channels[event.run] else {
                    continue;
                };
                let kind = record.trace.navigation.recoveries[event.sample].kind;
                (channel, msgs::encode_string(kind))
            }
            PATH => {
                let trail: Vec<(i64, Pose2)> = record
                    .trace
                    .samples
                    .iter()
                    .map(|s| (nanoseconds(s.t_s), s.pose))
                    .collect();
                (trail_channel, msgs::encode_path(0, MAP_FRAME, &trail))
            }
            kind => {
                let s = &record.trace.samples[event.sample];
                let tread = record.scenario.control.tread();
                let v = (s.wheels.left + s.wheels.right) / 2.0;
                let omega = (s.wheels.right - s.wheels.left) / tread;
                if kind == ODOM {
                    let data =
                        msgs::encode_odometry(event.time_ns, MAP_FRAME, &base, s.pose, [v, omega]);
                    (odom_channel, data)
                } else {
                    let data = msgs::encode_tf(event.time_ns, MAP_FRAME, &base, s.pose);
                    (tf_channel, data)
                }
            }
        };
        write(&mut writer, channel, event.time_ns, &data)?;
        let topic = match event.kind {
            ODOM => format!("/runs/{name}/odom"),
            TF => "/tf".to_string(),
            RECOVERY => format!("/runs/{name}/recovery"),
            SCAN => format!("/runs/{name}/scan"),
            AMCL_POSE => format!("/runs/{name}/amcl_pose"),
            _ => format!("/runs/{name}/path"),
        };
        *counts.entry(topic).or_insert(0) += 1;
    }
    *counts.entry("/map".into()).or_insert(0) += 1;
    *counts.entry("/plan".into()).or_insert(0) += 1;
    writer.finish()?;
    Ok((writer.into_inner().into_inner(), counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_become_unique_topic_names() {
        assert_eq!(
            topic_names(&["husky closed", "husky-closed", "2nd", "é"]),
            vec!["husky_closed", "husky_closed_2", "run_2nd", "_"]
        );
    }
}
