"""Reads an MCAP file with Foxglove's readers (mcap + mcap-ros2-support), decoding every message,
and prints one JSON document: per topic its schema name, message count and what its first and
last messages hold.

usage: read_mcap.py FILE.mcap
"""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def summary(schema, msg):
    name = schema.name
    if name == "nav_msgs/msg/Odometry":
        p = msg.pose.pose
        return {"t": msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, "frame": msg.header.frame_id,
                "child": msg.child_frame_id, "x": p.position.x, "y": p.position.y,
                "qz": p.orientation.z, "qw": p.orientation.w, "v": msg.twist.twist.linear.x}
    if name == "nav_msgs/msg/Path":
        return {"poses": len(msg.poses), "frame": msg.header.frame_id}
    if name == "nav_msgs/msg/OccupancyGrid":
        return {"width": msg.info.width, "height": msg.info.height, "resolution": msg.info.resolution,
                "cells": len(msg.data), "walls": sum(1 for c in msg.data if c == 100)}
    if name == "sensor_msgs/msg/LaserScan":
        finite = [r for r in msg.ranges if r != float("inf")]
        return {"t": msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, "frame": msg.header.frame_id,
                "rays": len(msg.ranges), "finite": len(finite), "nearest": min(finite, default=None),
                "angle_min": msg.angle_min, "angle_increment": msg.angle_increment,
                "range_max": msg.range_max}
    if name == "geometry_msgs/msg/PoseWithCovarianceStamped":
        p = msg.pose.pose
        c = msg.pose.covariance
        return {"t": msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, "frame": msg.header.frame_id,
                "x": p.position.x, "y": p.position.y, "xx": c[0], "xy": c[1], "yy": c[7], "yaw": c[35]}
    if name == "tf2_msgs/msg/TFMessage":
        return {"transforms": [[t.header.frame_id, t.child_frame_id] for t in msg.transforms]}
    return {}


def main():
    topics = {}
    with open(sys.argv[1], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            entry = topics.setdefault(channel.topic, {"type": schema.name, "count": 0,
                                                      "qos": channel.metadata.get("offered_qos_profiles", "")})
            entry["count"] += 1
            s = summary(schema, decoded)
            entry.setdefault("first", s)
            entry["last"] = s
    print(json.dumps({"profile": header.profile, "library": header.library, "topics": topics}, indent=1))


if __name__ == "__main__":
    main()
