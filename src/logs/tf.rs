//! Poses from `/tf`: the robot's frame in a fixed frame, composed through the frames between
//! them (`map` → `odom` → `base_link`), each transform as it stood at the pose's time.

use super::msgs::Transform;
use crate::planar::Pose2;

/// One parent → child link of the tree, its transforms in time order.
struct Edge {
    parent: String,
    child: String,
    /// (time ns, transform); a static transform holds at every time.
    samples: Vec<(i64, Pose2)>,
    is_static: bool,
}

impl Edge {
    fn at(&self, t: i64) -> Option<Pose2> {
        if self.is_static {
            return self.samples.last().map(|s| s.1);
        }
        let i = self.samples.partition_point(|s| s.0 <= t);
        (i > 0).then(|| self.samples[i - 1].1)
    }
}

/// The poses of `child` in `frame`: one at each time the transform into `child` was logged,
/// once every transform on the way is known. `transforms` are (time ns, transform, static).
pub fn poses(
    transforms: Vec<(i64, Transform, bool)>,
    frame: &str,
    child: &str,
) -> Result<Vec<(i64, Pose2)>, String> {
    let mut edges: Vec<Edge> = Vec::new();
    for (t, tf, is_static) in transforms {
        let (parent, tf_child) = (
            tf.parent.trim_start_matches('/'),
            tf.child.trim_start_matches('/'),
        );
        match edges
            .iter_mut()
            .find(|e| e.child == tf_child && e.parent == parent)
        {
            Some(edge) => {
                edge.samples.push((t, tf.pose));
                edge.is_static |= is_static;
            }
            None => edges.push(Edge {
                parent: parent.to_string(),
                child: tf_child.to_string(),
                samples: vec![(t, tf.pose)],
                is_static,
            }),
        }
    }
    for edge in &mut edges {
        edge.samples.sort_by_key(|s| s.0);
    }
    let seen = || {
        let mut links: Vec<String> = edges
            .iter()
            .map(|e| format!("{} → {}", e.parent, e.child))
            .collect();
        links.sort();
        if links.is_empty() {
            "none".to_string()
        } else {
            links.join(", ")
        }
    };
    // The chain from `child` up to `frame`, child end first.
    let mut chain: Vec<&Edge> = Vec::new();
    let mut at = child;
    while at != frame {
        let up = edges.iter().filter(|e| e.child == at).collect::<Vec<_>>();
        let edge = match up.as_slice() {
            [edge] => *edge,
            [] => {
                return Err(format!(
                    "no transform chain from `{frame}` to `{child}` (log_frame → \
                     log_child_frame): `{at}` has no parent; the transforms logged are {}",
                    seen()
                ));
            }
            _ => {
                return Err(format!(
                    "`{at}` has {} parents in the log; a transform tree gives each frame one",
                    up.len()
                ));
            }
        };
        if chain.len() > edges.len() {
            return Err(format!("the transforms form a loop: {}", seen()));
        }
        chain.push(edge);
        at = &edge.parent;
    }
    let Some(last) = chain.first() else {
        return Err(format!("log_frame and log_child_frame are both `{frame}`"));
    };
    let mut out = Vec::new();
    for &(t, _) in &last.samples {
        let mut pose = Some(Pose2::default());
        for edge in chain.iter().rev() {
            pose = pose.zip(edge.at(t)).map(|(p, e)| p.compose(e));
        }
        if let Some(pose) = pose {
            out.push((t, pose));
        }
    }
    if out.is_empty() {
        return Err(format!(
            "the chain {frame} → {child} is never complete: a transform on it is only logged \
             after the last `{child}` one"
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(parent: &str, child: &str, x: f64, yaw: f64) -> Transform {
        Transform {
            stamp_ns: None,
            parent: parent.into(),
            child: child.into(),
            pose: Pose2::new(x, 0.0, yaw),
        }
    }

    #[test]
    fn composes_through_odom_with_each_transform_as_it_stood() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let transforms = vec![
            (0, tf("map", "odom", 10.0, half_pi), false),
            (0, tf("odom", "base_link", 1.0, 0.0), false),
            (100, tf("odom", "base_link", 2.0, 0.0), false),
            (150, tf("map", "odom", 20.0, half_pi), false),
            (200, tf("odom", "base_link", 3.0, 0.0), false),
        ];
        let poses = poses(transforms, "map", "base_link").unwrap();
        let xy: Vec<(i64, f64, f64)> = poses
            .iter()
            .map(|(t, p)| (*t, (p.x * 1e9).round() / 1e9, (p.y * 1e9).round() / 1e9))
            .collect();
        assert_eq!(xy, vec![(0, 10.0, 1.0), (100, 10.0, 2.0), (200, 20.0, 3.0)]);
    }

    #[test]
    fn a_missing_link_names_what_was_logged() {
        let e = poses(
            vec![(0, tf("odom", "base_link", 1.0, 0.0), false)],
            "map",
            "base_link",
        )
        .unwrap_err();
        assert!(e.contains("`odom` has no parent"), "{e}");
        assert!(e.contains("odom → base_link"), "{e}");
    }
}
