//! The ROS 2 messages pathreel reads and writes: their `.msg` definitions (the `ros2msg` schemas
//! an MCAP file carries), a check of a bag's schema against them, and CDR decoding and encoding
//! of exactly these types.

use super::cdr::{Reader, Writer};
use crate::planar::Pose2;

/// The pose types a logged run can be read from.
pub const POSE_TYPES: [&str; 4] = [ODOMETRY, POSE_STAMPED, POSE_COVARIANCE_STAMPED, TF_MESSAGE];

/// The ROS 2 type name of an odometry message.
pub const ODOMETRY: &str = "nav_msgs/msg/Odometry";
/// The ROS 2 type name of a stamped pose.
pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
/// The ROS 2 type name of a stamped pose with covariance (AMCL's).
pub const POSE_COVARIANCE_STAMPED: &str = "geometry_msgs/msg/PoseWithCovarianceStamped";
/// The ROS 2 type name of a transform message (`/tf`).
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
/// The ROS 2 type name of a path.
pub const PATH: &str = "nav_msgs/msg/Path";
/// The ROS 2 type name of an occupancy grid.
pub const OCCUPANCY_GRID: &str = "nav_msgs/msg/OccupancyGrid";

/// The ROS 2 type name of a text message.
pub const STRING: &str = "std_msgs/msg/String";
/// A 2D laser scan.
pub const LASER_SCAN: &str = "sensor_msgs/msg/LaserScan";

/// Each message's fields as ROS 2 defines them (`pkg/Name`, fields in order).
const DEFINITIONS: [(&str, &str); 18] = [
    ("std_msgs/String", "string data"),
    (
        "sensor_msgs/LaserScan",
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
         float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
         float32[] ranges\nfloat32[] intensities",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\n\
         geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    ),
    (
        "geometry_msgs/PoseStamped",
        "std_msgs/Header header\ngeometry_msgs/Pose pose",
    ),
    (
        "geometry_msgs/PoseWithCovarianceStamped",
        "std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose",
    ),
    (
        "tf2_msgs/TFMessage",
        "geometry_msgs/TransformStamped[] transforms",
    ),
    (
        "nav_msgs/Path",
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses",
    ),
    (
        "nav_msgs/OccupancyGrid",
        "std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data",
    ),
    (
        "nav_msgs/MapMetaData",
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\n\
         uint32 height\ngeometry_msgs/Pose origin",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform",
    ),
    (
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    ),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id",
    ),
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec"),
    (
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose pose\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist twist\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    ),
    (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    ),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z"),
];

/// Point and Quaternion, kept apart so the table above stays readable.
const LEAVES: [(&str, &str); 2] = [
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z"),
    (
        "geometry_msgs/Quaternion",
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    ),
];

/// `pkg/msg/Name` → `pkg/Name`.
fn short(type_name: &str) -> String {
    type_name.replacen("/msg/", "/", 1)
}

fn fields_of(name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .chain(&LEAVES)
        .find(|(n, _)| *n == name)
        .map(|(_, fields)| *fields)
}

/// The `ros2msg` schema of `type_name` (`pkg/msg/Name`): its fields, then each message it uses,
/// once, after a line of `=` and `MSG: pkg/Name`, as rosbag2 and Foxglove write them.
pub fn schema(type_name: &str) -> String {
    let root = short(type_name);
    let mut order = vec![root.clone()];
    let mut i = 0;
    while i < order.len() {
        let fields = fields_of(&order[i]).unwrap_or("");
        for line in fields.lines() {
            let ty = line.split_whitespace().next().unwrap_or("");
            let ty = ty.split('[').next().unwrap_or(ty);
            if ty.contains('/') && !order.iter().any(|o| o == ty) {
                order.push(ty.to_string());
            }
        }
        i += 1;
    }
    let mut text = fields_of(&root).unwrap_or("").to_string();
    text.push('\n');
    for dependency in &order[1..] {
        text.push_str(&"=".repeat(80));
        text.push_str(&format!("\nMSG: {dependency}\n"));
        text.push_str(fields_of(dependency).unwrap_or(""));
        text.push('\n');
    }
    text
}

/// A definition's fields as `type name` pairs, comments, constants and defaults dropped, types
/// qualified with their package (`Header` → `std_msgs/Header`, `Pose` inside geometry_msgs →
/// `geometry_msgs/Pose`).
fn normalised(package: &str, fields: &str) -> Vec<String> {
    const PRIMITIVES: [&str; 17] = [
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
        "uint32", "int64", "uint64", "string", "wstring", "time", "duration",
    ];
    fields
        .lines()
        .filter_map(|line| {
            let line = line.split('#').next().unwrap_or("").trim();
            let mut words = line.split_whitespace();
            let (ty, name) = (words.next()?, words.next()?);
            if name.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
                return None;
            }
            let (base, array) = ty.split_at(ty.find('[').unwrap_or(ty.len()));
            let base = base.split("<=").next().unwrap_or(base);
            let base = if base == "Header" {
                "std_msgs/Header".to_string()
            } else if base.contains('/') {
                short(base)
            } else if PRIMITIVES.contains(&base) {
                base.to_string()
            } else {
                format!("{package}/{base}")
            };
            Some(format!("{base}{array} {name}"))
        })
        .collect()
}

/// Checks a bag's `ros2msg` schema for `type_name` against ROS 2's definitions: every message
/// both define must have the same fields in the same order (names and types), since the CDR
/// decoder reads them by position. A schema that leaves a used message out is trusted for it.
pub fn check_schema(type_name: &str, text: &str) -> Result<(), String> {
    let root = short(type_name);
    let mut blocks: Vec<(String, String)> = Vec::new();
    let mut current = (root.clone(), String::new());
    for line in text.lines() {
        if line.starts_with("====") {
            continue;
        }
        if let Some(name) = line.trim().strip_prefix("MSG:") {
            blocks.push(std::mem::replace(
                &mut current,
                (short(name.trim()), String::new()),
            ));
            continue;
        }
        current.1.push_str(line);
        current.1.push('\n');
    }
    blocks.push(current);
    for (name, fields) in &blocks {
        let Some(ours) = fields_of(name) else {
            continue;
        };
        let package = name.split('/').next().unwrap_or("");
        let (theirs, ours) = (normalised(package, fields), normalised(package, ours));
        if theirs != ours {
            let at = theirs.iter().zip(&ours).position(|(a, b)| a != b);
            let detail = match at {
                Some(i) => format!(
                    "field {} is `{}`, ROS 2 has `{}`",
                    i + 1,
                    theirs[i],
                    ours[i]
                ),
                None => format!(
                    "it has {} fields, ROS 2 has {} ({})",
                    theirs.len(),
                    ours.len(),
                    ours.join(", ")
                ),
            };
            return Err(format!(
                "the bag's schema for {type_name} defines {name} differently: {detail}"
            ));
        }
    }
    Ok(())
}

/// A header stamp in nanoseconds; None for a zero stamp (an unset header).
fn stamp(r: &mut Reader) -> Result<Option<i64>, String> {
    let sec = r.i32("header.stamp.sec")?;
    let nanosec = r.u32("header.stamp.nanosec")?;
    if nanosec >= 1_000_000_000 {
        return Err(format!(
            "header.stamp.nanosec = {nanosec}: at most 999999999"
        ));
    }
    let ns = i64::from(sec) * 1_000_000_000 + i64::from(nanosec);
    Ok((ns != 0).then_some(ns))
}

/// A pose read from one message: its stamp (None: take the bag's time), its frame, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct StampedPose {
    /// The header stamp (ns since the epoch); `None` when it is zero.
    pub stamp_ns: Option<i64>,
    /// The header's frame.
    pub frame: String,
    /// The pose in that frame.
    pub pose: Pose2,
}

/// One transform of a `/tf` message.
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    /// The header stamp (ns since the epoch); `None` when it is zero.
    pub stamp_ns: Option<i64>,
    /// The parent frame.
    pub parent: String,
    /// The child frame.
    pub child: String,
    /// The child's pose in the parent's frame.
    pub pose: Pose2,
}

/// Position and orientation → planar pose (the yaw of the rotation about z, any roll or pitch
/// ignored); a rotation of zero length, or any number not finite, is an error.
fn pose(r: &mut Reader, what: &str) -> Result<Pose2, String> {
    let mut v = [0.0; 7];
    for (i, value) in v.iter_mut().enumerate() {
        let field = ["x", "y", "z", "qx", "qy", "qz", "qw"][i];
        *value = r.f64(&format!("{what}.{field}"))?;
        if !value.is_finite() {
            return Err(format!("{what}.{field} is {value}"));
        }
    }
    let [x, y, _z, qx, qy, qz, qw] = v;
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    if norm < 1e-9 {
        return Err(format!(
            "{what}'s orientation is a zero quaternion (x y z w all 0)"
        ));
    }
    let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz) / (norm * norm));
    Ok(Pose2::new(x, y, yaw))
}

fn header(r: &mut Reader) -> Result<(Option<i64>, String), String> {
    Ok((stamp(r)?, r.string("header.frame_id")?))
}

fn skip_covariance(r: &mut Reader, what: &str) -> Result<(), String> {
    for _ in 0..36 {
        r.f64(what)?;
    }
    Ok(())
}

/// Decodes an Odometry, PoseStamped or PoseWithCovarianceStamped into its pose.
pub fn decode_pose(type_name: &str, bytes: &[u8]) -> Result<StampedPose, String> {
    let mut r = Reader::new(bytes)?;
    let (stamp_ns, frame) = header(&mut r)?;
    let pose = match type_name {
        ODOMETRY => {
            r.string("child_frame_id")?;
            let p = pose(&mut r, "pose.pose")?;
            skip_covariance(&mut r, "pose.covariance")?;
            for field in ["linear.x", "linear.y", "linear.z", "angular.x", "angular.y"] {
                r.f64(&format!("twist.twist.{field}"))?;
            }
            r.f64("twist.twist.angular.z")?;
            skip_covariance(&mut r, "twist.covariance")?;
            p
        }
        POSE_STAMPED => pose(&mut r, "pose")?,
        POSE_COVARIANCE_STAMPED => {
            let p = pose(&mut r, "pose.pose")?;
            skip_covariance(&mut r, "pose.covariance")?;
            p
        }
        other => return Err(format!("{other} is not a pose message")),
    };
    Ok(StampedPose {
        stamp_ns,
        frame,
        pose,
    })
}

/// Decodes a TFMessage into its transforms.
pub fn decode_tf(bytes: &[u8]) -> Result<Vec<Transform>, String> {
    let mut r = Reader::new(bytes)?;
    // A transform is at least a header stamp, two empty strings and seven numbers.
    let n = r.count("transforms", 8 + 8 + 56)?;
    (0..n)
        .map(|_| {
            let (stamp_ns, parent) = header(&mut r)?;
            let child = r.string("child_frame_id")?;
            let pose = pose(&mut r, "transform")?;
            Ok(Transform {
                stamp_ns,
                parent,
                child,
                pose,
            })
        })
        .collect()
}

fn put_stamp(w: &mut Writer, ns: i64) {
    w.i32(ns.div_euclid(1_000_000_000) as i32);
    w.u32(ns.rem_euclid(1_000_000_000) as u32);
}

fn put_header(w: &mut Writer, ns: i64, frame: &str) {
    put_stamp(w, ns);
    w.string(frame);
}

fn put_pose(w: &mut Writer, pose: Pose2) {
    let (sin, cos) = (pose.yaw / 2.0).sin_cos();
    for v in [pose.x, pose.y, 0.0, 0.0, 0.0, sin, cos] {
        w.f64(v);
    }
}

fn put_zeros(w: &mut Writer, n: usize) {
    for _ in 0..n {
        w.f64(0.0);
    }
}

/// An Odometry of `child` in `frame`: the pose and the body-frame twist (v forward, ω about z).
pub fn encode_odometry(ns: i64, frame: &str, child: &str, pose: Pose2, twist: [f64; 2]) -> Vec<u8> {
    let mut w = Writer::default();
    put_header(&mut w, ns, frame);
    w.string(child);
    put_pose(&mut w, pose);
    put_zeros(&mut w, 36);
    for v in [twist[0], 0.0, 0.0, 0.0, 0.0, twist[1]] {
        w.f64(v);
    }
    put_zeros(&mut w, 36);
    w.finish()
}

/// A PoseWithCovarianceStamped in `frame`: the pose, and of the covariance (row-major over x,
/// y, z and the rotations about x, y, z) x–x, x–y, y–x, y–y and the yaw's, as Nav2's
/// `amcl_pose` fills it; `[xx, xy, yy, yaw]`.
pub fn encode_pose_with_covariance(
    ns: i64,
    frame: &str,
    pose: Pose2,
    [xx, xy, yy, yaw]: [f64; 4],
) -> Vec<u8> {
    let mut w = Writer::default();
    put_header(&mut w, ns, frame);
    put_pose(&mut w, pose);
    let mut covariance = [0.0; 36];
    (covariance[0], covariance[1], covariance[6], covariance[7]) = (xx, xy, xy, yy);
    covariance[35] = yaw;
    for v in covariance {
        w.f64(v);
    }
    w.finish()
}

/// What a LaserScan says of its scanner: the first and last ray's angle, the step between rays
/// (rad), the time between scans (s) and the range limits (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanGeometry {
    /// The first ray's angle.
    pub angle_min: f64,
    /// The last ray's angle.
    pub angle_max: f64,
    /// Between two rays.
    pub angle_increment: f64,
    /// Between two scans.
    pub scan_time_s: f64,
    /// The nearest reading.
    pub range_min: f64,
    /// The furthest reading.
    pub range_max: f64,
}

/// A LaserScan in `frame`: `ranges` (+∞ for no return, REP 117), no intensities, the rays all at
/// the stamp (time_increment 0).
pub fn encode_laser_scan(ns: i64, frame: &str, geometry: ScanGeometry, ranges: &[f64]) -> Vec<u8> {
    let mut w = Writer::default();
    put_header(&mut w, ns, frame);
    for v in [
        geometry.angle_min,
        geometry.angle_max,
        geometry.angle_increment,
        0.0,
        geometry.scan_time_s,
        geometry.range_min,
        geometry.range_max,
    ] {
        w.f32(v as f32);
    }
    w.u32(ranges.len() as u32);
    for &r in ranges {
        w.f32(r as f32);
    }
    w.u32(0);
    w.finish()
}

/// Reads a LaserScan's stamp, frame and ranges back (for tests of the export).
pub fn decode_laser_scan(bytes: &[u8]) -> Result<(Option<i64>, String, Vec<f32>), String> {
    let mut r = Reader::new(bytes)?;
    let (stamp, frame) = header(&mut r)?;
    for field in [
        "angle_min",
        "angle_max",
        "angle_increment",
        "time_increment",
        "scan_time",
        "range_min",
        "range_max",
    ] {
        r.f32(field)?;
    }
    let n = r.count("ranges", 4)?;
    let ranges = (0..n).map(|_| r.f32("ranges")).collect::<Result<_, _>>()?;
    Ok((stamp, frame, ranges))
}

/// A String holding `text`.
pub fn encode_string(text: &str) -> Vec<u8> {
    let mut w = Writer::default();
    w.string(text);
    w.finish()
}

/// A Path of stamped poses in `frame`.
pub fn encode_path(ns: i64, frame: &str, poses: &[(i64, Pose2)]) -> Vec<u8> {
    let mut w = Writer::default();
    put_header(&mut w, ns, frame);
    w.u32(poses.len() as u32);
    for &(stamp, pose) in poses {
        put_header(&mut w, stamp, frame);
        put_pose(&mut w, pose);
    }
    w.finish()
}

/// A TFMessage with one transform.
pub fn encode_tf(ns: i64, parent: &str, child: &str, pose: Pose2) -> Vec<u8> {
    let mut w = Writer::default();
    w.u32(1);
    put_header(&mut w, ns, parent);
    w.string(child);
    put_pose(&mut w, pose);
    w.finish()
}

/// An OccupancyGrid: `cells` row by row from the bottom (ROS's order), 100 wall, 0 free.
pub fn encode_occupancy_grid(
    frame: &str,
    resolution_m: f32,
    size: [u32; 2],
    origin: Pose2,
    cells: &[u8],
) -> Vec<u8> {
    let mut w = Writer::default();
    put_header(&mut w, 0, frame);
    put_stamp(&mut w, 0);
    w.f32(resolution_m);
    w.u32(size[0]);
    w.u32(size[1]);
    put_pose(&mut w, origin);
    w.bytes(cells);
    w.finish()
}

/// Reads a Path back (for tests of the export).
pub fn decode_path(bytes: &[u8]) -> Result<Vec<StampedPose>, String> {
    let mut r = Reader::new(bytes)?;
    header(&mut r)?;
    let n = r.count("poses", 8 + 4 + 56)?;
    (0..n)
        .map(|_| {
            let (stamp_ns, frame) = header(&mut r)?;
            Ok(StampedPose {
                stamp_ns,
                frame,
                pose: pose(&mut r, "pose")?,
            })
        })
        .collect()
}

/// Reads an OccupancyGrid's size and cells back (for tests of the export).
pub fn decode_occupancy_grid(bytes: &[u8]) -> Result<([u32; 2], Vec<u8>), String> {
    let mut r = Reader::new(bytes)?;
    header(&mut r)?;
    stamp(&mut r)?;
    r.f32("info.resolution")?;
    let size = [r.u32("info.width")?, r.u32("info.height")?];
    pose(&mut r, "info.origin")?;
    Ok((size, r.bytes("data")?.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_list_each_dependency_once() {
        let odom = schema(ODOMETRY);
        assert!(odom.starts_with("std_msgs/Header header\n"));
        assert_eq!(odom.matches("MSG: geometry_msgs/Vector3").count(), 1);
        assert_eq!(odom.matches("MSG: ").count(), 9, "{odom}");
        for ty in POSE_TYPES.iter().chain(&[PATH, OCCUPANCY_GRID]) {
            check_schema(ty, &schema(ty)).unwrap();
        }
    }

    #[test]
    fn schemas_written_otherwise_still_match_and_differences_are_named() {
        // The short forms and comments a hand-written .msg uses.
        let text = "# odometry\nHeader header  # stamp and frame\nstring child_frame_id\n\
                    geometry_msgs/msg/PoseWithCovariance pose\n\
                    geometry_msgs/TwistWithCovariance twist\n\
                    ===\nMSG: geometry_msgs/PoseWithCovariance\nPose pose\n\
                    float64[36] covariance\nuint8 SOME_CONSTANT=3\n";
        check_schema(ODOMETRY, text).unwrap();
        let swapped = "geometry_msgs/Pose pose\nstd_msgs/Header header\n";
        let e = check_schema(POSE_STAMPED, swapped).unwrap_err();
        assert!(e.contains("field 1 is `geometry_msgs/Pose pose`"), "{e}");
    }

    #[test]
    fn odometry_round_trips() {
        let pose = Pose2::new(1.25, -3.5, 2.0);
        let bytes = encode_odometry(1_500_000_000, "map", "base_link", pose, [0.5, 0.1]);
        let back = decode_pose(ODOMETRY, &bytes).unwrap();
        assert_eq!(back.stamp_ns, Some(1_500_000_000));
        assert_eq!(back.frame, "map");
        assert_eq!((back.pose.x, back.pose.y), (1.25, -3.5));
        assert!((back.pose.yaw - 2.0).abs() < 1e-12);
        let tf = decode_tf(&encode_tf(7, "map", "a/base_link", pose)).unwrap();
        assert_eq!(
            (tf[0].parent.as_str(), tf[0].child.as_str()),
            ("map", "a/base_link")
        );
        let path = decode_path(&encode_path(0, "map", &[(0, pose), (5, pose)])).unwrap();
        assert_eq!(path.len(), 2);
        for cut in [1, 8, 300] {
            let e = decode_pose(ODOMETRY, &bytes[..bytes.len() - cut]).unwrap_err();
            assert!(e.contains("ends inside"), "{e}");
        }
    }
}
